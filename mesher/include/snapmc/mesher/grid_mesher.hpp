#pragma once
/// \file grid_mesher.hpp
/// Isosurfaces of regular grids: Marching Cubes with an extended ('-','=','+') cube table
/// (Raman & Wenger 2008, §5), classic Marching Cubes with a binary table, and SnapMC (§6).
///
/// Pipeline (all passes run in parallel over z-slabs; the output does not depend on the thread
/// count because every id comes from prefix sums over rows, never from thread timing):
///  1. label every grid vertex '-', '=', '+' by EXACT comparison of its value (in its own type)
///     with the isovalue; NaN/Inf values get a fourth "non-finite" label. Each x-row records the
///     range where its labels change, so uniform runs of '-' or '+' cells are skipped.
///  2. SnapMC (snap > 0): a strictly signed vertex u whose incident bipolar edge (strict '+' to
///     strict '-', both finite) has its linear-interpolation crossing strictly closer than
///     snap·L to u (L = that edge's world length) is relabelled '='. Decisions read the original
///     values only, so they do not cascade.
///  3. per row: count the iso-vertices (used '=' vertices, bipolar x/y/z edges) and, per cell
///     row, the triangles given by the table; prefix sums give every row its first ids.
///  4. write triangles and vertices straight into the preallocated arrays.
///
/// Iso-vertex keys (global, see `grid_vertex_key`): a grid vertex for '=' vertices, a grid edge
/// (lower endpoint, axis) for bipolar edges. Cells sharing a face produce the same keys, so there
/// is no merging, no hashing and no tolerance. Vertex order: by row (k, then j), inside a row the
/// used '=' vertices, then the x-, y- and z-edge crossings, each in increasing x.
///
/// Positions: an edge crossing is interpolated in double from the lower endpoint:
/// origin + (g + t)·spacing along the edge's axis, t = (iso - f(lower)) / (f(upper) - f(lower)),
/// g the global index of the lower endpoint, so the same edge gives bit-identical coordinates in
/// every block. A '=' vertex of the original field lies on its grid vertex; a snapped vertex is
/// moved back to its winning original crossing: among the incident crossings closer than snap·L
/// (the ones that made it snap), the nearest in world distance; ties: the smaller global id of
/// the edge's other endpoint.
///
/// Normals (optional): the central-difference gradient (one-sided at the grid boundary or next to
/// a non-finite value) interpolated along the edge for a crossing, taken at the grid vertex for a
/// '=' or snapped vertex (its crossing is within snap·L), normalised and pointing to the side the
/// triangles face ('-' for a TowardNegative table).
///
/// Non-finite values: a NaN/Inf vertex is never an iso-vertex and never snaps; every cell
/// touching one is skipped (counted in GridMeshStats::skipped_nonfinite_cells).
///
/// Grid boundary (§5): for each square of the global domain boundary whose corners are four '='
/// or three '=' and one '-', the triangles that the table puts in that face of a cube whose other
/// corners are '-', reversed (so they face out of the domain for a TowardNegative table).
///
/// Duplicates (§5, Fig. 5): a cell whose whole patch lies in one face ("flat" entry) and the cell
/// across that face, flat on the same face, emit the same triangles with opposite orientations —
/// the surface collapsed onto itself. The same holds for a flat cell and the boundary triangles
/// of its face. `KeepBoth` keeps both (default), `KeepOne` keeps those of the lower cell id (for a
/// boundary face: the cell's, not the boundary's), `DropBoth` removes both.
///
/// Blocks (for distributed meshing): a Volume may be a block of a bigger global grid of
/// `block.global_dims` vertices; its vertex (i,j,k) is global vertex offset + (i,j,k), and
/// `Volume::origin` / `spacing` are those of the GLOBAL grid (positions are computed from global
/// indices, so blocks agree bit for bit). A side of the block that has a neighbour (offset > 0,
/// resp. offset + dims < global_dims) carries `block.ghost` vertex layers that belong to the
/// neighbour. The block meshes exactly the cells whose lowest corner lies in its core
/// [ghost_lo, dims - 1 - ghost_hi) along each axis; neighbouring cores share one vertex plane
/// (the core of block A ends where the core of block B begins), so every cell is meshed once.
/// A block infers which sides have neighbours from offset and dims, so its ghost layers must not
/// reach the global boundary (each core must be more than `ghost` cells away from the far side).
/// One ghost layer suffices for everything except duplicates handling (KeepOne/DropBoth) with
/// snapping across a seam, which looks at the snapped label of the vertex beyond the neighbour
/// cell: use ghost = 2 there. Stitch blocks by `vertex_keys`.

#include <array>
#include <cstdint>
#include <functional>
#include <vector>

#include <snapmc/core/surface_mesh.hpp>
#include <snapmc/core/volume.hpp>
#include <snapmc/core/iso_table.hpp>

namespace snapmc::mesher {

/// Where a Volume sits in a bigger global grid (see the file comment). Default: the volume is the
/// whole grid.
struct Block {
  std::array<std::int64_t, 3> offset{0, 0, 0};       ///< global index of local vertex (0,0,0)
  std::array<std::int64_t, 3> global_dims{0, 0, 0};  ///< 0 = the volume itself
  int ghost = 1;  ///< vertex layers on each side that has a neighbour block
  /// Optional, per axis: the ghost layers actually present below / above the block's core, for a
  /// block whose ghost layers the global boundary cuts short (a streamed slab whose core ends one
  /// cell before the last plane). -1 (default): `ghost` on a side that has a neighbour (offset > 0,
  /// resp. offset + dims < global_dims), 0 on the others. A side with 0 layers that is not on the
  /// global boundary has no neighbour cells meshed by anyone: that is the caller's choice.
  std::array<int, 3> ghost_below{-1, -1, -1}, ghost_above{-1, -1, -1};
};

struct GridMeshOptions {
  double isovalue = 0.0;  ///< must be finite
  double snap = 0.0;      ///< SnapMC γ in [0, 0.5]; needs a ternary table when > 0
  /// Required: a cube table in bit order. Ternary = extended Marching Cubes; binary = classic
  /// Marching Cubes ('=' counted as '+').
  const tablegen::IsoTable* table = nullptr;
  enum class Duplicates : std::uint8_t { KeepBoth, KeepOne, DropBoth } duplicates = Duplicates::KeepBoth;
  bool boundary_triangles = true;  ///< add the §5 triangles on the global grid boundary
  bool normals = false;            ///< per-vertex normals from the central-difference gradient
  /// SnapMC keeps every piece of the surface (mesher/src/grid/components.cpp, keep.cpp):
  ///  - no component of the strict '+' region (26-connected) or of the strict '-' region
  ///    (6-connected) vanishes or splits: a component whose every vertex would snap snaps none,
  ///    and one whose vertices that stay strict would fall apart keeps a few shortest paths of
  ///    its snapping vertices strict, so they stay one connected set;
  ///  - the unsnapped extended-MC surface stays within one grid unit (the smallest spacing) of
  ///    the output: snapped vertices that no triangle uses, '=' vertices snapping left unused,
  ///    crossings too far from what they snapped to, and cells whose unsnapped triangles lie too
  ///    far from the output get their snapped vertices back, until none is left;
  ///  - no flat duplicate pair is left (a sheet collapsed onto itself, which --manifold could
  ///    only cut off as a pillow): each gets one '+' corner, a snapped one kept strict or an
  ///    original '=' one "lifted" to '+'.
  /// Kept and lifted vertices do not snap; instead the crossings on their edges closer than
  /// snap·L are moved out to exactly snap·L, so every crossing still lies at least snap·L from
  /// both ends of its edge and the paper's angle and length bounds hold. Needs the whole grid (no
  /// blocks). Deterministic: independent of the thread count.
  bool keep_components = false;
  /// Optional: which cells to mesh. One byte per vertex in the volume's layout (x fastest); the
  /// cell whose lowest corner is local vertex v is meshed only if cell_mask[v] != 0 (the bytes of
  /// the last vertex layer along each axis are never read). A masked-out cell emits nothing (nor
  /// its §5 boundary triangles, nor a flat duplicate pair with a kept neighbour); vertices no kept
  /// cell uses are left out, the others keep their order. Labels and snap decisions still read
  /// every vertex. Not with keep_components.
  const std::uint8_t* cell_mask = nullptr;
  int threads = 0;                 ///< 0 = TBB's default
  /// Called from the calling thread between passes with the fraction done in [0,1].
  std::function<void(double)> progress;
  Block block;
  /// Optional output: the global key (see grid_vertex_key) of every output vertex.
  std::vector<std::uint64_t>* vertex_keys = nullptr;
};

struct GridMeshStats {
  std::uint64_t triangles = 0;
  std::uint64_t vertices = 0;
  std::uint64_t snapped_vertices = 0;         ///< vertices relabelled '=' by snapping (all labelled, used or not)
  std::uint64_t skipped_nonfinite_cells = 0;  ///< owned cells with a NaN/Inf corner
  std::uint64_t duplicate_pairs = 0;          ///< flat triangle pairs found (whatever the policy)
  std::uint64_t boundary_triangles = 0;       ///< boundary triangles emitted
  std::uint64_t protected_components = 0;     ///< keep_components: components kept from vanishing
  std::uint64_t reconnected_components = 0;   ///< keep_components: components kept from splitting
  std::uint64_t protected_vertices = 0;       ///< keep_components: vertices that would snap, kept strict
  std::uint64_t lifted_vertices = 0;          ///< keep_components: '=' vertices of flat sheets given a '+' label
  // phase times in seconds
  double label_s = 0, snap_s = 0, count_s = 0, prefix_s = 0, write_s = 0, position_s = 0, normals_s = 0;
  double mesh_s = 0;  ///< total, volume in memory to mesh in memory
};

/// The isosurface of `volume` at `options.isovalue`. Throws std::invalid_argument for a missing
/// or non-cube table, a table whose entries use non-bipolar edges or non-'=' vertices, a snap
/// outside [0, 0.5] (or > 0 with a binary table), a non-finite isovalue, an inconsistent block, or
/// a cell mask with keep_components.
[[nodiscard]] SurfaceMesh mesh_grid(const VolumeView& volume, const GridMeshOptions& options,
                                    GridMeshStats* stats = nullptr);
/// The same over a Volume's own values.
[[nodiscard]] SurfaceMesh mesh_grid(const Volume& volume, const GridMeshOptions& options,
                                    GridMeshStats* stats = nullptr);

/// Key kinds: 0 = grid vertex, 1/2/3 = grid edge along x/y/z from that (lower) vertex.
[[nodiscard]] constexpr std::uint64_t grid_vertex_key(std::uint64_t global_vertex_id, int kind) {
  return global_vertex_id * 4u + static_cast<std::uint64_t>(kind);
}
[[nodiscard]] constexpr std::uint64_t key_vertex(std::uint64_t key) { return key >> 2; }
[[nodiscard]] constexpr int key_kind(std::uint64_t key) { return static_cast<int>(key & 3u); }

}  // namespace snapmc::mesher
