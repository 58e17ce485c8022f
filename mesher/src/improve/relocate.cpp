// Vertex relocation: candidates in the tangent plane, projected onto the isosurface.
#include "local_mesh.hpp"

namespace snapmc::mesher::improve_detail {

namespace {

Point3 lerp(const Point3& a, const Point3& b, double t) {
  return {a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2])};
}

/// Apex of the equilateral triangle over edge a->b on the side a triangle (v, a, b) with normal n
/// has its v.
Point3 equilateral_apex(const Point3& a, const Point3& b, const Point3& n) {
  const Point3 e{b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  Point3 side{n[1] * e[2] - n[2] * e[1], n[2] * e[0] - n[0] * e[2], n[0] * e[1] - n[1] * e[0]};  // n x e
  const double l = std::sqrt(side[0] * side[0] + side[1] * side[1] + side[2] * side[2]);
  const double h = std::sqrt(3.0) / 2.0 * std::sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
  Point3 p{(a[0] + b[0]) / 2, (a[1] + b[1]) / 2, (a[2] + b[2]) / 2};
  if (l > 0)
    for (int k = 0; k < 3; ++k) p[k] += h * side[k] / l;
  return p;
}

/// The candidate targets for vertex v, in a fixed order: the mean of the equilateral apexes of
/// its triangles, the apex over its worst triangle's opposite edge, the centroid of its link;
/// then halfway toward each.
void candidates(const LocalMesh& m, std::uint32_t v, const Point3& n, std::vector<Point3>& out) {
  out.clear();
  Point3 apex_mean{0, 0, 0}, link{0, 0, 0};
  Point3 worst_apex = m.pos[v];
  double worst = -2;
  for (const auto t : m.star[v]) {
    const Tri r = rotate_to(m.tri[t], v);
    const Point3 ap = equilateral_apex(m.pos[r[1]], m.pos[r[2]], n);
    const double w = shape(m.pos[r[0]], m.pos[r[1]], m.pos[r[2]]).max_cos;
    if (w > worst) worst = w, worst_apex = ap;
    for (int k = 0; k < 3; ++k) apex_mean[k] += ap[k], link[k] += m.pos[r[1]][k];
  }
  const double s = 1.0 / static_cast<double>(m.star[v].size());
  for (int k = 0; k < 3; ++k) apex_mean[k] *= s, link[k] *= s;
  for (const auto& q : {apex_mean, worst_apex, link}) out.push_back(q);
  for (std::size_t i = 0; i < 3; ++i) out.push_back(lerp(m.pos[v], out[i], 0.5));
  for (auto& q : out) {  // into the tangent plane
    const double h = (q[0] - m.pos[v][0]) * n[0] + (q[1] - m.pos[v][1]) * n[1] + (q[2] - m.pos[v][2]) * n[2];
    for (int k = 0; k < 3; ++k) q[k] -= h * n[k];
  }
}

/// The proposal "move v's group of copies": every copy's star rewritten in place.
void propose_group_move(const LocalMesh& m, std::uint32_t v, Change& ch) {
  ch.clear();
  for (auto w = v;;) {
    ch.moved.push_back(w);
    for (const auto t : m.star[w])
      if (std::find(ch.slots.begin(), ch.slots.end(), t) == ch.slots.end()) ch.slots.push_back(t), ch.tris.push_back(m.tri[t]);
    w = m.twin[w];
    if (w == v) break;
  }
}

/// The best relocation found so far of one group (cosine of its worst new angle, and where).
struct Best {
  double cos = std::numeric_limits<double>::infinity();
  Point3 p{};
};

/// Target q, projected onto the isosurface (keeping coordinate `lock` when >= 0) and checked by
/// accept_move; kept if it beats `best`. Returns whether it did.
bool consider(Context& ctx, Point3 q, const Point3* plane, Best& best) {
  if (ctx.guard_budget == 0) return false;  // the fidelity guard holds this vertex: stop searching
  if (!project_to_surface(ctx.field, ctx.opt.iso_tolerance, q, plane)) return false;
  ctx.change.new_pos = q;
  const double w = accept_move(ctx, ctx.change, best.cos);
  if (!(w < best.cos)) return false;
  best = {w, q};
  return true;
}

/// Compass search around best.p in the plane of the unit directions d1, d2 (d2 zero: along d1
/// only), step h halved after each round without gain: for the stars the fixed candidates leave
/// below the target.
constexpr int kSearchSteps = 8;  ///< rounds of the compass search (each: a step in every direction, or the step halved)
constexpr int kGuardRefusals = 16;  ///< fidelity-guard refusals after which a vertex's search stops

void pattern_search(Context& ctx, const Point3& d1, const Point3& d2, double h, const Point3* plane, Best& best) {
  const bool line = dot(d2, d2) == 0;
  const int dirs = line ? 2 : 6;
  const double h_min = h / 64;
  Point3 base = best.p;
  for (int it = 0; it < kSearchSteps && h >= h_min && best.cos > ctx.cos_target; ++it) {
    bool gained = false;
    for (int k = 0; k < dirs; ++k) {
      const double a = 2 * 3.14159265358979323846 * k / dirs, c = std::cos(a), s = std::sin(a);
      const Point3 q{base[0] + h * (c * d1[0] + s * d2[0]), base[1] + h * (c * d1[1] + s * d2[1]),
                     base[2] + h * (c * d1[2] + s * d2[2])};
      gained = consider(ctx, q, plane, best) || gained;
    }
    if (gained) base = best.p;
    else h /= 2;
  }
}

double mean_link_length(const LocalMesh& m, std::uint32_t v) {
  double sum = 0;
  for (const auto t : m.star[v]) {
    const Tri r = rotate_to(m.tri[t], v);
    const Point3 e{m.pos[r[1]][0] - m.pos[v][0], m.pos[r[1]][1] - m.pos[v][1], m.pos[r[1]][2] - m.pos[v][2]};
    sum += std::sqrt(dot(e, e));
  }
  return sum / static_cast<double>(m.star[v].size());
}

/// The point of the plane through o with unit normal n nearest to q; q itself, bit for bit in the
/// other coordinates, when n is an axis.
Point3 onto_plane(const Point3& q, const Point3& o, const Point3& n) {
  Point3 r = q;
  for (int a = 0; a < 3; ++a)
    if (n[a] == 1 || n[a] == -1) {
      r[a] = o[a];
      return r;
    }
  const double h = (q[0] - o[0]) * n[0] + (q[1] - o[1]) * n[1] + (q[2] - o[2]) * n[2];
  for (int a = 0; a < 3; ++a) r[a] -= h * n[a];
  return r;
}

/// A sliding vertex (kSlides): toward the midpoint of its two boundary neighbours and halfway,
/// then along the trace of the surface in its slide plane, every target kept in that plane.
void slide(Context& ctx, std::uint32_t v, Best& best) {
  const LocalMesh& m = ctx.m;
  std::uint32_t ends[2];
  if (fan_of(m, v, ends) != Fan::kOpen) return;
  const Point3 &p = m.pos[v], &n = m.slide_normal[v];
  const Point3 mid = onto_plane(lerp(m.pos[ends[0]], m.pos[ends[1]], 0.5), p, n);
  const Point3 half = onto_plane(lerp(p, mid, 0.5), p, n);
  for (const auto& q : {mid, half}) (void)consider(ctx, q, &n, best);
  Point3 d = unit(cross(n, vertex_normal(m, v)));
  if (dot(d, d) == 0) return;
  if (best.cos == std::numeric_limits<double>::infinity()) best.p = p;
  pattern_search(ctx, d, {0, 0, 0}, 0.25 * mean_link_length(m, v), &n, best);
}

/// Every copy's candidates in its own tangent plane, then a pattern search in v's.
void move_freely(Context& ctx, std::uint32_t v, std::vector<Point3>& cand, Best& best) {
  const LocalMesh& m = ctx.m;
  for (auto w = v;;) {
    candidates(m, w, vertex_normal(m, w), cand);
    for (const auto& q : cand) (void)consider(ctx, q, nullptr, best);
    w = m.twin[w];
    if (w == v) break;
  }
  const Point3 n = vertex_normal(m, v);
  const int a = std::abs(n[0]) <= std::abs(n[1]) && std::abs(n[0]) <= std::abs(n[2]) ? 0 : (std::abs(n[1]) <= std::abs(n[2]) ? 1 : 2);
  Point3 e{0, 0, 0};
  e[a] = 1;
  const Point3 d1 = unit(cross(n, e)), d2 = cross(n, d1);
  if (dot(d1, d1) == 0) return;
  if (best.cos == std::numeric_limits<double>::infinity()) best.p = m.pos[v];
  pattern_search(ctx, d1, d2, 0.25 * mean_link_length(m, v), nullptr, best);
}

/// The best accepted relocation of v (with its copies); false if none is accepted.
bool relocate_vertex(Context& ctx, std::uint32_t v, std::vector<Point3>& cand) {
  LocalMesh& m = ctx.m;
  if (!(m.flags[v] & kActive) || (m.flags[v] & (kFixed | kRemoved)) || m.star[v].empty()) return false;
  std::uint32_t last_change = 0;  // around v or any of its copies
  for (auto w = m.twin[v];; w = m.twin[w]) {
    last_change = std::max(last_change, m.changed_at[w]);
    if (w == v) break;
  }
  if (m.failed_at[v] != 0 && m.failed_at[v] >= last_change) return false;  // nothing new since it failed
  propose_group_move(m, v, ctx.change);
  std::uint32_t slider = kNone;  // a group with a vertex on the boundary slides in its plane
  for (auto w = v;;) {
    if (m.flags[w] & kSlides) slider = w;
    w = m.twin[w];
    if (w == v) break;
  }
  Best best;
  ctx.guard_budget = kGuardRefusals;
  if (slider != kNone) slide(ctx, slider, best);
  else move_freely(ctx, v, cand, best);
  ctx.guard_budget = -1;
  if (!(best.cos < 2)) {
    m.failed_at[v] = ctx.clock;
    return false;
  }
  ctx.change.new_pos = best.p;
  apply_change(ctx, ctx.change);
  ++ctx.counts.relocations;
  return true;
}

}  // namespace

bool try_relocate(Context& ctx, std::uint32_t t) {
  thread_local std::vector<Point3> cand;
  bool any = false;
  const Tri q = ctx.m.tri[t];
  for (const auto v : q) any = relocate_vertex(ctx, v, cand) || any;
  return any;
}

}  // namespace snapmc::mesher::improve_detail
