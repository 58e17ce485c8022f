// GridMeshOptions::keep_components against oracles written the simple way:
//  - per vertex, whether SnapMC would snap it (snap::qualifies over its six grid edges); the
//    components of the strict '+' (26-connected) and '-' (6-connected) vertices by a plain flood
//    fill; a component is protected when every vertex of it would snap;
//  - after meshing, the snapped vertices are the output's '=' vertices whose value is not the
//    isovalue (every snapped vertex is used: their number must equal the stats' count); within
//    every original component the vertices that are not snapped must be non-empty (no component
//    vanishes) and one connected set in the component's connectivity (no component splits);
//  - the directed Hausdorff distance from the unsnapped extended-MC surface to the output is at
//    most one grid unit (quality::directed_distance, exact closest points on the output);
//  - every crossing on a grid edge lies at least γ·L from both ends (the paper's precondition),
//    no triangle is degenerate, no flat duplicate pair is left, and for γ = 0.3 on unit cubes no
//    angle is below the paper's bound (12.7°);
//  - the output does not depend on the thread count.
// On random tie-heavy volumes (many values equal to the isovalue), smooth fields, and volumes with
// planted thin structures (bars, plates, ribbons, dumbbells, diagonal tubes, thin '-' gaps) whose
// every vertex would snap.
#include <gtest/gtest.h>

#include <snapmc/mesher/snap_rule.hpp>
#include <snapmc/quality/distance.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <vector>

#include "grid_test_util.hpp"

namespace snapmc::mesher {
namespace {

using namespace gridtest;
using i64 = std::int64_t;

/// The vertices and signs of a volume, and the plain flood fill of its strict components.
struct Grid3 {
  i64 nx, ny, nz;
  std::vector<int> sign;  ///< -1, 0 ('='), 1, 9 (non-finite)
  explicit Grid3(const Volume& v, double iso) : nx(v.dims[0]), ny(v.dims[1]), nz(v.dims[2]) {
    sign.resize(static_cast<std::size_t>(nx * ny * nz));
    for (i64 i = 0; i < nx * ny * nz; ++i) {
      const double f = value_at(v, i);
      sign[static_cast<std::size_t>(i)] = std::isnan(f) ? 9 : (f > iso) - (f < iso);
    }
  }
  [[nodiscard]] i64 id(i64 x, i64 y, i64 z) const { return x + nx * (y + ny * z); }
  /// The component (same sign, 26-connected for '+', 6 for '-') of `start` among the vertices
  /// with in[v] set.
  [[nodiscard]] std::vector<i64> flood(i64 start, const std::vector<char>& in) const {
    const int sg = sign[static_cast<std::size_t>(start)];
    std::vector<char> seen(in.size(), 0);
    std::vector<i64> stack{start}, out;
    seen[static_cast<std::size_t>(start)] = 1;
    while (!stack.empty()) {
      const i64 u = stack.back();
      stack.pop_back();
      out.push_back(u);
      const i64 x = u % nx, y = (u / nx) % ny, z = u / (nx * ny);
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int m = std::abs(dx) + std::abs(dy) + std::abs(dz);
            if (m == 0 || (sg == -1 && m != 1)) continue;
            if (x + dx < 0 || x + dx >= nx || y + dy < 0 || y + dy >= ny || z + dz < 0 || z + dz >= nz) continue;
            const i64 w = id(x + dx, y + dy, z + dz);
            if (!seen[static_cast<std::size_t>(w)] && in[static_cast<std::size_t>(w)] && sign[static_cast<std::size_t>(w)] == sg) {
              seen[static_cast<std::size_t>(w)] = 1;
              stack.push_back(w);
            }
          }
    }
    return out;
  }
};

struct Oracle {
  std::uint64_t would_snap = 0, fully_snapped_components = 0;
  std::vector<char> snaps;
};

Oracle oracle(const Volume& v, double iso, double gamma) {
  const Grid3 G(v, iso);
  const i64 n = G.nx * G.ny * G.nz;
  Oracle o;
  o.snaps.assign(static_cast<std::size_t>(n), 0);
  for (i64 z = 0; z < G.nz; ++z)
    for (i64 y = 0; y < G.ny; ++y)
      for (i64 x = 0; x < G.nx; ++x) {
        const i64 u = G.id(x, y, z);
        const int su = G.sign[static_cast<std::size_t>(u)];
        if (su != 1 && su != -1) continue;
        const std::array<i64, 3> c{x, y, z};
        for (int a = 0; a < 3; ++a)
          for (int up = 0; up < 2; ++up) {
            auto d = c;
            d[a] += up ? 1 : -1;
            if (d[a] < 0 || d[a] >= v.dims[a]) continue;
            const i64 w = G.id(d[0], d[1], d[2]);
            if (G.sign[static_cast<std::size_t>(w)] != -su) continue;
            if (snap::qualifies(iso, value_at(v, u), value_at(v, w), up == 1, v.spacing[a], gamma))
              o.snaps[static_cast<std::size_t>(u)] = 1;
          }
        o.would_snap += o.snaps[static_cast<std::size_t>(u)];
      }
  const std::vector<char> all(static_cast<std::size_t>(n), 1);
  std::vector<char> seen(static_cast<std::size_t>(n), 0);
  for (i64 s = 0; s < n; ++s) {
    const int ss = G.sign[static_cast<std::size_t>(s)];
    if (seen[static_cast<std::size_t>(s)] || (ss != 1 && ss != -1)) continue;
    bool every = true;
    for (const i64 u : G.flood(s, all)) {
      seen[static_cast<std::size_t>(u)] = 1;
      every = every && o.snaps[static_cast<std::size_t>(u)];
    }
    o.fully_snapped_components += every;
  }
  return o;
}

/// Vanished or split components: for every original strict component, the number of pieces its
/// vertices that are not in `snapped` fall into (must be exactly 1). Appends a message per bad one.
int bad_components(const Volume& v, double iso, const std::vector<char>& snapped, std::string& why) {
  const Grid3 G(v, iso);
  const i64 n = G.nx * G.ny * G.nz;
  const std::vector<char> all(static_cast<std::size_t>(n), 1);
  std::vector<char> stays(static_cast<std::size_t>(n));
  for (i64 i = 0; i < n; ++i) stays[static_cast<std::size_t>(i)] = !snapped[static_cast<std::size_t>(i)];
  std::vector<char> seen(static_cast<std::size_t>(n), 0);
  int bad = 0;
  for (i64 s = 0; s < n; ++s) {
    const int ss = G.sign[static_cast<std::size_t>(s)];
    if (seen[static_cast<std::size_t>(s)] || (ss != 1 && ss != -1)) continue;
    const std::vector<i64> comp = G.flood(s, all);
    std::vector<char> counted(static_cast<std::size_t>(n), 0);
    int pieces = 0;
    for (const i64 u : comp) {
      seen[static_cast<std::size_t>(u)] = 1;
      if (!stays[static_cast<std::size_t>(u)] || counted[static_cast<std::size_t>(u)]) continue;
      ++pieces;
      for (const i64 w : G.flood(u, stays)) counted[static_cast<std::size_t>(w)] = 1;
    }
    if (pieces != 1) {
      ++bad;
      why += " component of vertex " + std::to_string(s) + " (" + std::to_string(comp.size()) + " vertices, sign " +
             std::to_string(ss) + ") " + (pieces == 0 ? "vanished" : "split into " + std::to_string(pieces));
    }
  }
  return bad;
}

struct Meshed {
  SurfaceMesh mesh;
  GridMeshStats st;
  std::vector<std::uint64_t> keys;
};

Meshed run(const Volume& v, double iso, double gamma, bool keep, int threads = 0) {
  GridMeshOptions o = opts(iso);
  o.snap = gamma;
  o.keep_components = keep;
  o.threads = threads;
  Meshed r;
  o.vertex_keys = &r.keys;
  r.mesh = mesh_grid(v, o, &r.st);
  return r;
}

/// Every property of the file comment, for one volume.
void check(const Volume& v, double iso, double gamma, const std::string& what) {
  SCOPED_TRACE(what);
  const Meshed r = run(v, iso, gamma, true);
  const SurfaceMesh& m = r.mesh;
  const Oracle want = oracle(v, iso, gamma);
  ASSERT_EQ(count_degenerate(m), 0u);
  EXPECT_EQ(r.st.protected_components, want.fully_snapped_components);
  EXPECT_EQ(r.st.snapped_vertices + r.st.protected_vertices, want.would_snap);
  EXPECT_EQ(r.st.duplicate_pairs, 0u) << "a collapsed sheet is left";
  // the snapped vertices: '=' vertices of the output that are strict in the field
  const i64 n = v.dims[0] * v.dims[1] * v.dims[2];
  std::vector<char> snapped(static_cast<std::size_t>(n), 0);
  std::uint64_t nsnapped = 0;
  for (std::size_t i = 0; i < r.keys.size(); ++i) {
    const int kind = key_kind(r.keys[i]);
    const auto g = static_cast<i64>(key_vertex(r.keys[i]));
    if (kind == 0) {
      if (value_at(v, g) != iso) {
        snapped[static_cast<std::size_t>(g)] = 1;
        ++nsnapped;
        EXPECT_TRUE(want.snaps[static_cast<std::size_t>(g)]) << "vertex " << g << " snapped without a reason";
      }
      continue;
    }
    const int a = kind - 1;
    const i64 c[3] = {g % v.dims[0], (g / v.dims[0]) % v.dims[1], g / (v.dims[0] * v.dims[1])};
    const double t = (m.points[i][a] - v.origin[a]) / v.spacing[a] - static_cast<double>(c[a]);
    ASSERT_GE(t, gamma - 1e-9) << "crossing " << i << " on the edge from vertex " << g;
    ASSERT_LE(t, 1 - gamma + 1e-9) << "crossing " << i << " on the edge from vertex " << g;
  }
  EXPECT_EQ(nsnapped, r.st.snapped_vertices) << "a snapped vertex no triangle uses";
  std::string why;
  EXPECT_EQ(bad_components(v, iso, snapped, why), 0) << why;
  // fidelity: the unsnapped surface within one grid unit of the output
  const SurfaceMesh ref = run(v, iso, 0, false).mesh;
  if (!ref.triangles.empty()) {
    ASSERT_FALSE(m.triangles.empty());
    quality::DistanceOptions d;
    d.length_unit = std::min({v.spacing[0], v.spacing[1], v.spacing[2]});
    const auto dist = quality::directed_distance(ref, m, d);
    EXPECT_LE(dist.hausdorff, 1.0 + 1e-9) << "farthest unsnapped point (" << dist.farthest_point[0] << ", "
                                          << dist.farthest_point[1] << ", " << dist.farthest_point[2] << ")";
  }
  if (gamma == 0.3 && v.spacing == std::array<double, 3>{1, 1, 1} && !m.triangles.empty()) {
    EXPECT_GE(shape(m).min_angle, 12.7);
  }
}

TEST(KeepComponents, MatchesTheOraclesOnRandomTieHeavyVolumes) {
  std::mt19937 rng(20261217);
  std::uniform_int_distribution<i64> dim(2, 9);
  const double gammas[] = {0.1, 0.25, 0.3, 0.5};
  for (int i = 0; i < 400; ++i) {
    const std::array<i64, 3> dims{dim(rng), dim(rng), dim(rng)};
    Volume v = i % 2 ? random_level_volume<std::uint8_t>(rng, dims, {0, 1, 2, 3, 7})
                     : random_level_volume<float>(rng, dims, {-1.0, 0.0, 0.25, 1.5, 4.0});
    if (i % 3 == 0) v.spacing = {1.0, 0.7, 1.3};
    check(v, i % 2 ? 2.0 : 0.0, gammas[i % 4], "volume " + std::to_string(i));
  }
}

TEST(KeepComponents, MatchesTheOraclesOnSmoothFields) {
  std::mt19937 rng(7);
  for (int i = 0; i < 60; ++i) {
    const Volume v = smooth_volume(rng, {12, 11, 10}, 6);
    check(v, 0.35 + 0.01 * i, 0.3, "smooth " + std::to_string(i));
  }
}

TEST(KeepComponents, MatchesTheOraclesOnPlantedThinStructures) {
  std::mt19937 rng(424242);
  std::uniform_int_distribution<i64> dim(6, 16);
  for (int i = 0; i < 300; ++i) {
    const std::array<i64, 3> dims{dim(rng), dim(rng), dim(rng)};
    const bool gaps = i % 3 == 2;  // thin '-' gaps in a '+' background
    Volume v = gaps ? planted_volume(rng, dims, 1.0, -0.08) : planted_volume(rng, dims, -1.0, 0.08);
    if (i % 5 == 4) v.spacing = {1.0, 1.0, 0.5};
    check(v, 0.0, i % 4 == 3 ? 0.45 : 0.3, "planted " + std::to_string(i));
  }
}

/// Each planted shape alone, where snapping without keep_components loses it: the checks hold,
/// and the shape's vertices were indeed all going to snap.
TEST(KeepComponents, KeepsEachThinShape) {
  struct Case {
    const char* name;
    std::vector<std::array<i64, 3>> voxels;
  };
  std::vector<Case> cases;
  const auto add_line = [](Case& c, std::array<i64, 3> p, std::array<i64, 3> d, int n) {
    for (int s = 0; s < n; ++s) c.voxels.push_back({p[0] + s * d[0], p[1] + s * d[1], p[2] + s * d[2]});
  };
  const auto add_cube = [](Case& c, std::array<i64, 3> p) {
    for (i64 dz = -1; dz <= 1; ++dz)
      for (i64 dy = -1; dy <= 1; ++dy)
        for (i64 dx = -1; dx <= 1; ++dx) c.voxels.push_back({p[0] + dx, p[1] + dy, p[2] + dz});
  };
  {
    Case c{"bar", {}};
    add_line(c, {2, 5, 5}, {1, 0, 0}, 9);
    cases.push_back(c);
  }
  {
    Case c{"diagonal tube", {}};
    add_line(c, {2, 2, 5}, {1, 1, 0}, 8);
    cases.push_back(c);
  }
  {
    Case c{"plate", {}};
    for (int y = 3; y < 9; ++y) add_line(c, {2, y, 5}, {1, 0, 0}, 8);
    cases.push_back(c);
  }
  for (const bool ribbon : {false, true}) {
    Case c{ribbon ? "dumbbell with a ribbon" : "dumbbell with a bar", {}};
    add_cube(c, {2, 5, 5});
    add_cube(c, {10, 5, 5});
    add_line(c, {3, 5, 5}, {1, 0, 0}, 7);
    if (ribbon) add_line(c, {3, 6, 5}, {1, 0, 0}, 7);
    cases.push_back(c);
  }
  for (const Case& c : cases) {
    Volume v;
    v.dims = {13, 11, 11};
    std::vector<float> f(13 * 11 * 11, -1.0f);
    for (const auto& p : c.voxels) f[static_cast<std::size_t>(p[0] + 13 * (p[1] + 11 * p[2]))] = 0.08f;
    if (std::string(c.name).rfind("dumbbell", 0) == 0)
      for (const i64 x : {2, 10}) f[static_cast<std::size_t>(x + 13 * (5 + 11 * 5))] = 1.0f;  // the bells' centres stay
    v.values = std::move(f);
    check(v, 0.0, 0.3, c.name);
    // plain SnapMC drops the shape, or moves its surface away, or collapses it to a flat
    // double sheet (which --manifold would cut off as a pillow)
    const Meshed plain = run(v, 0.0, 0.3, false);
    const SurfaceMesh ref = run(v, 0.0, 0, false).mesh;
    const bool lost = plain.mesh.triangles.empty() || plain.st.duplicate_pairs > 0 ||
                      quality::directed_distance(ref, plain.mesh, {}).hausdorff > 1.0;
    EXPECT_TRUE(lost) << c.name << ": not a shape that snapping loses";
  }
}

/// A sliver thinner than a cell (aneurism at 100.5, around grid vertex (150,127,166)): the '+'
/// vertex 128 has its crossings at 0.215 below and 0.887 above it, and snapping folds the sliver
/// onto its lower side, 1.10 grid units from the upper crossing. keep_components keeps it.
TEST(KeepComponents, KeepsASliverFoldedOntoOneSide) {
  constexpr int kW[5][5][5] = {  // [z][y][x], z = 164..168, y = 125..129, x = 148..152
      {{0, 14, 0, 0, 0}, {0, 0, 0, 0, 0}, {0, 0, 0, 45, 0}, {0, 0, 0, 67, 62}, {0, 0, 0, 0, 108}},
      {{0, 0, 0, 0, 0}, {0, 0, 0, 0, 0}, {11, 29, 0, 67, 0}, {9, 0, 27, 172, 40}, {0, 0, 70, 19, 0}},
      {{0, 0, 0, 0, 0}, {0, 0, 38, 0, 0}, {0, 0, 128, 14, 0}, {0, 0, 25, 5, 0}, {0, 78, 18, 0, 0}},
      {{0, 0, 0, 0, 0}, {0, 46, 61, 0, 0}, {0, 0, 97, 0, 0}, {0, 0, 0, 0, 0}, {0, 122, 0, 0, 0}},
      {{0, 0, 0, 0, 0}, {0, 74, 0, 0, 0}, {0, 0, 0, 0, 0}, {48, 15, 0, 0, 0}, {0, 0, 0, 0, 0}}};
  Volume v;
  v.dims = {7, 7, 7};
  std::vector<std::uint8_t> f(343, 0);
  for (int z = 0; z < 5; ++z)
    for (int y = 0; y < 5; ++y)
      for (int x = 0; x < 5; ++x) f[static_cast<std::size_t>(x + 1 + 7 * (y + 1 + 7 * (z + 1)))] = static_cast<std::uint8_t>(kW[z][y][x]);
  v.values = std::move(f);
  const SurfaceMesh ref = run(v, 100.5, 0, false).mesh;
  EXPECT_GT(quality::directed_distance(ref, run(v, 100.5, 0.3, false).mesh, {}).hausdorff, 1.0);
  check(v, 100.5, 0.3, "aneurism sliver");
}

/// A single '+' vertex whose six crossings all lie closer than γ to it: plain SnapMC drops it;
/// keep_components keeps it with its crossings moved out (kept_fraction).
TEST(KeepComponents, MovesTheCrossingsOfAKeptVertexHalfwayUpToHalfAUnit) {
  // A lone kept vertex: its crossings (0.09 of each edge from it) move out to the middle of the
  // edge, but no farther than half a grid unit (the smallest spacing, here 0.5) and never nearer
  // than γ·L: x (L = 1) to 0.25 -> γ·L = 0.3, y (L = 2) to 0.25 -> 0.6, z (L = 0.5) to 0.25.
  Volume v;
  v.dims = {3, 3, 3};
  std::vector<double> f(27, -1.0);
  f[13] = 0.1;
  v.values = f;
  v.spacing = {1.0, 2.0, 0.5};
  EXPECT_TRUE(run(v, 0.0, 0.3, false).mesh.triangles.empty());
  const Meshed r = run(v, 0.0, 0.3, true);
  ASSERT_EQ(r.st.protected_components, 1u);
  ASSERT_EQ(r.keys.size(), 6u);
  const double want[3] = {0.3, 0.6, 0.25};
  for (std::size_t i = 0; i < r.keys.size(); ++i) {
    const int a = key_kind(r.keys[i]) - 1;
    ASSERT_GE(a, 0);
    const double off = r.mesh.points[i][a] - 1.0 * v.spacing[a];  // from the centre vertex
    EXPECT_NEAR(std::abs(off), want[a], 1e-12) << "axis " << a;
  }
  // isotropic: the kept piece is the regular octahedron through the edges' midpoints (60°)
  v.spacing = {1.0, 1.0, 1.0};
  const Meshed iso = run(v, 0.0, 0.3, true);
  ASSERT_EQ(iso.keys.size(), 6u);
  for (std::size_t i = 0; i < iso.keys.size(); ++i) {
    const int a = key_kind(iso.keys[i]) - 1;
    EXPECT_NEAR(std::abs(iso.mesh.points[i][a] - 1.0), 0.5, 1e-12) << "axis " << a;
  }
  EXPECT_NEAR(shape(iso.mesh).min_angle, 60.0, 1e-9);
}

/// A sheet of '=' values with '-' on both sides is a flat duplicate pair in extended MC; with
/// keep_components it gets lifted corners, so no duplicate is left, and stays within one grid unit.
TEST(KeepComponents, ThickensCollapsedSheets) {
  Volume v;
  v.dims = {9, 9, 7};
  std::vector<float> f(9 * 9 * 7, -1.0f);
  for (int y = 2; y < 7; ++y)
    for (int x = 2; x < 7; ++x) f[static_cast<std::size_t>(x + 9 * (y + 9 * 3))] = 0.0f;
  v.values = std::move(f);
  EXPECT_GT(run(v, 0.0, 0.3, false).st.duplicate_pairs, 0u);
  const Meshed r = run(v, 0.0, 0.3, true);
  EXPECT_EQ(r.st.duplicate_pairs, 0u);
  EXPECT_GT(r.st.lifted_vertices, 0u);
  EXPECT_LE(r.st.lifted_vertices, 9u);  // the even corners of the 5 x 5 sheet
  check(v, 0.0, 0.3, "sheet");
}

TEST(KeepComponents, DoesNotDependOnTheThreadCount) {
  std::mt19937 rng(99);
  for (int i = 0; i < 40; ++i) {
    const std::array<i64, 3> dims{24, 20, 18};
    const Volume v = i % 2 ? planted_volume(rng, dims, -1.0, 0.08) : random_level_volume<float>(rng, dims, {-1, 0, 0.2, 1});
    const Meshed a = run(v, 0.0, 0.3, true, 1);
    for (const int t : {2, 3}) {
      const Meshed b = run(v, 0.0, 0.3, true, t);
      ASSERT_EQ(a.keys, b.keys) << "volume " << i << ", " << t << " threads";
      ASSERT_EQ(a.mesh.triangles, b.mesh.triangles) << "volume " << i << ", " << t << " threads";
      ASSERT_EQ(a.mesh.points, b.mesh.points) << "volume " << i << ", " << t << " threads";
      ASSERT_EQ(a.st.protected_vertices, b.st.protected_vertices);
      ASSERT_EQ(a.st.lifted_vertices, b.st.lifted_vertices);
    }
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
