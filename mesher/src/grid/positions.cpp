// Pass 5: positions (and keys). An edge crossing is interpolated in double from the edge's lower
// endpoint with one formula (snap::crossing_fraction), so the same edge gives bit-identical
// coordinates in every block; a snapped vertex moves back to its winning original crossing.

#include <limits>

#include <snapmc/mesher/snap_rule.hpp>

#include "grid/crossing.hpp"
#include "grid/items.hpp"
#include "grid/passes.hpp"

namespace snapmc::mesher::grid {
namespace {

Point3 grid_point(const Grid& g, i64 x, i64 j, i64 k) {
  return Point3{g.org[0] + static_cast<double>(x + g.off[0]) * g.sp[0],
                g.org[1] + static_cast<double>(j + g.off[1]) * g.sp[1],
                g.org[2] + static_cast<double>(k + g.off[2]) * g.sp[2]};
}

/// The point at fraction t along the axis-a edge from its lower endpoint (x,j,k).
Point3 edge_point(const Grid& g, i64 x, i64 j, i64 k, int a, double t) {
  Point3 p = grid_point(g, x, j, k);
  const std::array<i64, 3> c{x, j, k};
  p[a] = g.org[a] + (static_cast<double>(c[a] + g.off[a]) + t) * g.sp[a];
  return p;
}

/// A snapped vertex's winning crossing: the edge along `axis`, whether the vertex is its lower
/// endpoint, and the crossing's fraction from the lower endpoint.
struct Winner {
  int axis = -1;
  bool u_lower = true;
  double t = 0;
};

/// The winning original crossing of snapped vertex (x,j,k) (snap_rule.hpp): among its incident
/// crossings that qualify (the ones that made it snap), the nearest, ties to the smaller global
/// id of the edge's other endpoint.
template <class T>
Winner winner(const Grid& g, const Field<T>& f, double gamma, i64 x, i64 j, i64 k) {
  const std::array<i64, 3> dims = g.dims(), stride = g.strides();
  Winner best;
  double bd = std::numeric_limits<double>::infinity();
  u64 best_other = std::numeric_limits<u64>::max();
  const i64 o = g.idx(x, j, k);
  const std::uint8_t lu = f.label(o);
  const double fu = f[o];
  const std::array<i64, 3> c{x, j, k};
  for (int a = 0; a < 3; ++a)
    for (int up = 0; up < 2; ++up) {
      const i64 ca = c[a] + (up ? 1 : -1);
      if (ca < 0 || ca >= dims[a]) continue;
      const i64 on = o + (up ? 1 : -1) * stride[a];
      if (!bipolar(lu, f.label(on))) continue;
      const double fn = f[on];
      const double L = g.sp[a];
      if (!snap::qualifies(f.iso, fu, fn, up == 1, L, gamma)) continue;  // only these compete
      const double d = snap::crossing_distance(f.iso, fu, fn, up == 1, L);
      std::array<i64, 3> cn = c;
      cn[a] = ca;
      const u64 other = g.gid(cn[0], cn[1], cn[2]);
      if (snap::beats(d, other, bd, best_other)) {
        bd = d;
        best_other = other;
        best = {a, up == 1, up ? snap::crossing_fraction(f.iso, fu, fn) : snap::crossing_fraction(f.iso, fn, fu)};
      }
    }
  return best;
}

/// The point a snapped vertex (x,j,k) moves back to: its winning original crossing.
template <class T>
Point3 snapped_point(const Grid& g, const Field<T>& f, double gamma, i64 x, i64 j, i64 k) {
  const Winner w = winner(g, f, gamma, x, j, k);
  assert(w.axis >= 0);  // a snapped vertex has a qualifying crossing: the snap pass found it
  const i64 lx = x - (w.axis == 0 && !w.u_lower), ly = j - (w.axis == 1 && !w.u_lower),
            lz = k - (w.axis == 2 && !w.u_lower);
  return edge_point(g, lx, ly, lz, w.axis, w.t);
}

/// Position and key of the iso-vertex of kind `kind` at x of vertex row (j,k). Forced inline:
/// it is the body of the pass's hot loop, and GCC would otherwise call it per vertex.
template <class T>
[[gnu::always_inline]] inline Point3 item_point(const State& s, const Field<T>& f, double gamma, int kind, i64 x,
                                                i64 j, i64 k, u64& key) {
  const Grid& g = s.g;
  const i64 o = g.idx(x, j, k);
  if (kind != kEqVertex) {
    const int a = kind - 1;
    key = grid_vertex_key(g.gid(x, j, k), kind);
    const double t = edge_fraction(s, f, gamma, o, a);
    return edge_point(g, x, j, k, a, t);
  }
  key = grid_vertex_key(g.gid(x, j, k), 0);
  if (f.label(o) == kZeroCode) return grid_point(g, x, j, k);  // '=' in the original field
  return snapped_point(g, f, gamma, x, j, k);
}

}  // namespace

template <class T>
void position_pass(const State& s, const Field<T>& f, SurfaceMesh& mesh) {
  const Grid& g = s.g;
  u64* keys = s.opt.vertex_keys ? s.opt.vertex_keys->data() : nullptr;
  const double gamma = s.opt.snap;
  for_slabs(g.lo[2], g.hi[2] + 2, [&](i64 k) {
    for (i64 j = g.lo[1]; j <= g.hi[1] + 1; ++j) {
      const i64 r = g.row(j, k);
      i64 id = s.vbase[r];
      for_each_item(s, j, k, [&](int kind, i64 x) {
        u64 key;
        mesh.points[id] = item_point(s, f, gamma, kind, x, j, k, key);
        if (keys) keys[id] = key;
        ++id;
      });
      assert(id == s.vbase[r] + s.vcount[r][0] + s.vcount[r][1] + s.vcount[r][2] + s.vcount[r][3]);
    }
  });
}

#define SNAPMC_INSTANTIATE(T) template void position_pass<T>(const State&, const Field<T>&, SurfaceMesh&);
SNAPMC_GRID_VALUE_TYPES(SNAPMC_INSTANTIATE)
#undef SNAPMC_INSTANTIATE

}  // namespace snapmc::mesher::grid
