// VTK legacy STRUCTURED_POINTS reader: every data type in ASCII and BINARY (big-endian), field
// selection, geometry keywords, and bad inputs.

#include <gtest/gtest.h>

#include <charconv>
#include <cstdint>
#include <string>
#include <variant>
#include <vector>

#include <snapmc/formats/volume_io.hpp>

#include "legacy_test_util.hpp"

using namespace legacy_test;
using snapmc::ScalarType;
using snapmc::Volume;
using snapmc::formats::read_vtk_structured_points;

namespace {

std::string header(bool bin, const std::string& dims = "3 2 2") {
  return std::string("# vtk DataFile Version 3.0\nvolume\n") + (bin ? "BINARY" : "ASCII") +
         "\nDATASET STRUCTURED_POINTS\nDIMENSIONS " + dims + "\nSPACING 0.5 1 2\nORIGIN -1 0 10\n";
}

template <class T>
std::string values(bool bin, const std::vector<T>& v) {
  std::string s;
  if (bin) {
    for (auto x : v) put(s, x);
  } else {
    for (auto x : v) {
      char buf[64];
      const auto r = std::to_chars(buf, buf + sizeof buf, x);
      s.append(buf, r.ptr);
      s += ' ';
    }
  }
  return s + "\n";
}

template <class T>
std::vector<T> ramp(std::size_t n) {
  std::vector<T> v(n);
  for (std::size_t i = 0; i < n; ++i) {
    if constexpr (std::is_signed_v<T>) {
      v[i] = static_cast<T>(static_cast<int>(i) * 5 - 30);
    } else {
      v[i] = static_cast<T>(i * 7);
    }
  }
  return v;
}

template <class T>
void check_type(const char* name, ScalarType expected) {
  for (bool bin : {false, true}) {
    SCOPED_TRACE(std::string(name) + (bin ? " binary" : " ascii"));
    const auto v = ramp<T>(12);
    const std::string file = header(bin) + "POINT_DATA 12\nSCALARS density " + name + " 1\nLOOKUP_TABLE default\n" +
                             values(bin, v);
    const auto vol = read_vtk_structured_points(write_temp(std::string("sp_") + name + (bin ? "_b" : "_a") + ".vtk", file));
    EXPECT_EQ(vol.type(), expected);
    EXPECT_EQ(vol.dims, (std::array<std::int64_t, 3>{3, 2, 2}));
    EXPECT_EQ(vol.spacing, (std::array<double, 3>{0.5, 1, 2}));
    EXPECT_EQ(vol.origin, (std::array<double, 3>{-1, 0, 10}));
    EXPECT_EQ(vol.field_name, "density");
    ASSERT_TRUE(std::holds_alternative<std::vector<T>>(vol.values));
    EXPECT_EQ(std::get<std::vector<T>>(vol.values), v);
  }
}

}  // namespace

TEST(VtkStructuredPoints, EveryType) {
  check_type<std::int8_t>("char", ScalarType::Int8);
  check_type<std::uint8_t>("unsigned_char", ScalarType::UInt8);
  check_type<std::int16_t>("short", ScalarType::Int16);
  check_type<std::uint16_t>("unsigned_short", ScalarType::UInt16);
  check_type<std::int32_t>("int", ScalarType::Int32);
  check_type<std::uint32_t>("unsigned_int", ScalarType::UInt32);
  check_type<std::int64_t>("long", ScalarType::Int64);
  check_type<std::uint64_t>("unsigned_long", ScalarType::UInt64);
  check_type<std::int64_t>("vtktypeint64", ScalarType::Int64);
  check_type<std::uint64_t>("vtktypeuint64", ScalarType::UInt64);
  check_type<float>("float", ScalarType::Float32);
  check_type<double>("double", ScalarType::Float64);
}

TEST(VtkStructuredPoints, LargeIntegersAndBits) {
  // Values that do not survive a trip through float.
  std::vector<std::int64_t> big = {9007199254740993LL, -9007199254740993LL, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
  for (bool bin : {false, true}) {
    const auto vol = read_vtk_structured_points(write_temp(
        bin ? "sp_big_b.vtk" : "sp_big_a.vtk",
        header(bin) + "POINT_DATA 12\nSCALARS big vtktypeint64\nLOOKUP_TABLE default\n" + values(bin, big)));
    EXPECT_EQ(std::get<std::vector<std::int64_t>>(vol.values), big);
  }
  // Bit arrays (packed, most significant bit first) come out as uint8 0/1.
  std::string bits = header(true) + "POINT_DATA 12\nSCALARS mask bit\nLOOKUP_TABLE default\n";
  bits += std::string("\xA5\xF0", 2);
  bits += "\n";
  const auto vol = read_vtk_structured_points(write_temp("sp_bits.vtk", bits));
  EXPECT_EQ(std::get<std::vector<std::uint8_t>>(vol.values),
            (std::vector<std::uint8_t>{1, 0, 1, 0, 0, 1, 0, 1, 1, 1, 1, 1}));
}

TEST(VtkStructuredPoints, AspectRatioAndDefaults) {
  const std::string file =
      "# vtk DataFile Version 2.0\nold\nASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS 2 2 1\nASPECT_RATIO 3 4 5\n"
      "POINT_DATA 4\nSCALARS s float\nLOOKUP_TABLE default\n1 2 3 4\n";
  const auto vol = read_vtk_structured_points(write_temp("sp_aspect.vtk", file));
  EXPECT_EQ(vol.spacing, (std::array<double, 3>{3, 4, 5}));
  EXPECT_EQ(vol.origin, (std::array<double, 3>{0, 0, 0}));
  EXPECT_EQ(std::get<std::vector<float>>(vol.values), (std::vector<float>{1, 2, 3, 4}));
}

namespace {
// Arrays: VECTORS v (3 comps), SCALARS a (float), SCALARS b (short), FIELD: c (1 comp double),
// d (3 comps); a CELL_DATA scalar and a lookup table too.
std::string multi(bool bin) {
  std::string s = header(bin, "2 2 1");
  s += "CELL_DATA 1\nSCALARS cellvalue float\nLOOKUP_TABLE default\n" + values(bin, std::vector<float>{9});
  s += "POINT_DATA 4\nVECTORS v float\n" + values(bin, std::vector<float>(12, 1.0f));
  s += "SCALARS a float 1\nLOOKUP_TABLE t\n" + values(bin, std::vector<float>{1, 2, 3, 4});
  s += "METADATA\nCOMPONENT_NAMES\nfirst\n\n";
  s += "LOOKUP_TABLE t 1\n" + (bin ? values(bin, std::vector<std::uint8_t>{1, 2, 3, 4})
                                   : values(bin, std::vector<float>{0.1f, 0.2f, 0.3f, 0.4f}));
  s += "SCALARS b short 1\nLOOKUP_TABLE default\n" + values(bin, std::vector<std::int16_t>{-1, -2, -3, -4});
  s += "FIELD FieldData 2\nc 1 4 double\n" + values(bin, std::vector<double>{0.25, 0.5, 0.75, 1});
  s += "d 3 4 int\n" + values(bin, std::vector<std::int32_t>(12, 7));
  return s;
}
}  // namespace

TEST(VtkStructuredPoints, FieldSelection) {
  for (bool bin : {false, true}) {
    SCOPED_TRACE(bin ? "binary" : "ascii");
    const auto p = write_temp(bin ? "sp_multi_b.vtk" : "sp_multi_a.vtk", multi(bin));
    const auto a = read_vtk_structured_points(p);
    EXPECT_EQ(a.field_name, "a");
    EXPECT_EQ(std::get<std::vector<float>>(a.values), (std::vector<float>{1, 2, 3, 4}));
    const auto b = read_vtk_structured_points(p, "b");
    EXPECT_EQ(std::get<std::vector<std::int16_t>>(b.values), (std::vector<std::int16_t>{-1, -2, -3, -4}));
    const auto c = read_vtk_structured_points(p, "c");
    EXPECT_EQ(std::get<std::vector<double>>(c.values), (std::vector<double>{0.25, 0.5, 0.75, 1}));
    EXPECT_EQ(c.field_name, "c");
    expect_format_error([&] { (void)read_vtk_structured_points(p, "d"); }, {p.string(), "'d'", "3 components"});
    expect_format_error([&] { (void)read_vtk_structured_points(p, "v"); }, {"'v'", "3 components"});
    expect_format_error([&] { (void)read_vtk_structured_points(p, "zzz"); },
                        {p.string(), "POINT_DATA", "'zzz'", "a (SCALARS", "b (SCALARS", "c (FIELD", "d (FIELD",
                         "v (VECTORS"});
    expect_format_error([&] { (void)read_vtk_structured_points(p, "cellvalue"); }, {"'cellvalue'"});
  }
  // Only FIELD arrays: the first one-component array is the default.
  const std::string field_only = header(false, "2 1 1") + "POINT_DATA 2\nFIELD f 2\nvec 2 2 float\n1 2 3 4\n"
                                                          "s 1 2 unsigned_char\n5 6\n";
  const auto f = read_vtk_structured_points(write_temp("sp_fieldonly.vtk", field_only));
  EXPECT_EQ(f.field_name, "s");
  EXPECT_EQ(std::get<std::vector<std::uint8_t>>(f.values), (std::vector<std::uint8_t>{5, 6}));
}

TEST(VtkStructuredPoints, BadInputs) {
  const std::string good = header(false) + "POINT_DATA 12\nSCALARS s float\nLOOKUP_TABLE default\n" +
                           values(false, ramp<float>(12));
  ASSERT_NO_THROW((void)read_vtk_structured_points(write_temp("sp_good.vtk", good)));
  const auto bad = [](const std::string& name, const std::string& content, std::initializer_list<std::string_view> parts) {
    SCOPED_TRACE(name);
    const auto p = write_temp(name, content);
    expect_format_error([&] { (void)read_vtk_structured_points(p); }, {p.string()});
    expect_format_error([&] { (void)read_vtk_structured_points(p); }, parts);
  };
  const auto rep = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    s.replace(s.find(from), from.size(), to);
    return s;
  };
  bad("sp_b1.vtk", rep("POINT_DATA 12", "POINT_DATA 13"), {"POINT_DATA", "13", "12 points"});
  bad("sp_b2.vtk", rep("DIMENSIONS 3 2 2\n", ""), {"DIMENSIONS"});
  bad("sp_b3.vtk", good.substr(0, good.size() - 8), {"SCALARS"});
  bad("sp_b4.vtk", rep("SPACING 0.5 1 2", "SPACING 0.5 one 2"), {"SPACING", "'one'"});
  bad("sp_b5.vtk", rep("DIMENSIONS 3 2 2", "DIMENSIONS 3 -2 2"), {"DIMENSIONS", "'-2'"});
  bad("sp_b5b.vtk", rep("DIMENSIONS 3 2 2", "DIMENSIONS 2000000000 2000000000 2000000000"), {"DIMENSIONS", "too large"});
  bad("sp_b6.vtk", rep("STRUCTURED_POINTS", "RECTILINEAR_GRID"), {"STRUCTURED_POINTS", "'RECTILINEAR_GRID'"});
  bad("sp_b7.vtk", rep("SCALARS s float", "SCALARS s quaternion"), {"SCALARS", "'quaternion'"});
  bad("sp_b8.vtk", rep("DIMENSIONS 3 2 2", "DIMENSIONS 3 2 2\nEXTENT 1"), {"unknown keyword", "'EXTENT'"});
  bad("sp_b9.vtk", header(false) + "POINT_DATA 12\n", {"no one-component point array", "none"});
  bad("sp_b10.vtk", rep("0 5 10", "0 5 1O"), {"SCALARS", "'1O'"});
  // Binary: data shorter than announced.
  const std::string bin = header(true) + "POINT_DATA 12\nSCALARS s double\nLOOKUP_TABLE default\n" +
                          values(true, ramp<double>(12));
  ASSERT_NO_THROW((void)read_vtk_structured_points(write_temp("sp_goodbin.vtk", bin)));
  bad("sp_b11.vtk", bin.substr(0, bin.size() - 20), {"SCALARS", "12 float64 values", "truncated"});
  // Binary: a wrong type name makes the sizes disagree (reads past the data into nothing).
  std::string wrong = bin;
  wrong.replace(wrong.find("SCALARS s double"), 16, "SCALARS s float ");
  const auto vol = [&] {
    try {
      return read_vtk_structured_points(write_temp("sp_b12.vtk", wrong));
    } catch (const snapmc::formats::FormatError& e) {
      // Either the leftover bytes are not a keyword (the usual case) ...
      EXPECT_NE(std::string(e.what()).find("sp_b12.vtk"), std::string::npos);
      return Volume{};
    }
  }();
  (void)vol;
}
