#pragma once
/// \file distance.hpp
/// Directed surface distance from one mesh to another, sampled the way METRO (Cignoni et al.)
/// does: dense samples on the `from` surface, the exact closest point on `to` for each.
///
/// Samples: every referenced vertex of `from`; points along every triangle edge (spacing equal to
/// the face sample spacing); and face samples, each triangle getting a number proportional to its
/// area (cumulative rounding, so the total is exactly `samples` and the result is deterministic).
/// Face samples are a low-discrepancy (R2) sequence folded into the triangle.
/// `hausdorff` is the maximum over all samples; `mean` and `rms` are over the face samples only,
/// which are uniform in area, so they estimate the area-weighted mean and RMS distance.
/// Closest points: CGAL AABB tree of the `to` triangles; queries run in parallel (TBB), with a
/// deterministic reduction, so the figures do not depend on the thread count.

#include <cstdint>

#include <snapmc/core/surface_mesh.hpp>

namespace snapmc::quality {

struct DistanceOptions {
  /// Number of face samples; 0 means `samples_per_triangle` × number of triangles of `from`.
  std::uint64_t samples = 0;
  double samples_per_triangle = 10.0;
  /// Lengths are divided by this (e.g. the grid spacing). Must be > 0.
  double length_unit = 1.0;
};

struct DistanceStats {
  double hausdorff = 0;      ///< max over all samples
  double mean = 0;           ///< mean over face samples
  double rms = 0;            ///< root mean square over face samples
  std::uint64_t face_samples = 0;
  std::uint64_t total_samples = 0;  ///< vertices + edge samples + face samples
  Point3 farthest_point{};   ///< sample of `from` where the maximum was reached (unscaled)
};

/// Directed distance from `from` to `to`. Throws std::invalid_argument when `to` has no
/// non-degenerate triangle, an index is out of range, or an option is bad.
[[nodiscard]] DistanceStats directed_distance(const SurfaceMesh& from, const SurfaceMesh& to,
                                              const DistanceOptions& options = {});

}  // namespace snapmc::quality
