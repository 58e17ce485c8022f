#pragma once
/// \file analyze.hpp
/// Mesh quality and topology figures of an indexed triangle mesh (SnapMC paper §6–7, Table 1).
///
/// Every figure is computed on vertex *indices*: two distinct points at the same position are two
/// vertices (they make a zero-length edge, and a triangle using both is degenerate).
///
/// Definitions used throughout:
///  - *degenerate triangle*: it repeats a vertex index, or its three corners are collinear
///    (decided exactly with CGAL's exact predicates, so coincident distinct points count too).
///  - angle, edge-length, area and radius-ratio figures are taken over every triangle that has
///    three distinct indices (collinear ones included, so a Marching Cubes mesh with zero-area
///    triangles reports min angle 0), unless `AnalyzeOptions::skip_degenerate`.
///  - *non-finite point*: a point with a NaN or infinite coordinate. A triangle with three
///    distinct indices that uses one is a *non-finite triangle*: it has no shape, so it is left out
///    of the shape figures (and is not counted as collinear); the topology figures, which only
///    look at indices, still count it.
///  - *radius ratio* = 2 · inradius / circumradius = 16·A² / ((a+b+c)·a·b·c), normalised so an
///    equilateral triangle has 1 and a collinear one has 0.
///  - edges are the undirected index pairs {a,b}, a≠b, used by at least one triangle;
///    *boundary*: used by 1 triangle; *non-manifold*: by more than 2; *inconsistently oriented*:
///    by exactly 2 triangles that both traverse it in the same direction.
///  - *non-manifold vertex*: the triangles around the vertex, joined through its edges that have
///    exactly two triangles, form more than one fan (so both ends of a non-manifold edge count,
///    as does the apex of a bow tie).
///  - *duplicate triangles*: triangles with the same vertex set. `duplicate_groups` vertex sets
///    are used more than once, by `duplicate_triangles` triangles in all; `opposite_duplicate_pairs`
///    counts disjoint pairs of opposite orientation (SnapMC's collapsed '=' facets, paper Fig. 5),
///    `same_orientation_duplicates` the extra copies with an orientation already present.
///  - *components*: classes of triangles connected through shared vertices.
///  - *Euler characteristic*: V − E + F with V the referenced points, E the edges above and F all
///    triangles.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <snapmc/core/surface_mesh.hpp>

namespace snapmc::quality {

struct AnalyzeOptions {
  /// Lengths are divided by this (areas by its square), e.g. the grid spacing to report in
  /// "grid units" as the paper's Table 1 does. Must be > 0.
  double length_unit = 1.0;
  /// Width of the angle histogram bins in degrees (180 must be a multiple of it; 1 by default).
  double histogram_bin_degrees = 1.0;
  /// Leave degenerate triangles out of the angle / length / area / radius-ratio figures.
  bool skip_degenerate = false;
};

/// A histogram over [0°, 180°]: counts[i] holds values in [i·bin, (i+1)·bin) (180° in the last).
struct AngleHistogram {
  double bin_degrees = 1.0;
  std::vector<std::uint64_t> counts;
  [[nodiscard]] std::uint64_t total() const {
    std::uint64_t s = 0;
    for (auto c : counts) s += c;
    return s;
  }
};

struct MeshQuality {
  // counts
  std::uint64_t points = 0;
  std::uint64_t triangles = 0;
  std::uint64_t unreferenced_points = 0;
  std::uint64_t edges = 0;
  std::uint64_t nonfinite_points = 0;     ///< a NaN or infinite coordinate
  std::uint64_t nonfinite_triangles = 0;  ///< three distinct indices, a non-finite point among them
  // shape figures (over measured triangles, see file comment); 0 when no triangle is measured
  std::uint64_t measured_triangles = 0;
  double min_angle_deg = 0;
  double max_angle_deg = 0;
  double min_edge_length = 0;
  double max_edge_length = 0;
  double min_area = 0;
  double total_area = 0;
  double min_radius_ratio = 0;
  double mean_radius_ratio = 0;
  AngleHistogram min_angle_histogram;  ///< per triangle, its smallest angle
  AngleHistogram max_angle_histogram;  ///< per triangle, its largest angle
  // degeneracies
  std::uint64_t degenerate_triangles = 0;       ///< repeated index + collinear
  std::uint64_t repeated_index_triangles = 0;
  std::uint64_t collinear_triangles = 0;        ///< three distinct indices, exactly collinear
  std::uint64_t duplicate_groups = 0;
  std::uint64_t duplicate_triangles = 0;
  std::uint64_t opposite_duplicate_pairs = 0;
  std::uint64_t same_orientation_duplicates = 0;
  // topology
  std::uint64_t boundary_edges = 0;
  std::uint64_t non_manifold_edges = 0;
  std::uint64_t inconsistent_edges = 0;
  std::uint64_t non_manifold_vertices = 0;
  std::uint64_t components = 0;
  std::int64_t euler_characteristic = 0;

  /// No boundary, non-manifold or inconsistently oriented edge and no non-manifold vertex.
  [[nodiscard]] bool is_closed_oriented_manifold() const {
    return boundary_edges == 0 && non_manifold_edges == 0 && inconsistent_edges == 0 &&
           non_manifold_vertices == 0 && repeated_index_triangles == 0;
  }
};

/// Computes all figures (parallel with TBB). Throws std::invalid_argument for an index out of
/// range or a bad option.
[[nodiscard]] MeshQuality analyze(const SurfaceMesh& mesh, const AnalyzeOptions& options = {});

/// JSON object, keys exactly the MeshQuality member names (snake_case), in declaration order; the
/// two histograms are objects {"bin_degrees": b, "counts": [...]}. Non-finite numbers are null.
/// Stable: keys are only ever added.
[[nodiscard]] std::string to_json(const MeshQuality& q);

/// Human-readable multi-line report; `name` heads it (may be empty).
[[nodiscard]] std::string to_text(const MeshQuality& q, const std::string& name = {});

}  // namespace snapmc::quality
