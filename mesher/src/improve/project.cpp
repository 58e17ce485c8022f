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

bool project_to_surface(const IsoField& field, double tolerance, Point3& p, const Point3* plane) {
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
    if (plane) {  // g - (g.n) n: exact zero along an axis normal, the other components untouched
      const Point3& n = *plane;
      const double gn = g[0] * n[0] + g[1] * n[1] + g[2] * n[2];
      for (int a = 0; a < 3; ++a) g[a] -= gn * n[a];
    }
    const double g2 = g[0] * g[0] + g[1] * g[1] + g[2] * g[2];
    if (!(g2 > 0) || !std::isfinite(r)) return false;
    for (int a = 0; a < 3; ++a) q[a] -= r / g2 * g[a];
  }
  return false;
}

double surface_gap(const IsoField& field, double tolerance, const Point3& p, double cap, std::int64_t hint) {
  const std::int64_t cell = field.locate(p, hint);
  if (cell < 0) return 0;  // outside the domain: not known to be far
  const double h = field.local_size(cell, p);
  if (!(h > 0)) return 0;
  const double r = cap * h;
  if (const auto d = field.distance_within(p, cell, r)) return *d >= r ? cap : *d / h;  // (r / h may round below cap)
  Point3 q = p;  // no exact distance: where the projection lands bounds it
  if (!project_to_surface(field, tolerance, q)) return 0;
  const Point3 d = sub(q, p);
  return std::min(cap, std::sqrt(dot(d, d)) / h);
}

double triangle_gap(const IsoField& field, double tolerance, double cap, const Point3& a, const Point3& b, const Point3& c,
                    std::int64_t hint) {
  const auto mid = [](const Point3& p, const Point3& q) { return Point3{(p[0] + q[0]) / 2, (p[1] + q[1]) / 2, (p[2] + q[2]) / 2}; };
  double worst = 0;
  for (const Point3& p : {Point3{(a[0] + b[0] + c[0]) / 3, (a[1] + b[1] + c[1]) / 3, (a[2] + b[2] + c[2]) / 3}, mid(a, b),
                          mid(b, c), mid(c, a)}) {
    worst = std::max(worst, surface_gap(field, tolerance, p, cap, hint));
    if (worst >= cap) break;  // (no sample counts as farther)
  }
  return worst;
}

bool in_slide_plane(const LocalMesh& m, std::uint32_t v, const Point3& p) {
  const Point3 &n = m.slide_normal[v], &o = m.pos[v];
  for (int a = 0; a < 3; ++a)
    if (n[a] == 1 || n[a] == -1) return p[a] == o[a];
  const Point3 d{p[0] - o[0], p[1] - o[1], p[2] - o[2]};
  const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  return std::abs(d[0] * n[0] + d[1] * n[1] + d[2] * n[2]) <= 1e-9 * len;
}

}  // namespace snapmc::mesher::improve_detail
