#pragma once
/// \file slabs.hpp
/// A regular grid meshed as a stack of z-slabs whose outputs join into exactly the output of
/// `mesh_grid` on the whole grid: the same vertices in the same order with the same bits, the
/// same triangles, the same counts. The streamed mesher (streaming.hpp) runs the slabs one after
/// the other; the MPI mesher gives each process one.
///
/// Why it is exact:
///  - a slab is a `Block` of the global grid meshing the cells whose lowest corner has z in
///    [c0, c1), with `kSlabGhost` vertex planes of the neighbours on each side (cut short only by
///    the global boundary), so every label, snap decision, position and normal is the one the
///    whole grid computes (positions come from global indices);
///  - `mesh_grid` orders vertices by row (k, then j) and, inside a row, by kind ('=' vertex, x-,
///    y-, z-edge) then x; triangles by cell row. Slab s's vertices are therefore the rows of planes
///    [c0, c1] in global order, and its triangles the global ones of its cells, in order;
///  - only the rows of the shared plane c1 are seen by two slabs. The lower slab has some of them
///    (the '=' vertices its cells use, the x- and y-edge crossings); the upper one the rest ('='
///    vertices only its cells use, the z-edges going up). The whole grid has their union, in the
///    same order: `join_seam` merges the two lists by (j, kind, x). The upper slab owns them.

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include <snapmc/core/streams.hpp>
#include <snapmc/core/surface_mesh.hpp>
#include <snapmc/mesher/grid_mesher.hpp>

namespace snapmc::mesher {

/// Vertex planes of the neighbours a slab reads on each side: two, so that duplicate handling
/// (KeepOne/DropBoth) sees the snapped labels beyond the neighbour cell (grid_mesher.hpp, Blocks).
inline constexpr int kSlabGhost = 2;

/// The z-plane of a vertex key's row (its grid vertex; an edge's lower end), in a grid of
/// `global_dims`: which slab's seam a vertex lies on.
[[nodiscard]] inline std::int64_t key_plane(std::uint64_t key, const std::array<std::int64_t, 3>& global_dims) {
  return static_cast<std::int64_t>(key_vertex(key)) / (global_dims[0] * global_dims[1]);
}

/// The cell planes [c0, c1) of a slab and the vertex planes [p0, p1) it reads.
struct SlabRange {
  std::int64_t c0 = 0, c1 = 0;
  std::int64_t p0 = 0, p1 = 0;
};

/// The slabs of a grid with `nz` vertex planes (nz - 1 cell planes), `cells` cell planes each
/// (the last one shorter when `cells` does not divide nz - 1). One empty slab when nz < 2.
[[nodiscard]] std::vector<SlabRange> plan_slabs(std::int64_t nz, std::int64_t cells);
/// The same over cell planes [first, end) only (one empty slab when first == end).
[[nodiscard]] std::vector<SlabRange> plan_slabs(std::int64_t nz, std::int64_t cells, std::int64_t first,
                                                std::int64_t end);
/// The grid's cell planes split into `parts` slabs as even as possible (the first ones one plane
/// longer); slabs may be empty (c0 == c1) when there are fewer cell planes than parts.
[[nodiscard]] std::vector<SlabRange> split_slabs(std::int64_t nz, int parts);

/// One slab's mesh: vertices in global order, local indices; `keys` the global key of every vertex.
struct SlabMesh {
  SurfaceMesh mesh;
  std::vector<std::uint64_t> keys;
  std::size_t seam_below = 0;  ///< vertices [0, seam_below) lie on plane c0, shared with the slab below
  std::size_t seam_above = 0;  ///< vertices [seam_above, n) lie on plane c1, owned by the slab above
  GridMeshStats stats;         ///< counts of what the slab owns (they add up to the whole grid's)
};

/// Meshes slab `r` of a grid `info` from its vertex planes [r.p0, r.p1) (`planes`, values in
/// info.type, x fastest). `options.block` and `options.vertex_keys` are set here.
[[nodiscard]] SlabMesh mesh_slab(const VolumeInfo& info, const SlabRange& r, std::span<const std::byte> planes,
                                 const GridMeshOptions& options);

/// The vertices a slab hands to the slab above: its rows of the shared plane.
struct SeamVertices {
  std::vector<std::uint64_t> keys;
  std::vector<Point3> points;
  std::vector<std::array<float, 3>> normals;  ///< empty without normals
};
[[nodiscard]] SeamVertices seam_above(const SlabMesh& slab);

/// Merges the seam vertices of the slab below into `slab`'s first rows (the union in global
/// order; `slab.mesh.triangles`, `keys`, `seam_below`, `seam_above` follow). Returns for each
/// vertex of `below` its index in `slab`. `global_dims` decode the keys. Throws std::logic_error if
/// a vertex both slabs have differs (a broken ghost layer: never in a correct build).
std::vector<std::uint32_t> join_seam(const SeamVertices& below, SlabMesh& slab,
                                     const std::array<std::int64_t, 3>& global_dims,
                                     std::vector<std::uint32_t>* slab_seam_moved_to = nullptr);
/// (`slab_seam_moved_to`, optional: for each of slab's first `seam_below` vertices, its new index.)

/// Adds the counts of `part` to `total` (the times too).
void add_stats(GridMeshStats& total, const GridMeshStats& part);

}  // namespace snapmc::mesher
