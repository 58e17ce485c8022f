// The sliver-mesh generator (sliver_meshes.hpp): its meshes are valid triangulations the
// unstructured mesher meshes whole, they do have slivers, and SnapMC surfaces on them have bad
// triangles (the input the quality pass must improve).
#include <gtest/gtest.h>

#include <cstdio>
#include <map>
#include <numbers>

#include <snapmc/mesher/unstructured_mesher.hpp>

#include "sliver_meshes.hpp"

using namespace snapmc;
using test_meshes::Domain;
using test_meshes::SliverOptions;

namespace {

const char* name(Domain d) { return d == Domain::Box ? "box" : d == Domain::LShape ? "L" : "hollow"; }

/// How many tets use each face (sorted corner ids); `volume` gets the tets' total volume.
std::map<std::array<std::int64_t, 3>, int> tet_faces(const UnstructuredGrid& g, double& volume) {
  std::map<std::array<std::int64_t, 3>, int> faces;
  volume = 0;
  for (std::size_t c = 0; c < g.num_cells(); ++c) {
    const auto* v = &g.connectivity[g.offsets[c]];
    volume += test_meshes::detail::vol6(g.points[v[0]], g.points[v[1]], g.points[v[2]], g.points[v[3]]) / 6;
    for (int k = 0; k < 4; ++k) {
      std::array<std::int64_t, 3> f{};
      for (int j = 0, n = 0; j < 4; ++j)
        if (j != k) f[n++] = v[j];
      std::sort(f.begin(), f.end());
      ++faces[f];
    }
  }
  return faces;
}

TEST(SliverMeshes, AreValidConformingTriangulationsOfTheirDomain) {
  for (auto dom : {Domain::Box, Domain::LShape, Domain::Hollow}) {
    SliverOptions o;
    o.domain = dom;
    o.n = 8;
    const UnstructuredGrid g = test_meshes::sliver_mesh(o);
    const auto s = test_meshes::tet_shape(g);
    EXPECT_EQ(s.nonpositive, 0u);
    EXPECT_GT(s.min_vol6_ratio, 0.0);
    // Conforming: every face in one or two tets; volumes add up to the domain's.
    double vol = 0;
    const auto faces = tet_faces(g, vol);
    for (const auto& [f, n] : faces) EXPECT_LE(n, 2);
    const double cubes = dom == Domain::Box ? 512 : dom == Domain::LShape ? 512 - 128 : 512 - 64;
    EXPECT_NEAR(vol, cubes, 1e-9 * cubes) << name(dom);
    EXPECT_EQ(g.num_cells(), static_cast<std::size_t>(6 * cubes));
  }
}

TEST(SliverMeshes, CurvedDomainsAreValidAndTheirOuterBoundaryIsAFacetedSphere) {
  for (auto dom : {Domain::Box, Domain::LShape, Domain::Hollow}) {
    SliverOptions o;
    o.domain = dom, o.n = 8, o.curved = true;
    const UnstructuredGrid g = test_meshes::sliver_mesh(o);
    EXPECT_EQ(test_meshes::tet_shape(g).nonpositive, 0u) << name(dom);
    double vol = 0;
    const auto faces = tet_faces(g, vol);
    // boundary faces: on the sphere of radius n·h/2 (all three corners), on the cavity's sphere
    // (hollow), or in one of the L's two inner planes x = c or y = c
    const double R = o.n * o.h / 2;
    std::size_t on_sphere = 0;
    for (const auto& [f, n] : faces) {
      EXPECT_LE(n, 2);
      if (n != 1) continue;
      int outer = 0, inner = 0, plane_x = 0, plane_y = 0;
      for (auto v : f) {
        const Point3& p = g.points[v];
        const double r = std::hypot(p[0] - R, p[1] - R, p[2] - R);
        outer += std::abs(r - R) < 1e-12 * R, inner += std::abs(r - R / 2) < 1e-12 * R;
        plane_x += p[0] == R, plane_y += p[1] == R;
      }
      on_sphere += outer == 3;
      EXPECT_TRUE(outer == 3 || (dom == Domain::Hollow && inner == 3) ||
                  (dom == Domain::LShape && (plane_x == 3 || plane_y == 3)))
          << name(dom) << ": a boundary face neither on the sphere nor on the domain's other boundary";
    }
    EXPECT_GT(on_sphere, 100u) << name(dom);
    const double ball = 4.0 / 3 * std::numbers::pi * R * R * R;  // the faceted ball is a little smaller
    if (dom == Domain::Box) {
      EXPECT_GT(vol, 0.9 * ball);
      EXPECT_LT(vol, ball);
    }
  }
}

TEST(SliverMeshes, HaveSliversAndTheMesherMeshesEveryCell) {
  for (auto dom : {Domain::Box, Domain::LShape, Domain::Hollow})
    for (double keep : {3e-2, 1e-3}) {
      SliverOptions o;
      o.domain = dom;
      o.n = 12;
      o.max_keep = keep;
      o.min_keep = keep / 10;
      o.seed = 3;
      const UnstructuredGrid g = test_meshes::sliver_mesh(o);
      const auto s = test_meshes::tet_shape(g);
      EXPECT_LT(s.min_dihedral_deg, 3.0);
      EXPECT_GT(s.slivers, g.num_cells() / 50);
      for (const char* field : {"radius", "gyroid"})
        for (double snap : {0.0, 0.3}) {
          mesher::UnstructuredMeshOptions mo;
          mo.field = field;
          mo.isovalue = std::string(field) == "radius" ? 0.37 * o.n * o.h : 0.2;
          mo.snap = snap;
          mesher::UnstructuredMeshStats st;
          const SurfaceMesh m = mesher::mesh_unstructured(g, mo, &st);
          EXPECT_EQ(st.cells_meshed, g.num_cells());
          EXPECT_EQ(st.mirrored_cells, 0u);
          EXPECT_EQ(st.skipped_degenerate + st.skipped_inverted + st.skipped_nonconvex + st.skipped_unsupported +
                        st.skipped_nonfinite + st.skipped_lower_dimensional,
                    0u);
          EXPECT_GT(m.num_triangles(), 100u);
          const auto a = test_meshes::triangle_angles(m);
          std::printf("  %-6s keep %.0e  tets %zu  min dihedral %.3f deg  min 6V/L3 %.1e  slivers(<5deg) %zu  | %s snap %.1f: "
                      "%zu tris, min angle %.3f deg, <10deg %zu, zero-area %zu\n",
                      name(dom), keep, s.tets, s.min_dihedral_deg, s.min_vol6_ratio, s.slivers, field, snap, m.num_triangles(),
                      a.min_angle_deg, a.below_10deg, a.degenerate);
          if (snap == 0.3) {
            EXPECT_LT(a.min_angle_deg, 5.0) << "expected bad SnapMC triangles";
          }
        }
    }
}

TEST(SliverMeshes, AreDeterministicPerSeed) {
  SliverOptions o;
  o.domain = Domain::Hollow;
  const auto a = test_meshes::sliver_mesh(o), b = test_meshes::sliver_mesh(o);
  EXPECT_EQ(a.points, b.points);
  EXPECT_EQ(a.connectivity, b.connectivity);
  o.seed = 2;
  EXPECT_NE(test_meshes::sliver_mesh(o).points, a.points);
}

}  // namespace
