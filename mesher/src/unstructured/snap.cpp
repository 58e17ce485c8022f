// Step 3 of the unstructured mesher (unstructured_mesher.hpp): labels and SnapMC. The decision
// and the winner are snap_rule.hpp's; this file only walks each point's incident edges.
#include "unstructured/context.hpp"

#include <snapmc/mesher/snap_rule.hpp>

#include <atomic>

namespace snapmc::mesher::unstructured {

void label_points(Ctx& X) {
  const double iso = X.opt.isovalue;
  const double* f = X.f;
  X.lab0.resize(X.num_points());
  par(X.num_points(), [&](i64 b, i64 e) {
    for (i64 p = b; p < e; ++p) {
      const double v = f[p];
      X.lab0[p] = !std::isfinite(v) ? kInvalidCode : (v < iso ? kNegCode : (v > iso ? kPosCode : kZeroCode));
    }
  });
  X.lab = X.lab0;
}

u64 snap_points(Ctx& X) {
  if (!(X.opt.snap > 0)) return 0;
  const std::size_t P = X.num_points();
  X.win.assign(P, -1);
  const Incidence I = edge_incidence(X);
  const double iso = X.opt.isovalue, gamma = X.opt.snap;
  const double* f = X.f;
  const auto& pts = X.g.points;
  std::atomic<u64> snapped{0};
  par(P, [&](i64 b, i64 e) {
    u64 local = 0;
    for (i64 pi = b; pi < e; ++pi) {
      const std::size_t u = pi;
      const auto lu = X.lab0[u];
      if (lu != kNegCode && lu != kPosCode) continue;
      bool snaps = false;
      double bd = std::numeric_limits<double>::infinity();
      std::size_t bw = 0;
      i64 be = -1;
      for (i64 k = I.off[u]; k < I.off[u + 1]; ++k) {
        const i64 ed = I.edge[k];
        const std::size_t lo = X.elo(ed), hi = X.ehi(ed), w = lo == u ? hi : lo;
        if (!bipolar(lu, X.lab0[w])) continue;
        const double L = norm(sub(pts[hi], pts[lo]));
        if (!snap::qualifies(iso, f[u], f[w], lo == u, L, gamma)) continue;
        snaps = true;
        const double d = snap::crossing_distance(iso, f[u], f[w], lo == u, L);
        if (snap::beats(d, w, bd, bw)) {
          bd = d;
          bw = w;
          be = ed;
        }
      }
      if (snaps) {
        assert(be >= 0);  // a vertex that snapped has a winning crossing
        X.lab[u] = kZeroCode;
        X.win[u] = be;
        ++local;
      }
    }
    snapped += local;
  });
  return snapped.load();
}

}  // namespace snapmc::mesher::unstructured
