// Write-then-read round trips for every surface format and option.

#include <ctime>
#include <random>

#include "surface_test_util.hpp"

namespace snapmc::formats::test {
namespace {

struct Case {
  const char* name;
  const char* ext;
  bool ascii;
  bool normals;           // write normals
  bool keeps_normals;     // the format stores them
  bool exact_doubles;     // positions survive bit for bit (false: float precision, STL)
  bool keeps_point_order; // false: STL (points rebuilt from corners)
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

const Case kCases[] = {
    {"ply_binary", ".ply", false, false, true, true, true},
    {"ply_binary_normals", ".ply", false, true, true, true, true},
    {"ply_ascii", ".ply", true, false, true, true, true},
    {"ply_ascii_normals", ".ply", true, true, true, true, true},
    {"off", ".off", false, false, false, true, true},
    {"off_normals_dropped", ".off", false, true, false, true, true},
    {"obj", ".obj", false, false, true, true, true},
    {"obj_normals", ".obj", false, true, true, true, true},
    {"stl_binary", ".stl", false, false, false, false, false},
    {"stl_ascii", ".stl", true, false, false, true, false},
    // VTP is another developer's writer/reader; here it is checked through the dispatcher.
    {"vtp", ".vtp", false, false, true, true, true},
    {"vtp_normals", ".vtp", false, true, true, true, true},
    {"vtp_ascii", ".vtp", true, false, true, true, true},
    {"vtp_ascii_normals", ".vtp", true, true, true, true, true},
};

class RoundTrip : public ScratchDir, public ::testing::WithParamInterface<Case> {};

/// STL keeps no shared vertices: compare triangle by triangle through the coordinates.
void expect_same_geometry(const SurfaceMesh& in, const SurfaceMesh& out) {
  ASSERT_EQ(in.triangles.size(), out.triangles.size());
  for (std::size_t t = 0; t < in.triangles.size(); ++t)
    for (std::size_t k = 0; k < 3; ++k) {
      const Point3& a = in.points[in.triangles[t][k]];
      const Point3& b = out.points[out.triangles[t][k]];
      EXPECT_EQ(a, b) << "triangle " << t << " corner " << k;
    }
}

TEST_P(RoundTrip, SampleMesh) {
  const Case& c = GetParam();
  const SurfaceMesh in = c.exact_doubles ? sample_mesh(c.normals) : float_mesh();
  const auto path = file(std::string("mesh") + c.ext);
  write_surface(path, in, WriteOptions{c.ascii});
  const SurfaceMesh out = read_surface(path);
  if (c.keeps_point_order) {
    EXPECT_TRUE(same_points(in, out));
    EXPECT_EQ(in.triangles, out.triangles);
  } else {
    EXPECT_EQ(out.points.size(), in.points.size());  // every point is used, merged back exactly
    expect_same_geometry(in, out);
  }
  if (c.keeps_normals) {
    EXPECT_TRUE(same_normals(in, out));
  } else {
    EXPECT_TRUE(out.normals.empty());
  }
  EXPECT_EQ(entries(), std::vector<std::string>{path.filename().string()});  // no temporary left
}

TEST_P(RoundTrip, EmptyMesh) {
  const Case& c = GetParam();
  const auto path = file(std::string("empty") + c.ext);
  write_surface(path, SurfaceMesh{}, WriteOptions{c.ascii});
  ASSERT_TRUE(std::filesystem::exists(path));
  const SurfaceMesh out = read_surface(path);
  EXPECT_TRUE(out.points.empty());
  EXPECT_TRUE(out.triangles.empty());
  EXPECT_TRUE(out.normals.empty());
}

TEST_P(RoundTrip, PointsWithoutTriangles) {
  const Case& c = GetParam();
  if (!c.keeps_point_order) GTEST_SKIP() << "STL stores only triangles";
  SurfaceMesh in = sample_mesh(c.normals);
  in.triangles.clear();
  const auto path = file(std::string("points") + c.ext);
  write_surface(path, in, WriteOptions{c.ascii});
  const SurfaceMesh out = read_surface(path);
  EXPECT_TRUE(same_points(in, out));
  EXPECT_TRUE(out.triangles.empty());
}

// Random doubles over the whole exponent range: ASCII output must print them round-trip exact.
TEST_P(RoundTrip, RandomCoordinatesAreExact) {
  const Case& c = GetParam();
  std::mt19937_64 rng(12345);
  SurfaceMesh in = grid_mesh(40, c.normals);
  std::uniform_real_distribution<double> mant(-1.0, 1.0);
  std::uniform_int_distribution<int> expo(-300, 300);
  std::uniform_real_distribution<float> fl(-1.0f, 1.0f);
  for (Point3& p : in.points)
    for (double& x : p) {
      x = std::ldexp(mant(rng), expo(rng));
      if (!c.exact_doubles) x = static_cast<double>(static_cast<float>(std::ldexp(mant(rng), expo(rng) / 3)));
    }
  for (auto& n : in.normals)
    for (float& x : n) x = fl(rng);
  const auto path = file(std::string("random") + c.ext);
  write_surface(path, in, WriteOptions{c.ascii});
  const SurfaceMesh out = read_surface(path);
  if (c.keeps_point_order) {
    EXPECT_TRUE(same_points(in, out));
    EXPECT_EQ(in.triangles, out.triangles);
  } else {
    expect_same_geometry(in, out);
  }
  if (c.keeps_normals) {
    EXPECT_TRUE(same_normals(in, out));
  }
}

// Bigger than one output chunk (4 MiB): exercises the chunked writer.
TEST_P(RoundTrip, MeshLargerThanOneChunk) {
  const Case& c = GetParam();
  SurfaceMesh in = grid_mesh(400, c.normals);
  if (!c.exact_doubles)
    for (Point3& p : in.points)
      for (double& x : p) x = static_cast<double>(static_cast<float>(x));
  const auto path = file(std::string("grid") + c.ext);
  write_surface(path, in, WriteOptions{c.ascii});
  EXPECT_GT(std::filesystem::file_size(path), std::uintmax_t{1} << 22);
  const SurfaceMesh out = read_surface(path);
  if (c.keeps_point_order) {
    EXPECT_TRUE(same_points(in, out));
    EXPECT_EQ(in.triangles, out.triangles);
  } else {
    EXPECT_EQ(out.points.size(), in.points.size());
    expect_same_geometry(in, out);
  }
  if (c.keeps_normals) {
    EXPECT_TRUE(same_normals(in, out));
  }
}

INSTANTIATE_TEST_SUITE_P(Formats, RoundTrip, ::testing::ValuesIn(kCases),
                         [](const ::testing::TestParamInfo<Case>& p) { return std::string(p.param.name); });

using LargeMesh = ScratchDir;

// Meshes spanning several write chunks round-trip exactly. (Write speed is measured in the
// benchmarks, never asserted in a unit test.)
TEST_F(LargeMesh, BinaryPlyRoundTrip) {
  const SurfaceMesh in = grid_mesh(500, true);
  const auto path = file("big.ply");
  write_surface(path, in);
  const SurfaceMesh out = read_surface(path);
  EXPECT_TRUE(same_points(in, out));
  EXPECT_EQ(in.triangles, out.triangles);
  EXPECT_TRUE(same_normals(in, out));
}

TEST_F(LargeMesh, BinaryStlMergesBack) {
  SurfaceMesh in = grid_mesh(500, false);
  for (Point3& p : in.points)
    for (double& x : p) x = static_cast<double>(static_cast<float>(x));
  const auto path = file("big.stl");
  write_surface(path, in);
  const SurfaceMesh out = read_surface(path);
  EXPECT_EQ(out.points.size(), in.points.size());
  expect_same_geometry(in, out);
}

TEST(SurfaceFormatFromPath, ExtensionsCaseInsensitive) {
  EXPECT_EQ(surface_format_from_path("a/b.ply"), SurfaceFormat::Ply);
  EXPECT_EQ(surface_format_from_path("B.PLY"), SurfaceFormat::Ply);
  EXPECT_EQ(surface_format_from_path("x.Off"), SurfaceFormat::Off);
  EXPECT_EQ(surface_format_from_path("x.OBJ"), SurfaceFormat::Obj);
  EXPECT_EQ(surface_format_from_path("x.stl"), SurfaceFormat::Stl);
  EXPECT_EQ(surface_format_from_path("x.StL"), SurfaceFormat::Stl);
  EXPECT_EQ(surface_format_from_path("x.vtp"), SurfaceFormat::Vtp);
  EXPECT_TRUE(throws_format_error([] { (void)surface_format_from_path("mesh.txt"); }, {"mesh.txt", ".txt"}));
  EXPECT_TRUE(throws_format_error([] { (void)surface_format_from_path("mesh"); }, {"mesh", "extension"}));
  EXPECT_TRUE(throws_format_error([] { (void)surface_format_from_path("dir.ply/"); }, {"dir.ply"}));
}

}  // namespace
}  // namespace snapmc::formats::test
