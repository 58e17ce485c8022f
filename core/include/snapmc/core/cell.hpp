#pragma once
/// \file cell.hpp
/// A reference convex cell: exact integer vertex coordinates, edges and outward facets.
///
/// Coordinates are *doubled* integers (the unit cube has corners 0 and 2), so that every edge
/// midpoint has integer coordinates and every predicate on vertices and midpoints is exact.
/// This header is plain data; building cells (catalogue, user cells) is in catalogue.hpp.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace snapmc::cells {

/// Exact point with (doubled) integer coordinates: every catalogue cell has even coordinates, as
/// in the IJK tools, so edge midpoints are integers. |coordinate| < 2^50 so that doubles hold it
/// exactly and every orientation predicate evaluated on it is exact.
using IPoint = std::array<std::int64_t, 3>;

/// Edge as a pair of vertex indices, first < second.
using Edge = std::array<int, 2>;

struct Cell {
  std::string name;                  ///< "cube", "tetrahedron", ... or a user's name
  std::vector<IPoint> vertices;      ///< doubled integer coordinates, in the cell's vertex order
  std::vector<Edge> edges;           ///< sorted lexicographically; edge index = position here
  std::vector<std::vector<int>> facets;  ///< vertex loops, counter-clockwise seen from outside

  [[nodiscard]] int num_vertices() const { return static_cast<int>(vertices.size()); }
  [[nodiscard]] int num_edges() const { return static_cast<int>(edges.size()); }
  [[nodiscard]] int num_facets() const { return static_cast<int>(facets.size()); }

  /// Index of edge {a,b} (either order) or -1.
  [[nodiscard]] int edge_index(int a, int b) const;

  friend bool operator==(const Cell&, const Cell&) = default;
};

inline int Cell::edge_index(int a, int b) const {
  if (a > b) std::swap(a, b);
  for (int e = 0; e < num_edges(); ++e)
    if (edges[e][0] == a && edges[e][1] == b) return e;
  return -1;
}

}  // namespace snapmc::cells
