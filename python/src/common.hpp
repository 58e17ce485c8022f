#pragma once
// Shared by the binding files of the `_snapmc` core: NumPy <-> plain-data conversions and the
// registration functions each file defines. The bindings only wire: every algorithm is the
// libraries'; what is here moves arrays across the boundary and names things for Python.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <array>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include <snapmc/core/surface_mesh.hpp>
#include <snapmc/mesher/improve.hpp>

namespace snapmc::python {

namespace py = pybind11;

void bind_grid(py::module_& m);
void bind_unstructured(py::module_& m);
void bind_tables(py::module_& m);
void bind_io(py::module_& m);
void bind_quality(py::module_& m);

/// A C-contiguous array of `shape`, owned by Python; allocate with the GIL held.
template <class T>
py::array_t<T> new_array(std::vector<py::ssize_t> shape) {
  return py::array_t<T>(std::move(shape));
}

/// The quality pass's figures into `stats`, named as `snapmc mesh --improve --stats-json` names them
/// (its angle figures, operation counts, what is left, the time).
inline void add_improve_stats(py::dict& stats, const mesher::ImproveStats& is) {
  stats["improve_min_angle_before_deg"] = is.min_angle_before_deg;
  stats["improve_min_angle_after_deg"] = is.min_angle_after_deg;
  stats["improve_max_angle_before_deg"] = is.max_angle_before_deg;
  stats["improve_max_angle_after_deg"] = is.max_angle_after_deg;
  stats["improve_below20_before"] = is.below20_before;
  stats["improve_below20_after"] = is.below20_after;
  stats["improve_below30_before"] = is.below30_before;
  stats["improve_below30_after"] = is.below30_after;
  stats["improve_flips"] = is.flips;
  stats["improve_relocations"] = is.relocations;
  stats["improve_collapses"] = is.collapses;
  stats["improve_fidelity_flips"] = is.fidelity_flips;
  stats["improve_surface_refusals"] = is.surface_refusals;
  stats["improve_remaining_below_target"] = is.remaining_below_target;
  stats["improve_s"] = is.improve_s;
}

/// Points (n, 3) as float64 and triangles (m, 3) as int32, copied (Python owns them).
inline py::array_t<double> points_array(const std::vector<Point3>& pts) {
  auto a = new_array<double>({static_cast<py::ssize_t>(pts.size()), 3});
  if (!pts.empty()) std::memcpy(a.mutable_data(), pts.data(), pts.size() * sizeof(Point3));
  return a;
}
py::array_t<std::int32_t> triangles_array(const std::vector<std::array<std::uint32_t, 3>>& tris);

/// A SurfaceMesh from (n, 3) points and (m, 3) triangle indices (any real / integer dtype;
/// copied). Indices must be in [0, n): ValueError naming the first bad one otherwise. `what`
/// names the arrays in messages.
SurfaceMesh surface_from_arrays(const py::array& points, const py::array& triangles, const std::string& what);

/// The (n, 3) float32 normals of a mesh, or None when it has none.
py::object normals_array(const SurfaceMesh& mesh);

}  // namespace snapmc::python
