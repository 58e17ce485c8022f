// After pass 3, with keep_components: the rules that need to know what the triangles use. A round
// finds every vertex that breaks one, makes it strict again, and the driver counts again, until a
// round finds none (the changed set only grows, so this ends; at worst every vertex has its
// original label, and the surface is the unsnapped one with clamped crossings). Together they keep
// every point of the unsnapped surface within one grid unit (the smallest spacing, "reach") of the
// output:
//  (a) unused: a snapped vertex that no triangle uses has left its piece of surface without any
//      output nearby: it is protected.
//  (b) used '=': an original '=' vertex that the unsnapped surface uses and no triangle uses any
//      more (snapping a neighbour flattened its cells): the snapped vertices of its 8 cells are
//      protected, so those cells have their original labels again.
//  (c) reach: a crossing of the unsnapped surface on edge (u, w) with u snapped lies farther than
//      reach from u's snap-back point, and from w's if w snapped too (a sliver thinner than a cell
//      that snapping folded onto one side): u is protected.
//  (d) flat: a flat duplicate pair (§5, Fig. 5: a sheet collapsed onto itself, which the manifold
//      repair can only cut off as a pillow) gets one strict '+' corner, so both cells enclose
//      volume again: a snapped '+' corner is protected, failing that an original '=' corner is
//      "lifted" to '+', failing that a snapped '-' corner is protected (see thicken).
//  (e) cells: in a cell whose labels snapping changed, every triangle of the unsnapped surface
//      lies within reach of the output (cell_rule): its corners stand for output vertices within
//      reach (by (a)-(c)), and either those form a vertex, edge or triangle of the output, so the
//      triangle lies within reach of it, or the exact test against the output vertices around
//      passes; else the cell's snapped corners are protected.
// Cells whose labels did not change have their unsnapped triangles, corners moved along their
// edges by at most max(γ·L, half a grid unit) (the clamp, kept_fraction in crossing.hpp), so
// (a)-(e) bound the directed Hausdorff distance from the unsnapped surface to the output by one
// grid unit, on any grid whose γ·(largest spacing) is at most the smallest spacing. Protected and
// lifted vertices are in s.protect, so their crossings closer than γ·L move out to kept_fraction
// of the edge (a lifted vertex's crossings lie on it, at 0, and all move out): every crossing
// still lies in [γ, 1-γ] of its edge, the paper's precondition.
// Protection goes through protect_connected, so no component splits (components.cpp).
//
// Cost: the first round reads the '=' lanes of each row and the cells whose labels differ from
// the original ones (a label word at a time), later rounds only the rows and columns within two
// steps of a change; (e) is decided by the table alone for most cells (a pure function of the two
// codes, cached), geometry only for the rest. The changes are applied serially in increasing
// vertex order, the flat faces in the count pass's cell order, so the result does not depend on
// the thread count.

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <type_traits>
#include <unordered_map>
#include <vector>

#include <tbb/enumerable_thread_specific.h>

#include "grid/crossing.hpp"
#include "grid/keep.hpp"
#include "grid/passes.hpp"
#include "grid/points.hpp"

namespace snapmc::mesher::grid {
namespace {

template <class T>
[[nodiscard]] bool is_snapped(const State& s, const Field<T>& f, i64 o) {
  const std::uint8_t l = f.label(o);
  return s.label(o) == kZeroCode && (l == kPosCode || l == kNegCode);
}

[[nodiscard]] double distance(const Point3& a, const Point3& b) {
  const double x = a[0] - b[0], y = a[1] - b[1], z = a[2] - b[2];
  return std::sqrt(x * x + y * y + z * z);
}

/// Rule (b) for the original '=' vertex o = (x,j,k) that no triangle uses: appends the snapped
/// vertices around it to `out` if the unsnapped surface uses o.
template <class T>
void used_eq_rule(const State& s, const Field<T>& f, i64 o, i64 x, i64 j, i64 k, std::vector<i64>& out) {
  const Grid& g = s.g;
  const std::size_t first = out.size();
  for_neighbours(g, o, true, [&](i64 n) {
    if (is_snapped(s, f, n)) out.push_back(n);
    return true;
  });
  if (out.size() == first) return;  // its cells are as they were: it was unused before too
  const std::array<i64, 3> c{x, j, k}, dims = g.dims(), stride = g.strides();
  for (int d = 0; d < 8; ++d) {  // the cell whose corner d is o
    std::array<i64, 3> lo = c;
    bool inside = true;
    for (int a = 0; a < 3; ++a) {
      lo[a] -= (d >> a) & 1;
      inside &= lo[a] >= 0 && lo[a] + 1 < dims[a];
    }
    if (!inside) continue;
    const i64 base = g.idx(lo[0], lo[1], lo[2]);
    int code = 0;
    bool bad = false;
    for (int q = 0; q < 8; ++q) {
      const std::uint8_t l = f.label(base + (q & 1) * stride[0] + ((q >> 1) & 1) * stride[1] + ((q >> 2) & 1) * stride[2]);
      bad |= l == kInvalidCode;
      code += l * kPow3[q];
    }
    if (!bad && ((s.ft.corner_used[code] >> d) & 1)) return;  // used before: protect the neighbours
  }
  out.resize(first);
}

/// Rule (c) for the snapped vertex o = (x,j,k) that a triangle uses: whether every crossing of the
/// unsnapped surface on its edges lies within `reach` of its snap-back point (or of the other
/// end's, when that end snapped and is used too).
template <class T>
bool reaches(const State& s, const Field<T>& f, i64 o, i64 x, i64 j, i64 k, double reach) {
  const Grid& g = s.g;
  const std::array<i64, 3> c{x, j, k}, dims = g.dims(), stride = g.strides();
  const std::uint8_t lu = f.label(o);
  bool have_pu = false;
  Point3 pu{};
  for (int a = 0; a < 3; ++a)
    for (int up = 0; up < 2; ++up) {
      std::array<i64, 3> cw = c;
      cw[a] += up ? 1 : -1;
      if (cw[a] < 0 || cw[a] >= dims[a]) continue;
      const i64 w = o + (up ? 1 : -1) * stride[a];
      if (!bipolar(lu, f.label(w))) continue;
      const std::array<i64, 3>& lo = up ? c : cw;
      const i64 olo = up ? o : w;
      const Point3 p = edge_point(g, lo[0], lo[1], lo[2], a, snap::crossing_fraction(f.iso, f[olo], f[olo + stride[a]]));
      if (!have_pu) {
        pu = s.snap_back_point(o);
        have_pu = true;
      }
      if (distance(p, pu) <= reach) continue;
      if (s.label(w) == kZeroCode && s.is_used(w / g.nx, cw[0]) &&
          distance(p, s.snap_back_point(w)) <= reach)
        continue;
      return false;
    }
  return true;
}

/// Whether some cell holding both grid vertices u and v (local indices, distinct) has a triangle
/// with both as corners: the output has the segment between their points.
bool share_triangle(const State& s, i64 u, i64 v) {
  const Grid& g = s.g;
  const std::array<i64, 3> pu{u % g.nx, (u / g.nx) % g.ny, u / g.sxy}, pv{v % g.nx, (v / g.nx) % g.ny, v / g.sxy};
  std::array<i64, 3> lo{}, hi{};
  for (int a = 0; a < 3; ++a) {
    lo[a] = std::max<i64>(std::max(pu[a], pv[a]) - 1, 0);
    hi[a] = std::min<i64>(std::min(pu[a], pv[a]), g.dims()[a] - 2);
  }
  for (i64 z = lo[2]; z <= hi[2]; ++z)
    for (i64 y = lo[1]; y <= hi[1]; ++y)
      for (i64 x = lo[0]; x <= hi[0]; ++x) {
        const int cu = static_cast<int>((pu[0] - x) | ((pu[1] - y) << 1) | ((pu[2] - z) << 2));
        const int cv = static_cast<int>((pv[0] - x) | ((pv[1] - y) << 1) | ((pv[2] - z) << 2));
        int code = 0;
        bool bad = false;
        for (int q = 0; q < 8; ++q) {
          const std::uint8_t l = s.label(g.idx(x + (q & 1), y + ((q >> 1) & 1), z + ((q >> 2) & 1)));
          bad |= l == kInvalidCode;
          code += l * kPow3[q];
        }
        if (bad) continue;
        for (auto t = s.ft.offset[code]; t < s.ft.offset[code + 1]; ++t) {
          const SlotTri& tri = s.ft.tris[t];
          const bool hu = tri[0] == cu || tri[1] == cu || tri[2] == cu, hv = tri[0] == cv || tri[1] == cv || tri[2] == cv;
          if (hu && hv) return true;
        }
      }
  return false;
}

/// The largest distance from a point of triangle T to its nearest corner: the circumradius for
/// an acute triangle, half the longest side otherwise.
double covering_radius(const std::array<Point3, 3>& T) {
  const double a = distance(T[1], T[2]), b = distance(T[0], T[2]), c = distance(T[0], T[1]);
  const double l = std::max({a, b, c});
  if (2 * l * l >= a * a + b * b + c * c) return l / 2;  // right or obtuse: the longest side's midpoint
  const double s = (a + b + c) / 2, area = std::sqrt(std::max(s * (s - a) * (s - b) * (s - c), 0.0));
  return area > 0 ? a * b * c / (4 * area) : l / 2;
}

/// Whether some point of triangle T lies farther than `reach` from all of the points Q[0..n).
/// Points farther than `reach` from all of T never decide it and are dropped first. Each other
/// point's share of T (T cut by the bisector planes toward the rest) is a convex polygon, whose
/// farthest point from it is a corner.
bool beyond_reach(const std::array<Point3, 3>& T, const Point3* Q, int n, double reach) {
  Point3 c{};
  for (int a = 0; a < 3; ++a) c[a] = (T[0][a] + T[1][a] + T[2][a]) / 3;
  const double rad = std::max({distance(c, T[0]), distance(c, T[1]), distance(c, T[2])});
  Point3 near[20];
  int m = 0;
  for (int i = 0; i < n; ++i)
    if (distance(Q[i], c) <= reach + rad) near[m++] = Q[i];
  if (m == 0) return true;
  Point3 poly[12], next[12];  // a triangle cut by planes: at most 3 + (number of cuts) corners
  for (int i = 0; i < m; ++i) {
    int np = 3;
    for (int v = 0; v < 3; ++v) poly[v] = T[v];
    for (int j = 0; j < m && np > 0; ++j) {
      if (j == i) continue;
      // keep dot(x, d) <= e: x no farther from near[i] than from near[j]
      Point3 d{};
      double e = 0;
      for (int a = 0; a < 3; ++a) {
        d[a] = near[j][a] - near[i][a];
        e += 0.5 * (near[j][a] * near[j][a] - near[i][a] * near[i][a]);
      }
      int nn = 0;
      for (int v = 0; v < np; ++v) {
        const Point3& A = poly[v];
        const Point3& B = poly[(v + 1) % np];
        const double ea = d[0] * A[0] + d[1] * A[1] + d[2] * A[2] - e, eb = d[0] * B[0] + d[1] * B[1] + d[2] * B[2] - e;
        if (ea <= 0 && nn < 12) next[nn++] = A;
        if (((ea < 0 && eb > 0) || (ea > 0 && eb < 0)) && nn < 12) {
          const double t = ea / (ea - eb);
          next[nn++] = {A[0] + t * (B[0] - A[0]), A[1] + t * (B[1] - A[1]), A[2] + t * (B[2] - A[2])};
        }
      }
      np = nn;
      for (int v = 0; v < np; ++v) poly[v] = next[v];
    }
    for (int v = 0; v < np; ++v)
      if (distance(poly[v], near[i]) > reach) return true;
  }
  return false;
}

/// Whether the table alone settles rule (e) for a cell whose labels were `cw` and are `cn`: the
/// corners of every unsnapped triangle stand for one output slot, the two ends of an output edge
/// or the corners of an output triangle of the cell, whichever end geometry picks for a crossing
/// whose both ends snapped. A pure function of the two codes, so it is remembered per pair.
bool settled_by_table(const CubeFlatTable& ft, int cw, int cn) {
  std::uint8_t now[8], was[8];
  for (int q = 0, a = cn, b = cw; q < 8; ++q, a /= 3, b /= 3) {
    now[q] = static_cast<std::uint8_t>(a % 3);
    was[q] = static_cast<std::uint8_t>(b % 3);
  }
  std::array<unsigned, 20> adj{};
  for (auto t = ft.offset[cn]; t < ft.offset[cn + 1]; ++t) {
    const SlotTri& tr = ft.tris[t];
    for (int e = 0; e < 3; ++e) {
      adj[tr[e]] |= 1u << tr[(e + 1) % 3];
      adj[tr[(e + 1) % 3]] |= 1u << tr[e];
    }
  }
  const std::uint16_t bip = ft.edge_mask[cn];
  const auto simplex = [&](unsigned m) {  // one slot, an edge or a triangle of the output patch
    const int n = std::popcount(m);
    if (n == 1) return true;
    const int r0 = std::countr_zero(m), r1 = std::countr_zero(m & (m - 1));
    if (n == 2) return ((adj[r0] >> r1) & 1) != 0;
    for (auto u = ft.offset[cn]; u < ft.offset[cn + 1]; ++u) {
      const SlotTri& tr = ft.tris[u];
      if (((1u << tr[0]) | (1u << tr[1]) | (1u << tr[2])) == m) return true;
    }
    return false;
  };
  for (auto t = ft.offset[cw]; t < ft.offset[cw + 1]; ++t) {
    // the slots each corner may stand for: one, or both ends of a crossing whose ends both
    // snapped (geometry picks the nearer; settled only if every pick passes)
    int opt[3][2], nopt[3];
    bool lifted = false;
    for (int c = 0; c < 3; ++c) {
      const int sl = ft.tris[t][c];
      nopt[c] = 1;
      if (sl < 8) {
        lifted |= now[sl] != kZeroCode;
        opt[c][0] = sl;
        continue;
      }
      if ((bip >> (sl - 8)) & 1) {
        opt[c][0] = sl;
        continue;
      }
      const int a = (sl - 8) >> 2, q0 = detail::edge_slot_lower_corner(a, (sl - 8) & 3), q1 = q0 | (1 << a);
      const bool s0 = now[q0] == kZeroCode && was[q0] != kZeroCode, s1 = now[q1] == kZeroCode && was[q1] != kZeroCode;
      opt[c][0] = s0 ? q0 : q1;
      if (s0 && s1) {
        opt[c][1] = q1;
        nopt[c] = 2;
      }
    }
    if (lifted) continue;
    for (int i0 = 0; i0 < nopt[0]; ++i0)
      for (int i1 = 0; i1 < nopt[1]; ++i1)
        for (int i2 = 0; i2 < nopt[2]; ++i2)
          if (!simplex((1u << opt[0][i0]) | (1u << opt[1][i1]) | (1u << opt[2][i2]))) return false;
  }
  return true;
}

/// settled_by_table, remembered: a direct-mapped cache of (code pair -> answer); a collision
/// only costs a recomputation.
struct SettledCache {
  static constexpr int kBits = 16;
  std::vector<std::uint32_t> key = std::vector<std::uint32_t>(std::size_t{1} << kBits, ~0u);
  std::vector<std::uint8_t> value = std::vector<std::uint8_t>(std::size_t{1} << kBits, 0);
  bool operator()(const CubeFlatTable& ft, int cw, int cn) {
    const auto k = static_cast<std::uint32_t>(cw) * detail::kCubeCodes + static_cast<std::uint32_t>(cn);
    const std::size_t h = (k * 2654435761u) >> (32 - kBits);
    if (key[h] != k) {
      key[h] = k;
      value[h] = settled_by_table(ft, cw, cn) ? 1 : 0;
    }
    return value[h] != 0;
  }
};

/// A sufficient test for "no point of T beyond reach of Q": each of T's four halves (split at the
/// side midpoints) has its corners within reach minus its covering radius of some point of Q.
bool halves_near(const std::array<Point3, 3>& T, const Point3* Q, int n, double reach) {
  const auto mid = [](const Point3& a, const Point3& b) {
    return Point3{(a[0] + b[0]) / 2, (a[1] + b[1]) / 2, (a[2] + b[2]) / 2};
  };
  const std::array<Point3, 6> P{T[0], T[1], T[2], mid(T[1], T[2]), mid(T[0], T[2]), mid(T[0], T[1])};
  std::array<double, 6> d;
  for (int c = 0; c < 6; ++c) {
    d[c] = std::numeric_limits<double>::infinity();
    for (int i = 0; i < n; ++i) d[c] = std::min(d[c], distance(P[c], Q[i]));
  }
  constexpr int kHalf[4][3] = {{0, 5, 4}, {5, 1, 3}, {4, 3, 2}, {3, 4, 5}};
  for (const auto& h : kHalf)
    if (std::max({d[h[0]], d[h[1]], d[h[2]]}) + covering_radius({P[h[0]], P[h[1]], P[h[2]]}) > reach) return false;
  return true;
}

/// Rule (e) for the cell with lowest corner (x,j,k) whose labels snapping changed (`now`, `was`
/// and their codes): every triangle the unsnapped surface has in it must lie within reach of the output. Each
/// vertex of such a triangle stands for one output vertex now: a crossing whose edge is still
/// bipolar for its (maybe clamped) crossing, an original '=' corner for itself, any other crossing
/// for the snap-back point of its snapped end (the nearer one if both snapped), which rule (c)
/// keeps within reach. When the vertices a triangle's corners stand for are one vertex, an output
/// edge or an output triangle, the triangle lies within reach of it (a point of the triangle is
/// within reach of the same combination of them). Otherwise it must lie within reach of the
/// output vertices around (the cell's own and those its corners stand for: max_gap); if not, the
/// cell's snapped corners are appended to `out`.
template <class T>
void cell_rule(const State& s, const Field<T>& f, i64 x, i64 j, i64 k, const std::uint8_t now[8], const std::uint8_t was[8],
               int cn, int cw, double reach, SettledCache& settled, std::vector<i64>& out) {
  const Grid& g = s.g;
  const i64 base = g.idx(x, j, k);
  if (s.ft.ntri(cw) == 0 || settled(s.ft, cw, cn)) return;
  const std::array<i64, 3> stride = g.strides();
  const auto vertex = [&](int q) {
    return base + (q & 1) * stride[0] + ((q >> 1) & 1) * stride[1] + ((q >> 2) & 1) * stride[2];
  };
  const auto snapped = [&](int q) { return now[q] == kZeroCode && was[q] != kZeroCode; };
  const double gamma = s.opt.snap;
  const auto corner = [&](int q) { return std::array<i64, 3>{x + (q & 1), j + ((q >> 1) & 1), k + ((q >> 2) & 1)}; };
  // output points by slot: a '=' corner's (its grid point, or its snap-back point), a bipolar
  // edge's crossing (clamped); unsnapped points by slot
  std::array<Point3, 20> out_at, was_at;  // filled on demand (the masks say which)
  unsigned out_known = 0, was_known = 0;
  const auto out_point = [&](int sl) -> const Point3& {
    if (!((out_known >> sl) & 1)) {
      if (sl < 8) {
        const auto c = corner(sl);
        out_at[sl] = was[sl] == kZeroCode ? grid_point(g, c[0], c[1], c[2]) : s.snap_back_point(vertex(sl));
      } else {
        const int a = (sl - 8) >> 2, q0 = detail::edge_slot_lower_corner(a, (sl - 8) & 3);
        const auto c0 = corner(q0);
        out_at[sl] = edge_point(g, c0[0], c0[1], c0[2], a, edge_fraction(s, f, gamma, vertex(q0), a));
      }
      out_known |= 1u << sl;
    }
    return out_at[sl];
  };
  const auto was_point = [&](int sl) -> const Point3& {
    if (!((was_known >> sl) & 1)) {
      if (sl < 8) {
        const auto c = corner(sl);
        was_at[sl] = grid_point(g, c[0], c[1], c[2]);
      } else {
        const int a = (sl - 8) >> 2, q0 = detail::edge_slot_lower_corner(a, (sl - 8) & 3);
        const auto c0 = corner(q0);
        const i64 v0 = vertex(q0);
        was_at[sl] = edge_point(g, c0[0], c0[1], c0[2], a, snap::crossing_fraction(f.iso, f[v0], f[v0 + stride[a]]));
      }
      was_known |= 1u << sl;
    }
    return was_at[sl];
  };
  // the output slot an unsnapped slot stands for, or -1 (a lifted corner: its crossings do)
  const std::uint16_t bip_now = s.ft.edge_mask[cn];
  const auto stands_for = [&](int sl) {
    if (sl < 8) return now[sl] == kZeroCode ? sl : -1;
    if ((bip_now >> (sl - 8)) & 1) return sl;
    const int a = (sl - 8) >> 2, q0 = detail::edge_slot_lower_corner(a, (sl - 8) & 3), q1 = q0 | (1 << a);
    const bool s0 = snapped(q0), s1 = snapped(q1);
    assert(s0 || s1);  // not bipolar any more: an end snapped
    if (s0 && s1) return distance(was_point(sl), out_point(q1)) < distance(was_point(sl), out_point(q0)) ? q1 : q0;
    return s0 ? q0 : q1;
  };
  // the output patch of the cell: its vertices and edges
  unsigned verts = 0;
  std::array<unsigned, 20> adj{};
  for (auto t = s.ft.offset[cn]; t < s.ft.offset[cn + 1]; ++t) {
    const SlotTri& tr = s.ft.tris[t];
    for (int e = 0; e < 3; ++e) {
      verts |= 1u << tr[e];
      adj[tr[e]] |= 1u << tr[(e + 1) % 3];
      adj[tr[(e + 1) % 3]] |= 1u << tr[e];
    }
  }
  const auto is_output_triangle = [&](unsigned m) {
    for (auto t = s.ft.offset[cn]; t < s.ft.offset[cn + 1]; ++t) {
      const SlotTri& tr = s.ft.tris[t];
      if (((1u << tr[0]) | (1u << tr[1]) | (1u << tr[2])) == m) return true;
    }
    return false;
  };
  bool far = false;
  for (auto t = s.ft.offset[cw]; t < s.ft.offset[cw + 1] && !far; ++t) {
    const SlotTri& tr = s.ft.tris[t];
    unsigned m = 0;
    bool lifted = false;
    for (const int sl : tr) {
      const int r = stands_for(sl);
      if (r < 0) lifted = true;
      else m |= 1u << r;
    }
    if (lifted) continue;  // within kept_fraction·L of its crossings (see thicken)
    const int n = std::popcount(m);
    const int r0 = std::countr_zero(m), r1 = n > 1 ? std::countr_zero(m & (m - 1)) : r0;
    if (n == 1) continue;
    if (n == 2 && (((adj[r0] >> r1) & 1) || (r1 < 8 && share_triangle(s, vertex(r0), vertex(r1))))) continue;
    if (n == 3 && is_output_triangle(m)) continue;
    const std::array<Point3, 3> tri{was_point(tr[0]), was_point(tr[1]), was_point(tr[2])};
    const double cover = covering_radius(tri);
    // sufficient tests, cheap first: every corner within reach - (the triangle's covering radius)
    // of an output vertex; or one output vertex within reach of all three corners (then of the
    // whole triangle); first against the vertices the corners stand for, then against all the
    // cell's output vertices; last the exact test
    Point3 Q[20];
    int nq = 0;
    const auto near_enough = [&] {
      double worst = 0;
      for (int c = 0; c < 3; ++c) {
        double d = std::numeric_limits<double>::infinity();
        for (int i = 0; i < nq; ++i) d = std::min(d, distance(tri[c], Q[i]));
        worst = std::max(worst, d);
      }
      if (worst + cover <= reach) return true;
      for (int i = 0; i < nq; ++i)
        if (distance(tri[0], Q[i]) <= reach && distance(tri[1], Q[i]) <= reach && distance(tri[2], Q[i]) <= reach)
          return true;
      return false;
    };
    for (int sl = 0; sl < 20; ++sl)
      if ((m >> sl) & 1) Q[nq++] = out_point(sl);
    if (near_enough()) continue;
    nq = 0;
    for (int sl = 0; sl < 20; ++sl)
      if (((verts | m) >> sl) & 1) Q[nq++] = out_point(sl);
    if (near_enough()) continue;
    far = !halves_near(tri, Q, nq, reach) && beyond_reach(tri, Q, nq, reach);
  }
  if (!far) return;
  for (int q = 0; q < 8; ++q)
    if (snapped(q)) out.push_back(vertex(q));
}

/// Rule (d) for one flat duplicate face: nothing if a corner is '+' already. The corner made '+'
/// is, among the candidates of the first kind that has one (snapped '+', original '=', snapped
/// '-'), the one whose two in-face coordinates are even if there is one (each face has exactly
/// one such corner, and it serves all four faces around it, so a collapsed sheet gets about a
/// quarter of its vertices back rather than nearly all), then the farthest from the isovalue,
/// then the smallest index. A lifted corner's pyramid over the face lies within kept_fraction·L
/// (at most max(γ·L, half a grid unit)) of the sheet.
template <class T>
u64 thicken(State& s, const Field<T>& f, const FlatFace& ff) {
  const Grid& g = s.g;
  const int a = ff.face >> 1, side = ff.face & 1;
  const std::array<i64, 3> stride = g.strides();
  i64 corner[4];
  int n = 0;
  for (int q = 0; q < 8; ++q)
    if (((q >> a) & 1) == side)
      corner[n++] = ff.cell + (q & 1) * stride[0] + ((q >> 1) & 1) * stride[1] + ((q >> 2) & 1) * stride[2];
  // the face's one corner with even in-face coordinates first: chosen by every face around it, it
  // thickens all four, so a collapsed sheet gets a quarter of its vertices back, not nearly all
  const int b = (a + 1) % 3, c = (a + 2) % 3;
  const auto lattice = [&](i64 v) {
    const std::array<i64, 3> p{v % g.nx, (v / g.nx) % g.ny, v / g.sxy};
    return ((p[b] + g.off[b]) % 2 == 0) && ((p[c] + g.off[c]) % 2 == 0);
  };
  const auto better = [&](i64 v, i64 best, bool farther) {  // corners come in increasing order
    if (best < 0) return true;
    if (lattice(v) != lattice(best)) return lattice(v);
    return farther;
  };
  i64 plus = -1, eq = -1, minus = -1;
  for (const i64 v : corner) {
    const std::uint8_t now = s.label(v), was = f.label(v);
    if (now == kPosCode) return 0;  // an earlier change gave the face a '+' corner already
    if (now != kZeroCode) continue;
    if (was == kPosCode && better(v, plus, plus >= 0 && f[v] > f[plus])) plus = v;
    if (was == kZeroCode && better(v, eq, false)) eq = v;
    if (was == kNegCode && better(v, minus, minus >= 0 && f[v] < f[minus])) minus = v;
  }
  const u64 before = s.protected_vertices;
  if (plus >= 0) {
    protect_connected(s, f, plus);
  } else if (eq >= 0) {
    set_label(s.label_row(eq / g.nx), eq % g.nx, kPosCode);
    vertex_bit(g, eq).set(s.protect);
    ++s.lifted_vertices;
    s.changed.push_back(eq);
    return 1;
  } else if (minus >= 0) {
    protect_connected(s, f, minus);
  }
  return s.protected_vertices - before;
}


/// Per row, the x range [lo, hi] a round looks at (empty: lo > hi).
struct Range {
  i64 lo, hi;
};

/// The rows and x ranges a change at one of `changed` can affect: its vertex's cells, their
/// vertices' cells and edges, within 3 grid steps.
std::vector<Range> dirty_ranges(const Grid& g, const std::vector<i64>& changed) {
  std::vector<Range> d(static_cast<std::size_t>(g.num_rows()), Range{g.nx, -1});
  constexpr i64 kR = 2;
  for (const i64 v : changed) {
    const i64 x = v % g.nx, j = (v / g.nx) % g.ny, k = v / g.sxy;
    for (i64 kk = std::max<i64>(k - kR, 0); kk <= std::min(k + kR, g.nz - 1); ++kk)
      for (i64 jj = std::max<i64>(j - kR, 0); jj <= std::min(j + kR, g.ny - 1); ++jj) {
        Range& r = d[static_cast<std::size_t>(g.row(jj, kk))];
        r.lo = std::min(r.lo, std::max<i64>(x - kR, 0));
        r.hi = std::max(r.hi, std::min(x + kR, g.nx - 1));
      }
  }
  return d;
}

/// The cells of cell row (j,k) in [lo, hi] whose corners' labels differ from the original ones,
/// a label word at a time: fn(x).
template <class Fn>
void for_changed_cells(const State& s, i64 j, i64 k, i64 lo, i64 hi, Fn&& fn) {
  const Grid& g = s.g;
  const std::uint8_t *R[4], *R0[4];
  for (int q = 0; q < 4; ++q) {
    const i64 r = g.row(j + (q & 1), k + (q >> 1));
    R[q] = s.prow(r).p;
    R0[q] = s.F0.data() + g.rb * r;
  }
  const auto diff = [&](i64 w) {  // lanes (columns) where some row differs
    if (w >= g.lw) return u64{0};
    u64 d = 0;
    for (int q = 0; q < 4; ++q) d |= load_word(R[q], w) ^ load_word(R0[q], w);
    return (d | (d >> 1)) & kLo;
  };
  u64 cur = diff(lo >> 5);
  for (i64 w = lo >> 5; w <= (hi >> 5); ++w) {
    const u64 nxt = diff(w + 1);
    const u64 cells = cur | (cur >> 2) | (nxt << 62);  // column x or x+1 changed
    for_lanes(cells & lane_range(w, lo, hi), w, fn);
    cur = nxt;
  }
}

}  // namespace

template <class T>
u64 keep_round(State& s, const Field<T>& f) {
  const Grid& g = s.g;
  const double reach = std::min({g.sp[0], g.sp[1], g.sp[2]});
  const bool everything = s.keep_rounds++ == 0;
  const std::vector<Range> dirty = everything ? std::vector<Range>{} : dirty_ranges(g, s.changed);
  s.changed.clear();
  std::vector<std::vector<i64>> found(static_cast<std::size_t>(g.nz));
  tbb::enumerable_thread_specific<SettledCache> settled_per_thread;
  for_slabs(0, g.nz, [&](i64 k) {
    std::vector<i64>& out = found[static_cast<std::size_t>(k)];
    auto& settled = settled_per_thread.local();
    for (i64 j = 0; j < g.ny; ++j) {
      const i64 r = g.row(j, k);
      const Range rg = everything ? Range{0, g.nx - 1} : dirty[static_cast<std::size_t>(r)];
      if (rg.lo > rg.hi) continue;
      // rules (a), (b), (c): the '=' vertices of the row
      const std::uint8_t* R = s.prow(r).p;
      const PRow R0{s.F0.data() + g.rb * r};
      for (i64 w = rg.lo >> 5; w <= (rg.hi >> 5); ++w)
        for_lanes(eq_mask(load_word(R, w)) & lane_range(w, rg.lo, rg.hi), w, [&](i64 x) {
          const i64 o = g.idx(x, j, k);
          const bool used = s.is_used(r, x);
          if (R0[x] == kZeroCode) {
            if (!used) used_eq_rule(s, f, o, x, j, k, out);
          } else if (!used || !reaches(s, f, o, x, j, k, reach)) {
            out.push_back(o);
          }
        });
      // rule (e): the cells of cell row (j,k) that snapping changed
      if (j + 1 >= g.ny || k + 1 >= g.nz) continue;
      PRow Rn[4], Rw[4];
      for (int q = 0; q < 4; ++q) {
        const i64 rq = g.row(j + (q & 1), k + (q >> 1));
        Rn[q] = s.prow(rq);
        Rw[q] = PRow{s.F0.data() + g.rb * rq};
      }
      for_changed_cells(s, j, k, rg.lo, std::min(rg.hi, g.nx - 2), [&](i64 x) {
        std::uint8_t now[8], was[8];
        int cn = 0, cw = 0;
        for (int q = 0; q < 8; ++q) {
          now[q] = Rn[q >> 1][x + (q & 1)];
          was[q] = Rw[q >> 1][x + (q & 1)];
          if (now[q] == kInvalidCode || was[q] == kInvalidCode) return;
          cn += now[q] * kPow3[q];
          cw += was[q] * kPow3[q];
        }
        cell_rule(s, f, x, j, k, now, was, cn, cw, reach, settled, out);
      });
    }
  });
  std::vector<i64> todo;
  for (const auto& v : found) todo.insert(todo.end(), v.begin(), v.end());
  std::sort(todo.begin(), todo.end());
  todo.erase(std::unique(todo.begin(), todo.end()), todo.end());
  const u64 before = s.protected_vertices + s.lifted_vertices;
  for (const i64 o : todo)
    if (is_snapped(s, f, o)) protect_connected(s, f, o);  // an earlier path may have restored it
  for (const FlatFace& ff : s.flat_faces) thicken(s, f, ff);
  const u64 changed = s.protected_vertices + s.lifted_vertices - before;
  std::vector<i64> rows;  // the rows this round changed, summarised again
  for (const i64 v : s.changed) rows.push_back(v / g.nx);
  std::sort(rows.begin(), rows.end());
  rows.erase(std::unique(rows.begin(), rows.end()), rows.end());
  for (const i64 r : rows) s.rows[r] = summarize_row(s.label_row(r), g.nx, g.lw, std::is_floating_point_v<T>);
  return changed;
}

#define SNAPMC_INSTANTIATE(T) template u64 keep_round<T>(State&, const Field<T>&);
SNAPMC_GRID_VALUE_TYPES(SNAPMC_INSTANTIATE)
#undef SNAPMC_INSTANTIATE

}  // namespace snapmc::mesher::grid
