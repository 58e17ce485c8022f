// make_manifold: pair triangles around every over-used edge by exact angular order, then split
// vertices into fans. See manifold.hpp for the rule.
//
// How it runs. The output is exactly that of the straightforward method (sort all half-edges,
// union-find over all corners, renumber, re-sort all output half-edges to check, and repeat the
// whole thing after every change), but the whole mesh is only touched a few times:
//  - a vertex → corner table (CSR, built in parallel, every list in corner order) replaces the
//    global half-edge sort: the edges at a vertex are found in its own list;
//  - phase A, per vertex in parallel: the common vertex (every edge at it has exactly two
//    triangles in opposite directions, chaining all its corners into one cycle) is recognised by
//    a branch-free test and has one fan. Any other vertex groups its half-edges by edge, records
//    its "special" edges (≥ 3 triangles, or 2 in the same direction; found at the smaller end)
//    and, unless one of them is unglued (≥ 3), computes its fans by a local union-find;
//  - the unglued edges are sorted and matched (parallel); phase B computes the fans of the
//    vertices that waited for that, from the half-edges phase A kept;
//  - numbering: the fan holding a vertex's smallest corner keeps the index, every other fan is
//    appended in order of its smallest corner, exactly as a scan over all corners numbers them.
//    Only split vertices take part;
//  - the check of step 4: an output edge's triangles all come from one input edge, and only a
//    special edge can yield a bad output edge, so only those are checked — after the first
//    round only those that were bad or touch a vertex whose fans were redone (an edge's grouping
//    depends only on the fans at its two ends). After a change only the fans of the vertices of
//    changed edges (and of detached corners) are redone.
// Everything parallel writes disjoint slots or is combined in a fixed order, so the output does
// not depend on the thread count.
#include <snapmc/repair/manifold.hpp>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/task_arena.h>

#include "manifold/exact.hpp"
#include <snapmc/core/huge_pages.hpp>

namespace snapmc::repair {
namespace {

using memory::advise_huge;
using memory::Buffer;
using detail::orient3d;
using detail::same_half_plane;

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();

// A triangle around an unglued edge.
struct Item {
  std::uint32_t t;
  std::uint32_t w;     // third vertex
  bool forward;        // uses the edge from the smaller to the larger index
  std::uint8_t half;   // 0: angle in [0, pi), 1: [pi, 2pi) from the reference triangle
};

enum class EdgeState : std::uint8_t { Determined, Ambiguous, Inconsistent };

using Pair = std::pair<std::uint32_t, std::uint32_t>;  // (forward t, backward t)

// One edge with ≥ 3 triangles. Its items, group ends and pairs live in flat arrays at [off, off+k).
struct Work {
  std::uint32_t u = 0, v = 0;
  std::uint32_t off = 0, k = 0;
  std::uint32_t ngroups = 0, npairs = 0;
  EdgeState state = EdgeState::Determined;
  bool flipped = false;
};

// An edge that step 4 must check: ≥ 3 triangles (work != kNone) or 2 in the same direction.
// Its half-edges, in corner order, are special_h[off, off+k).
struct Special {
  std::uint32_t u, v, off, k, work;
};

struct Flat {
  std::vector<Item> items;
  std::vector<std::uint32_t> group_end;  // end index (relative) of each group of coincident triangles
  std::vector<Pair> pairs;
  Item* it(const Work& w) { return items.data() + w.off; }
  std::uint32_t* ge(const Work& w) { return group_end.data() + w.off; }
  Pair* pr(const Work& w) { return pairs.data() + w.off; }
};

// Per-thread scratch, reused: no heap allocation per edge or per vertex on the hot path.
struct Entry {
  std::uint32_t w;  // the other vertex of the edge
  std::uint32_t h;  // the half-edge
  std::uint32_t i;  // index of the corner in the vertex's corner list
};

struct Scratch {
  std::vector<Item> f, b;
  std::vector<int> nf, nb, incoming;
  std::vector<std::uint8_t> used;
  std::vector<std::size_t> stack;
  std::vector<std::uint32_t> root;
  std::vector<Entry> ent;
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed;  // (output edge, half-edge)
};

Scratch& scratch() {
  static thread_local Scratch s;
  return s;
}

// Orders the triangles of one group alternately, starting with the given direction.
void order_group(Item* first, Item* last, bool forward_first) {
  Scratch& s = scratch();
  auto& f = s.f;
  auto& b = s.b;
  f.clear();
  b.clear();
  for (Item* it = first; it != last; ++it) (it->forward ? f : b).push_back(*it);
  auto by_t = [](const Item& x, const Item& y) { return x.t < y.t; };
  std::sort(f.begin(), f.end(), by_t);
  std::sort(b.begin(), b.end(), by_t);
  std::size_t i = 0, j = 0;
  bool want_f = forward_first;
  Item* out = first;
  while (i < f.size() || j < b.size()) {
    if ((want_f && i < f.size()) || j >= b.size())
      *out++ = f[i++];
    else
      *out++ = b[j++];
    want_f = !want_f;
  }
}

void order_groups(Work& ew, Flat& fl, bool forward_first) {
  Item* items = fl.it(ew);
  const std::uint32_t* ge = fl.ge(ew);
  for (std::uint32_t g = 0, s = 0; g < ew.ngroups; s = ge[g++]) order_group(items + s, items + ge[g], forward_first);
}

// Sorts the triangles around the edge and decides the order inside coincident groups when the
// neighbouring groups tell the sector labels.
void sort_edge(Work& ew, Flat& fl, const std::vector<Point3>& P) {
  const Point3& U = P[ew.u];
  const Point3& V = P[ew.v];
  Item* items = fl.it(ew);
  Item* items_end = items + ew.k;
  std::uint32_t* ge = fl.ge(ew);
  std::sort(items, items_end, [](const Item& x, const Item& y) { return x.t < y.t; });
  const std::uint32_t ref = items[0].w;
  for (Item* it = items; it != items_end; ++it) {
    if (it->w == ref || P[it->w] == P[ref]) {
      it->half = 0;
      continue;
    }
    const int o = orient3d(U, V, P[ref], P[it->w]);
    if (o > 0)
      it->half = 0;
    else if (o < 0)
      it->half = 1;
    else
      it->half = same_half_plane(U, V, P[ref], P[it->w]) ? 0 : 1;
  }
  // exact angle comparison; 0 = same angle
  auto cmp = [&](const Item& x, const Item& y) -> int {
    if (x.half != y.half) return x.half < y.half ? -1 : 1;
    if (x.w == y.w || P[x.w] == P[y.w]) return 0;
    const int o = orient3d(U, V, P[x.w], P[y.w]);
    return o > 0 ? -1 : (o < 0 ? 1 : 0);
  };
  std::stable_sort(items, items_end, [&](const Item& x, const Item& y) { return cmp(x, y) < 0; });
  std::uint32_t ng = 0;
  for (std::uint32_t i = 1; i <= ew.k; ++i)
    if (i == ew.k || cmp(items[i - 1], items[i]) != 0) ge[ng++] = i;
  ew.ngroups = ng;

  // Sector labels: a forward triangle goes (counter-clockwise) from its back (positive) side to
  // its front; a backward one the other way. Find a group that fixes the label before it.
  Scratch& sc = scratch();
  auto& nf = sc.nf;
  auto& nb = sc.nb;
  nf.assign(ng, 0);
  nb.assign(ng, 0);
  for (std::uint32_t g = 0, s = 0; g < ng; s = ge[g++])
    for (std::uint32_t i = s; i < ge[g]; ++i) (items[i].forward ? nf[g] : nb[g])++;
  std::size_t gstar = ng;
  for (std::size_t g = 0; g < ng; ++g)
    if (nf[g] != nb[g]) {
      gstar = g;
      break;
    }
  if (gstar == ng) {
    ew.state = EdgeState::Ambiguous;
    return;
  }
  auto& incoming = sc.incoming;  // +1 positive, -1 negative
  incoming.assign(ng, 0);
  bool ok = true;
  int label = nf[gstar] > nb[gstar] ? 1 : -1;
  for (std::size_t s = 0; s < ng && ok; ++s) {
    const std::size_t g = (gstar + s) % ng;
    incoming[g] = label;
    const int d = nf[g] - nb[g];
    if (d == 0) continue;
    if (d == 1 && label == 1)
      label = -1;
    else if (d == -1 && label == -1)
      label = 1;
    else
      ok = false;
  }
  if (!ok || label != incoming[gstar]) {
    ew.state = EdgeState::Inconsistent;
    order_groups(ew, fl, false);
    return;
  }
  ew.state = EdgeState::Determined;
  for (std::uint32_t g = 0, s = 0; g < ng; s = ge[g++]) order_group(items + s, items + ge[g], incoming[g] > 0);
}

// Non-crossing matching around the edge: each forward triangle takes the nearest unmatched
// backward triangle on its clockwise (back) side.
void match_edge(Work& ew, Flat& fl) {
  const std::size_t k = ew.k;
  const Item* items = fl.it(ew);
  Pair* pairs = fl.pr(ew);
  Scratch& sc = scratch();
  auto& used = sc.used;
  auto& stack = sc.stack;
  used.assign(k, 0);
  stack.clear();
  ew.npairs = 0;
  for (std::size_t step = 0; step < 2 * k; ++step) {
    const std::size_t i = step % k;
    if (used[i]) continue;
    if (!items[i].forward) {
      // Second time round, an unmatched backward triangle is again the nearest one behind the
      // following forward triangles: move it to the top.
      if (step >= k) stack.erase(std::remove(stack.begin(), stack.end(), i), stack.end());
      stack.push_back(i);
    } else if (!stack.empty()) {
      const std::size_t b = stack.back();
      stack.pop_back();
      used[i] = used[b] = 1;
      pairs[ew.npairs++] = {items[i].t, items[b].t};
    }
  }
}

// The half-edges [first, last) use one output edge but come from two or more pairs of the input
// edge `ew`: both ends of those pairs fell into the same fans, so the output would use the edge
// twice (a multi-edge of the glued surface). Exchanging the partners of two such pairs
// (f1,b1),(f2,b2) -> (f1,b2),(f2,b1) keeps every triangle paired, hence opens nothing, and
// splits the fan at each end of the edge in two: in the fan around either end the two pairs are
// two links of one cycle or path, and the exchange closes the part between them on itself. Fans
// only ever get finer, so no other edge becomes bad and repeating this ends. Among the
// candidates the exchange that keeps the matching non-crossing in angular order is preferred.
bool swap_pairs(Work& ew, Flat& fl, const std::uint32_t* first, const std::uint32_t* last) {
  const Item* items = fl.it(ew);
  Pair* pairs = fl.pr(ew);
  auto in_set = [&](std::uint32_t t) {
    for (const std::uint32_t* h = first; h != last; ++h)
      if (*h / 3 == t) return true;
    return false;
  };
  std::vector<std::size_t> cand;  // pairs of ew with both triangles on this output edge (rare path)
  for (std::size_t p = 0; p < ew.npairs; ++p)
    if (in_set(pairs[p].first) && in_set(pairs[p].second)) cand.push_back(p);
  if (cand.size() < 2) return false;
  auto pos = [&](std::uint32_t t) -> std::size_t {
    for (std::size_t i = 0; i < ew.k; ++i)
      if (items[i].t == t) return i;
    return ew.k;
  };
  // chords (a,b) and (c,d) between distinct positions on the circle cross when exactly one of
  // c, d lies strictly between a and b
  auto crosses = [](std::size_t a, std::size_t b, std::size_t c, std::size_t d) {
    if (a > b) std::swap(a, b);
    const bool ci = a < c && c < b, di = a < d && d < b;
    return ci != di;
  };
  auto crossing_free = [&](std::size_t p, std::size_t q) {
    const std::size_t fp = pos(pairs[p].first), bq = pos(pairs[q].second);
    const std::size_t fq = pos(pairs[q].first), bp = pos(pairs[p].second);
    if (crosses(fp, bq, fq, bp)) return false;
    for (std::size_t r = 0; r < ew.npairs; ++r) {
      if (r == p || r == q) continue;
      const std::size_t a = pos(pairs[r].first), b = pos(pairs[r].second);
      if (crosses(fp, bq, a, b) || crosses(fq, bp, a, b)) return false;
    }
    return true;
  };
  std::size_t bp = cand[0], bq = cand[1];
  bool found = false;
  for (std::size_t x = 0; x < cand.size() && !found; ++x)
    for (std::size_t y = x + 1; y < cand.size() && !found; ++y)
      if (crossing_free(cand[x], cand[y])) {
        bp = cand[x];
        bq = cand[y];
        found = true;
      }
  std::swap(pairs[bp].second, pairs[bq].second);
  return true;
}

std::uint64_t pair_key(std::uint32_t a, std::uint32_t b) {
  return (std::uint64_t{std::min(a, b)} << 32) | std::max(a, b);
}

// The corners around a vertex, corner i leaving to na[i] and entered from nb[i] (arrays padded
// to W with values that match nothing). next(i) = the first corner entered from na[i]. When next
// is one cycle through all d corners, every corner is some next(i), so every nb value occurs once
// (a later duplicate could never be a first match), next is a bijection with na[i] = nb[next(i)],
// hence the na are distinct too: every edge at the vertex has exactly one triangle each way, and
// they chain all corners into one fan.
template <int W>
bool single_cycle(const std::uint32_t* na, const std::uint32_t* nb, std::uint32_t d) {
  std::uint8_t next[W];
#if defined(__SSE2__)
  __m128i B[W / 4];
  for (int q = 0; q < W / 4; ++q) B[q] = _mm_loadu_si128(reinterpret_cast<const __m128i*>(nb + 4 * q));
#endif
  for (std::uint32_t i = 0; i < d; ++i) {
    unsigned mb = 0;
#if defined(__SSE2__)
    const __m128i a = _mm_set1_epi32(static_cast<int>(na[i]));
    for (int q = 0; q < W / 4; ++q)
      mb |= static_cast<unsigned>(_mm_movemask_ps(_mm_castsi128_ps(_mm_cmpeq_epi32(a, B[q])))) << (4 * q);
#else
    for (int k = 0; k < W; ++k) mb |= unsigned{nb[k] == na[i]} << k;
#endif
    if (mb == 0) return false;
    next[i] = static_cast<std::uint8_t>(std::countr_zero(mb));
  }
  std::uint32_t cur = 0;
  for (std::uint32_t step = 1; step < d; ++step) {
    cur = next[cur];
    if (cur == 0) return false;
  }
  return next[cur] == 0;
}

// Exclusive prefix sum of a[0, n) in place, in parallel (two passes over blocks); returns the total.
std::uint32_t exclusive_scan(std::uint32_t* a, std::size_t n) {
  const std::size_t block = 1 << 16;
  const std::size_t nb = (n + block - 1) / block;
  std::vector<std::uint32_t> sums(nb + 1, 0);
  tbb::parallel_for(std::size_t{0}, nb, [&](std::size_t b) {
    std::uint32_t s = 0;
    for (std::size_t i = b * block, e = std::min(n, i + block); i < e; ++i) s += a[i];
    sums[b + 1] = s;
  });
  for (std::size_t b = 0; b < nb; ++b) sums[b + 1] += sums[b];
  tbb::parallel_for(std::size_t{0}, nb, [&](std::size_t b) {
    std::uint32_t s = sums[b];
    for (std::size_t i = b * block, e = std::min(n, i + block); i < e; ++i) {
      const std::uint32_t x = a[i];
      a[i] = s;
      s += x;
    }
  });
  return sums[nb];
}


}  // namespace

ManifoldResult make_manifold(const SurfaceMesh& in, const ManifoldOptions& options) {
  const auto& P = in.points;
  const auto& T = in.triangles;
  const std::size_t np = P.size(), nt = T.size();
  if (np > std::numeric_limits<std::uint32_t>::max() / 2 || 3 * nt > std::numeric_limits<std::uint32_t>::max())
    throw std::invalid_argument("make_manifold: mesh too large (32-bit indices)");
  if (!std::isfinite(options.separate) || options.separate < 0)
    throw std::invalid_argument("make_manifold: separate must be a finite distance >= 0");
  const std::size_t nc = 3 * nt;
  const std::size_t grain = 4096;

  // ---- vertex → corner table (CSR; every list in corner order). Triangles are cut into chunks;
  // each chunk counts its own corners per vertex, so the fill needs no atomics. The counting pass
  // also validates the indices and counts degenerate triangles.
  const std::size_t nchunks =
      nt < 65536 ? 1
                 : std::clamp<std::size_t>(static_cast<std::size_t>(tbb::this_task_arena::max_concurrency()), 1, 8);
  const std::size_t chunk_len = (nt + nchunks - 1) / nchunks;
  Buffer<std::uint32_t> cursor(nchunks * np);  // [chunk][vertex]
  std::vector<std::uint8_t> chunk_bad(nchunks, 0);
  std::vector<std::uint64_t> chunk_degenerate(nchunks, 0);
  tbb::parallel_for(std::size_t{0}, nchunks, [&](std::size_t ch) {
    std::uint32_t* cnt = cursor.data() + ch * np;
    std::fill(cnt, cnt + np, 0u);
    bool bad = false;
    std::uint64_t deg = 0;
    for (std::size_t t = ch * chunk_len, e = std::min(nt, t + chunk_len); t < e; ++t) {
      const auto& x = T[t];
      if (x[0] >= np || x[1] >= np || x[2] >= np) {
        bad = true;
        break;
      }
      deg += x[0] == x[1] || x[1] == x[2] || x[0] == x[2];
      ++cnt[x[0]];
      ++cnt[x[1]];
      ++cnt[x[2]];
    }
    chunk_bad[ch] = bad;
    chunk_degenerate[ch] = deg;
  });
  if (std::find(chunk_bad.begin(), chunk_bad.end(), 1) != chunk_bad.end())
    for (std::size_t t = 0; t < nt; ++t)
      for (auto v : T[t])
        if (v >= np)
          throw std::invalid_argument("make_manifold: triangle " + std::to_string(t) + " uses vertex " +
                                      std::to_string(v) + " but the mesh has " + std::to_string(np) + " points");
  ManifoldResult res;
  for (auto d : chunk_degenerate) res.degenerate_triangles += d;
  Buffer<std::uint32_t> voff(np + 1);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, np, grain), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t v = r.begin(); v != r.end(); ++v) {
      std::uint32_t s = 0;
      for (std::size_t ch = 0; ch < nchunks; ++ch) s += cursor[ch * np + v];
      voff[v] = s;
    }
  });
  voff[np] = 0;
  exclusive_scan(voff.data(), np + 1);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, np, grain), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t v = r.begin(); v != r.end(); ++v) {
      std::uint32_t s = voff[v];
      for (std::size_t ch = 0; ch < nchunks; ++ch) {
        const std::uint32_t c = cursor[ch * np + v];
        cursor[ch * np + v] = s;
        s += c;
      }
    }
  });
  Buffer<std::uint32_t> vc(nc);
  tbb::parallel_for(std::size_t{0}, nchunks, [&](std::size_t ch) {
    std::uint32_t* cur = cursor.data() + ch * np;
    for (std::size_t t = ch * chunk_len, e = std::min(nt, t + chunk_len); t < e; ++t) {
      const auto c = static_cast<std::uint32_t>(3 * t);
      vc[cur[T[t][0]]++] = c;
      vc[cur[T[t][1]]++] = c + 1;
      vc[cur[T[t][2]]++] = c + 2;
    }
  });
  cursor.reset(0);

  auto vertex_of = [&](std::uint32_t c) { return T[c / 3][c % 3]; };
  std::vector<Work> work;  // sorted by (u, v)
  Flat fl;
  std::vector<std::uint8_t> cut;  // detached corners; allocated on the first detach
  auto is_cut = [&](std::uint32_t c) { return !cut.empty() && cut[c] != 0; };
  auto find_work = [&](std::uint32_t a, std::uint32_t b) -> const Work* {
    const std::uint32_t u = std::min(a, b), v = std::max(a, b);
    auto it = std::lower_bound(work.begin(), work.end(), std::make_pair(u, v),
                               [](const Work& w, const std::pair<std::uint32_t, std::uint32_t>& k) {
                                 return w.u != k.first ? w.u < k.first : w.v < k.second;
                               });
    return it != work.end() && it->u == u && it->v == v ? &*it : nullptr;
  };

  struct SpecRec {
    std::uint32_t u, v, off, k;
  };
  struct SplitRec {
    std::uint32_t v, off;  // the roots of its corners are roots[off, off + degree)
  };
  struct Local {
    std::vector<SpecRec> recs;
    std::vector<std::uint32_t> hs;
    std::vector<SplitRec> split;
    std::vector<std::uint32_t> roots;
    std::vector<std::uint32_t> pending;    // vertices waiting for the pairing, with their
    std::vector<std::uint32_t> pend_eoff;  // gathered half-edges (pend_ent) and corner lists (pend_L)
    std::vector<std::uint32_t> pend_loff;
    std::vector<Entry> pend_ent;
    std::vector<std::uint32_t> pend_L;
  };

  auto gather = [&](std::uint32_t v, std::vector<Entry>& ent) {
    const std::uint32_t b = voff[v], d = voff[v + 1] - b;
    const std::uint32_t* L = vc.data() + b;
    ent.clear();
    for (std::uint32_t i = 0; i < d; ++i) {
      const std::uint32_t c = L[i], t = c / 3, j = c % 3;
      const auto& x = T[t];
      if (x[0] == x[1] || x[1] == x[2] || x[0] == x[2]) continue;  // degenerate: a fan of its own
      const std::uint32_t h_in = 3 * t + (j + 2) % 3;
      ent.push_back({x[(j + 1) % 3], c, i});
      ent.push_back({x[(j + 2) % 3], h_in, i});
    }
    std::sort(ent.begin(), ent.end(), [](const Entry& x, const Entry& y) { return x.w != y.w ? x.w < y.w : x.h < y.h; });
  };
  // The fans from the gathered half-edges at v (ent, sorted) and its corner list L[0, d).
  auto fans_from = [&](std::uint32_t v, const Entry* ent, std::size_t ne, const std::uint32_t* L, std::uint32_t d,
                       Scratch& s, Local* rec, bool use_work) -> std::uint32_t {
    auto& root = s.root;
    root.resize(d);
    for (std::uint32_t i = 0; i < d; ++i) root[i] = i;
    auto find = [&](std::uint32_t x) {
      while (root[x] != x) {
        root[x] = root[root[x]];
        x = root[x];
      }
      return x;
    };
    std::uint32_t fans = d;
    auto link = [&](std::uint32_t i1, std::uint32_t i2) {
      if (is_cut(L[i1]) || is_cut(L[i2])) return;
      std::uint32_t ra = find(i1), rb = find(i2);
      if (ra == rb) return;
      if (ra > rb) std::swap(ra, rb);
      root[rb] = ra;
      --fans;
    };
    auto h_of = [&](std::size_t m) { return ent[m].h; };
    auto leaves = [&](std::size_t m) { return h_of(m) == L[ent[m].i]; };  // the half-edge starts at v
    bool waiting = false;
    for (std::size_t i = 0; i < ne;) {
      const std::uint32_t w = ent[i].w;
      std::size_t j = i + 1;
      while (j < ne && ent[j].w == w) ++j;
      const std::size_t k = j - i;
      if (k == 2 && leaves(i) != leaves(i + 1)) {
        link(ent[i].i, ent[i + 1].i);
      } else if (k >= 2) {
        if (rec && w > v) {
          rec->recs.push_back({v, w, static_cast<std::uint32_t>(rec->hs.size()), static_cast<std::uint32_t>(k)});
          for (std::size_t m = i; m < j; ++m) rec->hs.push_back(h_of(m));
        }
        if (k >= 3) {
          if (!use_work) {
            waiting = true;
          } else {
            const Work* ew = find_work(v, w);
            const Pair* pairs = fl.pairs.data() + ew->off;
            for (std::uint32_t p = 0; p < ew->npairs; ++p) {
              std::size_t m1 = j, m2 = j;
              for (std::size_t m = i; m < j; ++m) {
                if (h_of(m) / 3 == pairs[p].first) m1 = m;
                if (h_of(m) / 3 == pairs[p].second) m2 = m;
              }
              link(ent[m1].i, ent[m2].i);
            }
          }
        }
      }
      i = j;
    }
    if (waiting) return 0;
    for (std::uint32_t i = 0; i < d; ++i) root[i] = find(i);
    return fans;
  };
  // Fans around v: the corners of v linked through edges kept together (an edge with two
  // triangles in opposite directions, or a pair of an unglued edge once `use_work`), skipping
  // degenerate triangles and detached corners. s.root[i] is the smallest corner-list index of the
  // fan of corner i. With `rec`, records the special edges {v, w > v}. Returns the number of fans,
  // or 0 when v has an unglued edge and !use_work (its fans must wait for the pairing).
  auto general = [&](std::uint32_t v, Scratch& s, Local* rec, bool use_work) -> std::uint32_t {
    gather(v, s.ent);
    const std::uint32_t b = voff[v], d = voff[v + 1] - b;
    return fans_from(v, s.ent.data(), s.ent.size(), vc.data() + b, d, s, rec, use_work);
  };

  // Fast test for the common vertex: no degenerate triangle, and every edge at v has exactly two
  // triangles in opposite directions that chain all corners into one cycle (a closed disk).
  // Then v has one fan and no special edge. Branch-free fixed-width compares (d <= 16).
  auto simple = [&](std::uint32_t v) -> bool {
    const std::uint32_t b = voff[v], d = voff[v + 1] - b;
    if (d < 3 || d > 16) return false;
    const std::uint32_t* L = vc.data() + b;
    std::uint32_t na[16], nb[16];
    for (std::uint32_t i = 0; i < d; ++i) {
      const std::uint32_t c = L[i], t = c / 3, j = c % 3;
      const auto& x = T[t];
      if (x[0] == x[1] || x[1] == x[2] || x[0] == x[2]) return false;
      na[i] = x[(j + 1) % 3];  // v → na: the half-edge leaving v
      nb[i] = x[(j + 2) % 3];  // nb → v: the half-edge entering v
    }
    // padding that matches nothing (vertex indices are < 2^31)
    for (std::uint32_t i = d; i < 16; ++i) {
      na[i] = 0xfffffff0u + i;
      nb[i] = 0xffffffe0u + i;
    }
    return d <= 8 ? single_cycle<8>(na, nb, d) : single_cycle<16>(na, nb, d);
  };

  // ---- phase A: every vertex. Simple vertices are done; others record their special edges and
  // their fans (if split), or wait for the pairing of their unglued edges.
  tbb::enumerable_thread_specific<Local> locals;
  auto store_split = [&](Local& loc, std::uint32_t v, const std::vector<std::uint32_t>& root) {
    loc.split.push_back({v, static_cast<std::uint32_t>(loc.roots.size())});
    loc.roots.insert(loc.roots.end(), root.begin(), root.end());
  };
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, np, 2048), [&](const tbb::blocked_range<std::size_t>& r) {
    Local& loc = locals.local();
    Scratch& s = scratch();
    for (std::size_t vv = r.begin(); vv != r.end(); ++vv) {
      const auto v = static_cast<std::uint32_t>(vv);
      if (voff[v] == voff[v + 1] || simple(v)) continue;
      const std::uint32_t fans = general(v, s, &loc, false);
      if (fans == 0) {
        // keep what was gathered: phase B and later rounds would otherwise fetch it again from
        // scattered memory
        loc.pending.push_back(v);
        loc.pend_eoff.push_back(static_cast<std::uint32_t>(loc.pend_ent.size()));
        loc.pend_loff.push_back(static_cast<std::uint32_t>(loc.pend_L.size()));
        loc.pend_ent.insert(loc.pend_ent.end(), s.ent.begin(), s.ent.end());
        loc.pend_L.insert(loc.pend_L.end(), vc.data() + voff[v], vc.data() + voff[v + 1]);
      }
      else if (fans > 1)
        store_split(loc, v, s.root);
    }
  });

  // ---- gather the special edges in edge order (independent of how the work was split)
  std::vector<std::pair<const Local*, SpecRec>> all_recs;
  for (const Local& loc : locals)
    for (const SpecRec& r : loc.recs) all_recs.emplace_back(&loc, r);
  std::sort(all_recs.begin(), all_recs.end(), [](const auto& x, const auto& y) {
    return x.second.u != y.second.u ? x.second.u < y.second.u : x.second.v < y.second.v;
  });
  std::vector<Special> specials;
  std::vector<std::uint32_t> special_h;
  specials.reserve(all_recs.size());
  for (const auto& [loc, r] : all_recs) {
    Special s{r.u, r.v, static_cast<std::uint32_t>(special_h.size()), r.k, kNone};
    special_h.insert(special_h.end(), loc->hs.begin() + r.off, loc->hs.begin() + r.off + r.k);
    if (r.k == 2) {
      ++res.edges_unglued;  // same direction: cannot be kept together without flipping one
      ++res.edges_opened;
      res.unpaired_triangles += 2;
    } else {
      s.work = static_cast<std::uint32_t>(work.size());
      Work w;
      w.u = r.u;
      w.v = r.v;
      w.off = static_cast<std::uint32_t>(fl.items.size());
      w.k = r.k;
      for (std::uint32_t m = 0; m < r.k; ++m) {
        const std::uint32_t c = special_h[s.off + m], t = c / 3, jj = c % 3;
        Item it{};
        it.t = t;
        it.forward = T[t][jj] == r.u;
        it.w = T[t][(jj + 2) % 3];
        fl.items.push_back(it);
      }
      work.push_back(w);
    }
    specials.push_back(s);
  }
  all_recs.clear();
  res.edges_unglued += work.size();
  fl.group_end.resize(fl.items.size());
  fl.pairs.resize(fl.items.size());

  // ---- sort around the unglued edges (parallel), settle the ambiguous ones, match.
  // Every group around an ambiguous edge is balanced (as many triangles of each direction), so
  // the sector labels cannot be read locally. Two situations give this: glued coincident facets
  // of solids (two cubes sharing a face, seen at the face's diagonal) and collapsed positive sheets
  // (SnapMC's doubled '=' facets) crossing or meeting at the edge. In both, the wanted surface
  // pairs triangles across the real (non-zero-width) sectors: each solid keeps its own facets,
  // and each layer of a collapsed sheet continues through the edge instead of every duplicate
  // pair closing up on its own. That is the order in which every group starts with a forward
  // triangle.
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, work.size(), 16), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t e = r.begin(); e != r.end(); ++e) {
      Work& ew = work[e];
      sort_edge(ew, fl, P);
      if (ew.state == EdgeState::Ambiguous) order_groups(ew, fl, true);
      match_edge(ew, fl);
    }
  });
  for (const auto& ew : work)
    if (ew.state == EdgeState::Ambiguous) ++res.ambiguous_edges;

  // ---- phase B: the fans of the vertices that waited for the pairing
  // Index of what phase A kept, ascending by vertex (the data stays in the thread-local stores).
  struct Pend {
    std::uint32_t v;
    const Entry* ent;
    std::uint32_t ne;
    const std::uint32_t* L;
  };
  std::vector<Pend> pend;
  for (const Local& loc : locals)
    for (std::size_t q = 0; q < loc.pending.size(); ++q) {
      const std::size_t e1 = q + 1 < loc.pend_eoff.size() ? loc.pend_eoff[q + 1] : loc.pend_ent.size();
      pend.push_back({loc.pending[q], loc.pend_ent.data() + loc.pend_eoff[q],
                      static_cast<std::uint32_t>(e1 - loc.pend_eoff[q]), loc.pend_L.data() + loc.pend_loff[q]});
    }
  std::sort(pend.begin(), pend.end(), [](const Pend& x, const Pend& y) { return x.v < y.v; });
  // the fans of a vertex, from what phase A kept when it has it
  auto fans_of = [&](std::uint32_t v, Scratch& s) -> std::uint32_t {
    const auto it = std::lower_bound(pend.begin(), pend.end(), v, [](const Pend& p, std::uint32_t x) { return p.v < x; });
    if (it == pend.end() || it->v != v) return general(v, s, nullptr, true);
    return fans_from(v, it->ent, it->ne, it->L, voff[v + 1] - voff[v], s, nullptr, true);
  };
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, pend.size(), 64), [&](const tbb::blocked_range<std::size_t>& r) {
    Local& loc = locals.local();
    Scratch& s = scratch();
    for (std::size_t q = r.begin(); q != r.end(); ++q)
      if (fans_from(pend[q].v, pend[q].ent, pend[q].ne, pend[q].L, voff[pend[q].v + 1] - voff[pend[q].v], s, nullptr, true) > 1)
        store_split(loc, pend[q].v, s.root);
  });
  // split vertices, ascending, with their roots in one store
  std::vector<SplitRec> split;
  std::vector<std::uint32_t> roots;
  {
    std::vector<std::pair<const Local*, SplitRec>> all;
    for (const Local& loc : locals)
      for (const SplitRec& r : loc.split) all.emplace_back(&loc, r);
    std::sort(all.begin(), all.end(), [](const auto& x, const auto& y) { return x.second.v < y.second.v; });
    split.reserve(all.size());
    for (const auto& [loc, r] : all) {
      const std::uint32_t d = voff[r.v + 1] - voff[r.v];
      split.push_back({r.v, static_cast<std::uint32_t>(roots.size())});
      roots.insert(roots.end(), loc->roots.begin() + r.off, loc->roots.begin() + r.off + d);
    }
  }
  // (locals stays: `pend` points into it)

  // ---- output triangles: the input's, then the corners of split vertices are renumbered.
  SurfaceMesh& out = res.mesh;
  out.triangles.reserve(nt);
  advise_huge(out.triangles.data(), nt * sizeof(out.triangles[0]));
  out.triangles.assign(T.begin(), T.end());
  auto set_out = [&](std::uint32_t c, std::uint32_t x) { out.triangles[c / 3][c % 3] = x; };
  auto out_c = [&](std::uint32_t c) { return out.triangles[c / 3][c % 3]; };

  // Numbers the fans of the split vertices: the fan of a vertex's smallest corner keeps its index,
  // the others are appended in order of their smallest corner (as a scan over all corners would).
  struct Appended {
    std::uint32_t corner, v, slot;  // slot: the fan's root in `roots`
    bool operator<(const Appended& o) const { return corner < o.corner; }
  };
  std::vector<Appended> appended;      // ascending by smallest corner
  std::vector<std::uint32_t> fan_index;  // output index of the fan rooted at roots[slot]
  auto number_split = [&]() {
    appended.clear();
    for (const SplitRec& r : split) {
      const std::uint32_t* L = vc.data() + voff[r.v];
      const std::uint32_t d = voff[r.v + 1] - voff[r.v];
      const std::uint32_t* R = roots.data() + r.off;
      for (std::uint32_t i = 1; i < d; ++i)
        if (R[i] == i) appended.push_back({L[i], r.v, r.off + i});
    }
    std::sort(appended.begin(), appended.end());
    fan_index.resize(roots.size());
    for (std::size_t k = 0; k < appended.size(); ++k) fan_index[appended[k].slot] = static_cast<std::uint32_t>(np + k);
    for (const SplitRec& r : split) {
      const std::uint32_t* L = vc.data() + voff[r.v];
      const std::uint32_t d = voff[r.v + 1] - voff[r.v];
      const std::uint32_t* R = roots.data() + r.off;
      for (std::uint32_t i = 0; i < d; ++i) set_out(L[i], R[i] == 0 ? r.v : fan_index[r.off + R[i]]);
    }
  };
  number_split();

  // ---- check (step 4), only at the special edges: output edges with > 2 triangles or two in
  // the same direction. Repeat until every edge is manifold.
  struct Bad {
    std::uint32_t special, off, n;
  };
  std::vector<Bad> bad;
  std::vector<std::uint32_t> bad_h;
  std::vector<std::uint32_t> changed, dirty;
  std::vector<std::uint8_t> work_changed(work.size(), 0);
  std::vector<std::uint8_t> check_flag(specials.size(), 0);
  std::vector<std::uint32_t> redone;  // vertices whose fans were redone this round, ascending
  // Groups the triangles of special edge e by output edge (in output-edge, then corner order);
  // returns whether one is bad, and with `out_bad` appends the bad groups.
  auto check_special = [&](std::uint32_t e, std::vector<std::pair<std::uint64_t, std::uint32_t>>& kd,
                           std::vector<Bad>* out_bad) -> bool {
    const Special& sp = specials[e];
    kd.clear();
    for (std::uint32_t m = 0; m < sp.k; ++m) {
      const std::uint32_t h = special_h[sp.off + m];
      kd.emplace_back(pair_key(out_c(h), out_c(3 * (h / 3) + (h % 3 + 1) % 3)), h);
    }
    std::sort(kd.begin(), kd.end());
    bool any = false;
    for (std::size_t i = 0; i < kd.size();) {
      std::size_t j = i + 1;
      while (j < kd.size() && kd[j].first == kd[i].first) ++j;
      const std::size_t k = j - i;
      if (k > 2 || (k == 2 && out_c(kd[i].second) == out_c(kd[i + 1].second))) {
        any = true;
        if (!out_bad) return true;
        out_bad->push_back({e, static_cast<std::uint32_t>(bad_h.size()), static_cast<std::uint32_t>(k)});
        for (std::size_t m = i; m < j; ++m) bad_h.push_back(kd[m].second);
      }
      i = j;
    }
    return any;
  };
  int detach_rounds = 0;  // rounds that detached corners: after a few, detach both corners
  auto next_corner = [](std::uint32_t c) { return 3 * (c / 3) + (c % 3 + 1) % 3; };
  for (int round = 0;; ++round) {
    if (round > 0) {
      // redo the fans around the vertices that changed, then renumber the split ones
      std::sort(dirty.begin(), dirty.end());
      dirty.erase(std::unique(dirty.begin(), dirty.end()), dirty.end());
      // fans of the dirty vertices in parallel, each into its own slice of `fresh`
      std::vector<std::uint32_t> fresh_off(dirty.size() + 1, 0);
      for (std::size_t q = 0; q < dirty.size(); ++q) fresh_off[q + 1] = fresh_off[q] + voff[dirty[q] + 1] - voff[dirty[q]];
      std::vector<std::uint32_t> fresh(fresh_off.back());
      std::vector<std::uint8_t> fresh_split(dirty.size(), 0);
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, dirty.size(), 32), [&](const tbb::blocked_range<std::size_t>& r) {
        Scratch& s = scratch();
        for (std::size_t q = r.begin(); q != r.end(); ++q)
          if (fans_of(dirty[q], s) > 1) {
            fresh_split[q] = 1;
            std::copy(s.root.begin(), s.root.end(), fresh.begin() + fresh_off[q]);
          }
      });
      std::vector<SplitRec> merged;
      merged.reserve(split.size() + dirty.size());
      std::size_t a = 0;
      for (std::size_t q = 0; q < dirty.size(); ++q) {
        const std::uint32_t v = dirty[q];
        while (a < split.size() && split[a].v < v) merged.push_back(split[a++]);
        const bool was_split = a < split.size() && split[a].v == v;
        if (was_split) ++a;
        if (fresh_split[q]) {
          merged.push_back({v, static_cast<std::uint32_t>(roots.size())});
          roots.insert(roots.end(), fresh.begin() + fresh_off[q], fresh.begin() + fresh_off[q + 1]);
        } else if (was_split) {
          for (std::uint32_t i = voff[v]; i < voff[v + 1]; ++i) set_out(vc[i], v);
        }
      }
      while (a < split.size()) merged.push_back(split[a++]);
      split.swap(merged);
      number_split();
      redone.swap(dirty);
      dirty.clear();
    }
    // Which specials to look at: all in the first round; later only those that were bad or touch
    // a vertex whose fans were redone (an edge's grouping depends only on the fans at its ends).
    if (round == 0) {
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, specials.size(), 256),
                        [&](const tbb::blocked_range<std::size_t>& r) {
                          auto& kd = scratch().keyed;
                          for (std::size_t e = r.begin(); e != r.end(); ++e)
                            check_flag[e] = check_special(static_cast<std::uint32_t>(e), kd, nullptr) ? 1 : 0;
                        });
    } else {
      for (std::size_t e = 0; e < specials.size(); ++e)
        if (std::binary_search(redone.begin(), redone.end(), specials[e].u) ||
            std::binary_search(redone.begin(), redone.end(), specials[e].v))
          check_flag[e] = 1;
    }
    bad.clear();
    bad_h.clear();
    {
      auto& kd = scratch().keyed;
      for (std::uint32_t e = 0; e < specials.size(); ++e)
        if (check_flag[e]) check_flag[e] = check_special(e, kd, &bad) ? 1 : 0;
    }

    std::uint64_t detached = 0, flips = 0;
    // Pass 0 only re-pairs ambiguous edges; pass 1 swaps partners of two pairs that share both
    // ends (never opens an edge); pass 2 detaches corners, each only if the passes before it
    // changed nothing.
    auto mark = [&](std::uint32_t w) {
      if (!work_changed[w]) {
        work_changed[w] = 1;
        changed.push_back(w);
      }
    };
    // A balanced (ambiguous) input edge paired across its real sectors can make the two layers of
    // a collapsed sheet meet twice at a chord whose ends are on the sheet's rim: pair it the other
    // way (each duplicate pair closes up at this edge, cutting the sheet in two thin closed
    // surfaces) before detaching anything.
    for (const Bad& bg : bad) {
      const std::uint32_t w = specials[bg.special].work;
      if (w == kNone || work[w].state != EdgeState::Ambiguous || work[w].flipped) continue;
      Work& ew = work[w];
      ew.flipped = true;
      order_groups(ew, fl, false);
      match_edge(ew, fl);
      ++flips;
      mark(w);
    }
    if (flips == 0)
      for (const Bad& bg : bad) {
        const std::uint32_t w = specials[bg.special].work;
        if (w == kNone) continue;
        if (swap_pairs(work[w], fl, bad_h.data() + bg.off, bad_h.data() + bg.off + bg.n)) {
          ++flips;
          ++res.pairs_exchanged;
          mark(w);
        }
      }
    if (flips == 0)
      for (const Bad& bg : bad) {
        // Keep the first two triangles if they use the edge in opposite directions, else the
        // first only; detach the others at the edge's start corner (and, after many rounds,
        // at both corners so the loop must end).
        std::uint32_t* hs = bad_h.data() + bg.off;
        std::size_t keep = 1;
        for (std::size_t m = 1; m < bg.n; ++m)
          if (out_c(hs[m]) != out_c(hs[0])) {
            std::swap(hs[1], hs[m]);
            keep = 2;
            break;
          }
        for (std::size_t m = keep; m < bg.n; ++m) {
          if (cut.empty()) cut.assign(nc, 0);
          const std::uint32_t c = hs[m];
          if (!cut[c]) {
            cut[c] = 1;
            ++detached;
            dirty.push_back(vertex_of(c));
          }
          if (detach_rounds > 4) {
            const std::uint32_t c2 = next_corner(c);
            if (!cut[c2]) {
              cut[c2] = 1;
              ++detached;
              dirty.push_back(vertex_of(c2));
            }
          }
        }
      }
    for (std::uint32_t w : changed) {
      work_changed[w] = 0;
      dirty.push_back(work[w].u);
      dirty.push_back(work[w].v);
    }
    changed.clear();
    res.corners_detached += detached;
    if (detached > 0) ++detach_rounds;
    // Ends without the cap: flips happen once per ambiguous edge, exchanges only split fans and
    // cuts only add up; the cap only bounds the work on a pathological input.
    if ((detached == 0 && flips == 0) || round > 200) break;
  }
  for (const auto& ew : work)
    if (2 * ew.npairs != ew.k) {
      ++res.edges_opened;
      res.unpaired_triangles += ew.k - 2 * ew.npairs;
    }

  // ---- output points
  const std::size_t nout = np + appended.size();
  std::vector<std::uint32_t> source;
  source.reserve(nout);
  advise_huge(source.data(), nout * sizeof(std::uint32_t));
  source.resize(np);
  std::iota(source.begin(), source.end(), std::uint32_t{0});
  for (const auto& a : appended) source.push_back(a.v);
  out.points.reserve(nout);
  advise_huge(out.points.data(), nout * sizeof(Point3));
  out.points.assign(P.begin(), P.end());
  for (const auto& a : appended) out.points.push_back(P[a.v]);
  if (in.normals.size() == np) {
    out.normals.reserve(nout);
    advise_huge(out.normals.data(), nout * sizeof(out.normals[0]));
    out.normals.assign(in.normals.begin(), in.normals.end());
    for (const auto& a : appended) out.normals.push_back(in.normals[a.v]);
  }
  res.vertices_split = split.size();
  res.vertices_added = nout - np;

  if (options.separate > 0) {
    std::vector<std::uint32_t> copies(np, 0);
    for (auto s : source) ++copies[s];
    std::vector<std::array<double, 3>> nsum(source.size(), {0.0, 0.0, 0.0});
    for (std::size_t t = 0; t < nt; ++t) {
      const Point3& a = P[T[t][0]];
      const Point3& b = P[T[t][1]];
      const Point3& c = P[T[t][2]];
      const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
      const double w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
      const double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
      for (std::size_t j = 0; j < 3; ++j)
        for (int d = 0; d < 3; ++d) nsum[out.triangles[t][j]][d] += n[d];
    }
    for (std::size_t i = 0; i < source.size(); ++i) {
      if (copies[source[i]] < 2) continue;
      const auto& n = nsum[i];
      const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      if (!(len > 0)) continue;
      for (int d = 0; d < 3; ++d) out.points[i][d] += options.separate * n[d] / len;
    }
  }
  res.source_point = std::move(source);
  return res;
}

}  // namespace snapmc::repair
