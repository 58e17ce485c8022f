#pragma once
/// \file vertex_values.hpp
/// A scalar per iso-vertex of a grid mesh for colouring it: the contrast of the field in the cells
/// around the vertex (what scikit-image's marching_cubes returns as `values`).

#include <cstdint>
#include <span>
#include <vector>

#include <snapmc/core/volume.hpp>

namespace snapmc::mesher {

/// For each vertex key of a whole-grid mesh_grid run (GridMeshOptions::vertex_keys, no block
/// offset), the largest max(0, max f - iso) - min(0, min f - iso) over the corner values f of the
/// cells around it: the (up to 4) cells sharing a crossing's grid edge, the (up to 8) cells around
/// a grid vertex ('=' or snapped). For a cell the surface crosses this is max f - min f. Cells with
/// a non-finite corner and cells `cell_mask` leaves out (as GridMeshOptions::cell_mask) do not
/// count; 0 when none is left. Computed in double, returned as float. Throws
/// std::invalid_argument for a key outside the volume.
[[nodiscard]] std::vector<float> vertex_cell_ranges(const VolumeView& volume, std::span<const std::uint64_t> keys,
                                                    double isovalue, const std::uint8_t* cell_mask = nullptr,
                                                    int threads = 0);

}  // namespace snapmc::mesher
