#pragma once
/// \file mesh_mpi.hpp
/// A regular volume meshed by the P processes of an MPI communicator and written as ONE file that
/// is byte for byte the one-process output, for every P (or as one `.vtp` piece per process and a
/// `.pvtp` index for ParaView).
///
///  1. Rank r takes the cell planes of slab r of `mesher::split_slabs(nz, P)` and streams them
///     itself (`mesher::mesh_grid_streamed` over that range, in sub-slabs within the memory
///     budget): it reads only its planes plus `kSlabGhost` on each side from its own PlaneSource,
///     so no rank holds the whole volume, nor even its whole share of it.
///  2. The sub-slabs' vertices (global order, global keys) go to spill files beside the output as
///     encoded bytes, its triangles with rank-local ids; the rank keeps in memory only the
///     vertices of its first and last plane, which it shares with its neighbours.
///  3. Seams: rank r sends its last plane's vertices to rank r+1, which joins them with its first
///     plane's (`mesher::join_seam`: the union in one-process order) and owns them.
///  4. Exclusive scans of the owned vertex counts give every rank its first vertex id; rank r+1
///     sends back the ids of the vertices rank r sent, so every triangle gets its output ids.
///  5. Every rank encodes its triangles (formats::SurfaceEncoder: write_surface's own bytes),
///     exclusive scans of each file section's byte counts give the offsets, and all ranks write
///     the file collectively (MPI_File_write_at_all): rank 0 the header, the last rank the footer.
///
/// Errors: every step ends with `agree`, so an exception on any rank (a bad file, a truncated
/// slab, a full disk) becomes the same `Failure` on every rank, carrying the lowest failing
/// rank's message; the output is only ever a temporary that the caller renames after success.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <utility>
#include <stdexcept>
#include <string>

#include <mpi.h>

#include <snapmc/core/streams.hpp>
#include <snapmc/formats/surface_io.hpp>
#include <snapmc/mesher/grid_mesher.hpp>
#include <snapmc/mesher/streaming.hpp>

namespace snapmc::mpi {

/// What every rank throws when some rank failed: the lowest failing rank's message.
class Failure : public std::runtime_error {
 public:
  Failure(int rank, const std::string& what) : std::runtime_error(what), rank_(rank) {}
  [[nodiscard]] int rank() const { return rank_; }  ///< the rank that failed first (lowest)

 private:
  int rank_;
};

/// Runs `step` on every rank, then agrees: if it threw anywhere, every rank throws the same
/// Failure (message of the lowest rank that threw, prefixed "rank R: " unless every rank threw).
/// Collective: every rank must call it; `step` must not itself call agree.
void agree(MPI_Comm comm, const std::function<void()>& step);

struct MpiOutput {
  /// Where the file is written (rank 0's value counts): a temporary the caller renames onto
  /// `target`. For a `.pvtp` target: the index's temporary.
  std::filesystem::path path;
  /// The output as the user named it: its extension picks the format (.ply .stl .off .obj, or
  /// .pvtp for one .vtp piece per rank, formats::pvtp_piece_path); spills go beside it.
  std::filesystem::path target;
  formats::WriteOptions options;
};

struct MpiMeshStats {
  mesher::GridMeshStats mesh;  ///< counts summed over ranks (the one-process counts); times the slowest rank's
  int processes = 0;
  std::int64_t slab_cells = 0;  ///< cell planes per sub-slab of rank 0
  double read_s = 0, exchange_s = 0, write_s = 0;  ///< the slowest rank's
  std::optional<std::pair<double, double>> value_range;  ///< the finite values' range, over all ranks
};

/// Steps 1-5 above. `source` is this rank's own (each rank opens the file itself); `options` as
/// for mesh_grid (no keep_components, no cell_mask); `stream` sizes the sub-slabs (its cell range
/// and callbacks are set here). Collective; the statistics are the same on every rank.
MpiMeshStats mesh_grid_mpi(MPI_Comm comm, PlaneSource& source, const mesher::GridMeshOptions& options,
                           const mesher::StreamOptions& stream, const MpiOutput& output);

}  // namespace snapmc::mpi
