// make_manifold: pair triangles around every over-used edge by exact angular order, then split
// vertices into fans (union-find over triangle corners). See manifold.hpp for the rule.
#include <snapmc/mesher/manifold.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>
#include <unordered_map>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

namespace snapmc::mesher {
namespace {

// ------------------------------------------------------------------ exact sign of a polynomial
// Values are kept as a list of doubles whose exact sum is the value (error-free transformations:
// two_diff, two_prod via fma). The sign is found by turning the list into a non-overlapping
// expansion (grow-expansion with two_sum) and reading its largest component. Only used when the
// floating-point filter cannot decide, so allocation here is not on the hot path.
using Terms = std::vector<double>;

inline void two_sum(double a, double b, double& x, double& y) {
  x = a + b;
  const double bv = x - a;
  const double av = x - bv;
  y = (a - av) + (b - bv);
}

Terms diff(double a, double b) {
  const double x = a - b;
  const double bv = a - x;
  const double av = x + bv;
  const double y = (a - av) + (bv - b);
  return {x, y};
}

Terms mul(const Terms& p, const Terms& q) {
  Terms r;
  r.reserve(2 * p.size() * q.size());
  for (double a : p)
    for (double b : q) {
      const double x = a * b;
      r.push_back(x);
      r.push_back(std::fma(a, b, -x));
    }
  return r;
}

Terms sub(Terms p, const Terms& q) {
  for (double b : q) p.push_back(-b);
  return p;
}

Terms add(Terms p, const Terms& q) {
  p.insert(p.end(), q.begin(), q.end());
  return p;
}

int sign_of(const Terms& terms) {
  std::vector<double> h;  // non-overlapping, increasing magnitude
  h.reserve(terms.size() + 1);
  for (double b : terms) {
    if (b == 0) continue;
    double q = b;
    std::size_t n = 0;
    for (double e : h) {
      double x, y;
      two_sum(q, e, x, y);
      q = x;
      if (y != 0) h[n++] = y;
    }
    h.resize(n);
    if (q != 0) h.push_back(q);
  }
  if (h.empty()) return 0;
  return h.back() > 0 ? 1 : -1;
}

// sign of (v-u) · ((a-u) × (b-u)): > 0 when b is counter-clockwise from a, seen around the axis
// u→v (right-hand rule), by less than half a turn.
int orient3d(const Point3& u, const Point3& v, const Point3& a, const Point3& b) {
  const double ex = v[0] - u[0], ey = v[1] - u[1], ez = v[2] - u[2];
  const double ax = a[0] - u[0], ay = a[1] - u[1], az = a[2] - u[2];
  const double bx = b[0] - u[0], by = b[1] - u[1], bz = b[2] - u[2];
  const double cx = ay * bz - az * by, cy = az * bx - ax * bz, cz = ax * by - ay * bx;
  const double det = ex * cx + ey * cy + ez * cz;
  const double perm = std::abs(ex) * (std::abs(ay * bz) + std::abs(az * by)) +
                      std::abs(ey) * (std::abs(az * bx) + std::abs(ax * bz)) +
                      std::abs(ez) * (std::abs(ax * by) + std::abs(ay * bx));
  // A generous bound (Shewchuk's is about 7.8e-16 · perm); beyond it the sign is certain.
  const double bound = 1e-14 * perm;
  if (det > bound) return 1;
  if (det < -bound) return -1;
  if (perm == 0) return 0;
  const Terms EX = diff(v[0], u[0]), EY = diff(v[1], u[1]), EZ = diff(v[2], u[2]);
  const Terms AX = diff(a[0], u[0]), AY = diff(a[1], u[1]), AZ = diff(a[2], u[2]);
  const Terms BX = diff(b[0], u[0]), BY = diff(b[1], u[1]), BZ = diff(b[2], u[2]);
  const Terms CX = sub(mul(AY, BZ), mul(AZ, BY));
  const Terms CY = sub(mul(AZ, BX), mul(AX, BZ));
  const Terms CZ = sub(mul(AX, BY), mul(AY, BX));
  return sign_of(add(add(mul(EX, CX), mul(EY, CY)), mul(EZ, CZ)));
}

// exact sign of the 2-D orientation of (u, v, w) projected on coordinates (i, j)
int orient2d(const Point3& u, const Point3& v, const Point3& w, int i, int j) {
  const Terms A = diff(v[i], u[i]), B = diff(w[j], u[j]), C = diff(v[j], u[j]), D = diff(w[i], u[i]);
  return sign_of(sub(mul(A, B), mul(C, D)));
}

// a and b are coplanar with the axis u→v (orient3d == 0). Are they on the same side of the axis
// line (same half-plane)? The plane is projected on a coordinate plane where (u,v,a) stays a
// proper triangle: an affine bijection of the plane, so sides are kept.
bool same_half_plane(const Point3& u, const Point3& v, const Point3& a, const Point3& b) {
  for (int k = 0; k < 3; ++k) {
    const int i = (k + 1) % 3, j = (k + 2) % 3;
    const int sa = orient2d(u, v, a, i, j);
    if (sa != 0) return orient2d(u, v, b, i, j) * sa >= 0;  // b on the axis: count as same
  }
  return true;  // a on the axis line: degenerate triangle, any answer is as good
}

// ----------------------------------------------------------------------------- union-find
class UnionFind {
 public:
  explicit UnionFind(std::size_t n) : parent_(n) { reset(); }
  void reset() { std::iota(parent_.begin(), parent_.end(), std::uint32_t{0}); }
  std::uint32_t find(std::uint32_t x) {
    while (parent_[x] != x) {
      parent_[x] = parent_[parent_[x]];
      x = parent_[x];
    }
    return x;
  }
  void unite(std::uint32_t a, std::uint32_t b) {
    a = find(a);
    b = find(b);
    if (a == b) return;
    if (a < b) std::swap(a, b);
    parent_[a] = b;  // the smallest corner is the root: deterministic numbering
  }

 private:
  std::vector<std::uint32_t> parent_;
};

struct HalfEdge {
  std::uint64_t key;
  std::uint32_t corner;
  bool operator<(const HalfEdge& o) const { return key != o.key ? key < o.key : corner < o.corner; }
};

// Two triangles kept together along edge {a, b}.
struct Pairing {
  std::uint32_t t1, t2, a, b;
};

// A triangle around an unglued edge.
struct Item {
  std::uint32_t t;
  std::uint32_t w;     // third vertex
  bool forward;        // uses the edge from the smaller to the larger index
  std::uint8_t half;   // 0: angle in [0, pi), 1: [pi, 2pi) from the reference triangle
};

enum class EdgeState : std::uint8_t { Determined, Ambiguous, Inconsistent };

struct EdgeWork {
  std::uint32_t u = 0, v = 0;
  std::vector<Item> items;               // angular order (final order once decided)
  std::vector<std::uint32_t> group_end;  // end index of each group of coincident triangles
  EdgeState state = EdgeState::Determined;
  bool start_with_forward_in_group = false;  // for Ambiguous: order inside every group
  std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs;  // (forward t, backward t)
};

// Orders the triangles of one group alternately, starting with the given direction.
void order_group(Item* first, Item* last, bool forward_first) {
  std::vector<Item> f, b;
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

// Sorts the triangles around the edge and decides the order inside coincident groups when the
// neighbouring groups tell the sector labels.
void sort_edge(EdgeWork& ew, const std::vector<Point3>& P) {
  const Point3& U = P[ew.u];
  const Point3& V = P[ew.v];
  auto& items = ew.items;
  std::sort(items.begin(), items.end(), [](const Item& x, const Item& y) { return x.t < y.t; });
  const std::uint32_t ref = items[0].w;
  for (auto& it : items) {
    if (it.w == ref || P[it.w] == P[ref]) {
      it.half = 0;
      continue;
    }
    const int o = orient3d(U, V, P[ref], P[it.w]);
    if (o > 0)
      it.half = 0;
    else if (o < 0)
      it.half = 1;
    else
      it.half = same_half_plane(U, V, P[ref], P[it.w]) ? 0 : 1;
  }
  // exact angle comparison; 0 = same angle
  auto cmp = [&](const Item& x, const Item& y) -> int {
    if (x.half != y.half) return x.half < y.half ? -1 : 1;
    if (x.w == y.w || P[x.w] == P[y.w]) return 0;
    const int o = orient3d(U, V, P[x.w], P[y.w]);
    return o > 0 ? -1 : (o < 0 ? 1 : 0);
  };
  std::stable_sort(items.begin(), items.end(), [&](const Item& x, const Item& y) { return cmp(x, y) < 0; });
  ew.group_end.clear();
  for (std::size_t i = 1; i <= items.size(); ++i)
    if (i == items.size() || cmp(items[i - 1], items[i]) != 0) ew.group_end.push_back(static_cast<std::uint32_t>(i));

  // Sector labels: a forward triangle goes (counter-clockwise) from its back (positive) side to
  // its front; a backward one the other way. Find a group that fixes the label before it.
  const std::size_t ng = ew.group_end.size();
  std::vector<int> nf(ng, 0), nb(ng, 0);
  for (std::size_t g = 0, s = 0; g < ng; s = ew.group_end[g++])
    for (std::size_t i = s; i < ew.group_end[g]; ++i) (items[i].forward ? nf[g] : nb[g])++;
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
  std::vector<int> incoming(ng, 0);  // +1 positive, -1 negative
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
    for (std::size_t g = 0, s = 0; g < ng; s = ew.group_end[g++])
      order_group(items.data() + s, items.data() + ew.group_end[g], false);
    return;
  }
  ew.state = EdgeState::Determined;
  for (std::size_t g = 0, s = 0; g < ng; s = ew.group_end[g++])
    order_group(items.data() + s, items.data() + ew.group_end[g], incoming[g] > 0);
}

// Non-crossing matching around the edge: each forward triangle takes the nearest unmatched
// backward triangle on its clockwise (back) side.
void match_edge(EdgeWork& ew) {
  const std::size_t k = ew.items.size();
  std::vector<std::uint8_t> used(k, 0);
  std::vector<std::size_t> stack;
  for (std::size_t step = 0; step < 2 * k; ++step) {
    const std::size_t i = step % k;
    if (used[i]) continue;
    if (!ew.items[i].forward) {
      // Second time round, an unmatched backward triangle is again the nearest one behind the
      // following forward triangles: move it to the top.
      if (step >= k) stack.erase(std::remove(stack.begin(), stack.end(), i), stack.end());
      stack.push_back(i);
    } else if (!stack.empty()) {
      const std::size_t b = stack.back();
      stack.pop_back();
      used[i] = used[b] = 1;
      ew.pairs.emplace_back(ew.items[i].t, ew.items[b].t);
    }
  }
}

// The triangles [first, last) use one output edge but come from two or more pairs of the input
// edge `ew`: both ends of those pairs fell into the same fans, so the output would use the edge
// twice (a multi-edge of the glued surface). Exchanging the partners of two such pairs
// (f1,b1),(f2,b2) -> (f1,b2),(f2,b1) keeps every triangle paired, hence opens nothing, and
// splits the fan at each end of the edge in two: in the fan around either end the two pairs are
// two links of one cycle or path, and the exchange closes the part between them on itself. Fans
// only ever get finer, so no other edge becomes bad and repeating this ends. Among the
// candidates the exchange that keeps the matching non-crossing in angular order is preferred.
bool swap_pairs(EdgeWork& ew, const HalfEdge* first, const HalfEdge* last) {
  auto in_set = [&](std::uint32_t t) {
    for (const HalfEdge* h = first; h != last; ++h)
      if (h->corner / 3 == t) return true;
    return false;
  };
  std::vector<std::size_t> cand;  // pairs of ew with both triangles on this output edge
  for (std::size_t p = 0; p < ew.pairs.size(); ++p)
    if (in_set(ew.pairs[p].first) && in_set(ew.pairs[p].second)) cand.push_back(p);
  if (cand.size() < 2) return false;
  auto pos = [&](std::uint32_t t) {
    for (std::size_t i = 0; i < ew.items.size(); ++i)
      if (ew.items[i].t == t) return i;
    return ew.items.size();
  };
  // chords (a,b) and (c,d) between distinct positions on the circle cross when exactly one of
  // c, d lies strictly between a and b
  auto crosses = [](std::size_t a, std::size_t b, std::size_t c, std::size_t d) {
    if (a > b) std::swap(a, b);
    const bool ci = a < c && c < b, di = a < d && d < b;
    return ci != di;
  };
  auto crossing_free = [&](std::size_t p, std::size_t q) {
    const std::size_t fp = pos(ew.pairs[p].first), bq = pos(ew.pairs[q].second);
    const std::size_t fq = pos(ew.pairs[q].first), bp = pos(ew.pairs[p].second);
    if (crosses(fp, bq, fq, bp)) return false;
    for (std::size_t r = 0; r < ew.pairs.size(); ++r) {
      if (r == p || r == q) continue;
      const std::size_t a = pos(ew.pairs[r].first), b = pos(ew.pairs[r].second);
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
  std::swap(ew.pairs[bp].second, ew.pairs[bq].second);
  return true;
}

std::uint64_t pair_key(std::uint32_t a, std::uint32_t b) {
  return (std::uint64_t{std::min(a, b)} << 32) | std::max(a, b);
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
  for (std::size_t t = 0; t < nt; ++t)
    for (auto v : T[t])
      if (v >= np)
        throw std::invalid_argument("make_manifold: triangle " + std::to_string(t) + " uses vertex " +
                                    std::to_string(v) + " but the mesh has " + std::to_string(np) + " points");

  ManifoldResult res;
  std::vector<std::uint8_t> degenerate(nt, 0);
  for (std::size_t t = 0; t < nt; ++t) {
    const auto& x = T[t];
    if (x[0] == x[1] || x[1] == x[2] || x[0] == x[2]) {
      degenerate[t] = 1;
      ++res.degenerate_triangles;
    }
  }

  // ---- edges
  std::vector<HalfEdge> he;
  he.reserve(3 * nt);
  for (std::uint32_t t = 0; t < nt; ++t) {
    if (degenerate[t]) continue;
    for (std::uint32_t j = 0; j < 3; ++j) {
      const std::uint32_t a = T[t][j], b = T[t][(j + 1) % 3];
      he.push_back({pair_key(a, b), 3 * t + j});
    }
  }
  tbb::parallel_sort(he.begin(), he.end());

  std::vector<Pairing> pairings;
  pairings.reserve(he.size() / 2);
  std::vector<EdgeWork> work;
  for (std::size_t i = 0; i < he.size();) {
    std::size_t j = i + 1;
    while (j < he.size() && he[j].key == he[i].key) ++j;
    const auto u = static_cast<std::uint32_t>(he[i].key >> 32);
    const auto v = static_cast<std::uint32_t>(he[i].key & 0xffffffffu);
    if (j - i == 2) {
      const std::uint32_t c1 = he[i].corner, c2 = he[i + 1].corner;
      if (T[c1 / 3][c1 % 3] != T[c2 / 3][c2 % 3]) {
        pairings.push_back({c1 / 3, c2 / 3, u, v});
      } else {
        ++res.edges_unglued;  // same direction: cannot be kept together without flipping one
        ++res.edges_opened;
        res.unpaired_triangles += 2;
      }
    } else if (j - i > 2) {
      EdgeWork ew;
      ew.u = u;
      ew.v = v;
      for (std::size_t k = i; k < j; ++k) {
        const std::uint32_t c = he[k].corner, t = c / 3, jj = c % 3;
        Item it{};
        it.t = t;
        it.forward = T[t][jj] == u;
        it.w = T[t][(jj + 2) % 3];
        ew.items.push_back(it);
      }
      work.push_back(std::move(ew));
    }
    i = j;
  }
  res.edges_unglued += work.size();

  // ---- sort around the unglued edges (parallel), then settle the ambiguous ones
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, work.size(), 16), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t e = r.begin(); e != r.end(); ++e) sort_edge(work[e], P);
  });
  // Every group around an ambiguous edge is balanced (as many triangles of each direction), so
  // the sector labels cannot be read locally. Two situations give this: glued coincident facets
  // of solids (two cubes sharing a face, seen at the face's diagonal) and collapsed positive sheets
  // (SnapMC's doubled '=' facets) crossing or meeting at the edge. In both, the wanted surface
  // pairs triangles across the real (non-zero-width) sectors: each solid keeps its own facets,
  // and each layer of a collapsed sheet continues through the edge instead of every duplicate
  // pair closing up on its own. That is the order in which every group starts with a forward
  // triangle.
  for (auto& ew : work) {
    if (ew.state != EdgeState::Ambiguous) continue;
    ++res.ambiguous_edges;
    for (std::size_t g = 0, s = 0; g < ew.group_end.size(); s = ew.group_end[g++])
      order_group(ew.items.data() + s, ew.items.data() + ew.group_end[g], true);
  }
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, work.size(), 64), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t e = r.begin(); e != r.end(); ++e) match_edge(work[e]);
  });
  const std::size_t direct_pairings = pairings.size();
  std::unordered_map<std::uint64_t, std::uint32_t> work_of_edge;
  work_of_edge.reserve(work.size());
  for (std::size_t e = 0; e < work.size(); ++e) work_of_edge.emplace(pair_key(work[e].u, work[e].v), std::uint32_t(e));
  std::vector<std::uint8_t> flipped(work.size(), 0);

  // ---- split vertices into fans; repeat with detached corners until every edge is manifold
  auto corner_of = [&](std::uint32_t t, std::uint32_t v) -> std::uint32_t {
    return T[t][0] == v ? 3 * t : (T[t][1] == v ? 3 * t + 1 : 3 * t + 2);
  };
  std::vector<std::uint8_t> cut(3 * nt, 0);
  UnionFind uf(3 * nt);
  std::vector<std::uint32_t> corner_vertex(3 * nt);
  std::vector<std::uint32_t> source;
  int detach_rounds = 0;  // rounds that detached corners: after a few, detach both corners
  for (int round = 0;; ++round) {
    pairings.resize(direct_pairings);
    for (const auto& ew : work)
      for (auto [f, b] : ew.pairs) pairings.push_back({f, b, ew.u, ew.v});
    uf.reset();
    for (const auto& p : pairings) {
      for (std::uint32_t x : {p.a, p.b}) {
        const std::uint32_t c1 = corner_of(p.t1, x), c2 = corner_of(p.t2, x);
        if (!cut[c1] && !cut[c2]) uf.unite(c1, c2);
      }
    }
    // Number the fans: the first fan of a vertex keeps its index, others are appended in order of
    // their smallest corner.
    std::vector<std::uint32_t> root_vertex(3 * nt, std::numeric_limits<std::uint32_t>::max());
    std::vector<std::uint8_t> taken(np, 0);
    source.resize(np);
    std::iota(source.begin(), source.end(), std::uint32_t{0});
    for (std::uint32_t c = 0; c < 3 * nt; ++c) {
      const std::uint32_t r = uf.find(c);
      if (root_vertex[r] == std::numeric_limits<std::uint32_t>::max()) {
        const std::uint32_t v = T[c / 3][c % 3];
        if (!taken[v]) {
          taken[v] = 1;
          root_vertex[r] = v;
        } else {
          root_vertex[r] = static_cast<std::uint32_t>(source.size());
          source.push_back(v);
        }
      }
      corner_vertex[c] = root_vertex[r];
    }

    // check: output edges with > 2 triangles or two in the same direction
    std::vector<HalfEdge> oh;
    oh.reserve(3 * nt);
    for (std::uint32_t t = 0; t < nt; ++t)
      for (std::uint32_t j = 0; j < 3; ++j)
        oh.push_back({pair_key(corner_vertex[3 * t + j], corner_vertex[3 * t + (j + 1) % 3]), 3 * t + j});
    tbb::parallel_sort(oh.begin(), oh.end());
    std::uint64_t detached = 0, flips = 0;
    // Pass 0 only re-pairs ambiguous edges; pass 1 swaps partners of two pairs that share both
    // ends (never opens an edge); pass 2 detaches corners, each only if the passes before it
    // changed nothing.
    for (int pass = 0; pass < 3 && flips == 0; ++pass)
    for (std::size_t i = 0; i < oh.size();) {
      std::size_t j = i + 1;
      while (j < oh.size() && oh[j].key == oh[i].key) ++j;
      const std::size_t k = j - i;
      const bool bad = k > 2 || (k == 2 && corner_vertex[oh[i].corner] == corner_vertex[oh[i + 1].corner]);
      // A balanced (ambiguous) input edge paired across its real sectors can make the two layers
      // of a collapsed sheet meet twice at a chord whose ends are on the sheet's rim: pair it the
      // other way (each duplicate pair closes up at this edge, cutting the sheet in two thin
      // closed surfaces) before detaching anything.
      const std::uint32_t c0 = oh[i].corner;
      const auto f = bad ? work_of_edge.find(pair_key(T[c0 / 3][c0 % 3], T[c0 / 3][(c0 % 3 + 1) % 3]))
                         : work_of_edge.end();
      if (bad) {
        if (pass == 0 && f != work_of_edge.end() && work[f->second].state == EdgeState::Ambiguous &&
            !flipped[f->second]) {
          EdgeWork& ew = work[f->second];
          flipped[f->second] = 1;
          for (std::size_t g = 0, s0 = 0; g < ew.group_end.size(); s0 = ew.group_end[g++])
            order_group(ew.items.data() + s0, ew.items.data() + ew.group_end[g], false);
          ew.pairs.clear();
          match_edge(ew);
          ++flips;
          i = j;
          continue;
        }
      }
      if (bad && pass == 1 && f != work_of_edge.end() && swap_pairs(work[f->second], oh.data() + i, oh.data() + j)) {
        ++flips;
        ++res.pairs_exchanged;
        i = j;
        continue;
      }
      if (bad && pass == 2) {
        // Keep the first two triangles if they use the edge in opposite directions, else the
        // first only; detach the others at the edge's start corner (and, after many rounds,
        // at both corners so the loop must end).
        std::size_t keep = 1;
        for (std::size_t m = i + 1; m < j; ++m)
          if (corner_vertex[oh[m].corner] != corner_vertex[oh[i].corner]) {
            std::swap(oh[i + 1], oh[m]);
            keep = 2;
            break;
          }
        for (std::size_t m = i + keep; m < j; ++m) {
          const std::uint32_t c = oh[m].corner;
          if (!cut[c]) {
            cut[c] = 1;
            ++detached;
          }
          if (detach_rounds > 4) {
            const std::uint32_t c2 = 3 * (c / 3) + (c % 3 + 1) % 3;
            if (!cut[c2]) {
              cut[c2] = 1;
              ++detached;
            }
          }
        }
      }
      i = j;
    }
    res.corners_detached += detached;
    if (detached > 0) ++detach_rounds;
    // Ends without the cap: flips happen once per ambiguous edge, exchanges only split fans and
    // cuts only add up; the cap only bounds the work on a pathological input.
    if ((detached == 0 && flips == 0) || round > 200) break;
  }
  for (const auto& ew : work)
    if (2 * ew.pairs.size() != ew.items.size()) {
      ++res.edges_opened;
      res.unpaired_triangles += ew.items.size() - 2 * ew.pairs.size();
    }

  // ---- output
  SurfaceMesh& out = res.mesh;
  out.points.resize(source.size());
  for (std::size_t i = 0; i < source.size(); ++i) out.points[i] = P[source[i]];
  if (in.normals.size() == np) {
    out.normals.resize(source.size());
    for (std::size_t i = 0; i < source.size(); ++i) out.normals[i] = in.normals[source[i]];
  }
  out.triangles.resize(nt);
  for (std::size_t t = 0; t < nt; ++t)
    for (std::size_t j = 0; j < 3; ++j) out.triangles[t][j] = corner_vertex[3 * t + j];

  std::vector<std::uint32_t> copies(np, 0);
  for (auto s : source) ++copies[s];
  for (std::size_t v = 0; v < np; ++v)
    if (copies[v] > 1) ++res.vertices_split;
  res.vertices_added = source.size() - np;

  if (options.separate > 0) {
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

}  // namespace snapmc::mesher
