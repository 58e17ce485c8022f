// improve_mesh: figures, region, sweeps of local operations over the bad triangles, write-back.
#include <snapmc/mesher/improve.hpp>

#include "local_mesh.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <functional>
#include <optional>
#include <stdexcept>

#include <snapmc/core/threads.hpp>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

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
  if (o.surface_distance && (!(*o.surface_distance >= 0) || !std::isfinite(*o.surface_distance)))
    throw std::invalid_argument("improve: surface_distance must be a finite distance >= 0 (0: no bound)");
  if (o.reference && (!(o.reference_distance > 0) || !std::isfinite(o.reference_distance)))
    throw std::invalid_argument("improve: reference_distance must be a finite distance > 0");
}

/// ImproveOptions::surface_distance, its default resolved for the field's cells.
double surface_bound(const ImproveOptions& o, const IsoField& field) {
  if (o.surface_distance) return *o.surface_distance;
  return field.cells() == FieldCells::kTetrahedra ? kTetSurfaceDistance : 0.0;
}

bool is_bad(const Context& ctx, std::uint32_t t) {
  const Tri& q = ctx.m.tri[t];
  if (!ctx.m.alive[t] || q[0] == q[1] || q[1] == q[2] || q[2] == q[0]) return false;
  return shape(ctx.m.pos[q[0]], ctx.m.pos[q[1]], ctx.m.pos[q[2]]).max_cos > ctx.cos_target;
}

/// Fidelity flips are tried on triangles with a sample this share of the surface bound or more
/// from the isosurface: a local size at a sample is not the same as the mean edge at the mesh
/// points around it, so what is under the bound by one can be over it by the other.
constexpr double kFidelityFrom = 0.5;

/// Whether triangle abc is one fidelity flips work on (kFidelityFrom · bound or more off).
bool far_triangle(const IsoField& field, double tolerance, double bound, const Point3& a, const Point3& b, const Point3& c) {
  const double from = kFidelityFrom * bound;
  return triangle_gap(field, tolerance, from, a, b, c, -1) >= from;
}

/// far_triangle for live triangle t of the region.
bool is_far(const Context& ctx, std::uint32_t t) {
  const Tri& q = ctx.m.tri[t];
  if (!ctx.m.alive[t] || q[0] == q[1] || q[1] == q[2] || q[2] == q[0]) return false;
  return far_triangle(ctx.field, ctx.opt.iso_tolerance, ctx.surface_bound, ctx.m.pos[q[0]], ctx.m.pos[q[1]], ctx.m.pos[q[2]]);
}

/// What a round works on: the region's triangles below the target (Goal::kAngle) or beyond the
/// surface bound (Goal::kFidelity), ascending (measured in parallel blocks).
std::vector<std::uint32_t> work_local(const Context& ctx, Goal goal) {
  constexpr std::size_t kB = 4096;
  const std::size_t n = ctx.m.tri.size(), nb = (n + kB - 1) / kB;
  std::vector<std::vector<std::uint32_t>> lists(nb);
  tbb::parallel_for(std::size_t{0}, nb, [&](std::size_t b) {
    for (std::size_t t = b * kB; t < std::min(n, (b + 1) * kB); ++t) {
      const auto u = static_cast<std::uint32_t>(t);
      if (goal == Goal::kAngle ? is_bad(ctx, u) : is_far(ctx, u)) lists[b].push_back(u);
    }
  });
  std::vector<std::uint32_t> out;
  for (const auto& l : lists) out.insert(out.end(), l.begin(), l.end());
  return out;
}

/// The next sweep's list: `work` with what the sweep rewrote (ctx.touched from `before` on), still
/// to be worked on by `keep`.
template <class Keep>
void next_work(Context& ctx, std::size_t before, std::vector<std::uint32_t>& work, Keep&& keep) {
  work.insert(work.end(), ctx.touched.begin() + static_cast<std::ptrdiff_t>(before), ctx.touched.end());
  std::sort(work.begin(), work.end());
  work.erase(std::unique(work.begin(), work.end()), work.end());
  std::erase_if(work, [&](std::uint32_t t) { return !keep(t); });
}

/// One sweep over the work list (bad local triangles, in slot order); returns whether anything
/// changed, and leaves in `work` the next sweep's list: the bad ones among those it had and those
/// the sweep rewrote.
bool sweep(Context& ctx, std::vector<std::uint32_t>& work) {
  bool changed = false;
  const std::size_t before = ctx.touched.size();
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
  next_work(ctx, before, work, [&](std::uint32_t t) { return is_bad(ctx, t); });
  return changed;
}

/// One sweep of fidelity flips over the triangles beyond the surface bound (slot order); as
/// sweep().
bool fidelity_sweep(Context& ctx, std::vector<std::uint32_t>& work) {
  bool changed = false;
  const std::size_t before = ctx.touched.size();
  for (const auto t : work)
    if (is_far(ctx, t) && try_fidelity_flip(ctx, t)) changed = true;
  next_work(ctx, before, work, [&](std::uint32_t t) { return is_far(ctx, t); });
  return changed;
}

/// A map from ids to values as one sorted array: rounds add a few thousand entries at once, and
/// a node per entry (std::unordered_map) cost more in allocation than all the lookups.
template <class V>
class FlatMap {
 public:
  [[nodiscard]] const V* find(std::uint32_t k) const {
    const auto it = std::lower_bound(e_.begin(), e_.end(), k, [](const auto& x, std::uint32_t y) { return x.first < y; });
    return it != e_.end() && it->first == k ? &it->second : nullptr;
  }
  [[nodiscard]] bool empty() const { return e_.empty(); }
  [[nodiscard]] const std::vector<std::pair<std::uint32_t, V>>& entries() const { return e_; }
  /// Adds `fresh` (keys distinct among themselves); for a key already present, the value already
  /// there is kept (`keep_old`) or replaced.
  void merge(std::vector<std::pair<std::uint32_t, V>>& fresh, bool keep_old) {
    const auto by_key = [](const auto& x, const auto& y) { return x.first < y.first; };
    std::sort(fresh.begin(), fresh.end(), by_key);
    const std::size_t old = e_.size();
    e_.insert(e_.end(), fresh.begin(), fresh.end());
    std::inplace_merge(e_.begin(), e_.begin() + static_cast<std::ptrdiff_t>(old), e_.end(), by_key);  // stable
    std::size_t k = 0;
    for (std::size_t i = 0; i < e_.size(); ++i) {
      if (k > 0 && e_[k - 1].first == e_[i].first) {
        if (!keep_old) e_[k - 1].second = e_[i].second;
        continue;
      }
      e_[k++] = e_[i];
    }
    e_.resize(k);
    fresh.clear();
  }

 private:
  std::vector<std::pair<std::uint32_t, V>> e_;
};

/// What a round must know of the earlier ones: the input positions of moved vertices and the
/// reference normals of rewritten triangle slots (these invariants refer to the input, not to the
/// last round).
struct Memory {
  FlatMap<Point3> input_pos;     ///< of moved vertices (slide planes refer to the input)
  FlatMap<Point3> slide_normal;  ///< the planes sliding vertices got, kept for later rounds
  std::vector<std::uint8_t> changed;  ///< per slot: rewritten or reshaped by some round
  FlatMap<Point3> ref_normal;
  bool removed = false;  ///< some points removed, some slots dead (kNone corners)
};

/// The slide planes (from the input), the cell each movable vertex lies in (its next move stays in
/// it or a neighbour), and each slot's reference normal.
void restore(const IsoField& field, const Memory& mem, LocalMesh& m) {
  allow_slides(
      m,
      [&](std::uint32_t v) -> const Point3& {
        const Point3* p = mem.input_pos.find(m.global[v]);
        return p ? *p : m.pos[v];
      },
      [&](std::uint32_t v) -> const Point3* { return mem.slide_normal.find(m.global[v]); });
  for (std::uint32_t v = 0; v < m.pos.size(); ++v) {
    if (!(m.flags[v] & kActive) || (m.flags[v] & kFixed)) continue;
    m.cell[v] = field.locate(m.pos[v], -1);
  }
  if (mem.ref_normal.empty()) return;
  for (std::uint32_t t = 0; t < m.tri.size(); ++t)
    if (const Point3* n = mem.ref_normal.find(m.slot[t])) m.ref_normal[t] = *n;
}

/// The round's changes written into `out` in place (dead slots get kNone corners), remembered.
void write_round(SurfaceMesh& out, const LocalMesh& m, const std::vector<std::uint32_t>& touched, Memory& mem) {
  std::vector<std::pair<std::uint32_t, Point3>> moved, planes, normals;
  for (std::uint32_t v = 0; v < m.pos.size(); ++v) {
    if (m.flags[v] & kMoved) {
      out.points[m.global[v]] = m.pos[v];
      moved.emplace_back(m.global[v], m.pos0[v]);
    }
    if ((m.flags[v] & kActive) && m.has_plane(v)) planes.emplace_back(m.global[v], m.slide_normal[v]);
    if (m.flags[v] & kRemoved) {  // unreferenced from now on; NaN so no position test matches it
      out.points[m.global[v]] = {std::nan(""), std::nan(""), std::nan("")};
      mem.removed = true;
    }
  }
  std::vector<std::uint8_t> seen(m.tri.size(), 0);
  for (const auto t : touched) {
    if (!seen[t]) normals.emplace_back(m.slot[t], m.ref_normal[t]);
    seen[t] = 1;
    mem.changed[m.slot[t]] = 1;
  }
  mem.input_pos.merge(moved, true);
  mem.slide_normal.merge(planes, true);
  mem.ref_normal.merge(normals, false);
  for (std::uint32_t t = 0; t < m.tri.size(); ++t)
    for (int k = 0; k < 3; ++k) out.triangles[m.slot[t]][k] = m.alive[t] ? m.global[m.tri[t][k]] : kNone;
}

/// The gradient of `field` at p (unnormalised), or false where p lies in none of its cells.
bool gradient_at(const IsoField& field, const Point3& p, Point3& g) {
  const std::int64_t cell = field.locate(p, -1);
  if (cell < 0) return false;
  double value = 0;
  field.evaluate(cell, p, value, g);
  return dot(g, g) > 0;
}

/// The normals of the vertices the pass moved (SurfaceMesh::normals, if the mesh has them): the
/// field's gradient where they are now, unit, on the side of the surface the normals point to.
/// Which side that is (along the gradient or against it: the mesher's point to the side its
/// table's orientation names, a file's either way) is one vote over the moved vertices, each old
/// normal against the gradient where it was made: a single normal from another estimator (the
/// mesher's central differences) can be more than 90° off the interpolant's gradient where the
/// field turns within a cell, the convention cannot.
void refresh_normals(SurfaceMesh& out, const IsoField& field, const Memory& mem) {
  if (out.normals.size() != out.points.size()) return;
  const auto& moved = mem.input_pos.entries();
  const auto live = [&](std::size_t k) {
    const Point3& p = out.points[moved[k].first];
    return !std::isnan(p[0]) && p != moved[k].second;  // not removed by a collapse, nor back where it was
  };
  const std::int64_t votes = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, moved.size()), std::int64_t{0},
      [&](const tbb::blocked_range<std::size_t>& r, std::int64_t sum) {
        for (std::size_t k = r.begin(); k != r.end(); ++k) {
          Point3 g0{};
          if (!live(k) || !gradient_at(field, moved[k].second, g0)) continue;
          const auto& n = out.normals[moved[k].first];
          const double d = n[0] * g0[0] + n[1] * g0[1] + n[2] * g0[2];
          sum += d > 0 ? 1 : (d < 0 ? -1 : 0);
        }
        return sum;
      },
      std::plus<>());
  const double side = votes > 0 ? 1.0 : -1.0;  // (no vote: against the gradient, toward '-')
  tbb::parallel_for(std::size_t{0}, moved.size(), [&](std::size_t k) {
    Point3 g{};
    if (!live(k) || !gradient_at(field, out.points[moved[k].first], g)) return;
    const double s = side / std::sqrt(dot(g, g));
    out.normals[moved[k].first] = {static_cast<float>(s * g[0]), static_cast<float>(s * g[1]), static_cast<float>(s * g[2])};
  });
}

/// The points a live triangle uses, ascending.
std::vector<std::uint32_t> used_points(const SurfaceMesh& out) {
  std::vector<std::uint8_t> used(out.points.size(), 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, out.triangles.size(), 1 << 14), [&](const auto& r) {
    for (std::size_t t = r.begin(); t != r.end(); ++t)
      if (out.triangles[t][0] != kNone)
        for (const auto x : out.triangles[t]) std::atomic_ref<std::uint8_t>(used[x]).store(1, std::memory_order_relaxed);
  });
  return parallel_select(used.size(), [&](std::size_t i) { return used[i] != 0; });
}

/// Drops dead slots and, once a collapse removed some point, every point no live triangle uses
/// (keeping the order of the rest); fills the source maps.
void finish(SurfaceMesh& out, const Memory& mem, const ImproveOptions& opt) {
  const std::size_t n_in = out.triangles.size(), np = out.points.size();
  if (opt.source_triangle) opt.source_triangle->clear();
  if (opt.reference_normal) opt.reference_normal->clear();
  if (opt.source_point) opt.source_point->clear();
  if (mem.removed) {
    const std::vector<std::uint32_t> kept = used_points(out);  // (not: removed by a collapse, or unused in the input)
    std::vector<std::uint32_t> remap(np, kNone);
    for (std::uint32_t k = 0; k < kept.size(); ++k) {  // forward: k <= kept[k]
      remap[kept[k]] = k;
      out.points[k] = out.points[kept[k]];
      if (!out.normals.empty()) out.normals[k] = out.normals[kept[k]];
    }
    if (opt.source_point) *opt.source_point = kept;
    out.points.resize(kept.size());
    if (!out.normals.empty()) out.normals.resize(kept.size());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n_in, 1 << 14), [&](const auto& r) {
      for (std::size_t t = r.begin(); t != r.end(); ++t)
        if (out.triangles[t][0] != kNone)
          for (auto& x : out.triangles[t]) x = remap[x];
    });
  } else if (opt.source_point) {
    for (std::uint32_t i = 0; i < np; ++i) opt.source_point->push_back(i);
  }
  std::size_t k = 0;
  for (std::uint32_t t = 0; t < n_in; ++t) {
    const auto q = out.triangles[t];
    if (q[0] == kNone) continue;
    out.triangles[k++] = q;
    if (opt.source_triangle) opt.source_triangle->push_back(t);
    if (opt.reference_normal) {
      const Point3* n = mem.ref_normal.find(t);
      opt.reference_normal->push_back(n ? *n : shape(out.points[q[0]], out.points[q[1]], out.points[q[2]]).normal);
    }
  }
  out.triangles.resize(k);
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

/// One round for `goal`: the region around the slots in `bad`, sweeps until nothing changes, the
/// changes written back; for kAngle `bad` then holds the slots still below the target (all in
/// the region: the rest of the surface did not change), for kFidelity nothing.
/// Returns whether anything changed.
bool round(SurfaceMesh& mesh, const IsoField& field, const ImproveOptions& opt, Goal goal, int rings,
           ReferenceGuard* guard, std::vector<std::uint32_t>& bad, Memory& mem, ImproveStats& st) {
  auto t = Clock::now();
  LocalMesh m = build_region(mesh, bad, rings);
  restore(field, mem, m);
  if (guard) guard->set_surround(mesh, m.slot, mem.changed);
  st.region_s += since(t);
  const auto context = [&] {
    return Context{field, opt, m, cos_deg(opt.target_angle_deg), cos_deg(opt.flip_max_dihedral_deg),
                   cos_deg(opt.max_normal_change_deg), surface_bound(opt, field), {}, {}, {}, 1, {}, guard, {}};
  };
  for (std::uint32_t v = 0; v < m.pos.size(); ++v) {
    st.active_vertices += (m.flags[v] & kActive) != 0;
    st.fixed_vertices += (m.flags[v] & kActive) && (m.flags[v] & kFixed);
  }
  std::vector<std::uint32_t> work = work_local(context(), goal);
  // Sweeps per cluster, clusters in parallel (independent: see split_by_cluster).
  const auto lists = split_by_cluster(m, work);
  struct Result {
    std::vector<std::uint32_t> touched;
    ImproveStats counts;
    std::uint64_t sweeps = 0;
    bool changed = false;
  };
  std::vector<Result> results(lists.size());
  tbb::parallel_for(std::size_t{0}, lists.size(), [&](std::size_t c) {
    Context ctx = context();
    std::vector<std::uint32_t> w = lists[c];
    Result& r = results[c];
    for (int s = 0; s < opt.max_sweeps && !w.empty(); ++s) {
      ++r.sweeps;
      if (!(goal == Goal::kAngle ? sweep(ctx, w) : fidelity_sweep(ctx, w))) break;
      r.changed = true;
    }
    r.touched = std::move(ctx.touched);
    r.counts = ctx.counts;
  });
  bool changed = false;
  std::uint64_t sweeps = 0;
  std::vector<std::uint32_t> touched;
  for (const auto& r : results) {
    changed = changed || r.changed;
    sweeps = std::max(sweeps, r.sweeps);
    touched.insert(touched.end(), r.touched.begin(), r.touched.end());
    st.flips += r.counts.flips, st.relocations += r.counts.relocations, st.collapses += r.counts.collapses;
    st.fidelity_flips += r.counts.fidelity_flips;
    st.reference_refusals += r.counts.reference_refusals;
    st.surface_refusals += r.counts.surface_refusals;
  }
  st.sweeps += sweeps;
  bad.clear();
  if (goal == Goal::kAngle) {  // (what the fidelity round leaves is not asked for)
    bad = work_local(context(), goal);
    for (auto& lt : bad) lt = m.slot[lt];  // (slots ascend with local ids)
  }
  st.work_s += since(t);
  write_round(mesh, m, touched, mem);
  st.write_s += since(t);
  return changed;
}

/// The live slots of `mesh` fidelity flips work on (far_triangle), ascending.
std::vector<std::uint32_t> far_slots(const SurfaceMesh& mesh, const IsoField& field, double tolerance, double bound) {
  std::vector<std::uint8_t> far(mesh.triangles.size(), 0);  // (measured once: parallel_select asks twice)
  tbb::parallel_for(std::size_t{0}, far.size(), [&](std::size_t t) {
    const auto& q = mesh.triangles[t];
    if (q[0] == kNone || q[0] == q[1] || q[1] == q[2] || q[2] == q[0]) return;
    far[t] = far_triangle(field, tolerance, bound, mesh.points[q[0]], mesh.points[q[1]], mesh.points[q[2]]);
  });
  return parallel_select(far.size(), [&](std::size_t t) { return far[t] != 0; });
}

void run(SurfaceMesh& mesh, const IsoField& field, const ImproveOptions& opt, ImproveStats& st) {
  auto t = Clock::now();
  const double cos_target = cos_deg(opt.target_angle_deg);
  std::vector<std::uint32_t> bad;
  BlockFigures blocks;
  AngleFigures f = input_figures(mesh, cos_target, bad, blocks);
  fill_figures(f, true, mesh.triangles.size(), st);
  st.figures_s += since(t);
  std::optional<ReferenceGuard> guard;
  if (opt.reference && !bad.empty()) guard.emplace(*opt.reference, opt.reference_distance);
  st.figures_s += since(t);  // (the guard's index counts with the figures: both read a whole surface)
  Memory mem;
  mem.changed.assign(bad.empty() ? 0 : mesh.triangles.size(), 0);
  // Rounds: an operation may leave a triangle below the target at the edge of its region, where
  // its vertices could not move, or one that only its neighbours' moves can fix; the next round's
  // region is centred on what is left, one ring wider (so an idle round is no reason to stop).
  bool changed = false;
  for (int r = 0; r < opt.rounds && !bad.empty(); ++r) {
    ++st.rounds;
    changed = round(mesh, field, opt, Goal::kAngle, opt.rings + r, guard ? &*guard : nullptr, bad, mem, st) || changed;
  }
  if (const double bound = surface_bound(opt, field); bound > 0 && opt.flips && opt.fidelity_flips) {
    // Then flips that bring the surface nearer the isosurface where it is beyond the bound (one
    // ring: a flip changes the stars of the far triangle's neighbours' third corners too).
    std::vector<std::uint32_t> far = far_slots(mesh, field, opt.iso_tolerance, bound);
    if (!far.empty()) {
      // (with no triangle below the target the angle rounds made neither of these)
      if (mem.changed.empty()) mem.changed.assign(mesh.triangles.size(), 0);
      if (opt.reference && !guard) guard.emplace(*opt.reference, opt.reference_distance);
      ++st.rounds;
      changed = round(mesh, field, opt, Goal::kFidelity, 1, guard ? &*guard : nullptr, far, mem, st) || changed;
    }
  }
  t = Clock::now();
  if (changed) {
    f = output_figures(mesh, cos_target, blocks, mem.changed);
    st.figures_s += since(t);
  }
  refresh_normals(mesh, field, mem);
  finish(mesh, mem, opt);
  st.write_s += since(t);
  fill_figures(f, false, mesh.triangles.size(), st);
  st.remaining_below_target = f.below_target;
}

}  // namespace

SurfaceMesh improve_mesh(SurfaceMesh&& in, const IsoField& field, const ImproveOptions& options, ImproveStats* stats) {
  const auto t0 = std::chrono::steady_clock::now();
  check_options(options);
  ImproveStats st;
  SurfaceMesh out = std::move(in);
  with_threads(options.threads, [&] { run(out, field, options, st); });
  st.improve_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (stats) *stats = st;
  return out;
}

SurfaceMesh improve_mesh(const SurfaceMesh& in, const IsoField& field, const ImproveOptions& options,
                         ImproveStats* stats) {
  return improve_mesh(SurfaceMesh(in), field, options, stats);
}

}  // namespace snapmc::mesher
