#pragma once
/// \file streaming.hpp
/// Out-of-core meshing of a regular volume: the grid is read and meshed one z-slab at a time
/// (slabs.hpp) and the surface handed to a `SurfaceSink` as each slab is joined to the next, so
/// peak memory is one slab's values and state plus two slabs' surface, whatever the volume's size.
/// The sink receives exactly what `mesh_grid` on the whole volume returns (same vertices, bits,
/// order, triangles; same counts), for every slab size.
///
/// Memory model (`slab_bytes`): a slab of c cell planes holds c + 1 + 2·kSlabGhost vertex planes of
/// values plus the mesher's per-vertex state (2-bit labels, the used-'=' and snap bitsets, row
/// summaries): about (value size + 0.75) bytes per vertex, and the surface of two slabs.
/// Not available streamed: keep_components and cell_mask (they need the whole grid).

#include <cstdint>
#include <functional>
#include <optional>
#include <utility>
#include <span>

#include <snapmc/core/streams.hpp>
#include <snapmc/mesher/grid_mesher.hpp>

namespace snapmc::mesher {

struct StreamOptions {
  /// Cell planes per slab; 0 = as many as fit `memory_limit` (at least one).
  std::int64_t slab_cells = 0;
  /// Bytes the slab's values and state may take when slab_cells is 0 (the surface comes on top).
  std::int64_t memory_limit = std::int64_t{1} << 30;
  /// Called from the calling thread after every slab with the fraction of cell planes done.
  std::function<void(double)> progress;
  /// Optional: mesh only the cell planes [first_cell_plane, end_cell_plane) (-1: to the last), a
  /// process's share of the grid (mpi/). The range's first and last planes are not joined with
  /// anything beyond it: the vertices of those planes that the range's cells use are handed to
  /// the sink as the range's own (first and last), and the caller joins them with its
  /// neighbours' (slabs.hpp, join_seam).
  std::int64_t first_cell_plane = 0, end_cell_plane = -1;
  /// Optional: called with the global keys of the vertices just before each sink.vertices call
  /// (same count, same order).
  std::function<void(std::span<const std::uint64_t>)> vertex_keys;
};

struct StreamStats {
  std::int64_t slabs = 0;        ///< how many slabs were meshed
  std::int64_t slab_cells = 0;   ///< cell planes per slab (the last may have fewer)
  std::int64_t slab_bytes = 0;   ///< the model's bytes for one slab's values and state
  double read_s = 0;             ///< time in PlaneSource::read_planes
  double write_s = 0;            ///< time in the SurfaceSink
  /// The finite values' range over the planes the range owns (every plane of the grid once when
  /// meshing it whole); nullopt when none is finite. What the isovalue is checked against.
  std::optional<std::pair<double, double>> value_range;
};

/// Values and state of one slab of `cells` cell planes (the memory model above).
[[nodiscard]] std::int64_t slab_bytes(const VolumeInfo& info, std::int64_t cells);
/// The most cell planes a slab may have within `budget` bytes (at least 1).
[[nodiscard]] std::int64_t slab_cells_for(const VolumeInfo& info, std::int64_t budget);

/// Meshes the volume `source` delivers, slab by slab, into `sink`. `options` as for mesh_grid
/// (its block, vertex_keys and progress are not used; keep_components and cell_mask are refused
/// with std::invalid_argument). Returns the whole grid's counts; the phase times are sums over
/// slabs. Errors of the source or sink propagate; the sink then holds a partial surface that its
/// owner discards.
GridMeshStats mesh_grid_streamed(PlaneSource& source, const GridMeshOptions& options, const StreamOptions& stream,
                                 SurfaceSink& sink, StreamStats* stats = nullptr);

}  // namespace snapmc::mesher
