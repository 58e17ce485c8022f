// Vertex relocation: candidates in the tangent plane, projected onto the isosurface.
#include "local_mesh.hpp"

namespace snapmc::mesher::improve_detail {

namespace {

Point3 lerp(const Point3& a, const Point3& b, double t) {
  return {a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2])};
}

/// Apex of the equilateral triangle over edge a->b on the side a triangle (v, a, b) with normal n
/// has its v.
Point3 equilateral_apex(const Point3& a, const Point3& b, const Point3& n) {
  const Point3 e{b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  Point3 side{n[1] * e[2] - n[2] * e[1], n[2] * e[0] - n[0] * e[2], n[0] * e[1] - n[1] * e[0]};  // n x e
  const double l = std::sqrt(side[0] * side[0] + side[1] * side[1] + side[2] * side[2]);
  const double h = std::sqrt(3.0) / 2.0 * std::sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
  Point3 p{(a[0] + b[0]) / 2, (a[1] + b[1]) / 2, (a[2] + b[2]) / 2};
  if (l > 0)
    for (int k = 0; k < 3; ++k) p[k] += h * side[k] / l;
  return p;
}

/// The candidate targets for vertex v, in a fixed order: the mean of the equilateral apexes of
/// its triangles, the apex over its worst triangle's opposite edge, the centroid of its link;
/// then halfway toward each.
void candidates(const LocalMesh& m, std::uint32_t v, const Point3& n, std::vector<Point3>& out) {
  out.clear();
  Point3 apex_mean{0, 0, 0}, link{0, 0, 0};
  Point3 worst_apex = m.pos[v];
  double worst = -2;
  for (const auto t : m.star[v]) {
    const Tri r = rotate_to(m.tri[t], v);
    const Point3 ap = equilateral_apex(m.pos[r[1]], m.pos[r[2]], n);
    const double w = shape(m.pos[r[0]], m.pos[r[1]], m.pos[r[2]]).max_cos;
    if (w > worst) worst = w, worst_apex = ap;
    for (int k = 0; k < 3; ++k) apex_mean[k] += ap[k], link[k] += m.pos[r[1]][k];
  }
  const double s = 1.0 / static_cast<double>(m.star[v].size());
  for (int k = 0; k < 3; ++k) apex_mean[k] *= s, link[k] *= s;
  for (const auto& q : {apex_mean, worst_apex, link}) out.push_back(q);
  for (std::size_t i = 0; i < 3; ++i) out.push_back(lerp(m.pos[v], out[i], 0.5));
  for (auto& q : out) {  // into the tangent plane
    const double h = (q[0] - m.pos[v][0]) * n[0] + (q[1] - m.pos[v][1]) * n[1] + (q[2] - m.pos[v][2]) * n[2];
    for (int k = 0; k < 3; ++k) q[k] -= h * n[k];
  }
}

/// The best accepted relocation of v; false if none is accepted.
bool relocate_vertex(Context& ctx, std::uint32_t v, std::vector<Point3>& cand) {
  LocalMesh& m = ctx.m;
  if (!(m.flags[v] & kActive) || (m.flags[v] & (kFixed | kRemoved)) || m.star[v].empty()) return false;
  const Point3 n = vertex_normal(m, v);
  candidates(m, v, n, cand);
  Change& ch = ctx.change;
  ch.clear();
  ch.slots.assign(m.star[v].begin(), m.star[v].end());
  for (const auto t : ch.slots) ch.tris.push_back(m.tri[t]);
  ch.moved = v;
  double best = std::numeric_limits<double>::infinity();
  Point3 best_p{};
  for (auto q : cand) {
    if (!project_to_surface(ctx.field, ctx.opt.iso_tolerance, q)) continue;
    ch.new_pos = q;
    const double w = accept_move(ctx, ch);
    if (w < best) best = w, best_p = q;
  }
  if (!(best < 2)) return false;
  ch.new_pos = best_p;
  apply_change(m, ch);
  ++ctx.counts.relocations;
  return true;
}

}  // namespace

bool try_relocate(Context& ctx, std::uint32_t t) {
  thread_local std::vector<Point3> cand;
  bool any = false;
  const Tri q = ctx.m.tri[t];
  for (const auto v : q) any = relocate_vertex(ctx, v, cand) || any;
  return any;
}

}  // namespace snapmc::mesher::improve_detail
