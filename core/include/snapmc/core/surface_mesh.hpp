#pragma once
/// \file surface_mesh.hpp
/// An indexed triangle mesh: plain data. Triangles are counter-clockwise for their normal.

#include <array>
#include <cstdint>
#include <vector>

namespace snapmc {

using Point3 = std::array<double, 3>;

struct SurfaceMesh {
  std::vector<Point3> points;
  std::vector<std::array<std::uint32_t, 3>> triangles;
  std::vector<std::array<float, 3>> normals;  ///< per point, optional (empty or points.size())

  [[nodiscard]] std::size_t num_points() const { return points.size(); }
  [[nodiscard]] std::size_t num_triangles() const { return triangles.size(); }
};

}  // namespace snapmc
