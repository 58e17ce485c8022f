#include "unstructured_input.hpp"

#include "input_kind.hpp"

#include <vector>

#include <snapmc/formats/unstructured_io.hpp>
#include <snapmc/mesher/partitioned.hpp>

namespace snapmc::cli {

UnstructuredGrid read_unstructured_input(const std::filesystem::path& path, PiecesSummary* summary) {
  if (lower_extension(path) != ".pvtu") return formats::read_unstructured(path);
  const formats::PvtuIndex index = formats::read_pvtu_index(path);
  std::vector<GridPiece> pieces;
  std::uint64_t ghosts = 0;
  for (std::size_t i = 0; i < index.pieces.size(); ++i) {
    pieces.push_back(formats::read_pvtu_piece(index, i));
    for (std::size_t c = 0; c < pieces.back().grid.num_cells(); ++c) ghosts += pieces.back().is_ghost(c);
  }
  if (summary) *summary = {index.pieces.size(), index.ghost_level, ghosts, index.point_ids, index.cell_ids};
  return mesher::merge_pieces(pieces, true).grid;
}

}  // namespace snapmc::cli
