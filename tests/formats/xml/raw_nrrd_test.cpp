// read_raw, read_nrrd, read_volume, parse_scalar_type.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <zlib.h>

#include <snapmc/formats/volume_io.hpp>

#include "../zlib_test_util.hpp"
#include "xml_test_util.hpp"

namespace fs = std::filesystem;
using namespace snapmc;
using namespace snapmc::formats;
using snapmc::test::bytes_of;
using snapmc::test::expect_format_error;
using snapmc::test::scratch_dir;
using snapmc::test::write_file;
using snapmc::test::gzip;

namespace {

template <class T>
std::string swapped_bytes(const std::vector<T>& v) {
  std::string s = bytes_of(v);
  for (std::size_t i = 0; i < s.size(); i += sizeof(T)) std::reverse(s.begin() + static_cast<long>(i), s.begin() + static_cast<long>(i + sizeof(T)));
  return s;
}

std::vector<std::uint16_t> ramp16(std::size_t n) {
  std::vector<std::uint16_t> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = static_cast<std::uint16_t>(i * 1031 + 7);
  return v;
}

}  // namespace

// ---------------------------------------------------------------------------- raw

TEST(Raw, GivenDimsAndTypeLittleAndBigEndian) {
  const auto dir = scratch_dir();
  const auto v = ramp16(4 * 3 * 2);
  write_file(dir / "le.raw", bytes_of(v));
  write_file(dir / "be.raw", swapped_bytes(v));
  RawOptions o;
  o.dims = std::array<std::int64_t, 3>{4, 3, 2};
  o.type = ScalarType::UInt16;
  o.spacing = {0.5, 1, 2};
  o.origin = {1, 2, 3};
  const Volume le = read_raw(dir / "le.raw", o);
  EXPECT_EQ(le.dims, (std::array<std::int64_t, 3>{4, 3, 2}));
  EXPECT_EQ(le.type(), ScalarType::UInt16);
  EXPECT_EQ(std::get<std::vector<std::uint16_t>>(le.values), v);
  EXPECT_EQ(le.spacing, (std::array<double, 3>{0.5, 1, 2}));
  EXPECT_EQ(le.origin, (std::array<double, 3>{1, 2, 3}));
  o.endian = Endian::Big;
  const Volume be = read_raw(dir / "be.raw", o);
  EXPECT_EQ(std::get<std::vector<std::uint16_t>>(be.values), v);
}

TEST(Raw, InferredFromFileNameAndHeaderSkip) {
  const auto dir = scratch_dir();
  std::vector<float> v(5 * 2 * 3);
  std::iota(v.begin(), v.end(), -3.5f);
  write_file(dir / "thing_5x2x3_float32.raw", bytes_of(v));
  const Volume a = read_volume(dir / "thing_5x2x3_float32.raw");
  EXPECT_EQ(a.dims, (std::array<std::int64_t, 3>{5, 2, 3}));
  ASSERT_EQ(a.type(), ScalarType::Float32);  // kept as float32, never widened
  EXPECT_EQ(std::get<std::vector<float>>(a.values), v);
  // uint8 must not be mistaken for int8 inside the name.
  write_file(dir / "b-2x2x2-uint8.raw", std::string(8, '\x05'));
  EXPECT_EQ(read_raw(dir / "b-2x2x2-uint8.raw", {}).type(), ScalarType::UInt8);
  RawOptions o;
  o.header_bytes = 3;
  write_file(dir / "h_2x2x1_int8.raw", std::string("HDR") + std::string("\x01\xff\x02\xfe", 4));
  const Volume h = read_raw(dir / "h_2x2x1_int8.raw", o);
  EXPECT_EQ(std::get<std::vector<std::int8_t>>(h.values), (std::vector<std::int8_t>{1, -1, 2, -2}));
}

TEST(Raw, BadInputs) {
  const auto dir = scratch_dir();
  write_file(dir / "t_4x4x4_uint16.raw", std::string(127, '\0'));
  expect_format_error([&] { (void)read_raw(dir / "t_4x4x4_uint16.raw", {}); },
                      {"t_4x4x4_uint16.raw", "expected 128 bytes", "127", "truncated"});
  write_file(dir / "o_4x4x4_uint16.raw", std::string(129, '\0'));
  expect_format_error([&] { (void)read_raw(dir / "o_4x4x4_uint16.raw", {}); },
                      {"o_4x4x4_uint16.raw", "expected 128 bytes", "129", "too large"});
  write_file(dir / "plain.raw", std::string(8, '\0'));
  expect_format_error([&] { (void)read_raw(dir / "plain.raw", {}); }, {"plain.raw", "dims"});
  RawOptions o;
  o.dims = std::array<std::int64_t, 3>{2, 2, 2};
  expect_format_error([&] { (void)read_raw(dir / "plain.raw", o); }, {"plain.raw", "type"});
  o.type = ScalarType::UInt8;
  o.dims = std::array<std::int64_t, 3>{2, 0, 4};
  expect_format_error([&] { (void)read_raw(dir / "plain.raw", o); }, {"plain.raw", "positive"});
  o.dims = std::array<std::int64_t, 3>{-2, -2, 2};
  expect_format_error([&] { (void)read_raw(dir / "plain.raw", o); }, {"plain.raw", "positive"});
  o.dims = std::array<std::int64_t, 3>{1LL << 40, 1LL << 40, 1LL << 40};
  expect_format_error([&] { (void)read_raw(dir / "plain.raw", o); }, {"plain.raw", "overflow"});
  expect_format_error([&] { (void)read_raw(dir / "missing_2x2x2_uint8.raw", {}); }, {"missing_2x2x2_uint8.raw"});
  expect_format_error([&] { (void)read_volume(dir / "plain.xyz"); }, {"plain.xyz", ".nrrd", ".vti"});
}

// ---------------------------------------------------------------------------- scalar names

TEST(ScalarTypeNames, AllNrrdSpellings) {
  const std::pair<const char*, ScalarType> cases[] = {
      {"signed char", ScalarType::Int8},   {"int8", ScalarType::Int8},          {"int8_t", ScalarType::Int8},
      {"uchar", ScalarType::UInt8},        {"unsigned char", ScalarType::UInt8}, {"uint8", ScalarType::UInt8},
      {"uint8_t", ScalarType::UInt8},      {"short", ScalarType::Int16},        {"short int", ScalarType::Int16},
      {"signed short", ScalarType::Int16}, {"signed short int", ScalarType::Int16}, {"int16", ScalarType::Int16},
      {"ushort", ScalarType::UInt16},      {"unsigned short", ScalarType::UInt16},
      {"unsigned short int", ScalarType::UInt16}, {"uint16_t", ScalarType::UInt16},
      {"int", ScalarType::Int32},          {"signed int", ScalarType::Int32},   {"int32", ScalarType::Int32},
      {"uint", ScalarType::UInt32},        {"unsigned int", ScalarType::UInt32}, {"uint32_t", ScalarType::UInt32},
      {"longlong", ScalarType::Int64},     {"long long", ScalarType::Int64},    {"long long int", ScalarType::Int64},
      {"signed long long", ScalarType::Int64}, {"signed long long int", ScalarType::Int64}, {"int64", ScalarType::Int64},
      {"ulonglong", ScalarType::UInt64},   {"unsigned long long", ScalarType::UInt64},
      {"unsigned long long int", ScalarType::UInt64}, {"uint64", ScalarType::UInt64},
      {"float", ScalarType::Float32},      {"float32", ScalarType::Float32},    {"double", ScalarType::Float64},
      {"float64", ScalarType::Float64},    {"Unsigned  Char", ScalarType::UInt8}};
  for (const auto& [name, t] : cases) {
    const auto got = parse_scalar_type(name);
    ASSERT_TRUE(got.has_value()) << name;
    EXPECT_EQ(*got, t) << name;
  }
  EXPECT_FALSE(parse_scalar_type("block").has_value());
  EXPECT_FALSE(parse_scalar_type("quad").has_value());
  EXPECT_FALSE(parse_scalar_type("").has_value());
}

// ---------------------------------------------------------------------------- NRRD

TEST(Nrrd, AttachedRawWithGeometry) {
  const auto dir = scratch_dir();
  const auto v = ramp16(3 * 4 * 5);
  write_file(dir / "a.nrrd", "NRRD0005\n# a comment\ntype: unsigned short\ndimension: 3\nsizes: 3 4 5\n"
                             "space: right-anterior-superior\nspace directions: (0.5,0,0) (0,2,0) (0,0,1.25)\n"
                             "space origin: (1,-2,3.5)\nkey:=value: ignored\nendian: big\nencoding: raw\n\n" +
                                 swapped_bytes(v));
  const Volume a = read_nrrd(dir / "a.nrrd");
  EXPECT_EQ(a.dims, (std::array<std::int64_t, 3>{3, 4, 5}));
  EXPECT_EQ(a.spacing, (std::array<double, 3>{0.5, 2, 1.25}));
  EXPECT_EQ(a.origin, (std::array<double, 3>{1, -2, 3.5}));
  EXPECT_EQ(std::get<std::vector<std::uint16_t>>(a.values), v);
}

TEST(Nrrd, DetachedRelativeDataFileSkipsAndGzip) {
  const auto dir = scratch_dir();
  fs::create_directories(dir / "sub");
  std::vector<std::int32_t> v(2 * 3 * 4);
  std::iota(v.begin(), v.end(), -10);
  write_file(dir / "sub" / "d.raw", bytes_of(v));
  write_file(dir / "sub" / "d.nhdr", "NRRD0004\ntype: int\ndimension: 3\nsizes: 2 3 4\nspacings: 1 2 3\n"
                                      "axis mins: -1 0 1\nendian: little\nencoding: raw\ndata file: d.raw\n");
  const Volume d = read_volume(dir / "sub" / "d.nhdr");
  EXPECT_EQ(std::get<std::vector<std::int32_t>>(d.values), v);
  EXPECT_EQ(d.spacing, (std::array<double, 3>{1, 2, 3}));
  EXPECT_EQ(d.origin, (std::array<double, 3>{-1, 0, 1}));

  // byte skip -1: the data is the end of the file, whatever precedes it.
  write_file(dir / "tail.bin", std::string(37, 'x') + bytes_of(v));
  write_file(dir / "tail.nhdr", "NRRD0004\ntype: int32\ndimension: 3\nsizes: 2 3 4\nendian: little\n"
                                "encoding: raw\nbyte skip: -1\ndata file: tail.bin\n");
  EXPECT_EQ(std::get<std::vector<std::int32_t>>(read_nrrd(dir / "tail.nhdr").values), v);

  // line skip then byte skip.
  write_file(dir / "ls.bin", "line one\nline two\nXY" + bytes_of(v));
  write_file(dir / "ls.nhdr", "NRRD0004\ntype: int32\ndimension: 3\nsizes: 2 3 4\nendian: little\n"
                              "encoding: raw\nline skip: 2\nbyte skip: 2\ndata file: ls.bin\n");
  EXPECT_EQ(std::get<std::vector<std::int32_t>>(read_nrrd(dir / "ls.nhdr").values), v);

  // gzip, attached and detached, and with a byte skip applied after decompression.
  write_file(dir / "g.nrrd", "NRRD0004\ntype: int32\ndimension: 3\nsizes: 2 3 4\nendian: little\nencoding: gzip\n\n" +
                                 gzip(bytes_of(v)));
  EXPECT_EQ(std::get<std::vector<std::int32_t>>(read_nrrd(dir / "g.nrrd").values), v);
  write_file(dir / "g.raw.gz", gzip("SKIP" + bytes_of(v)));
  write_file(dir / "g.nhdr", "NRRD0004\ntype: int32\ndimension: 3\nsizes: 2 3 4\nendian: little\nencoding: gz\n"
                             "byte skip: 4\ndata file: g.raw.gz\n");
  EXPECT_EQ(std::get<std::vector<std::int32_t>>(read_nrrd(dir / "g.nhdr").values), v);
}

TEST(Nrrd, FourDimensionalListPatternAsciiHexAndFlips) {
  const auto dir = scratch_dir();
  std::vector<std::uint8_t> v(2 * 2 * 3);
  std::iota(v.begin(), v.end(), 1);
  write_file(dir / "four.nrrd", "NRRD0004\ntype: uchar\ndimension: 4\nsizes: 1 2 2 3\nspacings: nan 1 1 2\n"
                                "encoding: raw\n\n" + bytes_of(v));
  const Volume f = read_nrrd(dir / "four.nrrd");
  EXPECT_EQ(f.dims, (std::array<std::int64_t, 3>{2, 2, 3}));
  EXPECT_EQ(f.spacing[2], 2.0);
  EXPECT_EQ(std::get<std::vector<std::uint8_t>>(f.values), v);

  for (int k = 0; k < 3; ++k) {
    std::string name = "s";
    name += std::to_string(k);
    name += ".raw";
    write_file(dir / name, bytes_of(v).substr(4 * static_cast<std::size_t>(k), 4));
  }
  write_file(dir / "list.nhdr", "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 3\nencoding: raw\n"
                                "data file: LIST\ns0.raw\ns1.raw\ns2.raw\n");
  EXPECT_EQ(std::get<std::vector<std::uint8_t>>(read_nrrd(dir / "list.nhdr").values), v);
  write_file(dir / "pat.nhdr", "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 3\nencoding: raw\n"
                               "data file: s%01d.raw 0 2 1 2\n");
  EXPECT_EQ(std::get<std::vector<std::uint8_t>>(read_nrrd(dir / "pat.nhdr").values), v);

  write_file(dir / "txt.nrrd", "NRRD0004\ntype: double\ndimension: 3\nsizes: 1 2 2\nencoding: ascii\n\n"
                               "1.5 -2\n3e2\n  4\n");
  EXPECT_EQ(std::get<std::vector<double>>(read_nrrd(dir / "txt.nrrd").values), (std::vector<double>{1.5, -2, 300, 4}));
  write_file(dir / "hex.nrrd", "NRRD0004\ntype: short\ndimension: 3\nsizes: 2 1 1\nendian: big\nencoding: hex\n\n"
                               "00 01\nFF fe\n");
  EXPECT_EQ(std::get<std::vector<std::int16_t>>(read_nrrd(dir / "hex.nrrd").values), (std::vector<std::int16_t>{1, -2}));

  // A negative direction (LPS files) is stored forwards from the far end.
  write_file(dir / "flip.nrrd", "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 3\n"
                                "space directions: (-1,0,0) (0,1,0) (0,0,2)\nspace origin: (10,0,0)\n"
                                "encoding: raw\n\n" + bytes_of(v));
  const Volume fl = read_nrrd(dir / "flip.nrrd");
  EXPECT_EQ(fl.origin[0], 9.0);
  EXPECT_EQ(fl.spacing[0], 1.0);
  const auto& fv = std::get<std::vector<std::uint8_t>>(fl.values);
  for (std::size_t i = 0; i < v.size(); i += 2) {
    EXPECT_EQ(fv[i], v[i + 1]);
    EXPECT_EQ(fv[i + 1], v[i]);
  }
}

TEST(Nrrd, BadInputsNameFileAndField) {
  const auto dir = scratch_dir();
  const std::string head = "NRRD0004\ndimension: 3\nsizes: 2 2 2\n";
  auto check = [&](const std::string& name, const std::string& text, std::initializer_list<std::string> parts) {
    write_file(dir / name, text);
    std::vector<std::string> all{name};
    all.insert(all.end(), parts.begin(), parts.end());
    try {
      (void)read_nrrd(dir / name);
      ADD_FAILURE() << name << ": no FormatError";
    } catch (const FormatError& e) {
      for (const auto& p : all) EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what() << " lacks " << p;
    }
  };
  const std::string eight(8, '\x01');
  check("notnrrd.nrrd", "P6\n2 2\n", {"NRRD000"});
  check("nosizes.nrrd", "NRRD0004\ntype: uint8\ndimension: 3\nencoding: raw\n\n" + eight, {"'sizes'", "missing"});
  check("notype.nrrd", head + "encoding: raw\n\n" + eight, {"'type'", "missing"});
  check("badtype.nrrd", head + "type: quaternion\nencoding: raw\n\n" + eight, {"'type'", "quaternion"});
  check("badenc.nrrd", head + "type: uint8\nencoding: bzip2\n\n" + eight, {"'encoding'", "bzip2"});
  check("badendian.nrrd", head + "type: short\nendian: middle\nencoding: raw\n\n" + eight + eight, {"'endian'", "middle"});
  check("trunc.nrrd", head + "type: uint8\nencoding: raw\n\n" + eight.substr(0, 5), {"sizes", "truncated", "8 bytes"});
  check("over.nrrd", head + "type: uint8\nencoding: raw\n\n" + eight + "x", {"sizes", "too large"});
  check("gzbad.nrrd", head + "type: uint8\nencoding: gzip\n\n" + std::string("\x1f\x8b\x08\x00garbagegarbage", 18),
        {"gzip"});
  const std::string gz = gzip(eight);
  std::string badcrc = gz;
  badcrc[badcrc.size() - 8] = static_cast<char>(badcrc[badcrc.size() - 8] ^ 0x5a);
  check("gzcrc.nrrd", head + "type: uint8\nencoding: gzip\n\n" + badcrc, {"'encoding'", "corrupt gzip"});
  check("gztrunc.nrrd", head + "type: uint8\nencoding: gzip\n\n" + gz.substr(0, gz.size() / 2), {"gzip"});
  check("gzshort.nrrd", head + "type: uint8\nencoding: gzip\n\n" + gzip(eight.substr(0, 4)), {"sizes", "4 of 8"});
  check("gzlong.nrrd", head + "type: uint8\nencoding: gzip\n\n" + gzip(eight + eight), {"sizes", "more than"});
  check("skew.nrrd", head + "type: uint8\nspace directions: (1,0.5,0) (0,1,0) (0,0,1)\nencoding: raw\n\n" + eight,
        {"'space directions'", "axis-aligned"});
  check("perm.nrrd", head + "type: uint8\nspace directions: (0,1,0) (1,0,0) (0,0,1)\nencoding: raw\n\n" + eight,
        {"'space directions'", "axis-aligned"});
  check("dim2.nrrd", "NRRD0004\ntype: uint8\ndimension: 2\nsizes: 2 2\nencoding: raw\n\n" + eight.substr(0, 4),
        {"'dimension'"});
  check("dim4.nrrd", "NRRD0004\ntype: uint8\ndimension: 4\nsizes: 3 2 2 2\nencoding: raw\n\n" + eight + eight + eight,
        {"'sizes'", "first axis"});
  check("neg.nrrd", "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 -2 2\nencoding: raw\n\n" + eight, {"'sizes'", "positive"});
  check("nonnum.nrrd", "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 two 2\nencoding: raw\n\n" + eight, {"'sizes'", "two"});
  check("ascii.nrrd", head + "type: float\nencoding: ascii\n\n1 2 3 x 5 6 7 8\n", {"'encoding'", "value 3"});
  check("nodata.nhdr", head + "type: uint8\nencoding: raw\n", {"data file"});
  check("missingdata.nhdr", head + "type: uint8\nencoding: raw\ndata file: nowhere.raw\n", {"'data file'", "nowhere.raw"});
  check("pattern.nhdr", head + "type: uint8\nencoding: raw\ndata file: s%s.raw 0 1 1\n", {"'data file'", "%d"});
  check("huge.nrrd", "NRRD0004\ntype: double\ndimension: 3\nsizes: 10000 10000 1000\nencoding: raw\n\n" + eight,
        {"'sizes'", "cannot fit"});
  check("hugegz.nrrd", "NRRD0004\ntype: double\ndimension: 3\nsizes: 10000 10000 1000\nencoding: gzip\n\n" + gz,
        {"'sizes'", "cannot fit"});
  check("badline.nrrd", head + "type uint8\n\n", {"line 4", "field: value"});
}

// ---------------------------------------------------------------------------- real volumes

namespace {

struct RealVolume {
  const char* nhdr;
  std::array<std::int64_t, 3> dims;
  ScalarType type;
  std::array<double, 3> spacing;
  std::array<double, 3> origin;
};

template <class T>
std::vector<T> plain_read(const fs::path& p) {
  const std::string bytes = snapmc::test::read_file(p);
  std::vector<T> v(bytes.size() / sizeof(T));
  std::memcpy(v.data(), bytes.data(), v.size() * sizeof(T));
  return v;
}

}  // namespace

TEST(Nrrd, AllSharedVolumes) {
  const fs::path root = fs::path(SNAPMC_SHARED_DATA) / "volumes";
  if (!fs::exists(root)) GTEST_SKIP() << "shared volumes missing: " << root;
  const RealVolume vols[] = {
      {"fuel/fuel_64x64x64_uint8.nhdr", {64, 64, 64}, ScalarType::UInt8, {1, 1, 1}, {0, 0, 0}},
      {"silicium/silicium_98x34x34_uint8.nhdr", {98, 34, 34}, ScalarType::UInt8, {1, 1, 1}, {0, 0, 0}},
      {"marschner_lobb/marschner_lobb_41x41x41_float32.nhdr", {41, 41, 41}, ScalarType::Float32, {0.05, 0.05, 0.05}, {-1, -1, -1}},
      {"marschner_lobb/marschner_lobb_41x41x41_uint8.nhdr", {41, 41, 41}, ScalarType::UInt8, {0.05, 0.05, 0.05}, {-1, -1, -1}},
      {"nucleon/nucleon_41x41x41_uint8.nhdr", {41, 41, 41}, ScalarType::UInt8, {1, 1, 1}, {0, 0, 0}},
      {"neghip/neghip_cropped_64x64x64_uint8.nhdr", {64, 64, 64}, ScalarType::UInt8, {1, 1, 1}, {1, 1, 1}},
      {"skull_cgal/skull_cgal_64x64x64_float32.nhdr", {64, 64, 64}, ScalarType::Float32, {3.94305, 3.94305, 3.65079}, {0, 0, 0}},
      {"hydrogen_orbital/hydrogen_orbital_64x64x64_float32.nhdr", {64, 64, 64}, ScalarType::Float32, {1, 1, 1}, {0, 0, 0}},
      {"headsq/headsq_64x64x93_int16.nhdr", {64, 64, 93}, ScalarType::Int16, {3.2, 3.2, 1.5}, {0, 0, 0}},
      {"aneurism/aneurism_256x256x256_uint8.nhdr", {256, 256, 256}, ScalarType::UInt8, {1, 1, 1}, {0, 0, 0}},
      {"bonsai/bonsai_256x256x256_uint8.nhdr", {256, 256, 256}, ScalarType::UInt8, {1, 1, 1}, {0, 0, 0}},
      {"engine/engine_256x256x128_uint8.nhdr", {256, 256, 128}, ScalarType::UInt8, {1, 1, 1}, {0, 0, 0}},
  };
  int read = 0;
  for (const auto& rv : vols) {
    const fs::path p = root / rv.nhdr;
    if (!fs::exists(p)) {
      std::cout << "[ SKIPPED  ] missing " << p << "\n";
      continue;
    }
    SCOPED_TRACE(rv.nhdr);
    const Volume v = read_volume(p);
    EXPECT_EQ(v.dims, rv.dims);
    ASSERT_EQ(v.type(), rv.type);
    for (int a = 0; a < 3; ++a) {
      EXPECT_DOUBLE_EQ(v.spacing[static_cast<std::size_t>(a)], rv.spacing[static_cast<std::size_t>(a)]);
      EXPECT_DOUBLE_EQ(v.origin[static_cast<std::size_t>(a)], rv.origin[static_cast<std::size_t>(a)]);
    }
    // The same bytes as a plain read of the raw file, and the same as read_raw from the name.
    fs::path raw = p;
    raw.replace_extension(".raw");
    const Volume r = read_volume(raw);
    EXPECT_EQ(r.values, v.values);
    std::visit(
        [&](const auto& vals) {
          using T = typename std::decay_t<decltype(vals)>::value_type;
          EXPECT_EQ(static_cast<std::int64_t>(vals.size()), v.num_points());
          EXPECT_EQ(vals, plain_read<T>(raw));
          const auto [mn, mx] = std::minmax_element(vals.begin(), vals.end());
          EXPECT_LT(*mn, *mx) << "a constant volume is not plausible";
          if constexpr (std::is_floating_point_v<T>) {
            for (T x : vals) ASSERT_TRUE(std::isfinite(x));
          }
        },
        v.values);
    ++read;
  }
  if (read == 0) GTEST_SKIP() << "no shared volume present";
}

TEST(Nrrd, TruncatedAndCorruptedHeadersThrowOnlyFormatError) {
  const auto dir = scratch_dir();
  const auto v = ramp16(3 * 4 * 5);
  const std::string good = "NRRD0005\ntype: unsigned short\ndimension: 3\nsizes: 3 4 5\n"
                           "space directions: (0.5,0,0) (0,2,0) (0,0,1.25)\nspace origin: (1,-2,3.5)\n"
                           "endian: big\nencoding: gzip\nbyte skip: 0\n\n" + gzip(bytes_of(v));
  int failures = 0;
  auto run = [&](const std::string& content, const std::string& what) {
    write_file(dir / "x.nrrd", content);
    try {
      (void)read_nrrd(dir / "x.nrrd");
    } catch (const FormatError&) {
    } catch (const std::exception& e) {
      if (++failures < 10) ADD_FAILURE() << what << ": non-FormatError exception: " << e.what();
    }
  };
  for (std::size_t cut = 0; cut < good.size(); cut += 3) run(good.substr(0, cut), "cut at " + std::to_string(cut));
  for (std::size_t at = 0; at < good.size(); ++at)
    for (char c : {'\0', '\n', '(', ')', ',', '-', '9', ' '}) {
      std::string t = good;
      t[at] = c;
      run(t, "byte " + std::to_string(at) + " set");
    }
  EXPECT_EQ(failures, 0);
}

// ---------------------------------------------------------------------------- read_volume field

TEST(ReadVolume, FieldOnRawOrNrrdIsAnErrorUnlessItNamesTheOneField) {
  const auto dir = scratch_dir();
  const auto v = ramp16(2 * 2 * 2);
  write_file(dir / "v_2x2x2_uint16.raw", bytes_of(v));
  expect_format_error([&] { (void)read_volume(dir / "v_2x2x2_uint16.raw", {}, "density"); },
                      {"v_2x2x2_uint16.raw", "'density'", "one unnamed scalar field"});
  write_file(dir / "plain.nrrd", "NRRD0004\ntype: uint16\ndimension: 3\nsizes: 2 2 2\nendian: little\nencoding: raw\n\n" +
                                     bytes_of(v));
  expect_format_error([&] { (void)read_volume(dir / "plain.nrrd", {}, "density"); },
                      {"plain.nrrd", "'density'", "one scalar field, unnamed"});
  write_file(dir / "named.nrrd", "NRRD0004\ntype: uint16\ncontent: temperature\ndimension: 3\nsizes: 2 2 2\n"
                                 "endian: little\nencoding: raw\n\n" + bytes_of(v));
  expect_format_error([&] { (void)read_volume(dir / "named.nrrd", {}, "density"); },
                      {"named.nrrd", "'density'", "content 'temperature'"});
  EXPECT_EQ(std::get<std::vector<std::uint16_t>>(read_volume(dir / "named.nrrd", {}, "temperature").values), v);
  EXPECT_EQ(std::get<std::vector<std::uint16_t>>(read_volume(dir / "plain.nrrd").values), v);
}
