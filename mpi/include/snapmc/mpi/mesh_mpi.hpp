#pragma once
/// \file mesh_mpi.hpp
/// A regular volume meshed by the P processes of an MPI communicator, written as ONE file that is
/// byte for byte the one-process output, for every P.
///
///  1. Rank r takes slab r of `mesher::split_slabs(nz, P)` and reads only its vertex planes (its
///     cells' planes plus `kSlabGhost` on each side) from its own PlaneSource: no rank holds the
///     whole volume.
///  2. It meshes the slab (`mesher::mesh_slab`): vertices in global order, global keys.
///  3. Seams: rank r sends the vertices of its top plane to rank r+1, which joins them into its own
///     (`mesher::join_seam`, the union in one-process order) and owns them.
///  4. Exclusive scans of the owned vertex counts give every rank its first vertex id; rank r+1
///     sends back the ids of the seam vertices rank r sent, so every triangle has global ids.
///  5. Every rank encodes its owned vertices and its triangles (formats::SurfaceEncoder, the same
///     bytes write_surface writes), exclusive scans of the byte counts give the offsets, and all
///     write the file collectively (MPI_File_write_at_all); rank 0 the header, the last rank the
///     footer.
///
/// Errors: every step ends with `agree`, so an exception on any rank (a bad file, a truncated
/// slab, a full disk) becomes the same `Failure` on every rank, carrying the lowest failing rank's
/// message; nothing is renamed onto the target (the caller writes to a temporary and commits only
/// after success).

#include <cstdint>
#include <exception>
#include <filesystem>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include <mpi.h>

#include <snapmc/core/streams.hpp>
#include <snapmc/formats/surface_io.hpp>
#include <snapmc/mesher/grid_mesher.hpp>
#include <snapmc/mesher/slabs.hpp>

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
/// Failure (message of the lowest rank that threw, prefixed "rank R: " when there are several
/// ranks). Collective: every rank must call it.
void agree(MPI_Comm comm, const std::function<void()>& step);

/// This rank's part of the whole mesh.
struct RankMesh {
  mesher::SlabRange range;         ///< the rank's cell and vertex planes
  mesher::SlabMesh slab;           ///< its slab, the seam from below joined in; slab.stats counts what it owns
  std::vector<std::uint32_t> ids;  ///< output id of every slab vertex
  std::uint64_t first_vertex = 0;  ///< output id of its first owned vertex
  std::uint64_t owned = 0;         ///< owned vertices: slab vertices [0, owned)
  std::uint64_t total_vertices = 0, total_triangles = 0;
  bool normals = false;            ///< whether the surface has normals (every rank, even one without vertices)
  double read_s = 0, mesh_s = 0, exchange_s = 0;
};

/// Steps 1-4 above. `source` is this rank's own (each rank opens the file itself); `options` as
/// for mesh_grid (no keep_components, no cell_mask; block and vertex_keys are set here).
/// Collective.
[[nodiscard]] RankMesh mesh_grid_mpi(MPI_Comm comm, PlaneSource& source, const mesher::GridMeshOptions& options);

/// Step 5: writes the whole surface to `path` (rank 0's value counts; a temporary the caller
/// renames) in the format of `format_path`'s extension (.ply .stl .off .obj). Collective.
void write_surface_collective(MPI_Comm comm, const RankMesh& part, const std::filesystem::path& path,
                              const std::filesystem::path& format_path, const formats::WriteOptions& options);

/// The surface as one `.vtp` piece per rank (formats::pvtp_piece_path of `index`), each its slab's
/// vertices and triangles; rank 0 then writes the `.pvtp` index to `index_tmp` (a temporary the
/// caller renames onto `index`). Pieces of a failed run are removed. Collective.
void write_pieces(MPI_Comm comm, const RankMesh& part, const std::filesystem::path& index,
                  const std::filesystem::path& index_tmp, const formats::WriteOptions& options);

/// The whole run's counts on every rank: sums, phase times the slowest rank's.
[[nodiscard]] mesher::GridMeshStats reduce_stats(MPI_Comm comm, const mesher::GridMeshStats& mine);

}  // namespace snapmc::mpi
