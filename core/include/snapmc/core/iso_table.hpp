#pragma once
/// \file iso_table.hpp
/// An isosurface lookup table over one convex cell: plain data, no algorithms.
///
/// Entry index of a labelling:
///  - Labels::Ternary: sum_j label(v_j) * 3^j with '-' = 0, '=' = 1, '+' = 2 (the .xit BASE3
///    encoding of the IJK tools);
///  - Labels::Binary:  sum_j [v_j is '+'] * 2^j.
/// Iso-vertex numbering: for a ternary table, iso-vertex i < n (n = number of cell vertices) lies
/// on cell vertex i and iso-vertex n + e on cell edge e; a binary table has only the edge
/// iso-vertices, numbered e. Each table keeps its list in `iso_vertices`, so a table read from a
/// file with another numbering stays usable.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <snapmc/core/cell.hpp>
#include <snapmc/core/label.hpp>

namespace snapmc::tablegen {

using snapmc::Label;  // the shared vocabulary (core/label.hpp)

enum class Labels : std::uint8_t { Ternary, Binary };

/// Which side the triangle normals (counter-clockwise, right-hand rule) face.
enum class Orientation : std::uint8_t { TowardNegative, TowardPositive };

struct IsoVertex {
  enum class Kind : std::uint8_t { Vertex, Edge };
  Kind kind = Kind::Edge;
  int index = 0;  ///< cell vertex index (Kind::Vertex) or cell edge index (Kind::Edge)
  friend bool operator==(const IsoVertex&, const IsoVertex&) = default;
};

using Triangle = std::array<std::uint8_t, 3>;  ///< iso-vertex ids

struct IsoTable {
  cells::Cell cell;
  Labels labels = Labels::Ternary;
  Orientation orientation = Orientation::TowardNegative;
  std::vector<IsoVertex> iso_vertices;
  std::vector<std::uint32_t> offsets;  ///< num_entries()+1 prefix sums into `triangles`
  std::vector<Triangle> triangles;     ///< all entries' triangles, entry after entry

  [[nodiscard]] std::size_t num_entries() const { return offsets.empty() ? 0 : offsets.size() - 1; }
  [[nodiscard]] std::span<const Triangle> entry(std::size_t e) const {
    return {triangles.data() + offsets[e], triangles.data() + offsets[e + 1]};
  }
  friend bool operator==(const IsoTable&, const IsoTable&) = default;
};

/// Number of entries of a table with `n` cell vertices: 3^n or 2^n.
[[nodiscard]] constexpr std::size_t num_entries(Labels l, int n) {
  std::size_t r = 1;
  for (int i = 0; i < n; ++i) r *= (l == Labels::Ternary ? 3u : 2u);
  return r;
}

/// Labels of entry `e` (vertex j first), for a table with `n` vertices.
[[nodiscard]] inline std::vector<Label> entry_labels(Labels l, std::size_t e, int n) {
  std::vector<Label> out(static_cast<std::size_t>(n));
  const std::size_t base = l == Labels::Ternary ? 3 : 2;
  for (int j = 0; j < n; ++j) {
    const auto d = e % base;
    e /= base;
    out[static_cast<std::size_t>(j)] =
        l == Labels::Ternary ? static_cast<Label>(d) : (d ? Label::Pos : Label::Neg);
  }
  return out;
}

}  // namespace snapmc::tablegen
