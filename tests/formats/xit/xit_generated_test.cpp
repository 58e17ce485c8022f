// Round trips of tables made by the generator: what snapmc writes, it reads back identically.

#include <gtest/gtest.h>

#include <sstream>
#include <string>

#include <snapmc/cells/catalogue.hpp>
#include <snapmc/formats/xit.hpp>
#include <snapmc/tablegen/generate.hpp>

namespace {

using namespace snapmc;

tablegen::IsoTable round_trip(const tablegen::IsoTable& t) {
  std::ostringstream out;
  formats::write_xit(out, t);
  std::istringstream in(out.str());
  return formats::read_xit(in, "generated.xit");
}

TEST(XitGenerated, CubeTernaryAndBinary) {
  const cells::Cell& cube = cells::reference_cell(cells::CellKind::Cube);
  for (auto labels : {tablegen::Labels::Ternary, tablegen::Labels::Binary}) {
    for (auto orientation : {tablegen::Orientation::TowardNegative, tablegen::Orientation::TowardPositive}) {
      tablegen::GenerateOptions o;
      o.labels = labels;
      o.orientation = orientation;
      const tablegen::IsoTable t = tablegen::generate_table(cube, o);
      ASSERT_EQ(t.num_entries(), tablegen::num_entries(labels, 8));
      EXPECT_EQ(round_trip(t), t);
    }
  }
}

TEST(XitGenerated, CatalogueCellsUpToEightVertices) {
  for (auto kind : cells::all_cell_kinds()) {
    const cells::Cell& c = cells::reference_cell(kind);
    if (c.num_vertices() > 8) continue;  // the prisms' 3^10 and 3^12 tables: long to generate
    const tablegen::IsoTable t = tablegen::generate_table(c, {});
    EXPECT_EQ(round_trip(t), t) << c.name;
  }
}

}  // namespace
