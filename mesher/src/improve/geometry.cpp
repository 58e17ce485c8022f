// Triangle measures: the one place angles and normals are computed.
#include "local_mesh.hpp"

#include <algorithm>

namespace snapmc::mesher::improve_detail {

namespace {
Point3 sub(const Point3& a, const Point3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
double dot(const Point3& a, const Point3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Point3 cross(const Point3& a, const Point3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
}  // namespace

Shape shape(const Point3& a, const Point3& b, const Point3& c) {
  const Point3 ab = sub(b, a), bc = sub(c, b), ca = sub(a, c);
  const double lab = std::sqrt(dot(ab, ab)), lbc = std::sqrt(dot(bc, bc)), lca = std::sqrt(dot(ca, ca));
  Shape s;
  s.min_cos = -1;
  if (!(lab > 0 && lbc > 0 && lca > 0) || !std::isfinite(lab + lbc + lca)) return s;
  const double ca_ = -dot(ab, ca) / (lab * lca), cb = -dot(ab, bc) / (lab * lbc), cc = -dot(bc, ca) / (lbc * lca);
  const Point3 n = cross(ab, sub(c, a));
  const double ln = std::sqrt(dot(n, n));
  if (!(ln > 0)) return s;
  s.max_cos = std::max({ca_, cb, cc});
  s.min_cos = std::min({ca_, cb, cc});
  s.normal = {n[0] / ln, n[1] / ln, n[2] / ln};
  return s;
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
