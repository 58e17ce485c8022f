// GridMeshOptions::keep_components against an oracle written the simple way: per vertex, whether
// SnapMC would snap it (snap::qualifies over its six grid edges); the components of the strict
// '+' (26-connected) and '-' (6-connected) vertices by a plain flood fill; a component is
// protected when every vertex of it would snap. Properties on random tie-heavy and smooth volumes:
//  - no degenerate triangle, ever;
//  - at least the oracle's fully snapped components are protected (the unused-vertex rule may add
//    vertices to components that survive, never components beyond those);
//  - every crossing on a grid edge lies at least γ·L from both ends (the paper's precondition);
//  - snapped + protected vertices = the vertices the plain rule would snap.
#include <gtest/gtest.h>

#include <snapmc/mesher/snap_rule.hpp>

#include <array>
#include <cmath>
#include <random>
#include <vector>

#include "grid_test_util.hpp"

namespace snapmc::mesher {
namespace {

using namespace gridtest;

struct Oracle {
  std::uint64_t would_snap = 0, fully_snapped_components = 0;
};

Oracle oracle(const Volume& v, double iso, double gamma) {
  const auto [nx, ny, nz] = v.dims;
  const auto id = [&](std::int64_t x, std::int64_t y, std::int64_t z) { return x + nx * (y + ny * z); };
  const std::int64_t n = nx * ny * nz;
  std::vector<int> sign(n), snaps(n, 0);
  for (std::int64_t i = 0; i < n; ++i) {
    const double f = value_at(v, i);
    sign[i] = std::isnan(f) ? 9 : (f > iso) - (f < iso);
  }
  Oracle o;
  for (std::int64_t z = 0; z < nz; ++z)
    for (std::int64_t y = 0; y < ny; ++y)
      for (std::int64_t x = 0; x < nx; ++x) {
        const std::int64_t u = id(x, y, z);
        if (sign[u] != 1 && sign[u] != -1) continue;
        const std::array<std::int64_t, 3> c{x, y, z};
        for (int a = 0; a < 3; ++a)
          for (int up = 0; up < 2; ++up) {
            auto d = c;
            d[a] += up ? 1 : -1;
            if (d[a] < 0 || d[a] >= v.dims[a]) continue;
            const std::int64_t w = id(d[0], d[1], d[2]);
            if (sign[w] != -sign[u]) continue;
            if (snap::qualifies(iso, value_at(v, u), value_at(v, w), up == 1, v.spacing[a], gamma)) snaps[u] = 1;
          }
        o.would_snap += snaps[u];
      }
  std::vector<int> seen(n, 0);
  for (std::int64_t s = 0; s < n; ++s) {
    if (seen[s] || (sign[s] != 1 && sign[s] != -1)) continue;
    std::vector<std::int64_t> stack{s};
    seen[s] = 1;
    bool all = true;
    while (!stack.empty()) {
      const std::int64_t u = stack.back();
      stack.pop_back();
      all = all && snaps[u];
      const std::int64_t x = u % nx, y = (u / nx) % ny, z = u / (nx * ny);
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int m = std::abs(dx) + std::abs(dy) + std::abs(dz);
            if (m == 0 || (sign[s] == -1 && m != 1)) continue;
            if (x + dx < 0 || x + dx >= nx || y + dy < 0 || y + dy >= ny || z + dz < 0 || z + dz >= nz) continue;
            const std::int64_t w = id(x + dx, y + dy, z + dz);
            if (!seen[w] && sign[w] == sign[s]) {
              seen[w] = 1;
              stack.push_back(w);
            }
          }
    }
    o.fully_snapped_components += all;
  }
  return o;
}

void check(const Volume& v, double iso, double gamma, const std::string& what) {
  GridMeshOptions o = opts(iso);
  o.snap = gamma;
  o.keep_components = true;
  std::vector<std::uint64_t> keys;
  o.vertex_keys = &keys;
  GridMeshStats st;
  const SurfaceMesh m = mesh_grid(v, o, &st);
  const Oracle want = oracle(v, iso, gamma);
  ASSERT_EQ(count_degenerate(m), 0u) << what;
  EXPECT_EQ(st.protected_components, want.fully_snapped_components) << what;
  EXPECT_EQ(st.snapped_vertices + st.protected_vertices, want.would_snap) << what;
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const int kind = key_kind(keys[i]);
    if (kind == 0) continue;
    const int a = kind - 1;
    const auto g = static_cast<std::int64_t>(key_vertex(keys[i]));
    const std::int64_t c[3] = {g % v.dims[0], (g / v.dims[0]) % v.dims[1], g / (v.dims[0] * v.dims[1])};
    const double t = (m.points[i][a] - v.origin[a]) / v.spacing[a] - static_cast<double>(c[a]);
    ASSERT_GE(t, gamma - 1e-9) << what << " vertex " << i;
    ASSERT_LE(t, 1 - gamma + 1e-9) << what << " vertex " << i;
  }
}

TEST(KeepComponents, MatchesTheOracleOnRandomTieHeavyVolumes) {
  std::mt19937 rng(20261217);
  std::uniform_int_distribution<std::int64_t> dim(2, 9);
  const double gammas[] = {0.1, 0.25, 0.3, 0.5};
  for (int i = 0; i < 400; ++i) {
    const std::array<std::int64_t, 3> dims{dim(rng), dim(rng), dim(rng)};
    Volume v = i % 2 ? random_level_volume<std::uint8_t>(rng, dims, {0, 1, 2, 3, 7})
                     : random_level_volume<float>(rng, dims, {-1.0, 0.0, 0.25, 1.5, 4.0});
    if (i % 3 == 0) v.spacing = {1.0, 0.7, 1.3};
    check(v, i % 2 ? 2.0 : 0.0, gammas[i % 4], "volume " + std::to_string(i));
  }
}

TEST(KeepComponents, MatchesTheOracleOnSmoothFields) {
  std::mt19937 rng(7);
  for (int i = 0; i < 60; ++i) {
    const Volume v = smooth_volume(rng, {12, 11, 10}, 6);
    check(v, 0.35 + 0.01 * i, 0.3, "smooth " + std::to_string(i));
  }
}

TEST(KeepComponents, NeedsTheWholeGrid) {
  std::mt19937 rng(1);
  const Volume v = random_level_volume<float>(rng, {6, 6, 6}, {0, 1});
  GridMeshOptions o = opts(0.5);
  o.snap = 0.3;
  o.keep_components = true;
  o.block.offset = {2, 0, 0};
  o.block.global_dims = {8, 6, 6};
  EXPECT_THROW((void)mesh_grid(v, o), std::invalid_argument);
}

}  // namespace
}  // namespace snapmc::mesher
