#include "base64.hpp"

#include <algorithm>
#include <array>
#include <cstring>
#include <stdexcept>
#include <string>

namespace snapmc::formats::detail {

namespace {

constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

// -1: not base64; -2: whitespace (skipped); -3: padding.
constexpr std::array<std::int8_t, 256> make_table() {
  std::array<std::int8_t, 256> t{};
  for (auto& v : t) v = -1;
  for (int i = 0; i < 64; ++i) t[static_cast<unsigned char>(kAlphabet[i])] = static_cast<std::int8_t>(i);
  t[' '] = t['\n'] = t['\r'] = t['\t'] = t['\f'] = t['\v'] = -2;
  t['='] = -3;
  return t;
}
constexpr auto kTable = make_table();

}  // namespace

void base64_encode(const void* data, std::size_t size, std::string& out) {
  const auto* p = static_cast<const std::uint8_t*>(data);
  out.reserve(out.size() + (size + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 3 <= size; i += 3) {
    const std::uint32_t v = (std::uint32_t{p[i]} << 16) | (std::uint32_t{p[i + 1]} << 8) | p[i + 2];
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += kAlphabet[v & 63];
  }
  const std::size_t rest = size - i;
  if (rest > 0) {
    std::uint32_t v = std::uint32_t{p[i]} << 16;
    if (rest == 2) v |= std::uint32_t{p[i + 1]} << 8;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += rest == 2 ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
}

bool Base64Reader::refill() {
  int sextets[4];
  int got = 0;
  int pads = 0;
  while (got + pads < 4) {
    if (pos_ >= text_.size() || text_[pos_] == '<') break;
    const char c = text_[pos_];
    const std::int8_t v = kTable[static_cast<unsigned char>(c)];
    if (v == -2) {
      ++pos_;
      continue;
    }
    if (v == -1)
      throw std::invalid_argument("character '" + std::string(1, c) + "' at offset " + std::to_string(pos_) +
                                  " is not base64");
    if (v == -3) {
      if (got < 2) throw std::invalid_argument("misplaced '=' padding at offset " + std::to_string(pos_));
      ++pads;
    } else {
      if (pads > 0) throw std::invalid_argument("data after '=' padding at offset " + std::to_string(pos_));
      sextets[got++] = v;
    }
    ++pos_;
  }
  if (got + pads == 0) return false;
  if (got + pads < 4 && pads > 0)
    throw std::invalid_argument("incomplete padded quantum at offset " + std::to_string(pos_));
  if (got < 2) throw std::invalid_argument("base64 text ends inside a quantum");
  // An unpadded short final quantum (allowed by lenient writers) decodes the bytes it holds.
  std::uint32_t v = 0;
  for (int i = 0; i < got; ++i) v |= static_cast<std::uint32_t>(sextets[i]) << (18 - 6 * i);
  buf_[0] = static_cast<std::uint8_t>(v >> 16);
  buf_[1] = static_cast<std::uint8_t>(v >> 8);
  buf_[2] = static_cast<std::uint8_t>(v);
  buf_len_ = got - 1;
  buf_pos_ = 0;
  return true;
}

bool Base64Reader::read(void* out, std::size_t n) {
  auto* dst = static_cast<std::uint8_t*>(out);
  while (n > 0) {
    if (buf_pos_ == buf_len_) {
      // Fast path: whole quanta straight from the text without whitespace or padding.
      while (n >= 3 && pos_ + 4 <= text_.size()) {
        const std::int8_t a = kTable[static_cast<unsigned char>(text_[pos_])];
        const std::int8_t b = kTable[static_cast<unsigned char>(text_[pos_ + 1])];
        const std::int8_t c = kTable[static_cast<unsigned char>(text_[pos_ + 2])];
        const std::int8_t d = kTable[static_cast<unsigned char>(text_[pos_ + 3])];
        if ((a | b | c | d) < 0) break;
        const std::uint32_t v = (static_cast<std::uint32_t>(a) << 18) | (static_cast<std::uint32_t>(b) << 12) |
                                (static_cast<std::uint32_t>(c) << 6) | static_cast<std::uint32_t>(d);
        dst[0] = static_cast<std::uint8_t>(v >> 16);
        dst[1] = static_cast<std::uint8_t>(v >> 8);
        dst[2] = static_cast<std::uint8_t>(v);
        dst += 3;
        n -= 3;
        pos_ += 4;
      }
      if (n == 0) break;
      if (!refill()) return false;
      continue;
    }
    const std::size_t take = std::min<std::size_t>(n, static_cast<std::size_t>(buf_len_ - buf_pos_));
    std::memcpy(dst, buf_ + buf_pos_, take);
    buf_pos_ += static_cast<int>(take);
    dst += take;
    n -= take;
  }
  return true;
}

}  // namespace snapmc::formats::detail
