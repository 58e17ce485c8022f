#pragma once
// A small cursor over a whole file held in memory, for the ASCII (and mixed ASCII/binary) mesh
// formats: whitespace-separated tokens, numbers through std::from_chars (no locale, no iostream),
// raw bytes with byte-order conversion, and line numbers computed only when an error is reported.

#include <algorithm>
#include <bit>
#include <charconv>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <string>
#include <string_view>
#include <system_error>
#include <type_traits>

#include <snapmc/formats/error.hpp>

namespace snapmc::formats::detail::scan {

/// The whole file as bytes; FormatError naming the file if it cannot be opened or read.
inline std::string read_file(const std::filesystem::path& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) throw FormatError(path.string() + ": cannot open file");
  std::string data;
  // One read of the whole size when it is known (regular files); chunks otherwise (pipes).
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (!ec && size > 0) {
    data.resize(static_cast<std::size_t>(size));
    data.resize(std::fread(data.data(), 1, data.size(), f));
  }
  char buf[1 << 16];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) data.append(buf, n);
  const bool bad = std::ferror(f) != 0;
  std::fclose(f);
  if (bad) throw FormatError(path.string() + ": read error");
  return data;
}

[[nodiscard]] inline bool is_space(char c) {
  return c == ' ' || c == '\n' || c == '\t' || c == '\r' || c == '\f' || c == '\v';
}
[[nodiscard]] inline char lower_char(char c) { return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c; }
[[nodiscard]] inline bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (lower_char(a[i]) != lower_char(b[i])) return false;
  return true;
}
[[nodiscard]] inline bool istarts_with(std::string_view s, std::string_view prefix) {
  return s.size() >= prefix.size() && iequals(s.substr(0, prefix.size()), prefix);
}

/// Parses all of `s` as a T (integers or floating point); a leading '+' is accepted.
template <class T>
[[nodiscard]] bool parse_number(std::string_view s, T& out) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc{} && p == s.data() + s.size();
}

template <class T>
[[nodiscard]] T byteswap_value(T v) {
  static_assert(std::is_trivially_copyable_v<T>);
  unsigned char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  std::reverse(b, b + sizeof(T));
  std::memcpy(&v, b, sizeof(T));
  return v;
}

/// Loads a T stored at `p` (unaligned) in big-endian (`big`) or little-endian order.
template <class T>
[[nodiscard]] T load(const char* p, bool big) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  if constexpr (sizeof(T) > 1) {
    if (big != (std::endian::native == std::endian::big)) v = byteswap_value(v);
  }
  return v;
}

/// A position in the file's bytes. Never reads past the end.
class Cursor {
 public:
  Cursor() = default;
  explicit Cursor(std::string_view data) : begin_(data.data()), end_(data.data() + data.size()), pos_(begin_) {}

  [[nodiscard]] bool at_end() const { return pos_ >= end_; }
  [[nodiscard]] const char* pos() const { return pos_; }
  [[nodiscard]] const char* begin() const { return begin_; }
  [[nodiscard]] std::size_t remaining() const { return static_cast<std::size_t>(end_ - pos_); }
  [[nodiscard]] std::size_t offset() const { return static_cast<std::size_t>(pos_ - begin_); }
  void seek(const char* p) { pos_ = p; }

  void skip_space() {
    while (pos_ < end_ && is_space(*pos_)) ++pos_;
  }
  /// The next whitespace-separated token (empty at the end of the file).
  std::string_view token() {
    skip_space();
    const char* s = pos_;
    while (pos_ < end_ && !is_space(*pos_)) ++pos_;
    return {s, static_cast<std::size_t>(pos_ - s)};
  }
  [[nodiscard]] std::string_view peek_token() const {
    Cursor c = *this;
    return c.token();
  }
  /// The rest of the current line (without '\r' and '\n'); moves to the start of the next line.
  std::string_view line() {
    const char* s = pos_;
    while (pos_ < end_ && *pos_ != '\n') ++pos_;
    const char* e = pos_;
    if (pos_ < end_) ++pos_;
    if (e > s && e[-1] == '\r') --e;
    return {s, static_cast<std::size_t>(e - s)};
  }
  /// Moves past the next '\n' (binary data in VTK and Gmsh files starts on the following line).
  void skip_line() { (void)line(); }

  /// Reads the next token as a T without building the token first; false (cursor unchanged
  /// past the whitespace) if it is not a complete T.
  template <class T>
  bool number(T& out) {
    skip_space();
    const char* s = pos_;
    if (s < end_ && *s == '+') ++s;
    const auto [p, ec] = std::from_chars(s, end_, out);
    if (ec != std::errc{} || (p < end_ && !is_space(*p))) return false;
    pos_ = p;
    return true;
  }

  /// Takes `n` raw bytes; nullptr (and nothing consumed) if fewer remain.
  const char* bytes(std::size_t n) {
    if (remaining() < n) return nullptr;
    const char* p = pos_;
    pos_ += n;
    return p;
  }

  /// 1-based line number of `p` (counted on demand: only error messages need it).
  [[nodiscard]] std::size_t line_of(const char* p) const {
    return 1 + static_cast<std::size_t>(std::count(begin_, std::min(p, end_), '\n'));
  }
  [[nodiscard]] std::size_t line_no() const { return line_of(pos_); }

 private:
  const char* begin_ = nullptr;
  const char* end_ = nullptr;
  const char* pos_ = nullptr;
};

/// A token for an error message: shortened, non-printable bytes shown as '?', "end of file" if empty.
[[nodiscard]] inline std::string show(std::string_view tok) {
  if (tok.empty()) return "end of file";
  std::string s(tok.substr(0, 40));
  for (char& c : s)
    if (static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) > 126) c = '?';
  if (tok.size() > 40) s += "...";
  return "'" + s + "'";
}

}  // namespace snapmc::formats::detail::scan
