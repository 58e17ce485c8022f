#pragma once
// The quality pass's figures, as the CLI prints them (--stats) and writes them (--stats-json).
#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include <snapmc/mesher/improve.hpp>

#include "json.hpp"

namespace snapmc::cli {

inline constexpr const char* surface_distance_help =
    "With the quality pass: how far from the isosurface the surface between vertices may get, in local sizes "
    "(the mean tet-edge length at the mesh points, interpolated; a grid's largest spacing): no change writes a "
    "triangle whose centroid or edge middle is farther than this and than every such point of what it replaces, "
    "and flips bring triangles half that far or more nearer (default: 0.4 on tetrahedra, none on a grid, where the "
    "distance is only the Newton projection's upper bound; 0 = no bound, no such flips)";

inline void check_surface_distance(const std::optional<double>& d) {
  if (d && (!(*d >= 0) || !std::isfinite(*d)))
    throw std::invalid_argument(fmt::format("--surface-distance must be a finite number of cell sizes >= 0, got {}", *d));
}

/// (key, JSON value) pairs in a fixed order; keys are only ever added.
inline std::vector<std::pair<std::string, std::string>> improve_figures(const mesher::ImproveStats& s) {
  return {{"improve_min_angle_before_deg", json_number(s.min_angle_before_deg)},
          {"improve_min_angle_after_deg", json_number(s.min_angle_after_deg)},
          {"improve_max_angle_before_deg", json_number(s.max_angle_before_deg)},
          {"improve_max_angle_after_deg", json_number(s.max_angle_after_deg)},
          {"improve_below20_before", fmt::format("{}", s.below20_before)},
          {"improve_below20_after", fmt::format("{}", s.below20_after)},
          {"improve_below30_before", fmt::format("{}", s.below30_before)},
          {"improve_below30_after", fmt::format("{}", s.below30_after)},
          {"improve_flips", fmt::format("{}", s.flips)},
          {"improve_relocations", fmt::format("{}", s.relocations)},
          {"improve_collapses", fmt::format("{}", s.collapses)},
          {"improve_fidelity_flips", fmt::format("{}", s.fidelity_flips)},
          {"improve_active_vertices", fmt::format("{}", s.active_vertices)},
          {"improve_fixed_vertices", fmt::format("{}", s.fixed_vertices)},
          {"improve_sweeps", fmt::format("{}", s.sweeps)},
          {"improve_remaining_below_target", fmt::format("{}", s.remaining_below_target)},
          {"improve_reference_refusals", fmt::format("{}", s.reference_refusals)},
          {"improve_surface_refusals", fmt::format("{}", s.surface_refusals)},
          {"improve_s", json_number(s.improve_s)},
          {"improve_figures_s", json_number(s.figures_s)},
          {"improve_region_s", json_number(s.region_s)},
          {"improve_work_s", json_number(s.work_s)},
          {"improve_write_s", json_number(s.write_s)}};
}

/// One warning line when triangles remain below the target: the pass never gives up silently.
/// `guard`: what the fidelity guard keeps, named in the warning when it refused some fixes.
inline void warn_remaining(const mesher::ImproveStats& s, double target_deg, std::string_view guard) {
  if (s.remaining_below_target > 0)
    fmt::print(stderr, "snapmc: warning: improve: {} triangle{} still below {} deg (min angle {:.2f} deg){}\n",
               s.remaining_below_target, s.remaining_below_target == 1 ? "" : "s", target_deg, s.min_angle_after_deg,
               s.reference_refusals > 0 ? fmt::format("; some fixes would have moved the surface farther {}", guard)
                                        : std::string());
}

}  // namespace snapmc::cli
