// Unit and property tests of mesher::mesh_unstructured on meshes built in the test.
#include <gtest/gtest.h>

#include <random>

#include <snapmc/mesher/builtin_tables.hpp>
#include <snapmc/mesher/grid_mesher.hpp>
#include <snapmc/mesher/unstructured_mesher.hpp>
#include <snapmc/tablecache/generating_provider.hpp>

#include "unstructured_test_util.hpp"

using namespace snapmc;
using mesher::UnstructuredMeshOptions;
using mesher::UnstructuredMeshStats;
using ut::add_cell;

namespace {

UnstructuredMeshOptions opts(double iso, double snap = 0.0) {
  UnstructuredMeshOptions o;
  o.isovalue = iso;
  o.snap = snap;
  return o;
}

Volume volume_of(const UnstructuredGrid& g, int nx, int ny, int nz) {
  Volume v;
  v.dims = {nx, ny, nz};
  v.values = std::vector<double>(g.point_fields[0].values);
  return v;
}

}  // namespace

TEST(UnstructuredMesher, RejectsBadOptions) {
  auto g = ut::hex_grid(3, 3, 3);
  ut::set_field(g, "f", [](const Point3& p, std::size_t) { return p[0]; });
  EXPECT_THROW((void)mesher::mesh_unstructured(g, opts(0.5, 0.6)), std::invalid_argument);
  EXPECT_THROW((void)mesher::mesh_unstructured(g, opts(0.5, -0.1)), std::invalid_argument);
  EXPECT_THROW((void)mesher::mesh_unstructured(g, opts(std::nan(""))), std::invalid_argument);
  auto o = opts(0.5);
  o.field = "nope";
  try {
    (void)mesher::mesh_unstructured(g, o);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("nope"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("f"), std::string::npos);
  }
  o.field.clear();
  o.field_index = 3;
  EXPECT_THROW((void)mesher::mesh_unstructured(g, o), std::invalid_argument);
  auto bad = g;
  bad.point_fields[0].values.pop_back();
  EXPECT_THROW((void)mesher::mesh_unstructured(bad, opts(0.5)), std::invalid_argument);
  bad = g;
  bad.connectivity[5] = 1000;
  EXPECT_THROW((void)mesher::mesh_unstructured(bad, opts(0.5)), std::invalid_argument);
  bad = g;
  bad.offsets.pop_back();
  EXPECT_THROW((void)mesher::mesh_unstructured(bad, opts(0.5)), std::invalid_argument);
  bad = g;
  bad.point_fields[0].components = 3;
  EXPECT_THROW((void)mesher::mesh_unstructured(bad, opts(0.5)), std::invalid_argument);
}

// A regular grid given as hexahedra gives the grid mesher's triangles and positions, with and
// without snapping, ties included, whatever the duplicates policy.
TEST(UnstructuredMesher, HexMeshEqualsGridMesher) {
  const int nx = 7, ny = 6, nz = 5;
  for (unsigned seed : {1u, 2u, 3u}) {
    auto g = ut::hex_grid(nx, ny, nz);
    std::mt19937 rng(seed);
    ut::set_field(g, "f", [&](const Point3&, std::size_t) { return static_cast<double>(rng() % 4); });
    const Volume vol = volume_of(g, nx, ny, nz);
    for (double iso : {1.0, 1.5, 2.0})
      for (double snap : {0.0, 0.2, 0.3, 0.5})
        for (auto dup : {mesher::GridMeshOptions::Duplicates::KeepBoth, mesher::GridMeshOptions::Duplicates::KeepOne,
                         mesher::GridMeshOptions::Duplicates::DropBoth}) {
          mesher::GridMeshOptions go;
          go.isovalue = iso;
          go.snap = snap;
          go.table = &mesher::cube_table();
          go.duplicates = dup;
          const auto ref = mesher::mesh_grid(vol, go);
          auto uo = opts(iso, snap);
          uo.duplicates = dup;
          UnstructuredMeshStats st;
          const auto got = mesher::mesh_unstructured(g, uo, &st);
          SCOPED_TRACE("seed " + std::to_string(seed) + " iso " + std::to_string(iso) + " snap " + std::to_string(snap) +
                       " dup " + std::to_string(static_cast<int>(dup)));
          EXPECT_EQ(st.cells_by_type[12], static_cast<std::uint64_t>((nx - 1) * (ny - 1) * (nz - 1)));
          ASSERT_EQ(got.num_triangles(), ref.num_triangles());
          EXPECT_EQ(got.num_points(), ref.num_points());
          EXPECT_TRUE(ut::triangle_set(got, 1e-7) == ut::triangle_set(ref, 1e-7));
        }
  }
}

// Grid split into conforming tetrahedra (half of them mirror images): a smooth field inside gives
// a closed, consistently oriented 2-manifold; SnapMC keeps it free of degenerate triangles.
TEST(UnstructuredMesher, TetGridSphereIsClosed) {
  const int n = 12;
  auto g = ut::tet_grid(n, n, n, 0.1);
  ut::set_field(g, "r", [](const Point3& p, std::size_t) {
    return std::sqrt((p[0] - 0.5512) * (p[0] - 0.5512) + (p[1] - 0.4987) * (p[1] - 0.4987) + (p[2] - 0.5234) * (p[2] - 0.5234));
  });
  UnstructuredMeshStats st;
  const auto m = mesher::mesh_unstructured(g, opts(0.3317), &st);
  EXPECT_EQ(st.cells_by_type[10], static_cast<std::uint64_t>(6 * 11 * 11 * 11));
  EXPECT_EQ(st.mirrored_cells, st.cells_meshed / 2);
  EXPECT_GT(m.num_triangles(), 500u);
  ut::EdgeCensus ec(m);
  EXPECT_TRUE(ec.closed_oriented_manifold_edges());
  EXPECT_TRUE(ut::manifold_vertices(m));
  EXPECT_EQ(ut::degenerate_triangles(m), 0u);
  // outward orientation (triangles face '-', the inside): signed volume negative
  double vol = 0;
  for (const auto& t : m.triangles) {
    const auto& a = m.points[t[0]];
    const auto& b = m.points[t[1]];
    const auto& c = m.points[t[2]];
    vol += a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0]);
  }
  EXPECT_LT(vol, 0);
  for (double snap : {0.1, 0.3, 0.5}) {
    const auto s = mesher::mesh_unstructured(g, opts(0.3317, snap), &st);
    EXPECT_GT(st.snapped_vertices, 0u);
    EXPECT_EQ(ut::degenerate_triangles(s), 0u) << "snap " << snap;
  }
}

// Random jittered tetrahedral meshes with random fields with many ties.
TEST(UnstructuredMesher, RandomTetMeshProperties) {
  for (unsigned seed = 1; seed <= 6; ++seed) {
    const int n = 9;
    auto g = ut::tet_grid(n, n, n, 1.0, 0.12, seed);
    std::mt19937 rng(seed * 77);
    ut::set_field(g, "f", [&](const Point3& p, std::size_t) {
      const bool border = p[0] < 0.5 || p[1] < 0.5 || p[2] < 0.5 || p[0] > n - 1.5 || p[1] > n - 1.5 || p[2] > n - 1.5;
      return border ? 0.0 : static_cast<double>(rng() % 4);
    });
    UnstructuredMeshStats st;
    // generic isovalue, surface away from the mesh boundary: closed 2-manifold
    const auto m = mesher::mesh_unstructured(g, opts(1.5), &st);
    EXPECT_EQ(st.skipped_degenerate + st.skipped_inverted + st.skipped_nonconvex, 0u);
    ut::EdgeCensus ec(m);
    EXPECT_TRUE(ec.closed_oriented_manifold_edges()) << "seed " << seed;
    EXPECT_TRUE(ut::manifold_vertices(m)) << "seed " << seed;
    EXPECT_EQ(ut::degenerate_triangles(m), 0u);
    // isovalue on the ties, and snapping: no degenerate triangle, no crack
    for (double iso : {1.0, 2.0, 1.3})
      for (double snap : {0.0, 0.1, 0.3, 0.5}) {
        const auto s = mesher::mesh_unstructured(g, opts(iso, snap), &st);
        EXPECT_EQ(ut::degenerate_triangles(s), 0u) << "seed " << seed << " iso " << iso << " snap " << snap;
        EXPECT_EQ(ut::EdgeCensus(s).boundary_edges(), 0u) << "seed " << seed << " iso " << iso << " snap " << snap;
        // thread independence
        auto o1 = opts(iso, snap);
        o1.threads = 1;
        auto o3 = opts(iso, snap);
        o3.threads = 3;
        const auto a = mesher::mesh_unstructured(g, o1);
        const auto b = mesher::mesh_unstructured(g, o3);
        EXPECT_EQ(a.points, s.points);
        EXPECT_EQ(a.triangles, s.triangles);
        EXPECT_EQ(b.points, s.points);
        EXPECT_EQ(b.triangles, s.triangles);
      }
  }
}

// Every fixed cell type, alone: the patch is the table entry's, positions on the cell's edges.
TEST(UnstructuredMesher, EveryCellTypeAlone) {
  struct C {
    std::uint8_t type;
    const char* name;
    std::vector<Point3> pts;
  };
  const double s3 = std::sqrt(3.0);
  std::vector<C> cases = {
      {10, "tetrahedron", {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}}},
      {12, "cube", {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {0, 0, 1}, {1, 0, 1}, {0, 1, 1}, {1, 1, 1}}},
      {11, "cube", {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {0, 0, 1}, {1, 0, 1}, {0, 1, 1}, {1, 1, 1}}},
      {13, "wedge", {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {0, 1, 1}}},
      {14, "pyramid", {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.5, 0.5, 1}}},
  };
  C penta{15, "pentagonal-prism", {}}, hexa{16, "hexagonal-prism", {}};
  for (int z = 0; z < 2; ++z)
    for (int i = 0; i < 5; ++i)
      penta.pts.push_back({std::cos(2 * M_PI * i / 5), std::sin(2 * M_PI * i / 5), 1.0 * z});
  for (int z = 0; z < 2; ++z)
    for (int i = 0; i < 6; ++i) hexa.pts.push_back({std::cos(M_PI * i / 3), std::sin(M_PI * i / 3) * s3 / s3, 1.0 * z});
  cases.push_back(penta);
  cases.push_back(hexa);
  tablecache::GeneratingTableProvider prov(SNAPMC_TABLE_CACHE);
  for (const auto& c : cases) {
    UnstructuredGrid g;
    g.points = c.pts;
    std::vector<std::int64_t> ids;
    for (std::size_t i = 0; i < c.pts.size(); ++i) ids.push_back(static_cast<std::int64_t>(i));
    add_cell(g, c.type, ids);
    // labels: vertex 0 '+', 1 '=', the rest '-', plus a generic plane cut
    ut::set_field(g, "f", [](const Point3& p, std::size_t i) { return i == 0 ? 1.0 : (i == 1 ? 0.0 : -1.0 + 0.0 * p[0]); });
    ut::set_field(g, "g", [](const Point3& p, std::size_t) { return p[0] + 0.3 * p[1] + 0.2 * p[2]; });
    auto o = opts(0.0);
    o.tables = &prov;
    o.field = "f";
    UnstructuredMeshStats st;
    const auto m = mesher::mesh_unstructured(g, o, &st);
    SCOPED_TRACE(c.name);
    EXPECT_EQ(st.cells_meshed, 1u);
    EXPECT_EQ(st.mirrored_cells, 0u);
    const auto& T = prov.table_for({c.name, static_cast<int>(c.pts.size()), {}, {}, {}});
    std::size_t code = 2 + 3;  // vertex 0 '+', vertex 1 '='
    EXPECT_EQ(m.num_triangles(), T.entry(code).size());
    EXPECT_GT(m.num_triangles(), 0u);
    EXPECT_EQ(ut::degenerate_triangles(m), 0u);
    o.field = "g";
    o.isovalue = 0.45;
    const auto m2 = mesher::mesh_unstructured(g, o, &st);
    EXPECT_GT(m2.num_triangles(), 0u);
    EXPECT_EQ(ut::degenerate_triangles(m2), 0u);
    for (const auto& p : m2.points) EXPECT_NEAR(p[0] + 0.3 * p[1] + 0.2 * p[2], 0.45, 1e-12);
    // the mirrored point order (a reflected cell) is detected and meshed with flipped triangles
    for (auto& p : g.points) p[2] = -p[2];
    const auto m3 = mesher::mesh_unstructured(g, o, &st);
    EXPECT_EQ(st.mirrored_cells, 1u);
    ASSERT_EQ(m3.num_triangles(), m2.num_triangles());
    // reflected geometry + flipped triangles = the reflection of m2 with its orientation kept:
    // compare normals' z after reflecting back
    auto m3r = m3;
    for (auto& p : m3r.points) p[2] = -p[2];
    for (auto& t : m3r.triangles) std::swap(t[1], t[2]);
    EXPECT_TRUE(ut::triangle_set(m3r, 1e-9) == ut::triangle_set(m2, 1e-9));
  }
}

// Degenerate, inverted and lower-dimensional cells are skipped and counted.
TEST(UnstructuredMesher, SkipsBadCells) {
  UnstructuredGrid g;
  g.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 0}, {1, 1, 1}, {0.5, 0.5, 0}};
  add_cell(g, 10, {0, 1, 2, 3});        // fine
  add_cell(g, 10, {0, 1, 4, 2});        // flat: zero volume
  add_cell(g, 10, {0, 1, 1, 3});        // repeated id
  add_cell(g, 5, {0, 1, 2});            // triangle
  add_cell(g, 3, {0, 1});               // line
  add_cell(g, 1, {0});                  // vertex
  add_cell(g, 14, {0, 1, 4, 2, 6});     // pyramid with its apex in the base plane
  add_cell(g, 12, {0, 1, 2, 4, 3, 3, 3, 5});  // hexahedron, repeated ids
  add_cell(g, 25, {0, 1, 2, 3, 4, 5, 6, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0});  // quadratic: unsupported
  // a non-convex (dart) hexahedron: one top corner pushed below the bottom face's plane
  const std::int64_t b = static_cast<std::int64_t>(g.points.size());
  for (int c = 0; c < 8; ++c) g.points.push_back({3.0 + (c & 1), 1.0 * (c >> 1 & 1), 1.0 * (c >> 2 & 1)});
  g.points[static_cast<std::size_t>(b + 7)][2] = -0.5;
  add_cell(g, 12, {b, b + 1, b + 2, b + 3, b + 4, b + 5, b + 6, b + 7});
  ut::set_field(g, "f", [](const Point3& p, std::size_t) { return p[0] + p[1] + p[2]; });
  UnstructuredMeshStats st;
  const auto m = mesher::mesh_unstructured(g, opts(0.5), &st);
  EXPECT_EQ(st.cells_meshed, 1u);
  EXPECT_EQ(st.skipped_lower_dimensional, 3u);
  EXPECT_EQ(st.skipped_degenerate, 4u);
  EXPECT_EQ(st.skipped_unsupported, 1u);
  EXPECT_EQ(st.skipped_inverted + st.skipped_nonconvex, 1u);
  EXPECT_EQ(m.num_triangles(), 1u);
  // NaN values: cells touching them are skipped
  g.point_fields[0].values[3] = std::nan("");
  (void)mesher::mesh_unstructured(g, opts(0.5), &st);
  EXPECT_EQ(st.skipped_nonfinite, 1u);
}

// Wedge mesh (hexahedra split in two) with every other wedge in mirrored (Gmsh-like) order: same
// surface as all in VTK order.
TEST(UnstructuredMesher, MirroredWedgesSameSurface) {
  const int n = 8;
  UnstructuredGrid a, b;
  ut::grid_points(a, n, n, n, 1.0);
  b.points = a.points;
  int w = 0;
  for (int k = 0; k + 1 < n; ++k)
    for (int j = 0; j + 1 < n; ++j)
      for (int i = 0; i + 1 < n; ++i) {
        const auto id = [&](int di, int dj, int dk) { return ut::gid(n, n, i + di, j + dj, k + dk); };
        // two wedges over the triangles (00,10,01) and (10,11,01) of the xy square, extruded in z
        const std::vector<std::vector<std::int64_t>> ws = {
            {id(0, 0, 0), id(1, 0, 0), id(0, 1, 0), id(0, 0, 1), id(1, 0, 1), id(0, 1, 1)},
            {id(1, 0, 0), id(1, 1, 0), id(0, 1, 0), id(1, 0, 1), id(1, 1, 1), id(0, 1, 1)}};
        for (const auto& v : ws) {
          add_cell(a, 13, v);
          if (w++ % 2) add_cell(b, 13, {v[0], v[2], v[1], v[3], v[5], v[4]});
          else add_cell(b, 13, v);
        }
      }
  ut::set_field(a, "f", [](const Point3& p, std::size_t) { return std::sin(p[0]) + std::cos(0.7 * p[1]) + 0.3 * p[2]; });
  b.point_fields = a.point_fields;
  for (double snap : {0.0, 0.3}) {
    UnstructuredMeshStats sa, sb;
    const auto ma = mesher::mesh_unstructured(a, opts(1.2, snap), &sa);
    const auto mb = mesher::mesh_unstructured(b, opts(1.2, snap), &sb);
    EXPECT_EQ(sa.mirrored_cells, 0u);
    EXPECT_EQ(sb.mirrored_cells, sb.cells_meshed / 2);
    EXPECT_GT(ma.num_triangles(), 100u);
    // same vertices and triangle count (a quad of the patch inside a cell may be split by the
    // other diagonal in the mirrored order), no crack
    EXPECT_EQ(ma.num_triangles(), mb.num_triangles());
    auto pa = ma.points, pb = mb.points;
    std::sort(pa.begin(), pa.end());
    std::sort(pb.begin(), pb.end());
    EXPECT_EQ(pa, pb);
    EXPECT_EQ(ut::EdgeCensus(mb).boundary_edges(), ut::EdgeCensus(ma).boundary_edges());
    if (snap == 0) {
      EXPECT_EQ(ut::cracks(mb, b), 0u);
    }
    EXPECT_EQ(ut::degenerate_triangles(mb), 0u);
  }
}

// Hexahedra next to pyramids and tetrahedra sharing faces with '=' ties: flat quads are
// re-triangulated by global ids, so the surface has no crack.
TEST(UnstructuredMesher, MixedCellsShareFlatFaces) {
  // column of cubes; the top cube is split into 2 wedges? no: into a pyramid + 4 tets (apex at
  // the centre of the top), a conforming mixed mesh.
  for (unsigned seed = 1; seed <= 20; ++seed) {
    const int n = 5;
    UnstructuredGrid g;
    ut::grid_points(g, n, n, n, 1.0);
    std::mt19937 rng(seed);
    for (int k = 0; k + 1 < n; ++k)
      for (int j = 0; j + 1 < n; ++j)
        for (int i = 0; i + 1 < n; ++i) {
          const auto id = [&](int c) { return ut::gid(n, n, i + (c & 1), j + (c >> 1 & 1), k + (c >> 2 & 1)); };
          const int kind = static_cast<int>(rng() % 3);
          if (kind == 0) {
            std::vector<std::int64_t> ids;
            for (int c = 0; c < 8; ++c) ids.push_back(id(c));
            add_cell(g, 12, ids);
          } else {
            // 6 pyramids around the cube centre (a new point): faces are the cube's squares
            const auto ctr = static_cast<std::int64_t>(g.points.size());
            g.points.push_back({i + 0.5, j + 0.5, k + 0.5});
            const int faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
            for (const auto& f : faces) add_cell(g, 14, {id(f[0]), id(f[1]), id(f[2]), id(f[3]), ctr});
          }
        }
    ut::set_field(g, "f", [&](const Point3& p, std::size_t) {
      const bool border = p[0] < 0.5 || p[1] < 0.5 || p[2] < 0.5 || p[0] > n - 1.5 || p[1] > n - 1.5 || p[2] > n - 1.5;
      return border ? 0.0 : static_cast<double>(rng() % 3);
    });
    for (double snap : {0.0, 0.3})
      for (double iso : {1.0, 0.5}) {
        UnstructuredMeshStats st;
        const auto m = mesher::mesh_unstructured(g, opts(iso, snap), &st);
        EXPECT_EQ(st.skipped_degenerate + st.skipped_nonconvex + st.skipped_inverted, 0u);
        EXPECT_EQ(ut::EdgeCensus(m).boundary_edges(), 0u) << "seed " << seed << " iso " << iso;
        EXPECT_EQ(ut::degenerate_triangles(m), 0u);
      }
  }
}
