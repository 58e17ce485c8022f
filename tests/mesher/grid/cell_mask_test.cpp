// Meshing through a VolumeView, the cell mask (GridMeshOptions::cell_mask), the per-vertex cell
// ranges (vertex_values.hpp) and the finite value range (value_range.hpp): what the Python
// package needs from the mesher.

#include <gtest/gtest.h>

#include <snapmc/mesher/value_range.hpp>
#include <snapmc/mesher/vertex_values.hpp>

#include "grid_test_util.hpp"

namespace gridtest {
namespace {

using Key3 = std::array<std::uint64_t, 3>;

/// The triangles of a mesh as triples of vertex keys, rotated to start at the smallest key.
std::multiset<Key3> key_triangles(const SurfaceMesh& m, const std::vector<std::uint64_t>& keys) {
  std::multiset<Key3> s;
  for (const auto& t : m.triangles) {
    Key3 k{keys[t[0]], keys[t[1]], keys[t[2]]};
    while (k[0] > k[1] || k[0] > k[2]) std::rotate(k.begin(), k.begin() + 1, k.end());
    s.insert(k);
  }
  return s;
}

TEST(GridView, ViewOfForeignMemoryEqualsVolume) {
  std::mt19937 rng(7);
  const Volume v = random_level_volume<std::int16_t>(rng, {9, 7, 6}, {-1, 0, 1, 2});
  const std::vector<std::int16_t> copy = std::get<std::vector<std::int16_t>>(v.values);
  VolumeView w{v.dims, {0.5, 1.0, 2.0}, {1, 2, 3}, std::span<const std::int16_t>(copy)};
  Volume v2 = v;
  v2.spacing = w.spacing;
  v2.origin = w.origin;
  mesher::GridMeshOptions o;
  o.isovalue = 0;
  o.snap = 0.2;
  o.table = &ternary_table();
  o.normals = true;
  const SurfaceMesh a = mesher::mesh_grid(w, o), b = mesher::mesh_grid(v2, o);
  EXPECT_EQ(a.points, b.points);
  EXPECT_EQ(a.triangles, b.triangles);
  EXPECT_EQ(a.normals, b.normals);
  EXPECT_GT(a.triangles.size(), 0u);
}

TEST(GridCellMask, AllOnesIsNoMaskAllZerosIsEmpty) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    const Volume v = random_level_volume<std::uint8_t>(rng, {8, 6, 7}, {0, 1, 2, 3});
    mesher::GridMeshOptions o;
    o.isovalue = trial % 2 ? 1.5 : 2.0;
    o.snap = trial % 3 ? 0.0 : 0.3;
    o.table = &ternary_table();
    o.normals = true;
    const SurfaceMesh plain = mesher::mesh_grid(v, o);
    std::vector<std::uint8_t> ones(static_cast<std::size_t>(v.num_points()), 1), zeros(ones.size(), 0);
    o.cell_mask = ones.data();
    const SurfaceMesh all = mesher::mesh_grid(v, o);
    EXPECT_EQ(all.points, plain.points);
    EXPECT_EQ(all.triangles, plain.triangles);
    EXPECT_EQ(all.normals, plain.normals);
    o.cell_mask = zeros.data();
    const SurfaceMesh none = mesher::mesh_grid(v, o);
    EXPECT_TRUE(none.points.empty());
    EXPECT_TRUE(none.triangles.empty());
  }
}

// Masking every cell outside a box gives the mesh of the box's sub-volume (no boundary triangles,
// no snapping: both would see the box's faces differently), vertex for vertex.
TEST(GridCellMask, BoxMaskEqualsCroppedVolume) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 30; ++trial) {
    const std::array<std::int64_t, 3> dims{9, 8, 10};
    const Volume v = trial % 2 ? random_level_volume<float>(rng, dims, {0, 1, 2}) : smooth_volume(rng, dims);
    std::uniform_int_distribution<std::int64_t> lo(0, 3), len(1, 4);
    std::array<std::int64_t, 3> b0{}, b1{};  // kept cells: b0 <= c < b1
    for (int a = 0; a < 3; ++a) {
      b0[a] = lo(rng);
      b1[a] = std::min(b0[a] + len(rng), dims[a] - 1);
    }
    std::vector<std::uint8_t> mask(static_cast<std::size_t>(v.num_points()), 0);
    Volume crop;
    crop.dims = {b1[0] - b0[0] + 1, b1[1] - b0[1] + 1, b1[2] - b0[2] + 1};
    crop.origin = {static_cast<double>(b0[0]), static_cast<double>(b0[1]), static_cast<double>(b0[2])};
    std::vector<double> cv;
    for (std::int64_t k = 0; k < dims[2]; ++k)
      for (std::int64_t j = 0; j < dims[1]; ++j)
        for (std::int64_t i = 0; i < dims[0]; ++i) {
          const std::int64_t o = i + dims[0] * (j + dims[1] * k);
          if (i >= b0[0] && i < b1[0] && j >= b0[1] && j < b1[1] && k >= b0[2] && k < b1[2]) mask[o] = 1;
          if (i >= b0[0] && i <= b1[0] && j >= b0[1] && j <= b1[1] && k >= b0[2] && k <= b1[2])
            cv.push_back(value_at(v, o));
        }
    crop.values = std::move(cv);
    Volume vd = v;  // the same values as double, like the crop
    std::vector<double> all;
    for (std::int64_t i = 0; i < v.num_points(); ++i) all.push_back(value_at(v, i));
    vd.values = std::move(all);
    mesher::GridMeshOptions o;
    o.isovalue = trial % 2 ? 1.0 : 0.3;
    o.table = &ternary_table();
    o.boundary_triangles = false;
    o.normals = false;
    const SurfaceMesh c = mesher::mesh_grid(crop, o);
    o.cell_mask = mask.data();
    const SurfaceMesh m = mesher::mesh_grid(vd, o);
    ASSERT_EQ(m.points.size(), c.points.size()) << "trial " << trial;
    EXPECT_EQ(m.triangles, c.triangles) << "trial " << trial;
    for (std::size_t i = 0; i < m.points.size(); ++i)
      for (int a = 0; a < 3; ++a) EXPECT_NEAR(m.points[i][a], c.points[i][a], 1e-12);
  }
}

// Random masks: the triangles are those of the unmasked mesh (by vertex keys) that kept cells
// made, every vertex is used, and keys and normals stay with their vertices.
TEST(GridCellMask, RandomMasksKeepASubsetAndNoUnusedVertex) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 40; ++trial) {
    const Volume v = random_level_volume<std::int32_t>(rng, {7, 9, 6}, {0, 1, 2, 3});
    std::vector<std::uint8_t> mask(static_cast<std::size_t>(v.num_points()));
    std::bernoulli_distribution keep(0.6);
    for (auto& b : mask) b = keep(rng);
    mesher::GridMeshOptions o;
    o.isovalue = trial % 2 ? 1.5 : 1.0;
    o.snap = trial % 4 == 0 ? 0.25 : 0.0;
    o.table = trial % 3 == 0 ? &binary_table() : &ternary_table();
    if (o.table == &binary_table()) o.snap = 0;
    o.normals = true;
    std::vector<std::uint64_t> kf, km;
    o.vertex_keys = &kf;
    const SurfaceMesh full = mesher::mesh_grid(v, o);
    o.vertex_keys = &km;
    o.cell_mask = mask.data();
    const SurfaceMesh m = mesher::mesh_grid(v, o);
    ASSERT_EQ(km.size(), m.points.size());
    std::vector<char> used(m.points.size(), 0);
    for (const auto& t : m.triangles)
      for (auto x : t) used[x] = 1;
    EXPECT_EQ(std::count(used.begin(), used.end(), 0), 0) << "trial " << trial;
    const auto sf = key_triangles(full, kf), sm = key_triangles(m, km);
    EXPECT_TRUE(std::includes(sf.begin(), sf.end(), sm.begin(), sm.end())) << "trial " << trial;
    std::map<std::uint64_t, std::size_t> fid;
    for (std::size_t i = 0; i < kf.size(); ++i) fid[kf[i]] = i;
    for (std::size_t i = 0; i < km.size(); ++i) {
      ASSERT_TRUE(fid.count(km[i]));
      EXPECT_EQ(m.points[i], full.points[fid[km[i]]]);
      EXPECT_EQ(m.normals[i], full.normals[fid[km[i]]]);
      if (i > 0) {
        EXPECT_LT(fid[km[i - 1]], fid[km[i]]);  // the order is kept
      }
    }
  }
}

TEST(GridCellMask, RejectsKeepComponents) {
  std::mt19937 rng(1);
  const Volume v = random_level_volume<std::uint8_t>(rng, {4, 4, 4}, {0, 2});
  std::vector<std::uint8_t> mask(64, 1);
  mesher::GridMeshOptions o;
  o.isovalue = 1;
  o.snap = 0.3;
  o.table = &ternary_table();
  o.keep_components = true;
  o.cell_mask = mask.data();
  EXPECT_THROW((void)mesher::mesh_grid(v, o), std::invalid_argument);
}

// vertex_cell_ranges against the definition, cell by cell.
TEST(VertexCellRanges, MatchesTheDefinition) {
  std::mt19937 rng(9);
  for (int trial = 0; trial < 20; ++trial) {
    const std::array<std::int64_t, 3> dims{6, 5, 7};
    Volume v = trial % 2 ? smooth_volume(rng, dims) : random_level_volume<std::uint16_t>(rng, dims, {0, 1, 2, 5});
    if (trial % 4 == 3) {  // a non-finite value: the cells around it do not count
      auto& a = std::get<std::vector<double>>(v.values);
      a[static_cast<std::size_t>(2 + dims[0] * (2 + dims[1] * 3))] = std::numeric_limits<double>::quiet_NaN();
      a[static_cast<std::size_t>(4 + dims[0] * (1 + dims[1] * 2))] = std::numeric_limits<double>::infinity();
    }
    std::vector<std::uint8_t> mask(static_cast<std::size_t>(v.num_points()), 1);
    std::bernoulli_distribution keep(0.7);
    if (trial % 4 == 1)
      for (auto& b : mask) b = keep(rng);
    mesher::GridMeshOptions o;
    o.isovalue = trial % 2 ? 0.3 : 1.0;
    o.snap = trial % 3 == 0 ? 0.3 : 0.0;
    o.table = &ternary_table();
    std::vector<std::uint64_t> keys;
    o.vertex_keys = &keys;
    o.cell_mask = mask.data();
    const SurfaceMesh m = mesher::mesh_grid(v, o);
    const auto r = mesher::vertex_cell_ranges(view(v), keys, o.isovalue, mask.data(), 1 + trial % 2);
    ASSERT_EQ(r.size(), keys.size());
    for (std::size_t i = 0; i < keys.size(); ++i) {
      const std::int64_t g = static_cast<std::int64_t>(mesher::key_vertex(keys[i]));
      const int kind = mesher::key_kind(keys[i]);
      const std::int64_t p[3] = {g % dims[0], (g / dims[0]) % dims[1], g / (dims[0] * dims[1])};
      double best = 0;
      for (std::int64_t cz = 0; cz + 1 < dims[2]; ++cz)
        for (std::int64_t cy = 0; cy + 1 < dims[1]; ++cy)
          for (std::int64_t cx = 0; cx + 1 < dims[0]; ++cx) {
            const std::int64_t c[3] = {cx, cy, cz};
            bool around = true;  // the cell holds the grid vertex (kind 0) or the whole edge
            for (int a = 0; a < 3; ++a)
              around &= kind == a + 1 ? c[a] == p[a] : (c[a] == p[a] || c[a] == p[a] - 1);
            const std::int64_t o0 = cx + dims[0] * (cy + dims[1] * cz);
            if (!around || !mask[o0]) continue;
            double hi = 0, lo = 0;
            bool finite = true;
            for (int q = 0; q < 8; ++q) {
              const double f = value_at(v, o0 + (q & 1) + dims[0] * (((q >> 1) & 1) + dims[1] * (q >> 2))) - o.isovalue;
              finite &= std::isfinite(f);
              hi = std::max(hi, f);
              lo = std::min(lo, f);
            }
            if (finite) best = std::max(best, hi - lo);
          }
      EXPECT_EQ(r[i], static_cast<float>(best)) << "trial " << trial << " vertex " << i;
    }
  }
}

TEST(FiniteValueRange, AgainstALoop) {
  std::mt19937 rng(4);
  const auto check = [&](const Volume& v) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (std::int64_t i = 0; i < v.num_points(); ++i) {
      const double x = value_at(v, i);
      if (!std::isfinite(x)) continue;
      lo = std::min(lo, x);
      hi = std::max(hi, x);
    }
    for (int threads : {1, 2}) {
      const auto r = mesher::finite_value_range(view(v), threads);
      if (lo > hi) {
        EXPECT_FALSE(r.has_value());
      } else {
        ASSERT_TRUE(r.has_value());
        EXPECT_EQ(r->first, lo);
        EXPECT_EQ(r->second, hi);
      }
    }
  };
  for (int trial = 0; trial < 10; ++trial) {
    check(random_level_volume<std::int8_t>(rng, {40, 30, 20}, {-128, -3, 5, 127}));
    check(random_level_volume<std::uint16_t>(rng, {41, 29, 23}, {7, 600, 65535}));
    check(random_level_volume<std::int64_t>(rng, {17, 19, 23}, {-1e15, 3, 1e15}));
    Volume f = smooth_volume(rng, {70, 61, 52});
    auto& a = std::get<std::vector<double>>(f.values);
    a[17] = std::numeric_limits<double>::quiet_NaN();
    a[a.size() - 1] = std::numeric_limits<double>::infinity();
    a[5] = -std::numeric_limits<double>::infinity();
    check(f);
    Volume g;
    g.dims = f.dims;
    g.values = std::vector<float>(a.begin(), a.end());
    check(g);
  }
  Volume nan;
  nan.dims = {2, 2, 2};
  nan.values = std::vector<float>(8, std::numeric_limits<float>::quiet_NaN());
  check(nan);
}

}  // namespace
}  // namespace gridtest
