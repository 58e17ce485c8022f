#pragma once
// Internal: exact reference positions of a cell's iso-vertices and their facet memberships.

#include <snapmc/core/cell.hpp>
#include <snapmc/hull/convex_hull.hpp>
#include <snapmc/core/iso_table.hpp>

#include <array>
#include <cstdint>
#include <span>
#include <vector>

namespace snapmc::tablegen::detail {

struct CellGeometry {
  explicit CellGeometry(const cells::Cell& c);
  const cells::Cell& cell;
  std::vector<std::uint64_t> vertex_facets;  ///< bit f: vertex lies on facet f
  /// Ternary numbering (vertex v, then n + edge e). Positions are 2x the cell's coordinates, so a
  /// midpoint is the exact sum of its endpoints.
  std::vector<hull::IPoint> iso_position;
  std::vector<std::uint64_t> iso_facets;  ///< bit f: iso-vertex lies on facet f
  std::vector<std::array<hull::IPoint, 3>> facet_points;  ///< first three corners of each facet
};

/// Iso-vertex ids (ternary numbering) of W: '+' and '=' vertices, then midpoints of bipolar edges.
std::vector<int> w_set(const CellGeometry& g, std::span<const Label> labels);
std::vector<Triangle> patch(const CellGeometry& g, std::span<const Label> labels, Orientation orientation);

}  // namespace snapmc::tablegen::detail
