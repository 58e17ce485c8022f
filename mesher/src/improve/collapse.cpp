// Collapse of an edge of a bad triangle, when flips and relocations did not fix it.
#include "local_mesh.hpp"

#include <algorithm>
#include <cmath>

namespace snapmc::mesher::improve_detail {

namespace {

double length2(const Point3& a, const Point3& b) {
  return (a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]);
}

bool has(const Tri& q, std::uint32_t v) { return q[0] == v || q[1] == v || q[2] == v; }

/// Whether ear (a, b, c) at boundary vertex b is flat enough to go: b inside the isosceles
/// triangle over {a, c} with base angles of 30° (both angles at a and c at most 30°), so the new
/// boundary edge {a, c} passes within tan(30°) · |a c| / 2 of the surface it gives up. (Boundary
/// collapses keep the surface and move its boundary inside its slide plane; bounding their corner
/// the same way left 2-4 triangles below 20° on 2 of 8 unseen volumes, box faces needing sharper
/// cuts, and was no better on tetgen meshes.)
bool flat_ear(const Point3& a, const Point3& b, const Point3& c) {
  static const double cos2 = std::cos(30 * 3.14159265358979323846 / 180) * std::cos(30 * 3.14159265358979323846 / 180);
  const auto flat_at = [](const Point3& o, const Point3& x, const Point3& y) {
    const Point3 u{x[0] - o[0], x[1] - o[1], x[2] - o[2]}, w{y[0] - o[0], y[1] - o[1], y[2] - o[2]};
    const double d = dot(u, w);
    return d > 0 && d * d >= cos2 * dot(u, u) * dot(w, w);
  };
  return flat_at(a, c, b) && flat_at(c, a, b);
}

/// Whether w's star has a triangle with corners c and d.
bool star_has(const LocalMesh& m, std::uint32_t w, std::uint32_t c, std::uint32_t d) {
  return std::any_of(m.star[w].begin(), m.star[w].end(), [&](std::uint32_t t) { return has(m.tri[t], c) && has(m.tri[t], d); });
}

/// The vertex a collapse removes: active and interior. It may be a copy (its group held fixed by
/// another copy, even): its sheet then lets go of the point the copies share, and the other
/// copies stay where they are.
bool may_go(const LocalMesh& m, std::uint32_t w) {
  return (m.flags[w] & kActive) && !(m.flags[w] & (kBoundary | kRemoved));
}

/// The vertex a collapse keeps where it is: active and one fan (closed, or open on the boundary),
/// copies allowed: it does not move, so they stay together.
bool may_stay(const LocalMesh& m, std::uint32_t w) {
  std::uint32_t ends[2];
  return (m.flags[w] & kActive) && !(m.flags[w] & kRemoved) && fan_of(m, w, ends) != Fan::kOther;
}

/// Edge {u,v} may collapse: exactly two triangles, and the link condition (common neighbours =
/// the two opposite corners c, d, and not both (u,c,d) and (v,c,d) triangles: a tetrahedron
/// would fold into two coincident triangles), so the result stays a manifold without duplicate
/// triangles. (Which end may go or stay: may_go, may_stay.)
bool collapsible(const LocalMesh& m, std::uint32_t u, std::uint32_t v, std::uint32_t (&tris)[2]) {
  std::uint32_t c = kNone, d = kNone;
  if (!edge_pair(m, u, v, tris[0], tris[1], c, d) || c == d) return false;
  thread_local std::vector<std::uint32_t> nu, nv, common;
  neighbours_of(m, u, nu);
  neighbours_of(m, v, nv);
  common.clear();
  std::set_intersection(nu.begin(), nu.end(), nv.begin(), nv.end(), std::back_inserter(common));
  return common.size() == 2 && std::find(common.begin(), common.end(), c) != common.end() &&
         std::find(common.begin(), common.end(), d) != common.end() && !(star_has(m, u, c, d) && star_has(m, v, c, d));
}

/// Removes `gone` into `kept`, which moves to `p` (or stays, when p is its position). The
/// triangles that had `gone` come first in the change and refer to the patch normal; when `kept`
/// moves, its other triangles follow with their own references.
void propose_collapse(Context& ctx, std::uint32_t kept, std::uint32_t gone, const std::uint32_t (&tris)[2],
                      const Point3& p) {
  const LocalMesh& m = ctx.m;
  Change& ch = ctx.change;
  ch.clear();
  ch.removed_tris = {tris[0], tris[1]};
  ch.removed_vertex = gone;
  for (const auto t : m.star[gone]) {
    if (t == tris[0] || t == tris[1]) continue;
    Tri q = m.tri[t];
    for (auto& x : q) x = x == gone ? kept : x;
    ch.slots.push_back(t);
    ch.tris.push_back(q);
  }
  ch.reference_slots = ch.slots.size();
  ch.reference = vertex_normal(m, gone);  // the patch the collapse replaces
  if (p == m.pos[kept]) return;
  ch.moved = {kept}, ch.new_pos = p;
  for (const auto t : m.star[kept])
    if (t != tris[0] && t != tris[1]) ch.slots.push_back(t), ch.tris.push_back(m.tri[t]);
}

/// The best accepted collapse of edge {u, v}; false if none.
bool collapse_edge(Context& ctx, std::uint32_t u, std::uint32_t v) {
  const LocalMesh& m = ctx.m;
  const bool u_goes = may_go(m, u), v_goes = may_go(m, v);
  if (!(u_goes && may_stay(m, v)) && !(v_goes && may_stay(m, u))) return false;
  std::uint32_t tris[2];
  if (!collapsible(m, u, v, tris)) return false;
  Point3 mid{(m.pos[u][0] + m.pos[v][0]) / 2, (m.pos[u][1] + m.pos[v][1]) / 2, (m.pos[u][2] + m.pos[v][2]) / 2};
  const bool on = u_goes && v_goes && !(m.flags[u] & kFixed) && !(m.flags[v] & kFixed) && m.twin[u] == u &&
                  m.twin[v] == v && project_to_surface(ctx.field, ctx.opt.iso_tolerance, mid);
  // Options in a fixed order: keep u, keep v (each where it is), then either at the midpoint
  // (both ends free only); a kept boundary vertex or copy stays where it is.
  struct Option { std::uint32_t kept, gone; Point3 p; bool valid; };
  const Option options[4] = {{u, v, m.pos[u], v_goes && may_stay(m, u)},
                             {v, u, m.pos[v], u_goes && may_stay(m, v)},
                             {u, v, mid, on},
                             {v, u, mid, on}};
  double best = std::numeric_limits<double>::infinity();
  int pick = -1;
  for (int i = 0; i < 4; ++i) {
    if (!options[i].valid) continue;
    propose_collapse(ctx, options[i].kept, options[i].gone, tris, options[i].p);
    const double w = accept_move(ctx, ctx.change, best);
    if (w < best) best = w, pick = i;
  }
  if (pick < 0) return false;
  propose_collapse(ctx, options[pick].kept, options[pick].gone, tris, options[pick].p);
  apply_change(ctx, ctx.change);
  ++ctx.counts.collapses;
  return true;
}

/// The collapse of boundary edge {b, e} that removes b into e, which stays: b has one open fan,
/// its two boundary edges in one plane (a face; a copy's sheet lets go of the shared point) and e is b's boundary neighbour, the
/// edge has one triangle (b, e, c) and the link condition holds (b and e share no neighbour but
/// c). b's other boundary edge (a, b) becomes (a, e), in the same plane: the boundary curve keeps
/// to the face with one vertex fewer.
bool collapse_boundary_edge(Context& ctx, std::uint32_t b, std::uint32_t e) {
  const LocalMesh& m = ctx.m;
  if (!(m.flags[b] & kActive) || !(m.flags[b] & kBoundary) || !m.has_plane(b) || (m.flags[b] & kRemoved)) return false;
  std::uint32_t ends[2];
  // (one triangle only: its removal would take a piece of surface, not a boundary vertex)
  if (m.star[b].size() < 2 || fan_of(m, b, ends) != Fan::kOpen || (ends[0] != e && ends[1] != e) || !may_stay(m, e))
    return false;
  std::uint32_t t0 = kNone, c = kNone;
  for (const auto t : m.star[b]) {
    const Tri& q = m.tri[t];
    if (q[0] == e || q[1] == e || q[2] == e) {
      if (t0 != kNone) return false;
      t0 = t;
      for (const auto x : q)
        if (x != b && x != e) c = x;
    }
  }
  if (t0 == kNone) return false;
  thread_local std::vector<std::uint32_t> nb, ne, common;
  neighbours_of(m, b, nb);
  neighbours_of(m, e, ne);
  common.clear();
  std::set_intersection(nb.begin(), nb.end(), ne.begin(), ne.end(), std::back_inserter(common));
  if (common.size() != 1 || common[0] != c) return false;
  // b's other boundary neighbour a gets e as its neighbour: it must be active, so that the slide
  // plane it keeps from now on is the one of its input boundary edges (taken this round)
  const std::uint32_t a = ends[0] == e ? ends[1] : ends[0];
  if (!(m.flags[a] & kActive)) return false;
  const std::uint32_t tris[2] = {t0, t0};
  // Options: e stays where it is, or (e free to slide, the edge in its slide plane) both meet at
  // the edge's midpoint, projected onto the surface in that plane.
  Point3 mid{(m.pos[b][0] + m.pos[e][0]) / 2, (m.pos[b][1] + m.pos[e][1]) / 2, (m.pos[b][2] + m.pos[e][2]) / 2};
  const bool e_slides = (m.flags[e] & kSlides) && !(m.flags[e] & kFixed) && in_slide_plane(m, e, m.pos[b]) &&
                        in_slide_plane(m, e, mid) &&
                        project_to_surface(ctx.field, ctx.opt.iso_tolerance, mid, &m.slide_normal[e]);
  double best = std::numeric_limits<double>::infinity();
  int pick = -1;
  for (int i = 0; i < (e_slides ? 2 : 1); ++i) {
    propose_collapse(ctx, e, b, tris, i == 0 ? m.pos[e] : mid);
    ctx.change.removed_tris = {t0};
    const double w = accept_move(ctx, ctx.change, best);
    if (w < best) best = w, pick = i;
  }
  if (pick < 0) return false;
  propose_collapse(ctx, e, b, tris, pick == 0 ? m.pos[e] : mid);
  ctx.change.removed_tris = {t0};
  apply_change(ctx, ctx.change);
  ++ctx.counts.collapses;
  return true;
}

/// The removal of an ear: boundary vertex b with one triangle (b, e1, e2) whose third edge has one
/// other triangle. The triangle goes, and {e1, e2} becomes the boundary in place of b's two edges.
/// Only a flat ear goes (flat_ear: both its angles at e1 and e2 at most 30°), so the triangle
/// lies inside the 30-30-120 triangle over {e1, e2} and at most tan(30°) · |e1 e2| / 2 of surface
/// is lost. (Where a curved, faceted domain boundary cuts the surface, its boundary curve bends
/// at such ears; b's slide plane is its own triangle's, where no move raises those angles, and a
/// boundary collapse needs two triangles.)
bool remove_ear(Context& ctx, std::uint32_t b) {
  const LocalMesh& m = ctx.m;
  std::uint32_t ends[2];
  if (!(m.flags[b] & kActive) || !(m.flags[b] & kBoundary) || (m.flags[b] & kRemoved) || m.star[b].size() != 1 ||
      fan_of(m, b, ends) != Fan::kOpen)
    return false;
  const std::uint32_t t0 = m.star[b][0];
  const Tri r = rotate_to(m.tri[t0], b);
  const std::uint32_t e1 = r[1], e2 = r[2];
  // e1 and e2 become each other's boundary neighbours: both active (their stars complete, and the
  // slide planes they keep from now on those of their input boundary edges, taken this round)
  if (!(m.flags[e1] & kActive) || !(m.flags[e2] & kActive) || (m.flags[e1] & kRemoved) || (m.flags[e2] & kRemoved))
    return false;
  std::size_t on_edge = 0;  // the third edge's triangles
  for (const auto t : m.star[e1]) on_edge += has(m.tri[t], e2);
  if (on_edge != 2) return false;
  if (!flat_ear(m.pos[e1], m.pos[b], m.pos[e2])) return false;
  Change& ch = ctx.change;
  ch.clear();
  ch.removed_tris = {t0};
  ch.removed_vertex = b;
  if (std::isnan(accept_move(ctx, ch))) return false;
  apply_change(ctx, ch);
  ++ctx.counts.collapses;
  return true;
}

}  // namespace

/// The edges of t from the shortest: the first that collapses (the shortest one often cannot, e.g.
/// the base of a needle whose tip has three triangles); else a flat ear of t goes whole.
bool try_collapse(Context& ctx, std::uint32_t t) {
  const LocalMesh& m = ctx.m;
  const Tri q = m.tri[t];
  int order[3] = {0, 1, 2};
  const auto len = [&](int e) { return length2(m.pos[q[e]], m.pos[q[(e + 1) % 3]]); };
  std::stable_sort(order, order + 3, [&](int a, int b) { return len(a) < len(b); });
  for (const int e : order) {
    const auto u = q[e], v = q[(e + 1) % 3];
    if (collapse_edge(ctx, u, v) || collapse_boundary_edge(ctx, u, v) || collapse_boundary_edge(ctx, v, u)) return true;
  }
  for (const auto v : q)
    if (remove_ear(ctx, v)) return true;
  return false;
}

}  // namespace snapmc::mesher::improve_detail
