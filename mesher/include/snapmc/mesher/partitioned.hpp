#pragma once
/// \file partitioned.hpp
/// Pieces of a partitioned unstructured mesh (GridPiece: a `.pvtu`'s pieces as ParaView writes
/// them, with global point ids and ghost cells) merged into the one grid that the unstructured
/// mesher meshes as the whole mesh's part.
///
/// The merged grid's order is what makes a partitioned run independent of how the pieces are
/// spread over processes:
///  - points in increasing global id, one per id: every comparison of point ids the mesher makes
///    (an edge's lower endpoint, snap ties, the fan of a flat polygon, the duplicate rule, the
///    vertex order) is a comparison of global ids, the same in every process;
///  - the pieces' own cells, piece after piece, each piece's in file order, then the ghost cells
///    (copies of cells other pieces own) that no merged piece owns, once each, in key order. The
///    mesher emits only the own cells (UnstructuredMeshOptions::emit_cells), so the triangles
///    come out in piece order: a process meshing pieces [a, b) writes exactly its part of the
///    one-process output.
/// A ghost cell is known by its global cell id when every piece has them, else by its type and
/// its corners' global ids in order.

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include <snapmc/core/unstructured_grid.hpp>

namespace snapmc::mesher {

struct MergedPieces {
  UnstructuredGrid grid;
  std::vector<std::int64_t> point_ids;  ///< global id of each point of `grid`, increasing
  std::size_t own_cells = 0;            ///< cells [0, own_cells) are the pieces' own, the rest ghosts
};

/// Merges `pieces` (in the order given) as the file comment says. `whole`: these are all the
/// pieces of the mesh, so every ghost cell must be some piece's own cell. std::invalid_argument
/// naming the pieces (GridPiece::source) when: a piece's id or ghost arrays have the wrong size;
/// pieces disagree on their point fields (names, components); one global point id has different
/// coordinates or field values in two copies (bit for bit; copies may be in one piece, as
/// ParaView's ghost points are); two pieces own
/// the same cell; with `whole`, a ghost cell is no piece's own cell.
[[nodiscard]] MergedPieces merge_pieces(std::span<const GridPiece> pieces, bool whole);

}  // namespace snapmc::mesher
