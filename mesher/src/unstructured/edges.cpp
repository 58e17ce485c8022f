// Step 2 of the unstructured mesher (unstructured_mesher.hpp): the unique mesh edges of the
// meshed cells, and per point its incident edges (for SnapMC).
#include "unstructured/context.hpp"

namespace snapmc::mesher::unstructured {

// Bucket the cells' edges by their lower endpoint (counting sort), then sort and unique each
// small bucket; the result is sorted by (lo, hi) like a global sort, cheaper.
void build_edges(Ctx& X) {
  const std::size_t P = X.num_points(), C = X.num_cells();
  std::vector<std::uint32_t> cnt(P + 1, 0);
  for (std::size_t c = 0; c < C; ++c) {
    if (X.ctype[c] < 0) continue;
    const i64* ids = X.ref(c);
    for (const auto& ed : X.type_of(c).edges) ++cnt[std::min(ids[ed[0]], ids[ed[1]]) + 1];
  }
  std::vector<u64> boff(P + 1, 0);
  for (std::size_t p = 0; p < P; ++p) boff[p + 1] = boff[p] + cnt[p + 1];
  std::vector<std::uint32_t> hi_of(boff[P]);
  {
    std::vector<u64> cur(boff.begin(), boff.end() - 1);
    for (std::size_t c = 0; c < C; ++c) {
      if (X.ctype[c] < 0) continue;
      const i64* ids = X.ref(c);
      for (const auto& ed : X.type_of(c).edges) {
        const i64 a = ids[ed[0]], b = ids[ed[1]];
        hi_of[cur[std::min(a, b)]++] = static_cast<std::uint32_t>(std::max(a, b));
      }
    }
    for (std::size_t p = 0; p < P; ++p) assert(cur[p] == boff[p + 1]);  // every bucket filled exactly
  }
  std::vector<std::uint32_t> ucount(P + 1, 0);
  par(P, [&](i64 b, i64 e) {
    for (i64 p = b; p < e; ++p) {
      auto* first = hi_of.data() + boff[p];
      auto* last = hi_of.data() + boff[p + 1];
      std::sort(first, last);
      ucount[p + 1] = static_cast<std::uint32_t>(std::unique(first, last) - first);
    }
  });
  X.erow.assign(P + 1, 0);
  for (std::size_t p = 0; p < P; ++p) X.erow[p + 1] = X.erow[p] + ucount[p + 1];
  X.edges.resize(X.erow[P]);
  par(P, [&](i64 b, i64 e) {
    for (i64 p = b; p < e; ++p) {
      const auto* src = hi_of.data() + boff[p];
      u64* dst = X.edges.data() + X.erow[p];
      for (std::uint32_t k = 0; k < ucount[p + 1]; ++k) dst[k] = (static_cast<u64>(p) << 32) | src[k];
    }
  });
}

Incidence edge_incidence(const Ctx& X) {
  const std::size_t P = X.num_points(), E = X.edges.size();
  Incidence I;
  I.off.assign(P + 1, 0);
  for (std::size_t e = 0; e < E; ++e) ++I.off[X.elo(e) + 1], ++I.off[X.ehi(e) + 1];
  for (std::size_t p = 0; p < P; ++p) I.off[p + 1] += I.off[p];
  I.edge.resize(I.off[P]);
  std::vector<i64> cur(I.off.begin(), I.off.end() - 1);
  for (std::size_t e = 0; e < E; ++e) {
    I.edge[cur[X.elo(e)]++] = e;
    I.edge[cur[X.ehi(e)]++] = e;
  }
  return I;
}

}  // namespace snapmc::mesher::unstructured
