// Pass 2b (with GridMeshOptions::keep_components): no component of the strict '+' region or of
// the strict '-' region may vanish by snapping. A component whose every vertex the snap pass
// decided to snap keeps all of them strict instead ("protected"); the position pass then moves
// the crossings on their edges that lie closer than γ·L to them out to exactly γ·L (see
// clamped_fraction in positions.cpp), so every crossing still lies at least γ·L from both ends of
// its edge, the precondition of the paper's angle bounds, and the piece is kept within γ·L.
//
// Connectivity: two '+' vertices of one cell always lie in one piece of the positive region (the
// table's positive region in a cell is the convex hull of its '+' and '=' points), so '+'
// components are 26-connected; two '-' vertices joined by a grid edge are always in one piece of
// the negative region (a hull never reaches a '-'-'-' edge), so '-' components are taken
// 6-connected. Both are at least as fine as the true components, so no true component vanishes.
//
// A second rule catches what a component count cannot (a thin part of a component that survives
// elsewhere): after the count pass, a snapped vertex that no triangle uses has left its piece of
// surface without any output nearby; protect_unused restores its label (protected as above) and
// the driver counts again, until no such vertex is left (the protected set only grows).
//
// The search is a serial breadth-first search started only from vertices that snap; it stops as
// soon as it reaches a vertex that stays (or a component already known to survive), so its cost
// is proportional to the snapped vertices and their immediate surroundings. Its result (the union
// of the fully snapped components) does not depend on the order of the search.

#include <atomic>
#include <type_traits>
#include <vector>

#include "grid/passes.hpp"

namespace snapmc::mesher::grid {
namespace {

enum Mark : std::uint8_t { kUnseen = 0, kInSearch, kSurvives, kProtected };

/// fn(neighbour) for the 26 (plus) or 6 (minus) grid neighbours of vertex o; stops when fn
/// returns false, and then returns false.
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

/// Searches the component of snapped vertex `start`; marks it kSurvives if it reaches a vertex
/// that stays, else kProtected (and moves its vertices from `snapbits` to `protect`). Returns the
/// number of vertices protected.
template <class T>
u64 search_component(const Grid& g, const Field<T>& f, i64 start, std::vector<u64>& snapbits,
                     std::vector<u64>& protect, std::vector<std::uint8_t>& mark, std::vector<i64>& seen) {
  const std::uint8_t sign = f.label(start);
  seen.clear();
  seen.push_back(start);
  mark[start] = kInSearch;
  bool survives = false;
  for (std::size_t q = 0; q < seen.size() && !survives; ++q)
    survives = !for_neighbours(g, seen[q], sign == kPosCode, [&](i64 n) {
      if (f.label(n) != sign) return true;
      if (mark[n] == kSurvives || !vertex_bit(g, n).in(snapbits)) return false;  // reaches a vertex that stays
      if (mark[n] == kUnseen) {
        mark[n] = kInSearch;
        seen.push_back(n);
      }
      return true;
    });
  for (const i64 v : seen) mark[v] = survives ? kSurvives : kProtected;
  if (survives) return 0;
  for (const i64 v : seen) {
    vertex_bit(g, v).clear(snapbits);
    vertex_bit(g, v).set(protect);
  }
  return seen.size();
}

}  // namespace

template <class T>
void protect_components(State& s, const Field<T>& f, std::vector<u64>& snapbits) {
  const Grid& g = s.g;
  s.protect.assign(g.num_rows() * g.words, 0);
  std::vector<std::uint8_t> mark(g.nx * g.ny * g.nz, kUnseen);
  std::vector<i64> seen;
  for (i64 r = 0; r < g.num_rows(); ++r)
    for (i64 w = 0; w < g.words; ++w)
      for (u64 m = snapbits[r * g.words + w]; m; m &= m - 1) {
        const i64 o = r * g.nx + 64 * w + std::countr_zero(m);
        if (mark[o] != kUnseen) continue;
        const u64 n = search_component(g, f, o, snapbits, s.protect, mark, seen);
        if (n > 0) {
          ++s.protected_components;
          s.protected_vertices += n;
        }
      }
}

template <class T>
u64 protect_unused(State& s, const Field<T>& f) {
  const Grid& g = s.g;
  std::atomic<u64> restored{0};
  for_slabs(0, g.nz, [&](i64 k) {
    u64 local = 0;
    for (i64 j = 0; j < g.ny; ++j) {
      const i64 r = g.row(j, k);
      std::uint8_t* R = s.label_row(r);
      bool changed = false;
      for (i64 w = 0; w < g.lw; ++w)
        for_lanes(eq_mask(load_word(R, w)) & lane_range(w, 0, g.nx - 1), w, [&](i64 x) {
          const i64 o = g.idx(x, j, k);
          if (s.is_used(r, x) || f.label(o) == kZeroCode) return;  // on the surface, or '=' from the start
          set_label(R, x, f.label(o));
          vertex_bit(g, o).set(s.protect);
          changed = true;
          ++local;
        });
      if (changed) s.rows[r] = summarize_row(R, g.nx, g.lw, std::is_floating_point_v<T>);
    }
    restored += local;
  });
  s.protected_vertices += restored.load();
  return restored.load();
}

#define SNAPMC_INSTANTIATE(T)                                                                   \
  template void protect_components<T>(State&, const Field<T>&, std::vector<u64>&);            \
  template u64 protect_unused<T>(State&, const Field<T>&);
SNAPMC_GRID_VALUE_TYPES(SNAPMC_INSTANTIATE)
#undef SNAPMC_INSTANTIATE

}  // namespace snapmc::mesher::grid
