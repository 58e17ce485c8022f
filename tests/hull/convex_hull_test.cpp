#include <snapmc/hull/convex_hull.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>

using snapmc::hull::convex_hull;
using snapmc::hull::IPoint;
using snapmc::hull::orientation;

TEST(Orientation, SignConvention) {
  // Normal of (a,b,c) counter-clockwise in the xy plane is +z.
  const IPoint a{0, 0, 0}, b{1, 0, 0}, c{0, 1, 0};
  EXPECT_EQ(orientation(a, b, c, {0, 0, 5}), 1);
  EXPECT_EQ(orientation(a, b, c, {0, 0, -5}), -1);
  EXPECT_EQ(orientation(a, b, c, {7, 3, 0}), 0);
}

TEST(ConvexHull, Dimensions) {
  EXPECT_EQ(convex_hull(std::vector<IPoint>{}).dimension, -1);
  EXPECT_EQ(convex_hull(std::vector<IPoint>{{1, 2, 3}}).dimension, 0);
  auto seg = convex_hull(std::vector<IPoint>{{0, 0, 0}, {2, 2, 2}, {1, 1, 1}});
  EXPECT_EQ(seg.dimension, 1);
  EXPECT_EQ(seg.vertices, (std::vector<int>{0, 1}));
  auto sq = convex_hull(std::vector<IPoint>{{0, 0, 0}, {2, 0, 0}, {1, 0, 0}, {2, 2, 0}, {0, 2, 0}, {1, 1, 0}});
  EXPECT_EQ(sq.dimension, 2);
  EXPECT_EQ(sq.vertices, (std::vector<int>{0, 1, 3, 4}));
  ASSERT_EQ(sq.facets.size(), 1u);
  EXPECT_EQ(sq.facets[0].size(), 4u);
}

TEST(ConvexHull, PlanarPolygonIsCounterClockwiseAboutItsNormal) {
  for (int axis = 0; axis < 3; ++axis) {
    std::vector<IPoint> pts;
    for (auto [u, v] : std::vector<std::pair<int, int>>{{0, 0}, {3, 0}, {3, 2}, {0, 2}, {1, 1}}) {
      IPoint p{5, 5, 5};
      p[(axis + 1) % 3] = u;
      p[(axis + 2) % 3] = v;
      pts.push_back(p);
    }
    auto h = convex_hull(pts);
    ASSERT_EQ(h.dimension, 2);
    const auto& f = h.facets[0];
    ASSERT_EQ(f.size(), 4u);
    IPoint tip = pts[f[0]];
    for (int a = 0; a < 3; ++a) tip[a] += h.normal[a];
    for (std::size_t i = 0; i + 2 < f.size(); ++i) EXPECT_EQ(orientation(pts[f[0]], pts[f[i + 1]], pts[f[i + 2]], tip), 1);
  }
}

TEST(ConvexHull, CubeFacetsMergedAndOutward) {
  std::vector<IPoint> pts;
  for (int i = 0; i < 8; ++i) pts.push_back({2 * (i & 1), 2 * ((i >> 1) & 1), 2 * ((i >> 2) & 1)});
  pts.push_back({1, 1, 1});  // interior
  pts.push_back({1, 0, 0});  // on an edge
  pts.push_back({1, 1, 0});  // on a facet
  auto h = convex_hull(pts);
  ASSERT_EQ(h.dimension, 3);
  EXPECT_EQ(h.vertices, (std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7}));
  ASSERT_EQ(h.facets.size(), 6u);
  for (const auto& f : h.facets) {
    ASSERT_EQ(f.size(), 4u);
    for (int p = 0; p < 8; ++p) EXPECT_LE(orientation(pts[f[0]], pts[f[1]], pts[f[2]], pts[p]), 0);
  }
}

TEST(ConvexHull, RandomPointsAllOnInnerSideOfEveryFacet) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> d(-4, 4);
  for (int trial = 0; trial < 300; ++trial) {
    std::set<IPoint> s;
    const int n = 4 + trial % 20;
    while (static_cast<int>(s.size()) < n) s.insert({d(rng), d(rng), d(rng)});
    std::vector<IPoint> pts(s.begin(), s.end());
    auto h = convex_hull(pts);
    if (h.dimension < 3) continue;
    std::set<std::pair<int, int>> directed;
    for (const auto& f : h.facets) {
      ASSERT_GE(f.size(), 3u);
      for (std::size_t i = 0; i < f.size(); ++i) {
        EXPECT_TRUE(directed.insert({f[i], f[(i + 1) % f.size()]}).second);
        for (std::size_t j = 0; j < pts.size(); ++j)
          EXPECT_LE(orientation(pts[f[i]], pts[f[(i + 1) % f.size()]], pts[f[(i + 2) % f.size()]], pts[j]), 0);
      }
    }
    // Closed: every directed edge has its reverse.
    for (auto [a, b] : directed) EXPECT_TRUE(directed.count({b, a}));
    // Euler: V - E + F = 2.
    EXPECT_EQ(static_cast<long>(h.vertices.size()) - static_cast<long>(directed.size() / 2) +
                  static_cast<long>(h.facets.size()),
              2);
  }
}

TEST(ConvexHull, RejectsDuplicatesAndHugeCoordinates) {
  EXPECT_THROW((void)convex_hull(std::vector<IPoint>{{0, 0, 0}, {0, 0, 0}}), std::invalid_argument);
  EXPECT_THROW((void)convex_hull(std::vector<IPoint>{{std::int64_t{1} << 52, 0, 0}}), std::invalid_argument);
}
