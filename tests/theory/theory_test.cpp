// SnapMC quality bounds (Raman & Wenger 2008, §7 and Table 1):
//  - the §7 extremal configurations, evaluated exactly as printed, against the Table 1 figures
//    they are said to attain (and the ones that do not, as printed, pinned to their real value);
//  - the exhaustive search (bench/theory/snap_theory.hpp) reproduces Table 1 within its rounding,
//    and the bounds the checker relies on at γ = 0.3 hold;
//  - property: random smooth and random tie-heavy fields meshed by mesh_grid with SnapMC never
//    beat the bounds of the search.
#include "snap_theory.hpp"

#include <snapmc/mesher/builtin_tables.hpp>
#include <snapmc/mesher/grid_mesher.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <fstream>
#include <random>
#include <string>

using namespace snapmc;
using namespace snapmc::theory;

namespace {

Figures fig3(const std::array<Point3, 3>& p) { return triangle_figures(p[0], p[1], p[2]); }

// §7 configurations exactly as printed.
std::array<Point3, 3> cfg_a(double g) { return {{{g, 0, 0}, {0, g, 0}, {0, 0, g}}}; }
std::array<Point3, 3> cfg_b(double g) { return {{{0, -g, 0}, {1 - g, 0, 0}, {1, 1 - g, 0}}}; }
std::array<Point3, 3> cfg_c(double g) { return {{{1 - g, 1, 1}, {0, -g, 0}, {1, 1, 1 - g}}}; }
std::array<Point3, 3> cfg_d(double g) { return {{{1 - g, 1, 0}, {0, -g, 0}, {1, 1, g}}}; }
std::array<Point3, 3> cfg_e(double g) { return {{{1, g, 0}, {0, -g, 0}, {1, 1 + g, 0}}}; }
std::array<Point3, 3> cfg_f(double g) { return {{{0, 0, g}, {0, 0.5, 0}, {1, g, 0}}}; }
std::array<Point3, 3> cfg_g(double g) { return {{{-g, 0, 1}, {g, 0, 0}, {1, 0, -g}}}; }

// Bounds found by bench_theory (γ = 0.1 .. 0.5): infima of min edge / area / min angle, suprema
// of max angle.
constexpr double kGammas[] = {0.1, 0.2, 0.3, 0.4, 0.5};
constexpr double kBound[5][4] = {{0.141421, 0.008660, 4.664, 164.058},
                                 {0.282843, 0.034641, 8.948, 149.550},
                                 {0.424264, 0.077942, 12.731, 144.162},
                                 {0.565685, 0.100000, 6.340, 162.350},
                                 {0.500000, 0.0, 0.0, 180.0}};

}  // namespace

TEST(PaperConfigs, AttainTheirTable1Figures) {
  // a) min edge length, gamma = 0.1, 0.2, 0.3: 0.14, 0.28, 0.42 (= gamma*sqrt 2).
  EXPECT_NEAR(fig3(cfg_a(0.1)).min_edge, 0.14, 0.005);
  EXPECT_NEAR(fig3(cfg_a(0.2)).min_edge, 0.28, 0.005);
  EXPECT_NEAR(fig3(cfg_a(0.3)).min_edge, 0.42, 0.005);
  // a) min area 0.1 and 0.3: 0.01, 0.08 (= sqrt(3)/2 gamma^2).
  EXPECT_NEAR(fig3(cfg_a(0.1)).area, 0.01, 0.005);
  EXPECT_NEAR(fig3(cfg_a(0.3)).area, 0.08, 0.005);
  // b) min area 0.4: 0.1 (= (1 - 2 gamma)/2).
  EXPECT_NEAR(fig3(cfg_b(0.4)).area, 0.1, 1e-12);
  // c) min angle 0.1: 4.7°.
  EXPECT_NEAR(fig3(cfg_c(0.1)).min_angle, 4.7, 0.05);
  // g) max angle 0.3, 0.4: 144.2°, 162.4° (162.35 exactly; the paper rounds up), and its min
  // angle at 0.4 is Table 1's 6.4° (6.34°): g, not e, is the γ = 0.4 min-angle triangle.
  EXPECT_NEAR(fig3(cfg_g(0.3)).max_angle, 144.2, 0.05);
  EXPECT_NEAR(fig3(cfg_g(0.4)).max_angle, 162.4, 0.06);
  EXPECT_NEAR(fig3(cfg_g(0.4)).min_angle, 6.4, 0.07);
}

TEST(PaperConfigs, ThoseThatDoNotAttainTheirClaimAsPrinted) {
  // a) at 0.4: 0.566, Table 1 says 0.6; a) area at 0.2: 0.0346, Table 1 says 0.04.
  EXPECT_NEAR(fig3(cfg_a(0.4)).min_edge, 0.4 * std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(fig3(cfg_a(0.2)).area, std::sqrt(3.0) / 2 * 0.04, 1e-12);
  // c) at 0.2: 9.24°, Table 1 says 8.9° (the search's 8.95° triangle is another one).
  EXPECT_NEAR(fig3(cfg_c(0.2)).min_angle, 9.244, 0.001);
  // d) at 0.3: 13.87°, Table 1 says 12.7° (the search's 12.73° triangle is another one).
  EXPECT_NEAR(fig3(cfg_d(0.3)).min_angle, 13.871, 0.001);
  // e) at 0.4: 22.29°, Table 1 says 6.4°.
  EXPECT_NEAR(fig3(cfg_e(0.4)).min_angle, 22.286, 0.001);
  // f) at 0.1, 0.2: max angle 83.3°, 75.5°; Table 1 says 164.1°, 149.6°.
  EXPECT_NEAR(fig3(cfg_f(0.1)).max_angle, 83.309, 0.001);
  EXPECT_NEAR(fig3(cfg_f(0.2)).max_angle, 75.513, 0.001);
  // b) degenerates at gamma = 0.5 and g) too: the bounds vanish there.
  EXPECT_NEAR(fig3(cfg_b(0.5)).area, 0.0, 1e-12);
  EXPECT_NEAR(fig3(cfg_g(0.5)).area, 0.0, 1e-12);
}

TEST(Search, ReproducesTable1AndRealisesItsExtremes) {
  const auto& table = mesher::cube_table();
  EnumerationStats st;
  const auto configs = enumerate_configs(table, &st);
  ASSERT_FALSE(configs.empty());
  EXPECT_EQ(st.triangles, table.triangles.size());
  for (int gi = 0; gi < 4; ++gi) {
    const double g = kGammas[gi];
    const auto ex = search_bounds(configs, g);
    for (int m = 0; m < 4; ++m) {
      EXPECT_NEAR(ex[static_cast<std::size_t>(m)].value, kBound[gi][m], m >= 2 ? 2e-3 : 2e-6)
          << "gamma " << g << " " << metric_name(static_cast<Metric>(m));
      // the extreme exists: a concrete field meshed by mesh_grid contains the triangle
      const Config& c = configs[ex[static_cast<std::size_t>(m)].config];
      auto p = ex[static_cast<std::size_t>(m)].params;
      for (int k = 0; k < 3; ++k) {
        const auto kk = static_cast<std::size_t>(k);
        if (c.prims[kk].kind == Prim::Snap) p[kk] = std::clamp(p[kk], 1e-6, g - 1e-6);
        if (c.prims[kk].kind == Prim::Edge) p[kk] = std::clamp(p[kk], g + 1e-7, 1 - g - 1e-7);
      }
      Volume vol;
      std::array<Point3, 3> expected{};
      ASSERT_TRUE(realize(c, p, g, vol, expected)) << "gamma " << g << " " << metric_name(static_cast<Metric>(m));
      mesher::GridMeshOptions o;
      o.snap = g;
      o.table = &table;
      o.threads = 1;
      const auto mesh = mesher::mesh_grid(vol, o);
      bool found = false;
      for (const auto& t : mesh.triangles) {
        int hit = 0;
        for (const auto& e : expected)
          for (auto id : t) {
            const auto& q = mesh.points[id];
            if (std::abs(q[0] - e[0]) + std::abs(q[1] - e[1]) + std::abs(q[2] - e[2]) < 1e-7) {
              ++hit;
              break;
            }
          }
        found = found || hit == 3;
      }
      EXPECT_TRUE(found) << "gamma " << g << " " << metric_name(static_cast<Metric>(m));
    }
  }
  // What the checker relies on at gamma = 0.3.
  const auto ex = search_bounds(configs, 0.3);
  EXPECT_GE(ex[0].value, 0.42);
  EXPECT_GE(ex[2].value, 12.7);
  EXPECT_LE(ex[3].value, 144.2);
}

namespace {

void check_mesh(const SurfaceMesh& mesh, int gi, const char* what) {
  const double tol = 1e-6;
  for (const auto& t : mesh.triangles) {
    const Figures f = triangle_figures(mesh.points[t[0]], mesh.points[t[1]], mesh.points[t[2]]);
    ASSERT_GE(f.min_edge, kBound[gi][0] - tol) << what << " gamma " << kGammas[gi];
    ASSERT_GE(f.area, kBound[gi][1] - tol) << what << " gamma " << kGammas[gi];
    ASSERT_GE(f.min_angle, kBound[gi][2] - 1e-3) << what << " gamma " << kGammas[gi];
    ASSERT_LE(f.max_angle, kBound[gi][3] + 1e-3) << what << " gamma " << kGammas[gi];
  }
}

Volume make_volume(int n, const std::vector<double>& v) {
  Volume vol;
  vol.dims = {n, n, n};
  vol.values = v;
  return vol;
}

}  // namespace

TEST(Property, RandomFieldsNeverBeatTheBounds) {
  std::mt19937_64 rng(20081);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const auto& table = mesher::cube_table();
  constexpr int n = 14;
  std::uint64_t triangles = 0;
  for (int trial = 0; trial < 12; ++trial) {
    // smooth: a few random plane waves
    std::array<std::array<double, 5>, 4> w{};
    for (auto& x : w)
      for (auto& y : x) y = U(rng);
    std::vector<double> smooth(n * n * n), ties(n * n * n), quant(n * n * n), wild(n * n * n);
    for (int k = 0; k < n; ++k)
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
          double f = 0;
          for (const auto& a : w) f += std::sin(0.9 * (a[0] * i + a[1] * j + a[2] * k) + 3 * a[3]) * (1 + a[4]);
          const auto id = static_cast<std::size_t>(i + n * (j + n * k));
          smooth[id] = f;
          quant[id] = std::round(f * 3.0);                                       // smooth, many ties
          ties[id] = static_cast<double>(static_cast<int>(rng() % 5) - 2);        // {-2..2}: ties everywhere
          // random sign and log-uniform magnitude: crossings at every t, much snapping
          wild[id] = (U(rng) < 0 ? -1.0 : 1.0) * std::exp(4.0 * U(rng));
        }
    for (int gi = 0; gi < 5; ++gi) {
      mesher::GridMeshOptions o;
      o.snap = kGammas[gi];
      o.table = &table;
      o.threads = 1;
      for (double iso : {0.0, 0.5 * U(rng)}) {
        o.isovalue = iso;
        const auto m1 = mesher::mesh_grid(make_volume(n, smooth), o);
        const auto m2 = mesher::mesh_grid(make_volume(n, quant), o);
        o.isovalue = std::round(iso);  // integer isovalues: exact ties
        const auto m3 = mesher::mesh_grid(make_volume(n, ties), o);
        o.isovalue = 0.0;
        const auto m4 = mesher::mesh_grid(make_volume(n, wild), o);
        if (gi < 4) {  // at gamma = 0.5 only the edge bound is not trivial
          check_mesh(m1, gi, "smooth");
          check_mesh(m2, gi, "quantised");
          check_mesh(m3, gi, "ties");
          check_mesh(m4, gi, "log-random");
        } else {
          for (const auto* m : {&m1, &m2, &m3, &m4})
            for (const auto& t : m->triangles)
              ASSERT_GE(triangle_figures(m->points[t[0]], m->points[t[1]], m->points[t[2]]).min_edge, 0.5 - 1e-6);
        }
        triangles += m1.num_triangles() + m2.num_triangles() + m3.num_triangles() + m4.num_triangles();
      }
    }
  }
  EXPECT_GT(triangles, 10000u);
}

namespace {

/// A small uint8 volume of the shared data (spacing 1 1 1 per its .nhdr), or an empty volume.
Volume read_shared_u8(const std::string& rel, std::int64_t nx, std::int64_t ny, std::int64_t nz) {
  Volume v;
  std::ifstream in(std::string(SNAPMC_SHARED_DATA) + "/" + rel, std::ios::binary);
  if (!in) return v;
  std::vector<std::uint8_t> data(static_cast<std::size_t>(nx * ny * nz));
  in.read(reinterpret_cast<char*>(data.data()), static_cast<std::streamsize>(data.size()));
  if (in.gcount() != static_cast<std::streamsize>(data.size())) return v;
  v.dims = {nx, ny, nz};
  v.values = std::move(data);
  return v;
}

}  // namespace

TEST(Property, RealVolumesNeverBeatTheBounds) {
  struct Case {
    const char* file;
    std::int64_t nx, ny, nz;
    std::vector<double> isovalues;
  };
  const Case cases[] = {
      {"volumes/fuel/fuel_64x64x64_uint8.raw", 64, 64, 64, {80.0, 80.5, 20.0}},
      {"volumes/silicium/silicium_98x34x34_uint8.raw", 98, 34, 34, {60.5, 130.5, 130.0}},
      {"volumes/nucleon/nucleon_41x41x41_uint8.raw", 41, 41, 41, {50.0, 100.5}},
      {"volumes/neghip/neghip_cropped_64x64x64_uint8.raw", 64, 64, 64, {40.0, 100.5}},
  };
  int meshed = 0;
  for (const auto& cs : cases) {
    const Volume vol = read_shared_u8(cs.file, cs.nx, cs.ny, cs.nz);
    if (vol.num_points() == 0) continue;
    for (double iso : cs.isovalues)
      for (int gi = 0; gi < 4; ++gi) {
        mesher::GridMeshOptions o;
        o.isovalue = iso;
        o.snap = kGammas[gi];
        o.table = &mesher::cube_table();
        const auto mesh = mesher::mesh_grid(vol, o);
        EXPECT_GT(mesh.num_triangles(), 0u) << cs.file << " iso " << iso;
        check_mesh(mesh, gi, cs.file);
        ++meshed;
      }
  }
  if (meshed == 0) GTEST_SKIP() << "shared volumes not found under " << SNAPMC_SHARED_DATA;
}
