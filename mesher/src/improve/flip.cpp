// Edge flips: the best flip of one of a bad triangle's edges.
#include "local_mesh.hpp"

namespace snapmc::mesher::improve_detail {

namespace {

/// The flip of edge a->b of triangle t, proposed into ctx.change; false if not allowed
/// combinatorially or the two triangles are not nearly coplanar.
bool propose_flip(Context& ctx, std::uint32_t a, std::uint32_t b) {
  const LocalMesh& m = ctx.m;
  for (const auto v : {a, b})
    if (!(m.flags[v] & kActive)) return false;
  std::uint32_t t1 = kNone, t2 = kNone, c = kNone, d = kNone;
  if (!edge_pair(m, a, b, t1, t2, c, d) || c == d) return false;
  if (!(m.flags[c] & kActive) || !(m.flags[d] & kActive)) return false;
  if (adjacent(m, c, d)) return false;  // the new edge exists: the flip would make it non-manifold
  const auto n1 = shape(m.pos[a], m.pos[b], m.pos[c]).normal, n2 = shape(m.pos[b], m.pos[a], m.pos[d]).normal;
  if (!(n1[0] * n2[0] + n1[1] * n2[1] + n1[2] * n2[2] >= ctx.cos_dihedral)) return false;
  // (a,b,c) + (b,a,d) -> (a,d,c) + (d,b,c): the quad a,d,b,c keeps its orientation.
  Change& ch = ctx.change;
  ch.clear();
  ch.slots = {t1, t2};
  ch.tris = {Tri{a, d, c}, Tri{d, b, c}};
  return true;
}

}  // namespace

bool try_flip(Context& ctx, std::uint32_t t) {
  double best = std::numeric_limits<double>::infinity();
  std::uint32_t best_a = kNone, best_b = kNone;
  const Tri q = ctx.m.tri[t];
  for (int e = 0; e < 3; ++e) {
    const auto a = q[e], b = q[(e + 1) % 3];
    if (!propose_flip(ctx, a, b)) continue;
    const double w = accept_move(ctx, ctx.change, best);
    if (w < best) best = w, best_a = a, best_b = b;
  }
  if (best_a == kNone) return false;
  (void)propose_flip(ctx, best_a, best_b);
  apply_change(ctx, ctx.change);
  ++ctx.counts.flips;
  return true;
}

}  // namespace snapmc::mesher::improve_detail
