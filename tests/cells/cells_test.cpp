#include <snapmc/cells/catalogue.hpp>
#include <snapmc/tablegen/generate.hpp>
#include <snapmc/tablegen/verify.hpp>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>

using namespace snapmc::cells;
namespace fs = std::filesystem;

namespace {

fs::path data(const char* name) { return fs::path(SNAPMC_TEST_DATA) / "cells" / name; }

fs::path write_tmp(const std::string& name, const std::string& text) {
  const auto p = fs::temp_directory_path() / ("snapmc_cell_" + name);
  std::ofstream(p) << text;
  return p;
}

std::string error_of(const fs::path& p) {
  try {
    (void)read_cell_file(p);
  } catch (const std::exception& e) {
    return e.what();
  }
  return {};
}

void expect_well_formed(const Cell& c) {
  // Euler, closedness and outward orientation of facets.
  EXPECT_EQ(c.num_vertices() - c.num_edges() + c.num_facets(), 2) << c.name;
  std::set<std::pair<int, int>> directed;
  for (const auto& f : c.facets)
    for (std::size_t i = 0; i < f.size(); ++i) EXPECT_TRUE(directed.insert({f[i], f[(i + 1) % f.size()]}).second);
  for (auto [a, b] : directed) EXPECT_TRUE(directed.count({b, a})) << c.name;
}

}  // namespace

TEST(Cells, CatalogueCounts) {
  struct Exp { CellKind k; int v, e, f; };
  for (auto [k, v, e, f] : {Exp{CellKind::Cube, 8, 12, 6}, Exp{CellKind::Tetrahedron, 4, 6, 4}, Exp{CellKind::Pyramid, 5, 8, 5},
                            Exp{CellKind::Bipyramid, 5, 9, 6}, Exp{CellKind::Wedge, 6, 9, 5}, Exp{CellKind::Octahedron, 6, 12, 8},
                            Exp{CellKind::PentagonalPrism, 10, 15, 7}, Exp{CellKind::HexagonalPrism, 12, 18, 8}}) {
    const Cell& c = reference_cell(k);
    EXPECT_EQ(c.num_vertices(), v) << c.name;
    EXPECT_EQ(c.num_edges(), e) << c.name;
    EXPECT_EQ(c.num_facets(), f) << c.name;
    expect_well_formed(c);
  }
}

TEST(Cells, CubeIsInBitOrderWithEvenCoordinates) {
  const Cell& c = reference_cell(CellKind::Cube);
  for (int i = 0; i < 8; ++i)
    EXPECT_EQ(c.vertices[static_cast<std::size_t>(i)], (IPoint{2 * (i & 1), 2 * ((i >> 1) & 1), 2 * ((i >> 2) & 1)}));
}

TEST(Cells, ParseNames) {
  EXPECT_EQ(parse_cell_kind("tet"), CellKind::Tetrahedron);
  EXPECT_EQ(parse_cell_kind("octahedron"), CellKind::Octahedron);
  EXPECT_THROW((void)parse_cell_kind("dodecahedron"), std::invalid_argument);
}

TEST(UserCells, PrismsAndIrregularPolytopeFromFiles) {
  struct Exp { const char* file; int v, e, f; };
  for (auto [file, v, e, f] : {Exp{"hexagonal_prism.txt", 12, 18, 8}, Exp{"pentagonal_prism.txt", 10, 15, 7},
                               Exp{"irregular.txt", 7, 0, 0}}) {
    const Cell c = read_cell_file(data(file));
    EXPECT_EQ(c.num_vertices(), v) << file;
    if (e) {
      EXPECT_EQ(c.num_edges(), e) << file;
    }
    if (f) {
      EXPECT_EQ(c.num_facets(), f) << file;
    }
    expect_well_formed(c);
  }
}

TEST(UserCells, DecimalsAreExact) {
  // 0.866 must be kept exactly: scaled by 1000 and doubled, no rounding.
  const Cell c = read_cell_file(data("hexagonal_prism.txt"));
  EXPECT_EQ(c.vertices[1], (IPoint{1000, 1732, 0}));
}

TEST(UserCells, TablesOfUserCellsVerify) {
  for (const char* file : {"pentagonal_prism.txt", "irregular.txt"}) {
    const Cell c = read_cell_file(data(file));
    for (auto labels : {snapmc::tablegen::Labels::Ternary, snapmc::tablegen::Labels::Binary}) {
      const auto t = snapmc::tablegen::generate_table(c, {labels});
      const auto r = snapmc::tablegen::verify_table(t);
      EXPECT_TRUE(r.ok()) << file << ": " << r.failing_entries << " failing entries"
                          << (r.issues.empty() ? "" : " first: [" + r.issues[0].check + "] " + r.issues[0].message);
    }
  }
  // The hexagonal prism (3^12 entries) in binary form here; ternary in the benchmark.
  const auto t = snapmc::tablegen::generate_table(read_cell_file(data("hexagonal_prism.txt")), {snapmc::tablegen::Labels::Binary});
  EXPECT_TRUE(snapmc::tablegen::verify_table(t).ok());
}

TEST(UserCells, RejectsBadCells) {
  EXPECT_NE(error_of(write_tmp("few.txt", "0 0 0\n1 0 0\n0 1 0\n")).find("at least 4"), std::string::npos);
  EXPECT_NE(error_of(write_tmp("flat.txt", "0 0 0\n1 0 0\n0 1 0\n1 1 0\n")).find("coplanar"), std::string::npos);
  EXPECT_NE(error_of(write_tmp("line.txt", "0 0 0\n1 1 1\n2 2 2\n3 3 3\n")).find("collinear"), std::string::npos);
  EXPECT_NE(error_of(write_tmp("dup.txt", "0 0 0\n1 0 0\n0 1 0\n0 0 1\n1 0 0\n")).find("duplicate"), std::string::npos);
  const auto nc = error_of(write_tmp("nonconvex.txt", "0 0 0\n2 0 0\n0 2 0\n0 0 2\n0.25 0.25 0.25\n"));
  EXPECT_NE(nc.find("point 5"), std::string::npos) << nc;
  EXPECT_NE(nc.find("convex position"), std::string::npos) << nc;
  const auto onface = error_of(write_tmp("onface.txt", "0 0 0\n2 0 0\n0 2 0\n0 0 2\n0.5 0.5 0\n"));
  EXPECT_NE(onface.find("not a vertex"), std::string::npos) << onface;
  const auto bad = error_of(write_tmp("nan.txt", "0 0 0\n1 0 x\n"));
  EXPECT_NE(bad.find(":2:"), std::string::npos) << bad;
  EXPECT_NE(bad.find("'x'"), std::string::npos) << bad;
  EXPECT_NE(error_of(write_tmp("two.txt", "0 0\n")).find("expected 3 coordinates"), std::string::npos);
  EXPECT_NE(error_of("/nonexistent/cell.txt").find("cannot open"), std::string::npos);
  EXPECT_NE(error_of(write_tmp("huge.txt", "0 0 0\n1e30 0 0\n0 1 0\n0 0 1\n")).find("exactly"), std::string::npos);
}
