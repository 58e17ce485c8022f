#pragma once
/// \file verify.hpp
/// Proves, entry by entry, the properties a lookup table must have to be used by the mesher.
///
/// For every entry (labelling) of the table:
///  - "ids": every triangle's iso-vertex ids exist; an iso-vertex on a cell vertex is used only
///    when that vertex is '=', one on a cell edge only when the edge is bipolar ('+' to '-');
///  - "degenerate": a triangle's three iso-vertices are distinct and not collinear at the
///    reference positions (exact), nor at `random_positions` random positions of the edge
///    iso-vertices strictly inside their edges (exact rational positions k/1024);
///  - "closed": every patch edge not lying in a cell facet is shared by exactly two triangles,
///    and no edge by more than two;
///  - "separation": every bipolar edge carries a patch vertex, and the straight segment between
///    each '+' and each '-' vertex meets a patch triangle (exact predicates);
///  - "facet": on every cell facet, the patch boundary edges that lie in that facet (and not on a
///    cell edge) are exactly the ones the facet's own labels determine (the 2-D construction:
///    the edges of conv(W ∩ facet) inside the facet, when that hull is 2-dimensional), so cells of
///    different types that share a facet meet without cracks;
///  - "orientation": the two triangles on an interior patch edge use it in opposite directions,
///    and every triangle faces the '-' side (or '+' for Orientation::TowardPositive): no '+' or '='
///    vertex, nor any W point, lies strictly in front of it, and some '-' vertex does.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <snapmc/core/iso_table.hpp>

namespace snapmc::tablegen {

struct VerifyIssue {
  std::size_t entry = 0;
  std::string check;    ///< "ids", "degenerate", "closed", "separation", "facet", "orientation", "table"
  std::string message;
};

struct VerifyOptions {
  int random_positions = 32;  ///< random edge positions tried per triangle
  std::uint64_t seed = 1;
  int threads = 0;            ///< 0 = all cores
  std::size_t max_issues = 1000;
};

struct VerifyReport {
  std::size_t entries_checked = 0;
  std::size_t triangles_checked = 0;
  std::vector<VerifyIssue> issues;  ///< sorted by entry, at most max_issues
  std::size_t failing_entries = 0;
  [[nodiscard]] bool ok() const { return failing_entries == 0 && issues.empty(); }
};

[[nodiscard]] VerifyReport verify_table(const IsoTable& table, const VerifyOptions& options = {});

/// Human-readable label string of an entry, vertex 0 first, e.g. "+=--".
[[nodiscard]] std::string entry_label_string(Labels l, std::size_t entry, int num_vertices);

}  // namespace snapmc::tablegen
