// grid_iso_field: trilinear per cell, world coordinates, locate by index arithmetic, NaN cells out.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include <snapmc/mesher/iso_field.hpp>

namespace {

using namespace snapmc;

Volume small_volume() {
  Volume v;
  v.dims = {4, 3, 5};
  v.spacing = {0.5, 2.0, 1.25};
  v.origin = {-1.0, 3.0, 0.25};
  std::vector<float> a(60);
  for (std::size_t i = 0; i < a.size(); ++i) a[i] = static_cast<float>((i * 37) % 11) - 3.0f;
  v.values = a;
  return v;
}

Point3 world(const Volume& v, double i, double j, double k) {
  return {v.origin[0] + i * v.spacing[0], v.origin[1] + j * v.spacing[1], v.origin[2] + k * v.spacing[2]};
}

TEST(GridIsoField, ValuesAtCornersAndGradientByDifferences) {
  const Volume v = small_volume();
  const auto f = mesher::grid_iso_field(v, 0.5);
  EXPECT_EQ(f->isovalue(), 0.5);
  const auto& a = std::get<std::vector<float>>(v.values);
  for (std::int64_t k = 0; k < 5; ++k)
    for (std::int64_t j = 0; j < 3; ++j)
      for (std::int64_t i = 0; i < 4; ++i) {
        const Point3 p = world(v, static_cast<double>(i), static_cast<double>(j), static_cast<double>(k));
        const auto c = f->locate(p, -1);
        ASSERT_GE(c, 0);
        EXPECT_TRUE(f->contains(c, p));
        double val = 0;
        Point3 g{};
        f->evaluate(c, p, val, g);
        EXPECT_NEAR(val, a[static_cast<std::size_t>(i + 4 * (j + 3 * k))], 1e-12);
      }
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.01, 0.99);
  for (int n = 0; n < 200; ++n) {
    const Point3 p = world(v, 3 * u(rng), 2 * u(rng), 4 * u(rng));
    const auto c = f->locate(p, -1);
    ASSERT_GE(c, 0);
    double val = 0, vp = 0, vm = 0;
    Point3 g{}, dummy{};
    f->evaluate(c, p, val, g);
    for (int a2 = 0; a2 < 3; ++a2) {
      Point3 q = p, r = p;
      q[a2] += 1e-6, r[a2] -= 1e-6;
      f->evaluate(c, q, vp, dummy);
      f->evaluate(c, r, vm, dummy);
      EXPECT_NEAR(g[a2], (vp - vm) / 2e-6, 1e-5);
    }
  }
}

TEST(GridIsoField, LocateNeighboursAndDomain) {
  const Volume v = small_volume();
  const auto f = mesher::grid_iso_field(v, 0);
  const Point3 inside = world(v, 1.5, 0.5, 2.5);
  const auto c = f->locate(inside, -1);
  EXPECT_EQ(c, 1 + 4 * (0 + 3 * 2));  // the lowest corner's linear index
  std::vector<std::int64_t> nb;
  f->neighbours(c, nb);
  EXPECT_EQ(nb.size(), 3u * 2u * 3u - 1u);  // 3 x 2 x 3 block of cells, minus c
  EXPECT_EQ(f->locate(world(v, -0.01, 0.5, 0.5), -1), -1);
  EXPECT_EQ(f->locate(world(v, 3.0, 2.0, 4.0), -1), 2 + 4 * (1 + 3 * 3));  // the far corner: the last cell
  EXPECT_EQ(f->cell_size(c), 2.0);
}

TEST(GridIsoField, NonFiniteCellsAreNotCells) {
  Volume v = small_volume();
  auto& a = std::get<std::vector<float>>(v.values);
  a[1 + 4 * (1 + 3 * 2)] = std::numeric_limits<float>::quiet_NaN();  // vertex (1,1,2)
  const auto f = mesher::grid_iso_field(v, 0);
  EXPECT_EQ(f->locate(world(v, 0.5, 0.5, 1.5), -1), -1);   // every cell around (1,1,2) has it
  EXPECT_EQ(f->locate(world(v, 2.5, 0.5, 0.5), -1), 2);    // far away: fine
  const auto c = f->locate(world(v, 2.0, 0.5, 0.5), -1);   // on a face between a finite and ... cell
  EXPECT_GE(c, 0);
  std::vector<std::int64_t> nb;
  f->neighbours(2, nb);
  for (const auto d : nb) EXPECT_NE(d, 1 + 4 * (0 + 3 * 1));  // cell (1,0,1) touches vertex (1,1,2)
}

TEST(GridIsoField, RejectsBadInput) {
  Volume v = small_volume();
  EXPECT_THROW((void)mesher::grid_iso_field(v, std::nan("")), std::invalid_argument);
  v.spacing[1] = 0;
  EXPECT_THROW((void)mesher::grid_iso_field(v, 0), std::invalid_argument);
}

}  // namespace
