#pragma once
/// \file xit.hpp
/// Isosurface lookup tables as `.xit` XML (layout version 2 of the IJK tools of Raman & Wenger).

#include <filesystem>
#include <iosfwd>

#include <snapmc/formats/error.hpp>
#include <snapmc/tablegen/iso_table.hpp>

namespace snapmc::formats {

void write_xit(std::ostream& out, const tablegen::IsoTable& table);
/// Writes to a temporary file and renames it.
void write_xit(const std::filesystem::path& path, const tablegen::IsoTable& table);

/// `source` names the input in error messages.
[[nodiscard]] tablegen::IsoTable read_xit(std::istream& in, const std::string& source = "<stream>");
[[nodiscard]] tablegen::IsoTable read_xit(const std::filesystem::path& path);

}  // namespace snapmc::formats
