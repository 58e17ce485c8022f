#pragma once
// Helpers of the formats_stream tests: small volumes written by hand in every format and
// encoding (so each test knows exactly what the bytes are), and the one check every format
// must pass: any forward chunking of read_planes gives the bytes of read_volume.

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <string>
#include <unistd.h>
#include <vector>
#include <zlib.h>

#include <snapmc/formats/volume_io.hpp>
#include <snapmc/formats/volume_stream.hpp>

#include "../zlib_test_util.hpp"

namespace snapmc::test {

namespace fs = std::filesystem;

inline fs::path scratch_dir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = std::string(info->test_suite_name()) + "_" + info->name();
  for (char& c : name)
    if (c == '/') c = '_';
  auto dir = fs::temp_directory_path() / ("snapmc_formats_stream_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

inline void write_file(const fs::path& p, const std::string& bytes) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  ASSERT_TRUE(out.good()) << p;
}

inline std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// `n` values of type `t`, varied (negative and fractional where the type allows), stored in
/// big- or little-endian order.
inline std::string values_bytes(ScalarType t, std::size_t n, bool big, unsigned seed) {
  const int size = scalar_type_size(t);
  std::string out(n * static_cast<std::size_t>(size), '\0');
  std::mt19937 rng(seed);
  for (std::size_t i = 0; i < n; ++i) {
    const double x = static_cast<double>(static_cast<int>(rng() % 60000) - 30000) + static_cast<double>(rng() % 4) * 0.25;
    unsigned char b[8];
    switch (t) {
      case ScalarType::Int8: { auto v = static_cast<std::int8_t>(static_cast<int>(x) % 128); std::memcpy(b, &v, 1); break; }
      case ScalarType::UInt8: { auto v = static_cast<std::uint8_t>(static_cast<int>(x) & 255); std::memcpy(b, &v, 1); break; }
      case ScalarType::Int16: { auto v = static_cast<std::int16_t>(x); std::memcpy(b, &v, 2); break; }
      case ScalarType::UInt16: { auto v = static_cast<std::uint16_t>(static_cast<int>(x) + 30000); std::memcpy(b, &v, 2); break; }
      case ScalarType::Int32: { auto v = static_cast<std::int32_t>(x * 70000); std::memcpy(b, &v, 4); break; }
      case ScalarType::UInt32: { auto v = static_cast<std::uint32_t>(x + 30000) * 3u; std::memcpy(b, &v, 4); break; }
      case ScalarType::Int64: { auto v = static_cast<std::int64_t>(x) * 1000000007LL; std::memcpy(b, &v, 8); break; }
      case ScalarType::UInt64: { auto v = static_cast<std::uint64_t>(x + 30000) << 33; std::memcpy(b, &v, 8); break; }
      case ScalarType::Float32: { auto v = static_cast<float>(x / 7.0); std::memcpy(b, &v, 4); break; }
      case ScalarType::Float64: { auto v = x / 7.0; std::memcpy(b, &v, 8); break; }
    }
    if (big) std::reverse(b, b + size);  // the test machine is little-endian (checked below)
    std::memcpy(out.data() + i * static_cast<std::size_t>(size), b, static_cast<std::size_t>(size));
  }
  return out;
}


/// A header word of a VTK XML binary array.
inline std::string header_word(std::uint64_t v, bool u64, bool big) {
  std::string s(u64 ? 8 : 4, '\0');
  for (std::size_t i = 0; i < s.size(); ++i) {
    const std::size_t shift = 8 * (big ? s.size() - 1 - i : i);
    s[i] = static_cast<char>((v >> shift) & 0xff);
  }
  return s;
}

/// The bytes of read_volume's values.
inline std::string volume_bytes(const Volume& v) {
  return std::visit(
      [](const auto& a) {
        return std::string(reinterpret_cast<const char*>(a.data()), a.size() * sizeof(a[0]));
      },
      v.values);
}

/// Reads every plane of `s` (or the ranges `chunks`) and returns them concatenated.
inline std::string read_all(PlaneSource& s, std::int64_t chunk = 1) {
  std::string out;
  const std::int64_t nz = s.info().dims[2], pb = s.info().plane_bytes();
  for (std::int64_t k = 0; k < nz; k += chunk) {
    const std::int64_t k1 = std::min(nz, k + chunk);
    std::vector<std::byte> buf(static_cast<std::size_t>((k1 - k) * pb));
    s.read_planes(k, k1, buf);
    out.append(reinterpret_cast<const char*>(buf.data()), buf.size());
  }
  return out;
}

/// The stream's info equals read_volume's geometry, and any forward chunking (whole volume, one
/// plane at a time, then `random_runs` random runs with uneven chunks and forward skips, some
/// stopping early) gives exactly read_volume's bytes. Returns the number of planes compared.
inline std::int64_t expect_streams_like_read_volume(const fs::path& p, const formats::RawOptions& raw = {},
                                                    const std::string& field = {}, int random_runs = 30) {
  const Volume v = formats::read_volume(p, raw, field);
  const std::string ref = volume_bytes(v);
  std::int64_t compared = 0;
  std::mt19937 rng(static_cast<unsigned>(std::hash<std::string>{}(p.filename().string() + field)));
  for (int run = 0; run < random_runs + 2; ++run) {
    const auto s = formats::open_volume_stream(p, raw, field);
    const VolumeInfo& in = s->info();
    EXPECT_EQ(in.dims, v.dims) << p;
    EXPECT_EQ(in.spacing, v.spacing) << p;
    EXPECT_EQ(in.origin, v.origin) << p;
    EXPECT_EQ(in.type, v.type()) << p;
    EXPECT_EQ(in.field_name, v.field_name) << p;
    const std::int64_t nz = in.dims[2], pb = in.plane_bytes();
    const std::int64_t stop = run < 2 || rng() % 4 != 0 ? nz : static_cast<std::int64_t>(rng() % static_cast<unsigned>(nz + 1));
    std::int64_t k = 0;
    while (k < stop) {
      if (run >= 2 && rng() % 4 == 0) k = std::min(stop, k + 1 + static_cast<std::int64_t>(rng() % 3));  // skip
      std::int64_t len = run == 0 ? nz : run == 1 ? 1 : 1 + static_cast<std::int64_t>(rng() % std::max<std::int64_t>(1, nz / 2));
      len = std::min(len, stop - k);
      std::vector<std::byte> buf(static_cast<std::size_t>(len * pb), std::byte{0xAB});
      s->read_planes(k, k + len, buf);
      const bool same = std::memcmp(buf.data(), ref.data() + k * pb, buf.size()) == 0;
      EXPECT_TRUE(same) << p << " field '" << field << "' run " << run << ": planes " << k << ".." << k + len - 1
                        << " differ from read_volume";
      if (!same) return compared;
      compared += len;
      k += len;
    }
  }
  return compared;
}

/// Runs `f`, expects an exception of type E whose message contains every one of `parts`.
template <class E = formats::FormatError>
void expect_error(const std::function<void()>& f, std::initializer_list<std::string> parts) {
  try {
    f();
    ADD_FAILURE() << "no exception thrown";
  } catch (const E& e) {
    const std::string msg = e.what();
    for (const auto& p : parts) EXPECT_NE(msg.find(p), std::string::npos) << "message lacks '" << p << "': " << msg;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception type: " << e.what();
  }
}

// ---- writers ---------------------------------------------------------------------------------

inline constexpr std::array<std::int64_t, 3> kDims{7, 5, 9};
inline constexpr std::size_t kPoints = 7 * 5 * 9;

/// A NRRD header (ends with the blank line when `attached`).
inline std::string nrrd_header(ScalarType t, const std::string& encoding, bool big, const std::string& extra,
                               bool attached) {
  std::string h = "NRRD0004\n# stream test\ntype: " + std::string(scalar_type_name(t)) +
                  "\ndimension: 3\nsizes: 7 5 9\nspacings: 0.5 1 2\nencoding: " + encoding + "\n";
  if (scalar_type_size(t) > 1) h += std::string("endian: ") + (big ? "big" : "little") + "\n";
  h += extra;
  if (attached) h += "\n";
  return h;
}

inline std::string vtk_type(ScalarType t) {
  constexpr const char* names[] = {"char", "unsigned_char", "short", "unsigned_short", "int", "unsigned_int",
                                   "long", "unsigned_long", "float", "double"};
  return names[static_cast<int>(t)];
}

/// A BINARY STRUCTURED_POINTS file: a FIELD (3-component 'vel', 1-component 'ids'), then
/// SCALARS 'dens' of type t, then SCALARS 'other' (int16), a CELL_DATA array after them.
inline std::string vtk_structured_points(ScalarType t) {
  std::string s = "# vtk DataFile Version 3.0\nstream test\nBINARY\nDATASET STRUCTURED_POINTS\nDIMENSIONS 7 5 9\n"
                  "SPACING 0.5 1 2\nORIGIN 1 -2 3\nPOINT_DATA 315\nFIELD fd 2\nvel 3 315 float\n";
  s += values_bytes(ScalarType::Float32, 3 * kPoints, true, 1) + "\nids 1 315 int\n";
  s += values_bytes(ScalarType::Int32, kPoints, true, 2) + "\nSCALARS dens " + vtk_type(t) + " 1\nLOOKUP_TABLE default\n";
  s += values_bytes(t, kPoints, true, 3) + "\nSCALARS other short\nLOOKUP_TABLE default\n";
  s += values_bytes(ScalarType::Int16, kPoints, true, 4) + "\nCELL_DATA 192\nSCALARS c float\nLOOKUP_TABLE default\n";
  s += values_bytes(ScalarType::Float32, 192, true, 5) + "\n";
  return s;
}

inline std::string vti_type(ScalarType t) {
  constexpr const char* names[] = {"Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32",
                                   "Int64", "UInt64", "Float32", "Float64"};
  return names[static_cast<int>(t)];
}

/// One VTK XML binary array block: size word and data, or the zlib block layout.
inline std::string vti_block(const std::string& data, bool zlib, std::size_t block, bool u64, bool big) {
  if (!zlib) return header_word(data.size(), u64, big) + data;
  const std::size_t nblocks = (data.size() + block - 1) / block;
  std::string head = header_word(nblocks, u64, big) + header_word(block, u64, big) +
                     header_word(data.size() % block, u64, big);
  std::string body;
  for (std::size_t b = 0; b < nblocks; ++b) {
    const std::string c = zlib_stream(data.substr(b * block, block));
    head += header_word(c.size(), u64, big);
    body += c;
  }
  return head + body;
}

/// Standard base64, padded.
inline std::string base64(const std::string& in) {
  static constexpr char k[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (std::size_t i = 0; i < in.size(); i += 3) {
    const std::size_t n = std::min<std::size_t>(3, in.size() - i);
    std::uint32_t v = 0;
    for (std::size_t j = 0; j < 3; ++j)
      v = v << 8 | (j < n ? static_cast<unsigned char>(in[i + j]) : 0u);
    for (std::size_t j = 0; j < 4; ++j) out += j <= n ? k[(v >> (18 - 6 * j)) & 63] : '=';
  }
  return out;
}

/// vti_block as VTK encodes it in base64: one run uncompressed; header and blocks as two runs
/// when compressed.
inline std::string vti_block_base64(const std::string& data, bool zlib, std::size_t block, bool u64, bool big) {
  const std::string raw = vti_block(data, zlib, block, u64, big);
  if (!zlib) return base64(raw);
  const std::size_t nblocks = (data.size() + block - 1) / block;
  const std::size_t head = (3 + nblocks) * (u64 ? 8 : 4);
  return base64(raw.substr(0, head)) + base64(raw.substr(head));
}

/// A VTI with appended raw (or base64) data: a 3-component Float32 'vec' first, then 'b' of type t.
inline std::string vti_appended(ScalarType t, bool zlib, bool u64, bool big, std::size_t block = 64,
                                bool b64 = false) {
  const auto encode = b64 ? vti_block_base64 : vti_block;
  const std::string a0 = encode(values_bytes(ScalarType::Float32, 3 * kPoints, big, 6), zlib, block, u64, big);
  const std::string a1 = encode(values_bytes(t, kPoints, big, 7), zlib, block, u64, big);
  std::string s = std::string("<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\" version=\"1.0\" byte_order=\"") +
                  (big ? "BigEndian" : "LittleEndian") + "\" header_type=\"" + (u64 ? "UInt64" : "UInt32") + "\"" +
                  (zlib ? " compressor=\"vtkZLibDataCompressor\"" : "") + ">\n" +
                  "  <ImageData WholeExtent=\"1 7 0 4 2 10\" Origin=\"0.5 -1 2\" Spacing=\"0.1 0.2 0.3\">\n"
                  "    <Piece Extent=\"1 7 0 4 2 10\">\n      <PointData Scalars=\"b\">\n"
                  "        <DataArray type=\"Float32\" Name=\"vec\" NumberOfComponents=\"3\" format=\"appended\" "
                  "offset=\"0\"/>\n        <DataArray type=\"" + vti_type(t) + "\" Name=\"b\" format=\"appended\" offset=\"" +
                  std::to_string(a0.size()) + "\"/>\n      </PointData>\n    </Piece>\n  </ImageData>\n"
                  "  <AppendedData encoding=\"" + (b64 ? "base64" : "raw") + "\">\n   _";
  return s + a0 + a1 + "\n  </AppendedData>\n</VTKFile>\n";
}

}  // namespace snapmc::test
