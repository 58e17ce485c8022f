#pragma once
// Internal: VTK XML PolyData (.vtp) surface meshes; called by write_surface / read_surface.

#include <filesystem>

#include <snapmc/core/surface_mesh.hpp>

namespace snapmc::formats::detail {

/// Points as Float64, triangles as Polys (Int64 connectivity/offsets), normals (if any) as
/// PointData "Normals" (Float32). Inline base64 with UInt64 headers, or ascii if `ascii`.
/// Written through AtomicFile: the target appears only when complete.
void write_vtp(const std::filesystem::path& path, const SurfaceMesh& mesh, bool ascii);

/// Reads Polys (polygons fan-triangulated) and Strips (split into triangles); Verts and Lines
/// are ignored. Point normals come from the Normals attribute or a 3-component array "Normals".
SurfaceMesh read_vtp(const std::filesystem::path& path);

}  // namespace snapmc::formats::detail
