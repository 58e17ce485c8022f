#pragma once
/// \file histogram_svg.hpp
/// SVG plot of per-triangle min- and max-angle histograms of one or more meshes, e.g. Marching
/// Cubes beside SnapMC γ=0.3. Two panels (smallest angle, largest angle); each mesh is one colour;
/// the y axis is the percentage of the mesh's triangles, so meshes of different sizes compare.

#include <filesystem>
#include <utility>
#include <string>
#include <vector>

#include <snapmc/quality/analyze.hpp>

namespace snapmc::quality {

struct NamedHistograms {
  std::string name;              ///< legend text, e.g. "SnapMC γ=0.3"
  AngleHistogram min_angle;
  AngleHistogram max_angle;
};

/// Histograms of an analysed mesh under a name.
[[nodiscard]] inline NamedHistograms named_histograms(std::string name, const MeshQuality& q) {
  return {std::move(name), q.min_angle_histogram, q.max_angle_histogram};
}

/// The SVG document as a string.
[[nodiscard]] std::string angle_histogram_svg(const std::vector<NamedHistograms>& meshes);

/// Writes angle_histogram_svg(meshes) to `path` (via a temporary file, then renamed). Throws
/// std::runtime_error naming the file when it cannot be written.
void write_angle_histogram_svg(const std::filesystem::path& path, const std::vector<NamedHistograms>& meshes);

}  // namespace snapmc::quality
