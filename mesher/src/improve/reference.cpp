// The fidelity guard (ImproveOptions::reference): the one decision whether a proposal keeps the
// reference surface (the unsnapped one) as close to the output as it was.
//
// The reference's triangles are bucketed by the cell (side D) of their centroid, as sorted keys.
// A check gathers the triangles the proposal replaces (`before`), the unchanged ones in the stars
// of their vertices (`around`) and the ones it writes (`after`). The reference is sampled on a
// barycentric grid of spacing D/4 per triangle; a sample within D of the replaced triangles that
// was within the bound (0.85·D) must stay within it, one already beyond it must not get farther.
// Every point of a reference triangle lies within D/(4·√3) < 0.15·D of one of its samples, so
// where the samples stay within the bound the whole reference stays within D.
// Distance to one triangle is convex, so a reference triangle whose three corners one triangle
// holds within the bound is held whole and needs no samples: the reference triangles near the
// change that no `around` triangle holds whole (the critical ones) are found once per set of
// replaced triangles and kept for the next proposal on the same ones (a relocation tries many
// positions); a proposal samples only those of them that no single `after` triangle holds whole.
// Distances are to the local triangles only, so a sample whose closest surface lies farther away
// counts as farther than it is: the guard may refuse more than it must, never less.
#include "local_mesh.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

namespace snapmc::mesher::improve_detail {

namespace {

constexpr std::int64_t kMaxCell = (std::int64_t{1} << 21) - 1;  // cell coordinates in [0, 2^21): 21 bits each

using Triangle = ReferenceGuard::Triangle;

struct Box {
  Point3 lo{HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi{-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
  void add(const Point3& p) {
    for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], p[k]), hi[k] = std::max(hi[k], p[k]);
  }
  [[nodiscard]] double gap2(const Box& o) const {  // squared distance between the two boxes
    double d = 0;
    for (int k = 0; k < 3; ++k) {
      const double e = std::max({o.lo[k] - hi[k], 0.0, lo[k] - o.hi[k]});
      d += e * e;
    }
    return d;
  }
  [[nodiscard]] double distance2(const Point3& p) const {
    double d = 0;
    for (int k = 0; k < 3; ++k) {
      const double e = std::max({lo[k] - p[k], 0.0, p[k] - hi[k]});
      d += e * e;
    }
    return d;
  }
};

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
    Box b;
    b.add(t[0]), b.add(t[1]), b.add(t[2]);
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
  boxes_of(s.around, s.around_box);
  const Box b = box_of(s.before);
  s.before_box = {b.lo, b.hi};
}

/// Whether the scratch's critical samples were found for this change's triangles and vertices.
bool same_key(const Change& c, std::uint32_t clock, const ReferenceGuard::Scratch& s) {
  return s.valid && s.key_clock == clock && s.key_slots == c.slots && s.key_removed == c.removed_tris &&
         s.key_moved == c.moved;
}

}  // namespace

std::uint64_t ReferenceGuard::key(std::int64_t x, std::int64_t y, std::int64_t z) const {
  return (static_cast<std::uint64_t>(z) << 42) | (static_cast<std::uint64_t>(y) << 21) | static_cast<std::uint64_t>(x);
}

std::int64_t ReferenceGuard::cell_of(double x, int k) const {
  const double f = std::floor((x - origin_[k]) / cell_);  // clamped as a double: a cast of a huge one is undefined
  return static_cast<std::int64_t>(std::clamp(f, 0.0, static_cast<double>(kMaxCell)));
}

ReferenceGuard::ReferenceGuard(const SurfaceMesh& reference, double distance)
    : ref_(reference), distance_(distance), bound2_(0.7225 * distance * distance), spacing_(distance / 4),
      cell_(distance) {
  const auto& P = reference.points;
  const auto& T = reference.triangles;
  // Cells of side D from the reference's lowest corner (any world origin), larger if the extent
  // needs more than 2^21 of them along an axis.
  Box all;
  for (const auto& p : P)
    if (std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2])) all.add(p);
  origin_ = all.lo[0] <= all.hi[0] ? all.lo : Point3{0, 0, 0};
  for (int k = 0; k < 3; ++k)
    if (all.hi[k] >= all.lo[k]) cell_ = std::max(cell_, (all.hi[k] - all.lo[k]) / static_cast<double>(kMaxCell - 1));
  std::vector<std::pair<std::uint64_t, std::uint32_t>> e(T.size());
  std::vector<double> reach(T.size(), 0);
  std::vector<std::uint8_t> bad(T.size(), 0);
  tbb::parallel_for(std::size_t{0}, T.size(), [&](std::size_t t) {
    const auto& q = T[t];
    e[t] = {~std::uint64_t{0}, static_cast<std::uint32_t>(t)};
    if (q[0] >= P.size() || q[1] >= P.size() || q[2] >= P.size()) {
      bad[t] = 1;
      return;
    }
    Point3 c{0, 0, 0};
    for (const auto v : q)
      for (int k = 0; k < 3; ++k) c[k] += P[v][k] / 3;
    if (!std::isfinite(c[0]) || !std::isfinite(c[1]) || !std::isfinite(c[2])) return;  // not a surface piece
    e[t].first = key(cell_of(c[0], 0), cell_of(c[1], 1), cell_of(c[2], 2));
    for (const auto v : q) {
      const Point3 d = sub(P[v], c);
      reach[t] = std::max(reach[t], std::sqrt(dot(d, d)));
    }
  });
  if (std::find(bad.begin(), bad.end(), 1) != bad.end())
    throw std::invalid_argument("improve: a reference triangle index is out of range");
  tbb::parallel_sort(e.begin(), e.end());
  while (!e.empty() && e.back().first == ~std::uint64_t{0}) e.pop_back();
  keys_.resize(e.size());
  tris_.resize(e.size());
  for (std::size_t i = 0; i < e.size(); ++i) keys_[i] = e[i].first, tris_[i] = e[i].second;
  for (const double r : reach) reach_ = std::max(reach_, r);
}

void ReferenceGuard::find_critical(const LocalMesh& m, const Change& c, Scratch& s) const {
  gather_replaced(m, c, s);
  s.critical.clear(), s.samples.clear();
  s.key_slots = c.slots, s.key_removed = c.removed_tris, s.key_moved = c.moved;
  s.valid = true;
  if (s.before.empty()) return;
  const Box box = as_box(s.before_box);  // samples farther than D from it do not depend on the change
  const double grow = distance_ + reach_;
  std::int64_t lo[3], hi[3];
  for (int k = 0; k < 3; ++k) lo[k] = cell_of(box.lo[k] - grow, k), hi[k] = cell_of(box.hi[k] + grow, k);
  const auto& P = ref_.points;
  for (std::int64_t z = lo[2]; z <= hi[2]; ++z)
    for (std::int64_t y = lo[1]; y <= hi[1]; ++y) {
      auto it = std::lower_bound(keys_.begin(), keys_.end(), key(lo[0], y, z));
      const std::uint64_t last = key(hi[0], y, z);
      for (; it != keys_.end() && *it <= last; ++it) {
        const std::uint32_t t = tris_[static_cast<std::size_t>(it - keys_.begin())];
        const auto& q = ref_.triangles[t];
        Box tb;
        tb.add(P[q[0]]), tb.add(P[q[1]]), tb.add(P[q[2]]);
        if (box.gap2(tb) > distance_ * distance_) continue;
        // Distance to one triangle is convex: when one unchanged triangle holds all three corners
        // within the bound, it holds the whole reference triangle, whatever the change does.
        if (held_whole(P[q[0]], P[q[1]], P[q[2]], tb, s.around, s.around_box, bound2_)) continue;
        add_samples(t, s);
      }
    }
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
      s.samples.push_back({p, was, nearest2(p, s.around)});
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
    Box tb;
    tb.add(P[q[0]]), tb.add(P[q[1]]), tb.add(P[q[2]]);
    if (held_whole(P[q[0]], P[q[1]], P[q[2]], tb, s.after, s.after_box, bound2_)) continue;  // one new triangle holds it
    for (std::uint32_t k = ct.first; k < ct.last; ++k) {
      const Sample& x = s.samples[k];
      const double now = nearest2(x.p, s.after);
      if (now <= bound2_ || now <= x.was) continue;
      if (std::min(now, x.kept) <= std::max(bound2_, std::min(x.was, x.kept))) continue;
      return false;
    }
  }
  return true;
}

}  // namespace snapmc::mesher::improve_detail
