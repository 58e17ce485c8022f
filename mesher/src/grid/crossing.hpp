#pragma once
// The crossing on a grid edge, as the position and normal passes both place it.

#include <snapmc/mesher/snap_rule.hpp>

#include "grid/state.hpp"
#include "grid/values.hpp"

namespace snapmc::mesher::grid {

/// The crossing fraction of the axis-a edge from vertex o (its lower end) to o + stride. With
/// keep_components, a crossing closer than γ·L to a protected endpoint (one that would have
/// snapped, see components.cpp) is moved out to exactly γ·L from it; snap::qualifies decides
/// "closer", as it decides every snap.
template <class T>
double clamped_fraction(const State& s, const Field<T>& f, double gamma, i64 o, int a) {
  const i64 hi = o + s.g.strides()[a];
  const double flo = f[o], fhi = f[hi], L = s.g.sp[a];
  if (s.is_protected(o) && snap::qualifies(f.iso, flo, fhi, true, L, gamma)) return gamma;
  if (s.is_protected(hi) && snap::qualifies(f.iso, fhi, flo, false, L, gamma)) return 1.0 - gamma;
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
