#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <map>
#include <numbers>
#include <random>
#include <stdexcept>

#include <snapmc/repair/manifold.hpp>
#include <snapmc/quality/analyze.hpp>

#include "test_meshes.hpp"

using namespace snapmc;
using repair::make_manifold;
namespace tmesh = snapmc::testmesh;

namespace {

// Sum over input edges used by two or more proper triangles of |k-m|, k and m the number of
// triangles using the edge in each direction: the least number of boundary edges any manifold
// output keeping the triangles must add to the input's (an output edge has at most one triangle
// each way, and only triangles of the same input edge can share its copies).
std::uint64_t forced_boundary(const SurfaceMesh& m) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::pair<int, int>> use;
  for (const auto& t : m.triangles) {
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;
    for (std::size_t j = 0; j < 3; ++j) {
      const std::uint32_t a = t[j], b = t[(j + 1) % 3];
      if (a < b)
        ++use[{a, b}].first;
      else
        ++use[{b, a}].second;
    }
  }
  std::uint64_t n = 0;
  for (const auto& [e, km] : use)
    if (km.first + km.second >= 2) n += static_cast<std::uint64_t>(std::abs(km.first - km.second));
  return n;
}

// Checks every promise of make_manifold and returns the analysis of the output.
quality::MeshQuality check_repair(const SurfaceMesh& in, const repair::ManifoldResult& r) {
  const auto qi = quality::analyze(in);
  const auto qo = quality::analyze(r.mesh);
  EXPECT_EQ(r.mesh.triangles.size(), in.triangles.size());
  EXPECT_EQ(r.source_point.size(), r.mesh.points.size());
  EXPECT_EQ(r.mesh.points.size(), in.points.size() + r.vertices_added);
  for (std::size_t t = 0; t < in.triangles.size(); ++t)
    for (std::size_t j = 0; j < 3; ++j) {
      const auto o = r.mesh.triangles[t][j];
      EXPECT_EQ(r.source_point[o], in.triangles[t][j]);
      EXPECT_EQ(r.mesh.points[o], in.points[in.triangles[t][j]]) << "corner moved";
    }
  EXPECT_EQ(qo.non_manifold_edges, 0u);
  EXPECT_EQ(qo.non_manifold_vertices, 0u);
  EXPECT_EQ(qo.inconsistent_edges, 0u);
  if (qi.boundary_edges == 0 && qi.inconsistent_edges == 0) {
    EXPECT_EQ(qo.boundary_edges, 0u) << "closed input opened";
  }
  EXPECT_GE(qo.boundary_edges, qi.boundary_edges);
  // No edge is opened beyond what the input forces: exactly |k-m| unpaired triangles per edge.
  const std::uint64_t forced = forced_boundary(in);
  EXPECT_EQ(r.unpaired_triangles, forced);
  if (r.degenerate_triangles == 0) {
    EXPECT_EQ(r.corners_detached, 0u);
    EXPECT_EQ(qo.boundary_edges, qi.boundary_edges + forced) << "an edge was opened";
  }
  // the same shape figures: triangles are unchanged
  EXPECT_EQ(qo.min_angle_deg, qi.min_angle_deg);
  EXPECT_EQ(qo.max_angle_deg, qi.max_angle_deg);
  EXPECT_EQ(qo.min_edge_length, qi.min_edge_length);
  EXPECT_EQ(qo.min_area, qi.min_area);
  EXPECT_EQ(qo.min_radius_ratio, qi.min_radius_ratio);
  EXPECT_EQ(qo.min_angle_histogram.counts, qi.min_angle_histogram.counts);
  EXPECT_EQ(qo.max_angle_histogram.counts, qi.max_angle_histogram.counts);
  EXPECT_EQ(qo.degenerate_triangles, qi.degenerate_triangles);
  EXPECT_EQ(qo.unreferenced_points, qi.unreferenced_points);
  return qo;
}

TEST(Manifold, ADetachedCornerOpensItsEdgeAtBothEnds) {
  // Cut out of SnapMC on a tetgen mesh (a blob, -pa2, gyroid field): vertex 3 with the unglued
  // edge {1, 3} (three triangles); step 4 detaches a corner of a triangle there at one end of an
  // edge, so that triangle no longer shares the edge, and the other end must not join its fans
  // through it either. Before, vertex 3 kept a closed fan and an open one on one copy: a
  // non-manifold vertex in the output (tests/repair/reference_manifold.cpp had the same rule).
  SurfaceMesh in;
  in.points = {{13.897694067602007, 11.031292632602668, 14.912885706067145},
      {14.816182434484013, 11.00250447321679, 14.375170126034819},
      {13.935488959353197, 11.314073848354715, 15},
      {14.294683354135076, 11.233160260938094, 14.57665459577059},
      {14.749037225486955, 10.750090697544822, 14.458801101559013},
      {14.435543163001256, 11.002369452120444, 14.510648754620236},
      {14.507264226317162, 10.79059639602481, 14.49945433136461},
      {14.599393797388201, 11.250615691154566, 14.307918775870288},
      {14.640699677312961, 11.022451793650683, 14.379933922530793},
      {14.29967824896397, 11.945674125783746, 14.175040520850981},
      {14.144557630439902, 11.834580997507601, 14.36581783572105},
      {14.474065999116183, 11.797680498762107, 14.096889970565822}};
  in.triangles = {{1, 8, 7}, {4, 5, 6}, {0, 2, 3}, {0, 3, 2}, {3, 7, 8}, {1, 3, 5}, {1, 5, 4}, {0, 3, 5}, {0, 5, 3}, {2, 10, 3}, {1, 4, 3}, {3, 6, 5}, {3, 11, 7}, {3, 9, 11}, {3, 10, 9}, {1, 3, 8}, {3, 4, 6}};
  const auto r = make_manifold(in);
  EXPECT_GE(r.corners_detached, 1u);
  const auto q = quality::analyze(r.mesh);
  EXPECT_EQ(q.non_manifold_vertices, 0u);
  EXPECT_EQ(q.non_manifold_edges, 0u);
  EXPECT_EQ(q.inconsistent_edges, 0u);
}

}  // namespace

TEST(Manifold, ManifoldInputUnchanged) {
  for (const auto& m : {tmesh::cube(), tmesh::sphere(1, 2), tmesh::square()}) {
    const auto r = make_manifold(m);
    check_repair(m, r);
    EXPECT_EQ(r.mesh.points, m.points);
    EXPECT_EQ(r.mesh.triangles, m.triangles);
    EXPECT_EQ(r.vertices_split, 0u);
    EXPECT_EQ(r.edges_unglued, 0u);
  }
  const auto r = make_manifold(tmesh::square());
  EXPECT_EQ(quality::analyze(r.mesh).boundary_edges, 4u);
}

TEST(Manifold, TwoCubesSharingAnEdge) {
  tmesh::Builder b;
  b.add(tmesh::cube({0, 0, 0}));
  b.add(tmesh::cube({1, 1, 0}));
  ASSERT_EQ(quality::analyze(b.mesh).non_manifold_edges, 1u);
  const auto r = make_manifold(b.mesh);
  const auto q = check_repair(b.mesh, r);
  EXPECT_EQ(q.components, 2u);
  EXPECT_EQ(q.euler_characteristic, 4);
  EXPECT_EQ(r.edges_unglued, 1u);
  EXPECT_EQ(r.edges_opened, 0u);
  EXPECT_EQ(r.vertices_split, 2u);
  EXPECT_EQ(r.vertices_added, 2u);
}

TEST(Manifold, BowTieVertex) {
  tmesh::Builder b;
  b.add(tmesh::tetrahedron({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}));
  b.add(tmesh::tetrahedron({0, 0, 0}, {-1, 0, 0}, {0, -1, 0}, {0, 0, -1}));
  const auto r = make_manifold(b.mesh);
  const auto q = check_repair(b.mesh, r);
  EXPECT_EQ(q.components, 2u);
  EXPECT_EQ(q.euler_characteristic, 4);
  EXPECT_EQ(r.vertices_split, 1u);
  EXPECT_EQ(r.edges_unglued, 0u);
}

TEST(Manifold, TwoCubesSharingAFace) {
  tmesh::Builder b;
  b.add(tmesh::cube({0, 0, 0}));
  b.add(tmesh::cube({1, 0, 0}));
  const auto qi = quality::analyze(b.mesh);
  ASSERT_EQ(qi.opposite_duplicate_pairs, 2u);
  const auto r = make_manifold(b.mesh);
  const auto q = check_repair(b.mesh, r);
  // the glued face goes back to each cube: two separate closed cubes
  EXPECT_EQ(q.components, 2u);
  EXPECT_EQ(q.euler_characteristic, 4);
  EXPECT_EQ(r.mesh.points.size(), 16u);
  EXPECT_EQ(r.vertices_split, 4u);
  EXPECT_EQ(q.duplicate_triangles, 0u);
}

TEST(Manifold, CollapsedSheetAlone) {
  SurfaceMesh m;
  m.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.triangles = {{0, 1, 2}, {0, 2, 1}};
  const auto r = make_manifold(m);
  const auto q = check_repair(m, r);
  EXPECT_EQ(r.mesh.triangles, m.triangles);
  EXPECT_EQ(q.euler_characteristic, 2);
  EXPECT_EQ(q.boundary_edges, 0u);
}

TEST(Manifold, CollapsedSheetOfManyPairs) {
  // A flat patch doubled with opposite orientation: a thin closed surface (interior edges have
  // four coplanar triangles in two balanced groups: the ambiguous case, where each layer must
  // continue through the edge rather than every duplicate pair closing up on its own).
  const auto p = tmesh::plane(1, 1, 0, 3);
  SurfaceMesh m = p;
  for (auto t : p.triangles) m.triangles.push_back({t[0], t[2], t[1]});
  const auto r = make_manifold(m);
  const auto q = check_repair(m, r);
  // every piece is a thin sphere; a chord between two rim vertices cuts the sheet (both layers
  // cannot use the same two rim vertices twice), so the 3x3 patch falls into a few pieces
  EXPECT_EQ(q.euler_characteristic, 2 * static_cast<std::int64_t>(q.components));
  EXPECT_LE(q.components, 5u);
  EXPECT_GT(r.ambiguous_edges, 0u);
  EXPECT_EQ(r.corners_detached, 0u);

  // a 4x4 patch whose rim is not triangulated by chords stays one piece when the rim cells'
  // diagonals all touch an interior vertex: here just check the same invariants
  const auto p4 = tmesh::plane(1, 1, 0, 4);
  SurfaceMesh m4 = p4;
  for (auto t : p4.triangles) m4.triangles.push_back({t[0], t[2], t[1]});
  const auto r4 = make_manifold(m4);
  const auto q4 = check_repair(m4, r4);
  EXPECT_EQ(q4.euler_characteristic, 2 * static_cast<std::int64_t>(q4.components));
  EXPECT_EQ(r4.corners_detached, 0u);
}

TEST(Manifold, EdgeWithSixTriangles) {
  // three tetrahedra around the z axis edge, in disjoint sectors
  tmesh::Builder b;
  const Point3 u{0, 0, 0}, v{0, 0, 1};
  for (int i = 0; i < 3; ++i) {
    const double a0 = 2.0 * std::numbers::pi * i / 3.0, a1 = a0 + 1.0;
    b.add(tmesh::tetrahedron(u, v, {std::cos(a0), std::sin(a0), 0.3}, {std::cos(a1), std::sin(a1), 0.6}));
  }
  const auto qi = quality::analyze(b.mesh);
  ASSERT_EQ(qi.non_manifold_edges, 1u);
  const auto r = make_manifold(b.mesh);
  const auto q = check_repair(b.mesh, r);
  EXPECT_EQ(q.components, 3u);
  EXPECT_EQ(q.euler_characteristic, 6);
  EXPECT_EQ(r.vertices_split, 2u);
  EXPECT_EQ(r.vertices_added, 4u);
}

TEST(Manifold, NearlyCoplanarFacesOrderedExactly) {
  // Two tetrahedra on a skew edge whose facing faces differ by a tiny angle (1e-12 rad, then
  // 1e-15): the angular order is decided by the exact predicate, never a tolerance.
  for (double eps : {1e-12, 1e-15}) {
    const Point3 u{0.1, 0.2, 0.3}, v{1.7, 0.9, 2.3};
    const double e[3] = {v[0] - u[0], v[1] - u[1], v[2] - u[2]};
    // p, q: an orthonormal-ish frame perpendicular to e
    double p[3] = {e[1], -e[0], 0};
    double q[3] = {e[1] * p[2] - e[2] * p[1], e[2] * p[0] - e[0] * p[2], e[0] * p[1] - e[1] * p[0]};
    const double lp = std::sqrt(p[0] * p[0] + p[1] * p[1]), lq = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
    for (double& x : p) x /= lp;
    for (double& x : q) x /= lq;
    auto at = [&](double s, double th) {
      return Point3{u[0] + s * e[0] + std::cos(th) * p[0] + std::sin(th) * q[0],
                    u[1] + s * e[1] + std::cos(th) * p[1] + std::sin(th) * q[1],
                    u[2] + s * e[2] + std::cos(th) * p[2] + std::sin(th) * q[2]};
    };
    tmesh::Builder b;
    b.add(tmesh::tetrahedron(u, v, at(0.4, -1.0), at(0.5, 0.0)));
    b.add(tmesh::tetrahedron(u, v, at(0.5, eps), at(0.6, 1.0)));
    const auto r = make_manifold(b.mesh);
    const auto q2 = check_repair(b.mesh, r);
    EXPECT_EQ(q2.components, 2u) << eps;
    EXPECT_EQ(q2.euler_characteristic, 4) << eps;
    EXPECT_EQ(r.corners_detached, 0u);
  }
}

TEST(Manifold, FinOnACubeEdge) {
  // a collapsed '=' facet (opposite pair) hanging off a cube edge, outside the cube
  tmesh::Builder b;
  b.add(tmesh::cube({0, 0, 0}));
  SurfaceMesh fin;
  fin.points = {{1, 1, 0}, {1, 1, 1}, {2, 2, 0.5}};
  fin.triangles = {{0, 1, 2}, {0, 2, 1}};
  b.add(fin);
  const auto r = make_manifold(b.mesh);
  const auto q = check_repair(b.mesh, r);
  EXPECT_EQ(q.components, 2u);
  EXPECT_EQ(q.euler_characteristic, 4);
  EXPECT_EQ(q.opposite_duplicate_pairs, 1u);  // the fin is a thin closed surface of its own
}

TEST(Manifold, FinOfManyPairsOnACubeEdge) {
  // a collapsed sheet of 2x2 cells doubled, hanging off a cube edge (x = y = 1) outside the cube:
  // the sheet stays one thin closed surface and the cube stays a cube
  tmesh::Builder b;
  b.add(tmesh::cube({0, 0, 0}));
  SurfaceMesh fin;
  for (int j = 0; j <= 2; ++j)
    for (int i = 0; i <= 2; ++i) fin.points.push_back({1.0 + 0.5 * i, 1.0 + 0.5 * i, 0.5 * j});
  auto id = [](int i, int j) { return std::uint32_t(j * 3 + i); };
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i < 2; ++i) {
      for (auto t : {std::array<std::uint32_t, 3>{id(i, j), id(i + 1, j), id(i + 1, j + 1)},
                     std::array<std::uint32_t, 3>{id(i, j), id(i + 1, j + 1), id(i, j + 1)}}) {
        fin.triangles.push_back(t);
        fin.triangles.push_back({t[0], t[2], t[1]});
      }
    }
  b.add(fin);
  const auto r = make_manifold(b.mesh);
  const auto q = check_repair(b.mesh, r);
  // the sheet is cut at its two rim-to-rim chords into thin spheres; the cube keeps its own
  // vertices, shared with no fin triangle
  EXPECT_EQ(q.euler_characteristic, 2 * static_cast<std::int64_t>(q.components));
  EXPECT_EQ(q.components, 4u);
  std::vector<std::uint8_t> cube_vertex(r.mesh.points.size(), 0);
  for (std::size_t t = 0; t < 12; ++t)
    for (auto v : r.mesh.triangles[t]) cube_vertex[v] = 1;
  for (std::size_t t = 12; t < r.mesh.triangles.size(); ++t)
    for (auto v : r.mesh.triangles[t]) EXPECT_FALSE(cube_vertex[v]);
}

TEST(Manifold, InconsistentEdgeBecomesBoundary) {
  auto m = tmesh::cube();
  std::swap(m.triangles[0][1], m.triangles[0][2]);
  const auto r = make_manifold(m);
  const auto q = check_repair(m, r);
  EXPECT_EQ(q.boundary_edges, 6u);
  EXPECT_EQ(r.edges_unglued, 3u);
}

TEST(Manifold, SeparateMovesOnlySplitVertices) {
  tmesh::Builder b;
  b.add(tmesh::cube({0, 0, 0}));
  b.add(tmesh::cube({1, 1, 0}));
  repair::ManifoldOptions opt;
  opt.separate = 0.01;
  const auto r = make_manifold(b.mesh, opt);
  ASSERT_EQ(r.vertices_split, 2u);
  std::size_t moved = 0;
  for (std::size_t i = 0; i < r.mesh.points.size(); ++i) {
    const auto& p = r.mesh.points[i];
    const auto& s = b.mesh.points[r.source_point[i]];
    const double d = std::sqrt((p[0] - s[0]) * (p[0] - s[0]) + (p[1] - s[1]) * (p[1] - s[1]) + (p[2] - s[2]) * (p[2] - s[2]));
    if (d > 0) {
      ++moved;
      EXPECT_NEAR(d, 0.01, 1e-12);
    }
  }
  EXPECT_EQ(moved, 4u);
  // the copies moved apart: no two points coincide any more
  for (std::size_t i = 0; i < r.mesh.points.size(); ++i)
    for (std::size_t j = i + 1; j < r.mesh.points.size(); ++j) EXPECT_NE(r.mesh.points[i], r.mesh.points[j]);
  EXPECT_THROW((void)make_manifold(b.mesh, {-1.0}), std::invalid_argument);
}

TEST(Manifold, DegenerateAndBadInput) {
  SurfaceMesh m = tmesh::cube();
  m.triangles.push_back({0, 0, 7});
  const auto r = make_manifold(m);
  EXPECT_EQ(r.degenerate_triangles, 1u);
  EXPECT_EQ(r.mesh.triangles.size(), 13u);
  const auto q = quality::analyze(r.mesh);
  EXPECT_EQ(q.non_manifold_edges, 0u);
  m.triangles.push_back({0, 1, 99});
  EXPECT_THROW((void)make_manifold(m), std::invalid_argument);
}

// Random unions of closed shapes glued at shared lattice vertices, edges and faces: unit cubes
// on a lattice, and corner tetrahedra in free cells (their faces overlap the neighbouring cubes'
// face triangles partially: coincident but different triangles around an edge).
TEST(Manifold, RandomGluedUnions) {
  std::mt19937 rng(12345);
  for (int trial = 0; trial < 60; ++trial) {
    const int n = 2 + trial % 3;  // lattice n x n x n
    const double p_cube = 0.25 + 0.05 * (trial % 7);
    std::uniform_real_distribution<double> U(0, 1);
    tmesh::Builder b;
    int shapes = 0;
    for (int z = 0; z < n; ++z)
      for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
          const double r = U(rng);
          const Point3 lo{double(x), double(y), double(z)};
          if (r < p_cube) {
            b.add(tmesh::cube(lo));
            ++shapes;
          } else if (r < p_cube + 0.15) {
            // a tetrahedron at one of the cell's corners
            const int c = static_cast<int>(U(rng) * 8) % 8;
            const Point3 o{lo[0] + (c & 1), lo[1] + ((c >> 1) & 1), lo[2] + ((c >> 2) & 1)};
            const double sx = (c & 1) ? -1 : 1, sy = ((c >> 1) & 1) ? -1 : 1, sz = ((c >> 2) & 1) ? -1 : 1;
            b.add(tmesh::tetrahedron(o, {o[0] + sx, o[1], o[2]}, {o[0], o[1] + sy, o[2]}, {o[0], o[1], o[2] + sz}));
            ++shapes;
          }
        }
    if (shapes == 0) continue;
    const auto r = make_manifold(b.mesh);
    SCOPED_TRACE("trial " + std::to_string(trial));
    const auto q = check_repair(b.mesh, r);
    EXPECT_EQ(q.components, static_cast<std::uint64_t>(shapes));
    EXPECT_EQ(q.euler_characteristic, 2 * shapes);
    EXPECT_EQ(r.corners_detached, 0u);
    // deterministic
    const auto r2 = make_manifold(b.mesh);
    EXPECT_EQ(r2.mesh.triangles, r.mesh.triangles);
  }
}

// Random shapes glued at random shared vertices (not on a lattice): spheres and tetrahedra
// sharing vertices and edges picked from the ones already built.
TEST(Manifold, RandomGluedAtVerticesAndEdges) {
  std::mt19937 rng(777);
  std::uniform_real_distribution<double> U(-1, 1);
  for (int trial = 0; trial < 40; ++trial) {
    tmesh::Builder b;
    b.add(tmesh::tetrahedron({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}));
    int shapes = 1;
    for (int s = 0; s < 4; ++s) {
      // pick a vertex or an edge of the mesh so far, glue a new tetrahedron to it on the outside
      const auto& t = b.mesh.triangles[std::uniform_int_distribution<std::size_t>(0, b.mesh.triangles.size() - 1)(rng)];
      const Point3 a = b.mesh.points[t[0]], c = b.mesh.points[t[1]], d = b.mesh.points[t[2]];
      const double u[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
      const double v[3] = {d[0] - a[0], d[1] - a[1], d[2] - a[2]};
      const double nrm[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
      auto off = [&](double k) {
        return Point3{a[0] + k * nrm[0] + 0.3 * U(rng), a[1] + k * nrm[1] + 0.3 * U(rng), a[2] + k * nrm[2] + 0.3 * U(rng)};
      };
      if (s % 2 == 0)
        b.add(tmesh::tetrahedron(a, off(2), off(3), off(4)));  // shares a vertex
      else
        b.add(tmesh::tetrahedron(a, c, off(2), off(3)));  // shares an edge
      ++shapes;
    }
    SCOPED_TRACE("trial " + std::to_string(trial));
    const auto r = make_manifold(b.mesh);
    const auto q = check_repair(b.mesh, r);
    EXPECT_EQ(q.euler_characteristic % 2, 0);
  }
}

TEST(Manifold, CheckerboardOfEdgeSharingCubes) {
  // many glued cubes: a 40^3 checkerboard (cubes share only edges) = 32000 cubes, 384k triangles
  tmesh::Builder b;
  const int n = 40;
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x)
        if ((x + y + z) % 2 == 0) b.add(tmesh::cube({double(x), double(y), double(z)}));
  const auto r = make_manifold(b.mesh);
  const auto q = quality::analyze(r.mesh);
  EXPECT_EQ(q.components, 32000u);
  EXPECT_EQ(q.non_manifold_edges, 0u);
  EXPECT_EQ(q.non_manifold_vertices, 0u);
  EXPECT_EQ(q.boundary_edges, 0u);
}

TEST(Manifold, TakenByValueRewritesTheInputArraysInPlace) {
  // glued cubes (split vertices, unglued edges) with normals; the by-value call must give what the
  // copying one gives, in the arrays it was handed when they have the room for the copies
  tmesh::Builder b;
  for (int x = 0; x < 6; ++x) b.add(tmesh::cube({double(x), double(x % 2), 0.0}));
  b.mesh.normals.resize(b.mesh.points.size());
  for (std::size_t i = 0; i < b.mesh.normals.size(); ++i) b.mesh.normals[i] = {float(i), 0.5f, -1.0f};
  const auto by_ref = make_manifold(b.mesh);
  ASSERT_GT(by_ref.vertices_added, 0u);
  SurfaceMesh in = b.mesh;
  in.points.reserve(in.points.size() + by_ref.vertices_added);
  in.normals.reserve(in.normals.size() + by_ref.vertices_added);
  const void* tris = in.triangles.data();
  const void* pts = in.points.data();
  const void* nrm = in.normals.data();
  const auto by_value = make_manifold(std::move(in));
  EXPECT_EQ(by_value.mesh.triangles, by_ref.mesh.triangles);
  EXPECT_EQ(by_value.mesh.points, by_ref.mesh.points);
  EXPECT_EQ(by_value.mesh.normals, by_ref.mesh.normals);
  EXPECT_EQ(by_value.source_point, by_ref.source_point);
  EXPECT_EQ(by_value.mesh.triangles.data(), tris);
  EXPECT_EQ(by_value.mesh.points.data(), pts);
  EXPECT_EQ(by_value.mesh.normals.data(), nrm);
  // normals not one per point are dropped, as by the copying call
  SurfaceMesh odd = b.mesh;
  odd.normals.pop_back();
  EXPECT_TRUE(make_manifold(std::move(odd)).mesh.normals.empty());
}

TEST(Manifold, HeadsqEdgeWhosePairingJoinsBothFans) {
  // Extracted from SnapMC output on headsq (iso 1000, snap 0.3) and reduced to 11 triangles.
  // Edge {1,2} has four triangles, alternating in direction, and the angular pairing across its
  // positive sectors puts all four into one fan at vertex 1 and one fan at vertex 2 (the rest of
  // the patch joins them around both ends), so the output would use the edge twice. The final
  // check used to detach corners there, opening 4 boundary edges and leaving a non-manifold
  // vertex; exchanging the partners of the two pairs opens nothing.
  SurfaceMesh m;
  m.points = {{38.28501529051988, 128, 15},
              {38.284438608010504, 131.20000000000002, 16.5},
              {41.600000000000001, 132.15182481751825, 15},
              {41.600000000000001, 128, 14.62081005586592},
              {38.908687615526809, 128, 16.5},
              {43.556448911222788, 131.20000000000002, 16.5},
              {38.400000000000006, 134.40000000000001, 14.883749999999999},
              {41.600000000000001, 133.60329218106997, 16.5},
              {39.424773413897285, 128, 18},
              {39.309149277688604, 131.20000000000002, 18},
              {41.600000000000001, 135.31428571428572, 18}};
  m.triangles = {{0, 1, 2}, {3, 2, 1}, {3, 1, 4}, {3, 5, 2}, {2, 1, 6},  {2, 7, 1},
                 {2, 5, 7}, {4, 1, 8}, {1, 9, 8}, {1, 7, 10}, {1, 10, 9}};
  const auto r = make_manifold(m);
  const auto qi = quality::analyze(m);
  const auto q = check_repair(m, r);
  EXPECT_EQ(qi.boundary_edges, 11u);
  EXPECT_EQ(q.boundary_edges, qi.boundary_edges) << "an edge was opened";
  EXPECT_EQ(r.edges_unglued, 1u);
  EXPECT_EQ(r.edges_opened, 0u);
  EXPECT_EQ(r.pairs_exchanged, 1u);
  EXPECT_EQ(r.corners_detached, 0u);
  EXPECT_EQ(r.vertices_split, 2u);  // both ends of the edge

  // Two disjoint copies (the second shifted along x, appended after the first): each is
  // repaired on its own, independent of the vertex and triangle numbering.
  SurfaceMesh m2 = m;
  const auto n = static_cast<std::uint32_t>(m.points.size());
  for (const auto& p : m.points) m2.points.push_back({p[0] + 100.0, p[1], p[2]});
  for (const auto& t : m.triangles) m2.triangles.push_back({t[0] + n, t[1] + n, t[2] + n});
  const auto r2 = make_manifold(m2);
  const auto q2 = check_repair(m2, r2);
  EXPECT_EQ(q2.boundary_edges, 2 * qi.boundary_edges);
  EXPECT_EQ(r2.pairs_exchanged, 2u);
  EXPECT_EQ(r2.corners_detached, 0u);
}

TEST(Manifold, OpenTriangleOnACubeEdgeAddsOneBoundaryEdge) {
  // A single open triangle glued to a cube edge: that edge has three triangles (two one way,
  // one the other), so one of them must keep a copy of the edge to itself. The input counts the
  // edge as non-manifold, not boundary: the output has exactly one boundary edge more (|2-1|),
  // and nothing else opens.
  tmesh::Builder b;
  b.add(tmesh::cube({0, 0, 0}));
  SurfaceMesh fin;
  fin.points = {{1, 1, 0}, {1, 1, 1}, {2, 2, 0.5}};
  fin.triangles = {{0, 1, 2}};
  b.add(fin);
  const auto qi = quality::analyze(b.mesh);
  EXPECT_EQ(qi.boundary_edges, 2u);
  EXPECT_EQ(qi.non_manifold_edges, 1u);
  for (bool flip : {false, true}) {
    SurfaceMesh m = b.mesh;
    if (flip) std::swap(m.triangles.back()[1], m.triangles.back()[2]);
    const auto r = make_manifold(m);
    const auto q = check_repair(m, r);
    EXPECT_EQ(q.boundary_edges, 3u);
    EXPECT_EQ(r.edges_unglued, 1u);
    EXPECT_EQ(r.edges_opened, 1u);
    EXPECT_EQ(r.unpaired_triangles, 1u);
    EXPECT_EQ(r.corners_detached, 0u);
  }
}

TEST(Manifold, BonsaiRimOfClippedSheetsGluedAtTheVolumeBorder) {
  // Extracted from SnapMC output on bonsai (iso 30, snap 0.3): the triangles around an edge on
  // the volume border (z = 0) where the open rim of a clipped sheet is glued to collapsed '='
  // pairs. Bonsai's 766 (γ = 0.3) or 257 (γ = 0.1) "opened" edges are all of this kind: edges
  // with 3 triangles, 2 one way and 1 the other, so each must leave one triangle unpaired. The
  // output has exactly sum |k-m| more boundary edges than the input counts, never more.
  SurfaceMesh m;
  m.points = {{114, 0.28000000000000003, 0}, {113, 0.33333333333333331, 0}, {114, 0.21428571428571427, 1},
              {113, 0.29166666666666669, 1}, {115, 0.10000000000000001, 1}, {115, 0.17391304347826086, 0},
              {114, 0.16129032258064516, 2}, {115, 0.090909090909090912, 2}};
  m.triangles = {{0, 1, 2}, {1, 3, 2}, {0, 2, 4}, {0, 4, 5}, {0, 4, 2}, {0, 5, 4},
                 {3, 6, 2}, {3, 2, 6}, {2, 6, 7}, {2, 7, 4}, {2, 7, 6}, {2, 4, 7}};
  const auto qi = quality::analyze(m);
  EXPECT_EQ(qi.boundary_edges, 2u);
  EXPECT_EQ(forced_boundary(m), 2u);
  const auto r = make_manifold(m);
  const auto q = check_repair(m, r);
  EXPECT_EQ(q.boundary_edges, 4u);
  EXPECT_EQ(r.unpaired_triangles, 2u);
  EXPECT_EQ(r.corners_detached, 0u);
}
