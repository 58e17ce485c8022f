// Pass 2b (with GridMeshOptions::keep_components): snapping never makes a component of the strict
// '+' region or of the strict '-' region vanish or split. Right after the snap decisions, and
// before they are applied:
//  - vanish: a component whose every vertex would snap keeps all of them strict ("protected");
//  - split: a component whose vertices that stay strict would fall apart into several pieces gets
//    a few of its snapping vertices protected: shortest paths through them joining the pieces.
// Every later protection (keep.cpp) goes through protect_connected, which also protects a shortest
// path of snapped vertices from the vertex to the rest of its component, so the strict vertices of
// every original component stay one connected set (in the component's connectivity) to the end.
// The position pass moves the crossings of protected vertices closer than γ·L out to the middle of
// the edge, at most half a grid unit away and never nearer than γ·L (kept_fraction, crossing.hpp),
// so every crossing still lies at least γ·L from both ends of its edge: the precondition of the
// paper's bounds.
//
// Connectivity: two '+' vertices of one cell always lie in one piece of the positive region (the
// table's positive region in a cell is the convex hull of its '+' and '=' points), so '+'
// components are 26-connected; two '-' vertices joined by a grid edge are always in one piece of
// the negative region (a hull never reaches a '-'-'-' edge), so '-' components are taken
// 6-connected. Both are at least as fine as the true components of the regions.
//
// How, and what it costs: each row is cut into segments, maximal runs of one strict original label
// and one snap decision, found a label word (32 vertices) at a time; one union-find over the
// segments joins adjacent ones of a sign (the original components), a second joins only segments
// that stay (their pieces). Both are linear in the segments (the rows plus the label changes along
// them), not in the vertices. Only a component with two pieces or more is searched vertex by
// vertex: from its pieces in increasing size (ties: the smaller first vertex), a breadth-first
// search through its snapping vertices, layer by layer, stops at the first layer that touches a
// piece not yet joined to the source; the smallest such vertex is chosen, and the path back to the
// source (each step to the vertex that first reached it, layers scanned in increasing order) is
// protected. Growing from the small pieces keeps each search to the neighbourhood of a thin part,
// never the whole of a large piece; only when the way out passes through a piece joined before
// does the search start from the whole joined set. Every choice is a rule on sizes, layers and
// vertex ids, so the result does not depend on the order of any search; the segments and unions
// run in parallel over z-slabs (the union-find's sets and roots do not depend on the order of its
// unions), the rest serially, so nothing depends on the thread count.

#include <algorithm>
#include <atomic>
#include <limits>
#include <unordered_map>
#include <vector>

#include "grid/keep.hpp"
#include "grid/passes.hpp"

namespace snapmc::mesher::grid {
namespace {

using u32 = std::uint32_t;
inline constexpr u32 kNone = std::numeric_limits<u32>::max();

/// A maximal run [x0, x1] of one row with one strict original label and one snap decision.
struct Seg {
  std::int32_t x0, x1;
  bool plus;     ///< '+' (else '-')
  bool snapped;  ///< every vertex of it snaps
};

/// The 32 low bits of x moved to the even bits (bit i to bit 2i): a snap-bit half word as lanes.
inline u64 spread32(u64 x) {
  x &= 0xffffffffu;
  x = (x | (x << 16)) & 0x0000ffff0000ffffull;
  x = (x | (x << 8)) & 0x00ff00ff00ff00ffull;
  x = (x | (x << 4)) & 0x0f0f0f0f0f0f0f0full;
  x = (x | (x << 2)) & 0x3333333333333333ull;
  x = (x | (x << 1)) & 0x5555555555555555ull;
  return x;
}

/// Appends the segments of row r (labels in s.F still the original ones, `sb` the row's snap bits).
void row_segments(const State& s, i64 r, const u64* sb, std::vector<Seg>& out) {
  const Grid& g = s.g;
  const std::uint8_t* R = s.prow(r).p;
  u64 pP = 0, pN = 0, pS = 0;  // the last lane of the previous word, moved to lane 0
  i64 start = 0;
  int cls = 0;  // of the open segment: 0 none, else 1 + plus + 2·snapped
  for (i64 w = 0; w < g.lw; ++w) {
    const u64 a = load_word(R, w);
    const u64 valid = lane_range(w, 0, g.nx - 1);
    const u64 P = (a >> 1) & ~a & kLo & valid;
    const u64 N = ~a & ~(a >> 1) & kLo & valid;
    const u64 S = spread32(sb[w >> 1] >> (32 * (w & 1))) & (P | N);
    const u64 change = (P ^ ((P << 2) | pP)) | (N ^ ((N << 2) | pN)) | (S ^ ((S << 2) | pS));
    for_lanes(change, w, [&](i64 x) {
      if (cls != 0)
        out.push_back({static_cast<std::int32_t>(start), static_cast<std::int32_t>(x - 1), (cls - 1) & 1 ? true : false,
                       cls >= 3});
      const int sh = static_cast<int>(2 * (x & 31));
      const bool p = (P >> sh) & 1, n = (N >> sh) & 1, sn = (S >> sh) & 1;
      cls = p || n ? 1 + (p ? 1 : 0) + (sn ? 2 : 0) : 0;
      start = x;
    });
    pP = P >> 62;
    pN = N >> 62;
    pS = S >> 62;
  }
  if (cls != 0)
    out.push_back({static_cast<std::int32_t>(start), static_cast<std::int32_t>(g.nx - 1), (cls - 1) & 1 ? true : false,
                   cls >= 3});
}

/// Union-find whose root is always the smallest member: segments are in (row, x) order, so a
/// component's root is its first segment whatever the order of the unions.
/// Safe to use from several threads at once: a parent only ever moves to a smaller index (a root
/// is linked under the smaller root by compare-and-swap, path halving skips to the grandparent),
/// so the sets, and their roots (their smallest members), do not depend on the order of unions.
struct MinUnionFind {
  std::vector<u32> p;
  explicit MinUnionFind(std::size_t n) : p(n) {
    for (std::size_t i = 0; i < n; ++i) p[i] = static_cast<u32>(i);
  }
  u32 find(u32 x) {
    while (true) {
      const u32 up = std::atomic_ref<u32>(p[x]).load(std::memory_order_relaxed);
      if (up == x) return x;
      u32 expected = up;
      const u32 gp = std::atomic_ref<u32>(p[up]).load(std::memory_order_relaxed);
      if (gp != up) std::atomic_ref<u32>(p[x]).compare_exchange_weak(expected, gp, std::memory_order_relaxed);
      x = up;
    }
  }
  void unite(u32 a, u32 b) {
    while (true) {
      a = find(a);
      b = find(b);
      if (a == b) return;
      if (a < b) std::swap(a, b);  // link the larger root a under b
      u32 expected = a;
      if (std::atomic_ref<u32>(p[a]).compare_exchange_strong(expected, b, std::memory_order_relaxed)) return;
    }
  }
};

/// All segments of the grid, by row.
struct Segments {
  std::vector<Seg> seg;
  std::vector<u32> first;  ///< per row r: its segments are [first[r], first[r+1])
  /// The segment of row r holding x, or kNone.
  [[nodiscard]] u32 at(i64 r, i64 x) const {
    const auto b = seg.begin() + first[r], e = seg.begin() + first[r + 1];
    const auto it = std::lower_bound(b, e, x, [](const Seg& sg, i64 v) { return sg.x1 < v; });
    return it != e && it->x0 <= x ? static_cast<u32>(it - seg.begin()) : kNone;
  }
};

/// Unites the adjacent same-sign segments of rows r and q (q after r): '+' segments when some
/// vertices are 26-neighbours (x within 1; rows adjacent or diagonal), '-' segments when some are
/// 6-neighbours (same x; `face` says whether the rows share a face). `orig` joins all such pairs,
/// `keep` only pairs of segments that stay.
void unite_rows(const Segments& S, i64 r, i64 q, bool face, MinUnionFind& orig, MinUnionFind& keep) {
  u32 jb = S.first[q];
  const u32 qe = S.first[q + 1];
  for (u32 i = S.first[r]; i < S.first[r + 1]; ++i) {
    const Seg& a = S.seg[i];
    while (jb < qe && S.seg[jb].x1 < a.x0 - 1) ++jb;
    for (u32 jj = jb; jj < qe && S.seg[jj].x0 <= a.x1 + 1; ++jj) {
      const Seg& b = S.seg[jj];
      if (a.plus != b.plus) continue;
      if (!a.plus && (!face || b.x0 > a.x1 || b.x1 < a.x0)) continue;  // '-': 6-neighbours only
      orig.unite(i, jj);
      if (!a.snapped && !b.snapped) keep.unite(i, jj);
    }
  }
}

/// The keep_components state of the pass: the segments, both union-finds, and the bitsets.
struct Pass {
  State& s;
  std::vector<u64>& snapbits;
  Segments S;
  MinUnionFind orig{0}, keep{0};

  [[nodiscard]] bool snaps(i64 o) const { return vertex_bit(s.g, o).in(snapbits); }
  void protect(i64 o) {
    if (!snaps(o)) return;
    vertex_bit(s.g, o).clear(snapbits);
    vertex_bit(s.g, o).set(s.protect);
    ++s.protected_vertices;
  }
  /// The segment holding vertex o, or kNone when o is not strict.
  [[nodiscard]] u32 seg_of(i64 o) const { return S.at(o / s.g.nx, o % s.g.nx); }
};

/// The row of segment i.
i64 row_of(const Segments& S, u32 i) {
  return static_cast<i64>(std::upper_bound(S.first.begin(), S.first.end(), i) - S.first.begin()) - 1;
}

/// Joins the pieces of the split component whose segments are `segs` (in order) through its
/// snapping vertices; see the file comment.
void reconnect(Pass& p, const std::vector<u32>& segs) {
  const Grid& g = p.s.g;
  const bool plus = p.S.seg[segs[0]].plus;
  // the pieces (roots in p.keep), their sizes and segments
  struct Piece {
    u32 root;
    i64 size = 0;
    std::vector<u32> segs;
  };
  std::vector<Piece> pieces;  // in order of their roots (first segments)
  std::unordered_map<u32, u32> index_of;
  for (const u32 i : segs) {
    if (p.S.seg[i].snapped) continue;
    const u32 root = p.keep.find(i);
    const auto [it, fresh] = index_of.emplace(root, static_cast<u32>(pieces.size()));
    if (fresh) pieces.push_back({root, 0, {}});
    Piece& pc = pieces[it->second];
    pc.size += p.S.seg[i].x1 - p.S.seg[i].x0 + 1;
    pc.segs.push_back(i);
  }
  const auto piece_index = [&](u32 root) { return index_of.at(root); };
  MinUnionFind joined(pieces.size());
  std::size_t sets = pieces.size();
  std::vector<u32> order(pieces.size());
  for (u32 i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](u32 a, u32 b) { return pieces[a].size < pieces[b].size; });
  // what a neighbour of the component is: 0 other, 1 a vertex that stays (its piece index in
  // `pc`), 2 a snapping one
  const auto classify = [&](i64 n, u32& pc) {
    const u32 sg = p.seg_of(n);
    if (sg == kNone || p.S.seg[sg].plus != plus) return 0;
    if (p.S.seg[sg].snapped) return 2;
    pc = piece_index(p.keep.find(sg));
    return 1;
  };
  std::unordered_map<i64, i64> pred;
  std::vector<i64> layer, next;
  // grows from the pieces `from` (all in set `own`) through the snapping vertices, layer by
  // layer, until a vertex touches a piece of another set (the smallest such vertex, and of its
  // pieces the smallest); protects the path to it and joins the two sets. False if none is reached.
  const auto grow = [&](const std::vector<u32>& from, u32 own) {
    pred.clear();
    layer.clear();
    for (const u32 pc : from)
      for (const u32 i : pieces[pc].segs) {
        const i64 r = row_of(p.S, i);
        for (i64 x = p.S.seg[i].x0; x <= p.S.seg[i].x1; ++x)
          for_neighbours(g, r * g.nx + x, plus, [&](i64 n) {
            u32 c;
            if (classify(n, c) == 2 && pred.emplace(n, -1).second) layer.push_back(n);
            return true;
          });
      }
    std::sort(layer.begin(), layer.end());
    while (!layer.empty()) {
      u32 other = kNone;
      for (const i64 v : layer) {
        for_neighbours(g, v, plus, [&](i64 n) {
          u32 c;
          if (classify(n, c) == 1 && joined.find(c) != own) other = std::min(other, c);
          return true;
        });
        if (other != kNone) {
          for (i64 u = v; u >= 0; u = pred[u]) p.protect(u);
          joined.unite(own, other);
          --sets;
          return true;
        }
      }
      next.clear();
      for (const i64 v : layer)
        for_neighbours(g, v, plus, [&](i64 n) {
          u32 c;
          if (classify(n, c) == 2 && pred.emplace(n, v).second) next.push_back(n);
          return true;
        });
      std::sort(next.begin(), next.end());
      layer.swap(next);
    }
    return false;
  };
  for (const u32 src : order) {
    if (sets == 1) break;
    const u32 own = joined.find(src);
    if (grow({src}, own)) continue;
    // the way out passes through a piece joined to this one before: grow from all of the set
    std::vector<u32> set;
    for (u32 i = 0; i < pieces.size(); ++i)
      if (joined.find(i) == own) set.push_back(i);
    const bool ok = grow(set, own);
    assert(ok);  // the component is connected: some snapping vertex leads out of the set
    (void)ok;
  }
  assert(sets == 1);  // the component is connected: every piece reaches another
}

}  // namespace

template <class T>
void protect_components(State& s, const Field<T>& /*f*/, std::vector<u64>& snapbits) {
  const Grid& g = s.g;
  s.protect.assign(g.num_rows() * g.words, 0);
  s.F0 = s.F;  // the labels before snapping: the keep rounds compare cells against them
  Pass p{s, snapbits, {}, MinUnionFind(0), MinUnionFind(0)};
  // segments per z-slab in parallel, joined in slab (so row) order
  std::vector<std::vector<Seg>> slab(static_cast<std::size_t>(g.nz));
  std::vector<u32> count(static_cast<std::size_t>(g.num_rows()));
  for_slabs(0, g.nz, [&](i64 k) {
    auto& out = slab[static_cast<std::size_t>(k)];
    for (i64 j = 0; j < g.ny; ++j) {
      const std::size_t before = out.size();
      row_segments(s, g.row(j, k), snapbits.data() + g.row(j, k) * g.words, out);
      count[static_cast<std::size_t>(g.row(j, k))] = static_cast<u32>(out.size() - before);
    }
  });
  p.S.first.assign(g.num_rows() + 1, 0);
  for (i64 r = 0; r < g.num_rows(); ++r) p.S.first[r + 1] = p.S.first[r] + count[static_cast<std::size_t>(r)];
  p.S.seg.reserve(p.S.first[g.num_rows()]);
  for (const auto& v : slab) p.S.seg.insert(p.S.seg.end(), v.begin(), v.end());
  slab = {};
  const std::size_t ns = p.S.seg.size();
  p.orig = MinUnionFind(ns);
  p.keep = MinUnionFind(ns);
  for_slabs(0, g.nz, [&](i64 k) {
    for (i64 j = 0; j < g.ny; ++j) {
      const i64 r = g.row(j, k);
      for (u32 i = p.S.first[r]; i + 1 < p.S.first[r + 1]; ++i) {  // neighbours along x
        const Seg &a = p.S.seg[i], &b = p.S.seg[i + 1];
        if (a.x1 + 1 == b.x0 && a.plus == b.plus) p.orig.unite(i, i + 1);
      }
      if (j + 1 < g.ny) unite_rows(p.S, r, r + 1, true, p.orig, p.keep);
      if (k + 1 < g.nz) {
        unite_rows(p.S, r, r + g.ny, true, p.orig, p.keep);
        if (j > 0) unite_rows(p.S, r, r + g.ny - 1, false, p.orig, p.keep);
        if (j + 1 < g.ny) unite_rows(p.S, r, r + g.ny + 1, false, p.orig, p.keep);
      }
    }
  });
  // per original component (its root): whether a vertex snaps, its first piece, whether it has two
  std::vector<std::uint8_t> has_snap(ns, 0), split(ns, 0);
  std::vector<u32> first_piece(ns, kNone);
  for (u32 i = 0; i < ns; ++i) {
    const u32 ro = p.orig.find(i);
    if (p.S.seg[i].snapped) {
      has_snap[ro] = 1;
      continue;
    }
    const u32 pc = p.keep.find(i);
    if (first_piece[ro] == kNone) first_piece[ro] = pc;
    else if (first_piece[ro] != pc) split[ro] = 1;
  }
  std::unordered_map<u32, std::vector<u32>> to_join;  // split component root -> its segments
  for (u32 i = 0; i < ns; ++i) {
    const u32 ro = p.orig.find(i);
    if (!has_snap[ro]) continue;
    if (first_piece[ro] == kNone) {  // vanishes: keep all of it
      if (i == ro) ++s.protected_components;
      const Seg& sg = p.S.seg[i];
      const i64 r = row_of(p.S, i);
      for (i64 x = sg.x0; x <= sg.x1; ++x) p.protect(r * g.nx + x);
    } else if (split[ro]) {
      to_join[ro].push_back(i);
    }
  }
  std::vector<u32> roots;
  for (const auto& kv : to_join) roots.push_back(kv.first);
  std::sort(roots.begin(), roots.end());
  for (const u32 ro : roots) {
    reconnect(p, to_join[ro]);
    ++s.reconnected_components;
  }
}

template <class T>
void protect_connected(State& s, const Field<T>& f, i64 o) {
  const Grid& g = s.g;
  const std::uint8_t sign = f.label(o);
  assert(s.label(o) == kZeroCode && (sign == kPosCode || sign == kNegCode));
  const bool plus = sign == kPosCode;
  const auto restore = [&](i64 v) {
    set_label(s.label_row(v / g.nx), v % g.nx, sign);
    vertex_bit(g, v).set(s.protect);
    ++s.protected_vertices;
    s.changed.push_back(v);
  };
  // breadth-first search through the snapped vertices of o's sign, layer by layer, for the first
  // layer with a neighbour that stays strict; the path back takes the smallest vertex each time
  std::unordered_map<i64, i64> pred{{o, -1}};
  std::vector<i64> layer{o}, next;
  while (!layer.empty()) {
    i64 hit = -1;
    for (const i64 v : layer) {
      const bool found = !for_neighbours(g, v, plus, [&](i64 nb) {
        return !(nb != o && s.label(nb) == sign && f.label(nb) == sign);  // stops at a strict one
      });
      if (found) {
        hit = v;
        break;
      }
    }
    if (hit >= 0) {
      for (i64 v = hit; v != o; v = pred[v]) restore(v);
      break;
    }
    next.clear();
    for (const i64 v : layer)
      for_neighbours(g, v, plus, [&](i64 nb) {
        if (s.label(nb) == kZeroCode && f.label(nb) == sign && pred.emplace(nb, v).second) next.push_back(nb);
        return true;
      });
    std::sort(next.begin(), next.end());
    layer.swap(next);
  }
  restore(o);
}

#define SNAPMC_INSTANTIATE(T)                                                        \
  template void protect_components<T>(State&, const Field<T>&, std::vector<u64>&); \
  template void protect_connected<T>(State&, const Field<T>&, i64);
SNAPMC_GRID_VALUE_TYPES(SNAPMC_INSTANTIATE)
#undef SNAPMC_INSTANTIATE

}  // namespace snapmc::mesher::grid
