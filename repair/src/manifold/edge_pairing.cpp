// Steps 1–2 of make_manifold at the unglued edges (≥ 3 triangles): exact angular sort around the
// edge, order of the coincident groups from the sector labels, non-crossing matching across the
// back (positive) sides; and the partner exchange of step 4.
#include "manifold/internal.hpp"

#include <algorithm>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "manifold/exact.hpp"

namespace snapmc::repair::detail {
namespace {

// Orders the triangles of one group alternately, starting with the given direction; each
// direction in triangle order.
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

// Sorts the items of ew by exact angle about the axis u→v from the smallest triangle's third
// vertex (coincident ones stay in triangle order) and records the groups of coincident items.
void sort_by_angle(Work& ew, Flat& fl, const std::vector<Point3>& P) {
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
  assert(ng >= 1 && ge[ng - 1] == ew.k);
}

// Decides the order inside the coincident groups of ew (sorted by angle) when the neighbouring
// groups tell the sector labels; sets ew.state.
void order_by_labels(Work& ew, Flat& fl) {
  Item* items = fl.it(ew);
  const std::uint32_t* ge = fl.ge(ew);
  const std::uint32_t ng = ew.ngroups;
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

// The new chords (fp, bq), (fq, bp) of exchanging the partners of pairs p and q cross neither
// each other nor any other pair (positions in angular order).
bool exchange_crossing_free(const Work& ew, const Item* items, const Pair* pairs, std::size_t p, std::size_t q) {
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
  const std::size_t fp = pos(pairs[p].first), bq = pos(pairs[q].second);
  const std::size_t fq = pos(pairs[q].first), bp = pos(pairs[p].second);
  if (crosses(fp, bq, fq, bp)) return false;
  for (std::size_t r = 0; r < ew.npairs; ++r) {
    if (r == p || r == q) continue;
    const std::size_t a = pos(pairs[r].first), b = pos(pairs[r].second);
    if (crosses(fp, bq, a, b) || crosses(fq, bp, a, b)) return false;
  }
  return true;
}

}  // namespace

void order_groups(Work& ew, Flat& fl, bool forward_first) {
  Item* items = fl.it(ew);
  const std::uint32_t* ge = fl.ge(ew);
  for (std::uint32_t g = 0, s = 0; g < ew.ngroups; s = ge[g++]) order_group(items + s, items + ge[g], forward_first);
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
  assert(2 * ew.npairs <= ew.k);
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
  std::size_t bp = cand[0], bq = cand[1];
  bool found = false;
  for (std::size_t x = 0; x < cand.size() && !found; ++x)
    for (std::size_t y = x + 1; y < cand.size() && !found; ++y)
      if (exchange_crossing_free(ew, items, pairs, cand[x], cand[y])) {
        bp = cand[x];
        bq = cand[y];
        found = true;
      }
  std::swap(pairs[bp].second, pairs[bq].second);
  return true;
}

const Work* find_work(const State& st, std::uint32_t a, std::uint32_t b) {
  const std::uint32_t u = std::min(a, b), v = std::max(a, b);
  auto it = std::lower_bound(st.work.begin(), st.work.end(), std::make_pair(u, v),
                             [](const Work& w, const std::pair<std::uint32_t, std::uint32_t>& k) {
                               return w.u != k.first ? w.u < k.first : w.v < k.second;
                             });
  return it != st.work.end() && it->u == u && it->v == v ? &*it : nullptr;
}

void collect_specials(State& st) {
  std::vector<std::pair<const Local*, SpecRec>> all_recs;
  for (const Local& loc : st.locals)
    for (const SpecRec& r : loc.recs) all_recs.emplace_back(&loc, r);
  std::sort(all_recs.begin(), all_recs.end(), [](const auto& x, const auto& y) {
    return x.second.u != y.second.u ? x.second.u < y.second.u : x.second.v < y.second.v;
  });
  auto& res = st.res;
  st.specials.reserve(all_recs.size());
  for (const auto& [loc, r] : all_recs) {
    Special s{r.u, r.v, static_cast<std::uint32_t>(st.special_h.size()), r.k, kNone};
    st.special_h.insert(st.special_h.end(), loc->hs.begin() + r.off, loc->hs.begin() + r.off + r.k);
    if (r.k == 2) {
      ++res.edges_unglued;  // same direction: cannot be kept together without flipping one
      ++res.edges_opened;
      res.unpaired_triangles += 2;
    } else {
      s.work = static_cast<std::uint32_t>(st.work.size());
      Work w;
      w.u = r.u;
      w.v = r.v;
      w.off = static_cast<std::uint32_t>(st.fl.items.size());
      w.k = r.k;
      for (std::uint32_t m = 0; m < r.k; ++m) {
        const std::uint32_t c = st.special_h[s.off + m], t = c / 3, jj = c % 3;
        Item it{};
        it.t = t;
        it.forward = st.T[t][jj] == r.u;
        it.w = st.T[t][(jj + 2) % 3];
        st.fl.items.push_back(it);
      }
      st.work.push_back(w);
    }
    st.specials.push_back(s);
  }
  res.edges_unglued += st.work.size();
  st.fl.group_end.resize(st.fl.items.size());
  st.fl.pairs.resize(st.fl.items.size());
}

// Every group around an ambiguous edge is balanced (as many triangles of each direction), so
// the sector labels cannot be read locally. Two situations give this: glued coincident facets
// of solids (two cubes sharing a face, seen at the face's diagonal) and collapsed positive sheets
// (SnapMC's doubled '=' facets) crossing or meeting at the edge. In both, the wanted surface
// pairs triangles across the real (non-zero-width) sectors: each solid keeps its own facets,
// and each layer of a collapsed sheet continues through the edge instead of every duplicate
// pair closing up on its own. That is the order in which every group starts with a forward
// triangle.
void pair_edges(State& st) {
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, st.work.size(), 16), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t e = r.begin(); e != r.end(); ++e) {
      Work& ew = st.work[e];
      sort_by_angle(ew, st.fl, st.P);
      order_by_labels(ew, st.fl);
      if (ew.state == EdgeState::Ambiguous) order_groups(ew, st.fl, true);
      match_edge(ew, st.fl);
    }
  });
  for (const auto& ew : st.work)
    if (ew.state == EdgeState::Ambiguous) ++st.res.ambiguous_edges;
}

}  // namespace snapmc::repair::detail
