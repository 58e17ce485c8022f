// The straightforward method of repair/manifold.hpp (see reference_manifold.hpp).
#include "reference_manifold.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <set>
#include <utility>
#include <vector>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

namespace snapmc::testref {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using u32 = std::uint32_t;
K::Point_3 kp(const Point3& p) { return {p[0], p[1], p[2]}; }

struct Tri {
  u32 t;
  bool forward;  // uses the edge from its smaller to its larger vertex
};
struct Edge {                            // an input edge {u < v} with >= 3 triangles
  std::vector<std::vector<Tri>> groups;  // coincident triangles, in angular order
  int mode = 0;                          // 0 labels decide, 1 ambiguous, 2 inconsistent
  bool flipped = false;
  std::vector<Tri> seq;                  // the triangles in angular order, groups ordered
  std::vector<std::pair<u32, u32>> pairs;  // (forward, backward), in the order described
};

// Angular order about u -> v from direction r (exact): (half turn, then counter-clockwise).
std::vector<std::vector<Tri>> angular_groups(const std::vector<Point3>& P, u32 u, u32 v, std::vector<std::pair<u32, Tri>> w) {
  std::sort(w.begin(), w.end(), [](auto& a, auto& b) { return a.second.t < b.second.t; });
  const K::Point_3 U = kp(P[u]), V = kp(P[v]), R = kp(P[w[0].first]);
  auto half = [&](u32 x) {
    const K::Point_3 X = kp(P[x]);
    const auto o = CGAL::orientation(U, V, R, X);
    if (o != CGAL::ZERO) return o == CGAL::POSITIVE ? 0 : 1;
    if (X == R || CGAL::collinear(U, V, R)) return 0;
    return CGAL::coplanar_orientation(U, V, R, X) == CGAL::NEGATIVE ? 1 : 0;
  };
  auto before = [&](u32 x, u32 y) {  // x strictly before y
    if (half(x) != half(y)) return half(x) < half(y);
    return P[x] != P[y] && CGAL::orientation(U, V, kp(P[x]), kp(P[y])) == CGAL::POSITIVE;
  };
  std::stable_sort(w.begin(), w.end(), [&](auto& a, auto& b) { return before(a.first, b.first); });
  std::vector<std::vector<Tri>> g;
  for (std::size_t i = 0; i < w.size(); ++i) {
    if (i == 0 || before(w[i - 1].first, w[i].first)) g.emplace_back();
    g.back().push_back(w[i].second);
  }
  return g;
}

// Orders the groups (coincident triangles alternate, each direction by triangle, starting with
// forward when the sector before the group is positive) and matches across the back sides.
void arrange(Edge& e) {
  const std::size_t ng = e.groups.size();
  std::vector<int> d(ng, 0), incoming(ng, 0);
  for (std::size_t g = 0; g < ng; ++g)
    for (const Tri& x : e.groups[g]) d[g] += x.forward ? 1 : -1;
  std::vector<std::size_t> unb;  // unbalanced groups: consistent iff their d are +-1, alternating
  for (std::size_t g = 0; g < ng; ++g)
    if (d[g] != 0) unb.push_back(g);
  bool ok = !unb.empty();
  for (std::size_t i = 0; ok && i < unb.size(); ++i)
    ok = std::abs(d[unb[i]]) == 1 && d[unb[i]] != d[unb[(i + 1) % unb.size()]];
  if (e.seq.empty()) e.mode = unb.empty() ? 1 : (ok ? 0 : 2);
  for (std::size_t g = 0; g < ng && e.mode == 0; ++g)  // label = that of the next unbalanced group
    for (std::size_t s = 0; s < ng && incoming[g] == 0; ++s) incoming[g] = d[(g + s) % ng];
  e.seq.clear();
  for (std::size_t g = 0; g < ng; ++g) {
    std::vector<Tri> f, b;
    for (const Tri& x : e.groups[g]) (x.forward ? f : b).push_back(x);
    bool want_f = e.mode == 0 ? incoming[g] > 0 : (e.mode == 1 && !e.flipped);
    for (std::size_t i = 0, j = 0; i < f.size() || j < b.size(); want_f = !want_f)
      e.seq.push_back((want_f && i < f.size()) || j >= b.size() ? f[i++] : b[j++]);
  }
  // cyclic matching: an unmatched forward triangle takes the unmatched one before it if backward
  const std::size_t k = e.seq.size();
  std::vector<int> mate(k, -1);
  std::vector<std::pair<std::size_t, std::pair<u32, u32>>> keyed;
  for (bool any = true; any;) {
    any = false;
    std::vector<std::size_t> open;
    for (std::size_t i = 0; i < k; ++i)
      if (mate[i] < 0) open.push_back(i);
    for (std::size_t q = 0; q < open.size() && open.size() > 1; ++q) {
      const std::size_t i = open[q], p = open[(q + open.size() - 1) % open.size()];
      if (!e.seq[i].forward || e.seq[p].forward || mate[p] >= 0 || mate[i] >= 0) continue;
      mate[i] = static_cast<int>(p), mate[p] = static_cast<int>(i), any = true;
      keyed.push_back({p < i ? i : i + k, {e.seq[i].t, e.seq[p].t}});
    }
  }
  std::sort(keyed.begin(), keyed.end());
  e.pairs.clear();
  for (auto& kv : keyed) e.pairs.push_back(kv.second);
}

// Exchange of step 4 at edge e for the bad output edge with triangles `ts`.
bool exchange_partners(Edge& e, const std::set<u32>& ts) {
  std::vector<std::size_t> cand;
  for (std::size_t p = 0; p < e.pairs.size(); ++p)
    if (ts.count(e.pairs[p].first) && ts.count(e.pairs[p].second)) cand.push_back(p);
  if (cand.size() < 2) return false;
  auto pos = [&](u32 t) { return std::find_if(e.seq.begin(), e.seq.end(), [&](const Tri& x) { return x.t == t; }) - e.seq.begin(); };
  auto cross = [](auto a, auto b, auto c, auto dd) { return (std::min(a, b) < c && c < std::max(a, b)) != (std::min(a, b) < dd && dd < std::max(a, b)); };
  auto free_of_crossings = [&](std::size_t p, std::size_t q) {
    const auto f1 = pos(e.pairs[p].first), b2 = pos(e.pairs[q].second), f2 = pos(e.pairs[q].first), b1 = pos(e.pairs[p].second);
    if (cross(f1, b2, f2, b1)) return false;
    for (std::size_t r = 0; r < e.pairs.size(); ++r)
      if (r != p && r != q && (cross(f1, b2, pos(e.pairs[r].first), pos(e.pairs[r].second)) || cross(f2, b1, pos(e.pairs[r].first), pos(e.pairs[r].second))))
        return false;
    return true;
  };
  std::pair<std::size_t, std::size_t> best{cand[0], cand[1]};  // the first crossing-free one, if any
  for (std::size_t x = 0, found = 0; x < cand.size() && !found; ++x)
    for (std::size_t y = x + 1; y < cand.size() && !found; ++y)
      if ((found = free_of_crossings(cand[x], cand[y]))) best = {cand[x], cand[y]};
  std::swap(e.pairs[best.first].second, e.pairs[best.second].second);
  return true;
}

}  // namespace

repair::ManifoldResult reference_manifold(const SurfaceMesh& in, const repair::ManifoldOptions& options) {
  const auto& P = in.points;
  const auto& T = in.triangles;
  const std::size_t np = P.size(), nc = 3 * T.size();
  repair::ManifoldResult res;
  auto corner_of = [&](u32 t, u32 x) { return 3 * t + static_cast<u32>(std::find(T[t].begin(), T[t].end(), x) - T[t].begin()); };
  auto next = [](u32 h) { return 3 * (h / 3) + (h % 3 + 1) % 3; };
  // 1.-2. all half-edges by edge (std::map, half-edges ascending), degenerate triangles left out
  std::map<std::pair<u32, u32>, std::vector<u32>> he;
  for (u32 h = 0; h < nc; ++h) {
    const auto& x = T[h / 3];
    if (x[0] == x[1] || x[1] == x[2] || x[0] == x[2]) {
      res.degenerate_triangles += h % 3 == 0;
      continue;
    }
    he[std::minmax(x[h % 3], x[(h % 3 + 1) % 3])].push_back(h);
  }
  std::map<std::pair<u32, u32>, Edge> unglued;
  std::vector<std::pair<u32, u32>> special;  // edges with >= 3 triangles or 2 in the same direction
  for (auto& [uv, hs] : he) {
    if (hs.size() == 2 && T[hs[0] / 3][hs[0] % 3] != T[hs[1] / 3][hs[1] % 3]) continue;
    if (hs.size() < 2) continue;
    special.push_back(uv);
    if (hs.size() == 2) continue;
    std::vector<std::pair<u32, Tri>> w;
    for (u32 h : hs) w.push_back({T[h / 3][(h % 3 + 2) % 3], Tri{h / 3, T[h / 3][h % 3] == uv.first}});
    Edge& e = unglued[uv];
    e.groups = angular_groups(P, uv.first, uv.second, w);
    arrange(e);
    res.ambiguous_edges += e.mode == 1;
  }
  res.edges_unglued = special.size();
  std::vector<std::uint8_t> cut(nc, 0);
  std::vector<u32> out_index(nc), source;
  int detach_rounds = 0;
  for (int round = 0;; ++round) {
    // 3. union-find over all corners (root = smallest corner), numbering by a scan over corners
    std::vector<u32> root(nc);
    std::iota(root.begin(), root.end(), 0u);
    auto find = [&](u32 c) { while (root[c] != c) c = root[c]; return c; };
    auto link = [&](u32 a, u32 b) {
      if (cut[a] || cut[b]) return;
      const u32 ra = find(a), rb = find(b);
      root[std::max(ra, rb)] = std::min(ra, rb);
    };
    // A triangle detached at either end of the edge no longer shares it: neither end links.
    auto link_edge = [&](std::pair<u32, u32> uv, u32 t1, u32 t2) {
      const u32 a1 = corner_of(t1, uv.first), a2 = corner_of(t2, uv.first);
      const u32 b1 = corner_of(t1, uv.second), b2 = corner_of(t2, uv.second);
      if (cut[a1] || cut[a2] || cut[b1] || cut[b2]) return;
      link(a1, a2);
      link(b1, b2);
    };
    for (auto& [uv, hs] : he)
      if (hs.size() == 2 && T[hs[0] / 3][hs[0] % 3] != T[hs[1] / 3][hs[1] % 3]) link_edge(uv, hs[0] / 3, hs[1] / 3);
    for (auto& [uv, e] : unglued)
      for (auto& [f, b] : e.pairs) link_edge(uv, f, b);
    std::vector<u32> fans(np, 0);
    source.assign(np, 0);
    std::iota(source.begin(), source.end(), 0u);
    for (u32 c = 0; c < nc; ++c) {
      const u32 v = T[c / 3][c % 3];
      if (find(c) != c) {
        out_index[c] = out_index[find(c)];
      } else {
        out_index[c] = fans[v]++ == 0 ? v : static_cast<u32>(source.size());
        if (out_index[c] != v) source.push_back(v);
      }
    }
    res.vertices_split = static_cast<std::uint64_t>(std::count_if(fans.begin(), fans.end(), [](u32 n) { return n > 1; }));
    // 4. the check: output edges with > 2 triangles or 2 in the same direction, and their repairs
    std::vector<std::pair<std::pair<u32, u32>, std::vector<u32>>> bad;
    for (auto uv : special) {
      std::map<std::pair<u32, u32>, std::vector<u32>> by_out;
      for (u32 h : he[uv]) by_out[std::minmax(out_index[h], out_index[next(h)])].push_back(h);
      for (auto& [o, hs] : by_out)
        if (hs.size() > 2 || (hs.size() == 2 && out_index[hs[0]] == out_index[hs[1]])) bad.push_back({uv, hs});
    }
    std::uint64_t flips = 0, exchanges = 0, detached = 0;
    for (auto& [uv, hs] : bad)  // re-pair an ambiguous edge the other way, once
      if (unglued.count(uv) && unglued[uv].mode == 1 && !unglued[uv].flipped) {
        unglued[uv].flipped = true;
        arrange(unglued[uv]);
        ++flips;
      }
    for (auto& [uv, hs] : bad) {  // or exchange partners
      std::set<u32> ts;
      for (u32 h : hs) ts.insert(h / 3);
      if (flips == 0 && unglued.count(uv) && exchange_partners(unglued[uv], ts)) ++exchanges;
    }
    for (auto& [uv, hs] : bad) {  // or detach all but the first (two, if opposite) half-edges
      if (flips + exchanges > 0) break;
      auto other = std::find_if(hs.begin() + 1, hs.end(), [&](u32 h) { return out_index[h] != out_index[hs[0]]; });
      if (other != hs.end()) std::swap(hs[1], *other);
      for (std::size_t m = other != hs.end() ? 2 : 1; m < hs.size(); ++m)
        for (u32 c : {hs[m], next(hs[m])})
          if ((c == hs[m] || detach_rounds > 4) && !cut[c]) cut[c] = 1, ++detached;
    }
    res.pairs_exchanged += exchanges;
    res.corners_detached += detached;
    if (detached > 0) ++detach_rounds;
    if ((detached == 0 && flips + exchanges == 0) || round > 200) break;
  }
  for (auto uv : special) {  // a triangle left unpaired at an edge is a boundary edge of its own
    const std::size_t unpaired = unglued.count(uv) ? he[uv].size() - 2 * unglued[uv].pairs.size() : 2;
    res.edges_opened += unpaired > 0;
    res.unpaired_triangles += unpaired;
  }
  // output: the same triangles renumbered, one point per copy, `separate` along the fan normal
  SurfaceMesh& out = res.mesh;
  for (u32 t = 0; 3 * t < nc; ++t) out.triangles.push_back({out_index[3 * t], out_index[3 * t + 1], out_index[3 * t + 2]});
  for (u32 s : source) out.points.push_back(P[s]);
  if (in.normals.size() == np)
    for (u32 s : source) out.normals.push_back(in.normals[s]);
  res.vertices_added = source.size() - np;
  std::vector<std::array<double, 3>> nsum(source.size(), {0.0, 0.0, 0.0});
  std::vector<u32> copies(np, 0);
  for (u32 s : source) ++copies[s];
  for (std::size_t t = 0; t < T.size(); ++t) {
    const Point3 &a = P[T[t][0]], &b = P[T[t][1]], &c = P[T[t][2]];
    const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
    for (u32 x : out.triangles[t])
      for (int d = 0; d < 3; ++d) nsum[x][d] += n[d];
  }
  for (std::size_t i = 0; i < source.size() && options.separate > 0; ++i) {
    const auto& n = nsum[i];
    const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (copies[source[i]] >= 2 && len > 0)
      for (int d = 0; d < 3; ++d) out.points[i][d] += options.separate * n[d] / len;
  }
  res.source_point = std::move(source);
  return res;
}

}  // namespace snapmc::testref
