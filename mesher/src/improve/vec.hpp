#pragma once
// The few vector operations the quality pass's files share (each written once).
#include <cmath>

#include <snapmc/core/surface_mesh.hpp>

namespace snapmc::mesher::improve_detail {

inline Point3 sub(const Point3& a, const Point3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline double dot(const Point3& a, const Point3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline Point3 cross(const Point3& a, const Point3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
/// a / |a|, or zero for a zero vector.
inline Point3 unit(const Point3& a) {
  const double l = std::sqrt(dot(a, a));
  return l > 0 ? Point3{a[0] / l, a[1] / l, a[2] / l} : Point3{0, 0, 0};
}

}  // namespace snapmc::mesher::improve_detail
