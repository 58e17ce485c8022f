#pragma once
// Base64 (RFC 4648, standard alphabet) for VTK XML data arrays.
//
// The decoder is a *stream*: VTK encodes a compressed array's header and its data as two separate
// base64 runs (each padded on its own), while an uncompressed array is one run. Reading n bytes at
// a time, skipping whitespace and starting a new quantum after '=' padding, decodes both layouts.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace snapmc::formats::detail {

/// Appends the base64 encoding of `data` (padded) to `out`.
void base64_encode(const void* data, std::size_t size, std::string& out);

class Base64Reader {
 public:
  /// `text` is decoded from its start; decoding stops at the end of `text` or at a '<'.
  explicit Base64Reader(std::string_view text) : text_(text) {}

  /// Decodes exactly `n` bytes into `out`; returns false (and leaves the reader in an unspecified
  /// state) if the text ends first. Throws std::invalid_argument on a character that is not base64.
  bool read(void* out, std::size_t n);

  /// Characters consumed so far.
  [[nodiscard]] std::size_t position() const { return pos_; }

 private:
  bool refill();  // decodes the next quantum into buf_

  std::string_view text_;
  std::size_t pos_ = 0;
  std::uint8_t buf_[3] = {0, 0, 0};
  int buf_len_ = 0;
  int buf_pos_ = 0;
};

}  // namespace snapmc::formats::detail
