#pragma once
/// \file pillows.hpp
/// Remove the closed zero-volume pieces ("pillows") that ungluing leaves of SnapMC's collapsed
/// sheets.
///
/// Snapping can squeeze a thin positive region to zero thickness: its '=' facets come out twice,
/// once from each cell, with opposite orientations (paper Fig. 5). `make_manifold` keeps both
/// copies as the two sheets of a closed surface. Where such a sheet meets the rest of the surface
/// along an edge the copies go to different sheets and stop being duplicates; where it does not
/// (it touches the surface only at vertices, or ungluing closes it up at every rim edge) the two
/// copies form a closed component of their own whose every triangle has its reverse twin on the
/// same three vertex indices: a pillow. No output that keeps the triangles, their corner
/// positions and closedness can avoid those duplicates (two triangles that share all three edges
/// share all three vertices), so a tool that rejects duplicate faces needs the pillows removed:
/// they enclose no volume and separate nothing. Removing whole components keeps every other
/// edge's triangles, so closed stays closed and manifold stays manifold.

#include <cstdint>
#include <vector>

#include <snapmc/core/surface_mesh.hpp>

namespace snapmc::repair {

struct PillowRemoval {
  SurfaceMesh mesh;                        ///< the input without its pillows, unused points dropped
  std::vector<std::uint32_t> kept_triangles;  ///< for each output triangle, its input index
  std::vector<std::uint32_t> kept_points;     ///< for each output point, its input index
  std::uint64_t pillows = 0;               ///< components removed
  std::uint64_t triangles_removed = 0;
  std::uint64_t points_removed = 0;
  /// Triangles of the output that still have a reverse twin (same vertex indices): they lie in
  /// components with other triangles, so removing them would open the surface.
  std::uint64_t duplicate_triangles_left = 0;
};

/// Removes every edge-connected component that is closed on its own (each of its edges used by
/// exactly two triangles) and in which each triangle has a reverse twin on the same three vertex
/// indices. Meant for the output of make_manifold; on a glued mesh a component touching an edge
/// with three or more triangles is attached there and kept. Triangle and point order are kept;
/// points used only by removed triangles are dropped. Throws std::invalid_argument for an index
/// out of range. The mesh is taken by value: move it in and it is compacted in place (and not
/// copied at all when there is nothing to remove). Output identical for any thread count.
[[nodiscard]] PillowRemoval remove_pillows(SurfaceMesh mesh);

}  // namespace snapmc::repair
