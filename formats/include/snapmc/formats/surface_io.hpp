#pragma once
/// \file surface_io.hpp
/// Writing and reading triangle surface meshes: PLY (binary little-endian or ASCII), OFF, OBJ,
/// STL (binary; ASCII read too), VTK XML PolyData (.vtp). Writers write to a temporary file beside
/// the target and rename it, so a failure never leaves a partial file.

#include <filesystem>

#include <snapmc/formats/error.hpp>
#include <snapmc/core/surface_mesh.hpp>

namespace snapmc::formats {

enum class SurfaceFormat : std::uint8_t { Ply, Off, Obj, Stl, Vtp };

struct WriteOptions {
  bool ascii = false;  ///< PLY and STL: ASCII instead of binary; VTP: ascii data arrays
};

/// Format from the extension (.ply .off .obj .stl .vtp, case-insensitive); FormatError otherwise.
[[nodiscard]] SurfaceFormat surface_format_from_path(const std::filesystem::path& path);

/// Writes `mesh` (with its normals if it has them and the format can hold them).
void write_surface(const std::filesystem::path& path, const SurfaceMesh& mesh, const WriteOptions& options = {});

/// Reads a surface mesh written by any tool in one of the formats above (polygons with more than
/// three corners are fan-triangulated; STL vertices are merged by exact coordinates).
[[nodiscard]] SurfaceMesh read_surface(const std::filesystem::path& path);

}  // namespace snapmc::formats
