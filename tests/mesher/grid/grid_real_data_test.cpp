// Real volumes of ../shared/data (skipped when missing): vertex counts at half-integer isovalues
// equal vtkMarchingCubes' point counts exactly (no ties, so every bipolar edge is one vertex).

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "grid_test_util.hpp"

using namespace snapmc;
using namespace gridtest;

namespace {

/// Reads a raw uint8 volume directly (independent of the format readers).
bool read_raw_u8(const std::string& rel, std::array<std::int64_t, 3> dims, Volume& v) {
  const std::filesystem::path p = std::filesystem::path(SNAPMC_SHARED_DATA) / rel;
  std::ifstream in(p, std::ios::binary);
  if (!in) return false;
  std::vector<std::uint8_t> vals(static_cast<std::size_t>(dims[0] * dims[1] * dims[2]));
  in.read(reinterpret_cast<char*>(vals.data()), static_cast<std::streamsize>(vals.size()));
  if (in.gcount() != static_cast<std::streamsize>(vals.size())) return false;
  v.dims = dims;
  v.values = std::move(vals);
  return true;
}

void check_against_vtk(const std::string& rel, std::array<std::int64_t, 3> dims, double iso, std::size_t vtk_points,
                       std::size_t vtk_triangles) {
  Volume v;
  if (!read_raw_u8(rel, dims, v)) GTEST_SKIP() << "missing " << rel << " under " << SNAPMC_SHARED_DATA;
  for (const auto* tab : {&ternary_table(), &binary_table()}) {
    mesher::GridMeshStats st;
    const SurfaceMesh m = mesher::mesh_grid(v, opts(iso, *tab), &st);
    EXPECT_EQ(m.points.size(), vtk_points) << rel;
    const double rel_diff = std::abs(static_cast<double>(m.triangles.size()) - static_cast<double>(vtk_triangles)) /
                            static_cast<double>(vtk_triangles);
    EXPECT_LT(rel_diff, 0.02) << rel << ": " << m.triangles.size() << " triangles vs VTK " << vtk_triangles;
    EXPECT_EQ(count_degenerate(m), 0u);
  }
  // SnapMC 0.3 on real data: the paper's Table 4 bounds (min edge 0.42, min angle ~13 deg)
  auto o = opts(iso);
  o.snap = 0.3;
  const SurfaceMesh s = mesher::mesh_grid(v, o);
  EXPECT_EQ(count_degenerate(s), 0u);
  const Shape sh = shape(s);
  EXPECT_GE(sh.min_edge, 0.42 - 0.005);
  EXPECT_GE(sh.min_angle, 12.7 - 0.05);
  EXPECT_LE(sh.max_angle, 144.2 + 0.05);
}

}  // namespace

TEST(GridMesherRealData, AneurismMatchesVtkPointCount) {
  check_against_vtk("volumes/aneurism/aneurism_256x256x256_uint8.raw", {256, 256, 256}, 100.5, 88057, 172036);
}

TEST(GridMesherRealData, SiliciumMatchesVtkPointCount) {
  check_against_vtk("volumes/silicium/silicium_98x34x34_uint8.raw", {98, 34, 34}, 60.5, 19904, 39816);
}
