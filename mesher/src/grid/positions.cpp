// Pass 5: positions (and keys). An edge crossing is interpolated in double from the edge's lower
// endpoint with one formula (snap::crossing_fraction), so the same edge gives bit-identical
// coordinates in every block; a snapped vertex moves back to its winning original crossing.

#include "grid/crossing.hpp"
#include "grid/items.hpp"
#include "grid/passes.hpp"
#include "grid/points.hpp"

namespace snapmc::mesher::grid {
namespace {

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
