#pragma once
/// \file pvtp.hpp
/// The index of a surface written in pieces (VTK XML parallel PolyData, `.pvtp`), as ParaView
/// writes and reads it: the pieces are `.vtp` files written by write_surface, named relative to
/// the index. ParaView opens the index and loads every piece.

#include <filesystem>
#include <string>
#include <vector>

#include <snapmc/formats/error.hpp>

namespace snapmc::formats {

/// The name of piece `rank` of the index `index`, relative to the index's directory:
/// `NAME/NAME_<rank>.vtp` (NAME the index's stem), ParaView's own layout.
[[nodiscard]] std::string pvtp_piece_name(const std::filesystem::path& index, int rank);
/// Where piece `rank` goes: pvtp_piece_name beside `index`.
[[nodiscard]] std::filesystem::path pvtp_piece_path(const std::filesystem::path& index, int rank);

/// Writes the index `index` (atomically: temporary + rename) listing `pieces` (paths relative to
/// the index's directory, in order) whose points carry normals when `normals`.
void write_pvtp_index(const std::filesystem::path& index, const std::vector<std::string>& pieces, bool normals);

}  // namespace snapmc::formats
