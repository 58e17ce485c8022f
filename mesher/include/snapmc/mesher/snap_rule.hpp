#pragma once
/// \file snap_rule.hpp
/// The SnapMC rule (Raman & Wenger 2008, §6), written once. Both meshers and the tests' oracles
/// call these functions; nothing else decides a snap.
///
/// A grid or mesh vertex u with a strict label ('-' or '+') snaps to '=' when some incident
/// bipolar edge (u, w) has its linear-interpolation crossing strictly closer to u than γ·L,
/// L the edge's world length. Decisions read the original values only, so they do not cascade.
/// A snapped vertex is moved back to its *winning* crossing: among the incident crossings that
/// qualify (only those: with edges of different lengths a nearer crossing on a short edge may not
/// qualify, and letting it win could send both ends of that edge to one point), the nearest in
/// world distance, ties to the smaller id of the edge's other endpoint.
///
/// Floating point decides here, so this file owns every formula:
///  - the crossing fraction t = (iso − f_lo) / (f_hi − f_lo) from the edge's lower endpoint (the
///    same expression the meshers use for the crossing's position, so a snapped vertex lands
///    bit for bit where the unsnapped crossing was);
///  - the distance from u, (t or 1 − t)·L;
///  - the qualification test d < γ·L, preceded by a division-free prefilter that decides every
///    case farther than kTieBand from the threshold: the computed fraction is within a few ulps
///    of |iso − f_u| / |f_w − f_u|, so outside the band the prefilter and the formula cannot
///    disagree, and inside it the formula decides. The decision pass and the winner search both
///    call `qualifies`, so a vertex that snapped always finds a winner.
///
/// Range: the formulas need f_hi − f_lo to be finite and non-zero. Values of magnitude ≥ ~9e307 on
/// one edge (only float64 volumes can hold them) overflow the difference to infinity and the
/// fraction to 0, so such an edge's crossing sits on its lower endpoint; the prefilter then defers
/// to the formula, so the two still agree (the oracle in tests/mesher/grid follows the same
/// formula). int64/uint64 values above 2^53 on both sides of the isovalue can round to one double:
/// the fraction is then NaN. Both are documented limits of double arithmetic.

#include <cmath>
#include <cstdint>

namespace snapmc::mesher::snap {

/// Half-width of the band around γ in which the prefilter defers to the exact formula.
inline constexpr double kTieBand = 1e-12;

/// Fraction along the edge from its lower endpoint (value f_lo) to its upper one (f_hi) where the
/// linear interpolant equals iso. In (0, 1) for a bipolar edge.
[[nodiscard]] inline double crossing_fraction(double iso, double f_lo, double f_hi) {
  return (iso - f_lo) / (f_hi - f_lo);
}

/// World distance from u to the crossing on edge (u, w) of length `length`; `u_is_lower` says
/// whether u is the edge's lower endpoint (the end its fraction is measured from).
[[nodiscard]] inline double crossing_distance(double iso, double fu, double fw, bool u_is_lower, double length) {
  const double t = u_is_lower ? crossing_fraction(iso, fu, fw) : crossing_fraction(iso, fw, fu);
  return (u_is_lower ? t : 1.0 - t) * length;
}

enum class Prefilter : std::uint8_t { Qualifies, Fails, NearTie };

/// Division-free answer for the crossing on (u, w) against γ: |iso − f_u| against (γ ± kTieBand)·|f_w − f_u|.
[[nodiscard]] inline Prefilter prefilter(double iso, double fu, double fw, double gamma) {
  const double du = std::abs(iso - fu), span = std::abs(fw - fu);
  if (!std::isfinite(span)) return Prefilter::NearTie;  // an overflowed difference: the formula decides
  if (du < (gamma - kTieBand) * span) return Prefilter::Qualifies;
  if (du > (gamma + kTieBand) * span) return Prefilter::Fails;
  return Prefilter::NearTie;
}

/// Whether the crossing on the bipolar edge (u, w) is strictly closer to u than γ·length: the one
/// qualification test of SnapMC.
[[nodiscard]] inline bool qualifies(double iso, double fu, double fw, bool u_is_lower, double length, double gamma) {
  switch (prefilter(iso, fu, fw, gamma)) {
    case Prefilter::Qualifies: return true;
    case Prefilter::Fails: return false;
    case Prefilter::NearTie: break;
  }
  return crossing_distance(iso, fu, fw, u_is_lower, length) < gamma * length;
}

/// The winner order among qualifying crossings: nearer first, then the smaller id of the edge's
/// other endpoint. `best_distance` starts at +infinity.
[[nodiscard]] constexpr bool beats(double distance, std::uint64_t other_id, double best_distance,
                                   std::uint64_t best_other_id) {
  return distance < best_distance || (distance == best_distance && other_id < best_other_id);
}

}  // namespace snapmc::mesher::snap
