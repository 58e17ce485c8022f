// Regular-grid mesher: extended Marching Cubes, classic Marching Cubes and SnapMC, with the pass
// structure of flying edges (classify rows, count per row, prefix sums, write into preallocated
// arrays), each pass parallel over z-slabs. This file validates, dispatches on the value type and
// runs the passes of grid/passes.hpp in order. See grid_mesher.hpp for the semantics.

#include <snapmc/mesher/grid_mesher.hpp>

#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>
#include <type_traits>

#include <snapmc/core/threads.hpp>

#include "grid/passes.hpp"

namespace snapmc::mesher {
namespace {

using grid::i64;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

/// Runs fn() and stores its wall time in `seconds` (each pass has its own field).
template <class Fn>
auto timed(double& seconds, Fn&& fn) {
  const auto t0 = Clock::now();
  if constexpr (std::is_void_v<decltype(fn())>) {
    fn();
    seconds = seconds_since(t0);
  } else {
    auto r = fn();
    seconds = seconds_since(t0);
    return r;
  }
}

void validate(const VolumeView& volume, const GridMeshOptions& options, const detail::CubeFlatTable& ft) {
  if (options.snap > 0 && !ft.ternary)
    throw std::invalid_argument("mesh_grid: snapping (snap > 0) needs a ternary (extended) table");
  const auto nvalues = std::visit([](const auto& v) { return v.size(); }, volume.values);
  if (volume.num_points() < 0 || static_cast<i64>(nvalues) != volume.num_points())
    throw std::invalid_argument("mesh_grid: the volume has " + std::to_string(nvalues) + " values for dims " +
                                std::to_string(volume.dims[0]) + "x" + std::to_string(volume.dims[1]) + "x" +
                                std::to_string(volume.dims[2]));
  for (int a = 0; a < 3; ++a)
    if (!(volume.spacing[a] > 0) || !std::isfinite(volume.spacing[a]))
      throw std::invalid_argument("mesh_grid: spacing must be positive and finite");
  const Block& b = options.block;
  const bool whole = b.offset == std::array<std::int64_t, 3>{0, 0, 0} &&
                     (b.global_dims == std::array<std::int64_t, 3>{0, 0, 0} || b.global_dims == volume.dims);
  if (options.keep_components && !whole)
    throw std::invalid_argument("mesh_grid: keep_components needs the whole grid (a component may cross blocks)");
  if (options.keep_components && options.cell_mask)
    throw std::invalid_argument("mesh_grid: keep_components cannot be combined with a cell mask");
}

/// The grid's geometry and owned cells; `empty` when the block owns no cell.
grid::Grid make_grid(const VolumeView& volume, const Block& block, bool& empty) {
  grid::Grid g;
  g.nx = volume.dims[0];
  g.ny = volume.dims[1];
  g.nz = volume.dims[2];
  g.sxy = g.nx * g.ny;
  g.org = volume.origin;
  g.sp = volume.spacing;
  g.off = block.offset;
  g.gd = block.global_dims;
  if (g.gd == std::array<i64, 3>{0, 0, 0}) {  // the volume is the whole grid
    if (g.off != std::array<i64, 3>{0, 0, 0})
      throw std::invalid_argument("mesh_grid: a block offset needs block.global_dims");
    g.gd = volume.dims;
  }
  if (block.ghost < 0) throw std::invalid_argument("mesh_grid: block.ghost must be >= 0");
  const std::array<i64, 3> dims = volume.dims;
  empty = false;
  for (int a = 0; a < 3; ++a) {
    if (g.off[a] < 0 || g.off[a] + dims[a] > g.gd[a])
      throw std::invalid_argument("mesh_grid: block offset " + std::to_string(g.off[a]) + " + dims " +
                                  std::to_string(dims[a]) + " exceeds global dims " + std::to_string(g.gd[a]) +
                                  " along axis " + std::to_string(a));
    const int below = block.ghost_below[a] >= 0 ? block.ghost_below[a] : (g.off[a] > 0 ? block.ghost : 0);
    const int above = block.ghost_above[a] >= 0 ? block.ghost_above[a] : (g.off[a] + dims[a] < g.gd[a] ? block.ghost : 0);
    g.lo[a] = below;
    g.hi[a] = dims[a] - 2 - above;
    if (dims[a] < 2 || g.hi[a] < g.lo[a]) empty = true;
  }
  g.words = (g.nx + 63) / 64;
  g.lw = (g.nx + 31) / 32;
  g.rb = 8 * g.lw;
  return g;
}

/// The passes in order, for values of type T.
template <class T>
SurfaceMesh run(std::span<const T> values, const GridMeshOptions& opt, const grid::Grid& g,
                const detail::CubeFlatTable& ft, GridMeshStats& st) {
  SurfaceMesh mesh;
  const auto report = [&](double f) {
    if (opt.progress) opt.progress(f);
  };
  grid::Field<T> f{values.data(), opt.isovalue, {}};
  if (!grid::make_labeler<T>(opt.isovalue, !ft.ternary, f.lab)) return mesh;  // no vertex is '='
  grid::State s(g, ft, opt);
  timed(st.label_s, [&] { grid::label_pass(s, f); });
  report(0.15);
  if (opt.snap > 0) st.snapped_vertices = timed(st.snap_s, [&] { return grid::snap_pass(s, f); });
  report(0.3);
  timed(st.count_s, [&] {
    grid::count_pass(s, st);
    if (opt.keep_components && opt.snap > 0)
      while (grid::keep_round(s, f) > 0) grid::count_pass(s, st);
  });
  st.snapped_vertices -= s.protected_vertices;
  st.protected_components = s.protected_components;
  st.reconnected_components = s.reconnected_components;
  st.protected_vertices = s.protected_vertices;
  st.lifted_vertices = s.lifted_vertices;
  report(0.5);
  const grid::Totals totals = timed(st.prefix_s, [&] { return grid::prefix_sums(s); });
  timed(st.write_s, [&] { grid::write_pass(s, totals, mesh); });
  report(0.7);
  timed(st.position_s, [&] { grid::position_pass(s, f, mesh); });
  report(0.85);
  if (opt.normals) timed(st.normals_s, [&] { grid::normal_pass(s, f, mesh); });
  if (opt.cell_mask) grid::drop_unused_vertices(mesh, opt.vertex_keys);  // what masked-out cells left
  report(1.0);
  return mesh;
}

}  // namespace

SurfaceMesh mesh_grid(const Volume& volume, const GridMeshOptions& options, GridMeshStats* stats) {
  return mesh_grid(view(volume), options, stats);
}

SurfaceMesh mesh_grid(const VolumeView& volume, const GridMeshOptions& options, GridMeshStats* stats) {
  const auto t_start = Clock::now();
  if (!options.table) throw std::invalid_argument("mesh_grid: a cube table is required (GridMeshOptions::table)");
  if (!std::isfinite(options.isovalue)) throw std::invalid_argument("mesh_grid: the isovalue must be finite");
  if (!(options.snap >= 0.0 && options.snap <= 0.5))
    throw std::invalid_argument("mesh_grid: snap parameter must be in [0, 0.5], got " + std::to_string(options.snap));
  const auto ft = detail::cached_flat_table(*options.table);
  validate(volume, options, *ft);
  bool empty = false;
  const grid::Grid g = make_grid(volume, options.block, empty);

  GridMeshStats st;
  SurfaceMesh mesh;
  if (options.vertex_keys) options.vertex_keys->clear();
  if (!empty) {
    const auto body = [&] {
      return std::visit([&](const auto& vals) { return run(vals, options, g, *ft, st); }, volume.values);
    };
    mesh = with_threads(options.threads, body);
  }
  st.triangles = mesh.triangles.size();
  st.vertices = mesh.points.size();
  st.mesh_s = seconds_since(t_start);
  if (stats) *stats = st;
  return mesh;
}

}  // namespace snapmc::mesher
