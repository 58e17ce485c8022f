#include <snapmc/cells/catalogue.hpp>

#include <gtest/gtest.h>

using namespace snapmc::cells;

TEST(Cells, CatalogueCounts) {
  struct Exp { CellKind k; int v, e, f; };
  for (auto [k, v, e, f] : {Exp{CellKind::Cube, 8, 12, 6}, Exp{CellKind::Tetrahedron, 4, 6, 4}, Exp{CellKind::Pyramid, 5, 8, 5},
                            Exp{CellKind::Bipyramid, 5, 9, 6}, Exp{CellKind::Wedge, 6, 9, 5}, Exp{CellKind::Octahedron, 6, 12, 8},
                            Exp{CellKind::PentagonalPrism, 10, 15, 7}, Exp{CellKind::HexagonalPrism, 12, 18, 8}}) {
    const Cell& c = reference_cell(k);
    EXPECT_EQ(c.num_vertices(), v) << c.name;
    EXPECT_EQ(c.num_edges(), e) << c.name;
    EXPECT_EQ(c.num_facets(), f) << c.name;
  }
}
