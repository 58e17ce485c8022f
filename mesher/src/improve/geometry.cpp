// Distances between points and triangles, the worst angle of a ring, the vertex normal (the angles
// and normals of single triangles: measure.hpp).
#include "local_mesh.hpp"

#include <algorithm>

namespace snapmc::mesher::improve_detail {

double point_triangle_distance2(const Point3& p, const Point3& a, const Point3& b, const Point3& c) {
  // The Voronoi regions of the vertices, then of the edges, else the face (Ericson, Real-Time
  // Collision Detection, 5.1.5).
  const Point3 ab = sub(b, a), ac = sub(c, a), ap = sub(p, a);
  const auto d2 = [&](const Point3& q) { const Point3 e = sub(p, q); return dot(e, e); };
  const auto along = [](const Point3& o, const Point3& e, double t) {
    return Point3{o[0] + t * e[0], o[1] + t * e[1], o[2] + t * e[2]};
  };
  const double d1 = dot(ab, ap), d2a = dot(ac, ap);
  if (d1 <= 0 && d2a <= 0) return d2(a);
  const Point3 bp = sub(p, b);
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return d2(b);
  const double vc = d1 * d4 - d3 * d2a;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return d2(along(a, ab, d1 / (d1 - d3)));
  const Point3 cp = sub(p, c);
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return d2(c);
  const double vb = d5 * d2a - d1 * d6;
  if (vb <= 0 && d2a >= 0 && d6 <= 0) return d2(along(a, ac, d2a / (d2a - d6)));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) return d2(along(b, sub(c, b), (d4 - d3) / ((d4 - d3) + (d5 - d6))));
  const double den = va + vb + vc;
  if (!(den > 0)) return std::min({d2(a), d2(b), d2(c)});  // degenerate: its corners
  const double v = vb / den, w = vc / den;
  return d2(Point3{a[0] + ab[0] * v + ac[0] * w, a[1] + ab[1] * v + ac[1] * w, a[2] + ab[2] * v + ac[2] * w});
}

double ring_max_cos(const LocalMesh& m, std::span<const std::uint32_t> tris) {
  double worst = -1;
  for (const auto t : tris) {
    const auto& v = m.tri[t];
    worst = std::max(worst, shape(m.pos[v[0]], m.pos[v[1]], m.pos[v[2]]).max_cos);
  }
  return worst;
}

Point3 vertex_normal(const LocalMesh& m, std::uint32_t v) {
  Point3 n{0, 0, 0};
  for (const auto t : m.star[v]) {
    const auto& q = m.tri[t];
    const Point3 w = cross(sub(m.pos[q[1]], m.pos[q[0]]), sub(m.pos[q[2]], m.pos[q[0]]));  // area weighted
    for (int a = 0; a < 3; ++a) n[a] += w[a];
  }
  const double l = std::sqrt(dot(n, n));
  if (l > 0)
    for (auto& x : n) x /= l;
  return n;
}

}  // namespace snapmc::mesher::improve_detail
