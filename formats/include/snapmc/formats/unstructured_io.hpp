#pragma once
/// \file unstructured_io.hpp
/// Reading unstructured meshes with point fields: VTK XML UnstructuredGrid (.vtu), VTK legacy
/// UNSTRUCTURED_GRID (.vtk, ASCII and BINARY, file versions up to 4.2 and 5.1), Gmsh .msh 2.2 and
/// 4.1 (ASCII and binary). Cells come out in snapmc's reference vertex orders (see
/// mesher/unstructured_grid.hpp). Bad input throws formats::FormatError naming file and field.

#include <filesystem>
#include <string>

#include <snapmc/formats/error.hpp>
#include <snapmc/core/unstructured_grid.hpp>

namespace snapmc::formats {

[[nodiscard]] UnstructuredGrid read_vtu(const std::filesystem::path& path);
[[nodiscard]] UnstructuredGrid read_vtk_unstructured(const std::filesystem::path& path);
[[nodiscard]] UnstructuredGrid read_gmsh(const std::filesystem::path& path);

/// By extension: .vtu, .vtk, .msh.
[[nodiscard]] UnstructuredGrid read_unstructured(const std::filesystem::path& path);

}  // namespace snapmc::formats
