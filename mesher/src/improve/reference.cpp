// The fidelity guard (ImproveOptions::reference): the one decision whether a proposal keeps the
// reference surface (the unsnapped one) as close to the output as it was.
//
// The reference's triangles are bucketed by the cell (side D) of their centroid (CellIndex). A
// check gathers the triangles the proposal replaces (`before`), the unchanged ones near them
// (`around`: those in the stars of their vertices, and the surround's within 2·D, see below) and
// the ones it writes (`after`). The reference is sampled on a barycentric grid of spacing D/4 per
// triangle; a sample within D of the replaced triangles that was within the bound (0.85·D) of the
// surface before the change (before and around) must be within it after (after and around), one
// already beyond it must not get farther.
// Every point of a reference triangle lies within D/(4·√3) < 0.15·D of one of its samples, so
// where the samples stay within the bound the whole reference stays within D.
// Distance to one triangle is convex, so a reference triangle whose three corners one triangle
// holds within the bound is held whole and needs no samples: the reference triangles near the
// change that no `around` triangle holds whole (the critical ones) are found once per set of
// replaced triangles and kept for the next proposal on the same ones (a relocation tries many
// positions); a proposal samples only those of them that no single `after` triangle holds whole.
// The surround: the output's triangles outside the round's region, which no change of the round
// touches (an active vertex has its whole star in the region). They are indexed once, at the
// first round, and the slots a round rewrote are indexed again for the next (the first index has
// them where they were). Distances are to these triangles only; a sample whose closest surface is
// a region triangle away from the change counts as farther than it is: the guard may refuse more
// than it must, never less.
#include "local_mesh.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace snapmc::mesher::improve_detail {

namespace {

using Triangle = ReferenceGuard::Triangle;

Box box_of(const std::vector<Triangle>& tris) {
  Box b;
  for (const auto& t : tris)
    for (const auto& p : t) b.add(p);
  return b;
}

/// Each triangle's box, as (lo, hi).
void boxes_of(const std::vector<Triangle>& tris, std::vector<std::array<Point3, 2>>& out) {
  out.clear();
  for (const auto& t : tris) {
    const Box b = Box::of(t[0], t[1], t[2]);
    out.push_back({b.lo, b.hi});
  }
}

Box as_box(const std::array<Point3, 2>& b) {
  Box x;
  x.lo = b[0], x.hi = b[1];
  return x;
}

double nearest2(const Point3& p, const std::vector<Triangle>& tris) {
  double best = HUGE_VAL;
  for (const auto& t : tris) best = std::min(best, point_triangle_distance2(p, t[0], t[1], t[2]));
  return best;
}

/// Whether one triangle of `tris` (boxes `boxes`) lies within squared distance r2 of all of a, b,
/// c (box tb).
bool held_whole(const Point3& a, const Point3& b, const Point3& c, const Box& tb, const std::vector<Triangle>& tris,
                const std::vector<std::array<Point3, 2>>& boxes, double r2) {
  for (std::size_t i = 0; i < tris.size(); ++i) {
    const Triangle& t = tris[i];
    if (as_box(boxes[i]).gap2(tb) > r2) continue;
    if (point_triangle_distance2(a, t[0], t[1], t[2]) <= r2 && point_triangle_distance2(b, t[0], t[1], t[2]) <= r2 &&
        point_triangle_distance2(c, t[0], t[1], t[2]) <= r2)
      return true;
  }
  return false;
}

/// Whether some triangle lies within squared distance r2 of p (its box first: most are far).
bool any_within(const Point3& p, const std::vector<Triangle>& tris, const std::vector<std::array<Point3, 2>>& boxes,
                double r2) {
  for (std::size_t i = 0; i < tris.size(); ++i) {
    const Triangle& t = tris[i];
    if (as_box(boxes[i]).distance2(p) <= r2 && point_triangle_distance2(p, t[0], t[1], t[2]) <= r2) return true;
  }
  return false;
}

/// Where the change leaves a vertex.
Point3 after_pos(const LocalMesh& m, const Change& c, std::uint32_t v) { return c.moves(v) ? c.new_pos : m.pos[v]; }

/// The triangles `c` replaces and the unchanged live ones in the stars of their active vertices.
void gather_replaced(const LocalMesh& m, const Change& c, ReferenceGuard::Scratch& s) {
  s.before.clear(), s.around.clear(), s.ids.clear();
  const auto old_tri = [&](std::uint32_t t) {
    const Tri& q = m.tri[t];
    s.before.push_back({m.pos[q[0]], m.pos[q[1]], m.pos[q[2]]});
    for (const auto v : q)
      if (m.flags[v] & kActive)
        for (const auto u : m.star[v]) s.ids.push_back(u);
  };
  for (const auto t : c.slots) old_tri(t);
  for (const auto t : c.removed_tris) old_tri(t);
  std::sort(s.ids.begin(), s.ids.end());
  s.ids.erase(std::unique(s.ids.begin(), s.ids.end()), s.ids.end());
  for (const auto u : s.ids) {
    if (!m.alive[u] || std::find(c.slots.begin(), c.slots.end(), u) != c.slots.end() ||
        std::find(c.removed_tris.begin(), c.removed_tris.end(), u) != c.removed_tris.end())
      continue;
    const Tri& q = m.tri[u];  // (no corner of an unchanged triangle moves: it would be rewritten)
    s.around.push_back({m.pos[q[0]], m.pos[q[1]], m.pos[q[2]]});
  }
  const Box b = box_of(s.before);
  s.before_box = {b.lo, b.hi};
}

/// Whether the scratch's critical samples were found for this change's triangles and vertices.
bool same_key(const Change& c, std::uint32_t clock, const ReferenceGuard::Scratch& s) {
  return s.valid && s.key_clock == clock && s.key_slots == c.slots && s.key_removed == c.removed_tris &&
         s.key_moved == c.moved;
}

/// The centre (centroid) and reach of triangle q of points P; false if it is not a surface piece.
bool centre_of(const std::vector<Point3>& P, const std::array<std::uint32_t, 3>& q, Point3& c, double& reach) {
  c = {0, 0, 0};
  for (const auto v : q)
    for (int k = 0; k < 3; ++k) c[k] += P[v][k] / 3;
  if (!std::isfinite(c[0]) || !std::isfinite(c[1]) || !std::isfinite(c[2])) return false;
  reach = 0;
  for (const auto v : q) {
    const Point3 d = sub(P[v], c);
    reach = std::max(reach, std::sqrt(dot(d, d)));
  }
  return true;
}

/// A box holding every finite point of P.
Box finite_box(const std::vector<Point3>& P) {
  Box all;
  for (const auto& p : P)
    if (std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2])) all.add(p);
  return all;
}

}  // namespace

ReferenceGuard::ReferenceGuard(const SurfaceMesh& reference, double distance)
    : ref_(reference), distance_(distance), bound2_(0.7225 * distance * distance), spacing_(distance / 4) {
  const auto& P = reference.points;
  const auto& T = reference.triangles;
  for (const auto& q : T)
    if (q[0] >= P.size() || q[1] >= P.size() || q[2] >= P.size())
      throw std::invalid_argument("improve: a reference triangle index is out of range");
  index_.build(T.size(), finite_box(P), distance,
               [&](std::size_t t, Point3& c, double& reach) { return centre_of(P, T[t], c, reach); });
}

void ReferenceGuard::set_surround(const SurfaceMesh& out, const std::vector<std::uint32_t>& region,
                                  const std::vector<std::uint8_t>& changed) {
  const auto& P = out.points;
  const auto& T = out.triangles;
  const auto live = [&](std::size_t t) { return T[t][0] != kNone; };
  if (!out_) {  // the first round: every triangle as the pass found it
    surround_.build(T.size(), finite_box(P), distance_, [&](std::size_t t, Point3& c, double& reach) {
      return live(t) && centre_of(P, T[t], c, reach);
    });
    in_region_.assign(T.size(), 0);
  }
  out_ = &out;
  changed_ = &changed;
  for (const auto t : region_) in_region_[t] = 0;
  region_ = region;
  for (const auto t : region_) in_region_[t] = 1;
  // what earlier rounds rewrote, where it is now
  rewritten_.clear();
  for (std::size_t t = 0; t < changed.size(); ++t)
    if (changed[t] && live(t) && !in_region_[t]) rewritten_.push_back(static_cast<std::uint32_t>(t));
  moved_.build(rewritten_.size(), finite_box(P), distance_, [&](std::size_t i, Point3& c, double& reach) {
    return centre_of(P, T[rewritten_[i]], c, reach);
  });
}

void ReferenceGuard::add_surround(Scratch& s) const {
  if (!out_) return;
  const Box box = as_box(s.before_box);
  const auto& P = out_->points;
  const auto& T = out_->triangles;
  // a sample lies within D of the replaced triangles, and only a triangle within D of it counts
  const double reach2 = 4 * distance_ * distance_;
  const auto add = [&](std::uint32_t t) {
    const auto& q = T[t];
    if (box.gap2(Box::of(P[q[0]], P[q[1]], P[q[2]])) <= reach2) s.around.push_back({P[q[0]], P[q[1]], P[q[2]]});
  };
  surround_.for_each_near(box, 2 * distance_, [&](std::uint32_t t) {
    if (!in_region_[t] && T[t][0] != kNone && !(*changed_)[t]) add(t);  // (rewritten ones: below)
  });
  moved_.for_each_near(box, 2 * distance_, [&](std::uint32_t i) { add(rewritten_[i]); });
}

void ReferenceGuard::find_critical(const LocalMesh& m, const Change& c, Scratch& s) const {
  gather_replaced(m, c, s);
  s.critical.clear(), s.samples.clear();
  s.key_slots = c.slots, s.key_removed = c.removed_tris, s.key_moved = c.moved;
  s.valid = true;
  if (s.before.empty()) return;
  add_surround(s);
  boxes_of(s.around, s.around_box);
  const Box box = as_box(s.before_box);  // samples farther than D from it do not depend on the change
  const auto& P = ref_.points;
  index_.for_each_near(box, distance_, [&](std::uint32_t t) {
    const auto& q = ref_.triangles[t];
    const Box tb = Box::of(P[q[0]], P[q[1]], P[q[2]]);
    if (box.gap2(tb) > distance_ * distance_) return;
    // Distance to one triangle is convex: when one unchanged triangle holds all three corners
    // within the bound, it holds the whole reference triangle, whatever the change does.
    if (held_whole(P[q[0]], P[q[1]], P[q[2]], tb, s.around, s.around_box, bound2_)) return;
    add_samples(t, s);
  });
}

void ReferenceGuard::add_samples(std::uint32_t t, Scratch& s) const {
  const auto& q = ref_.triangles[t];
  const Point3 &a = ref_.points[q[0]], &b = ref_.points[q[1]], &c = ref_.points[q[2]];
  const Box box = as_box(s.before_box);
  const double d2max = distance_ * distance_;
  const Point3 ab = sub(b, a), ac = sub(c, a), bc = sub(c, b);
  const double longest = std::sqrt(std::max({dot(ab, ab), dot(ac, ac), dot(bc, bc)}));
  const int n = std::max(1, static_cast<int>(std::ceil(longest / spacing_)));
  const auto first = static_cast<std::uint32_t>(s.samples.size());
  for (int i = 0; i <= n; ++i)
    for (int j = 0; i + j <= n; ++j) {
      const double u = static_cast<double>(i) / n, w = static_cast<double>(j) / n;
      const Point3 p{a[0] + u * ab[0] + w * ac[0], a[1] + u * ab[1] + w * ac[1], a[2] + u * ab[2] + w * ac[2]};
      if (box.distance2(p) > d2max || any_within(p, s.around, s.around_box, bound2_)) continue;
      // A sample can only get farther than max(bound, its distance now) through a replaced
      // triangle that is within D of it and nearer to it than every unchanged one.
      const double was = nearest2(p, s.before);
      if (was > d2max || (was > bound2_ && any_within(p, s.around, s.around_box, was))) continue;
      s.samples.push_back({p, was});  // (no triangle around holds it within max(bound, was))
    }
  const auto last = static_cast<std::uint32_t>(s.samples.size());
  if (last > first) s.critical.push_back({t, first, last});
}

bool ReferenceGuard::allows(const LocalMesh& m, const Change& c, std::uint32_t clock, Scratch& s) const {
  if (!same_key(c, clock, s)) {
    find_critical(m, c, s);
    s.key_clock = clock;
  }
  if (s.critical.empty()) return true;
  s.after.clear();
  for (const auto& q : c.tris) s.after.push_back({after_pos(m, c, q[0]), after_pos(m, c, q[1]), after_pos(m, c, q[2])});
  boxes_of(s.after, s.after_box);
  const auto& P = ref_.points;
  for (const auto& ct : s.critical) {
    const auto& q = ref_.triangles[ct.t];
    const Box tb = Box::of(P[q[0]], P[q[1]], P[q[2]]);
    if (held_whole(P[q[0]], P[q[1]], P[q[2]], tb, s.after, s.after_box, bound2_)) continue;  // one new triangle holds it
    for (std::uint32_t k = ct.first; k < ct.last; ++k) {
      const Sample& x = s.samples[k];
      const double now = nearest2(x.p, s.after);
      if (now <= bound2_ || now <= x.was) continue;
      return false;
    }
  }
  return true;
}

}  // namespace snapmc::mesher::improve_detail
