#pragma once
// The iso-vertices of one vertex row in id order: the count pass counts them, the position and
// normal passes walk them again in the same order, so the ids they assign agree.

#include "grid/state.hpp"

namespace snapmc::mesher::grid {

/// Iso-vertices of vertex row (j,k) in id order: used '=' vertices, then x-, y-, z-edge
/// crossings, each by increasing x. fn(kind, x) with kind an ItemKind.
template <class Fn>
void for_each_item(const State& s, i64 j, i64 k, Fn&& fn) {
  const Grid& g = s.g;
  const i64 r = g.row(j, k);
  const RowInfo& ri = s.rows[r];
  const u64* ub = s.used.data() + r * g.words;
  for (i64 wi = 0; wi < g.words; ++wi)
    for (u64 m = ub[wi]; m; m &= m - 1) fn(kEqVertex, wi * 64 + std::countr_zero(m));
  const std::uint8_t* Rp = s.prow(r).p;
  {  // x-edges: between x and x+1 of this row
    const i64 st = std::max<i64>(g.lo[0], ri.xl - 1), e = std::min<i64>(g.hi[0], ri.xr);
    for (i64 w = st >> 5; w <= (e >> 5) && st <= e; ++w)
      for_lanes(bip_mask(load_word(Rp, w), next_lanes(Rp, w, g.lw)) & lane_range(w, st, e), w,
                [&](i64 x) { fn(kXEdge, x); });
  }
  for (int kind = kYEdge; kind <= kZEdge; ++kind) {  // y- and z-edges: to the row above
    if (kind == kYEdge ? j > g.hi[1] : k > g.hi[2]) continue;
    const i64 rq = kind == kYEdge ? r + 1 : r + g.ny;
    const Span sp = pair_span(ri, s.rows[rq], g.nx);
    const i64 st = std::max<i64>(g.lo[0], sp.s), e = std::min<i64>(g.hi[0] + 1, sp.e);
    const std::uint8_t* Qp = s.prow(rq).p;
    for (i64 w = st >> 5; w <= (e >> 5) && st <= e; ++w)
      for_lanes(bip_mask(load_word(Rp, w), load_word(Qp, w)) & lane_range(w, st, e), w, [&](i64 x) { fn(kind, x); });
  }
}

}  // namespace snapmc::mesher::grid
