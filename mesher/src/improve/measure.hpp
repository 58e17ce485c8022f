#pragma once
// Triangle measures: the one place angles and normals are computed. Inline: the figures measure
// every triangle of the mesh, the search every candidate's star, and a call each cost a third.
#include <algorithm>
#include <cmath>

#include "vec.hpp"

namespace snapmc::mesher::improve_detail {

/// The cosines of a triangle's smallest and largest angles; {1, -1} for a degenerate or
/// non-finite one (a repeated corner).
struct Cosines {
  double max_cos = 1, min_cos = -1;
};
/// The one formula for a triangle's angles: shape() and the whole-mesh figures both use it.
[[nodiscard]] inline Cosines angle_cosines(const Point3& a, const Point3& b, const Point3& c) {
  // The smallest angle lies opposite the shortest edge, the largest opposite the longest: two
  // cosines, each from the dot product of the two edges at that corner.
  const Point3 e[3] = {sub(c, b), sub(a, c), sub(b, a)};  // e[k] is opposite corner k
  const double l2[3] = {dot(e[0], e[0]), dot(e[1], e[1]), dot(e[2], e[2])};
  Cosines r;
  if (!(l2[0] > 0 && l2[1] > 0 && l2[2] > 0) || !std::isfinite(l2[0] + l2[1] + l2[2])) return r;
  int lo = 0, hi = 0;
  for (int k = 1; k < 3; ++k) {
    if (l2[k] < l2[lo]) lo = k;
    if (l2[k] > l2[hi]) hi = k;
  }
  if (lo == hi) hi = (lo + 1) % 3;  // equilateral: any two corners
  // at corner k the two edges are -e[k+1] and e[k+2] (indices mod 3)
  const auto cos_at = [&](int k) {
    const int i = (k + 1) % 3, j = (k + 2) % 3;
    return -dot(e[i], e[j]) / std::sqrt(l2[i] * l2[j]);
  };
  r.max_cos = std::min(1.0, cos_at(lo));
  r.min_cos = std::max(-1.0, cos_at(hi));
  return r;
}

struct Shape {
  double max_cos = 1;  ///< cosine of the smallest angle (1 for a degenerate or non-finite triangle)
  double min_cos = 1;  ///< cosine of the largest angle
  Point3 normal{};     ///< unit normal (zero when degenerate)
};
/// The one measure of a triangle every decision and statistic uses.
[[nodiscard]] inline Shape shape(const Point3& a, const Point3& b, const Point3& c) {
  Shape s;
  s.min_cos = -1;
  const Cosines k = angle_cosines(a, b, c);
  if (!(k.max_cos < 1)) return s;
  const Point3 n = cross(sub(b, a), sub(c, a));
  const double ln = std::sqrt(dot(n, n));
  if (!(ln > 0)) return s;
  s.max_cos = k.max_cos;
  s.min_cos = k.min_cos;
  s.normal = {n[0] / ln, n[1] / ln, n[2] / ln};
  return s;
}

}  // namespace snapmc::mesher::improve_detail
