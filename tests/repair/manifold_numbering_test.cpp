// The numbering rule of make_manifold's vertex copies, the vertices that the fast path of the
// implementation does not take (high degree, degenerate, open), and independence from the thread
// count. The equivalence with the original (global sort + union-find) implementation was checked
// outside the repository on SnapMC meshes of all the test volumes and on random tie-heavy meshes.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <numbers>
#include <random>

#include <snapmc/repair/manifold.hpp>
#include <snapmc/quality/analyze.hpp>

#include <tbb/global_control.h>

#include "test_meshes.hpp"

using namespace snapmc;
using repair::make_manifold;
namespace tmesh = snapmc::testmesh;

namespace {

// The rule of step 3, checked on any result: each output vertex copies one input vertex; the copy
// that keeps input index v holds v's first corner (in triangle order); appended copies are in
// increasing order of their first corner.
void expect_numbering_rule(const SurfaceMesh& in, const repair::ManifoldResult& r) {
  const std::size_t np = in.points.size();
  ASSERT_EQ(r.source_point.size(), r.mesh.points.size());
  ASSERT_EQ(r.mesh.triangles.size(), in.triangles.size());
  for (std::size_t v = 0; v < np; ++v) EXPECT_EQ(r.source_point[v], v);
  const auto none = std::numeric_limits<std::size_t>::max();
  std::vector<std::size_t> first_in(np, none), first_out(r.mesh.points.size(), none);
  for (std::size_t t = 0; t < in.triangles.size(); ++t)
    for (std::size_t j = 0; j < 3; ++j) {
      const std::size_t c = 3 * t + j;
      const auto v = in.triangles[t][j], o = r.mesh.triangles[t][j];
      ASSERT_LT(o, r.mesh.points.size());
      EXPECT_EQ(r.source_point[o], v);
      if (first_in[v] == none) {
        first_in[v] = c;
        EXPECT_EQ(o, v) << "the first corner of vertex " << v << " must keep its index";
      }
      if (first_out[o] == none) first_out[o] = c;
    }
  for (std::size_t o = np; o < r.mesh.points.size(); ++o) {
    ASSERT_NE(first_out[o], none) << "appended copy " << o << " has no corner";
    if (o > np) {
      EXPECT_LT(first_out[o - 1], first_out[o]) << "appended copies out of order at " << o;
    }
  }
}

void expect_same(const repair::ManifoldResult& a, const repair::ManifoldResult& b) {
  EXPECT_EQ(a.mesh.triangles, b.mesh.triangles);
  EXPECT_EQ(a.mesh.points, b.mesh.points);
  EXPECT_EQ(a.source_point, b.source_point);
  EXPECT_EQ(a.vertices_split, b.vertices_split);
  EXPECT_EQ(a.vertices_added, b.vertices_added);
  EXPECT_EQ(a.edges_unglued, b.edges_unglued);
  EXPECT_EQ(a.edges_opened, b.edges_opened);
  EXPECT_EQ(a.unpaired_triangles, b.unpaired_triangles);
  EXPECT_EQ(a.ambiguous_edges, b.ambiguous_edges);
  EXPECT_EQ(a.pairs_exchanged, b.pairs_exchanged);
  EXPECT_EQ(a.corners_detached, b.corners_detached);
  EXPECT_EQ(a.degenerate_triangles, b.degenerate_triangles);
}

// Closed cone: apex, n base points, base centre; outward.
SurfaceMesh cone(const Point3& apex, double h, int n) {
  SurfaceMesh m;
  m.points.push_back(apex);
  for (int i = 0; i < n; ++i) {
    const double a = 2 * std::numbers::pi * i / n;
    m.points.push_back({apex[0] + std::cos(a), apex[1] + std::sin(a), apex[2] - h});
  }
  m.points.push_back({apex[0], apex[1], apex[2] - h});
  const auto nn = static_cast<std::uint32_t>(n);
  for (std::uint32_t i = 0; i < nn; ++i) {
    m.triangles.push_back({0, 1 + i, 1 + (i + 1) % nn});
    m.triangles.push_back({nn + 1, 1 + (i + 1) % nn, 1 + i});
  }
  tmesh::orient_outward(m, {apex[0], apex[1], apex[2] - h / 2});
  return m;
}

// Random triangles on a small integer lattice: coplanar ties, duplicates, edges with many
// triangles in both directions, optionally degenerate triangles.
SurfaceMesh soup(std::mt19937& rng, int g, int ntri, double p_degenerate, double p_reverse_copy) {
  SurfaceMesh m;
  for (int z = 0; z < g; ++z)
    for (int y = 0; y < g; ++y)
      for (int x = 0; x < g; ++x) m.points.push_back({double(x), double(y), double(z)});
  std::uniform_int_distribution<std::uint32_t> V(0, static_cast<std::uint32_t>(m.points.size() - 1));
  std::uniform_real_distribution<double> U(0, 1);
  for (int i = 0; i < ntri; ++i) {
    std::array<std::uint32_t, 3> t{V(rng), V(rng), V(rng)};
    if (U(rng) >= p_degenerate) {
      while (t[1] == t[0]) t[1] = V(rng);
      while (t[2] == t[0] || t[2] == t[1]) t[2] = V(rng);
    }
    m.triangles.push_back(t);
    if (U(rng) < p_reverse_copy) m.triangles.push_back({t[0], t[2], t[1]});
  }
  return m;
}

}  // namespace

TEST(ManifoldNumbering, CopiesFollowTheirFirstCorner) {
  // Two tetrahedra sharing vertex 0, the second one's triangles listed first, after a degenerate
  // triangle (1, 1, 2). Vertex 0 keeps its index in the tetrahedron listed first (B); the
  // degenerate triangle's first corner keeps 1, its second corner is the first appended copy.
  const auto A = tmesh::tetrahedron({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1});
  const auto B = tmesh::tetrahedron({0, 0, 0}, {-1, 0, 0}, {0, -1, 0}, {0, 0, -1});
  SurfaceMesh m;
  m.points = {A.points[0], A.points[1], A.points[2], A.points[3], B.points[1], B.points[2], B.points[3]};
  m.triangles.push_back({1, 1, 2});
  const std::uint32_t bmap[4] = {0, 4, 5, 6};
  for (const auto& t : B.triangles) m.triangles.push_back({bmap[t[0]], bmap[t[1]], bmap[t[2]]});
  for (const auto& t : A.triangles) m.triangles.push_back(t);
  const auto r = make_manifold(m);
  expect_numbering_rule(m, r);
  EXPECT_EQ(r.degenerate_triangles, 1u);
  EXPECT_EQ(r.mesh.triangles[0][0], 1u);
  EXPECT_EQ(r.mesh.triangles[0][1], 7u);  // the first appended copy
  EXPECT_EQ(r.mesh.triangles[0][2], 2u);
  for (std::size_t t = 1; t <= 4; ++t)  // B keeps all its indices
    for (std::size_t j = 0; j < 3; ++j) EXPECT_EQ(r.mesh.triangles[t][j], m.triangles[t][j]);
  // A: vertex 0 (split: B was first), 1 and 2 (the degenerate triangle was first) are copies;
  // 3 keeps its index
  for (std::size_t t = 5; t <= 8; ++t)
    for (std::size_t j = 0; j < 3; ++j) {
      const auto v = m.triangles[t][j];
      if (v == 3)
        EXPECT_EQ(r.mesh.triangles[t][j], 3u);
      else
        EXPECT_GE(r.mesh.triangles[t][j], 8u);
    }
  EXPECT_EQ(r.vertices_added, 4u);  // 1 twice (degenerate corner, A), 2 once (A), 0 once (A)
  EXPECT_EQ(r.vertices_split, 3u);
}

TEST(ManifoldNumbering, HighDegreeVertices) {
  // A closed cone with 40 sides: apex and base centre of degree 40 stay whole.
  const auto c = cone({0, 0, 0}, 1, 40);
  const auto r = make_manifold(c);
  EXPECT_EQ(r.mesh.triangles, c.triangles);
  EXPECT_EQ(r.vertices_split, 0u);
  // Two such cones sharing the apex, and two 7-sided ones (the common degree range) likewise.
  for (int n : {7, 20, 40}) {
    tmesh::Builder b;
    b.add(cone({0, 0, 0}, 1, n));
    b.add(cone({0, 0, 0}, -1, n));
    const auto r2 = make_manifold(b.mesh);
    expect_numbering_rule(b.mesh, r2);
    EXPECT_EQ(r2.vertices_split, 1u) << n;
    EXPECT_EQ(r2.vertices_added, 1u) << n;
    const auto q = quality::analyze(r2.mesh);
    EXPECT_EQ(q.components, 2u);
    EXPECT_EQ(q.non_manifold_vertices, 0u);
    EXPECT_EQ(q.boundary_edges, 0u);
  }
}

TEST(ManifoldNumbering, OpenAndDegenerateVertices) {
  // An open plane (boundary vertices), one triangle of it repeated degenerately.
  auto m = tmesh::plane(2, 2, 0, 4);
  const auto before = make_manifold(m);
  EXPECT_EQ(before.mesh.triangles, m.triangles);
  m.triangles.push_back({m.triangles[3][0], m.triangles[3][0], m.triangles[3][1]});
  m.triangles.insert(m.triangles.begin(), {m.triangles[5][2], m.triangles[5][1], m.triangles[5][2]});
  const auto r = make_manifold(m);
  expect_numbering_rule(m, r);
  EXPECT_EQ(r.degenerate_triangles, 2u);
  const auto q = quality::analyze(r.mesh);
  EXPECT_EQ(q.non_manifold_vertices, 0u);
  EXPECT_EQ(q.non_manifold_edges, 0u);
}

TEST(ManifoldNumbering, RandomSoupsAndUnionsFollowTheRule) {
  std::mt19937 rng(2026);
  for (int trial = 0; trial < 120; ++trial) {
    SCOPED_TRACE("trial " + std::to_string(trial));
    const SurfaceMesh m =
        soup(rng, 2 + trial % 4, 4 + static_cast<int>(rng() % 300), trial % 3 == 0 ? 0.1 : 0.0, trial % 2 ? 0.5 : 0.1);
    expect_numbering_rule(m, make_manifold(m));
  }
  for (int trial = 0; trial < 40; ++trial) {
    tmesh::Builder b;
    std::uniform_real_distribution<double> U(0, 1);
    for (int z = 0; z < 3; ++z)
      for (int y = 0; y < 3; ++y)
        for (int x = 0; x < 3; ++x)
          if (U(rng) < 0.4) b.add(tmesh::cube({double(x), double(y), double(z)}));
    if (b.mesh.triangles.empty()) continue;
    const auto r = make_manifold(b.mesh);
    expect_numbering_rule(b.mesh, r);
    EXPECT_EQ(quality::analyze(r.mesh).non_manifold_vertices, 0u);
  }
}

TEST(ManifoldNumbering, OutputDoesNotDependOnTheThreadCount) {
  std::mt19937 rng(99);
  std::vector<SurfaceMesh> meshes;
  for (int trial = 0; trial < 20; ++trial)
    meshes.push_back(soup(rng, 3 + trial % 3, 200 + static_cast<int>(rng() % 2000), 0.02, 0.3));
  {
    // large enough to be split over threads: a checkerboard of edge-sharing cubes
    tmesh::Builder b;
    for (int z = 0; z < 24; ++z)
      for (int y = 0; y < 24; ++y)
        for (int x = 0; x < 24; ++x)
          if ((x + y + z) % 2 == 0 || (x * 7 + y * 3 + z) % 5 == 0) b.add(tmesh::cube({double(x), double(y), double(z)}));
    meshes.push_back(b.mesh);
  }
  for (std::size_t i = 0; i < meshes.size(); ++i) {
    SCOPED_TRACE("mesh " + std::to_string(i));
    repair::ManifoldResult one, two;
    {
      tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 1);
      one = make_manifold(meshes[i]);
    }
    {
      tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 2);
      two = make_manifold(meshes[i]);
    }
    expect_same(one, two);
  }
}
