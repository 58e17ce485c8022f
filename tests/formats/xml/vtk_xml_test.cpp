// read_vti and read_vtu: VTK-written reference files, our own files in every encoding, bad input.

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <numeric>
#include <zlib.h>

#include <snapmc/formats/unstructured_io.hpp>
#include <snapmc/formats/volume_io.hpp>

#include "detail/base64.hpp"
#include "xml_test_util.hpp"

namespace fs = std::filesystem;
using namespace snapmc;
using namespace snapmc::formats;
using snapmc::test::expect_format_error;
using snapmc::test::scratch_dir;
using snapmc::test::write_file;

namespace {

const fs::path kData = fs::path(SNAPMC_TEST_DATA) / "formats_xml";

// ------------------------------------------------------------------ VTK-written ImageData files

// The reference image (tests/data/formats_xml/vti_*.vti, written by VTK 9.1):
// extent 2..6 x 0..3 x 1..3, Origin (0.5,-1,2), Spacing (0.1,0.2,0.3); density (Int16), grad
// (3 x Float64), temp (Float32, the Scalars attribute).
std::int16_t density(int i, int j, int k) { return static_cast<std::int16_t>(i * 7 - j * 13 + k * 101 - 200); }
float temp(int i, int j, int k) { return static_cast<float>(0.5 * i + 0.25 * j * k); }

}  // namespace

class VtkWrittenVti : public ::testing::TestWithParam<const char*> {};

TEST_P(VtkWrittenVti, GeometryDefaultFieldAndNamedField) {
  const fs::path p = kData / GetParam();
  const Volume v = read_volume(p);
  EXPECT_EQ(v.dims, (std::array<std::int64_t, 3>{5, 4, 3}));
  EXPECT_NEAR(v.origin[0], 0.5 + 2 * 0.1, 1e-12);
  EXPECT_NEAR(v.origin[1], -1.0, 1e-12);
  EXPECT_NEAR(v.origin[2], 2.0 + 0.3, 1e-12);
  EXPECT_NEAR(v.spacing[0], 0.1, 1e-15);
  EXPECT_NEAR(v.spacing[1], 0.2, 1e-15);
  EXPECT_NEAR(v.spacing[2], 0.3, 1e-15);
  EXPECT_EQ(v.field_name, "temp");
  ASSERT_EQ(v.type(), ScalarType::Float32);
  const auto& t = std::get<std::vector<float>>(v.values);
  const Volume d = read_vti(p, "density");
  ASSERT_EQ(d.type(), ScalarType::Int16);
  const auto& dv = std::get<std::vector<std::int16_t>>(d.values);
  for (int k = 0; k < 3; ++k)
    for (int j = 0; j < 4; ++j)
      for (int i = 0; i < 5; ++i) {
        const std::size_t id = static_cast<std::size_t>(i + 5 * (j + 4 * k));
        EXPECT_EQ(t[id], temp(i + 2, j, k + 1));
        EXPECT_EQ(dv[id], density(i + 2, j, k + 1));
      }
  expect_format_error([&] { (void)read_vti(p, "grad"); }, {GetParam(), "'grad'", "3 components"});
  expect_format_error([&] { (void)read_vti(p, "nope"); }, {GetParam(), "'nope'", "density"});
}

INSTANTIATE_TEST_SUITE_P(AllEncodings, VtkWrittenVti,
                         ::testing::Values("vti_ascii.vti", "vti_binary_u32.vti", "vti_binary_u64_zlib.vti",
                                           "vti_appended_raw_u64.vti", "vti_appended_b64_zlib_u32.vti",
                                           "vti_appended_raw_zlib_be.vti", "vti_appended_raw_be_u32.vti"));

// ------------------------------------------------------------------ our own encoder for tests

namespace {

enum class Mode { Ascii, Inline, AppendedRaw, AppendedB64 };

struct Encoding {
  Mode mode = Mode::Inline;
  bool header64 = false;
  bool zlib = false;
  bool big = false;
  std::size_t block = 16;  // tiny blocks: several per array
  std::string label() const {
    const char* m[] = {"ascii", "inline", "appraw", "appb64"};
    return std::string(m[static_cast<int>(mode)]) + (header64 ? "_u64" : "_u32") + (zlib ? "_zlib" : "") +
           (big ? "_be" : "_le");
  }
};

std::string swap_elements(std::string s, std::size_t size) {
  for (std::size_t i = 0; i + size <= s.size(); i += size)
    std::reverse(s.begin() + static_cast<long>(i), s.begin() + static_cast<long>(i + size));
  return s;
}

std::string header_word(std::uint64_t v, const Encoding& e) {
  std::string s;
  if (e.header64) s.assign(reinterpret_cast<const char*>(&v), 8);
  else {
    const auto w = static_cast<std::uint32_t>(v);
    s.assign(reinterpret_cast<const char*>(&w), 4);
  }
  return e.big ? swap_elements(s, s.size()) : s;
}

std::string b64(const std::string& s) {
  std::string out;
  snapmc::formats::detail::base64_encode(s.data(), s.size(), out);
  return out;
}

// The bytes of one array as stored (header + data), and as base64 text when asked: compressed
// arrays encode header and blocks as separate runs, the way VTK does.
std::string payload(const std::string& native, std::size_t elem, const Encoding& e, bool base64) {
  const std::string data = e.big ? swap_elements(native, elem) : native;
  if (!e.zlib) {
    const std::string all = header_word(data.size(), e) + data;
    return base64 ? b64(all) : all;
  }
  std::string head, blocks;
  const std::size_t nb = (data.size() + e.block - 1) / e.block;
  head = header_word(nb, e) + header_word(e.block, e) + header_word(data.size() % e.block, e);
  for (std::size_t b = 0; b < nb; ++b) {
    const std::string part = data.substr(b * e.block, e.block);
    uLongf n = compressBound(static_cast<uLong>(part.size()));
    std::string c(n, '\0');
    EXPECT_EQ(compress(reinterpret_cast<Bytef*>(c.data()), &n, reinterpret_cast<const Bytef*>(part.data()),
                       static_cast<uLong>(part.size())), Z_OK);
    c.resize(n);
    head += header_word(c.size(), e);
    blocks += c;
  }
  return base64 ? b64(head) + b64(blocks) : head + blocks;
}

struct ArraySpec {
  std::string type, name;
  int components = 1;
  std::string native;  // values in machine order
  std::string ascii;   // the same values as text
  std::size_t elem = 1;
};

template <class T>
ArraySpec make_array(const char* type, const char* name, const std::vector<T>& v, int comps = 1) {
  ArraySpec a{type, name, comps, std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T)), "", sizeof(T)};
  for (const T& x : v) a.ascii += std::to_string(+x) + " ";
  return a;
}

struct Doc {
  std::string body, appended;
};

std::string data_array(const ArraySpec& a, const Encoding& e, Doc& doc) {
  std::string s = "<DataArray type=\"" + a.type + "\" Name=\"" + a.name + "\" NumberOfComponents=\"" +
                  std::to_string(a.components) + "\"";
  switch (e.mode) {
    case Mode::Ascii: return s + " format=\"ascii\">\n" + a.ascii + "\n</DataArray>\n";
    case Mode::Inline: return s + " format=\"binary\">\n  " + payload(a.native, a.elem, e, true) + "\n</DataArray>\n";
    case Mode::AppendedRaw:
    case Mode::AppendedB64: {
      s += " format=\"appended\" offset=\"" + std::to_string(doc.appended.size()) + "\"/>\n";
      doc.appended += payload(a.native, a.elem, e, e.mode == Mode::AppendedB64);
      return s;
    }
  }
  return s;
}

std::string vtk_file(const std::string& type, const std::string& inner, const Encoding& e, const Doc& doc) {
  std::string s = "<?xml version=\"1.0\"?>\n<VTKFile type=\"" + type + "\" version=\"1.0\" byte_order=\"" +
                  (e.big ? "BigEndian" : "LittleEndian") + "\" header_type=\"" + (e.header64 ? "UInt64" : "UInt32") +
                  "\"" + (e.zlib ? " compressor=\"vtkZLibDataCompressor\"" : "") + ">\n" + inner;
  if (e.mode == Mode::AppendedRaw || e.mode == Mode::AppendedB64)
    s += std::string("<AppendedData encoding=\"") + (e.mode == Mode::AppendedRaw ? "raw" : "base64") + "\">\n   _" +
         doc.appended + "\n</AppendedData>\n";
  return s + "</VTKFile>\n";
}

std::string vti_text(const std::vector<ArraySpec>& arrays, const Encoding& e, const std::string& scalars,
                     const std::string& extent = "0 3 0 2 0 1", const std::string& extra_attrs = "") {
  Doc doc;
  std::string inner = "<ImageData WholeExtent=\"" + extent + "\" Origin=\"1 2 3\" Spacing=\"0.5 0.25 2\"" + extra_attrs +
                      ">\n<Piece Extent=\"" + extent + "\">\n<PointData Scalars=\"" + scalars + "\">\n";
  for (const auto& a : arrays) inner += data_array(a, e, doc);
  inner += "</PointData>\n</Piece>\n</ImageData>\n";
  return vtk_file("ImageData", inner, e, doc);
}

std::vector<Encoding> all_encodings() {
  std::vector<Encoding> out;
  for (Mode m : {Mode::Ascii, Mode::Inline, Mode::AppendedRaw, Mode::AppendedB64})
    for (bool h64 : {false, true})
      for (bool z : {false, true})
        for (bool big : {false, true}) {
          if (m == Mode::Ascii && (h64 || z || big)) continue;  // header, compression, order do not apply
          out.push_back(Encoding{m, h64, z, big, 16});
        }
  return out;
}

template <class T>
std::vector<T> values_of(std::size_t n) {
  std::vector<T> v(n);
  for (std::size_t i = 0; i < n; ++i) {
    if constexpr (std::is_signed_v<T>) v[i] = static_cast<T>(static_cast<long long>(i) * 3 - 5);
    else v[i] = static_cast<T>(i * 3 + 1);
  }
  if constexpr (std::is_floating_point_v<T>) v[1] = static_cast<T>(0.375);
  return v;
}

}  // namespace

TEST(VtiEncodings, EveryEncodingEveryTypeKeepsItsType) {
  const auto dir = scratch_dir();
  const std::size_t n = 4 * 3 * 2;
  const std::vector<ArraySpec> arrays = {
      make_array("Int8", "i8", values_of<std::int8_t>(n)),       make_array("UInt8", "u8", values_of<std::uint8_t>(n)),
      make_array("Int16", "i16", values_of<std::int16_t>(n)),    make_array("UInt16", "u16", values_of<std::uint16_t>(n)),
      make_array("Int32", "i32", values_of<std::int32_t>(n)),    make_array("UInt32", "u32", values_of<std::uint32_t>(n)),
      make_array("Int64", "i64", values_of<std::int64_t>(n)),    make_array("UInt64", "u64", values_of<std::uint64_t>(n)),
      make_array("Float32", "f32", values_of<float>(n)),         make_array("Float64", "f64", values_of<double>(n)),
      make_array("Float64", "vec", values_of<double>(n * 3), 3)};
  for (const Encoding& e : all_encodings()) {
    SCOPED_TRACE(e.label());
    const fs::path p = dir / (e.label() + ".vti");
    write_file(p, vti_text(arrays, e, "u16"));
    const Volume d = read_vti(p);
    EXPECT_EQ(d.field_name, "u16");
    EXPECT_EQ(d.dims, (std::array<std::int64_t, 3>{4, 3, 2}));
    EXPECT_EQ(d.origin, (std::array<double, 3>{1, 2, 3}));
    EXPECT_EQ(d.spacing, (std::array<double, 3>{0.5, 0.25, 2}));
    EXPECT_EQ(std::get<std::vector<std::uint16_t>>(d.values), values_of<std::uint16_t>(n));
    EXPECT_EQ(std::get<std::vector<std::int8_t>>(read_vti(p, "i8").values), values_of<std::int8_t>(n));
    EXPECT_EQ(std::get<std::vector<std::uint8_t>>(read_vti(p, "u8").values), values_of<std::uint8_t>(n));
    EXPECT_EQ(std::get<std::vector<std::int16_t>>(read_vti(p, "i16").values), values_of<std::int16_t>(n));
    EXPECT_EQ(std::get<std::vector<std::int32_t>>(read_vti(p, "i32").values), values_of<std::int32_t>(n));
    EXPECT_EQ(std::get<std::vector<std::uint32_t>>(read_vti(p, "u32").values), values_of<std::uint32_t>(n));
    EXPECT_EQ(std::get<std::vector<std::int64_t>>(read_vti(p, "i64").values), values_of<std::int64_t>(n));
    EXPECT_EQ(std::get<std::vector<std::uint64_t>>(read_vti(p, "u64").values), values_of<std::uint64_t>(n));
    EXPECT_EQ(std::get<std::vector<float>>(read_vti(p, "f32").values), values_of<float>(n));
    EXPECT_EQ(std::get<std::vector<double>>(read_vti(p, "f64").values), values_of<double>(n));
  }
}

TEST(VtiEncodings, DefaultIsFirstScalarArrayWithoutScalarsAttribute) {
  const auto dir = scratch_dir();
  const std::size_t n = 24;
  const std::vector<ArraySpec> arrays = {make_array("Float64", "vec", values_of<double>(n * 3), 3),
                                         make_array("Int32", "first", values_of<std::int32_t>(n))};
  write_file(dir / "d.vti", vti_text(arrays, Encoding{}, ""));
  EXPECT_EQ(read_vti(dir / "d.vti").field_name, "first");
}

TEST(VtiBadInput, EachNamesFileAndField) {
  const auto dir = scratch_dir();
  const std::size_t n = 24;
  const auto good = make_array("Int16", "v", values_of<std::int16_t>(n));
  auto check = [&](const std::string& name, const std::string& text, std::initializer_list<std::string> parts) {
    SCOPED_TRACE(name);
    write_file(dir / name, text);
    std::vector<std::string> all{name};
    try {
      (void)read_vti(dir / name);
      ADD_FAILURE() << "no FormatError";
    } catch (const FormatError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(name), std::string::npos) << msg;
      for (const auto& p : parts) EXPECT_NE(msg.find(p), std::string::npos) << msg << " lacks " << p;
    }
  };
  Encoding asc{Mode::Ascii};
  Encoding inl{Mode::Inline};
  Encoding app{Mode::AppendedRaw, true};
  Encoding zl{Mode::Inline, false, true};

  auto short_ascii = good;
  short_ascii.ascii = "1 2 3";
  check("few.vti", vti_text({short_ascii}, asc, "v"), {"'v'", "ends after 3 values", "expected 24"});
  auto nonnum = good;
  nonnum.ascii.replace(0, 1, "x");
  check("nonnum.vti", vti_text({nonnum}, asc, "v"), {"'v'", "value 0", "'x", "not a valid Int16"});
  auto toomany = good;
  toomany.ascii += " 7";
  check("many.vti", vti_text({toomany}, asc, "v"), {"'v'", "more than"});
  auto range = good;
  range.ascii.replace(0, 2, "99999");
  check("range.vti", vti_text({range}, asc, "v"), {"'v'", "99999"});

  std::string badb64 = vti_text({good}, inl, "v");
  badb64.replace(badb64.find("format=\"binary\">\n  ") + 22, 1, "*");
  check("b64.vti", badb64, {"'v'", "base64"});
  auto wrong_count = good;
  wrong_count.native.resize(wrong_count.native.size() - 2);
  check("count.vti", vti_text({wrong_count}, inl, "v"), {"'v'", "23 values, expected 24"});
  check("count_zlib.vti", vti_text({wrong_count}, zl, "v"), {"'v'", "23 values, expected 24"});

  std::string trunc = vti_text({good}, app, "v");
  trunc = trunc.substr(0, trunc.find("\n   _") + 4 + 20);  // the appended data is cut off
  check("trunc.vti", trunc, {"'v'", "shorter"});

  std::string badz = vti_text({good}, Encoding{Mode::AppendedRaw, false, true}, "v");
  const std::size_t u = badz.find("\n   _") + 4;
  badz[u + 1 + 4 * 6 + 3] = static_cast<char>(badz[u + 1 + 4 * 6 + 3] ^ 0x55);  // inside the first block's stream
  check("zlib.vti", badz, {"'v'", "zlib block"});

  check("nopd.vti",
        vtk_file("ImageData", "<ImageData WholeExtent=\"0 3 0 2 0 1\">\n<Piece Extent=\"0 3 0 2 0 1\">\n</Piece>\n</ImageData>\n", inl, {}),
        {"Piece 0", "PointData"});
  check("huge.vti", vti_text({good}, asc, "v", "0 9999 0 9999 0 999"), {"'v'", "ends after 24 values"});
  check("hugebin.vti", vti_text({good}, inl, "v", "0 9999 0 9999 0 999"), {"'v'", "expected 100000000000"});
  check("noarray.vti", vti_text({}, inl, ""), {"PointData", "no scalar"});
  auto badtype = good;
  badtype.type = "Quad128";
  check("type.vti", vti_text({badtype}, inl, "v"), {"'v'", "Quad128"});
  check("dir.vti", vti_text({good}, inl, "v", "0 3 0 2 0 1", " Direction=\"0 1 0 1 0 0 0 0 1\""), {"Direction", "identity"});
  check("extent.vti", vti_text({good}, inl, "v", "0 3 0 x 0 1"), {"WholeExtent", "'x'"});
  check("extent5.vti", vti_text({good}, inl, "v", "0 3 0 2 0"), {"WholeExtent", "expected 6"});
  std::string notxml = vti_text({good}, asc, "v");
  notxml.erase(notxml.find("</PointData>"), 12);
  check("xml.vti", notxml, {"XML"});
  check("kind.vti", "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\"></VTKFile>\n", {"PolyData", "ImageData"});
  std::string order = vti_text({good}, inl, "v");
  order.replace(order.find("LittleEndian"), 12, "MiddleEndian");
  check("order.vti", order, {"byte_order", "MiddleEndian"});
  std::string comp = vti_text({good}, zl, "v");
  comp.replace(comp.find("vtkZLibDataCompressor"), 21, "vtkLZ4DataCompressor");
  check("lz4.vti", comp, {"compressor", "vtkLZ4DataCompressor"});
  expect_format_error([&] { (void)read_vti(dir / "absent.vti"); }, {"absent.vti", "cannot open"});
}

// ------------------------------------------------------------------ UnstructuredGrid

class VtkWrittenVtu : public ::testing::TestWithParam<const char*> {};

TEST_P(VtkWrittenVtu, CellsConvertedToReferenceOrder) {
  const UnstructuredGrid g = read_vtu(kData / GetParam());
  ASSERT_EQ(g.num_points(), 44u);
  ASSERT_EQ(g.num_cells(), 8u);
  EXPECT_EQ(g.cell_types, (std::vector<std::uint8_t>{12, 12, 10, 13, 14, 10, 42, 5}));
  EXPECT_EQ(g.offsets, (std::vector<std::int64_t>{0, 8, 16, 20, 26, 31, 35, 43, 46}));
  const std::vector<std::int64_t> conn = {
      0,  1,  3,  2,  4,  5,  7,  6,            // VTK hexahedron -> bit order
      8,  9,  10, 11, 12, 13, 14, 15,           // voxel: already bit order
      16, 17, 18, 19,                           // tetra
      20, 21, 22, 23, 24, 25,                   // wedge
      26, 27, 28, 29, 30,                       // pyramid
      31, 32, 33, 34,                           // quadratic tetra: corners only
      0,  1,  2,  3,  4,  5,  6,  7,            // polyhedron point list
      41, 42, 43};                              // triangle, kept
  EXPECT_EQ(g.connectivity, conn);
  EXPECT_EQ(g.face_offsets, (std::vector<std::int64_t>{-1, -1, -1, -1, -1, -1, 0, -1}));
  EXPECT_EQ(g.faces, (std::vector<std::int64_t>{6, 4, 0, 3, 2, 1, 4, 4, 5, 6, 7, 4, 0, 1, 5, 4, 4, 1,
                                                2, 6, 5, 4, 2, 3, 7, 6, 4, 3, 0, 4, 7}));
  // The converted hexahedron really is in bit order: vertex i at (i&1, i>>1&1, i>>2&1).
  for (int i = 0; i < 8; ++i) {
    const auto& p = g.points[static_cast<std::size_t>(g.connectivity[static_cast<std::size_t>(i)])];
    EXPECT_EQ(p, (std::array<double, 3>{double(i & 1), double((i >> 1) & 1), double((i >> 2) & 1)}));
  }
  ASSERT_EQ(g.point_fields.size(), 2u);
  EXPECT_EQ(g.point_fields[0].name, "f");
  EXPECT_EQ(g.point_fields[0].components, 1);
  EXPECT_EQ(g.point_fields[1].name, "vec");
  EXPECT_EQ(g.point_fields[1].components, 3);
  for (std::size_t i = 0; i < g.num_points(); ++i) {
    const auto& p = g.points[i];
    EXPECT_DOUBLE_EQ(g.point_fields[0].values[i], p[0] + 2 * p[1] + 3 * p[2]);
    EXPECT_FLOAT_EQ(static_cast<float>(g.point_fields[1].values[3 * i + 2]), static_cast<float>(p[2]));
  }
  EXPECT_NE(std::find(g.other_arrays.begin(), g.other_arrays.end(), "cid"), g.other_arrays.end());
}

INSTANTIATE_TEST_SUITE_P(AllEncodings, VtkWrittenVtu,
                         ::testing::Values("vtu_ascii.vtu", "vtu_binary_zlib_i32.vtu", "vtu_appended_raw_i64.vtu"));

TEST(VtuShared, GmshMeshesAndTetrahedron) {
  const fs::path root = fs::path(SNAPMC_SHARED_DATA) / "meshes";
  struct M {
    const char* file;
    std::size_t cells, points;
    std::vector<std::string> fields;
  };
  const M meshes[] = {{"gmsh/sphere.vtu", 20375, 4096, {"radius", "tangle", "gyroid"}},
                      {"gmsh/box.vtu", 10356, 2314, {"radius", "tangle", "gyroid"}},
                      {"gmsh/hex_pyr_tet.vtu", 747, 368, {"radius", "tangle", "gyroid"}},
                      {"gmsh/wedges.vtu", 2420, 1562, {"radius", "tangle", "gyroid"}},
                      {"vtk-data/Tetrahedron.vtu", 96, 35, {"DistanceToCenter", "Polynomial"}}};
  int read = 0;
  for (const auto& m : meshes) {
    const fs::path p = root / m.file;
    if (!fs::exists(p)) {
      std::cout << "[ SKIPPED  ] missing " << p << "\n";
      continue;
    }
    SCOPED_TRACE(m.file);
    const UnstructuredGrid g = read_vtu(p);
    EXPECT_EQ(g.num_cells(), m.cells);
    EXPECT_EQ(g.num_points(), m.points);
    ASSERT_EQ(g.point_fields.size(), m.fields.size());
    for (std::size_t i = 0; i < m.fields.size(); ++i) {
      EXPECT_EQ(g.point_fields[i].name, m.fields[i]);
      EXPECT_EQ(g.point_fields[i].values.size(), g.num_points());
    }
    EXPECT_EQ(g.offsets.size(), g.num_cells() + 1);
    EXPECT_EQ(static_cast<std::size_t>(g.offsets.back()), g.connectivity.size());
    for (std::int64_t id : g.connectivity) ASSERT_TRUE(id >= 0 && id < static_cast<std::int64_t>(g.num_points()));
    std::size_t hex = 0, pyr = 0, tet = 0, wedge = 0;
    for (auto t : g.cell_types) {
      hex += t == 12;
      pyr += t == 14;
      tet += t == 10;
      wedge += t == 13;
    }
    if (std::string(m.file) == "gmsh/hex_pyr_tet.vtu") {
      EXPECT_EQ(hex, 125u);
      EXPECT_EQ(pyr, 25u);
      EXPECT_EQ(tet, 597u);
    }
    if (std::string(m.file) == "gmsh/wedges.vtu") {
      EXPECT_EQ(wedge, 2420u);
    }
    if (m.fields[0] == "radius") {
      // radius is the distance to the bounding-box centre.
      std::array<double, 3> lo = g.points[0], hi = g.points[0];
      for (const auto& q : g.points)
        for (int a = 0; a < 3; ++a) {
          lo[static_cast<std::size_t>(a)] = std::min(lo[static_cast<std::size_t>(a)], q[static_cast<std::size_t>(a)]);
          hi[static_cast<std::size_t>(a)] = std::max(hi[static_cast<std::size_t>(a)], q[static_cast<std::size_t>(a)]);
        }
      double worst = 0;
      for (std::size_t i = 0; i < g.num_points(); ++i) {
        double d2 = 0;
        for (int a = 0; a < 3; ++a) {
          const double c = 0.5 * (lo[static_cast<std::size_t>(a)] + hi[static_cast<std::size_t>(a)]);
          d2 += (g.points[i][static_cast<std::size_t>(a)] - c) * (g.points[i][static_cast<std::size_t>(a)] - c);
        }
        worst = std::max(worst, std::abs(std::sqrt(d2) - g.point_fields[0].values[i]));
      }
      EXPECT_LT(worst, 1e-6);
    }
    if (hex > 0) {
      // Bit-order hexahedra: corners 0,1,3,2 go round the bottom face, so edges 0-1 and 2-3 are parallel.
      for (std::size_t c = 0; c < g.num_cells(); ++c) {
        if (g.cell_types[c] != 12) continue;
        const auto* v = &g.connectivity[static_cast<std::size_t>(g.offsets[c])];
        auto P = [&](int i) { return g.points[static_cast<std::size_t>(v[i])]; };
        double dot = 0;
        for (int a = 0; a < 3; ++a)
          dot += (P(1)[static_cast<std::size_t>(a)] - P(0)[static_cast<std::size_t>(a)]) *
                 (P(3)[static_cast<std::size_t>(a)] - P(2)[static_cast<std::size_t>(a)]);
        EXPECT_GT(dot, 0) << "hexahedron " << c << " is not in bit order";
      }
    }
    ++read;
  }
  if (read == 0) GTEST_SKIP() << "no shared meshes present under " << root;
}

namespace {

struct VtuParts {
  std::string np = "5", nc = "2";
  std::string points = "0 0 0  1 0 0  0 1 0  0 0 1  1 1 1";
  std::string conn = "0 1 2 3  1 2 3 4", offs = "4 8", types = "10 10";
  std::string conn_type = "Int64";
  std::string point_data = "<DataArray type=\"Float32\" Name=\"s\" format=\"ascii\">1 2 3 4 5</DataArray>";
  std::string extra_cells;
};

std::string vtu_text(const VtuParts& p) {
  return "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\">\n<UnstructuredGrid>\n"
         "<Piece NumberOfPoints=\"" + p.np + "\" NumberOfCells=\"" + p.nc + "\">\n<PointData>" + p.point_data +
         "</PointData>\n<Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">" + p.points +
         "</DataArray></Points>\n<Cells>\n<DataArray type=\"" + p.conn_type + "\" Name=\"connectivity\" format=\"ascii\">" +
         p.conn + "</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">" + p.offs +
         "</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">" + p.types + "</DataArray>\n" +
         p.extra_cells + "</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n";
}

}  // namespace

TEST(VtuBadInput, EachNamesFileAndArray) {
  const auto dir = scratch_dir();
  write_file(dir / "ok.vtu", vtu_text({}));
  const UnstructuredGrid ok = read_vtu(dir / "ok.vtu");
  EXPECT_EQ(ok.num_cells(), 2u);
  EXPECT_EQ(ok.point_fields.at(0).values, (std::vector<double>{1, 2, 3, 4, 5}));
  EXPECT_TRUE(ok.face_offsets.empty());

  auto check = [&](const std::string& name, const VtuParts& parts, std::initializer_list<std::string> want) {
    SCOPED_TRACE(name);
    write_file(dir / name, vtu_text(parts));
    try {
      (void)read_vtu(dir / name);
      ADD_FAILURE() << "no FormatError";
    } catch (const FormatError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(name), std::string::npos) << msg;
      for (const auto& w : want) EXPECT_NE(msg.find(w), std::string::npos) << msg << " lacks " << w;
    }
  };
  VtuParts p;
  p.conn = "0 1 2 3  1 2 3 5";
  check("id.vtu", p, {"'connectivity'", "id 5", "out of range"});
  p = {};
  p.conn = "0 1 2 3  1 2 3 -1";
  check("negid.vtu", p, {"'connectivity'", "-1"});
  p = {};
  p.offs = "4 3";
  check("offs.vtu", p, {"'offsets'", "decreasing"});
  p = {};
  p.offs = "4";
  check("offscount.vtu", p, {"'offsets'", "expected NumberOfCells=2"});
  p = {};
  p.types = "10";
  check("types.vtu", p, {"'types'", "expected 2"});
  p = {};
  p.np = "6";
  check("np.vtu", p, {"Points", "expected 18"});
  p = {};
  p.offs = "4 7";
  check("cellsize.vtu", p, {"cell 1", "3 points, expected 4"});
  p = {};
  p.offs = "4 12";
  check("offsbeyond.vtu", p, {"'offsets'", "beyond"});
  p = {};
  p.conn = "0 1 2 3  1 2 3 4 4";
  p.offs = "4 8";
  check("connlong.vtu", p, {"'connectivity'", "9 ids"});
  p = {};
  p.conn = "0 1 2 3  1 2 3.5 4";
  check("connfloat.vtu", p, {"'connectivity'", "3.5"});
  p = {};
  p.conn_type = "Float32";
  check("conntype.vtu", p, {"'connectivity'", "integer"});
  p = {};
  p.points = "0 0 0  1 0 0  0 1 0  0 0 one  1 1 1";
  check("points.vtu", p, {"Points", "'one'"});
  p = {};
  p.point_data = "<DataArray type=\"Float32\" Name=\"s\" format=\"ascii\">1 2 3 4</DataArray>";
  check("field.vtu", p, {"PointData", "'s'", "expected 5"});
  p = {};
  p.types = "10 42";
  check("poly.vtu", p, {"polyhedron", "'faces'"});
  p = {};
  p.types = "10 42";
  p.extra_cells = "<DataArray type=\"Int64\" Name=\"faces\" format=\"ascii\">4 3 1 2 3 3 1 2 4 3 2 3 4 3 1 3 9</DataArray>"
                  "<DataArray type=\"Int64\" Name=\"faceoffsets\" format=\"ascii\">-1 17</DataArray>";
  check("polyid.vtu", p, {"'faces'", "point id 9"});
  p.extra_cells = "<DataArray type=\"Int64\" Name=\"faces\" format=\"ascii\">4 3 1 2 3 3 1 2 4 3 2 3 4 3 1 3 4</DataArray>"
                  "<DataArray type=\"Int64\" Name=\"faceoffsets\" format=\"ascii\">-1 17</DataArray>";
  write_file(dir / "polyok.vtu", vtu_text(p));
  const UnstructuredGrid pg = read_vtu(dir / "polyok.vtu");
  EXPECT_EQ(pg.face_offsets, (std::vector<std::int64_t>{-1, 0}));
  EXPECT_EQ(pg.faces.size(), 17u);
  // VTK 9.4's shared-face polyhedron layout gives the same face stream.
  auto layout94 = [](const std::string& p2f) {
    return "<DataArray type=\"Int64\" Name=\"face_connectivity\" format=\"ascii\">1 2 3 1 2 4 2 3 4 1 3 4</DataArray>"
           "<DataArray type=\"Int64\" Name=\"face_offsets\" format=\"ascii\">3 6 9 12</DataArray>"
           "<DataArray type=\"Int64\" Name=\"polyhedron_to_faces\" format=\"ascii\">" + p2f + "</DataArray>"
           "<DataArray type=\"Int64\" Name=\"polyhedron_offsets\" format=\"ascii\">0 4</DataArray>";
  };
  p.extra_cells = layout94("0 1 2 3");
  write_file(dir / "poly94.vtu", vtu_text(p));
  const UnstructuredGrid pg94 = read_vtu(dir / "poly94.vtu");
  EXPECT_EQ(pg94.face_offsets, (std::vector<std::int64_t>{-1, 0}));
  EXPECT_EQ(pg94.faces, (std::vector<std::int64_t>{4, 3, 1, 2, 3, 3, 1, 2, 4, 3, 2, 3, 4, 3, 1, 3, 4}));
  EXPECT_EQ(pg94.faces, pg.faces);
  p.extra_cells = layout94("0 1 2 7");
  check("poly94bad.vtu", p, {"'polyhedron_to_faces'", "face id 7"});
  p = {};
  p.conn = "";
  p.offs = "";
  p.types = "";
  p.nc = "0";
  write_file(dir / "nocells.vtu", vtu_text(p));
  EXPECT_EQ(read_vtu(dir / "nocells.vtu").num_cells(), 0u);
  std::string missing = vtu_text({});
  missing.erase(missing.find("<DataArray type=\"Int64\" Name=\"connectivity\""),
                missing.find("<DataArray type=\"Int64\" Name=\"offsets\"") -
                    missing.find("<DataArray type=\"Int64\" Name=\"connectivity\""));
  write_file(dir / "noconn.vtu", missing);
  expect_format_error([&] { (void)read_vtu(dir / "noconn.vtu"); }, {"noconn.vtu", "'connectivity'", "missing"});
}

// Every prefix and many single-byte corruptions of the reference files: a reader either succeeds
// or throws FormatError — never crashes, never throws anything else.
TEST(XmlRobustness, TruncatedAndCorruptedFilesThrowOnlyFormatError) {
  const auto dir = scratch_dir();
  const char* files[] = {"vti_ascii.vti", "vti_binary_u64_zlib.vti", "vti_appended_b64_zlib_u32.vti",
                         "vti_appended_raw_zlib_be.vti", "vtu_ascii.vtu", "vtu_binary_zlib_i32.vtu",
                         "vtu_appended_raw_i64.vtu"};
  int failures = 0;
  for (const char* name : files) {
    const std::string text = snapmc::test::read_file(kData / name);
    const bool vti = std::string(name).ends_with(".vti");
    const fs::path p = dir / (vti ? "x.vti" : "x.vtu");
    auto run = [&](const std::string& content, const std::string& what) {
      write_file(p, content);
      try {
        if (vti) (void)read_vti(p);
        else (void)read_vtu(p);
      } catch (const FormatError&) {
      } catch (const std::exception& e) {
        if (++failures < 10) ADD_FAILURE() << name << " " << what << ": non-FormatError exception: " << e.what();
      }
    };
    for (std::size_t cut = 0; cut < text.size(); cut += 7) run(text.substr(0, cut), "cut at " + std::to_string(cut));
    for (std::size_t at = 0; at < text.size(); at += 5) {
      std::string t = text;
      t[at] = static_cast<char>(t[at] ^ 0x21);
      run(t, "byte " + std::to_string(at) + " changed");
    }
  }
  EXPECT_EQ(failures, 0);
}
