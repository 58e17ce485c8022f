// Step 7 of the unstructured mesher (unstructured_mesher.hpp): output vertex ids (the used mesh
// points by id, then the used edges by edge order, so ids never depend on thread timing), the
// triangles over those ids, and the positions.
#include "unstructured/context.hpp"

#include <snapmc/mesher/snap_rule.hpp>

#include <atomic>
#include <stdexcept>

namespace snapmc::mesher::unstructured {

Numbering number_vertices(const Ctx& X, std::vector<TriKeys>& keys, SurfaceMesh& out) {
  const std::size_t P = X.num_points(), E = X.edges.size();
  Numbering N;
  N.used_p.assign(P, 0);
  N.used_e.assign(E, 0);
  par(keys.size(), [&](i64 b, i64 e) {
    for (i64 t = b; t < e; ++t)
      for (u64 key : keys[t]) {
        auto& flag = (key & 1u) ? N.used_e[key >> 1] : N.used_p[key >> 1];
        std::atomic_ref<std::uint8_t>(flag).store(1, std::memory_order_relaxed);
      }
  });
  N.vid_p.assign(P, 0);
  N.vid_e.assign(E, 0);
  u64 nv = 0;
  for (std::size_t p = 0; p < P; ++p)
    if (N.used_p[p]) N.vid_p[p] = static_cast<std::uint32_t>(nv++);
  for (std::size_t e = 0; e < E; ++e)
    if (N.used_e[e]) {
      if (nv >= 0xffffffffu) throw std::invalid_argument("unstructured mesh: more than 2^32-1 isosurface vertices");
      N.vid_e[e] = static_cast<std::uint32_t>(nv++);
    }
  N.nv = nv;
  out.triangles.resize(keys.size());
  par(keys.size(), [&](i64 b, i64 e) {
    for (i64 t = b; t < e; ++t)
      for (int i = 0; i < 3; ++i) {
        const u64 key = keys[t][i];
        out.triangles[t][i] = (key & 1u) ? N.vid_e[key >> 1] : N.vid_p[key >> 1];
      }
  });
  std::vector<TriKeys>().swap(keys);
  return N;
}

void place_vertices(const Ctx& X, const Numbering& N, SurfaceMesh& out) {
  const auto& g = X.g;
  const std::size_t P = X.num_points(), E = X.edges.size();
  const double iso = X.opt.isovalue;
  const double* f = X.f;
  out.points.resize(N.nv);
  // p_lo + t·(p_hi − p_lo), t from the lower endpoint: the one formula for a crossing, so a
  // snapped point lands bit for bit on its winning edge's crossing
  const auto crossing = [&](i64 e) {
    const std::size_t lo = X.elo(e), hi = X.ehi(e);
    const double t = snap::crossing_fraction(iso, f[lo], f[hi]);
    const P3& a = g.points[lo];
    const P3& b = g.points[hi];
    return P3{a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2])};
  };
  par(P, [&](i64 b, i64 e) {
    for (i64 p = b; p < e; ++p) {
      if (!N.used_p[p]) continue;
      // a used point is '=' or snapped, and every snapped point has its winning edge
      assert(X.lab0[p] == kZeroCode || (!X.win.empty() && X.win[p] >= 0));
      out.points[N.vid_p[p]] = (X.lab0[p] == kZeroCode || X.win.empty() || X.win[p] < 0) ? g.points[p] : crossing(X.win[p]);
    }
  });
  par(E, [&](i64 b, i64 e) {
    for (i64 ed = b; ed < e; ++ed)
      if (N.used_e[ed]) out.points[N.vid_e[ed]] = crossing(ed);
  });
  if (X.opt.vertex_sources) {
    auto& src = *X.opt.vertex_sources;
    src.assign(N.nv, {0, 0});
    for (std::size_t p = 0; p < P; ++p)
      if (N.used_p[p]) src[N.vid_p[p]] = {static_cast<i64>(p), static_cast<i64>(p)};
    for (std::size_t e = 0; e < E; ++e)
      if (N.used_e[e]) src[N.vid_e[e]] = {static_cast<i64>(X.elo(e)), static_cast<i64>(X.ehi(e))};
  }
}

}  // namespace snapmc::mesher::unstructured
