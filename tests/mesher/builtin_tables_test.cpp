#include <snapmc/cells/catalogue.hpp>
#include <snapmc/mesher/builtin_tables.hpp>
#include <snapmc/tablegen/generate.hpp>

#include <gtest/gtest.h>

using namespace snapmc;

TEST(BuiltinTables, EqualFreshlyGeneratedOnes) {
  const auto names = mesher::builtin_table_cells();
  EXPECT_EQ(names.size(), 7u);
  for (auto name : names)
    for (auto labels : {tablegen::Labels::Ternary, tablegen::Labels::Binary}) {
      const auto* t = mesher::builtin_table(name, labels);
      ASSERT_NE(t, nullptr) << name;
      const auto fresh = tablegen::generate_table(cells::reference_cell(cells::parse_cell_kind(name)), {labels});
      EXPECT_TRUE(*t == fresh) << name;
    }
  EXPECT_EQ(mesher::builtin_table("dodecahedron", tablegen::Labels::Ternary), nullptr);
  EXPECT_EQ(mesher::cube_table().num_entries(), 6561u);
  EXPECT_EQ(mesher::cube_table(tablegen::Labels::Binary).num_entries(), 256u);
}
