// remove_pillows: closed components made only of reverse-twin triangle pairs. See pillows.hpp.
//
// How it runs (tests/repair/reference_pillows.cpp is the straightforward method, a full vertex ->
// triangle table with a union-find over the components; the tests compare the two). A pillow is
// always one pair: a triangle's reverse twin uses all three of its edges, so where each edge has
// exactly two triangles those two are the whole component. Pillows are a few per cent of a
// surface, so only their neighbourhood is ever indexed:
//  - twins: a triangle's reverse twin has its smallest vertex, so triangles are bucketed by their
//    smallest vertex (one entry per triangle) and twins found inside a bucket;
//  - a pair is kept if any other triangle uses one of its edges: one pass over the triangles,
//    asking only those with two of the pairs' vertices;
//  - the output compacted in place (the mesh is taken by value: no copy when nothing goes), by
//    counts, prefix sums and writes over blocks.
// Buckets are filled in parallel by counts, prefix sums and writes over chunks of triangles, so
// every list is in triangle order whatever the thread count (and the questions asked of them
// would not depend on the order anyway).
#include <snapmc/repair/pillows.hpp>

#include <algorithm>
#include <array>
#include <atomic>
#include <cassert>
#include <functional>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

#include <snapmc/core/threads.hpp>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/task_arena.h>

namespace snapmc::repair {
namespace {

using u32 = std::uint32_t;
constexpr u32 kNone = std::numeric_limits<u32>::max();
using Tri = std::array<u32, 3>;
using Tris = std::vector<Tri>;

/// fn(begin, end) over [0, n) in parallel chunks.
template <class F>
void par(std::size_t n, F&& fn, std::size_t grain = 8192) {
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, grain),
                    [&](const tbb::blocked_range<std::size_t>& r) { fn(r.begin(), r.end()); });
}

bool proper(const Tri& t) { return t[0] != t[1] && t[1] != t[2] && t[0] != t[2]; }
bool has(const Tri& t, u32 v) { return t[0] == v || t[1] == v || t[2] == v; }
/// Lists of triangles by key (CSR): list k is items[first[k], first[k + 1]), ascending.
/// `keys(t, emit)` calls emit(k) for each key of triangle t (each key of a triangle at most once).
/// Counts, prefix sums, writes: each chunk of triangles counts into its own row of cursors, so
/// nothing is shared while counting or filling (atomic increments cost more than the pass).
struct Lists {
  std::vector<u32> first, items;
  template <class Keys>
  Lists(const Tris& T, std::size_t nkeys, Keys&& keys) : first(nkeys + 1, 0) {
    const std::size_t nt = T.size();
    const std::size_t chunks =  // at most 8 rows of cursors (memory: chunks × keys)
        std::clamp<std::size_t>(nt / 65536, 1, std::min<std::size_t>(8, tbb::this_task_arena::max_concurrency()));
    const std::size_t len = (nt + chunks - 1) / chunks;
    std::vector<u32> cursor(chunks * nkeys, 0);  // row ch: chunk ch's count, then its next slot
    tbb::parallel_for(std::size_t{0}, chunks, [&](std::size_t ch) {
      u32* c = cursor.data() + ch * nkeys;
      for (std::size_t t = ch * len; t < std::min(nt, (ch + 1) * len); ++t) keys(T[t], [&](u32 k) { ++c[k]; });
    });
    u32 next = 0;
    for (std::size_t k = 0; k < nkeys; ++k) {
      first[k] = next;
      for (std::size_t ch = 0; ch < chunks; ++ch) {
        const u32 n = cursor[ch * nkeys + k];
        cursor[ch * nkeys + k] = next;
        next += n;
      }
    }
    first[nkeys] = next;
    items.resize(next);
    tbb::parallel_for(std::size_t{0}, chunks, [&](std::size_t ch) {
      u32* c = cursor.data() + ch * nkeys;
      for (std::size_t t = ch * len; t < std::min(nt, (ch + 1) * len); ++t)
        keys(T[t], [&](u32 k) { items[c[k]++] = static_cast<u32>(t); });
    });
  }
  [[nodiscard]] const u32* begin(u32 k) const { return items.data() + first[k]; }
  [[nodiscard]] const u32* end(u32 k) const { return items.data() + first[k + 1]; }
};

/// Checks the indices.
void validate(const SurfaceMesh& mesh) {
  const auto& T = mesh.triangles;
  const std::size_t nt = T.size(), np = mesh.points.size();
  if (nt > std::numeric_limits<u32>::max() / 3 || np > std::numeric_limits<u32>::max())
    throw std::invalid_argument("remove_pillows: mesh too large (32-bit indices)");
  const std::size_t bad = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, nt, 8192), nt,
      [&](const tbb::blocked_range<std::size_t>& r, std::size_t first_bad) {
        for (std::size_t t = r.begin(); t < r.end() && t < first_bad; ++t)
          if (T[t][0] >= np || T[t][1] >= np || T[t][2] >= np) return std::min(first_bad, t);
        return first_bad;
      },
      [](std::size_t a, std::size_t b) { return std::min(a, b); });
  if (bad < nt) {
    const u32 v = *std::find_if(T[bad].begin(), T[bad].end(), [&](u32 x) { return x >= np; });
    throw std::invalid_argument("remove_pillows: triangle " + std::to_string(bad) + " uses vertex " + std::to_string(v) +
                                " but the mesh has " + std::to_string(np) + " points");
  }
}

/// t's two other vertices in its cyclic order from its smallest one, packed: the triangles on the
/// same three vertices have this key (same orientation) or its halves exchanged (the other).
std::uint64_t from_min(const Tri& t) {
  const int m = t[0] < t[1] ? (t[0] < t[2] ? 0 : 2) : (t[1] < t[2] ? 1 : 2);
  return (std::uint64_t{t[(m + 1) % 3]} << 32) | t[(m + 2) % 3];
}

std::uint64_t exchanged(std::uint64_t k) { return (k << 32) | (k >> 32); }

/// Reverse twins: the only other triangle on the same three vertices, used the other way (kNone:
/// none). Such a triangle has the same smallest vertex.
std::vector<u32> reverse_twins(const Tris& T, std::size_t np) {
  const Lists by_min(T, np, [](const Tri& t, auto emit) {
    if (proper(t)) emit(std::min({t[0], t[1], t[2]}));
  });
  std::vector<u32> twin(T.size(), kNone);
  par(np, [&](std::size_t b, std::size_t e) {
    std::vector<std::uint64_t> key;
    for (std::size_t m = b; m < e; ++m) {
      const u32* first = by_min.begin(static_cast<u32>(m));
      const std::size_t k = static_cast<std::size_t>(by_min.end(static_cast<u32>(m)) - first);
      if (k < 2) continue;
      key.resize(k);
      for (std::size_t i = 0; i < k; ++i) key[i] = from_min(T[first[i]]);
      for (std::size_t i = 0; i < k; ++i) {
        const std::uint64_t other_way = exchanged(key[i]);
        u32 found = kNone, same = 0;
        for (std::size_t j = 0; j < k; ++j) {
          if (j == i || (key[j] != key[i] && key[j] != other_way)) continue;
          ++same;
          if (key[j] == other_way) found = first[j];
        }
        if (same == 1 && found != kNone) twin[first[i]] = found;
      }
    }
  });
  return twin;
}

/// Marks the triangles of the pillows (drop[t] = 1) and the points only they use (gone[v] = 1),
/// and counts the pillows. pairs: each triangle with a reverse twin, the smaller of the two,
/// ascending. A pair is kept if a triangle other than the two uses two of its vertices (one of
/// its edges, the pair's edges then having three or more triangles, or a degenerate one).
std::uint64_t mark_pillows(const Tris& T, std::size_t np, const std::vector<u32>& twin, const std::vector<u32>& pairs,
                           std::vector<std::uint8_t>& drop, std::vector<std::uint8_t>& gone) {
  // (vertex, pair) for the three vertices of every pair, by vertex
  std::vector<std::pair<u32, u32>> at;
  at.reserve(3 * pairs.size());
  std::vector<std::uint8_t> near(np, 0), elsewhere(np, 0);  // elsewhere: used by a triangle of no pair
  for (u32 i = 0; i < pairs.size(); ++i)
    for (u32 v : T[pairs[i]]) {
      at.emplace_back(v, i);
      near[v] = 1;
    }
  std::sort(at.begin(), at.end());
  std::vector<std::uint8_t> kept(pairs.size(), 0);
  const auto set = [](std::uint8_t& flag) { std::atomic_ref<std::uint8_t>(flag).store(1, std::memory_order_relaxed); };
  // q attaches every pair with both ends of its edge a-b, unless q is one of its two triangles
  const auto attach = [&](u32 q, u32 a, u32 b) {
    auto it = std::lower_bound(at.begin(), at.end(), std::pair<u32, u32>{a, 0});
    for (; it != at.end() && it->first == a; ++it) {
      const u32 t = pairs[it->second];
      if (q != t && q != twin[t] && has(T[t], b)) set(kept[it->second]);
    }
  };
  par(T.size(), [&](std::size_t b, std::size_t e) {
    for (std::size_t q = b; q < e; ++q) {
      const Tri& x = T[q];
      const int n = near[x[0]] + near[x[1]] + near[x[2]];
      if (n == 0) continue;
      if (twin[q] == kNone)
        for (u32 v : x)
          if (near[v]) set(elsewhere[v]);
      if (n < 2) continue;
      for (int k = 0; k < 3; ++k) {
        const u32 a = x[k], c = x[(k + 1) % 3];
        if (a != c && near[a] && near[c]) attach(static_cast<u32>(q), a, c);
      }
    }
  });
  std::uint64_t pillows = 0;
  for (u32 i = 0; i < pairs.size(); ++i)
    if (kept[i]) {
      for (u32 v : T[pairs[i]]) elsewhere[v] = 1;
    } else {
      drop[pairs[i]] = drop[twin[pairs[i]]] = 1;
      ++pillows;
    }
  for (u32 i = 0; i < pairs.size(); ++i)
    if (!kept[i])
      for (u32 v : T[pairs[i]]) gone[v] = !elsewhere[v];
  return pillows;
}

/// The mesh without the dropped triangles and the points gone with them, compacted in place,
/// order kept (the kept lists by parallel_select).
void compact(SurfaceMesh& mesh, const std::vector<std::uint8_t>& gone, const std::vector<u32>& twin,
             const std::vector<std::uint8_t>& drop, PillowRemoval& res) {
  auto& T = mesh.triangles;
  const std::size_t nt = T.size(), np = mesh.points.size();
  res.kept_triangles = parallel_select(nt, [&](std::size_t t) { return !drop[t]; });
  res.triangles_removed = nt - res.kept_triangles.size();
  res.kept_points = parallel_select(np, [&](std::size_t v) { return !gone[v]; });
  res.points_removed = np - res.kept_points.size();
  std::vector<u32> new_index(np, kNone);
  par(res.kept_points.size(), [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) new_index[res.kept_points[i]] = static_cast<u32>(i);
  });
  // The moves, in place, stay sequential (a block's items can land where an earlier block's are
  // still to be read); the lists above and the renumbering below are parallel.
  const bool normals = mesh.normals.size() == np;
  for (std::size_t i = 0; i < res.kept_points.size(); ++i) {  // forward: i <= kept_points[i]
    mesh.points[i] = mesh.points[res.kept_points[i]];
    if (normals) mesh.normals[i] = mesh.normals[res.kept_points[i]];
  }
  mesh.points.resize(res.kept_points.size());
  if (normals) mesh.normals.resize(res.kept_points.size());
  res.duplicate_triangles_left = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, res.kept_triangles.size(), 8192), std::uint64_t{0},
      [&](const tbb::blocked_range<std::size_t>& r, std::uint64_t n) {
        for (std::size_t i = r.begin(); i != r.end(); ++i) n += twin[res.kept_triangles[i]] != kNone;
        return n;
      },
      std::plus<>());
  for (std::size_t i = 0; i < res.kept_triangles.size(); ++i) T[i] = T[res.kept_triangles[i]];  // forward as well
  T.resize(res.kept_triangles.size());
  par(T.size(), [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      Tri& x = T[i];
      assert(new_index[x[0]] != kNone && new_index[x[1]] != kNone && new_index[x[2]] != kNone);
      x = {new_index[x[0]], new_index[x[1]], new_index[x[2]]};
    }
  });
}

}  // namespace

PillowRemoval remove_pillows(SurfaceMesh mesh) {
  validate(mesh);
  const auto& T = mesh.triangles;
  const std::size_t nt = T.size(), np = mesh.points.size();
  const std::vector<u32> twin = reverse_twins(T, np);
  std::vector<u32> pairs;  // the smaller triangle of each reverse-twin pair
  std::uint64_t twins = 0;
  for (u32 t = 0; t < nt; ++t)
    if (twin[t] != kNone) {
      assert(twin[twin[t]] == t);
      ++twins;
      if (t < twin[t]) pairs.push_back(t);
    }
  PillowRemoval res;
  std::vector<std::uint8_t> drop(nt, 0), gone(np, 0);
  if (!pairs.empty()) res.pillows = mark_pillows(T, np, twin, pairs, drop, gone);
  if (res.pillows == 0) {  // nothing to remove
    res.kept_triangles.resize(nt);
    std::iota(res.kept_triangles.begin(), res.kept_triangles.end(), u32{0});
    res.kept_points.resize(np);
    std::iota(res.kept_points.begin(), res.kept_points.end(), u32{0});
    res.duplicate_triangles_left = twins;
    res.mesh = std::move(mesh);
    return res;
  }
  compact(mesh, gone, twin, drop, res);
  res.mesh = std::move(mesh);
  return res;
}

}  // namespace snapmc::repair
