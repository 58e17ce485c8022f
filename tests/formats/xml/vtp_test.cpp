// write_vtp / read_vtp: round trips (binary and ascii), VTK-written files, bad input.

#include <gtest/gtest.h>

#include "detail/vtp.hpp"
#include "xml_test_util.hpp"

namespace fs = std::filesystem;
using namespace snapmc;
using snapmc::formats::FormatError;
using snapmc::formats::detail::read_vtp;
using snapmc::formats::detail::write_vtp;
using snapmc::test::expect_format_error;
using snapmc::test::scratch_dir;
using snapmc::test::write_file;

namespace {

SurfaceMesh tetra_surface(bool normals) {
  SurfaceMesh m;
  m.points = {{0, 0, 0}, {1.0 / 3.0, 0, 0}, {0, 1e-300, 0}, {0, 0, -7.25e12}};
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}};
  if (normals) m.normals = {{0, 0, -1}, {0.1f, 0.2f, 0.3f}, {-1, 0, 0}, {0.5f, 0.5f, 0.70710678f}};
  return m;
}

}  // namespace

TEST(Vtp, RoundTripBinaryAndAsciiExact) {
  const auto dir = scratch_dir();
  for (bool ascii : {false, true})
    for (bool normals : {false, true}) {
      SCOPED_TRACE(std::string(ascii ? "ascii" : "binary") + (normals ? "+normals" : ""));
      const SurfaceMesh m = tetra_surface(normals);
      const fs::path p = dir / (std::string(ascii ? "a" : "b") + (normals ? "n" : "") + ".vtp");
      write_vtp(p, m, ascii);
      const std::string text = snapmc::test::read_file(p);
      EXPECT_NE(text.find(ascii ? "format=\"ascii\"" : "format=\"binary\""), std::string::npos);
      EXPECT_NE(text.find("header_type=\"UInt64\""), std::string::npos);
      const SurfaceMesh r = read_vtp(p);
      EXPECT_EQ(r.points, m.points);
      EXPECT_EQ(r.triangles, m.triangles);
      EXPECT_EQ(r.normals, m.normals);
      // No temporary left beside the target.
      for (const auto& e : fs::directory_iterator(dir))
        EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
    }
}

TEST(Vtp, EmptyMesh) {
  const auto dir = scratch_dir();
  write_vtp(dir / "e.vtp", SurfaceMesh{}, false);
  const SurfaceMesh r = read_vtp(dir / "e.vtp");
  EXPECT_TRUE(r.points.empty());
  EXPECT_TRUE(r.triangles.empty());
}

TEST(Vtp, VtkWrittenPolygonsAndStrips) {
  for (const char* name : {"vtp_vtk_ascii.vtp", "vtp_vtk_appended_zlib.vtp"}) {
    SCOPED_TRACE(name);
    const SurfaceMesh m = read_vtp(fs::path(SNAPMC_TEST_DATA) / "formats_xml" / name);
    ASSERT_EQ(m.points.size(), 7u);
    EXPECT_EQ(m.points[4], (Point3{2, 0.5, 0}));
    // triangle, quad (fan: 2 triangles), strip of 4 points (2 triangles, orientation kept); line ignored.
    const std::vector<std::array<std::uint32_t, 3>> tris = {{0, 1, 2}, {1, 4, 3}, {1, 3, 2}, {4, 5, 3}, {3, 5, 6}};
    EXPECT_EQ(m.triangles, tris);
    ASSERT_EQ(m.normals.size(), 7u);
    EXPECT_EQ(m.normals[6], (std::array<float, 3>{0, 0, 1}));
    // All triangles face +z like the normals: the strip's odd triangle was flipped.
    int positive = 0;
    for (const auto& t : m.triangles) {
      const auto& a = m.points[t[0]];
      const auto& b = m.points[t[1]];
      const auto& c = m.points[t[2]];
      const double area2 = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
      EXPECT_GE(area2, 0);  // the strip's first triangle is degenerate (collinear points)
      positive += area2 > 0;
    }
    EXPECT_EQ(positive, 4);
  }
}

TEST(Vtp, BadInput) {
  const auto dir = scratch_dir();
  expect_format_error([&] { write_vtp(dir / "no" / "such" / "dir.vtp", tetra_surface(false), false); }, {"dir.vtp"});
  SurfaceMesh bad = tetra_surface(false);
  bad.triangles.push_back({0, 1, 4});
  expect_format_error([&] { write_vtp(dir / "bad.vtp", bad, false); }, {"bad.vtp", "triangle 4", "point id 4"});
  EXPECT_FALSE(fs::exists(dir / "bad.vtp"));

  write_vtp(dir / "good.vtp", tetra_surface(true), true);
  std::string text = snapmc::test::read_file(dir / "good.vtp");
  auto variant = [&](const std::string& name, std::string from, std::string to, std::initializer_list<std::string> want) {
    std::string t = text;
    const auto pos = t.find(from);
    ASSERT_NE(pos, std::string::npos) << from;
    t.replace(pos, from.size(), to);
    write_file(dir / name, t);
    std::vector<std::string> all{name};
    all.insert(all.end(), want.begin(), want.end());
    try {
      (void)read_vtp(dir / name);
      ADD_FAILURE() << name << ": no FormatError";
    } catch (const FormatError& e) {
      for (const auto& w : all) EXPECT_NE(std::string(e.what()).find(w), std::string::npos) << e.what() << " lacks " << w;
    }
  };
  variant("id.vtp", "1 2 3 0 3 2", "1 2 9 0 3 2", {"Polys", "'connectivity'", "id 9"});
  variant("np.vtp", "NumberOfPoints=\"4\"", "NumberOfPoints=\"5\"", {"Points", "expected 15"});
  variant("npolys.vtp", "NumberOfPolys=\"4\"", "NumberOfPolys=\"3\"", {"Polys", "'offsets'", "more than"});
  variant("nonnum.vtp", "0.3333333333333333", "abc", {"Points", "'abc'"});
  variant("type.vtp", "type=\"PolyData\"", "type=\"ImageData\"", {"PolyData"});
  variant("nooffs.vtp", "Name=\"offsets\"", "Name=\"offs\"", {"Polys", "'offsets'", "missing"});
}
