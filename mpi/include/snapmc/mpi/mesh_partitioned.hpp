#pragma once
/// \file mesh_partitioned.hpp
/// A partitioned unstructured mesh (pieces with global point ids and a layer of ghost cells, as
/// ParaView writes a `.pvtu`) meshed by the P processes of an MPI communicator and written as ONE
/// file that is byte for byte the one-process output of the same pieces, for every P (or as one
/// `.vtp` piece per process and a `.pvtp` index).
///
/// The one-process output is mesh_unstructured over merge_pieces(all pieces) (partitioned.hpp):
/// vertices in global key order (mesh points by global id, then edge crossings by their global
/// endpoint ids), triangles in piece order. With P processes:
///  1. Process r reads pieces [N·r/P, N·(r+1)/P) and merges them; its own cells come first, its
///     ghost cells after (UnstructuredMeshOptions::emit_cells). It labels and snaps its points
///     (UnstructuredMesher::label): a point of one of its own cells has all its cells present,
///     so its label is the one-process label.
///  2. Halo: every point goes to its home process (by global id: ranges from a regular sample of
///     all ids). A home checks that every copy of a point has the same coordinates and value, sums
///     the own cells around it, and answers with the label that the processes having it in an own
///     cell computed, and which of them counts it (the lowest). A process then checks that all
///     cells around each point of its own cells are present (else the pieces lack ghost cells,
///     and the error says so), and sets the labels of its ghost cells' outer points, so that a
///     ghost neighbour's flat face is seen as in one process.
///  3. Each process extracts the triangles of its own cells (UnstructuredMesher::extract).
///  4. Numbering: each used vertex goes to the home of its (lower) global point id, with its
///     position; homes keep one copy of each (all copies are equal bit for bit: the same
///     formula on the same values), exclusive scans of the homes' point and edge counts give every
///     vertex its output id, and the homes answer with the ids.
///  5. Sections written collectively (write_sections): header, the homes' points, the homes'
///     edge crossings, the processes' triangles, footer.
///
/// Refused (std::invalid_argument, the same on every process) when P > 1: polyhedra of a type
/// with no catalogue table, whose generated table comes from the first such cell each process
/// sees. Errors on any process stop every process with one message (agree).

#include <cstddef>
#include <functional>

#include <mpi.h>

#include <snapmc/core/unstructured_grid.hpp>
#include <snapmc/mesher/unstructured_mesher.hpp>
#include <snapmc/mpi/mesh_mpi.hpp>

namespace snapmc::mpi {

struct MpiUnstructuredStats {
  mesher::UnstructuredMeshStats mesh;  ///< the one-process counts; times the slowest process's
  int processes = 0;
  std::size_t pieces = 0;
  std::uint64_t ghost_cells = 0;  ///< ghost cells meshed as neighbours, over all processes
  double read_s = 0, exchange_s = 0, write_s = 0;  ///< the slowest process's
};

/// Steps 1-5 above over `pieces` pieces; `read_piece(i)` reads piece i (e.g. formats::read_pvtu_piece,
/// called only by the process that meshes it). `options` as for mesh_unstructured (its
/// emit_cells and vertex_sources are set here; its progress is called on rank 0 only). Collective;
/// the statistics are the same on every process.
MpiUnstructuredStats mesh_partitioned_mpi(MPI_Comm comm, std::size_t pieces,
                                          const std::function<GridPiece(std::size_t)>& read_piece,
                                          const mesher::UnstructuredMeshOptions& options, const MpiOutput& output);

}  // namespace snapmc::mpi
