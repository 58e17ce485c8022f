#pragma once
/// \file unstructured_io.hpp
/// Reading unstructured meshes with point fields: VTK XML UnstructuredGrid (.vtu), VTK legacy
/// UNSTRUCTURED_GRID (.vtk, ASCII and BINARY, file versions up to 4.2 and 5.1), Gmsh .msh 2.2 and
/// 4.1 (ASCII and binary); and the pieces of a partitioned VTK XML PUnstructuredGrid (.pvtu) one
/// by one, with their global ids and ghost flags. Cells come out in snapmc's reference vertex
/// orders (see core/unstructured_grid.hpp). Bad input throws formats::FormatError naming file and
/// field.

#include <filesystem>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <snapmc/formats/error.hpp>
#include <snapmc/core/unstructured_grid.hpp>

namespace snapmc::formats {

[[nodiscard]] UnstructuredGrid read_vtu(const std::filesystem::path& path);
[[nodiscard]] UnstructuredGrid read_vtk_unstructured(const std::filesystem::path& path);
[[nodiscard]] UnstructuredGrid read_gmsh(const std::filesystem::path& path);

/// The index of a partitioned mesh (VTK XML PUnstructuredGrid, `.pvtu`), as ParaView's parallel
/// writer leaves it: its pieces and the arrays that tie them together.
struct PvtuIndex {
  std::filesystem::path file;                 ///< the index itself
  std::vector<std::filesystem::path> pieces;  ///< each <Piece Source>: relative ones joined to the
                                              ///< index's folder (not normalised), absolute ones kept
  int ghost_level = 0;                        ///< the GhostLevel attribute (0 when absent)
  std::string point_ids;  ///< the PPointData GlobalIds attribute (the global point id array), or empty
  std::string cell_ids;   ///< the PCellData GlobalIds attribute, or empty
};

/// Reads the index only (no piece is opened). FormatError naming the file: not a PUnstructuredGrid,
/// no <Piece>, a Piece without Source (or an empty one), a negative GhostLevel.
[[nodiscard]] PvtuIndex read_pvtu_index(const std::filesystem::path& path);

/// Piece `i` of `index`: its `.vtu` file read as read_vtu reads it (a file of several <Piece>s
/// gives them all appended, their ids and flags appended likewise), the ids and flags taken out:
///  - global point ids (required): the PointData array the piece's own GlobalIds attribute
///    names; else, when it has none, the array the index's GlobalIds names; else the array of
///    the first of the names GlobalPointIds, GlobalNodeId, GlobalNodeIds, vtkGlobalIds that is
///    there. An attribute naming an array that is not there is an error, not a reason to look
///    further. Only the array chosen is taken out; another of those names stays a point field.
///  - global cell ids (optional): the same from CellData and PCellData, fallback names
///    GlobalCellIds, GlobalElementId, GlobalElementIds; empty when there are none.
///  - ghost flags (optional): the CellData array vtkGhostType; empty when there is none.
/// Ids of any integer type (Int8..UInt64) are read exactly, never through double. The point id
/// array and PointData vtkGhostType are not point fields; the cell id array and CellData
/// vtkGhostType are not in `other_arrays`. A `<Piece>` of no points (cells) needs no point (cell)
/// ids. FormatError naming the index and the piece when the piece's file is missing; naming the
/// piece's file and the array for: no global point ids, ids that are not integers of one
/// component, or not one per point (cell), a negative id (its entry), a vtkGhostType that is not
/// one UInt8 per cell, cell ids in some of a file's <Piece>s but not others. std::out_of_range
/// when `i` is not below index.pieces.size().
[[nodiscard]] GridPiece read_pvtu_piece(const PvtuIndex& index, std::size_t i);

/// By extension: .vtu, .vtk, .msh.
[[nodiscard]] UnstructuredGrid read_unstructured(const std::filesystem::path& path);

/// Cells as a VTK XML file holds them: VTK type ids and vertex orders; `offsets` the end of each
/// cell in `connectivity` (or num_cells + 1 prefix sums from 0); polyhedra (42) by their face
/// stream `faces` with end offsets `faceoffsets` (-1 for other cells; both empty without
/// polyhedra).
struct VtkCells {
  std::vector<std::int64_t> types, offsets, connectivity, faces, faceoffsets;
};

/// An UnstructuredGrid from points, cells and point fields held in memory (e.g. a meshio mesh):
/// checked and converted to snapmc's reference orders exactly as read_vtu converts a file's
/// (hexahedra to bit order, quadratic cells to their corners, ...). FormatError naming `source`,
/// the cell and what was expected; a field must have points × components values.
[[nodiscard]] UnstructuredGrid unstructured_from_vtk(std::vector<std::array<double, 3>> points, VtkCells cells,
                                                    std::vector<PointField> fields = {},
                                                    const std::string& source = "arrays");

}  // namespace snapmc::formats
