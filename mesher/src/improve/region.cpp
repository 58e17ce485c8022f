// The local mesh the pass works on: the stars of the vertices near bad triangles, found by a few
// linear passes over the input (parallel, results in per-block lists so the order is fixed).
#include "local_mesh.hpp"

#include <algorithm>
#include <bit>
#include <cstring>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace snapmc::mesher::improve_detail {

namespace {

constexpr std::size_t kBlock = 1 << 14;

/// The triangles using a vertex whose level is in [lo, hi], in slot order.
std::vector<std::uint32_t> triangles_touching(const SurfaceMesh& in, const std::vector<std::uint8_t>& level, int lo,
                                              int hi) {
  const std::size_t n = in.triangles.size(), blocks = (n + kBlock - 1) / kBlock;
  std::vector<std::vector<std::uint32_t>> lists(blocks);
  tbb::parallel_for(std::size_t{0}, blocks, [&](std::size_t b) {
    for (std::size_t t = b * kBlock; t < std::min(n, (b + 1) * kBlock); ++t) {
      if (in.triangles[t][0] == kNone) continue;  // removed by an earlier round
      for (const auto v : in.triangles[t])
        if (level[v] >= lo && level[v] <= hi) {
          lists[b].push_back(static_cast<std::uint32_t>(t));
          break;
        }
    }
  });
  std::vector<std::uint32_t> out;
  for (const auto& l : lists) out.insert(out.end(), l.begin(), l.end());
  return out;
}

/// kBoundary for an active vertex whose star is not one closed, consistently oriented fan.
bool closed_fan(const LocalMesh& m, std::uint32_t v) {
  const auto s = m.star[v];
  thread_local std::vector<std::pair<std::uint32_t, std::uint32_t>> next;  // (x, y) per triangle (v, x, y)
  next.clear();
  for (const auto t : s) {
    const Tri r = rotate_to(m.tri[t], v);
    if (r[0] != v || r[1] == v || r[2] == v || r[1] == r[2]) return false;
    next.emplace_back(r[1], r[2]);
  }
  std::sort(next.begin(), next.end());
  for (std::size_t i = 1; i < next.size(); ++i)
    if (next[i].first == next[i - 1].first) return false;  // an edge used twice in one direction
  if (next.size() < 3) return false;
  // Walk x -> y around v: one cycle through every triangle.
  std::uint32_t x = next[0].first;
  for (std::size_t steps = 0; steps < next.size(); ++steps) {
    const auto it = std::lower_bound(next.begin(), next.end(), std::pair{x, std::uint32_t{0}});
    if (it == next.end() || it->first != x) return false;  // boundary
    x = it->second;
    if (x == next[0].first) return steps + 1 == next.size();
  }
  return false;
}

std::uint64_t mix(std::uint64_t x) {  // splitmix64's finaliser
  x ^= x >> 30;
  x *= 0xbf58476d1ce4e5b9ull;
  x ^= x >> 27;
  x *= 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

std::uint64_t position_hash(const Point3& p) {
  std::uint64_t h = 0;
  for (const double x : p) h = mix(h ^ std::bit_cast<std::uint64_t>(x + 0.0));  // -0 == +0
  return h;
}

/// Open-addressing map from input point ids to local ids (keys distinct, inserted once).
class IdMap {
 public:
  explicit IdMap(std::size_t n) {
    while (cap_ < 2 * n) cap_ *= 2;
    keys_.assign(cap_, kNone);
    vals_.resize(cap_);
  }
  void insert(std::uint32_t k, std::uint32_t v) {
    std::size_t h = mix(k) & (cap_ - 1);
    while (keys_[h] != kNone) h = (h + 1) & (cap_ - 1);
    keys_[h] = k, vals_[h] = v;
  }
  [[nodiscard]] std::uint32_t at(std::uint32_t k) const {
    std::size_t h = mix(k) & (cap_ - 1);
    while (keys_[h] != k) h = (h + 1) & (cap_ - 1);
    return vals_[h];
  }

 private:
  std::size_t cap_ = 64;
  std::vector<std::uint32_t> keys_, vals_;
};

/// kFixed for every active vertex that shares its position with another input point.
void mark_coincident(const SurfaceMesh& in, LocalMesh& m) {
  std::size_t cap = 64;
  while (cap < 2 * m.pos.size()) cap *= 2;
  std::vector<std::uint32_t> table(cap, kNone);  // local ids of active vertices, open addressing
  for (std::uint32_t v = 0; v < m.pos.size(); ++v) {
    if (!(m.flags[v] & kActive)) continue;
    std::size_t h = position_hash(m.pos[v]) & (cap - 1);
    while (table[h] != kNone) h = (h + 1) & (cap - 1);
    table[h] = v;
  }
  const std::size_t n = in.points.size(), blocks = (n + kBlock - 1) / kBlock;
  std::vector<std::vector<std::uint32_t>> hits(blocks);
  tbb::parallel_for(std::size_t{0}, blocks, [&](std::size_t b) {
    for (std::size_t i = b * kBlock; i < std::min(n, (b + 1) * kBlock); ++i) {
      const Point3& p = in.points[i];
      for (std::size_t h = position_hash(p) & (cap - 1); table[h] != kNone; h = (h + 1) & (cap - 1)) {
        const auto v = table[h];
        if (m.global[v] != i && m.pos[v] == p) hits[b].push_back(v);
      }
    }
  });
  for (const auto& l : hits)
    for (const auto v : l) m.flags[v] |= kFixed;
}

}  // namespace

LocalMesh build_region(const SurfaceMesh& in, const std::vector<std::uint32_t>& bad, int rings) {
  std::vector<std::uint8_t> level(in.points.size(), 0);
  for (const auto t : bad)
    for (const auto v : in.triangles[t]) level[v] = 1;
  const int top = 1 + std::clamp(rings, 0, 8);
  for (int r = 1; r < top; ++r)
    for (const auto t : triangles_touching(in, level, r, r))
      for (const auto v : in.triangles[t])
        if (level[v] == 0) level[v] = static_cast<std::uint8_t>(r + 1);
  const auto region = triangles_touching(in, level, 1, top);
  for (const auto t : region)  // the region's border: in it, not active
    for (const auto v : in.triangles[t])
      if (level[v] == 0) level[v] = static_cast<std::uint8_t>(top + 1);
  LocalMesh m;
  for (std::uint32_t v = 0; v < level.size(); ++v)  // local ids in input order
    if (level[v] != 0) m.global.push_back(v);
  const std::size_t nv = m.global.size();
  IdMap map(nv);
  m.pos.resize(nv);
  m.flags.assign(nv, 0);
  m.start_cell.assign(nv, -1);
  for (std::uint32_t i = 0; i < nv; ++i) {
    map.insert(m.global[i], i);
    m.pos[i] = in.points[m.global[i]];
    if (level[m.global[i]] <= top) m.flags[i] = kActive;
  }
  m.tri.resize(region.size());
  m.slot = region;
  m.ref_normal.resize(region.size());
  m.alive.assign(region.size(), 1);
  std::vector<std::uint32_t> degree(nv, 0);
  for (std::size_t t = 0; t < region.size(); ++t) {
    const auto& g = in.triangles[region[t]];
    const Tri q{map.at(g[0]), map.at(g[1]), map.at(g[2])};
    m.tri[t] = q;
    m.ref_normal[t] = shape(m.pos[q[0]], m.pos[q[1]], m.pos[q[2]]).normal;
    for (int k = 0; k < 3; ++k)
      if (k == 0 || (q[k] != q[0] && (k == 1 || q[k] != q[1]))) ++degree[q[k]];
  }
  m.star.reset(degree, 4);
  for (std::uint32_t t = 0; t < m.tri.size(); ++t) {
    const Tri& q = m.tri[t];
    for (int k = 0; k < 3; ++k)
      if (k == 0 || (q[k] != q[0] && (k == 1 || q[k] != q[1]))) m.star.push(q[k], t);
  }
  for (std::uint32_t v = 0; v < nv; ++v)
    if ((m.flags[v] & kActive) && !closed_fan(m, v)) m.flags[v] |= kBoundary | kFixed;
  mark_coincident(in, m);
  return m;
}

}  // namespace snapmc::mesher::improve_detail
