// accept_move: the one decision whether a proposed local change keeps every invariant, and
// apply_change, which carries it out.
#include "local_mesh.hpp"

#include <algorithm>

namespace snapmc::mesher::improve_detail {

namespace {

/// A moved vertex must be movable, on the isosurface and in the cell it is moved in (the one it
/// lies in now) or a neighbour of it; a sliding one must stay in its slide plane.
bool vertex_move_ok(Context& ctx, std::uint32_t v, const Point3& p) {
  const LocalMesh& m = ctx.m;
  if (!(m.flags[v] & kActive) || (m.flags[v] & (kFixed | kRemoved))) return false;
  if ((m.flags[v] & kBoundary) && !((m.flags[v] & kSlides) && in_slide_plane(m, v, p))) return false;
  const std::int64_t start = m.cell[v];
  if (start < 0 || !on_surface(ctx.field, ctx.opt.iso_tolerance, p)) return false;
  if (ctx.field.contains(start, p)) return true;
  ctx.field.neighbours(start, ctx.cells);
  return std::any_of(ctx.cells.begin(), ctx.cells.end(), [&](std::int64_t c) { return ctx.field.contains(c, p); });
}

/// Copies move together: `moved` is one vertex's whole twin cycle.
bool whole_group(const LocalMesh& m, const std::vector<std::uint32_t>& moved) {
  std::size_t n = 0;
  for (auto w = m.twin[moved[0]];; w = m.twin[w]) {
    if (std::find(moved.begin(), moved.end(), w) == moved.end()) return false;
    ++n;
    if (w == moved[0]) break;
  }
  return n == moved.size();
}

/// Where vertex v is once change c is made.
const Point3& position_after(const LocalMesh& m, const Change& c, std::uint32_t v) {
  return c.moves(v) ? c.new_pos : m.pos[v];
}

/// A cell near triangle t (for the field's searches): the one a movable corner lies in, or -1.
std::int64_t cell_near(const LocalMesh& m, const Tri& t) {
  for (const auto v : t)
    if (m.cell[v] >= 0) return m.cell[v];
  return -1;
}

/// The largest triangle_gap (up to kGapCap · bound) of the live triangles `tris` as they are now.
double worst_gap(const Context& ctx, std::span<const std::uint32_t> tris) {
  double worst = 0;
  for (const auto t : tris) {
    const Tri& q = ctx.m.tri[t];
    worst = std::max(worst, triangle_gap(ctx.field, ctx.opt.iso_tolerance, kGapCap * ctx.surface_bound, ctx.m.pos[q[0]],
                                         ctx.m.pos[q[1]], ctx.m.pos[q[2]], cell_near(ctx.m, q)));
  }
  return worst;
}

/// c.old_gap: the farthest sample of the triangles c replaces, once per proposal (a relocation's
/// candidates share it).
void cache_old_gap(const Context& ctx, Change& c) {
  if (std::isnan(c.old_gap)) c.old_gap = std::max(worst_gap(ctx, c.slots), worst_gap(ctx, c.removed_tris));
}

/// The largest surface_gap (up to kGapCap · bound) over the samples of the triangles change c
/// writes.
double worst_new_gap(const Context& ctx, const Change& c) {
  const LocalMesh& m = ctx.m;
  const auto at = [&](std::uint32_t v) -> const Point3& { return position_after(m, c, v); };
  double worst = 0;
  for (const auto& t : c.tris)
    worst = std::max(worst, triangle_gap(ctx.field, ctx.opt.iso_tolerance, kGapCap * ctx.surface_bound, at(t[0]), at(t[1]),
                                         at(t[2]), cell_near(m, t)));
  return worst;
}

/// The surface stays as near the isosurface as it was (ImproveOptions::surface_distance): no
/// sample of a new triangle farther than that bound and than the farthest sample of the
/// triangles the change replaces. Each triangle is first searched only within the bound (most
/// are within it: a small search), and only one beyond it up to the cap.
bool stays_near_surface(Context& ctx, Change& c) {
  const double bound = ctx.surface_bound;
  const LocalMesh& m = ctx.m;
  const auto at = [&](std::uint32_t v) -> const Point3& { return position_after(m, c, v); };
  for (const auto& t : c.tris) {
    const std::int64_t hint = cell_near(m, t);
    const auto& a = at(t[0]), &b = at(t[1]), &d = at(t[2]);
    if (triangle_gap(ctx.field, ctx.opt.iso_tolerance, bound, a, b, d, hint) < bound) continue;
    const double g = triangle_gap(ctx.field, ctx.opt.iso_tolerance, kGapCap * bound, a, b, d, hint);
    cache_old_gap(ctx, c);
    if (!(g <= c.old_gap)) return false;
  }
  return true;
}

}  // namespace

double accept_move(Context& ctx, Change& c, double must_beat) {
  constexpr double kRefused = std::numeric_limits<double>::quiet_NaN();
  const LocalMesh& m = ctx.m;
  const bool angle = c.goal == Goal::kAngle;
  // Cheapest checks first: topology, then the shapes (most proposals stop there), then the
  // moved vertices' field queries.
  if (!c.moved.empty() && !whole_group(m, c.moved)) return kRefused;
  // A boundary vertex is removed only if its two boundary edges lie in a plane, which the collapse
  // (collapse_boundary_edge) replaces by one edge in that plane.
  if (c.removed_vertex != kNone && ((m.flags[c.removed_vertex] & kRemoved) ||
                                    ((m.flags[c.removed_vertex] & kBoundary) && !m.has_plane(c.removed_vertex))))
    return kRefused;
  if (std::isnan(c.old_worst)) c.old_worst = std::max(ring_max_cos(m, c.slots), ring_max_cos(m, c.removed_tris));
  // kAngle: a strictly better smallest angle than before, by more than rounding, so sweeps
  // terminate and the overall minimum never decreases. kFidelity: no angle below the target, or
  // below what was there if that was lower.
  const double bar = angle ? std::min(c.old_worst - 1e-12, must_beat) : std::max(ctx.cos_target, c.old_worst);
  double new_worst = -1;
  for (std::size_t i = 0; i < c.slots.size(); ++i) {
    const Tri& t = c.tris[i];
    if (t[0] == t[1] || t[1] == t[2] || t[2] == t[0]) return kRefused;
    if (c.removed_vertex != kNone && (t[0] == c.removed_vertex || t[1] == c.removed_vertex || t[2] == c.removed_vertex))
      return kRefused;
    const auto at = [&](std::uint32_t v) -> const Point3& { return position_after(m, c, v); };
    const Shape s = shape(at(t[0]), at(t[1]), at(t[2]));
    const Point3& r = i < c.reference_slots ? c.reference : m.ref_normal[c.slots[i]];
    if (!(angle ? s.max_cos < bar : s.max_cos <= bar)) return kRefused;
    if (!(s.normal[0] * r[0] + s.normal[1] * r[1] + s.normal[2] * r[2] >= ctx.cos_normal)) return kRefused;  // fold-over
    new_worst = std::max(new_worst, s.max_cos);
  }
  for (const auto v : c.moved)
    if (!vertex_move_ok(ctx, v, c.new_pos)) return kRefused;
  if (angle && ctx.surface_bound > 0 && !stays_near_surface(ctx, c)) {
    ++ctx.counts.surface_refusals;
    return kRefused;
  }
  double figure = new_worst;
  if (!angle) {  // strictly nearer, by more than rounding; the figure is the new farthest sample
    cache_old_gap(ctx, c);
    figure = worst_new_gap(ctx, c);
    if (!(figure < std::min(c.old_gap - 1e-9, must_beat))) return kRefused;
  }
  // Last (the dearest): the reference surface stays as close as it was (ImproveOptions::reference).
  if (ctx.guard && !ctx.guard->allows(m, c, ctx.clock, ctx.guard_scratch)) {
    ++ctx.counts.reference_refusals;
    if (ctx.guard_budget > 0) --ctx.guard_budget;
    return kRefused;
  }
  return figure;
}

namespace {
bool has(const Tri& t, std::uint32_t v) { return t[0] == v || t[1] == v || t[2] == v; }

/// Takes v out of its copies' cycle (removed by a collapse).
void unlink_twin(LocalMesh& m, std::uint32_t v) {
  if (m.twin[v] == v) return;
  auto p = m.twin[v];
  while (m.twin[p] != v) p = m.twin[p];
  m.twin[p] = m.twin[v];
  m.twin[v] = v;
}
}  // namespace

void apply_change(Context& ctx, const Change& c) {
  LocalMesh& m = ctx.m;
  // Only active vertices' stars and stamps are kept (no operation reads another's), so a cluster
  // writes only its own (an inactive vertex can border two clusters).
  const auto active = [&](std::uint32_t v) { return (m.flags[v] & kActive) != 0; };
  const std::uint32_t stamp = ++ctx.clock;
  const auto stamp_corners = [&](const Tri& q) {
    for (const auto v : q)
      if (active(v)) m.changed_at[v] = stamp;
  };
  for (const auto t : c.slots) stamp_corners(m.tri[t]);
  for (const auto t : c.removed_tris) stamp_corners(m.tri[t]);
  for (const auto& q : c.tris) stamp_corners(q);
  for (const auto t : c.removed_tris) {  // (touched too: the figures of its block are measured again)
    m.alive[t] = 0;
    ctx.touched.push_back(t);
    for (const auto v : m.tri[t])
      if (active(v)) m.star.erase(v, t);
  }
  for (std::size_t i = 0; i < c.slots.size(); ++i) {
    const auto t = c.slots[i];
    const Tri old = m.tri[t], now = c.tris[i];
    for (const auto v : old)
      if (!has(now, v) && active(v)) m.star.erase(v, t);
    for (const auto v : now)
      if (!has(old, v) && active(v)) m.star.push(v, t);
    m.tri[t] = now;
    if (i < c.reference_slots) m.ref_normal[t] = c.reference;
    ctx.touched.push_back(t);
  }
  for (const auto v : c.moved) {
    m.pos[v] = c.new_pos;
    m.flags[v] |= kMoved;
    m.cell[v] = ctx.field.locate(c.new_pos, m.cell[v]);
  }
  if (c.removed_vertex != kNone) {
    const auto g = c.removed_vertex;
    m.flags[g] |= kRemoved;
    m.star.clear(g);
    unlink_twin(m, g);
  }
}

}  // namespace snapmc::mesher::improve_detail
