#pragma once
// Internal: the per-format surface writers and readers behind formats::write_surface and
// formats::read_surface, and the small helpers they share (defined in surface_io.cpp).

#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include <snapmc/formats/error.hpp>
#include <snapmc/formats/surface_stream.hpp>
#include <snapmc/core/surface_mesh.hpp>


namespace snapmc::formats::detail {

// Each writer is its format's SurfaceEncoder over the whole mesh (write_encoded), so streamed
// and distributed output is the same bytes by construction.
[[nodiscard]] std::unique_ptr<SurfaceEncoder> make_ply_encoder(bool ascii, bool normals);
[[nodiscard]] std::unique_ptr<SurfaceEncoder> make_off_encoder(bool normals);
[[nodiscard]] std::unique_ptr<SurfaceEncoder> make_obj_encoder(bool normals);
[[nodiscard]] std::unique_ptr<SurfaceEncoder> make_stl_encoder(bool ascii, bool normals);

/// Writes `mesh` (already checked by check_mesh_for_writing) through `encoder`: header, the
/// vertices, the normal section, the triangles and the footer, in runs, into a temporary file
/// renamed onto `path`.
void write_encoded(const std::filesystem::path& path, const SurfaceMesh& mesh, const SurfaceEncoder& encoder);

/// Appends `n` bytes to `out` and returns where they start (binary records are stored in place).
inline char* grow(std::string& out, std::size_t n) {
  const std::size_t old = out.size();
  out.resize(old + n);
  return out.data() + old;
}

/// Generous bounds on fmt's shortest round-trip text of a double, a float and a 64-bit integer
/// (the longest are 24, 15 and 20 characters), for append_lines.
inline constexpr std::size_t kMaxDoubleText = 32;
inline constexpr std::size_t kMaxFloatText = 24;
inline constexpr std::size_t kMaxIntText = 24;

/// Appends the text of elements 0..n-1, each at most `max_bytes` long, written by
/// `line(char* at, std::size_t i) -> char* end`. Formatting into raw memory is fmt's fastest
/// path; `out` grows a block of elements at a time and is trimmed to what was written.
template <class Line>
void append_lines(std::string& out, std::size_t n, std::size_t max_bytes, Line&& line) {
  constexpr std::size_t kBlock = 256;
  for (std::size_t i = 0; i < n; i += kBlock) {
    const std::size_t count = std::min(kBlock, n - i);
    const std::size_t old = out.size();
    out.resize(old + count * max_bytes);
    char* at = out.data() + old;
    for (std::size_t k = 0; k < count; ++k) at = line(at, i + k);
    out.resize(static_cast<std::size_t>(at - out.data()));
  }
}

void write_ply(const std::filesystem::path& path, const SurfaceMesh& mesh, bool ascii);
[[nodiscard]] SurfaceMesh read_ply(const std::filesystem::path& path);

void write_off(const std::filesystem::path& path, const SurfaceMesh& mesh);
[[nodiscard]] SurfaceMesh read_off(const std::filesystem::path& path);

void write_obj(const std::filesystem::path& path, const SurfaceMesh& mesh);
[[nodiscard]] SurfaceMesh read_obj(const std::filesystem::path& path);

void write_stl(const std::filesystem::path& path, const SurfaceMesh& mesh, bool ascii);
[[nodiscard]] SurfaceMesh read_stl(const std::filesystem::path& path);

// ---- shared helpers ------------------------------------------------------------------------

/// Throws FormatError unless every triangle index is < num_points and normals is empty or one
/// per point: writers refuse to produce a file that no reader (ours included) would accept.
void check_mesh_for_writing(const std::filesystem::path& path, const SurfaceMesh& mesh);

/// A whole file in memory: readers parse from a flat buffer (fast, simple bounds checks). Not a
/// std::string, whose zero-filling costs as much as the read for files of hundreds of MB.
struct FileBytes {
  std::unique_ptr<char[]> data;
  std::size_t size = 0;
  [[nodiscard]] std::string_view view() const { return {data.get(), size}; }
};
[[nodiscard]] FileBytes read_file_bytes(const std::filesystem::path& path);

/// Strict number parsing of one whole token (no trailing characters); a leading '+' is allowed.
[[nodiscard]] bool parse_double(std::string_view token, double& value);
[[nodiscard]] bool parse_int64(std::string_view token, std::int64_t& value);

/// Stores `v` little-endian at `dst` (files are little-endian whatever the host).
/// Calls fn(id) with the encoders' one id rule: a triangle corner v is output vertex ids[v], or v
/// itself when `ids` is empty (the triangles already hold output ids). Two lambdas, so each
/// encoder's loop is compiled for each case without a branch per corner.
template <class Fn>
inline void with_output_ids(std::span<const std::uint32_t> ids, Fn&& fn) {
  if (ids.empty()) {
    fn([](std::uint32_t v) { return v; });
  } else {
    fn([ids](std::uint32_t v) { return ids[v]; });
  }
}

template <class T>
inline void put_le(char* dst, T v) {
  static_assert(std::is_trivially_copyable_v<T>);
  std::array<char, sizeof(T)> bytes;
  std::memcpy(bytes.data(), &v, sizeof(T));
  if constexpr (std::endian::native == std::endian::big) {
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(bytes[i], bytes[sizeof(T) - 1 - i]);
  }
  std::memcpy(dst, bytes.data(), sizeof(T));
}

/// Loads a `T` stored at `src` with the given byte order.
template <class T>
inline T get_bytes(const char* src, bool big_endian) {
  static_assert(std::is_trivially_copyable_v<T>);
  std::array<char, sizeof(T)> bytes;
  std::memcpy(bytes.data(), src, sizeof(T));
  if (big_endian != (std::endian::native == std::endian::big)) {
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(bytes[i], bytes[sizeof(T) - 1 - i]);
  }
  T v;
  std::memcpy(&v, bytes.data(), sizeof(T));
  return v;
}

/// Splits text into lines (LF or CRLF), counting them from 1.
class LineReader {
 public:
  explicit LineReader(std::string_view text) : text_(text) {}
  /// Next line without its terminator; false at the end of the text.
  bool next(std::string_view& line) {
    if (pos_ >= text_.size()) return false;
    std::size_t end = text_.find('\n', pos_);
    if (end == std::string_view::npos) end = text_.size();
    line = text_.substr(pos_, end - pos_);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos_ = end + 1;
    ++line_no_;
    return true;
  }
  [[nodiscard]] std::size_t line_number() const { return line_no_; }

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  std::size_t line_no_ = 0;
};

/// Whitespace-separated tokens of one line.
class Tokens {
 public:
  explicit Tokens(std::string_view line) : line_(line) {}
  bool next(std::string_view& token) {
    while (pos_ < line_.size() && is_space(line_[pos_])) ++pos_;
    if (pos_ >= line_.size()) return false;
    const std::size_t start = pos_;
    while (pos_ < line_.size() && !is_space(line_[pos_])) ++pos_;
    token = line_.substr(start, pos_ - start);
    return true;
  }
  /// The rest of the line after the current position, leading blanks removed.
  std::string_view rest() {
    while (pos_ < line_.size() && is_space(line_[pos_])) ++pos_;
    return line_.substr(pos_);
  }
  static bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f'; }

 private:
  std::string_view line_;
  std::size_t pos_ = 0;
};

/// Merges points by exact coordinate equality (-0 equals +0) into an indexed point list; an
/// open-addressing hash over flat arrays, because STL files of millions of triangles are common.
class PointMerger {
 public:
  PointMerger(std::vector<Point3>& points, std::size_t expected_points);
  /// Index of `p` in the point list, appending it if new.
  std::uint32_t insert(const Point3& p);

 private:
  void rehash(std::size_t capacity);
  static std::uint64_t hash(const Point3& p);

  std::vector<Point3>& points_;
  std::vector<std::uint32_t> slots_;  // point index + 1; 0 = empty
  std::size_t mask_ = 0;
};

/// Whitespace-separated tokens of a text, counting lines (ASCII PLY bodies, ASCII STL).
class LineTokens {
 public:
  explicit LineTokens(std::string_view text, std::size_t offset = 0, std::size_t line = 1)
      : text_(text), pos_(offset), line_(line) {}
  bool next(std::string_view& token) {
    while (pos_ < text_.size() && Tokens::is_space(text_[pos_])) {
      if (text_[pos_] == '\n') ++line_;
      ++pos_;
    }
    if (pos_ >= text_.size()) return false;
    const std::size_t start = pos_;
    while (pos_ < text_.size() && !Tokens::is_space(text_[pos_])) ++pos_;
    token = text_.substr(start, pos_ - start);
    return true;
  }
  /// Skips the rest of the current line.
  void skip_line() {
    while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
  }
  [[nodiscard]] std::size_t line() const { return line_; }

 private:
  std::string_view text_;
  std::size_t pos_;
  std::size_t line_;
};

}  // namespace snapmc::formats::detail
