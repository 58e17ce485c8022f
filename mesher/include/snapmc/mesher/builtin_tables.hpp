#pragma once
/// \file builtin_tables.hpp
/// Lookup tables compiled into the mesher. They are generated at build time by the table
/// generator itself (tablegen/tools/emit_builtin_tables.cpp, which also verifies them), so meshing
/// never runs a convex hull. Cells: cube (bit order), tetrahedron, pyramid, bipyramid, wedge,
/// octahedron, pentagonal-prism; ternary ('-','=','+') and binary tables; triangles face '-'.

#include <string_view>
#include <vector>

#include <snapmc/core/iso_table.hpp>

namespace snapmc::mesher {

/// The compiled-in table of a catalogue cell by name (as cells::cell_kind_name spells it), or
/// nullptr when there is none. Built on first use, thread-safe, alive for the whole program.
[[nodiscard]] const tablegen::IsoTable* builtin_table(std::string_view cell_name, tablegen::Labels labels);

/// The cube table in bit order (the grid mesher's default).
[[nodiscard]] const tablegen::IsoTable& cube_table(tablegen::Labels labels = tablegen::Labels::Ternary);

/// Names of the cells that have compiled-in tables.
[[nodiscard]] std::vector<std::string_view> builtin_table_cells();

}  // namespace snapmc::mesher
