#pragma once
// A naive reference grid mesher: the test oracle of mesh_grid, written from the documentation of
// grid_mesher.hpp (not from the optimised code). One cube at a time, iso-vertices merged by their
// global key in a std::map, the SnapMC rule from snap_rule.hpp (the only code it shares).
//
// Scope: a whole volume (no Block), positive spacing, value types whose values are exact as double
// (every type but large 64-bit integers: labels compare the value as double with the isovalue).
// Normals, threads and progress are ignored.

#include <cstdint>
#include <vector>

#include <snapmc/core/surface_mesh.hpp>
#include <snapmc/core/volume.hpp>
#include <snapmc/mesher/grid_mesher.hpp>

namespace reftest {

struct ReferenceMesh {
  snapmc::SurfaceMesh mesh;          ///< vertex ids in first-use order (not the mesher's order)
  std::vector<std::uint64_t> keys;   ///< mesher::grid_vertex_key of every vertex
  snapmc::mesher::GridMeshStats stats;  ///< triangles, vertices, snapped, skipped, duplicate pairs, boundary
};

[[nodiscard]] ReferenceMesh reference_mesh_grid(const snapmc::Volume& volume,
                                                const snapmc::mesher::GridMeshOptions& options);

}  // namespace reftest
