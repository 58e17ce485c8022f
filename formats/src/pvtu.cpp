// Partitioned unstructured meshes (.pvtu): the index, and each piece through the .vtu reader.

#include <climits>
#include <fmt/format.h>
#include <stdexcept>
#include <system_error>

#include <snapmc/formats/unstructured_io.hpp>

#include "detail/vtk_xml.hpp"
#include "detail/vtu_piece.hpp"

namespace snapmc::formats {

namespace fs = std::filesystem;
using detail::XmlNode;

PvtuIndex read_pvtu_index(const fs::path& path) {
  const detail::VtkXmlFile f = detail::load_vtk_xml(path, "PUnstructuredGrid");
  const XmlNode* ug = detail::child(f.root, "PUnstructuredGrid");
  if (!ug) throw FormatError(fmt::format("{}: no <PUnstructuredGrid> element", f.file));
  PvtuIndex index;
  index.file = path;
  if (detail::attribute(*ug, "GhostLevel")) {
    const std::int64_t g = detail::int_attribute(f, *ug, "GhostLevel", "PUnstructuredGrid");
    if (g < 0 || g > INT_MAX)
      throw FormatError(fmt::format("{}: PUnstructuredGrid: GhostLevel={} is not a ghost layer count", f.file, g));
    index.ghost_level = static_cast<int>(g);
  }
  if (const XmlNode* pd = detail::child(*ug, "PPointData"))
    index.point_ids = detail::attribute(*pd, "GlobalIds").value_or("");
  if (const XmlNode* cd = detail::child(*ug, "PCellData"))
    index.cell_ids = detail::attribute(*cd, "GlobalIds").value_or("");
  const auto pieces = detail::children(*ug, "Piece");
  if (pieces.empty()) throw FormatError(fmt::format("{}: PUnstructuredGrid has no <Piece>", f.file));
  const fs::path folder = path.parent_path();
  for (std::size_t i = 0; i < pieces.size(); ++i) {
    const auto src = detail::attribute(*pieces[i], "Source");
    if (!src || src->empty())
      throw FormatError(fmt::format("{}: Piece {} has no Source attribute (the file of the piece)", f.file, i));
    const fs::path s(*src);
    index.pieces.push_back(s.is_absolute() ? s : folder / s);
  }
  return index;
}

GridPiece read_pvtu_piece(const PvtuIndex& index, std::size_t i) {
  if (i >= index.pieces.size())
    throw std::out_of_range(fmt::format("{}: piece {} asked for, the index has {}", index.file.string(), i,
                                        index.pieces.size()));
  const fs::path& file = index.pieces[i];
  std::error_code ec;
  if (!fs::exists(file, ec))
    throw FormatError(fmt::format("{}: Piece {}: its file {} is missing{}", index.file.string(), i, file.string(),
                                  ec ? " (" + ec.message() + ")" : ""));
  return detail::read_vtu_piece(file, detail::PieceIdNames{index.point_ids, index.cell_ids, index.file.string()});
}

}  // namespace snapmc::formats
