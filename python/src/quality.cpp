// Mesh quality: quality::analyze (its JSON, the object `snapmc quality --json` prints per mesh) and
// quality::directed_distance both ways (the CLI's "reference" figures).

#include "common.hpp"

#include <algorithm>

#include <snapmc/quality/analyze.hpp>
#include <snapmc/quality/distance.hpp>

namespace snapmc::python {
namespace {

std::string analyze_json(const py::array& points, const py::array& faces, double length_unit) {
  const SurfaceMesh m = surface_from_arrays(points, faces, "quality");
  quality::AnalyzeOptions o;
  o.length_unit = length_unit;
  py::gil_scoped_release nogil;
  return quality::to_json(quality::analyze(m, o));
}

py::dict distance_stats(const quality::DistanceStats& d) {
  py::dict r;
  r["hausdorff"] = d.hausdorff;
  r["mean"] = d.mean;
  r["rms"] = d.rms;
  r["samples"] = d.total_samples;
  return r;
}

/// {"to_reference", "from_reference", "hausdorff"}: the figures of `snapmc quality --ref`.
py::dict reference_distances(const py::array& points, const py::array& faces, const py::array& ref_points,
                             const py::array& ref_faces, double length_unit, double samples_per_triangle) {
  const SurfaceMesh m = surface_from_arrays(points, faces, "quality");
  const SurfaceMesh ref = surface_from_arrays(ref_points, ref_faces, "quality: ref");
  quality::DistanceOptions o;
  o.length_unit = length_unit;
  o.samples_per_triangle = samples_per_triangle;
  quality::DistanceStats to, from;
  {
    py::gil_scoped_release nogil;
    to = quality::directed_distance(m, ref, o);
    from = quality::directed_distance(ref, m, o);
  }
  py::dict r;
  r["to_reference"] = distance_stats(to);
  r["from_reference"] = distance_stats(from);
  r["hausdorff"] = std::max(to.hausdorff, from.hausdorff);
  return r;
}

}  // namespace

void bind_quality(py::module_& m) {
  m.def("analyze_json", &analyze_json, py::arg("points"), py::arg("faces"), py::kw_only(), py::arg("length_unit") = 1.0,
        "quality::to_json(quality::analyze(mesh)): the per-mesh object of `snapmc quality --json`");
  m.def("reference_distances", &reference_distances, py::arg("points"), py::arg("faces"), py::arg("ref_points"),
        py::arg("ref_faces"), py::kw_only(), py::arg("length_unit") = 1.0, py::arg("samples_per_triangle") = 10.0,
        "quality::directed_distance both ways: the 'reference' object of `snapmc quality --ref --json`");
}

}  // namespace snapmc::python
