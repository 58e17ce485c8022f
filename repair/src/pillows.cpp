// remove_pillows: closed components made only of reverse-twin triangle pairs. See pillows.hpp.
//
// How it runs (tests/repair/reference_pillows.cpp is the straightforward method, a full vertex ->
// triangle table; the tests compare the two). Pillows are a few per cent of a surface, so only
// their neighbourhood is ever indexed:
//  - twins: a triangle's reverse twin has its smallest vertex, so triangles are bucketed by their
//    smallest vertex (one entry per triangle) and twins found inside a bucket;
//  - the edges of the twin triangles: a vertex -> triangle table of the twins' vertices only;
//  - components: union-find over the twins' edges with exactly two triangles, both twins;
//  - the output compacted in place (the mesh is taken by value: no copy when nothing goes).
// Buckets and tables are filled in parallel by counts, prefix sums and writes over chunks of
// triangles, so every list is in triangle order whatever the thread count (and the questions
// asked of them — how many triangles share these vertices, which one when there is exactly one —
// would not depend on the order anyway).
#include <snapmc/repair/pillows.hpp>

#include <algorithm>
#include <array>
#include <atomic>
#include <cassert>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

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

u32 find_root(std::vector<u32>& parent, u32 x) {
  while (parent[x] != x) {
    parent[x] = parent[parent[x]];
    x = parent[x];
  }
  return x;
}

bool proper(const Tri& t) { return t[0] != t[1] && t[1] != t[2] && t[0] != t[2]; }
bool has(const Tri& t, u32 v) { return t[0] == v || t[1] == v || t[2] == v; }
/// Does t use the edge a->b (in this direction)?
bool uses(const Tri& t, u32 a, u32 b) {
  for (int k = 0; k < 3; ++k)
    if (t[k] == a && t[(k + 1) % 3] == b) return true;
  return false;
}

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

/// Checks the indices; marks the points some triangle uses.
std::vector<std::uint8_t> validate(const SurfaceMesh& mesh) {
  const auto& T = mesh.triangles;
  const std::size_t nt = T.size(), np = mesh.points.size();
  if (nt > std::numeric_limits<u32>::max() / 3 || np > std::numeric_limits<u32>::max())
    throw std::invalid_argument("remove_pillows: mesh too large (32-bit indices)");
  std::vector<std::uint8_t> used(np, 0);
  const std::size_t bad = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, nt, 8192), nt,
      [&](const tbb::blocked_range<std::size_t>& r, std::size_t first_bad) {
        for (std::size_t t = r.begin(); t < r.end() && t < first_bad; ++t)
          for (u32 v : T[t]) {
            if (v >= np) return std::min(first_bad, t);
            std::atomic_ref<std::uint8_t>(used[v]).store(1, std::memory_order_relaxed);
          }
        return first_bad;
      },
      [](std::size_t a, std::size_t b) { return std::min(a, b); });
  if (bad < nt) {
    const u32 v = *std::find_if(T[bad].begin(), T[bad].end(), [&](u32 x) { return x >= np; });
    throw std::invalid_argument("remove_pillows: triangle " + std::to_string(bad) + " uses vertex " + std::to_string(v) +
                                " but the mesh has " + std::to_string(np) + " points");
  }
  return used;
}

/// Reverse twins: the only other triangle on the same three vertices, used the other way (kNone:
/// none). Such a triangle has the same smallest vertex.
std::vector<u32> reverse_twins(const Tris& T, std::size_t np) {
  const Lists by_min(T, np, [](const Tri& t, auto emit) {
    if (proper(t)) emit(std::min({t[0], t[1], t[2]}));
  });
  std::vector<u32> twin(T.size(), kNone);
  par(np, [&](std::size_t b, std::size_t e) {
    for (std::size_t m = b; m < e; ++m) {
      const u32* first = by_min.begin(static_cast<u32>(m));
      const u32* last = by_min.end(static_cast<u32>(m));
      if (last - first < 2) continue;
      for (const u32* p = first; p != last; ++p) {
        const Tri& t = T[*p];
        u32 found = kNone, same = 0;
        for (const u32* q = first; q != last; ++q) {
          if (q == p || !has(T[*q], t[0]) || !has(T[*q], t[1]) || !has(T[*q], t[2])) continue;
          ++same;
          if (uses(T[*q], t[1], t[0])) found = *q;
        }
        if (same == 1 && found != kNone) twin[*p] = found;
      }
    }
  });
  return twin;
}

/// Marks the triangles of the pillows (drop[t] = 1) and counts the pillows. D: the triangles with
/// a reverse twin, ascending. Components of twin triangles through edges with exactly two
/// triangles, both twins. An edge with one triangle or three or more, or shared with a triangle
/// that is no twin, attaches its component to something else: kept.
std::uint64_t mark_pillows(const Tris& T, std::size_t np, const std::vector<u32>& twin, const std::vector<u32>& D,
                           std::vector<std::uint8_t>& drop) {
  std::vector<std::uint8_t> near(np, 0);  // the twins' vertices: the only ones asked about
  for (u32 t : D)
    for (u32 v : T[t]) near[v] = 1;
  const Lists around(T, np, [&](const Tri& t, auto emit) {
    for (u32 v : t)
      if (near[v]) emit(v);  // a proper twin's vertices are distinct; an improper triangle's may repeat
  });
  // union-find over the twins, by their place in D (ascending)
  const auto rank = [&](u32 t) { return static_cast<u32>(std::lower_bound(D.begin(), D.end(), t) - D.begin()); };
  std::vector<u32> parent(D.size());
  std::iota(parent.begin(), parent.end(), u32{0});
  std::vector<std::uint8_t> attached(D.size(), 0);
  for (u32 i = 0; i < D.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      const u32 t = D[i], a = T[t][k], b = T[t][(k + 1) % 3];
      u32 n = 0, other = kNone;
      for (const u32* p = around.begin(a); p != around.end(a); ++p)
        if (*p != t && has(T[*p], b)) {  // (an improper triangle is listed, and counted, per corner)
          ++n;
          other = *p;
        }
      if (n != 1 || twin[other] == kNone) {
        attached[i] = 1;
      } else {
        const u32 x = find_root(parent, i), y = find_root(parent, rank(other));
        if (x != y) parent[std::max(x, y)] = std::min(x, y);
      }
    }
  std::vector<std::uint8_t> keep_root(D.size(), 0);
  for (u32 i = 0; i < D.size(); ++i)
    if (attached[i]) keep_root[find_root(parent, i)] = 1;
  std::uint64_t pillows = 0;
  for (u32 i = 0; i < D.size(); ++i) {
    const u32 r = find_root(parent, i);
    if (!keep_root[r]) {
      drop[D[i]] = 1;
      if (r == i) ++pillows;
    }
  }
  return pillows;
}

/// The mesh without the dropped triangles, compacted in place, order kept. Points no triangle
/// used in the input stay (they are the caller's business); points only the pillows used go.
void compact(SurfaceMesh& mesh, const std::vector<std::uint8_t>& used_before, const std::vector<u32>& twin,
             const std::vector<std::uint8_t>& drop, PillowRemoval& res) {
  auto& T = mesh.triangles;
  const std::size_t np = mesh.points.size();
  std::vector<std::uint8_t> used(np, 0);
  res.kept_triangles.reserve(T.size());
  res.kept_points.reserve(np);
  for (u32 t = 0; t < T.size(); ++t) {
    if (drop[t]) {
      ++res.triangles_removed;
      continue;
    }
    res.kept_triangles.push_back(t);
    for (u32 v : T[t]) used[v] = 1;
  }
  std::vector<u32> new_index(np, kNone);
  for (u32 v = 0; v < np; ++v)
    if (used[v] || !used_before[v]) {
      new_index[v] = static_cast<u32>(res.kept_points.size());
      res.kept_points.push_back(v);
    }
  res.points_removed = np - res.kept_points.size();
  const bool normals = mesh.normals.size() == np;
  for (std::size_t i = 0; i < res.kept_points.size(); ++i) {  // forward: i <= kept_points[i]
    mesh.points[i] = mesh.points[res.kept_points[i]];
    if (normals) mesh.normals[i] = mesh.normals[res.kept_points[i]];
  }
  mesh.points.resize(res.kept_points.size());
  if (normals) mesh.normals.resize(res.kept_points.size());
  for (std::size_t i = 0; i < res.kept_triangles.size(); ++i) {  // forward as well
    const u32 t = res.kept_triangles[i];
    res.duplicate_triangles_left += twin[t] != kNone;
    const Tri x = T[t];
    assert(new_index[x[0]] != kNone && new_index[x[1]] != kNone && new_index[x[2]] != kNone);
    T[i] = {new_index[x[0]], new_index[x[1]], new_index[x[2]]};
  }
  T.resize(res.kept_triangles.size());
}

}  // namespace

PillowRemoval remove_pillows(SurfaceMesh mesh) {
  const std::vector<std::uint8_t> used = validate(mesh);
  const auto& T = mesh.triangles;
  const std::size_t nt = T.size(), np = mesh.points.size();
  const std::vector<u32> twin = reverse_twins(T, np);
  std::vector<u32> D;  // triangles with a reverse twin
  for (u32 t = 0; t < nt; ++t)
    if (twin[t] != kNone) {
      assert(twin[twin[t]] == t);
      D.push_back(t);
    }
  PillowRemoval res;
  std::vector<std::uint8_t> drop(nt, 0);
  if (!D.empty()) res.pillows = mark_pillows(T, np, twin, D, drop);
  if (res.pillows == 0) {  // nothing to remove
    res.kept_triangles.resize(nt);
    std::iota(res.kept_triangles.begin(), res.kept_triangles.end(), u32{0});
    res.kept_points.resize(np);
    std::iota(res.kept_points.begin(), res.kept_points.end(), u32{0});
    res.duplicate_triangles_left = D.size();
    res.mesh = std::move(mesh);
    return res;
  }
  compact(mesh, used, twin, drop, res);
  res.mesh = std::move(mesh);
  return res;
}

}  // namespace snapmc::repair
