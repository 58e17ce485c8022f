#include <snapmc/cells/catalogue.hpp>
#include <snapmc/tablegen/generate.hpp>
#include <snapmc/tablegen/verify.hpp>

#include <gtest/gtest.h>

#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <map>
#include <optional>
#include <set>
#include <thread>

using namespace snapmc;
using tablegen::IsoTable;
using tablegen::Label;
using tablegen::Labels;
using tablegen::Orientation;

namespace {

void expect_verified(const IsoTable& t) {
  const auto r = tablegen::verify_table(t);
  EXPECT_EQ(r.entries_checked, t.num_entries());
  for (std::size_t i = 0; i < std::min<std::size_t>(r.issues.size(), 10); ++i)
    ADD_FAILURE() << t.cell.name << " entry " << r.issues[i].entry << " "
                  << tablegen::entry_label_string(t.labels, r.issues[i].entry, t.cell.num_vertices()) << " ["
                  << r.issues[i].check << "] " << r.issues[i].message;
  EXPECT_TRUE(r.ok()) << t.cell.name << ": " << r.failing_entries << " failing entries";
}

std::size_t entry_of(const std::vector<Label>& l) {
  std::size_t e = 0;
  for (std::size_t j = l.size(); j-- > 0;) e = e * 3 + static_cast<std::size_t>(l[j]);
  return e;
}

}  // namespace

class EveryCatalogueCell : public ::testing::TestWithParam<cells::CellKind> {};

TEST_P(EveryCatalogueCell, TernaryAndBinaryTablesVerifyInBothOrientations) {
  const auto& cell = cells::reference_cell(GetParam());
  if (cell.num_vertices() > 10) GTEST_SKIP() << "3^12 entries: covered by the benchmark";
  for (auto labels : {Labels::Ternary, Labels::Binary})
    for (auto orient : {Orientation::TowardNegative, Orientation::TowardPositive}) {
      const auto t = tablegen::generate_table(cell, {labels, orient});
      EXPECT_EQ(t.num_entries(), tablegen::num_entries(labels, cell.num_vertices()));
      expect_verified(t);
    }
}

TEST_P(EveryCatalogueCell, OrientationsAreExactReverses) {
  const auto& cell = cells::reference_cell(GetParam());
  if (cell.num_vertices() > 8) GTEST_SKIP();
  const auto a = tablegen::generate_table(cell, {Labels::Ternary, Orientation::TowardNegative});
  const auto b = tablegen::generate_table(cell, {Labels::Ternary, Orientation::TowardPositive});
  ASSERT_EQ(a.offsets, b.offsets);
  for (std::size_t i = 0; i < a.triangles.size(); ++i)
    EXPECT_EQ(a.triangles[i], (tablegen::Triangle{b.triangles[i][0], b.triangles[i][2], b.triangles[i][1]}));
}

TEST_P(EveryCatalogueCell, BinaryTableEqualsTernaryWithoutEquals) {
  // With no '=' label the construction is the classic one (paper §3, last paragraph).
  const auto& cell = cells::reference_cell(GetParam());
  if (cell.num_vertices() > 8) GTEST_SKIP();
  const int n = cell.num_vertices();
  const auto bin = tablegen::generate_table(cell, {Labels::Binary});
  const auto ter = tablegen::generate_table(cell, {Labels::Ternary});
  for (std::size_t e = 0; e < bin.num_entries(); ++e) {
    std::vector<Label> l(static_cast<std::size_t>(n));
    for (int j = 0; j < n; ++j) l[static_cast<std::size_t>(j)] = (e >> j) & 1 ? Label::Pos : Label::Neg;
    auto tb = bin.entry(e);
    auto tt = ter.entry(entry_of(l));
    ASSERT_EQ(tb.size(), tt.size()) << e;
    for (std::size_t i = 0; i < tb.size(); ++i)
      for (int k = 0; k < 3; ++k) EXPECT_EQ(tb[i][static_cast<std::size_t>(k)] + n, tt[i][static_cast<std::size_t>(k)]);
  }
}

TEST_P(EveryCatalogueCell, GenerationIsThreadIndependent) {
  const auto& cell = cells::reference_cell(GetParam());
  if (cell.num_vertices() > 8) GTEST_SKIP();
  EXPECT_EQ(tablegen::generate_table(cell, {Labels::Ternary, Orientation::TowardNegative, 1}),
            tablegen::generate_table(cell, {Labels::Ternary, Orientation::TowardNegative, 2}));
}

INSTANTIATE_TEST_SUITE_P(Catalogue, EveryCatalogueCell, ::testing::ValuesIn(cells::all_cell_kinds().begin(), cells::all_cell_kinds().end()),
                         [](const auto& param_info) {
                           std::string s(cells::cell_kind_name(param_info.param));
                           std::replace(s.begin(), s.end(), '-', '_');
                           return s;
                         });

TEST(Tablegen, EntryCounts) {
  const std::map<cells::CellKind, std::size_t> expected = {
      {cells::CellKind::Cube, 6561},     {cells::CellKind::Tetrahedron, 81}, {cells::CellKind::Pyramid, 243},
      {cells::CellKind::Bipyramid, 243}, {cells::CellKind::Wedge, 729},      {cells::CellKind::Octahedron, 729}};
  for (auto [k, n] : expected)
    EXPECT_EQ(tablegen::generate_table(cells::reference_cell(k)).num_entries(), n) << cells::cell_kind_name(k);
}

TEST(Tablegen, PaperFigure1SinglePlusVertexIsOneTriangleOnItsEdges) {
  const auto& cube = cells::reference_cell(cells::CellKind::Cube);
  std::vector<Label> l(8, Label::Neg);
  l[7] = Label::Pos;
  const auto tris = tablegen::isosurface_patch(cube, l);
  ASSERT_EQ(tris.size(), 1u);
  std::set<int> ids(tris[0].begin(), tris[0].end());
  std::set<int> expected;
  for (int e = 0; e < cube.num_edges(); ++e)
    if (cube.edges[static_cast<std::size_t>(e)][1] == 7) expected.insert(8 + e);
  EXPECT_EQ(ids, expected);
}

TEST(Tablegen, SingleEqualsVertexGivesNoTriangle) {
  // Marching Cubes would put a degenerate triangle at the vertex (paper Fig. 1 with '=').
  std::vector<Label> l(8, Label::Neg);
  l[7] = Label::Zero;
  EXPECT_TRUE(tablegen::isosurface_patch(cells::reference_cell(cells::CellKind::Cube), l).empty());
}

TEST(Tablegen, EqualsFacetAmongMinusGivesTwoTrianglesFacingIn) {
  const auto& cube = cells::reference_cell(cells::CellKind::Cube);
  std::vector<Label> l(8, Label::Neg);
  for (int v : {1, 3, 5, 7}) l[static_cast<std::size_t>(v)] = Label::Zero;  // facet x = 1
  const auto tris = tablegen::isosurface_patch(cube, l);
  ASSERT_EQ(tris.size(), 2u);
  for (const auto& t : tris) {
    const auto& a = cube.vertices[t[0]];
    const auto& b = cube.vertices[t[1]];
    const auto& c = cube.vertices[t[2]];
    // normal x-component of (b-a)x(c-a) must point to -x (into the cube, toward the '-' vertices)
    const auto nx = (b[1] - a[1]) * (c[2] - a[2]) - (b[2] - a[2]) * (c[1] - a[1]);
    EXPECT_LT(nx, 0);
  }
  // The diagonal starts at the smallest (z, y, x) corner, vertex 1.
  EXPECT_EQ(tris[0][0], 1);
  EXPECT_EQ(tris[1][0], 1);
}

TEST(Tablegen, ThreeEqualsOnAFacetWithMinusGiveOneTriangle) {
  std::vector<Label> l(8, Label::Neg);
  for (int v : {0, 1, 2}) l[static_cast<std::size_t>(v)] = Label::Zero;
  EXPECT_EQ(tablegen::isosurface_patch(cells::reference_cell(cells::CellKind::Cube), l).size(), 1u);
  l[3] = Label::Pos;  // a '+' fourth corner makes conv(W) 3-D: the flat triangle is in a facet
  const auto tris = tablegen::isosurface_patch(cells::reference_cell(cells::CellKind::Cube), l);
  EXPECT_FALSE(tris.empty());
}

TEST(Tablegen, EqualsDiagonalOfTheCubeIsNotATriangle) {
  std::vector<Label> l(8, Label::Neg);
  l[0] = l[7] = Label::Zero;  // conv(W) is a segment through the interior
  EXPECT_TRUE(tablegen::isosurface_patch(cells::reference_cell(cells::CellKind::Cube), l).empty());
  l[3] = l[4] = Label::Zero;  // 0,3,4,7 lie in the plane x = y: 2-D, not in a facet, so empty
  EXPECT_TRUE(tablegen::isosurface_patch(cells::reference_cell(cells::CellKind::Cube), l).empty());
  std::vector<Label> t(8, Label::Neg);
  for (int v : {0, 3, 5, 6}) t[static_cast<std::size_t>(v)] = Label::Zero;  // inscribed tetrahedron
  EXPECT_EQ(tablegen::isosurface_patch(cells::reference_cell(cells::CellKind::Cube), t).size(), 4u);
}

TEST(Tablegen, AllPlusOrAllEqualsIsEmptyOrFlat) {
  const auto& cube = cells::reference_cell(cells::CellKind::Cube);
  EXPECT_TRUE(tablegen::isosurface_patch(cube, std::vector<Label>(8, Label::Pos)).empty());
  EXPECT_TRUE(tablegen::isosurface_patch(cube, std::vector<Label>(8, Label::Zero)).empty());
  EXPECT_TRUE(tablegen::isosurface_patch(cube, std::vector<Label>(8, Label::Neg)).empty());
}

// Facet consistency across cell types: for a facet shape shared by two cells (triangle: tet /
// wedge / pyramid / bipyramid / octahedron; square: cube / pyramid / wedge), the patch edges each
// cell puts on that facet, expressed in facet-local terms, depend only on the facet's labels.
namespace {

struct FacetRef { cells::CellKind kind; int facet; };

// Local id of a patch vertex on the facet: vertex k of the facet loop -> k, edge (k, k+1) -> 100+k.
using LocalEdge = std::pair<int, int>;

std::set<LocalEdge> facet_edges(const IsoTable& t, int facet, const std::vector<Label>& facet_labels, int fill) {
  const auto& c = t.cell;
  const auto& loop = c.facets[static_cast<std::size_t>(facet)];
  const int n = c.num_vertices();
  std::vector<Label> l(static_cast<std::size_t>(n), static_cast<Label>(fill));
  for (std::size_t k = 0; k < loop.size(); ++k) l[static_cast<std::size_t>(loop[k])] = facet_labels[k];
  const auto tris = t.entry(entry_of(l));
  auto local = [&](int id) {
    if (id < n) {
      auto it = std::find(loop.begin(), loop.end(), id);
      return it == loop.end() ? -1 : static_cast<int>(it - loop.begin());
    }
    const auto [a, b] = c.edges[static_cast<std::size_t>(id - n)];
    for (std::size_t k = 0; k < loop.size(); ++k) {
      const int p = loop[k], q = loop[(k + 1) % loop.size()];
      if ((p == a && q == b) || (p == b && q == a)) return 100 + static_cast<int>(k);
    }
    return -1;
  };
  std::map<LocalEdge, int> uses;
  for (const auto& tri : tris)
    for (int k = 0; k < 3; ++k) {
      int a = local(tri[static_cast<std::size_t>(k)]), b = local(tri[static_cast<std::size_t>((k + 1) % 3)]);
      if (a < 0 || b < 0) continue;
      uses[{std::min(a, b), std::max(a, b)}]++;
    }
  std::set<LocalEdge> out;
  const auto on_edge = [&](int a, int b) {  // both on the same facet edge
    const int m = static_cast<int>(loop.size());
    auto edges_of = [&](int x) { return x >= 100 ? std::set<int>{x - 100} : std::set<int>{x, (x + m - 1) % m}; };
    for (int e : edges_of(a))
      if (edges_of(b).count(e)) return true;
    return false;
  };
  for (auto [e, u] : uses)
    if (u == 1 && !on_edge(e.first, e.second)) out.insert(e);
  return out;
}

}  // namespace

TEST(Tablegen, SharedFacetsMeetWithoutCracksAcrossCellTypes) {
  std::map<cells::CellKind, IsoTable> tables;
  for (auto k : {cells::CellKind::Cube, cells::CellKind::Tetrahedron, cells::CellKind::Pyramid, cells::CellKind::Wedge,
                 cells::CellKind::Bipyramid, cells::CellKind::Octahedron})
    tables[k] = tablegen::generate_table(cells::reference_cell(k));
  for (std::size_t corners : {3u, 4u}) {
    std::vector<FacetRef> refs;
    for (auto& [k, t] : tables)
      for (int f = 0; f < t.cell.num_facets(); ++f)
        if (t.cell.facets[static_cast<std::size_t>(f)].size() == corners) refs.push_back({k, f});
    ASSERT_GE(refs.size(), 2u);
    std::size_t combos = 1;
    for (std::size_t i = 0; i < corners; ++i) combos *= 3;
    for (std::size_t code = 0; code < combos; ++code) {
      std::vector<Label> fl(corners);
      for (std::size_t i = 0, c = code; i < corners; ++i, c /= 3) fl[i] = static_cast<Label>(c % 3);
      // The rest of the cell all '-' or all '+' must not change what lies on the facet; nor the cell type.
      std::optional<std::set<LocalEdge>> first;
      for (const auto& r : refs)
        for (int fill : {0, 2})
          for (std::size_t rot = 0; rot < corners; ++rot) {
            std::vector<Label> rl(corners);
            for (std::size_t i = 0; i < corners; ++i) rl[i] = fl[(i + rot) % corners];
            auto edges = facet_edges(tables[r.kind], r.facet, rl, fill);
            // rotate back to the labels' frame
            std::set<LocalEdge> back;
            const int m = static_cast<int>(corners);
            auto unrot = [&](int x) { return x >= 100 ? 100 + (x - 100 + static_cast<int>(rot)) % m : (x + static_cast<int>(rot)) % m; };
            for (auto [a, b] : edges) {
              int ua = unrot(a), ub = unrot(b);
              back.insert({std::min(ua, ub), std::max(ua, ub)});
            }
            if (!first) first = back;
            EXPECT_EQ(*first, back) << "facet labels code " << code << " cell " << cells::cell_kind_name(r.kind) << " facet " << r.facet
                                    << " fill " << fill << " rotation " << rot;
          }
    }
  }
}

// The thread count goes through a task_arena: no process-wide TBB limit changes, not even while
// the table is being generated (another thread of the process watches), and the table is the
// same for any count.
TEST(GenerateTable, ThreadCountChangesNoProcessWideLimit) {
  using tbb::global_control;
  const std::size_t global_before = global_control::active_value(global_control::max_allowed_parallelism);
  const int arena_before = tbb::this_task_arena::max_concurrency();
  std::atomic<bool> started{false}, done{false};
  std::atomic<std::size_t> lowest{global_before};
  std::thread watcher([&] {
    started = true;
    while (!done) {
      const std::size_t v = global_control::active_value(global_control::max_allowed_parallelism);
      if (v < lowest) lowest = v;
    }
  });
  while (!started) std::this_thread::yield();
  const cells::Cell cube = cells::reference_cell(cells::CellKind::Cube);
  tablegen::GenerateOptions one;
  one.threads = 1;
  IsoTable t1 = tablegen::generate_table(cube, one);
  for (int i = 0; i < 2; ++i) t1 = tablegen::generate_table(cube, one);
  const auto r1 = tablegen::verify_table(t1, {.threads = 1});
  done = true;
  watcher.join();
  EXPECT_EQ(lowest.load(), global_before) << "generate_table / verify_table changed the process-wide TBB limit";
  EXPECT_EQ(global_control::active_value(global_control::max_allowed_parallelism), global_before);
  EXPECT_EQ(tbb::this_task_arena::max_concurrency(), arena_before);
  EXPECT_TRUE(r1.ok());

  tablegen::GenerateOptions two;
  two.threads = 2;
  EXPECT_EQ(tablegen::generate_table(cube, two), t1);
  EXPECT_EQ(tablegen::generate_table(cube), t1);
  EXPECT_EQ(tbb::this_task_arena::max_concurrency(), arena_before);
}
