#pragma once
// zlib helpers the formats tests share: gzip and zlib streams of test data, written by zlib
// itself so the readers are checked against the reference implementation.

#include <gtest/gtest.h>

#include <string>
#include <zlib.h>

namespace snapmc::test {

inline std::string deflate_bytes(const std::string& data, int window_bits) {
  z_stream zs{};
  EXPECT_EQ(deflateInit2(&zs, 6, Z_DEFLATED, window_bits, 8, Z_DEFAULT_STRATEGY), Z_OK);
  std::string out(deflateBound(&zs, static_cast<uLong>(data.size())) + 64, '\0');
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
  zs.avail_in = static_cast<uInt>(data.size());
  zs.next_out = reinterpret_cast<Bytef*>(out.data());
  zs.avail_out = static_cast<uInt>(out.size());
  EXPECT_EQ(deflate(&zs, Z_FINISH), Z_STREAM_END);
  out.resize(zs.total_out);
  deflateEnd(&zs);
  return out;
}
inline std::string gzip(const std::string& data) { return deflate_bytes(data, 15 + 16); }
inline std::string zlib_stream(const std::string& data) { return deflate_bytes(data, 15); }

}  // namespace snapmc::test
