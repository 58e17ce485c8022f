#pragma once
// What the keep_components steps share (components.cpp, keep.cpp): the neighbourhood of a vertex
// in the connectivity of its sign.

#include "grid/state.hpp"

namespace snapmc::mesher::grid {

/// fn(neighbour) for the 26 (plus) or 6 (minus) grid neighbours of local vertex o, in increasing
/// index order; stops when fn returns false, and then returns false.
template <class Fn>
bool for_neighbours(const Grid& g, i64 o, bool plus, Fn&& fn) {
  const i64 x = o % g.nx, j = (o / g.nx) % g.ny, k = o / (g.nx * g.ny);
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const int nz = (dx != 0) + (dy != 0) + (dz != 0);
        if (nz == 0 || (!plus && nz != 1)) continue;
        if (x + dx < 0 || x + dx >= g.nx || j + dy < 0 || j + dy >= g.ny || k + dz < 0 || k + dz >= g.nz) continue;
        if (!fn(g.idx(x + dx, j + dy, k + dz))) return false;
      }
  return true;
}

}  // namespace snapmc::mesher::grid
