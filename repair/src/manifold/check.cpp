// Step 4 of make_manifold: the check, only at the special edges (an output edge's triangles all
// come from one input edge, and only a special edge can yield a bad output edge: > 2 triangles
// or two in the same direction), and the repairs, repeated until every edge is manifold. After
// the first round only the specials that were bad or touch a vertex whose fans were redone are
// looked at (an edge's grouping depends only on the fans at its two ends), and only the fans of
// the vertices of changed edges (and of detached corners) are redone.
#include "manifold/internal.hpp"

#include <algorithm>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace snapmc::repair::detail {
namespace {

// The half-edges bad_h[off, off + n) of special edge `special` share one output edge.
struct Bad {
  std::uint32_t special, off, n;
};

struct Check {
  std::vector<Bad> bad;
  std::vector<std::uint32_t> bad_h;
  std::vector<std::uint32_t> changed, dirty;  // changed works; vertices whose fans must be redone
  std::vector<std::uint8_t> work_changed;
  std::vector<std::uint8_t> check_flag;
  std::vector<std::uint32_t> redone;  // vertices whose fans were redone this round, ascending
  int detach_rounds = 0;              // rounds that detached corners: after a few, detach both corners
};

std::uint64_t pair_key(std::uint32_t a, std::uint32_t b) {
  return (std::uint64_t{std::min(a, b)} << 32) | std::max(a, b);
}

// Groups the triangles of special edge e by output edge (in output-edge, then corner order);
// returns whether one is bad, and with `ck` appends the bad groups to ck->bad.
bool check_special(const State& st, std::uint32_t e, std::vector<std::pair<std::uint64_t, std::uint32_t>>& kd,
                   Check* ck) {
  const Special& sp = st.specials[e];
  kd.clear();
  for (std::uint32_t m = 0; m < sp.k; ++m) {
    const std::uint32_t h = st.special_h[sp.off + m];
    kd.emplace_back(pair_key(st.out_c(h), st.out_c(next_corner(h))), h);
  }
  std::sort(kd.begin(), kd.end());
  bool any = false;
  for (std::size_t i = 0; i < kd.size();) {
    std::size_t j = i + 1;
    while (j < kd.size() && kd[j].first == kd[i].first) ++j;
    const std::size_t k = j - i;
    if (k > 2 || (k == 2 && st.out_c(kd[i].second) == st.out_c(kd[i + 1].second))) {
      any = true;
      if (!ck) return true;
      ck->bad.push_back({e, static_cast<std::uint32_t>(ck->bad_h.size()), static_cast<std::uint32_t>(k)});
      for (std::size_t m = i; m < j; ++m) ck->bad_h.push_back(kd[m].second);
    }
    i = j;
  }
  return any;
}

// Redoes the fans around the dirty vertices (in parallel, each into its own slice of `fresh`),
// merges them into st.split and renumbers; the dirty vertices become ck.redone.
void redo_fans(State& st, Check& ck) {
  auto& dirty = ck.dirty;
  std::sort(dirty.begin(), dirty.end());
  dirty.erase(std::unique(dirty.begin(), dirty.end()), dirty.end());
  std::vector<std::uint32_t> fresh_off(dirty.size() + 1, 0);
  for (std::size_t q = 0; q < dirty.size(); ++q) fresh_off[q + 1] = fresh_off[q] + st.degree(dirty[q]);
  std::vector<std::uint32_t> fresh(fresh_off.back());
  std::vector<std::uint8_t> fresh_split(dirty.size(), 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, dirty.size(), 32), [&](const tbb::blocked_range<std::size_t>& r) {
    Scratch& s = scratch();
    for (std::size_t q = r.begin(); q != r.end(); ++q)
      if (fans_of(st, dirty[q], s) > 1) {
        fresh_split[q] = 1;
        std::copy(s.root.begin(), s.root.end(), fresh.begin() + fresh_off[q]);
      }
  });
  std::vector<SplitRec> merged;
  merged.reserve(st.split.size() + dirty.size());
  std::size_t a = 0;
  for (std::size_t q = 0; q < dirty.size(); ++q) {
    const std::uint32_t v = dirty[q];
    while (a < st.split.size() && st.split[a].v < v) merged.push_back(st.split[a++]);
    if (a < st.split.size() && st.split[a].v == v) ++a;  // its old fans: replaced (or gone)
    if (fresh_split[q]) {
      merged.push_back({v, static_cast<std::uint32_t>(st.roots.size())});
      st.roots.insert(st.roots.end(), fresh.begin() + fresh_off[q], fresh.begin() + fresh_off[q + 1]);
    }
  }
  while (a < st.split.size()) merged.push_back(st.split[a++]);
  st.split.swap(merged);
  number_split(st);
  ck.redone.swap(dirty);
  dirty.clear();
}

// The bad output edges, in special-edge order: all specials are looked at in the first round,
// later only those that were bad or touch a vertex whose fans were redone.
void find_bad(const State& st, Check& ck, int round) {
  const std::size_t ns = st.specials.size();
  const auto looked_at = [&](std::size_t e) {
    return round == 0 || ck.check_flag[e] || std::binary_search(ck.redone.begin(), ck.redone.end(), st.specials[e].u) ||
           std::binary_search(ck.redone.begin(), ck.redone.end(), st.specials[e].v);
  };
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, ns, 256), [&](const tbb::blocked_range<std::size_t>& r) {
    auto& kd = scratch().keyed;
    for (std::size_t e = r.begin(); e != r.end(); ++e)
      if (looked_at(e)) ck.check_flag[e] = check_special(st, static_cast<std::uint32_t>(e), kd, nullptr) ? 1 : 0;
  });
  ck.bad.clear();
  ck.bad_h.clear();
  auto& kd = scratch().keyed;
  for (std::uint32_t e = 0; e < ns; ++e)
    if (ck.check_flag[e]) ck.check_flag[e] = check_special(st, e, kd, &ck) ? 1 : 0;
}

void mark(Check& ck, std::uint32_t w) {
  if (!ck.work_changed[w]) {
    ck.work_changed[w] = 1;
    ck.changed.push_back(w);
  }
}

// A balanced (ambiguous) input edge paired across its real sectors can make the two layers of a
// collapsed sheet meet twice at a chord whose ends are on the sheet's rim: pair it the other way
// (each duplicate pair closes up at this edge, cutting the sheet in two thin closed surfaces)
// before anything else. Returns the number of edges re-paired.
std::uint64_t flip_ambiguous(State& st, Check& ck) {
  std::uint64_t flips = 0;
  for (const Bad& bg : ck.bad) {
    const std::uint32_t w = st.specials[bg.special].work;
    if (w == kNone || st.work[w].state != EdgeState::Ambiguous || st.work[w].flipped) continue;
    Work& ew = st.work[w];
    ew.flipped = true;
    order_groups(ew, st.fl, false);
    match_edge(ew, st.fl);
    ++flips;
    mark(ck, w);
  }
  return flips;
}

// Exchanges the partners of two pairs that share both output vertices (never opens an edge).
std::uint64_t exchange_partners(State& st, Check& ck) {
  std::uint64_t flips = 0;
  for (const Bad& bg : ck.bad) {
    const std::uint32_t w = st.specials[bg.special].work;
    if (w == kNone) continue;
    if (swap_pairs(st.work[w], st.fl, ck.bad_h.data() + bg.off, ck.bad_h.data() + bg.off + bg.n)) {
      ++flips;
      ++st.res.pairs_exchanged;
      mark(ck, w);
    }
  }
  return flips;
}

// Keeps the first two triangles of each bad group if they use the edge in opposite directions,
// else the first only; detaches the others at the edge's start corner (and, after many rounds,
// at both corners so the loop must end). Returns the number of corners detached.
std::uint64_t detach_corners(State& st, Check& ck) {
  std::uint64_t detached = 0;
  auto detach = [&](std::uint32_t c) {  // (the triangle's other corners link through its edges at c too)
    if (st.cut[c]) return;
    st.cut[c] = 1;
    ++detached;
    for (std::uint32_t k = 0; k < 3; ++k) ck.dirty.push_back(st.T[c / 3][k]);
  };
  for (const Bad& bg : ck.bad) {
    std::uint32_t* hs = ck.bad_h.data() + bg.off;
    std::size_t keep = 1;
    for (std::size_t m = 1; m < bg.n; ++m)
      if (st.out_c(hs[m]) != st.out_c(hs[0])) {
        std::swap(hs[1], hs[m]);
        keep = 2;
        break;
      }
    for (std::size_t m = keep; m < bg.n; ++m) {
      if (st.cut.empty()) st.cut.assign(st.nc, 0);
      detach(hs[m]);
      if (ck.detach_rounds > 4) detach(next_corner(hs[m]));
    }
  }
  return detached;
}

}  // namespace

void check_and_fix(State& st) {
  Check ck;
  ck.work_changed.assign(st.work.size(), 0);
  ck.check_flag.assign(st.specials.size(), 0);
  for (int round = 0;; ++round) {
    if (round > 0) redo_fans(st, ck);
    find_bad(st, ck, round);
    // Pass 0 only re-pairs ambiguous edges; pass 1 swaps partners; pass 2 detaches corners, each
    // only if the passes before it changed nothing.
    std::uint64_t flips = flip_ambiguous(st, ck);
    if (flips == 0) flips = exchange_partners(st, ck);
    const std::uint64_t detached = flips == 0 ? detach_corners(st, ck) : 0;
    for (std::uint32_t w : ck.changed) {
      ck.work_changed[w] = 0;
      ck.dirty.push_back(st.work[w].u);
      ck.dirty.push_back(st.work[w].v);
    }
    ck.changed.clear();
    st.res.corners_detached += detached;
    if (detached > 0) ++ck.detach_rounds;
    // Ends without the cap: flips happen once per ambiguous edge, exchanges only split fans and
    // cuts only add up; the cap only bounds the work on a pathological input.
    if ((detached == 0 && flips == 0) || round > 200) break;
  }
  for (const auto& ew : st.work)
    if (2 * ew.npairs != ew.k) {
      ++st.res.edges_opened;
      st.res.unpaired_triangles += ew.k - 2 * ew.npairs;
    }
}

}  // namespace snapmc::repair::detail
