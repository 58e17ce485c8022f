#pragma once
// The crossing on a grid edge, as the position and normal passes both place it.

#include <algorithm>

#include <snapmc/mesher/snap_rule.hpp>

#include "grid/state.hpp"
#include "grid/values.hpp"

namespace snapmc::mesher::grid {

/// How far out a crossing near a protected vertex is moved, as a fraction of its axis-a edge: to
/// the middle of the edge, but no farther than half a grid unit (the smallest spacing) from the
/// vertex, and never nearer than γ·L. A kept thin piece is then as round as its cells allow (its
/// crossings at γ·L made triangles of the paper's bound, 12.7° at γ = 0.3, where the piece's own
/// shape would allow 30°), and stays within half a unit of where the unsnapped one is.
inline double kept_fraction(const State& s, double gamma, int a) {
  const double L = s.g.sp[a], unit = std::min({s.g.sp[0], s.g.sp[1], s.g.sp[2]});
  return std::max(gamma, std::min(0.5, 0.5 * unit / L));
}

/// The crossing fraction of the axis-a edge from vertex o (its lower end) to o + stride. With
/// keep_components, a crossing closer than γ·L to a protected endpoint (one that would have
/// snapped, see components.cpp) is moved out to kept_fraction of the edge from it;
/// snap::qualifies decides "closer", as it decides every snap.
template <class T>
double clamped_fraction(const State& s, const Field<T>& f, double gamma, i64 o, int a) {
  const i64 hi = o + s.g.strides()[a];
  const double flo = f[o], fhi = f[hi], L = s.g.sp[a];
  if (s.is_protected(o) && snap::qualifies(f.iso, flo, fhi, true, L, gamma)) return kept_fraction(s, gamma, a);
  if (s.is_protected(hi) && snap::qualifies(f.iso, fhi, flo, false, L, gamma)) return 1.0 - kept_fraction(s, gamma, a);
  return snap::crossing_fraction(f.iso, flo, fhi);
}

/// The fraction of the iso-vertex on the axis-a edge from vertex o: the plain crossing, or with
/// keep_components the clamped one.
template <class T>
[[gnu::always_inline]] inline double edge_fraction(const State& s, const Field<T>& f, double gamma, i64 o, int a) {
  return s.protect.empty() ? snap::crossing_fraction(f.iso, f[o], f[o + s.g.strides()[a]])
                           : clamped_fraction(s, f, gamma, o, a);
}

}  // namespace snapmc::mesher::grid
