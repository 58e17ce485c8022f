#pragma once
/// \file manifold.hpp
/// Unglue a SnapMC surface into a combinatorial, consistently oriented 2-manifold.
///
/// Snapping (paper §6) glues sheets of the isosurface at vertices, edges and facets; glued facets
/// appear as duplicate triangles of opposite orientation. `make_manifold` keeps every triangle
/// (same count, order, corner positions and orientation) and only changes which vertex *index*
/// each corner uses, so the output's triangles around every vertex form one fan and every edge
/// has one or two triangles, two only when they use it in opposite directions.
///
/// The rule. Triangle normals point away from the positive region (SnapMC convention).
///  1. Every undirected edge {u,v} with exactly two triangles using it in opposite directions
///     keeps them together. An edge used by k ≥ 3 triangles, or by two in the same direction, is
///     *unglued*: its triangles are sorted by angle around the edge (axis u→v, u the smaller
///     index), with exact orientation predicates — no tolerance decides anything. A triangle whose
///     normal points counter-clockwise (it uses the edge u→v) has its back, the positive side, on
///     its clockwise side, and the reverse for the other direction; each triangle is paired with
///     the angular neighbour across its back-side sector, so pairs always use the edge in opposite
///     directions and bound one positive sector (a non-crossing, stack-like matching around the
///     edge; triangles that cannot be matched keep the edge as a boundary edge of their own).
///  2. Coincident triangles (zero-width sector, e.g. a duplicate pair) are ordered so that the
///     labels of all sectors around the edge alternate consistently, reading the label of the
///     sector before a group of coincident triangles from the neighbouring groups (a lone
///     triangle, or a group with one more triangle of one direction). So a duplicate pair lying in
///     a negative sector has its zero-width sector on the back side: it becomes the two sheets of
///     a thin closed surface, as SnapMC's collapsed '=' facets are (paper Fig. 5); a duplicate
///     pair between two positive sectors (two solids glued at a face) goes back to each solid.
///     When every group is balanced (as many of each direction: an edge inside a glued or
///     collapsed flat region), the triangles are paired across the real, non-zero-width sectors:
///     each solid keeps its own facets and each layer of a collapsed sheet continues through the
///     edge. Where the labels cannot be made consistent (an input that is not a union of
///     oriented sheets around this edge), coincident backward triangles go before forward ones.
///     Nothing is ever deleted.
///  3. Each vertex is split into one copy per fan: triangles around it connected through edges
///     kept together in 1.–2. Numbering corner j of triangle t as 3t+j, the copy whose fan holds
///     the vertex's first corner keeps the input index; the other copies of all vertices are
///     appended after the input points in the order of their own first corners.
///  4. The result is checked. Pairing a balanced edge across its real sectors can make the two
///     layers of a collapsed sheet use the same two vertices twice (a chord of the sheet whose
///     ends are both on its rim): such an edge is paired the other way (each duplicate pair
///     closes up there, cutting the sheet into thin closed pieces) and step 3 is redone. The
///     same can happen at any unglued edge (e.g. four triangles whose positive sectors are
///     joined around both ends by the rest of the surface): the angular pairing is then
///     globally impossible, and the partners of two pairs that share both output vertices are
///     exchanged, (f1,b1),(f2,b2) -> (f1,b2),(f2,b1) (`pairs_exchanged`), preferring an exchange
///     that keeps the matching non-crossing. Every triangle stays paired, so no edge opens, and
///     the fans at both ends split in two; step 3 is redone. Only if an edge still has more
///     than two triangles that no exchange can separate (an unpaired triangle among them) are
///     the extra triangles' corners detached (`corners_detached`, which opens boundary). A
///     triangle detached at one end of an edge no longer shares that edge, so the fans at the
///     other end are not joined through it either (else that end could keep two fans on one
///     copy).
/// Boundary edges of the input stay boundary; a closed, consistently oriented input whose sheets
/// are glued (SnapMC output) stays closed. An input edge used by k triangles in one direction and
/// m in the other needs at least |k-m| boundary edges in any output that keeps the triangles (a
/// pair uses it once each way, and only triangles of that edge can share a copy of it): e.g. the
/// rim of an open sheet (SnapMC output clipped at the volume border) glued to an edge of another
/// sheet, k + m = 3. Such an edge counts as non-manifold, not boundary, in the input, so the
/// output has exactly `unpaired_triangles` = sum of |k-m| more boundary edges than the input
/// counts (when nothing was detached), the least possible: no edge is opened beyond that.
/// Degenerate triangles (repeated index) get corners of their own.
///
/// Duplicates that remain are pillows: closed components of reverse-twin pairs (a collapsed sheet
/// that closed up at every rim edge). No output keeping the triangles can avoid them;
/// `remove_pillows` (pillows.hpp) removes them for tools that reject duplicate faces.

#include <cstdint>
#include <vector>

#include <snapmc/core/surface_mesh.hpp>

namespace snapmc::repair {

struct ManifoldOptions {
  /// When > 0, each copy of a split vertex is moved by this distance along the mean (area
  /// weighted) normal of its own fan, so tools that weld coincident vertices keep the sheets
  /// apart. Vertices that were not split never move. 0: positions unchanged. The layers of a
  /// collapsed sheet move apart (normals point away from the thin positive region); copies of
  /// two solids touching at a vertex or an edge move towards each other's side by `separate`,
  /// so keep it far below the edge length: the point is only that copies stop coinciding.
  double separate = 0.0;
};

struct ManifoldResult {
  SurfaceMesh mesh;
  /// For each output point, the input point it copies.
  std::vector<std::uint32_t> source_point;
  std::uint64_t vertices_split = 0;   ///< input vertices that got more than one copy
  std::uint64_t vertices_added = 0;   ///< output points minus input points
  std::uint64_t edges_unglued = 0;    ///< input edges with ≥ 3 triangles or 2 in the same direction
  std::uint64_t edges_opened = 0;     ///< of those, edges where some triangle was left unpaired
  /// Triangles left unpaired at unglued edges, each one output boundary edge that the input
  /// counted as non-manifold; equals the sum of |k-m| over those edges (the minimum, see above).
  std::uint64_t unpaired_triangles = 0;
  std::uint64_t ambiguous_edges = 0;  ///< unglued edges where every coincident group was balanced
  std::uint64_t pairs_exchanged = 0;  ///< partner exchanges made by the final check (step 4)
  std::uint64_t corners_detached = 0; ///< corners detached by the final check (step 4)
  std::uint64_t degenerate_triangles = 0;  ///< triangles with a repeated index, given own corners
};

/// Ungluing as described above. Throws std::invalid_argument for an index out of range.
/// Runs in parallel (TBB); the output does not depend on the thread count. Cost: a few linear
/// passes over the mesh plus work proportional to the non-manifold part (the edges of 1.–2. and
/// the vertices around them): about 20 ms on 2 cores for a 700k-triangle SnapMC surface, plus the
/// first touch of its scratch (~12 MB for that surface) in a process that has not used it.
/// The mesh taken by value becomes the result's: its triangles are rewritten in place at the
/// split vertices, and the copies are appended to its points (and normals) — without a copy of
/// the arrays when they have the capacity (mesh_grid's output has some).
[[nodiscard]] ManifoldResult make_manifold(SurfaceMesh&& in, const ManifoldOptions& options = {});
/// The same on a copy of `in`.
[[nodiscard]] ManifoldResult make_manifold(const SurfaceMesh& in, const ManifoldOptions& options = {});

}  // namespace snapmc::repair
