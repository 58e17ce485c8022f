#pragma once
// The cube table flattened for the grid mesher's hot loops (private to mesher/).
//
// Every table, ternary or binary, is re-indexed by the TERNARY code of the 8 corner labels
// (Σ label_i·3^i, '-'=0 '='=1 '+'=2; a classic run only ever produces digits 0 and 2), and its
// iso-vertices are mapped to 20 cube-local slots that the mesher can turn into global ids without
// any search:
//   slot c      (0..7)  : cube corner c (bit order: c = dx | dy<<1 | dz<<2)
//   slot 8 + 4a + q     : the cube edge along axis a whose lower corner is the q-th corner without
//                         bit a, i.e. q = corner with bit a removed (x-edges: q = corner>>1, ...)

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include <snapmc/core/iso_table.hpp>
#include <snapmc/core/label.hpp>

namespace snapmc::mesher::detail {

inline constexpr int kCubeCodes = 6561;
inline constexpr std::array<int, 8> kPow3{1, 3, 9, 27, 81, 243, 729, 2187};

using SlotTri = std::array<std::uint8_t, 3>;

/// Lower corner of the edge slot 8+4a+q.
[[nodiscard]] constexpr int edge_slot_lower_corner(int axis, int q) {
  return (q & ((1 << axis) - 1)) | ((q >> axis) << (axis + 1));
}
[[nodiscard]] constexpr int edge_slot(int axis, int lower_corner) {
  return 8 + 4 * axis + ((lower_corner & ((1 << axis) - 1)) | ((lower_corner >> (axis + 1)) << axis));
}

struct CubeFlatTable {
  bool ternary = true;
  bool toward_negative = true;
  /// ntri | 0x80 when the entry is "flat" (all its triangles lie in one cube face)
  std::vector<std::uint8_t> info;
  std::vector<std::uint32_t> offset;  ///< kCubeCodes + 1, into tris
  std::vector<SlotTri> tris;
  std::vector<std::uint16_t> edge_mask;   ///< bit 4a+q: that cube edge is bipolar
  std::vector<std::uint8_t> corner_used;  ///< bit c: the entry's triangles use corner c
  std::vector<std::int8_t> flat_face;     ///< face 2a+side the entry is flat on, or -1
  /// Boundary triangles (already reversed) of face f for a code whose non-face digits are '-'.
  std::array<std::vector<std::uint8_t>, 6> bnd_count;
  std::array<std::vector<std::uint32_t>, 6> bnd_offset;
  std::vector<SlotTri> bnd_tris;

  [[nodiscard]] int ntri(int code) const { return info[code] & 0x7f; }
};

/// make_flat_table through a small process-wide cache: a table equal to a recent one (compared
/// in full, so a table edited in place is never confused with its old self) reuses its
/// flattening. Thread-safe.
[[nodiscard]] std::shared_ptr<const CubeFlatTable> cached_flat_table(const tablegen::IsoTable& table);

/// Validates `table` (a cube in bit order; every triangle on '=' corners and bipolar edges only;
/// every bipolar edge used) and flattens it. Throws std::invalid_argument with the entry named.
[[nodiscard]] CubeFlatTable make_flat_table(const tablegen::IsoTable& table);

}  // namespace snapmc::mesher::detail
