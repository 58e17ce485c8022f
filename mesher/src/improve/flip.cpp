// Edge flips: the best flip of one of a bad triangle's edges.
#include "local_mesh.hpp"

namespace snapmc::mesher::improve_detail {

namespace {

/// The flip of edge a->b of triangle t, proposed into ctx.change; false if not allowed
/// combinatorially or (for Goal::kAngle) the two triangles are not nearly coplanar.
bool propose_flip(Context& ctx, std::uint32_t a, std::uint32_t b, Goal goal = Goal::kAngle) {
  const LocalMesh& m = ctx.m;
  for (const auto v : {a, b})
    if (!(m.flags[v] & kActive)) return false;
  std::uint32_t t1 = kNone, t2 = kNone, c = kNone, d = kNone;
  if (!edge_pair(m, a, b, t1, t2, c, d) || c == d) return false;
  if (!(m.flags[c] & kActive) || !(m.flags[d] & kActive)) return false;
  if (adjacent(m, c, d)) return false;  // the new edge exists: the flip would make it non-manifold
  if (goal == Goal::kAngle) {
    const auto n1 = shape(m.pos[a], m.pos[b], m.pos[c]).normal, n2 = shape(m.pos[b], m.pos[a], m.pos[d]).normal;
    if (!(n1[0] * n2[0] + n1[1] * n2[1] + n1[2] * n2[2] >= ctx.cos_dihedral)) return false;
  }
  // (a,b,c) + (b,a,d) -> (a,d,c) + (d,b,c): the quad a,d,b,c keeps its orientation.
  Change& ch = ctx.change;
  ch.clear();
  ch.slots = {t1, t2};
  ch.tris = {Tri{a, d, c}, Tri{d, b, c}};
  ch.goal = goal;
  if (goal == Goal::kFidelity) {  // across a fold: the two refer to the patch they replace, as a collapse's do
    const Point3 w1 = cross(sub(m.pos[b], m.pos[a]), sub(m.pos[c], m.pos[a])), w2 = cross(sub(m.pos[a], m.pos[b]), sub(m.pos[d], m.pos[b]));
    ch.reference_slots = 2;
    ch.reference = unit(Point3{w1[0] + w2[0], w1[1] + w2[1], w1[2] + w2[2]});
  }
  return true;
}

/// The best accepted flip of t's edges for `goal` (accept_move's figure: lower is better),
/// applied; false if none.
bool best_flip(Context& ctx, std::uint32_t t, Goal goal) {
  double best = std::numeric_limits<double>::infinity();
  std::uint32_t best_a = kNone, best_b = kNone;
  const Tri q = ctx.m.tri[t];
  for (int e = 0; e < 3; ++e) {
    const auto a = q[e], b = q[(e + 1) % 3];
    if (!propose_flip(ctx, a, b, goal)) continue;
    const double w = accept_move(ctx, ctx.change, best);
    if (w < best) best = w, best_a = a, best_b = b;
  }
  if (best_a == kNone) return false;
  (void)propose_flip(ctx, best_a, best_b, goal);
  apply_change(ctx, ctx.change);
  return true;
}

}  // namespace

bool try_flip(Context& ctx, std::uint32_t t) {
  if (!best_flip(ctx, t, Goal::kAngle)) return false;
  ++ctx.counts.flips;
  return true;
}

bool try_fidelity_flip(Context& ctx, std::uint32_t t) {
  if (!best_flip(ctx, t, Goal::kFidelity)) return false;
  ++ctx.counts.fidelity_flips;
  return true;
}

}  // namespace snapmc::mesher::improve_detail
