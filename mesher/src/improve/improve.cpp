// improve_mesh: figures, region, sweeps of local operations over the bad triangles, write-back.
#include <snapmc/mesher/improve.hpp>

#include "local_mesh.hpp"

#include <algorithm>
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

/// One sweep over the work list (bad local triangles, in slot order); returns whether anything
/// changed, and leaves in `work` the next sweep's list: the bad ones among those it had and those
/// the sweep rewrote.
bool sweep(Context& ctx, std::vector<std::uint32_t>& work) {
  bool changed = false;
  ctx.m.touched.clear();
  for (const auto t : work) {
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
  work.insert(work.end(), ctx.m.touched.begin(), ctx.m.touched.end());
  std::sort(work.begin(), work.end());
  work.erase(std::unique(work.begin(), work.end()), work.end());
  std::erase_if(work, [&](std::uint32_t t) { return !is_bad(ctx, t); });
  return changed;
}

/// Removes the removed points (keeping the order of the rest) and renumbers the triangles.
void compact_points(SurfaceMesh& out, const LocalMesh& m, const ImproveOptions& opt) {
  std::vector<std::uint32_t> remap(out.points.size(), 0);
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
  for (auto& q : out.triangles)
    for (auto& x : q) x = remap[x];
}

/// The local mesh's changes written into `out` (the input, in place); removed points and
/// triangles dropped.
void write_back(SurfaceMesh& out, const LocalMesh& m, const ImproveOptions& opt) {
  bool removed = false;
  for (std::uint32_t v = 0; v < m.pos.size(); ++v) {
    if (m.flags[v] & kMoved) out.points[m.global[v]] = m.pos[v];
    removed = removed || (m.flags[v] & kRemoved);
  }
  const std::size_t n_in = out.triangles.size();
  for (std::uint32_t t = 0; t < m.tri.size(); ++t)
    for (int k = 0; k < 3; ++k) out.triangles[m.slot[t]][k] = m.alive[t] ? m.global[m.tri[t][k]] : kNone;
  if (opt.source_point) opt.source_point->clear();
  if (removed) {
    std::size_t k = 0;  // drop the dead triangles first, so compact_points sees valid indices only
    for (std::size_t t = 0; t < n_in; ++t)
      if (out.triangles[t][0] != kNone) out.triangles[k++] = out.triangles[t];
    out.triangles.resize(k);
    compact_points(out, m, opt);
  } else if (opt.source_point) {
    opt.source_point->resize(out.points.size());
    for (std::uint32_t i = 0; i < out.points.size(); ++i) (*opt.source_point)[i] = i;
  }
  if (opt.source_triangle) {
    opt.source_triangle->clear();
    std::vector<std::uint8_t> dead(n_in, 0);
    for (std::uint32_t t = 0; t < m.tri.size(); ++t) dead[m.slot[t]] = !m.alive[t];
    for (std::uint32_t t = 0; t < n_in; ++t)
      if (!dead[t]) opt.source_triangle->push_back(t);
  }
}

void fill_figures(const AngleFigures& f, bool before, std::size_t triangles, ImproveStats& s) {
  const double lo = triangles ? deg_of_cos(f.max_cos_min) : 0, hi = triangles ? deg_of_cos(f.min_cos_max) : 0;
  (before ? s.min_angle_before_deg : s.min_angle_after_deg) = lo;
  (before ? s.max_angle_before_deg : s.max_angle_after_deg) = hi;
  (before ? s.below20_before : s.below20_after) = f.below20;
  (before ? s.below30_before : s.below30_after) = f.below30;
}

using Clock = std::chrono::steady_clock;
double since(Clock::time_point& t) {
  const auto now = Clock::now();
  const double s = std::chrono::duration<double>(now - t).count();
  t = now;
  return s;
}

void run(SurfaceMesh& in, const IsoField& field, const ImproveOptions& opt, ImproveStats& st) {
  auto t = Clock::now();
  const double cos_target = cos_deg(opt.target_angle_deg);
  std::vector<std::uint32_t> bad;
  fill_figures(angle_figures(in, cos_target, &bad), true, in.triangles.size(), st);
  st.figures_s = since(t);
  LocalMesh m = bad.empty() ? LocalMesh{} : build_region(in, bad, opt.rings);
  locate_start_cells(field, m);
  st.region_s = since(t);
  Context ctx{field, opt, m, cos_target, cos_deg(opt.flip_max_dihedral_deg), cos_deg(opt.max_normal_change_deg), {}, {}, {}};
  for (std::uint32_t v = 0; v < m.pos.size(); ++v) {
    st.active_vertices += (m.flags[v] & kActive) != 0;
    st.fixed_vertices += (m.flags[v] & kActive) && (m.flags[v] & kFixed);
  }
  std::vector<std::uint32_t> work;
  for (std::uint32_t lt = 0; lt < m.tri.size(); ++lt)
    if (is_bad(ctx, lt)) work.push_back(lt);
  while (!work.empty() && st.sweeps < static_cast<std::uint64_t>(opt.max_sweeps)) {
    ++st.sweeps;
    if (!sweep(ctx, work)) break;
  }
  st.flips = ctx.counts.flips, st.relocations = ctx.counts.relocations, st.collapses = ctx.counts.collapses;
  st.work_s = since(t);
  write_back(in, m, opt);
  st.write_s = since(t);
  const AngleFigures after = angle_figures(in, cos_target);
  st.figures_s += since(t);
  fill_figures(after, false, in.triangles.size(), st);
  st.remaining_below_target = after.below_target;
}

}  // namespace

SurfaceMesh improve_mesh(SurfaceMesh&& in, const IsoField& field, const ImproveOptions& options, ImproveStats* stats) {
  const auto t0 = std::chrono::steady_clock::now();
  check_options(options);
  ImproveStats st;
  SurfaceMesh out = std::move(in);
  if (options.threads > 0) {
    tbb::task_arena arena(options.threads);
    arena.execute([&] { run(out, field, options, st); });
  } else {
    run(out, field, options, st);
  }
  st.improve_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (stats) *stats = st;
  return out;
}

SurfaceMesh improve_mesh(const SurfaceMesh& in, const IsoField& field, const ImproveOptions& options,
                         ImproveStats* stats) {
  return improve_mesh(SurfaceMesh(in), field, options, stats);
}

}  // namespace snapmc::mesher
