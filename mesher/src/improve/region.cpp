// The local mesh the pass works on: the stars of the vertices near bad triangles, found by a few
// linear passes over the input (parallel, results in per-block lists so the order is fixed).
#include "local_mesh.hpp"

#include <algorithm>
#include <bit>
#include <memory>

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

/// A hash of position p (-0 and +0 alike): three independent products folded by a fourth (every
/// point of the input is hashed, so this is kept short). Tables index by its top `bits` bits:
/// the low mantissa bits of grid positions are mostly zero.
std::uint64_t position_key(const Point3& p) {
  const auto b = [&](int k) { return std::bit_cast<std::uint64_t>(p[k] + 0.0); };
  const std::uint64_t h = (b(0) * 0x9e3779b97f4a7c15ull) ^ (b(1) * 0xc2b2ae3d27d4eb4full) ^ (b(2) * 0x165667b19e3779f9ull);
  return (h ^ (h >> 31)) * 0xbf58476d1ce4e5b9ull;
}
std::size_t slot_of(std::uint64_t key, int bits) { return static_cast<std::size_t>(key >> (64 - bits)); }

/// Gives every input point that shares its position with a point of level 1..top (a copy
/// `repair::make_manifold` made) that level too, the smallest if several, so a group of copies
/// is in the region whole and can move as one (LocalMesh::twin).
void add_copies(const SurfaceMesh& in, std::vector<std::uint8_t>& level, int top) {
  std::vector<std::uint32_t> seeds;
  for (std::uint32_t i = 0; i < level.size(); ++i)
    if (level[i] >= 1 && level[i] <= top) seeds.push_back(i);
  int bits = 6;
  while ((std::size_t{1} << bits) < 2 * seeds.size()) ++bits;
  const std::size_t cap = std::size_t{1} << bits;
  // the seeds by position, open addressing; a slot's key is compared before its point is read
  std::vector<std::uint32_t> table(cap, kNone);
  std::vector<std::uint64_t> keys(cap);
  for (const auto i : seeds) {
    const std::uint64_t key = position_key(in.points[i]);
    std::size_t h = slot_of(key, bits);
    while (table[h] != kNone) h = (h + 1) & (cap - 1);
    table[h] = i, keys[h] = key;
  }
  const std::size_t n = in.points.size(), blocks = (n + kBlock - 1) / kBlock;
  std::vector<std::vector<std::pair<std::uint32_t, std::uint8_t>>> hits(blocks);
  tbb::parallel_for(std::size_t{0}, blocks, [&](std::size_t b) {
    for (std::size_t i = b * kBlock; i < std::min(n, (b + 1) * kBlock); ++i) {
      const Point3& p = in.points[i];
      std::uint8_t best = 0;
      const std::uint64_t key = position_key(p);
      for (std::size_t h = slot_of(key, bits); table[h] != kNone; h = (h + 1) & (cap - 1)) {
        const auto j = table[h];
        if (keys[h] == key && j != i && in.points[j] == p && (best == 0 || level[j] < best)) best = level[j];
      }
      if (best != 0 && (level[i] == 0 || level[i] > top)) hits[b].emplace_back(static_cast<std::uint32_t>(i), best);
    }
  });
  for (const auto& l : hits)
    for (const auto& [i, lv] : l) level[i] = lv;
}

/// LocalMesh::twin: a cycle through each group of active vertices at one position.
void link_twins(LocalMesh& m) {
  const auto nv = static_cast<std::uint32_t>(m.pos.size());
  m.twin.resize(nv);
  std::uint32_t active = 0;
  for (std::uint32_t v = 0; v < nv; ++v) {
    m.twin[v] = v;
    active += (m.flags[v] & kActive) != 0;
  }
  // By position (open addressing): each group's first vertex and its last so far; vertices come
  // in ascending order, so each cycle ascends (and closes back to the first).
  int bits = 6;
  while ((std::size_t{1} << bits) < 2 * std::size_t{active}) ++bits;
  const std::size_t cap = std::size_t{1} << bits;
  std::vector<std::uint32_t> first(cap, kNone), last(cap);
  for (std::uint32_t v = 0; v < nv; ++v) {
    if (!(m.flags[v] & kActive)) continue;
    std::size_t h = slot_of(position_key(m.pos[v]), bits);
    while (first[h] != kNone && m.pos[first[h]] != m.pos[v]) h = (h + 1) & (cap - 1);
    if (first[h] == kNone) {
      first[h] = last[h] = v;
      continue;
    }
    m.twin[last[h]] = v;
    m.twin[v] = first[h];
    last[h] = v;
  }
}

/// The unit normal of the plane through p, a, b: a coordinate axis when the three share that
/// coordinate, zero when they are (nearly) collinear.
Point3 slide_plane(const Point3& p, const Point3& a, const Point3& b) {
  for (int k = 0; k < 3; ++k)
    if (p[k] == a[k] && p[k] == b[k]) {
      Point3 n{0, 0, 0};
      n[k] = 1;
      return n;
    }
  const Point3 u = sub(a, p), w = sub(b, p), n = cross(u, w);
  const double ln = std::sqrt(dot(n, n)), lu = std::sqrt(dot(u, u)), lw = std::sqrt(dot(w, w));
  if (!(ln > 1e-6 * lu * lw)) return {0, 0, 0};  // the boundary is straight there: no plane of its own
  return {n[0] / ln, n[1] / ln, n[2] / ln};
}

/// The movement rules of each active vertex (see VertexFlag): kBoundary from its fan, then kFixed
/// for a whole group of copies if one of them cannot move freely (kSlides: allow_slides).
void classify_vertices(LocalMesh& m) {
  const auto nv = static_cast<std::uint32_t>(m.pos.size());
  tbb::parallel_for(tbb::blocked_range<std::uint32_t>(0, nv, 1024), [&](const auto& r) {
    for (std::uint32_t v = r.begin(); v != r.end(); ++v) {  // (each writes its own flags)
      if (!(m.flags[v] & kActive)) continue;
      std::uint32_t ends[2];
      if (fan_of(m, v, ends) != Fan::kClosed) m.flags[v] |= kBoundary | kFixed;
    }
  });
  link_twins(m);
  for (std::uint32_t v = 0; v < nv; ++v) {
    if (m.twin[v] == v) continue;
    bool stuck = false;
    for (auto w = m.twin[v];; w = m.twin[w]) {
      stuck = stuck || (m.flags[w] & (kBoundary | kFixed));
      if (w == v) break;
    }
    if (stuck) m.flags[v] |= kFixed;
  }
}

}  // namespace

void allow_slides(LocalMesh& m, const std::function<const Point3&(std::uint32_t)>& input,
                  const std::function<const Point3*(std::uint32_t)>& earlier) {
  m.slide_normal.assign(m.pos.size(), Point3{0, 0, 0});
  // The plane a boundary vertex may slide in (zero: none): the one an earlier round gave it (its
  // boundary neighbours may have changed since, by a boundary collapse), else its own now.
  const auto plane_of = [&](std::uint32_t v) -> Point3 {
    if (const Point3* n = earlier(v)) return *n;
    std::uint32_t ends[2];
    if (fan_of(m, v, ends) != Fan::kOpen) return {0, 0, 0};
    return slide_plane(input(v), input(ends[0]), input(ends[1]));
  };
  for (std::uint32_t v = 0; v < m.pos.size(); ++v)  // each boundary vertex's own plane
    if ((m.flags[v] & kActive) && (m.flags[v] & kBoundary)) m.slide_normal[v] = plane_of(v);
  for (std::uint32_t v = 0; v < m.pos.size(); ++v) {
    if (!(m.flags[v] & kActive) || !(m.flags[v] & kBoundary)) continue;
    // v's group of copies (v alone, mostly) slides if every boundary vertex in it slides in one
    // and the same plane; the lowest boundary vertex decides for the group.
    bool lowest = true;
    for (auto w = m.twin[v]; w != v; w = m.twin[w]) lowest = lowest && !(w < v && (m.flags[w] & kBoundary));
    if (!lowest) continue;
    const Point3 n = m.slide_normal[v];
    if (n[0] == 0 && n[1] == 0 && n[2] == 0) continue;
    bool one_plane = true;
    for (auto w = m.twin[v]; w != v && one_plane; w = m.twin[w])
      one_plane = !(m.flags[w] & kBoundary) || m.slide_normal[w] == n;
    if (!one_plane) continue;
    for (auto w = v;;) {  // the group moves as one, in that plane
      m.flags[w] = static_cast<std::uint8_t>(m.flags[w] & ~kFixed);
      if (m.flags[w] & kBoundary) m.flags[w] |= kSlides;
      w = m.twin[w];
      if (w == v) break;
    }
  }
}

LocalMesh build_region(const SurfaceMesh& in, const std::vector<std::uint32_t>& bad, int rings) {
  std::vector<std::uint8_t> level(in.points.size(), 0);
  for (const auto t : bad)
    for (const auto v : in.triangles[t]) level[v] = 1;
  const int top = 1 + std::clamp(rings, 0, 8);
  for (int r = 1; r < top; ++r)
    for (const auto t : triangles_touching(in, level, r, r))
      for (const auto v : in.triangles[t])
        if (level[v] == 0) level[v] = static_cast<std::uint8_t>(r + 1);
  add_copies(in, level, top);
  const auto region = triangles_touching(in, level, 1, top);
  for (const auto t : region)  // the region's border: in it, not active
    for (const auto v : in.triangles[t])
      if (level[v] == 0) level[v] = static_cast<std::uint8_t>(top + 1);
  LocalMesh m;
  for (std::uint32_t v = 0; v < level.size(); ++v)  // local ids in input order
    if (level[v] != 0) m.global.push_back(v);
  const std::size_t nv = m.global.size();
  // input -> local id, written (and read) only for the region's points: left uninitialised
  const std::unique_ptr<std::uint32_t[]> local(new std::uint32_t[in.points.size()]);
  m.pos.resize(nv);
  m.flags.assign(nv, 0);
  m.cell.assign(nv, -1);
  for (std::uint32_t i = 0; i < nv; ++i) {
    local[m.global[i]] = i;
    m.pos[i] = in.points[m.global[i]];
    if (level[m.global[i]] <= top) m.flags[i] = kActive;
  }
  m.tri.resize(region.size());
  m.slot = region;
  m.ref_normal.resize(region.size());
  m.alive.assign(region.size(), 1);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, region.size(), 1024), [&](const auto& r) {
    for (std::size_t t = r.begin(); t != r.end(); ++t) {
      const auto& g = in.triangles[region[t]];
      const Tri q{local[g[0]], local[g[1]], local[g[2]]};
      m.tri[t] = q;
      m.ref_normal[t] = shape(m.pos[q[0]], m.pos[q[1]], m.pos[q[2]]).normal;
    }
  });
  std::vector<std::uint32_t> degree(nv, 0);
  for (const Tri& q : m.tri)
    for (int k = 0; k < 3; ++k)
      if (k == 0 || (q[k] != q[0] && (k == 1 || q[k] != q[1]))) ++degree[q[k]];
  m.star.reset(degree, 4);
  for (std::uint32_t t = 0; t < m.tri.size(); ++t) {
    const Tri& q = m.tri[t];
    for (int k = 0; k < 3; ++k)
      if (k == 0 || (q[k] != q[0] && (k == 1 || q[k] != q[1]))) m.star.push(q[k], t);
  }
  m.pos0 = m.pos;
  m.changed_at.assign(nv, 0);
  m.failed_at.assign(nv, 0);
  classify_vertices(m);
  return m;
}

}  // namespace snapmc::mesher::improve_detail
