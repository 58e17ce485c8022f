#pragma once
/// \file generate.hpp
/// The isosurface patch of one labelled convex cell (Raman & Wenger 2008, §3) and whole tables.
///
/// Patch construction: W = the cell vertices labelled '+' or '=' and the midpoints of the bipolar
/// edges ('+' to '-'). If conv(W) is 3-dimensional, the patch is the boundary facets of conv(W)
/// that do not lie in a facet of the cell, triangulated; if conv(W) lies in a cell facet and is
/// 2-dimensional, a triangulation of it; otherwise (lower-dimensional, or not in a facet) empty.
/// Hulls are exact (integer doubled coordinates, CGAL exact predicates). A planar polygon is
/// triangulated as a fan from its lexicographically smallest (z, y, x) corner, a rule that only
/// depends on positions, so two translated cells sharing a facet triangulate it the same way.
/// Triangles face the '-' side (Orientation::TowardNegative) or the '+' side.

#include <cstddef>
#include <span>
#include <vector>

#include <snapmc/core/cell.hpp>
#include <snapmc/core/iso_table.hpp>

namespace snapmc::tablegen {

/// Triangles of the patch of `cell` under `labels` (one per vertex), over the iso-vertex
/// numbering of `Labels::Ternary` tables (vertex i, then n + edge e).
[[nodiscard]] std::vector<Triangle> isosurface_patch(const cells::Cell& cell, std::span<const Label> labels,
                                                     Orientation orientation = Orientation::TowardNegative);

struct GenerateOptions {
  Labels labels = Labels::Ternary;
  Orientation orientation = Orientation::TowardNegative;
  int threads = 0;  ///< 0 = all cores
};

/// The full table: 3^n (ternary) or 2^n (binary) entries. Binary tables number their iso-vertices
/// by edge only. Deterministic whatever the thread count.
[[nodiscard]] IsoTable generate_table(const cells::Cell& cell, const GenerateOptions& options = {});

}  // namespace snapmc::tablegen
