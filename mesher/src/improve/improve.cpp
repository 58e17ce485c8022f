// improve_mesh: figures, region, sweeps of local operations over the bad triangles, write-back.
#include <snapmc/mesher/improve.hpp>

#include "local_mesh.hpp"

#include <chrono>
#include <optional>
#include <stdexcept>

#include <tbb/task_arena.h>

namespace snapmc::mesher {

namespace {

using namespace improve_detail;

void check_options(const ImproveOptions& o) {
  if (!(o.target_angle_deg > 0 && o.target_angle_deg < 60))
    throw std::invalid_argument("improve: target_angle_deg must be in (0, 60)");
  if (!(o.flip_max_dihedral_deg >= 0 && o.flip_max_dihedral_deg <= 180) ||
      !(o.max_normal_change_deg >= 0 && o.max_normal_change_deg <= 180))
    throw std::invalid_argument("improve: angle bounds must be in [0, 180] degrees");
  if (o.rings < 0 || o.max_sweeps < 0 || !(o.iso_tolerance > 0))
    throw std::invalid_argument("improve: rings and max_sweeps must be >= 0, iso_tolerance > 0");
}

/// The cell each movable vertex's input position lies in (its moves stay in it or a neighbour).
void locate_start_cells(const IsoField& field, LocalMesh& m) {
  for (std::uint32_t v = 0; v < m.pos.size(); ++v)
    if ((m.flags[v] & kActive) && !(m.flags[v] & kFixed)) m.start_cell[v] = field.locate(m.pos[v], -1);
}

bool is_bad(const Context& ctx, std::uint32_t t) {
  const Tri& q = ctx.m.tri[t];
  if (!ctx.m.alive[t] || q[0] == q[1] || q[1] == q[2] || q[2] == q[0]) return false;
  return shape(ctx.m.pos[q[0]], ctx.m.pos[q[1]], ctx.m.pos[q[2]]).max_cos > ctx.cos_target;
}

/// One sweep over the bad local triangles in slot order; returns whether anything changed.
bool sweep(Context& ctx) {
  bool changed = false;
  for (std::uint32_t t = 0; t < ctx.m.tri.size(); ++t) {
    if (!is_bad(ctx, t)) continue;
    if (ctx.opt.flips && try_flip(ctx, t)) {
      changed = true;
      if (!is_bad(ctx, t)) continue;
    }
    if (ctx.opt.relocations && try_relocate(ctx, t)) {
      changed = true;
      if (!is_bad(ctx, t)) continue;
    }
    if (ctx.opt.collapses && try_collapse(ctx, t)) changed = true;
  }
  return changed;
}

/// The input with the local mesh's changes written back; removed points and triangles dropped.
SurfaceMesh write_back(const SurfaceMesh& in, const LocalMesh& m, const ImproveOptions& opt) {
  SurfaceMesh out;
  out.points = in.points;
  out.normals = in.normals;
  std::vector<std::uint8_t> dead_tri(m.tri.empty() ? 0 : in.triangles.size(), 0);
  std::vector<std::uint32_t> remap;
  bool removed = false;
  for (std::uint32_t v = 0; v < m.pos.size(); ++v) {
    if (m.flags[v] & kMoved) out.points[m.global[v]] = m.pos[v];
    removed = removed || (m.flags[v] & kRemoved);
  }
  out.triangles = in.triangles;
  for (std::uint32_t t = 0; t < m.tri.size(); ++t) {
    if (!m.alive[t]) {
      dead_tri[m.slot[t]] = 1;
      continue;
    }
    for (int k = 0; k < 3; ++k) out.triangles[m.slot[t]][k] = m.global[m.tri[t][k]];
  }
  if (opt.source_point) opt.source_point->clear();
  if (removed) {  // compact the points, keeping their order
    remap.assign(in.points.size(), 0);
    for (std::uint32_t v = 0; v < m.pos.size(); ++v)
      if (m.flags[v] & kRemoved) remap[m.global[v]] = kNone;
    std::uint32_t next = 0;
    for (std::size_t i = 0; i < remap.size(); ++i) {
      if (remap[i] == kNone) continue;
      remap[i] = next;
      out.points[next] = out.points[i];
      if (!out.normals.empty()) out.normals[next] = out.normals[i];
      if (opt.source_point) opt.source_point->push_back(static_cast<std::uint32_t>(i));
      ++next;
    }
    out.points.resize(next);
    if (!out.normals.empty()) out.normals.resize(next);
  } else if (opt.source_point) {
    opt.source_point->resize(in.points.size());
    for (std::uint32_t i = 0; i < in.points.size(); ++i) (*opt.source_point)[i] = i;
  }
  std::size_t k = 0;
  if (opt.source_triangle) opt.source_triangle->clear();
  for (std::size_t t = 0; t < out.triangles.size(); ++t) {
    if (!dead_tri.empty() && dead_tri[t]) continue;
    auto q = out.triangles[t];
    if (removed)
      for (auto& x : q) x = remap[x];
    out.triangles[k++] = q;
    if (opt.source_triangle) opt.source_triangle->push_back(static_cast<std::uint32_t>(t));
  }
  out.triangles.resize(k);
  return out;
}

void fill_figures(const AngleFigures& f, bool before, std::size_t triangles, ImproveStats& s) {
  const double lo = triangles ? deg_of_cos(f.max_cos_min) : 0, hi = triangles ? deg_of_cos(f.min_cos_max) : 0;
  (before ? s.min_angle_before_deg : s.min_angle_after_deg) = lo;
  (before ? s.max_angle_before_deg : s.max_angle_after_deg) = hi;
  (before ? s.below20_before : s.below20_after) = f.below20;
  (before ? s.below30_before : s.below30_after) = f.below30;
}

SurfaceMesh run(const SurfaceMesh& in, const IsoField& field, const ImproveOptions& opt, ImproveStats& st) {
  const double cos_target = cos_deg(opt.target_angle_deg);
  std::vector<std::uint32_t> bad;
  fill_figures(angle_figures(in, cos_target, &bad), true, in.triangles.size(), st);
  LocalMesh m = bad.empty() ? LocalMesh{} : build_region(in, bad, opt.rings);
  locate_start_cells(field, m);
  Context ctx{field, opt, m, cos_target, cos_deg(opt.flip_max_dihedral_deg), cos_deg(opt.max_normal_change_deg), {}, {}, {}};
  for (std::uint32_t v = 0; v < m.pos.size(); ++v) {
    st.active_vertices += (m.flags[v] & kActive) != 0;
    st.fixed_vertices += (m.flags[v] & kActive) && (m.flags[v] & kFixed);
  }
  while (!m.tri.empty() && st.sweeps < static_cast<std::uint64_t>(opt.max_sweeps)) {
    ++st.sweeps;
    if (!sweep(ctx)) break;
  }
  st.flips = ctx.counts.flips, st.relocations = ctx.counts.relocations, st.collapses = ctx.counts.collapses;
  SurfaceMesh out = write_back(in, m, opt);
  const AngleFigures after = angle_figures(out, cos_target);
  fill_figures(after, false, out.triangles.size(), st);
  st.remaining_below_target = after.below_target;
  return out;
}

}  // namespace

SurfaceMesh improve_mesh(const SurfaceMesh& in, const IsoField& field, const ImproveOptions& options,
                         ImproveStats* stats) {
  const auto t0 = std::chrono::steady_clock::now();
  check_options(options);
  ImproveStats st;
  SurfaceMesh out;
  if (options.threads > 0) {
    tbb::task_arena arena(options.threads);
    arena.execute([&] { out = run(in, field, options, st); });
  } else {
    out = run(in, field, options, st);
  }
  st.improve_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (stats) *stats = st;
  return out;
}

}  // namespace snapmc::mesher
