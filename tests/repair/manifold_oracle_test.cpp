// make_manifold against the straightforward method (reference_manifold.cpp), byte for byte, on
// random tie-heavy triangle soups, unions of closed shapes glued at vertices, edges and faces,
// and SnapMC output of small random volumes; `separate` 0 and > 0, 1 and 2 threads.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <random>
#include <string>

#include <snapmc/repair/manifold.hpp>
#include <tbb/global_control.h>

#include "grid_test_util.hpp"
#include "reference_manifold.hpp"
#include "test_meshes.hpp"

using namespace snapmc;
namespace tmesh = snapmc::testmesh;

namespace {

template <class V>
bool same_bytes(const V& a, const V& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(a[0])) == 0);
}

// Every field of the result, points and normals compared as bytes.
void expect_identical(const repair::ManifoldResult& want, const repair::ManifoldResult& got, const std::string& what) {
  SCOPED_TRACE(what);
  EXPECT_TRUE(same_bytes(want.mesh.points, got.mesh.points)) << "points";
  EXPECT_TRUE(same_bytes(want.mesh.triangles, got.mesh.triangles)) << "triangles";
  EXPECT_TRUE(same_bytes(want.mesh.normals, got.mesh.normals)) << "normals";
  EXPECT_TRUE(same_bytes(want.source_point, got.source_point)) << "source_point";
  EXPECT_EQ(want.vertices_split, got.vertices_split);
  EXPECT_EQ(want.vertices_added, got.vertices_added);
  EXPECT_EQ(want.edges_unglued, got.edges_unglued);
  EXPECT_EQ(want.edges_opened, got.edges_opened);
  EXPECT_EQ(want.unpaired_triangles, got.unpaired_triangles);
  EXPECT_EQ(want.ambiguous_edges, got.ambiguous_edges);
  EXPECT_EQ(want.pairs_exchanged, got.pairs_exchanged);
  EXPECT_EQ(want.corners_detached, got.corners_detached);
  EXPECT_EQ(want.degenerate_triangles, got.degenerate_triangles);
}

struct Tally {
  int meshes = 0;
  std::uint64_t unglued = 0, ambiguous = 0, exchanged = 0, detached = 0, split = 0, degenerate = 0;
};

// Compares on one mesh, for separate 0 and > 0 and 1 and 2 threads.
void compare(const SurfaceMesh& m, const std::string& what, Tally& tally) {
  ++tally.meshes;
  for (const double sep : {0.0, 0.01}) {
    const repair::ManifoldOptions opt{sep};
    const auto want = testref::reference_manifold(m, opt);
    for (const int threads : {1, 2}) {
      tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
      expect_identical(want, repair::make_manifold(m, opt), what + " separate " + std::to_string(sep) + " threads " + std::to_string(threads));
    }
    if (sep == 0) {
      tally.unglued += want.edges_unglued;
      tally.ambiguous += want.ambiguous_edges;
      tally.exchanged += want.pairs_exchanged;
      tally.detached += want.corners_detached;
      tally.split += want.vertices_split;
      tally.degenerate += want.degenerate_triangles;
    }
  }
}

bool collinear(const Point3& a, const Point3& b, const Point3& c) {  // exact for small integers
  const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  return u[1] * v[2] == u[2] * v[1] && u[2] * v[0] == u[0] * v[2] && u[0] * v[1] == u[1] * v[0];
}

// Few points on a 3x3x3 lattice (some at the same position), many triangles: edges with many
// triangles, coplanar and coincident ones, duplicates of both orientations, some degenerate.
SurfaceMesh random_soup(std::mt19937& rng) {
  SurfaceMesh m;
  const int np = std::uniform_int_distribution<int>(4, 10)(rng);
  std::uniform_int_distribution<int> coord(0, 2), pick(0, np - 1), pct(0, 99);
  for (int i = 0; i < np; ++i) m.points.push_back({double(coord(rng)), double(coord(rng)), double(coord(rng))});
  const int nt = std::uniform_int_distribution<int>(3, 36)(rng);
  for (int tries = 0; int(m.triangles.size()) < nt && tries < 2000; ++tries) {
    const int r = pct(rng);
    if (r < 25 && !m.triangles.empty()) {  // a duplicate of an earlier triangle, mostly reversed
      auto t = m.triangles[std::uniform_int_distribution<std::size_t>(0, m.triangles.size() - 1)(rng)];
      if (r < 20) std::swap(t[1], t[2]);
      m.triangles.push_back(t);
      continue;
    }
    const std::array<std::uint32_t, 3> t{std::uint32_t(pick(rng)), std::uint32_t(pick(rng)), std::uint32_t(pick(rng))};
    const bool degenerate = t[0] == t[1] || t[1] == t[2] || t[0] == t[2];
    if (degenerate ? r < 97 : collinear(m.points[t[0]], m.points[t[1]], m.points[t[2]])) continue;
    m.triangles.push_back(t);
  }
  if (pct(rng) < 30)
    for (auto& n : m.points) m.normals.push_back({float(n[0]), float(n[1]), -float(n[2])});
  return m;
}

// Cubes and corner tetrahedra on a lattice (glued at faces, edges and vertices, coincident but
// different triangles), some turned inside out.
SurfaceMesh random_union(std::mt19937& rng) {
  const int n = std::uniform_int_distribution<int>(2, 3)(rng);
  std::uniform_real_distribution<double> U(0, 1);
  const double p_cube = 0.2 + 0.4 * U(rng), p_inside_out = U(rng) < 0.3 ? 0.2 : 0.0;
  tmesh::Builder b;
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const double r = U(rng);
        const Point3 lo{double(x), double(y), double(z)};
        SurfaceMesh s;
        if (r < p_cube) {
          s = tmesh::cube(lo);
        } else if (r < p_cube + 0.2) {
          const int c = std::uniform_int_distribution<int>(0, 7)(rng);
          const Point3 o{lo[0] + (c & 1), lo[1] + ((c >> 1) & 1), lo[2] + ((c >> 2) & 1)};
          const double sx = (c & 1) ? -1 : 1, sy = ((c >> 1) & 1) ? -1 : 1, sz = ((c >> 2) & 1) ? -1 : 1;
          s = tmesh::tetrahedron(o, {o[0] + sx, o[1], o[2]}, {o[0], o[1] + sy, o[2]}, {o[0], o[1], o[2] + sz});
        } else {
          continue;
        }
        if (U(rng) < p_inside_out)
          for (auto& t : s.triangles) std::swap(t[1], t[2]);
        b.add(s);
      }
  return b.mesh;
}

// Tetrahedra glued at random vertices and edges of the ones before (positions not on a lattice).
SurfaceMesh random_glued_tetrahedra(std::mt19937& rng) {
  std::uniform_real_distribution<double> U(-1, 1);
  tmesh::Builder b;
  b.add(tmesh::tetrahedron({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}));
  const int shapes = std::uniform_int_distribution<int>(2, 6)(rng);
  for (int s = 0; s < shapes; ++s) {
    const auto t = b.mesh.triangles[std::uniform_int_distribution<std::size_t>(0, b.mesh.triangles.size() - 1)(rng)];
    const Point3 a = b.mesh.points[t[0]], c = b.mesh.points[t[1]];
    auto off = [&] { return Point3{a[0] + U(rng), a[1] + U(rng), a[2] + U(rng)}; };
    SurfaceMesh tet = s % 2 ? tmesh::tetrahedron(a, c, off(), off()) : tmesh::tetrahedron(a, off(), off(), off());
    b.add(tet);
  }
  return b.mesh;
}

// SnapMC output of a small random volume with values on a few levels (many '=' vertices).
SurfaceMesh random_snapmc(std::mt19937& rng, std::int64_t max_dim) {
  std::uniform_int_distribution<std::int64_t> dim(3, max_dim);
  Volume v = gridtest::random_level_volume<float>(rng, {dim(rng), dim(rng), dim(rng)}, {0.0, 1.0, 1.0, 2.0});
  mesher::GridMeshOptions o = gridtest::opts(1.0);
  o.snap = std::uniform_int_distribution<int>(0, 2)(rng) == 0 ? 0.5 : 0.3;
  return mesher::mesh_grid(v, o);
}

bool has_collinear_triangle(const SurfaceMesh& m) {  // outside what the reference handles
  for (const auto& t : m.triangles)
    if (t[0] != t[1] && t[1] != t[2] && t[0] != t[2]) {
      const Point3 &a = m.points[t[0]], &b = m.points[t[1]], &c = m.points[t[2]];
      const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
      if (u[1] * w[2] - u[2] * w[1] == 0 && u[2] * w[0] - u[0] * w[2] == 0 && u[0] * w[1] - u[1] * w[0] == 0) return true;
    }
  return false;
}

}  // namespace

TEST(ManifoldOracle, MatchesTheStraightforwardMethodByteForByte) {
  Tally tally;
  std::mt19937 rng(20240611);
  for (int i = 0; i < 500; ++i) compare(random_soup(rng), "soup " + std::to_string(i), tally);
  for (int i = 0; i < 200; ++i) compare(random_union(rng), "union " + std::to_string(i), tally);
  for (int i = 0; i < 100; ++i) compare(random_glued_tetrahedra(rng), "tetrahedra " + std::to_string(i), tally);
  int skipped = 0;
  for (int i = 0; i < 300; ++i) {
    const SurfaceMesh m = random_snapmc(rng, i < 296 ? 9 : 40);  // a few big enough to run in parallel
    if (has_collinear_triangle(m)) {
      ++skipped;
      continue;
    }
    compare(m, "snapmc " + std::to_string(i), tally);
  }
  std::printf("oracle: %d meshes (%d SnapMC outputs skipped: collinear triangle), %llu unglued edges, %llu "
              "ambiguous, %llu exchanges, %llu corners detached, %llu vertices split, %llu degenerate\n",
              tally.meshes, skipped, (unsigned long long)tally.unglued, (unsigned long long)tally.ambiguous,
              (unsigned long long)tally.exchanged, (unsigned long long)tally.detached, (unsigned long long)tally.split,
              (unsigned long long)tally.degenerate);
  EXPECT_GE(tally.meshes, 1000);
  EXPECT_GT(tally.exchanged, 0u);
  EXPECT_GT(tally.detached, 0u);
  EXPECT_GT(tally.ambiguous, 0u);
}

