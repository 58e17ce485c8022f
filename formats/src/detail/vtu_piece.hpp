#pragma once
// Internal: the .vtu reader (vtk_xml.cpp) reading one piece of a partitioned mesh, for the .pvtu
// reader (pvtu.cpp). The cell conversion and every array rule stay in the one VtuReader; this
// mode only takes the global ids and ghost flags out of the piece's point and cell data.

#include <filesystem>
#include <string>

#include <snapmc/core/unstructured_grid.hpp>

namespace snapmc::formats::detail {

/// What the index says about a piece's id arrays.
struct PieceIdNames {
  std::string point_ids;  ///< the index's PPointData GlobalIds attribute, or empty
  std::string cell_ids;   ///< the index's PCellData GlobalIds attribute, or empty
  std::string index;      ///< the index file, for messages
};

/// Fallback names of the global point and cell id arrays when no GlobalIds attribute names them
/// (ParaView, vtkGenerateGlobalIds, Exodus and older VTK writers).
inline constexpr const char* kPointIdNames[] = {"GlobalPointIds", "GlobalNodeId", "GlobalNodeIds", "vtkGlobalIds"};
inline constexpr const char* kCellIdNames[] = {"GlobalCellIds", "GlobalElementId", "GlobalElementIds"};

/// Reads `path` as read_vtu does (every <Piece> of it appended), and takes out its global point
/// ids, global cell ids and cell vtkGhostType (see read_pvtu_piece for the rules).
[[nodiscard]] GridPiece read_vtu_piece(const std::filesystem::path& path, const PieceIdNames& names);

}  // namespace snapmc::formats::detail
