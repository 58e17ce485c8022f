// Newton projection onto the interpolant's isosurface: the one place "on the surface" is decided.
#include "local_mesh.hpp"

namespace snapmc::mesher::improve_detail {

namespace {
/// |f(p) − iso| ≤ tolerance · |∇f| · cell size, with f and ∇f of the cell locate() gives; the
/// residual and gradient are returned for the Newton step.
bool close_enough(const IsoField& field, double tolerance, const Point3& p, std::int64_t& cell, double& r, Point3& g) {
  cell = field.locate(p, cell);
  if (cell < 0) return false;
  double f = 0;
  field.evaluate(cell, p, f, g);
  r = f - field.isovalue();
  const double gl = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
  return std::isfinite(r) && std::abs(r) <= tolerance * gl * field.cell_size(cell);
}
}  // namespace

bool on_surface(const IsoField& field, double tolerance, const Point3& p) {
  std::int64_t cell = -1;
  double r = 0;
  Point3 g{};
  return close_enough(field, tolerance, p, cell, r, g);
}

bool project_to_surface(const IsoField& field, double tolerance, Point3& p, int lock_axis) {
  std::int64_t cell = -1;
  Point3 q = p;
  for (int it = 0; it < 12; ++it) {
    double r = 0;
    Point3 g{};
    if (close_enough(field, tolerance, q, cell, r, g)) {
      p = q;
      return true;
    }
    if (cell < 0) return false;
    if (lock_axis >= 0) g[lock_axis] = 0;
    const double g2 = g[0] * g[0] + g[1] * g[1] + g[2] * g[2];
    if (!(g2 > 0) || !std::isfinite(r)) return false;
    for (int a = 0; a < 3; ++a) q[a] -= r / g2 * g[a];
  }
  return false;
}

}  // namespace snapmc::mesher::improve_detail
