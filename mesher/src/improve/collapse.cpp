// Collapse of a bad triangle's shortest edge, when flips and relocations did not fix it.
#include "local_mesh.hpp"

#include <algorithm>

namespace snapmc::mesher::improve_detail {

namespace {

double length2(const Point3& a, const Point3& b) {
  return (a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]);
}

/// Edge {u,v} may collapse: both interior and active, exactly two triangles, and the link
/// condition (common neighbours = the two opposite corners), so the result stays a manifold.
bool collapsible(const LocalMesh& m, std::uint32_t u, std::uint32_t v, std::uint32_t (&tris)[2]) {
  for (const auto w : {u, v})
    if ((m.flags[w] & (kBoundary | kRemoved)) || !(m.flags[w] & kActive)) return false;
  std::uint32_t c = kNone, d = kNone;
  if (!edge_pair(m, u, v, tris[0], tris[1], c, d) || c == d) return false;
  thread_local std::vector<std::uint32_t> nu, nv, common;
  neighbours_of(m, u, nu);
  neighbours_of(m, v, nv);
  common.clear();
  std::set_intersection(nu.begin(), nu.end(), nv.begin(), nv.end(), std::back_inserter(common));
  return common.size() == 2 && std::find(common.begin(), common.end(), c) != common.end() &&
         std::find(common.begin(), common.end(), d) != common.end();
}

/// Removes `gone` into `kept`, which moves to `p` (or stays, when p is its position).
void propose_collapse(Context& ctx, std::uint32_t kept, std::uint32_t gone, const std::uint32_t (&tris)[2],
                      const Point3& p) {
  const LocalMesh& m = ctx.m;
  Change& ch = ctx.change;
  ch.clear();
  ch.removed_tris = {tris[0], tris[1]};
  ch.removed_vertex = gone;
  for (const auto w : {kept, gone})
    for (const auto t : m.star[w]) {
      if (t == tris[0] || t == tris[1]) continue;
      Tri q = m.tri[t];
      for (auto& x : q) x = x == gone ? kept : x;
      ch.slots.push_back(t);
      ch.tris.push_back(q);
    }
  if (p != m.pos[kept]) ch.moved = kept, ch.new_pos = p;
}

}  // namespace

bool try_collapse(Context& ctx, std::uint32_t t) {
  const LocalMesh& m = ctx.m;
  const Tri q = m.tri[t];
  int e = 0;
  for (int k = 1; k < 3; ++k)
    if (length2(m.pos[q[k]], m.pos[q[(k + 1) % 3]]) < length2(m.pos[q[e]], m.pos[q[(e + 1) % 3]])) e = k;
  const std::uint32_t u = q[e], v = q[(e + 1) % 3];
  std::uint32_t tris[2];
  if (!collapsible(m, u, v, tris)) return false;
  Point3 mid{(m.pos[u][0] + m.pos[v][0]) / 2, (m.pos[u][1] + m.pos[v][1]) / 2, (m.pos[u][2] + m.pos[v][2]) / 2};
  const bool on = project_to_surface(ctx.field, ctx.opt.iso_tolerance, mid);
  // Options in a fixed order: keep u, keep v (each where it is), then either at the midpoint.
  struct Option { std::uint32_t kept, gone; Point3 p; };
  const Option options[4] = {{u, v, m.pos[u]}, {v, u, m.pos[v]}, {u, v, mid}, {v, u, mid}};
  double best = std::numeric_limits<double>::infinity();
  int pick = -1;
  for (int i = 0; i < 4; ++i) {
    if (i >= 2 && !on) break;
    propose_collapse(ctx, options[i].kept, options[i].gone, tris, options[i].p);
    const double w = accept_move(ctx, ctx.change);
    if (w < best) best = w, pick = i;
  }
  if (pick < 0) return false;
  propose_collapse(ctx, options[pick].kept, options[pick].gone, tris, options[pick].p);
  apply_change(ctx.m, ctx.change);
  ++ctx.counts.collapses;
  return true;
}

}  // namespace snapmc::mesher::improve_detail
