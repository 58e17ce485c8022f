// The real meshes of ../shared/data/meshes (skipped when missing).
#include <gtest/gtest.h>

#include <filesystem>

#include <snapmc/formats/unstructured_io.hpp>
#include <snapmc/mesher/unstructured_mesher.hpp>
#include <snapmc/tablecache/generating_provider.hpp>

#include "unstructured_test_util.hpp"

using namespace snapmc;
using mesher::UnstructuredMeshOptions;
using mesher::UnstructuredMeshStats;

namespace {

std::filesystem::path shared(const std::string& rel) { return std::filesystem::path(SNAPMC_SHARED_DATA) / "meshes" / rel; }

#define LOAD_OR_SKIP(var, rel)                                                             \
  const auto var##_path = shared(rel);                                                     \
  if (!std::filesystem::exists(var##_path)) GTEST_SKIP() << "missing " << var##_path;      \
  const UnstructuredGrid var = formats::read_unstructured(var##_path)

double max_edge_length(const UnstructuredGrid& g) {
  double m = 0;
  for (std::size_t c = 0; c < g.num_cells(); ++c)
    for (auto i = g.offsets[c]; i < g.offsets[c + 1]; ++i)
      for (auto j = i + 1; j < g.offsets[c + 1]; ++j) {
        const auto& a = g.points[static_cast<std::size_t>(g.connectivity[static_cast<std::size_t>(i)])];
        const auto& b = g.points[static_cast<std::size_t>(g.connectivity[static_cast<std::size_t>(j)])];
        m = std::max(m, std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2])));
      }
  return m;  // all pairs of a cell: an upper bound of its edge lengths
}

Point3 bbox_centre(const UnstructuredGrid& g) {
  Point3 lo = g.points[0], hi = g.points[0];
  for (const auto& p : g.points)
    for (int d = 0; d < 3; ++d) {
      lo[static_cast<std::size_t>(d)] = std::min(lo[static_cast<std::size_t>(d)], p[static_cast<std::size_t>(d)]);
      hi[static_cast<std::size_t>(d)] = std::max(hi[static_cast<std::size_t>(d)], p[static_cast<std::size_t>(d)]);
    }
  return {(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2};
}

/// A distance field about the mesh point farthest from the mesh boundary, and a radius well inside.
double put_inner_ball(UnstructuredGrid& g, const std::string& name) {
  const auto bf = ut::boundary_face_ids(g);
  std::vector<char> on_boundary(g.num_points(), 0);
  for (const auto& f : bf)
    for (auto p : f) on_boundary[static_cast<std::size_t>(p)] = 1;
  std::vector<Point3> bpts;
  for (std::size_t p = 0; p < g.num_points(); ++p)
    if (on_boundary[p]) bpts.push_back(g.points[p]);
  double best = -1;
  Point3 ctr{};
  for (std::size_t p = 0; p < g.num_points(); p += 1 + g.num_points() / 2000) {
    double d = 1e300;
    for (const auto& b : bpts)
      d = std::min(d, std::hypot(g.points[p][0] - b[0], g.points[p][1] - b[1], g.points[p][2] - b[2]));
    if (d > best) best = d, ctr = g.points[p];
  }
  ctr = {ctr[0] + 1e-3 * best, ctr[1] + 0.7e-3 * best, ctr[2] + 0.3e-3 * best};  // off the mesh points
  ut::set_field(g, name, [&](const Point3& q, std::size_t) { return std::hypot(q[0] - ctr[0], q[1] - ctr[1], q[2] - ctr[2]); });
  return 0.6 * best;
}

}  // namespace

// gmsh meshes with `radius` at 0.3 (a sphere inside the domain).
TEST(UnstructuredReal, GmshRadiusSpheres) {
  for (const char* name : {"sphere", "box", "hex_pyr_tet", "wedges"}) {
    LOAD_OR_SKIP(g, std::string("gmsh/") + name + ".vtu");
    SCOPED_TRACE(name);
    // the field is the distance to the bounding-box centre
    const Point3 c = bbox_centre(g);
    const auto& rf = *std::find_if(g.point_fields.begin(), g.point_fields.end(), [](const PointField& f) { return f.name == "radius"; });
    for (std::size_t p = 0; p < g.num_points(); p += 97)
      EXPECT_NEAR(rf.values[p], std::hypot(g.points[p][0] - c[0], g.points[p][1] - c[1], g.points[p][2] - c[2]), 1e-9);
    UnstructuredMeshOptions o;
    o.isovalue = 0.3;
    o.field = "radius";
    UnstructuredMeshStats st;
    const auto m = mesher::mesh_unstructured(g, o, &st);
    EXPECT_EQ(st.cells_meshed, g.num_cells());
    EXPECT_GT(m.num_triangles(), 100u);
    EXPECT_TRUE(ut::EdgeCensus(m).closed_oriented_manifold_edges());
    EXPECT_TRUE(ut::manifold_vertices(m));
    EXPECT_EQ(ut::degenerate_triangles(m), 0u);
    const double L = max_edge_length(g);
    for (const auto& p : m.points) EXPECT_LE(std::abs(std::hypot(p[0] - c[0], p[1] - c[1], p[2] - c[2]) - 0.3), L);
    for (double snap : {0.1, 0.3, 0.5}) {
      o.snap = snap;
      std::vector<std::array<std::int64_t, 2>> src;
      o.vertex_sources = &src;
      const auto s = mesher::mesh_unstructured(g, o, &st);
      EXPECT_EQ(ut::degenerate_triangles(s), 0u) << snap;
      EXPECT_EQ(ut::EdgeCensus(s).boundary_edges(), 0u) << snap;
      EXPECT_LT(s.num_triangles(), m.num_triangles());
      // thread independence
      auto o1 = o;
      o1.threads = 1;
      o1.vertex_sources = nullptr;
      const auto s1 = mesher::mesh_unstructured(g, o1);
      EXPECT_EQ(s1.points, s.points);
      EXPECT_EQ(s1.triangles, s.triangles);
    }
  }
}

// Tetrahedra-only meshes without snapping: exactly vtkContourFilter's triangle count. Reference
// counts from Debian's python3-vtk9 (VTK 9.1.0): vtkXMLUnstructuredGridReader /
// vtkUnstructuredGridReader, vtkContourFilter with SetValue(0, iso) on the named point array,
// counting the output's VTK_TRIANGLE cells (none of these isovalues is a field value).
TEST(UnstructuredReal, TetMeshesMatchVtkContourFilter) {
  struct Case {
    const char* file;
    const char* field;
    double iso;
    std::size_t vtk_triangles;
  };
  const Case cases[] = {
      {"vtk-data/Tetrahedron.vtu", "DistanceToCenter", 0.5, 36}, {"vtk-data/Tetrahedron.vtu", "Polynomial", 3.3, 114},
      {"vtk-data/tetraMesh.vtk", "scalars", 0.5, 180},          {"vtk-data/tetraMesh.vtk", "scalars", 1.7, 180},
      {"gmsh/sphere.vtu", "radius", 0.3, 800},                   {"gmsh/sphere.vtu", "tangle", 0.1, 5529},
      {"gmsh/sphere.vtu", "gyroid", 0.05, 9334},                 {"gmsh/box.vtu", "radius", 0.3, 1286},
      {"gmsh/box.vtu", "tangle", 0.1, 5008},                     {"gmsh/box.vtu", "gyroid", 0.05, 7584},
  };
  for (const auto& c : cases) {
    const auto path = shared(c.file);
    if (!std::filesystem::exists(path)) {
      std::cout << "skipping missing " << path << "\n";
      continue;
    }
    const auto g = formats::read_unstructured(path);
    UnstructuredMeshOptions o;
    o.isovalue = c.iso;
    o.field = c.field;
    std::vector<std::array<std::int64_t, 2>> src;
    o.vertex_sources = &src;
    const auto m = mesher::mesh_unstructured(g, o);
    EXPECT_EQ(m.num_triangles(), c.vtk_triangles) << c.file << " " << c.field << " " << c.iso;
    EXPECT_EQ(ut::cracks_by_source(m, g, src), 0u) << c.file << " " << c.field;
    EXPECT_EQ(ut::degenerate_triangles(m), 0u);
  }
}

// Mixed meshes mesh without cracks: the surface's only boundary edges lie on the mesh boundary;
// an inner ball gives a closed surface.
TEST(UnstructuredReal, MixedMeshesHaveNoCracks) {
  tablecache::GeneratingTableProvider prov(SNAPMC_TABLE_CACHE);
  struct Case {
    const char* file;
    const char* field;  // nullptr: only the inner ball
    double iso;
  };
  const Case cases[] = {{"gmsh/hex_pyr_tet.vtu", "tangle", 0.1}, {"gmsh/hex_pyr_tet.vtu", "gyroid", 0.0},
                        {"gmsh/wedges.vtu", "gyroid", 0.05},     {"vtk-data/AngularSector.vtk", nullptr, 0},
                        {"vtk-data/uGridEx.vtk", "scalars", 2.5}, {"vtk-data/PentaHexa.vtk", "scalar2", 0},
                        {"vtk-data/hexa.vtk", "scalars", 0}};
  for (const auto& c : cases) {
    const auto path = shared(c.file);
    if (!std::filesystem::exists(path)) {
      std::cout << "skipping missing " << path << "\n";
      continue;
    }
    SCOPED_TRACE(c.file);
    auto g = formats::read_unstructured(path);
    const double r = put_inner_ball(g, "inner_ball");
    for (double snap : {0.0, 0.3}) {
      UnstructuredMeshOptions o;
      o.tables = &prov;
      o.snap = snap;
      std::vector<std::array<std::int64_t, 2>> src;
      o.vertex_sources = &src;
      UnstructuredMeshStats st;
      if (c.field) {
        o.field = c.field;
        o.isovalue = c.iso;
        if (c.iso == 0) {  // the field's median value
          const auto& f = std::find_if(g.point_fields.begin(), g.point_fields.end(), [&](const PointField& pf) { return pf.name == c.field; })->values;
          auto v = f;
          std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
          o.isovalue = v[v.size() / 2] + 1e-7 * (std::abs(v[v.size() / 2]) + 1);
        }
        const auto m = mesher::mesh_unstructured(g, o, &st);
        EXPECT_GT(m.num_triangles(), 0u) << c.field;
        EXPECT_EQ(ut::cracks_by_source(m, g, src), 0u) << c.field << " snap " << snap;
        EXPECT_EQ(ut::degenerate_triangles(m), 0u);
        if (std::string(c.file).find("uGridEx") != std::string::npos) {
          EXPECT_GT(st.skipped_lower_dimensional, 0u);
          // 2 hexahedra and 2 tetrahedra (the 8 other cells are 0-, 1- and 2-D)
          EXPECT_EQ(st.cells_by_type[12] + st.cells_by_type[10], 4u);
          EXPECT_EQ(st.cells_meshed, 4u);
          EXPECT_EQ(st.skipped_lower_dimensional, 8u);
        }
      }
      o.field = "inner_ball";
      o.isovalue = r;
      const auto b = mesher::mesh_unstructured(g, o, &st);
      // PentaHexa collapses 42 prisms around its axis (repeated point ids): skipped as degenerate
      std::uint64_t repeated = 0;
      for (std::size_t cc = 0; cc < g.num_cells(); ++cc) {
        std::vector<std::int64_t> ids(g.connectivity.begin() + g.offsets[cc], g.connectivity.begin() + g.offsets[cc + 1]);
        std::sort(ids.begin(), ids.end());
        repeated += std::adjacent_find(ids.begin(), ids.end()) != ids.end();
      }
      EXPECT_EQ(st.skipped_degenerate, repeated);
      EXPECT_EQ(st.skipped_inverted + st.skipped_nonconvex, 0u);
      if (r > 0 && std::string(c.file).find("uGridEx") == std::string::npos) {
        EXPECT_GT(b.num_triangles(), 0u);
        EXPECT_EQ(ut::EdgeCensus(b).boundary_edges(), 0u) << "inner ball, snap " << snap;
        if (snap == 0) {
          EXPECT_TRUE(ut::EdgeCensus(b).closed_oriented_manifold_edges());
        }
      }
      EXPECT_EQ(ut::degenerate_triangles(b), 0u);
    }
  }
}

// The Gmsh wedges (.msh, opposite base orientation to VTK's) are detected as mirror images and
// mesh like the .vtu copy of the same mesh.
TEST(UnstructuredReal, GmshWedgesAreMirrored) {
  LOAD_OR_SKIP(msh, "gmsh/wedges.msh");
  LOAD_OR_SKIP(vtu, "gmsh/wedges.vtu");
  auto a = msh;
  const Point3 c = bbox_centre(a);
  ut::set_field(a, "r", [&](const Point3& p, std::size_t) { return std::hypot(p[0] - c[0], p[1] - c[1], p[2] - c[2]); });
  UnstructuredMeshOptions o;
  o.isovalue = 0.3;
  o.field = "r";
  UnstructuredMeshStats st;
  const auto m = mesher::mesh_unstructured(a, o, &st);
  EXPECT_EQ(st.cells_by_type[13], a.num_cells());
  EXPECT_TRUE(ut::EdgeCensus(m).closed_oriented_manifold_edges());
  o.field = "radius";
  UnstructuredMeshStats sv;
  const auto mv = mesher::mesh_unstructured(vtu, o, &sv);
  EXPECT_EQ(sv.cells_by_type[13], vtu.num_cells());
  // whatever orientation the readers leave the wedges in, both copies mesh alike
  EXPECT_TRUE(st.mirrored_cells == 0 || st.mirrored_cells == a.num_cells());
  EXPECT_TRUE(sv.mirrored_cells == 0 || sv.mirrored_cells == vtu.num_cells());
  EXPECT_EQ(m.num_triangles(), mv.num_triangles());
  EXPECT_TRUE(ut::EdgeCensus(mv).closed_oriented_manifold_edges());
  // a copy with every wedge's corners in the opposite (mirrored) order meshes the same
  auto flipped = a;
  for (std::size_t cc = 0; cc < flipped.num_cells(); ++cc) {
    auto* w = flipped.connectivity.data() + flipped.offsets[cc];
    std::swap(w[1], w[2]);
    std::swap(w[4], w[5]);
  }
  o.field = "r";
  UnstructuredMeshStats sf;
  const auto mf = mesher::mesh_unstructured(flipped, o, &sf);
  EXPECT_EQ(sf.mirrored_cells + st.mirrored_cells, a.num_cells());
  EXPECT_EQ(mf.num_triangles(), m.num_triangles());
  EXPECT_TRUE(ut::EdgeCensus(mf).closed_oriented_manifold_edges());
  std::cout << "wedges: mirrored in .msh " << st.mirrored_cells << ", in .vtu " << sv.mirrored_cells << "\n";
}

// Ties everywhere on a mixed hexahedron/pyramid/tetrahedron mesh: the field rounded to a coarse
// step, isovalues on the steps, with and without snapping: no degenerate triangle, no crack,
// the same output for 1 and 2 threads.
TEST(UnstructuredReal, MixedMeshWithTies) {
  LOAD_OR_SKIP(g0, "gmsh/hex_pyr_tet.vtu");
  auto g = g0;
  const auto& tf = std::find_if(g.point_fields.begin(), g.point_fields.end(), [](const PointField& f) { return f.name == "tangle"; })->values;
  ut::set_field(g, "steps", [&](const Point3&, std::size_t i) { return std::round(tf[i] * 2) / 2; });
  for (double iso : {0.0, 0.5, 1.0, 0.25})
    for (double snap : {0.0, 0.2, 0.3, 0.5}) {
      UnstructuredMeshOptions o;
      o.field = "steps";
      o.isovalue = iso;
      o.snap = snap;
      std::vector<std::array<std::int64_t, 2>> src;
      o.vertex_sources = &src;
      o.threads = 1;
      const auto m = mesher::mesh_unstructured(g, o);
      EXPECT_EQ(ut::degenerate_triangles(m), 0u) << iso << " " << snap;
      EXPECT_EQ(ut::cracks_by_source(m, g, src), 0u) << iso << " " << snap;
      o.threads = 2;
      o.vertex_sources = nullptr;
      const auto m2 = mesher::mesh_unstructured(g, o);
      EXPECT_EQ(m2.points, m.points);
      EXPECT_EQ(m2.triangles, m.triangles);
    }
}
