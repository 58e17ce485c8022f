// The fans around each vertex: corners linked through the edges kept together (an edge with two
// triangles in opposite directions, or a pair of an unglued edge), by a union-find local to the
// vertex. Phase A settles the common vertex by a branch-free test; phase B does the vertices that
// had to wait for the pairing of their unglued edges.
#include "manifold/internal.hpp"

#include <algorithm>
#include <bit>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace snapmc::repair::detail {
namespace {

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

// Fast test for the common vertex: no degenerate triangle, and every edge at v has exactly two
// triangles in opposite directions that chain all corners into one cycle (a closed disk).
// Then v has one fan and no special edge. Branch-free fixed-width compares (d <= 16).
bool simple(const State& st, std::uint32_t v) {
  const std::uint32_t b = st.voff[v], d = st.voff[v + 1] - b;
  if (d < 3 || d > 16) return false;
  const std::uint32_t* L = st.vc.data() + b;
  std::uint32_t na[16], nb[16];
  for (std::uint32_t i = 0; i < d; ++i) {
    const std::uint32_t c = L[i], t = c / 3, j = c % 3;
    const auto& x = st.T[t];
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
}

// The half-edges at v (both those leaving and those entering it), sorted by (other vertex,
// half-edge); degenerate triangles left out (their corners are fans of their own).
void gather(const State& st, std::uint32_t v, std::vector<Entry>& ent) {
  const std::uint32_t b = st.voff[v], d = st.voff[v + 1] - b;
  const std::uint32_t* L = st.vc.data() + b;
  ent.clear();
  for (std::uint32_t i = 0; i < d; ++i) {
    const std::uint32_t c = L[i], t = c / 3, j = c % 3;
    const auto& x = st.T[t];
    if (x[0] == x[1] || x[1] == x[2] || x[0] == x[2]) continue;  // degenerate: a fan of its own
    const std::uint32_t h_in = 3 * t + (j + 2) % 3;
    ent.push_back({x[(j + 1) % 3], c, i});
    ent.push_back({x[(j + 2) % 3], h_in, i});
  }
  std::sort(ent.begin(), ent.end(), [](const Entry& x, const Entry& y) { return x.w != y.w ? x.w < y.w : x.h < y.h; });
}

// Whether triangle t's corner at vertex w is detached (t then no longer shares its edges at w,
// so neither end of such an edge links through t).
bool cut_at(const State& st, std::uint32_t t, std::uint32_t w) {
  if (st.cut.empty()) return false;
  const auto& x = st.T[t];
  return st.is_cut(3 * t + (x[0] == w ? 0 : x[1] == w ? 1 : 2));
}

// Links the corners of v around the edge {v, w} (its half-edges ent[i, j)) after its pairing.
template <class Link>
void link_pairs(const State& st, std::uint32_t v, std::uint32_t w, const Entry* ent, std::size_t i, std::size_t j,
                Link&& link) {
  const Work* ew = find_work(st, v, w);
  assert(ew && ew->k == j - i);
  const Pair* pairs = st.fl.pairs.data() + ew->off;
  for (std::uint32_t p = 0; p < ew->npairs; ++p) {
    std::size_t m1 = j, m2 = j;
    for (std::size_t m = i; m < j; ++m) {
      if (ent[m].h / 3 == pairs[p].first) m1 = m;
      if (ent[m].h / 3 == pairs[p].second) m2 = m;
    }
    assert(m1 < j && m2 < j);
    if (!cut_at(st, pairs[p].first, w) && !cut_at(st, pairs[p].second, w)) link(ent[m1].i, ent[m2].i);
  }
}

// Fans around v from its gathered half-edges (ent[0, ne), sorted) and corner list L[0, d): the
// corners linked through edges kept together (two triangles in opposite directions, or a pair
// of an unglued edge once `use_work`), skipping detached corners. s.root[i] is the smallest
// corner-list index of the fan of corner i. With `rec`, records the special edges {v, w > v}.
// Returns the number of fans, or 0 when v has an unglued edge and !use_work (it must wait).
std::uint32_t fans_from(const State& st, std::uint32_t v, const Entry* ent, std::size_t ne, const std::uint32_t* L,
                        std::uint32_t d, Scratch& s, Local* rec, bool use_work) {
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
    if (st.is_cut(L[i1]) || st.is_cut(L[i2])) return;
    std::uint32_t ra = find(i1), rb = find(i2);
    if (ra == rb) return;
    if (ra > rb) std::swap(ra, rb);
    root[rb] = ra;
    --fans;
  };
  auto leaves = [&](std::size_t m) { return ent[m].h == L[ent[m].i]; };  // the half-edge starts at v
  bool waiting = false;
  for (std::size_t i = 0; i < ne;) {
    const std::uint32_t w = ent[i].w;
    std::size_t j = i + 1;
    while (j < ne && ent[j].w == w) ++j;
    const std::size_t k = j - i;
    if (k == 2 && leaves(i) != leaves(i + 1)) {
      if (!cut_at(st, ent[i].h / 3, w) && !cut_at(st, ent[i + 1].h / 3, w)) link(ent[i].i, ent[i + 1].i);
    } else if (k >= 2) {
      if (rec && w > v) {
        rec->recs.push_back({v, w, static_cast<std::uint32_t>(rec->hs.size()), static_cast<std::uint32_t>(k)});
        for (std::size_t m = i; m < j; ++m) rec->hs.push_back(ent[m].h);
      }
      if (k >= 3) {
        if (!use_work)
          waiting = true;
        else
          link_pairs(st, v, w, ent, i, j, link);
      }
    }
    i = j;
  }
  if (waiting) return 0;
  for (std::uint32_t i = 0; i < d; ++i) root[i] = find(i);
  assert(fans >= 1 || d == 0);
  return fans;
}

std::uint32_t general(const State& st, std::uint32_t v, Scratch& s, Local* rec, bool use_work) {
  gather(st, v, s.ent);
  const std::uint32_t b = st.voff[v], d = st.voff[v + 1] - b;
  return fans_from(st, v, s.ent.data(), s.ent.size(), st.vc.data() + b, d, s, rec, use_work);
}

void store_split(Local& loc, std::uint32_t v, const std::vector<std::uint32_t>& root) {
  loc.split.push_back({v, static_cast<std::uint32_t>(loc.roots.size())});
  loc.roots.insert(loc.roots.end(), root.begin(), root.end());
}

}  // namespace

void fans_phase_a(State& st) {
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, st.np, 2048), [&](const tbb::blocked_range<std::size_t>& r) {
    Local& loc = st.locals.local();
    Scratch& s = scratch();
    for (std::size_t vv = r.begin(); vv != r.end(); ++vv) {
      const auto v = static_cast<std::uint32_t>(vv);
      if (st.voff[v] == st.voff[v + 1] || simple(st, v)) continue;
      const std::uint32_t fans = general(st, v, s, &loc, false);
      if (fans == 0) {
        // keep what was gathered: phase B and later rounds would otherwise fetch it again from
        // scattered memory
        loc.pending.push_back(v);
        loc.pend_eoff.push_back(static_cast<std::uint32_t>(loc.pend_ent.size()));
        loc.pend_loff.push_back(static_cast<std::uint32_t>(loc.pend_L.size()));
        loc.pend_ent.insert(loc.pend_ent.end(), s.ent.begin(), s.ent.end());
        loc.pend_L.insert(loc.pend_L.end(), st.vc.data() + st.voff[v], st.vc.data() + st.voff[v + 1]);
      } else if (fans > 1) {
        store_split(loc, v, s.root);
      }
    }
  });
}

void fans_phase_b(State& st) {
  auto& pend = st.pend;
  for (const Local& loc : st.locals)
    for (std::size_t q = 0; q < loc.pending.size(); ++q) {
      const std::size_t e1 = q + 1 < loc.pend_eoff.size() ? loc.pend_eoff[q + 1] : loc.pend_ent.size();
      pend.push_back({loc.pending[q], loc.pend_ent.data() + loc.pend_eoff[q],
                      static_cast<std::uint32_t>(e1 - loc.pend_eoff[q]), loc.pend_L.data() + loc.pend_loff[q]});
    }
  std::sort(pend.begin(), pend.end(), [](const Pend& x, const Pend& y) { return x.v < y.v; });
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, pend.size(), 64), [&](const tbb::blocked_range<std::size_t>& r) {
    Local& loc = st.locals.local();
    Scratch& s = scratch();
    for (std::size_t q = r.begin(); q != r.end(); ++q)
      if (fans_from(st, pend[q].v, pend[q].ent, pend[q].ne, pend[q].L, st.degree(pend[q].v), s, nullptr, true) > 1)
        store_split(loc, pend[q].v, s.root);
  });
  // split vertices, ascending, with their roots in one store
  std::vector<std::pair<const Local*, SplitRec>> all;
  for (const Local& loc : st.locals)
    for (const SplitRec& r : loc.split) all.emplace_back(&loc, r);
  std::sort(all.begin(), all.end(), [](const auto& x, const auto& y) { return x.second.v < y.second.v; });
  st.split.reserve(all.size());
  for (const auto& [loc, r] : all) {
    const std::uint32_t d = st.degree(r.v);
    st.split.push_back({r.v, static_cast<std::uint32_t>(st.roots.size())});
    st.roots.insert(st.roots.end(), loc->roots.begin() + r.off, loc->roots.begin() + r.off + d);
  }
}

std::uint32_t fans_of(const State& st, std::uint32_t v, Scratch& s) {
  const auto it =
      std::lower_bound(st.pend.begin(), st.pend.end(), v, [](const Pend& p, std::uint32_t x) { return p.v < x; });
  if (it == st.pend.end() || it->v != v) return general(st, v, s, nullptr, true);
  return fans_from(st, v, it->ent, it->ne, it->L, st.degree(v), s, nullptr, true);
}

}  // namespace snapmc::repair::detail
