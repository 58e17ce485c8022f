#pragma once
/// \file convex_hull.hpp
/// Exact convex hull of a small 3-D point set with integer coordinates.
///
/// Every decision (dimension, which points are extreme, which triangles are coplanar) is taken
/// with exact predicates (CGAL's filtered exact kernel); there is no tolerance. Coordinates must
/// satisfy |c| < 2^50 so that they are exact doubles and 2-D cross products fit in 128 bits.
/// The hull knows points only, nothing of cells or labels.

#include <array>
#include <cstdint>
#include <span>
#include <vector>

namespace snapmc::hull {

using IPoint = std::array<std::int64_t, 3>;

struct Hull {
  /// -1 (no points), 0 (all points equal), 1 (collinear), 2 (coplanar), 3.
  int dimension = -1;
  /// Input indices of the extreme points (the hull's vertices), ascending.
  std::vector<int> vertices;
  /// dimension 3: the facets, each a convex polygon of input indices, counter-clockwise seen
  /// from outside, coplanar hull triangles merged, no three consecutive corners collinear.
  /// dimension 2: one polygon, the hull itself, counter-clockwise seen from the side `normal`
  /// points to. Otherwise empty.
  std::vector<std::vector<int>> facets;
  /// dimension 2: a normal of the plane (integer, not normalised); otherwise zero.
  std::array<std::int64_t, 3> normal{0, 0, 0};
};

/// Points must be pairwise distinct (throws std::invalid_argument otherwise).
[[nodiscard]] Hull convex_hull(std::span<const IPoint> points);

/// Exact orientation of d relative to the plane through a, b, c: +1 if d is on the side the
/// normal (b-a)x(c-a) points to, -1 on the other side, 0 if coplanar.
[[nodiscard]] int orientation(const IPoint& a, const IPoint& b, const IPoint& c, const IPoint& d);

/// Exact: are a, b, c collinear?
[[nodiscard]] bool collinear(const IPoint& a, const IPoint& b, const IPoint& c);

}  // namespace snapmc::hull
