#include <snapmc/cells/catalogue.hpp>
#include <snapmc/tablegen/generate.hpp>
#include <snapmc/tablegen/verify.hpp>

#include <gtest/gtest.h>

#include <chrono>

using namespace snapmc;
using tablegen::Labels;

TEST(Tablegen, CubeTernaryVerifies) {
  auto t0 = std::chrono::steady_clock::now();
  const auto t = tablegen::generate_table(cells::reference_cell(cells::CellKind::Cube), {Labels::Ternary});
  auto t1 = std::chrono::steady_clock::now();
  EXPECT_EQ(t.num_entries(), 6561u);
  const auto r = tablegen::verify_table(t);
  auto t2 = std::chrono::steady_clock::now();
  std::printf("gen %.3f s verify %.3f s, %zu triangles\n", std::chrono::duration<double>(t1 - t0).count(),
              std::chrono::duration<double>(t2 - t1).count(), t.triangles.size());
  for (std::size_t i = 0; i < std::min<std::size_t>(r.issues.size(), 20); ++i)
    ADD_FAILURE() << "entry " << r.issues[i].entry << " "
                  << tablegen::entry_label_string(Labels::Ternary, r.issues[i].entry, 8) << " [" << r.issues[i].check
                  << "] " << r.issues[i].message;
  EXPECT_TRUE(r.ok());
}
