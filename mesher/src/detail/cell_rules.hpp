#pragma once
/// \file cell_rules.hpp
/// The rules a cell follows beyond its table entry, written once for both meshers (grid and
/// unstructured): the paper's §5 boundary triangles and the policy for flat duplicates.
///
/// Flat duplicates (§5, Fig. 5): a cell whose whole patch lies in one of its facets ("flat"
/// entry) and the cell across that facet, flat on the same facet, produce the same triangles with
/// opposite orientations: the surface collapsed onto itself. The same holds for a flat cell on the
/// domain boundary and the boundary triangles of that facet. Policy: KeepBoth keeps both copies,
/// KeepOne keeps the copy of the lower cell (against the boundary: the cell's), DropBoth drops
/// both.
///
/// Boundary triangles (§5): a facet on the domain boundary whose corners carry no '+' and whose
/// labels make the table's patch flat on it (for a square: four '=', or three '=' and one '-')
/// gets the triangles the table puts in that facet, reversed, so that they face out of the
/// domain for a TowardNegative table and the surface is closed at the boundary.

#include <snapmc/mesher/grid_mesher.hpp>

namespace snapmc::mesher::detail {

using Duplicates = GridMeshOptions::Duplicates;

/// Whether one copy of a flat duplicate pair is kept: `lower` says it is the copy of the lower
/// cell (or, against boundary triangles, the cell's own copy rather than the boundary's).
[[nodiscard]] constexpr bool keep_flat_copy(Duplicates policy, bool lower) {
  switch (policy) {
    case Duplicates::KeepBoth: return true;
    case Duplicates::KeepOne: return lower;
    case Duplicates::DropBoth: return false;
  }
  return true;
}

/// Whether a domain-boundary facet gets §5 boundary triangles: no '+' corner and the table's
/// patch for those labels (the cell's other corners '-') lies flat in this facet.
[[nodiscard]] constexpr bool boundary_facet_has_triangles(bool any_plus_corner, bool patch_flat_on_facet) {
  return !any_plus_corner && patch_flat_on_facet;
}

}  // namespace snapmc::mesher::detail
