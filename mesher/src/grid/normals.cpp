// Pass 6: normals from the central-difference gradient, pointing to the '-' side (the side the
// triangles face, for a TowardNegative table).

#include <cmath>
#include <type_traits>

#include <snapmc/mesher/snap_rule.hpp>

#include "grid/crossing.hpp"
#include "grid/items.hpp"
#include "grid/passes.hpp"

namespace snapmc::mesher::grid {
namespace {

/// The gradient at grid vertex (x,j,k): central differences, one-sided at the grid boundary or
/// next to a non-finite value, zero along an axis with neither neighbour.
template <class T>
std::array<double, 3> gradient(const Grid& g, const Field<T>& f, i64 x, i64 j, i64 k) {
  if (x > 0 && x + 1 < g.nx && j > 0 && j + 1 < g.ny && k > 0 && k + 1 < g.nz) {
    // inside the grid: central differences along all three axes, unless a neighbour is non-finite
    // (the same operations as below, so the same bits)
    const i64 o = g.idx(x, j, k);
    const double xm = f[o - 1], xp = f[o + 1], ym = f[o - g.nx], yp = f[o + g.nx], zm = f[o - g.sxy],
                 zp = f[o + g.sxy];
    if (!std::is_floating_point_v<T> || (std::isfinite(xm) && std::isfinite(xp) && std::isfinite(ym) &&
                                         std::isfinite(yp) && std::isfinite(zm) && std::isfinite(zp)))
      return {(xp - xm) / (2.0 * g.sp[0]), (yp - ym) / (2.0 * g.sp[1]), (zp - zm) / (2.0 * g.sp[2])};
  }
  const std::array<i64, 3> dims = g.dims(), stride = g.strides();
  std::array<double, 3> gr{0, 0, 0};
  const std::array<i64, 3> c{x, j, k};
  const i64 o = g.idx(x, j, k);
  const double f0 = f[o];
  // integers are always finite: no test per neighbour for them
  const auto finite = [&](i64 i) { return std::is_floating_point_v<T> ? std::isfinite(f[i]) : true; };
  for (int a = 0; a < 3; ++a) {
    const bool hm = c[a] > 0 && finite(o - stride[a]);
    const bool hp = c[a] + 1 < dims[a] && finite(o + stride[a]);
    const double fm = hm ? f[o - stride[a]] : f0;
    const double fp = hp ? f[o + stride[a]] : f0;
    const double h = static_cast<double>(static_cast<int>(hm) + static_cast<int>(hp)) * g.sp[a];
    gr[a] = h > 0 ? (fp - fm) / h : 0.0;
  }
  return gr;
}

/// The unnormalised normal of the iso-vertex of kind `kind` at x of vertex row (j,k). Forced
/// inline: it is the body of the pass's hot loop.
template <class T>
[[gnu::always_inline]] inline std::array<double, 3> item_gradient(const State& s, const Field<T>& f, int kind,
                                                                   i64 x, i64 j, i64 k) {
  const Grid& g = s.g;
  // '=' and snapped vertices: their crossing is within snap·L of the grid vertex
  if (kind == kEqVertex) return gradient(g, f, x, j, k);
  const int a = kind - 1;
  const i64 o = g.idx(x, j, k);
  const double t = edge_fraction(s, f, s.opt.snap, o, a);  // where positions.cpp put the vertex
  const auto g0 = gradient(g, f, x, j, k);
  const auto g1 = gradient(g, f, x + (a == 0), j + (a == 1), k + (a == 2));
  std::array<double, 3> gr;
  for (int d = 0; d < 3; ++d) gr[d] = (1 - t) * g0[d] + t * g1[d];
  return gr;
}

}  // namespace

template <class T>
void normal_pass(const State& s, const Field<T>& f, SurfaceMesh& mesh) {
  const Grid& g = s.g;
  const double sign = s.ft.toward_negative ? -1.0 : 1.0;
  for_slabs(g.lo[2], g.hi[2] + 2, [&](i64 k) {
    for (i64 j = g.lo[1]; j <= g.hi[1] + 1; ++j) {
      i64 id = s.vbase[g.row(j, k)];
      for_each_item(s, j, k, [&](int kind, i64 x) {
        const std::array<double, 3> gr = item_gradient(s, f, kind, x, j, k);
        const double len = std::sqrt(gr[0] * gr[0] + gr[1] * gr[1] + gr[2] * gr[2]);
        const double sc = len > 0 ? sign / len : 0.0;
        mesh.normals[id] = {static_cast<float>(gr[0] * sc), static_cast<float>(gr[1] * sc),
                            static_cast<float>(gr[2] * sc)};
        ++id;
      });
    }
  });
}

#define SNAPMC_INSTANTIATE(T) template void normal_pass<T>(const State&, const Field<T>&, SurfaceMesh&);
SNAPMC_GRID_VALUE_TYPES(SNAPMC_INSTANTIATE)
#undef SNAPMC_INSTANTIATE

}  // namespace snapmc::mesher::grid
