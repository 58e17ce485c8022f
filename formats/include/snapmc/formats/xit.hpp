#pragma once
/// \file xit.hpp
/// Isosurface lookup tables as `.xit` XML (layout version 2 of the IJK tools of Raman & Wenger).
///
/// The layout is the IJK writer's, element for element, so tables go both ways between snapmc and
/// the IJK / ISO3D tools (see the comment at the top of formats/src/xit.cpp for the details):
///  - coordinates are the cell's doubled integers, unchanged (the IJK polytopes use the same even
///    integer convention; the IJK cube is 0/2). A cell with an odd coordinate is written doubled
///    with a `<snapmcCoordDivisor> 2` element the IJK tools skip, so it still round-trips exactly;
///  - BASE3 <-> Labels::Ternary, BINARY <-> Labels::Binary;
///  - `<isoPolyOrientation>` PositiveOrient <-> TowardPositive, NegativeOrient <-> TowardNegative
///    (NoOrient or absent reads as TowardNegative);
///  - `<polyShape>` Cube / Simplex / Pyramid / SimplexPrism <-> cube / tetrahedron / pyramid / wedge,
///    UndefinedShape <-> "", other names unchanged.
/// On reading, edges are sorted (the Cell invariant) with `<inE>` indices renumbered, and facets
/// given as vertex sets (as the IJK writer does) are reordered into counter-clockwise loops.

#include <filesystem>
#include <iosfwd>
#include <string>

#include <snapmc/formats/error.hpp>
#include <snapmc/core/iso_table.hpp>

namespace snapmc::formats {

/// Throws FormatError if the table is inconsistent (entry count not 3^n / 2^n, ids out of range)
/// or the stream fails.
void write_xit(std::ostream& out, const tablegen::IsoTable& table);
/// Writes to a temporary file and renames it.
void write_xit(const std::filesystem::path& path, const tablegen::IsoTable& table);

/// `source` names the input in error messages. Reads versions 1 and 2; throws FormatError naming
/// the source, line and element (and the entry number for `<s>`) on any malformed input.
[[nodiscard]] tablegen::IsoTable read_xit(std::istream& in, const std::string& source = "<stream>");
[[nodiscard]] tablegen::IsoTable read_xit(const std::filesystem::path& path);

}  // namespace snapmc::formats
