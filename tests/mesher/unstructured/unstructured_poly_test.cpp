// Polyhedron cells (VTK 42): combinatorial identification, catalogue matching, generated tables.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <snapmc/mesher/unstructured_mesher.hpp>
#include <snapmc/tablecache/generating_provider.hpp>

#include "unstructured_test_util.hpp"

using namespace snapmc;
using mesher::UnstructuredMeshOptions;
using mesher::UnstructuredMeshStats;

namespace {

UnstructuredMeshOptions opts(double iso, double snap = 0.0, const mesher::TableProvider* t = nullptr) {
  UnstructuredMeshOptions o;
  o.isovalue = iso;
  o.snap = snap;
  o.tables = t;
  return o;
}

// Faces of the bit-order cube as cycles (outward), over local ids.
const std::vector<std::vector<int>> kCubeFaces = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};

}  // namespace

TEST(CanonicalCode, IdentifiesCombinatorialTypes) {
  std::vector<int> order;
  const auto cube = mesher::polyhedron_canonical_code(kCubeFaces, 8, &order);
  ASSERT_FALSE(cube.empty());
  EXPECT_EQ(order.size(), 8u);
  // relabelled and reoriented: same code
  const std::vector<int> perm{5, 2, 7, 0, 3, 6, 1, 4};
  std::vector<std::vector<int>> relabelled;
  for (auto f : kCubeFaces) {
    for (auto& v : f) v = perm[static_cast<std::size_t>(v)];
    std::reverse(f.begin(), f.end());
    relabelled.push_back(f);
  }
  EXPECT_EQ(mesher::polyhedron_canonical_code(relabelled, 8), cube);
  // a pentagonal pyramid differs from the cube and from a wedge
  const std::vector<std::vector<int>> ppyr{{0, 4, 3, 2, 1}, {0, 1, 5}, {1, 2, 5}, {2, 3, 5}, {3, 4, 5}, {4, 0, 5}};
  const std::vector<std::vector<int>> wedge{{0, 2, 1}, {3, 4, 5}, {0, 1, 4, 3}, {1, 2, 5, 4}, {2, 0, 3, 5}};
  EXPECT_NE(mesher::polyhedron_canonical_code(ppyr, 6), mesher::polyhedron_canonical_code(wedge, 6));
  EXPECT_FALSE(mesher::polyhedron_canonical_code(wedge, 6).empty());
  // invalid: an open surface, inconsistent orientation
  EXPECT_TRUE(mesher::polyhedron_canonical_code({{0, 1, 2}, {0, 2, 3}, {0, 3, 1}}, 4).empty());
  EXPECT_TRUE(mesher::polyhedron_canonical_code({{0, 1, 2}, {0, 2, 3}, {0, 3, 1}, {1, 2, 3}}, 4).empty());
  EXPECT_FALSE(mesher::polyhedron_canonical_code({{0, 2, 1}, {0, 3, 2}, {0, 1, 3}, {1, 2, 3}}, 4).empty());
}

// A hexahedral grid given as polyhedra is identified as cubes and meshes exactly like the hexahedra.
TEST(UnstructuredPolyhedra, CubePolyhedraEqualHexahedra) {
  const int n = 6;
  auto hex = ut::hex_grid(n, n, n);
  std::mt19937 rng(5);
  ut::set_field(hex, "f", [&](const Point3&, std::size_t) { return static_cast<double>(rng() % 4); });
  UnstructuredGrid poly;
  poly.points = hex.points;
  poly.point_fields = hex.point_fields;
  for (std::size_t c = 0; c < hex.num_cells(); ++c) {
    std::vector<std::int64_t> ids(hex.connectivity.begin() + hex.offsets[c], hex.connectivity.begin() + hex.offsets[c + 1]);
    std::vector<std::vector<std::int64_t>> faces;
    for (const auto& F : kCubeFaces) {
      std::vector<std::int64_t> f;
      for (int v : F) f.push_back(ids[static_cast<std::size_t>(v)]);
      if (c % 3 == 1) std::reverse(f.begin(), f.end());  // the mesher orients faces itself
      faces.push_back(f);
    }
    std::rotate(ids.begin(), ids.begin() + static_cast<std::ptrdiff_t>(c % 8), ids.end());  // point list order is free
    ut::add_polyhedron(poly, ids, faces);
  }
  for (double iso : {1.0, 1.5})
    for (double snap : {0.0, 0.3}) {
      UnstructuredMeshStats sh, sp;
      const auto a = mesher::mesh_unstructured(hex, opts(iso, snap), &sh);
      const auto b = mesher::mesh_unstructured(poly, opts(iso, snap), &sp);
      EXPECT_EQ(sp.cells_by_type[42], hex.num_cells());
      EXPECT_EQ(sp.polyhedron_types, 1u);
      // same vertices and triangle count; the cube's symmetry the canonical labelling picks may
      // triangulate non-planar patch quads inside a cell by the other diagonal
      EXPECT_EQ(a.num_triangles(), b.num_triangles());
      auto pa = a.points, pb = b.points;
      std::sort(pa.begin(), pa.end());
      std::sort(pb.begin(), pb.end());
      EXPECT_EQ(pa, pb);
      EXPECT_EQ(ut::EdgeCensus(b).boundary_edges(), ut::EdgeCensus(a).boundary_edges());
      EXPECT_EQ(ut::degenerate_triangles(b), 0u);
    }
}

namespace {

// An octahedron (polyhedron) with a tetrahedron on each face, and a triangular bipyramid
// (polyhedron) next to it sharing... built separately: returns the mesh.
UnstructuredGrid octahedron_star(bool as_polyhedron_tets) {
  UnstructuredGrid g;
  g.points = {{1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  // outward faces of the octahedron
  const std::vector<std::vector<std::int64_t>> faces{{0, 1, 4}, {1, 2, 4}, {2, 3, 4}, {3, 0, 4},
                                                     {1, 0, 5}, {2, 1, 5}, {3, 2, 5}, {0, 3, 5}};
  ut::add_polyhedron(g, {0, 1, 2, 3, 4, 5}, faces);
  for (const auto& f : faces) {
    Point3 c{0, 0, 0};
    for (auto v : f)
      for (int d = 0; d < 3; ++d) c[static_cast<std::size_t>(d)] += g.points[static_cast<std::size_t>(v)][static_cast<std::size_t>(d)];
    const auto apex = static_cast<std::int64_t>(g.points.size());
    g.points.push_back(c);  // 3 x centroid
    if (as_polyhedron_tets)
      ut::add_polyhedron(g, {f[0], f[1], f[2], apex}, {{f[0], f[1], f[2]}, {f[0], f[1], apex}, {f[1], f[2], apex}, {f[2], f[0], apex}});
    else
      ut::add_cell(g, 10, {f[0], f[1], f[2], apex});
  }
  return g;
}

UnstructuredGrid bipyramid_star() {
  UnstructuredGrid g;
  const double s = std::sqrt(3.0) / 2;
  g.points = {{1, 0, 0}, {-0.5, s, 0}, {-0.5, -s, 0}, {0, 0, 1}, {0, 0, -1}};
  const std::vector<std::vector<std::int64_t>> faces{{0, 1, 3}, {1, 2, 3}, {2, 0, 3}, {1, 0, 4}, {2, 1, 4}, {0, 2, 4}};
  ut::add_polyhedron(g, {3, 0, 1, 2, 4}, faces);
  for (const auto& f : faces) {
    Point3 c{0, 0, 0};
    for (auto v : f)
      for (int d = 0; d < 3; ++d) c[static_cast<std::size_t>(d)] += g.points[static_cast<std::size_t>(v)][static_cast<std::size_t>(d)];
    const auto apex = static_cast<std::int64_t>(g.points.size());
    g.points.push_back(c);
    ut::add_cell(g, 10, {f[0], f[2], f[1], apex});  // mirrored order on purpose
  }
  return g;
}

}  // namespace

TEST(UnstructuredPolyhedra, OctahedronAndBipyramidMeshes) {
  for (int which = 0; which < 3; ++which) {
    auto g = which == 2 ? bipyramid_star() : octahedron_star(which == 1);
    SCOPED_TRACE(which);
    ut::set_field(g, "plane", [](const Point3& p, std::size_t) { return p[0] + 0.31 * p[1] + 0.17 * p[2]; });
    ut::set_field(g, "ball", [](const Point3& p, std::size_t) {
      return std::sqrt((p[0] - 0.1) * (p[0] - 0.1) + (p[1] - 0.05) * (p[1] - 0.05) + (p[2] - 0.02) * (p[2] - 0.02));
    });
    ut::set_field(g, "ties", [](const Point3& p, std::size_t i) { return i % 3 == 0 ? 0.0 : std::round(p[0] + p[1]); });
    for (const char* field : {"plane", "ball", "ties"})
      for (double iso : {0.0, 0.2, 0.45, 1.0})
        for (double snap : {0.0, 0.3}) {
          auto o = opts(iso, snap);
          o.field = field;
          UnstructuredMeshStats st;
          std::vector<std::array<std::int64_t, 2>> src;
          o.vertex_sources = &src;
          const auto m = mesher::mesh_unstructured(g, o, &st);
          EXPECT_EQ(st.cells_meshed, g.num_cells());
          EXPECT_EQ(st.cells_by_type[42], which == 1 ? 9u : 1u);
          EXPECT_EQ(st.polyhedron_types, which == 1 ? 2u : 1u);
          EXPECT_EQ(ut::degenerate_triangles(m), 0u) << field << " " << iso << " " << snap;
          EXPECT_EQ(ut::cracks_by_source(m, g, src), 0u) << field << " " << iso << " " << snap;
          if (snap == 0) {
            EXPECT_EQ(ut::cracks(m, g), 0u) << field << " " << iso;
          }
        }
  }
  // the tets given as polyhedra mesh exactly like the tets
  auto a = octahedron_star(false), b = octahedron_star(true);
  ut::set_field(a, "plane", [](const Point3& p, std::size_t) { return p[0] + 0.31 * p[1] + 0.17 * p[2]; });
  b.point_fields = a.point_fields;
  for (double snap : {0.0, 0.3}) {
    const auto ma = mesher::mesh_unstructured(a, opts(0.45, snap));
    const auto mb = mesher::mesh_unstructured(b, opts(0.45, snap));
    EXPECT_TRUE(ut::triangle_set(ma) == ut::triangle_set(mb));
    EXPECT_GT(ma.num_triangles(), 4u);
  }
}

// A pentagonal pyramid is no catalogue cell: the builtin provider refuses it, the generating
// provider builds an exact reference cell, generates its table and caches it on disk.
TEST(UnstructuredPolyhedra, NonCatalogueTypeGeneratesTable) {
  UnstructuredGrid g;
  for (int i = 0; i < 5; ++i) g.points.push_back({std::cos(2 * M_PI * i / 5), std::sin(2 * M_PI * i / 5), 0.0});
  g.points.push_back({0.1, 0.05, 1.0});
  g.points.push_back({0.0, 0.0, -1.0});
  // two pentagonal pyramids sharing the pentagon (apexes up and down): a pentagonal bipyramid
  ut::add_polyhedron(g, {0, 1, 2, 3, 4, 5}, {{0, 4, 3, 2, 1}, {0, 1, 5}, {1, 2, 5}, {2, 3, 5}, {3, 4, 5}, {4, 0, 5}});
  ut::add_polyhedron(g, {6, 4, 3, 2, 1, 0}, {{0, 1, 2, 3, 4}, {1, 0, 6}, {2, 1, 6}, {3, 2, 6}, {4, 3, 6}, {0, 4, 6}});
  ut::set_field(g, "f", [](const Point3& p, std::size_t) { return p[0] + 0.2 * p[1] + 0.3 * p[2]; });
  EXPECT_THROW((void)mesher::mesh_unstructured(g, opts(0.1)), std::invalid_argument);
  const std::filesystem::path dir = std::filesystem::path(SNAPMC_TABLE_CACHE) / "poly-test";
  std::filesystem::remove_all(dir);
  {
    tablecache::GeneratingTableProvider prov(dir);
    UnstructuredMeshStats st;
    const auto m = mesher::mesh_unstructured(g, opts(0.1, 0.0, &prov), &st);
    EXPECT_EQ(st.polyhedron_types, 1u);
    EXPECT_LE(st.mirrored_cells, 1u);
    EXPECT_EQ(prov.generated(), 1u);
    EXPECT_GT(m.num_triangles(), 0u);
    EXPECT_EQ(ut::cracks(m, g), 0u);
    for (const auto& p : m.points) EXPECT_NEAR(p[0] + 0.2 * p[1] + 0.3 * p[2], 0.1, 1e-12);
    // the pentagon shared with '=' corners: flat pieces of both cells, opposite
    ut::set_field(g, "flat", [](const Point3& p, std::size_t) { return p[2] == 0.0 ? 0.0 : -1.0; });
    auto o = opts(0.0, 0.0, &prov);
    o.field = "flat";
    const auto f = mesher::mesh_unstructured(g, o, &st);
    EXPECT_EQ(f.num_triangles(), 6u);  // 3 per cell, identical and opposite
    EXPECT_EQ(st.duplicate_pairs, 3u);
    EXPECT_EQ(ut::EdgeCensus(f).boundary_edges(), 0u);
    o.duplicates = mesher::UnstructuredMeshOptions::Duplicates::KeepOne;
    EXPECT_EQ(mesher::mesh_unstructured(g, o).num_triangles(), 3u);
    o.duplicates = mesher::UnstructuredMeshOptions::Duplicates::DropBoth;
    EXPECT_EQ(mesher::mesh_unstructured(g, o).num_triangles(), 0u);
  }
  bool found = false;
  for (const auto& e : std::filesystem::directory_iterator(dir)) found |= e.path().extension() == ".xit";
  EXPECT_TRUE(found);
  {
    tablecache::GeneratingTableProvider prov(dir);
    const auto m = mesher::mesh_unstructured(g, opts(0.1, 0.0, &prov));
    EXPECT_EQ(prov.generated(), 0u);
    EXPECT_EQ(prov.loaded(), 1u);
    EXPECT_GT(m.num_triangles(), 0u);
  }
  // a corrupt cache file is regenerated and rewritten
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().extension() == ".xit") std::ofstream(e.path()) << "<not a table";
  {
    tablecache::GeneratingTableProvider prov(dir);
    const auto m = mesher::mesh_unstructured(g, opts(0.1, 0.0, &prov));
    EXPECT_EQ(prov.generated(), 1u);
    EXPECT_GT(m.num_triangles(), 0u);
  }
  {
    tablecache::GeneratingTableProvider prov(dir);
    (void)mesher::mesh_unstructured(g, opts(0.1, 0.0, &prov));
    EXPECT_EQ(prov.loaded(), 1u);
  }
}

// Broken polyhedra: an open face set or faces naming foreign points are skipped as degenerate, a
// face stream running past the end is an error naming the cell.
TEST(UnstructuredPolyhedra, BadPolyhedra) {
  UnstructuredGrid g;
  g.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 1}};
  ut::add_polyhedron(g, {0, 1, 2, 3}, {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {2, 0, 3}});  // fine (a tetrahedron)
  ut::add_polyhedron(g, {0, 1, 2, 3}, {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}});             // open
  ut::add_polyhedron(g, {0, 1, 2, 3}, {{0, 2, 1}, {0, 1, 4}, {1, 2, 4}, {2, 0, 4}});  // point 4 not listed
  ut::add_polyhedron(g, {0, 1, 2, 3}, {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 2, 3}});  // inconsistent faces are reoriented
  ut::set_field(g, "f", [](const Point3& p, std::size_t) { return p[0] + p[1] + p[2]; });
  UnstructuredMeshStats st;
  const auto m = mesher::mesh_unstructured(g, opts(0.5), &st);
  EXPECT_EQ(st.cells_meshed, 2u);
  EXPECT_EQ(st.skipped_degenerate, 2u);
  EXPECT_EQ(st.polyhedron_types, 1u);  // the tetrahedron of the catalogue
  EXPECT_EQ(m.num_triangles(), 2u);    // one per meshed cell (the same triangle, both cells)
  auto bad = g;
  bad.faces.resize(bad.faces.size() - 2);
  try {
    (void)mesher::mesh_unstructured(bad, opts(0.5));
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("polyhedron cell 3"), std::string::npos) << e.what();
  }
}
