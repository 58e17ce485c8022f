#pragma once
/// \file catalogue.hpp
/// The reference cells snapmc knows, and cells made from a user's points.
///
/// Reference vertex orders and (doubled) coordinates:
///  - cube:        vertex i at 2*((i&1), (i>>1)&1, (i>>2)&1)  (bit order, = VTK_VOXEL)
///  - tetrahedron: (0,0,0) (2,0,0) (0,2,0) (0,0,2)
///  - pyramid:     base (0,0,0) (4,0,0) (4,4,0) (0,4,0), apex (2,2,4)
///  - bipyramid:   equator (0,0,0) (6,0,0) (0,6,0), apexes (2,2,4) (2,2,-4)
///  - wedge:       (0,0,0) (2,0,0) (0,2,0) under (0,0,2) (2,0,2) (0,2,2)
///  - octahedron:  (2,0,0) (0,2,0) (-2,0,0) (0,-2,0) (0,0,2) (0,0,-2)
///  - pentagonal prism: pentagon (0,0) (4,0) (6,4) (2,6) (-2,4) at z=0 under the same at z=4
///  - hexagonal prism:  hexagon (0,0) (4,0) (6,4) (4,8) (0,8) (-2,4) at z=0 under the same at z=4
/// Edges are sorted pairs (a<b) in lexicographic order; facets are counter-clockwise seen from
/// outside, each starting at its smallest vertex index.

#include <array>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <snapmc/core/cell.hpp>

namespace snapmc::cells {

enum class CellKind : std::uint8_t {
  Cube, Tetrahedron, Pyramid, Bipyramid, Wedge, Octahedron, PentagonalPrism, HexagonalPrism
};

/// All catalogue kinds, in enum order.
[[nodiscard]] std::span<const CellKind> all_cell_kinds();
/// "cube", "tetrahedron", "pyramid", "bipyramid", "wedge", "octahedron", "pentagonal-prism", "hexagonal-prism".
[[nodiscard]] std::string_view cell_kind_name(CellKind kind);
/// Accepts the names above and the short forms "tet", "hex", "prism" (= wedge); throws
/// std::invalid_argument listing the valid names otherwise.
[[nodiscard]] CellKind parse_cell_kind(std::string_view name);

/// The reference cell (built once, thread-safe).
[[nodiscard]] const Cell& reference_cell(CellKind kind);

/// A convex cell from points (already doubled integers). Facets come from the exact hull with
/// coplanar triangles merged; vertex order is kept. Throws std::invalid_argument when there are
/// fewer than 4 points, duplicates, all coplanar, or a point that is not a vertex of the hull.
[[nodiscard]] Cell make_cell(std::string name, std::vector<IPoint> doubled_points);

/// A convex cell from decimal coordinates given as text ("0.866" is 866/1000 exactly, also "1e-3"):
/// scaled by one common power of ten and doubled, then make_cell. Throws std::invalid_argument
/// naming the point (1-based) for a malformed number or one needing more than 2^48 after scaling,
/// and make_cell's errors.
[[nodiscard]] Cell make_cell_from_decimals(std::string name, const std::vector<std::array<std::string, 3>>& coordinates);

/// Reads a user cell: one `x y z` per line, `#` comments, integer or decimal coordinates (parsed
/// exactly, scaled by a common power of ten and doubled). Throws std::runtime_error naming the
/// file and line for unreadable input, and the make_cell errors with the file named.
[[nodiscard]] Cell read_cell_file(const std::filesystem::path& path);

}  // namespace snapmc::cells
