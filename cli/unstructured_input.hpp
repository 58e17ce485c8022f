#pragma once
// Unstructured inputs read whole, for the commands that need the whole mesh on one process.
#include <filesystem>
#include <string>

#include <snapmc/core/unstructured_grid.hpp>

namespace snapmc::cli {

/// What a partitioned input (.pvtu) was made of.
struct PiecesSummary {
  std::size_t pieces = 0;
  int ghost_level = 0;
  std::uint64_t ghost_cells = 0;  ///< ghost copies over all pieces (dropped by the merge)
  std::string point_ids, cell_ids;  ///< the id arrays' names from the index (may be empty)
};

/// The mesh of `path`: a .pvtu's pieces merged by global point id (mesher::merge_pieces, every
/// ghost cell some piece's own), else the file (formats::read_unstructured).
UnstructuredGrid read_unstructured_input(const std::filesystem::path& path, PiecesSummary* summary = nullptr);

}  // namespace snapmc::cli
