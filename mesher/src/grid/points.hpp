#pragma once
// Grid points, edge points and a snapped vertex's winning crossing (snap_rule.hpp): the position
// pass places vertices with them, and keep_components measures how far snapping moved the
// unsnapped surface's crossings with the same functions.

#include <array>
#include <cassert>
#include <limits>

#include <snapmc/core/surface_mesh.hpp>
#include <snapmc/mesher/snap_rule.hpp>

#include "grid/state.hpp"
#include "grid/values.hpp"

namespace snapmc::mesher::grid {

inline Point3 grid_point(const Grid& g, i64 x, i64 j, i64 k) {
  return Point3{g.org[0] + static_cast<double>(x + g.off[0]) * g.sp[0],
                g.org[1] + static_cast<double>(j + g.off[1]) * g.sp[1],
                g.org[2] + static_cast<double>(k + g.off[2]) * g.sp[2]};
}

/// The point at fraction t along the axis-a edge from its lower endpoint (x,j,k).
inline Point3 edge_point(const Grid& g, i64 x, i64 j, i64 k, int a, double t) {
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

}  // namespace snapmc::mesher::grid
