// Property tests of the regular-grid mesher (extended MC, classic MC, SnapMC, blocks).

#include <gtest/gtest.h>

#include <cstring>
#include <limits>
#include <unordered_map>

#include "grid_test_util.hpp"

using namespace snapmc;
using namespace gridtest;
using mesher::GridMeshOptions;
using mesher::GridMeshStats;
using mesher::mesh_grid;

namespace {

std::array<std::int64_t, 3> random_dims(std::mt19937& rng, int lo = 5, int hi = 12) {
  std::uniform_int_distribution<int> d(lo, hi);
  return {d(rng), d(rng), d(rng)};
}

/// Exact label of a small-level value (the test volumes hold values exactly representable).
int label_of(double v, double iso) { return v < iso ? 0 : (v > iso ? 2 : 1); }

std::int64_t lin(const Volume& v, std::int64_t i, std::int64_t j, std::int64_t k) {
  return i + v.dims[0] * (j + v.dims[1] * k);
}

/// Checks shared by every random volume: finite coordinates, no degenerate triangle, every key
/// legal, every bipolar grid edge crossed (separation), ids in range.
void check_extended_properties(const Volume& v, double iso, const std::string& what) {
  std::vector<std::uint64_t> keys;
  auto o = opts(iso);
  o.vertex_keys = &keys;
  GridMeshStats st;
  const SurfaceMesh m = mesh_grid(v, o, &st);
  ASSERT_EQ(keys.size(), m.points.size()) << what;
  ASSERT_EQ(st.triangles, m.triangles.size());
  for (const auto& p : m.points)
    for (double c : p) ASSERT_TRUE(std::isfinite(c)) << what;
  for (const auto& t : m.triangles)
    for (auto id : t) ASSERT_LT(id, m.points.size()) << what;
  EXPECT_EQ(count_degenerate(m), 0u) << what;
  std::set<std::uint64_t> keyset(keys.begin(), keys.end());
  ASSERT_EQ(keyset.size(), keys.size()) << what << ": duplicate keys";
  // every key is a '=' vertex or a bipolar edge
  for (auto key : keys) {
    const auto g = static_cast<std::int64_t>(mesher::key_vertex(key));
    const int kind = mesher::key_kind(key);
    const double a = value_at(v, g);
    if (kind == 0) {
      EXPECT_EQ(label_of(a, iso), 1) << what;
    } else {
      const std::int64_t stride = kind == 1 ? 1 : kind == 2 ? v.dims[0] : v.dims[0] * v.dims[1];
      const double b = value_at(v, g + stride);
      EXPECT_EQ(label_of(a, iso) + label_of(b, iso), 2) << what;
      EXPECT_NE(label_of(a, iso), 1) << what;
    }
  }
  // separation: every strictly bipolar edge is a vertex of the mesh
  for (std::int64_t k = 0; k < v.dims[2]; ++k)
    for (std::int64_t j = 0; j < v.dims[1]; ++j)
      for (std::int64_t i = 0; i < v.dims[0]; ++i) {
        const std::int64_t g = lin(v, i, j, k);
        const int la = label_of(value_at(v, g), iso);
        const std::array<std::int64_t, 3> c{i, j, k};
        const std::array<std::int64_t, 3> stride{1, v.dims[0], v.dims[0] * v.dims[1]};
        for (int a = 0; a < 3; ++a) {
          if (c[static_cast<std::size_t>(a)] + 1 >= v.dims[static_cast<std::size_t>(a)]) continue;
          const int lb = label_of(value_at(v, g + stride[static_cast<std::size_t>(a)]), iso);
          if (la != 1 && lb != 1 && la != lb) {
            EXPECT_TRUE(keyset.count(mesher::grid_vertex_key(static_cast<std::uint64_t>(g), a + 1)))
                << what << ": bipolar edge not crossed";
          }
        }
      }
}

template <class T>
void random_property_run(const std::vector<double>& levels, std::uint32_t seed0) {
  for (std::uint32_t s = 0; s < 12; ++s) {
    std::mt19937 rng(seed0 + s);
    const Volume v = random_level_volume<T>(rng, random_dims(rng), levels);
    std::vector<double> isos = levels;
    for (std::size_t i = 0; i + 1 < levels.size(); ++i) isos.push_back(0.5 * (levels[i] + levels[i + 1]));
    for (double iso : isos)
      check_extended_properties(v, iso, std::string(scalar_type_name(v.type())) + " seed " + std::to_string(seed0 + s) +
                                            " iso " + std::to_string(iso));
  }
}

}  // namespace

TEST(GridMesher, RandomTiesAllTypes) {
  random_property_run<std::uint8_t>({0, 1, 2, 3}, 100);
  random_property_run<std::int8_t>({-2, -1, 0, 1}, 200);
  random_property_run<std::uint16_t>({10, 20, 30}, 300);
  random_property_run<std::int16_t>({-5, 0, 5, 7}, 400);
  random_property_run<std::uint32_t>({1, 2, 3}, 500);
  random_property_run<std::int32_t>({-1, 0, 1, 2}, 600);
  random_property_run<std::uint64_t>({4, 5, 6}, 700);
  random_property_run<std::int64_t>({-3, -2, 9}, 800);
  random_property_run<float>({-1.0, 0.0, 0.25, 1.0}, 900);
  random_property_run<double>({-0.5, 0.0, 0.75}, 1000);
}

TEST(GridMesher, ThreeLevelsSnapNoDegenerate) {
  // SnapMC on tie-heavy random data: still no degenerate triangle, every vertex finite.
  for (std::uint32_t s = 0; s < 30; ++s) {
    std::mt19937 rng(5000 + s);
    const Volume v = random_level_volume<float>(rng, random_dims(rng), {0.0, 1.0, 2.5, 4.0});
    for (double gamma : {0.1, 0.3, 0.5}) {
      auto o = opts(1.2);
      o.snap = gamma;
      const SurfaceMesh m = mesh_grid(v, o);
      EXPECT_EQ(count_degenerate(m), 0u) << "seed " << s << " gamma " << gamma;
    }
  }
}

TEST(GridMesher, ThreadCountIndependent) {
  for (std::uint32_t s = 0; s < 6; ++s) {
    std::mt19937 rng(42 + s);
    const Volume v = s % 2 ? random_level_volume<std::uint8_t>(rng, {23, 17, 29}, {0, 1, 2, 3})
                           : smooth_volume(rng, {24, 20, 31});
    for (double gamma : {0.0, 0.3}) {
      SurfaceMesh ref;
      for (int threads : {1, 2, 4}) {
        auto o = opts(s % 2 ? 1.0 : 0.4);
        o.snap = gamma;
        o.threads = threads;
        o.normals = true;
        o.duplicates = GridMeshOptions::Duplicates::KeepOne;
        const SurfaceMesh m = mesh_grid(v, o);
        if (threads == 1) {
          ref = m;
          EXPECT_GT(m.triangles.size(), 0u);
          continue;
        }
        ASSERT_EQ(m.points.size(), ref.points.size());
        ASSERT_EQ(m.triangles.size(), ref.triangles.size());
        EXPECT_EQ(std::memcmp(m.points.data(), ref.points.data(), m.points.size() * sizeof(Point3)), 0);
        EXPECT_EQ(std::memcmp(m.triangles.data(), ref.triangles.data(), m.triangles.size() * 12), 0);
        EXPECT_EQ(std::memcmp(m.normals.data(), ref.normals.data(), m.normals.size() * 12), 0);
      }
    }
  }
}

TEST(GridMesher, ClosedManifoldGenericIsovalue) {
  for (std::uint32_t s = 0; s < 20; ++s) {
    std::mt19937 rng(77 + s);
    Volume v = smooth_volume(rng, random_dims(rng, 8, 16), 5);
    auto& vals = std::get<std::vector<double>>(v.values);
    // keep the surface away from the grid boundary: boundary values far below the isovalue
    for (std::int64_t k = 0; k < v.dims[2]; ++k)
      for (std::int64_t j = 0; j < v.dims[1]; ++j)
        for (std::int64_t i = 0; i < v.dims[0]; ++i)
          if (i == 0 || j == 0 || k == 0 || i == v.dims[0] - 1 || j == v.dims[1] - 1 || k == v.dims[2] - 1)
            vals[static_cast<std::size_t>(lin(v, i, j, k))] = -10.0;
    const double iso = 0.3 + 1e-9 * s;
    for (const auto* tab : {&ternary_table(), &binary_table()}) {
      const SurfaceMesh m = mesh_grid(v, opts(iso, *tab));
      std::string why;
      EXPECT_TRUE(is_closed_oriented_manifold_edges(m, &why)) << "seed " << s << ": " << why;
      EXPECT_EQ(count_degenerate(m), 0u);
    }
    // the two tables agree when nothing ties
    EXPECT_EQ(mesh_grid(v, opts(iso)).points, mesh_grid(v, opts(iso, binary_table())).points);
  }
}

TEST(GridMesher, ClassicReproducesDegenerateTrianglesAtTies) {
  std::size_t classic_bad = 0, extended_bad = 0;
  for (std::uint32_t s = 0; s < 20; ++s) {
    std::mt19937 rng(900 + s);
    const Volume v = random_level_volume<std::uint8_t>(rng, random_dims(rng), {0, 1, 2});
    classic_bad += count_degenerate(mesh_grid(v, opts(1.0, binary_table())));
    extended_bad += count_degenerate(mesh_grid(v, opts(1.0)));
  }
  EXPECT_GT(classic_bad, 0u);
  EXPECT_EQ(extended_bad, 0u);
}

namespace {

/// SnapMC on smooth fields with unit spacing: quality bounds of the paper's Table 1.
void check_snap_bounds(double gamma, double min_angle, double max_angle, double min_edge) {
  Shape worst;
  std::size_t tris = 0;
  for (std::uint32_t s = 0; s < 25; ++s) {
    std::mt19937 rng(1234 + s);
    const Volume v = smooth_volume(rng, random_dims(rng, 14, 22), 5);
    for (double iso : {0.2, 0.45, 0.7}) {
      auto o = opts(iso);
      o.snap = gamma;
      const SurfaceMesh m = mesh_grid(v, o);
      ASSERT_EQ(count_degenerate(m), 0u);
      const Shape sh = shape(m);
      tris += m.triangles.size();
      worst.min_angle = std::min(worst.min_angle, sh.min_angle);
      worst.max_angle = std::max(worst.max_angle, sh.max_angle);
      worst.min_edge = std::min(worst.min_edge, sh.min_edge);
    }
  }
  EXPECT_GT(tris, 1000u);
  // Table 1 values are rounded to 0.1 degree / 0.01: allow that rounding
  EXPECT_GE(worst.min_angle, min_angle - 0.05) << "gamma " << gamma;
  EXPECT_LE(worst.max_angle, max_angle + 0.05) << "gamma " << gamma;
  // Table 1's min length is gamma*sqrt(2) rounded (extremal configuration a): three crossings at
  // distance gamma from one grid vertex); for 0.4 it prints 0.6 where gamma*sqrt(2) = 0.566 (the
  // paper's own lobster run, Table 3, measures 0.58). Check the exact bound and the rounded value.
  EXPECT_GE(worst.min_edge, std::min(min_edge - 0.005, gamma * std::sqrt(2.0) - 1e-9)) << "gamma " << gamma;
  std::printf("gamma %.1f: min angle %.3f max angle %.3f min edge %.4f over %zu triangles\n", gamma, worst.min_angle,
              worst.max_angle, worst.min_edge, tris);
}

}  // namespace

TEST(GridMesher, SnapQualityGamma01) { check_snap_bounds(0.1, 4.7, 164.1, 0.14); }
TEST(GridMesher, SnapQualityGamma02) { check_snap_bounds(0.2, 8.9, 149.6, 0.28); }
TEST(GridMesher, SnapQualityGamma03) { check_snap_bounds(0.3, 12.7, 144.2, 0.42); }
TEST(GridMesher, SnapQualityGamma04) { check_snap_bounds(0.4, 6.4, 162.4, 0.6); }

namespace {

// Independent recount of the snapped vertices and check of every snapped vertex position, with
// the one crossing formula and no shortcut (the mesher decides clear cases without a division).
void check_snap_back(const Volume& v, double iso, double gamma) {
  {
    std::vector<std::uint64_t> keys;
    auto o = opts(iso);
    o.snap = gamma;
    o.vertex_keys = &keys;
    GridMeshStats st;
    const SurfaceMesh m = mesh_grid(v, o, &st);
    // independent recount of snapped vertices and check of every snapped vertex position
    const std::array<std::int64_t, 3> stride{1, v.dims[0], v.dims[0] * v.dims[1]};
    std::uint64_t expect_snapped = 0;
    std::unordered_map<std::int64_t, Point3> expected_pos;
    for (std::int64_t k = 0; k < v.dims[2]; ++k)
      for (std::int64_t j = 0; j < v.dims[1]; ++j)
        for (std::int64_t i = 0; i < v.dims[0]; ++i) {
          const std::int64_t g = lin(v, i, j, k);
          const double fu = value_at(v, g);
          const int lu = label_of(fu, iso);
          const std::array<std::int64_t, 3> c{i, j, k};
          if (lu == 1) {  // a tie stays on its grid vertex
            Point3 gp{};
            for (int q = 0; q < 3; ++q)
              gp[static_cast<std::size_t>(q)] = v.origin[static_cast<std::size_t>(q)] +
                                               static_cast<double>(c[static_cast<std::size_t>(q)]) * v.spacing[static_cast<std::size_t>(q)];
            expected_pos[g] = gp;
            continue;
          }
          double best = 1e300;
          std::int64_t best_other = -1;
          Point3 bp{};
          for (int a = 0; a < 3; ++a)
            for (int up = 0; up < 2; ++up) {
              const std::int64_t ca = c[static_cast<std::size_t>(a)] + (up ? 1 : -1);
              if (ca < 0 || ca >= v.dims[static_cast<std::size_t>(a)]) continue;
              const std::int64_t gn = g + (up ? 1 : -1) * stride[static_cast<std::size_t>(a)];
              const double fn = value_at(v, gn);
              if (label_of(fn, iso) != 2 - lu) continue;
              const std::int64_t glo = up ? g : gn;
              const double flo = up ? fu : fn, fhi = up ? fn : fu;
              const double t = (iso - flo) / (fhi - flo);
              const double L = v.spacing[static_cast<std::size_t>(a)];
              const double d = (up ? t : 1 - t) * L;
              if (!(d < gamma * L)) continue;
              if (d < best || (d == best && gn < best_other)) {
                best = d;
                best_other = gn;
                std::array<std::int64_t, 3> lc{glo % v.dims[0], (glo / v.dims[0]) % v.dims[1], glo / (v.dims[0] * v.dims[1])};
                for (int q = 0; q < 3; ++q)
                  bp[static_cast<std::size_t>(q)] = v.origin[static_cast<std::size_t>(q)] +
                                                   static_cast<double>(lc[static_cast<std::size_t>(q)]) * v.spacing[static_cast<std::size_t>(q)];
                bp[static_cast<std::size_t>(a)] = v.origin[static_cast<std::size_t>(a)] +
                                                  (static_cast<double>(lc[static_cast<std::size_t>(a)]) + t) * L;
              }
            }
          if (best_other >= 0) {
            ++expect_snapped;
            expected_pos[g] = bp;
          }
        }
    EXPECT_EQ(st.snapped_vertices, expect_snapped);
    std::size_t checked = 0;
    for (std::size_t i = 0; i < keys.size(); ++i) {
      if (mesher::key_kind(keys[i]) != 0) continue;
      const auto g = static_cast<std::int64_t>(mesher::key_vertex(keys[i]));
      const auto it = expected_pos.find(g);
      ASSERT_NE(it, expected_pos.end()) << "a '=' vertex that neither ties nor snapped";
      EXPECT_EQ(m.points[i], it->second);
      ++checked;
    }
    EXPECT_GT(checked, 0u);
  }
}

}  // namespace

TEST(GridMesher, SnapBackOnOriginalCrossings) {
  for (std::uint32_t s = 0; s < 8; ++s) {
    std::mt19937 rng(31 + s);
    Volume v = smooth_volume(rng, random_dims(rng, 10, 16), 4);
    v.spacing = {0.5, 1.25, 2.0};
    v.origin = {-1.0, 3.0, 0.5};
    check_snap_back(v, 0.35, 0.3);
  }
}

// Integer values 0..10 at integer and half-integer isovalues: crossing fractions k/10, k/20 hit
// gamma exactly on many edges, where only the exact formula may decide.
TEST(GridMesher, SnapDecisionsAtExactThresholds) {
  for (std::uint32_t s = 0; s < 6; ++s) {
    std::mt19937 rng(500 + s);
    Volume v = random_level_volume<std::uint8_t>(rng, random_dims(rng, 8, 12), {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10});
    v.spacing = {1.0, 0.75, 1.5};
    for (double gamma : {0.1, 0.2, 0.25, 0.3, 0.4, 0.5})
      for (double iso : {3.0, 5.5}) check_snap_back(v, iso, gamma);
  }
}

TEST(GridMesher, DuplicatesInteriorFacet) {
  // '=' square in the plane z=2 surrounded by '-': both cells across it are flat (Fig. 5)
  Volume v;
  v.dims = {5, 5, 5};
  std::vector<std::uint8_t> vals(125, 0);
  for (int j = 1; j <= 2; ++j)
    for (int i = 1; i <= 2; ++i) vals[static_cast<std::size_t>(i + 5 * (j + 5 * 2))] = 7;
  v.values = vals;
  for (auto [dup, ntri] : {std::pair{GridMeshOptions::Duplicates::KeepBoth, 4u}, {GridMeshOptions::Duplicates::KeepOne, 2u},
                           {GridMeshOptions::Duplicates::DropBoth, 0u}}) {
    auto o = opts(7.0);
    o.duplicates = dup;
    GridMeshStats st;
    const SurfaceMesh m = mesh_grid(v, o, &st);
    EXPECT_EQ(m.triangles.size(), ntri);
    EXPECT_EQ(st.duplicate_pairs, 2u);
    EXPECT_EQ(m.points.size(), ntri ? 4u : 0u);
    EXPECT_EQ(count_degenerate(m), 0u);
    if (dup == GridMeshOptions::Duplicates::KeepOne) {
      // kept: the lower cell's (z in [1,2]) triangles, facing its '-' side, i.e. -z
      for (const auto& t : m.triangles) {
        const auto& a = m.points[t[0]];
        const auto& b = m.points[t[1]];
        const auto& c = m.points[t[2]];
        const double nz = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
        EXPECT_LT(nz, 0);
      }
    }
  }
  // three '=' corners: one triangle each side
  vals[static_cast<std::size_t>(2 + 5 * (2 + 5 * 2))] = 0;
  v.values = vals;
  GridMeshStats st;
  EXPECT_EQ(mesh_grid(v, opts(7.0), &st).triangles.size(), 2u);
  EXPECT_EQ(st.duplicate_pairs, 1u);
}

TEST(GridMesher, BoundarySquaresCloseTheSurface) {
  // every boundary vertex '=', interior '+': the surface is the box boundary, closed, outward
  for (auto dims : {std::array<std::int64_t, 3>{4, 5, 6}, {2, 2, 2}, {3, 2, 7}}) {
    Volume v;
    v.dims = dims;
    std::vector<std::int16_t> vals(static_cast<std::size_t>(dims[0] * dims[1] * dims[2]), 5);
    for (std::int64_t k = 0; k < dims[2]; ++k)
      for (std::int64_t j = 0; j < dims[1]; ++j)
        for (std::int64_t i = 0; i < dims[0]; ++i)
          if (i == 0 || j == 0 || k == 0 || i == dims[0] - 1 || j == dims[1] - 1 || k == dims[2] - 1)
            vals[static_cast<std::size_t>(i + dims[0] * (j + dims[1] * k))] = 1;
    v.values = vals;
    GridMeshStats st;
    const SurfaceMesh m = mesh_grid(v, opts(1.0), &st);
    const auto a = dims[0] - 1, b = dims[1] - 1, c = dims[2] - 1;
    EXPECT_EQ(m.triangles.size(), static_cast<std::size_t>(4 * (a * b + b * c + a * c)));
    EXPECT_EQ(st.boundary_triangles, m.triangles.size());
    std::string why;
    EXPECT_TRUE(is_closed_oriented_manifold_edges(m, &why)) << why;
    EXPECT_EQ(count_degenerate(m), 0u);
    // outward: signed volume positive
    double vol6 = 0;
    for (const auto& t : m.triangles) {
      const auto& p = m.points[t[0]];
      const auto& q = m.points[t[1]];
      const auto& r = m.points[t[2]];
      vol6 += p[0] * (q[1] * r[2] - q[2] * r[1]) - p[1] * (q[0] * r[2] - q[2] * r[0]) + p[2] * (q[0] * r[1] - q[1] * r[0]);
    }
    EXPECT_NEAR(vol6 / 6.0, static_cast<double>(a * b * c), 1e-9);
    auto o = opts(1.0);
    o.boundary_triangles = false;
    EXPECT_EQ(mesh_grid(v, o).triangles.size(), 0u);
  }
}

TEST(GridMesher, BoundaryThreeEqualOneMinus) {
  Volume v;
  v.dims = {2, 2, 2};
  // face z=0: corners 0,1,2 '=' and 3 '-'; z=1 all '-'
  v.values = std::vector<float>{1, 1, 1, 0, 0, 0, 0, 0};
  GridMeshStats st;
  for (auto [dup, n] : {std::pair{GridMeshOptions::Duplicates::KeepBoth, 2u}, {GridMeshOptions::Duplicates::KeepOne, 1u},
                        {GridMeshOptions::Duplicates::DropBoth, 0u}}) {
    auto o = opts(1.0);
    o.duplicates = dup;
    const SurfaceMesh m = mesh_grid(v, o, &st);
    EXPECT_EQ(m.triangles.size(), n);
    EXPECT_EQ(st.duplicate_pairs, 1u);
  }
  auto o = opts(1.0);
  o.duplicates = GridMeshOptions::Duplicates::KeepOne;
  const SurfaceMesh m = mesh_grid(v, o);
  ASSERT_EQ(m.triangles.size(), 1u);
  // the cell's own triangle faces its '-' side (+z)
  const auto& t = m.triangles[0];
  const auto& a = m.points[t[0]];
  const auto& b = m.points[t[1]];
  const auto& c = m.points[t[2]];
  EXPECT_GT((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]), 0);
}

namespace {

struct KeyMesh {
  std::map<std::uint64_t, Point3> pos;
  std::multiset<std::array<std::uint64_t, 3>> tris;  ///< rotated so the smallest key is first
};

void add_to(KeyMesh& km, const SurfaceMesh& m, const std::vector<std::uint64_t>& keys) {
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const auto [it, fresh] = km.pos.emplace(keys[i], m.points[i]);
    if (!fresh) {
      EXPECT_EQ(std::memcmp(it->second.data(), m.points[i].data(), sizeof(Point3)), 0) << "seam vertex differs";
    }
  }
  for (const auto& t : m.triangles) {
    std::array<std::uint64_t, 3> k{keys[t[0]], keys[t[1]], keys[t[2]]};
    while (k[0] > k[1] || k[0] > k[2]) k = {k[1], k[2], k[0]};
    km.tris.insert(k);
  }
}

template <class T>
Volume sub_volume(const Volume& v, std::array<std::int64_t, 3> o, std::array<std::int64_t, 3> d) {
  const auto& src = std::get<std::vector<T>>(v.values);
  Volume b;
  b.dims = d;
  b.spacing = v.spacing;
  b.origin = v.origin;  // the GLOBAL origin (see grid_mesher.hpp)
  std::vector<T> vals;
  for (std::int64_t k = 0; k < d[2]; ++k)
    for (std::int64_t j = 0; j < d[1]; ++j)
      for (std::int64_t i = 0; i < d[0]; ++i) vals.push_back(src[static_cast<std::size_t>(lin(v, o[0] + i, o[1] + j, o[2] + k))]);
  b.values = std::move(vals);
  return b;
}

template <class T>
void check_blocks(const Volume& v, GridMeshOptions o, int ghost) {
  std::vector<std::uint64_t> keys;
  o.vertex_keys = &keys;
  const SurfaceMesh whole = mesh_grid(v, o);
  KeyMesh ref;
  add_to(ref, whole, keys);
  KeyMesh st;
  std::array<std::int64_t, 3> split{};
  for (int a = 0; a < 3; ++a) split[static_cast<std::size_t>(a)] = v.dims[static_cast<std::size_t>(a)] / 2;
  for (int b = 0; b < 8; ++b) {
    std::array<std::int64_t, 3> off{}, dims{};
    for (int a = 0; a < 3; ++a) {
      const auto A = static_cast<std::size_t>(a);
      const std::int64_t p = split[A], n = v.dims[A];
      if ((b >> a) & 1) {  // upper block: core [p, n-1]
        off[A] = std::max<std::int64_t>(p - ghost, 0);
        dims[A] = n - off[A];
      } else {  // lower block: core [0, p]
        off[A] = 0;
        dims[A] = std::min<std::int64_t>(p + ghost, n - 1) + 1;
      }
    }
    GridMeshOptions ob = o;
    ob.block.offset = off;
    ob.block.global_dims = v.dims;
    ob.block.ghost = ghost;
    std::vector<std::uint64_t> bkeys;
    ob.vertex_keys = &bkeys;
    const SurfaceMesh bm = mesh_grid(sub_volume<T>(v, off, dims), ob);
    add_to(st, bm, bkeys);
  }
  if (st.tris != ref.tris) {
    std::vector<std::array<std::uint64_t, 3>> only_blocks, only_whole;
    std::set_difference(st.tris.begin(), st.tris.end(), ref.tris.begin(), ref.tris.end(), std::back_inserter(only_blocks));
    std::set_difference(ref.tris.begin(), ref.tris.end(), st.tris.begin(), st.tris.end(), std::back_inserter(only_whole));
    const auto show = [&](const std::array<std::uint64_t, 3>& t) {
      std::string s;
      for (auto k : t) {
        const auto g = static_cast<std::int64_t>(mesher::key_vertex(k));
        s += "(" + std::to_string(g % v.dims[0]) + "," + std::to_string(g / v.dims[0] % v.dims[1]) + "," +
             std::to_string(g / (v.dims[0] * v.dims[1])) + ":" + std::to_string(mesher::key_kind(k)) + ") ";
      }
      return s;
    };
    ADD_FAILURE() << "dims " << v.dims[0] << "x" << v.dims[1] << "x" << v.dims[2] << " ghost " << ghost << " snap " << o.snap
                  << " dup " << static_cast<int>(o.duplicates) << ": " << only_blocks.size() << " only in blocks, "
                  << only_whole.size() << " only in whole; e.g. "
                  << (only_blocks.empty() ? std::string("-") : show(only_blocks[0])) << " / "
                  << (only_whole.empty() ? std::string("-") : show(only_whole[0]));
    return;
  }
  ASSERT_EQ(st.pos.size(), ref.pos.size());
  for (const auto& [k, p] : ref.pos) {
    const auto it = st.pos.find(k);
    ASSERT_NE(it, st.pos.end());
    EXPECT_EQ(std::memcmp(it->second.data(), p.data(), sizeof(Point3)), 0);
  }
}

}  // namespace

TEST(GridMesher, BlocksStitchBitIdentically) {
  for (std::uint32_t s = 0; s < 10; ++s) {
    std::mt19937 rng(300 + s);
    Volume lv = random_level_volume<std::uint8_t>(rng, random_dims(rng, 6, 13), {0, 1, 2, 3});
    lv.spacing = {0.7, 1.1, 0.3};
    lv.origin = {0.1, -2.0, 5.0};
    auto o = opts(1.0);
    check_blocks<std::uint8_t>(lv, o, 1);
    o.isovalue = 1.5;
    check_blocks<std::uint8_t>(lv, o, 1);
    Volume sv = smooth_volume(rng, random_dims(rng, 8, 16), 5);
    sv.spacing = {1.0, 0.5, 2.0};
    auto os = opts(0.4);
    os.snap = 0.3;
    os.normals = true;
    check_blocks<double>(sv, os, 1);
    // duplicates policy with snapping across seams: ghost 2 (see grid_mesher.hpp)
    for (auto dup : {GridMeshOptions::Duplicates::KeepOne, GridMeshOptions::Duplicates::DropBoth}) {
      o.isovalue = 1.0;
      o.duplicates = dup;
      check_blocks<std::uint8_t>(lv, o, 1);
      os.duplicates = dup;
      check_blocks<double>(sv, os, 2);
      // dims >= 8 so that the ghost layers (2) of a split at n/2 never reach the global boundary
      Volume tv = random_level_volume<float>(rng, random_dims(rng, 8, 12), {0.0, 1.0, 2.0});
      auto ot = opts(1.0);
      ot.snap = 0.4;
      ot.duplicates = dup;
      check_blocks<float>(tv, ot, 2);
    }
  }
}

TEST(GridMesher, NonFiniteValuesAreSkipped) {
  for (std::uint32_t s = 0; s < 10; ++s) {
    std::mt19937 rng(70 + s);
    Volume v = random_level_volume<float>(rng, random_dims(rng), {0.0f, 1.0f, 2.0f});
    auto& vals = std::get<std::vector<float>>(v.values);
    std::uniform_int_distribution<std::size_t> d(0, vals.size() - 1);
    for (int i = 0; i < 6; ++i) {
      vals[d(rng)] = std::numeric_limits<float>::quiet_NaN();
      vals[d(rng)] = std::numeric_limits<float>::infinity();
      vals[d(rng)] = -std::numeric_limits<float>::infinity();
    }
    for (double gamma : {0.0, 0.4}) {
      auto o = opts(1.0);
      o.snap = gamma;
      o.normals = true;
      GridMeshStats st;
      const SurfaceMesh m = mesh_grid(v, o, &st);
      EXPECT_GT(st.skipped_nonfinite_cells, 0u);
      for (const auto& p : m.points)
        for (double c : p) ASSERT_TRUE(std::isfinite(c));
      for (const auto& n : m.normals)
        for (float c : n) ASSERT_TRUE(std::isfinite(c));
      EXPECT_EQ(count_degenerate(m), 0u);
    }
  }
}

TEST(GridMesher, ExactLabelsInt64) {
  // 2^60 ± 1 both round to 2^60 as doubles: an inexact comparison would call them '='
  Volume v;
  v.dims = {2, 2, 2};
  const std::int64_t p = std::int64_t{1} << 60;
  v.values = std::vector<std::int64_t>{p + 1, p - 1, p - 1, p - 1, p - 1, p - 1, p - 1, p - 1};
  const SurfaceMesh m = mesh_grid(v, opts(std::ldexp(1.0, 60)));
  EXPECT_EQ(m.points.size(), 3u);
  EXPECT_EQ(m.triangles.size(), 1u);
  // uint8 against a non-integer and an out-of-range isovalue
  Volume u;
  u.dims = {2, 2, 2};
  u.values = std::vector<std::uint8_t>{255, 0, 0, 0, 0, 0, 0, 0};
  EXPECT_EQ(mesh_grid(u, opts(254.5)).triangles.size(), 1u);
  EXPECT_EQ(mesh_grid(u, opts(255.0)).triangles.size(), 0u);  // a single '=' corner
  EXPECT_EQ(mesh_grid(u, opts(255.5)).triangles.size(), 0u);
  EXPECT_EQ(mesh_grid(u, opts(-3.0)).triangles.size(), 0u);
  EXPECT_EQ(mesh_grid(u, opts(255.0, binary_table())).triangles.size(), 1u);  // classic: '=' is '+'
}

// float volumes compare in float against thresholds equivalent to the double isovalue: a float
// next to an isovalue it cannot represent, and the float equal to one it can, are labelled exactly.
TEST(GridMesher, ExactLabelsFloatAgainstDoubleIsovalue) {
  const float f = 0.1f;  // 0.100000001490116..., above the double 0.1
  const auto corner = [](float a, float rest) {
    Volume v;
    v.dims = {2, 2, 2};
    v.values = std::vector<float>{a, rest, rest, rest, rest, rest, rest, rest};
    return v;
  };
  const double below = std::nextafter(static_cast<double>(f), 0.0);  // between the floats below f and f
  for (const double iso : {0.1, below, static_cast<double>(f)}) {
    const Volume v = corner(f, 0.0f);
    std::vector<std::uint64_t> keys;
    auto o = opts(iso);
    o.vertex_keys = &keys;
    const SurfaceMesh m = mesh_grid(v, o);
    if (iso == static_cast<double>(f)) {  // '=' at the corner: one vertex there, no triangle
      EXPECT_TRUE(m.triangles.empty());
    } else {  // '+': a corner triangle on the three edge crossings
      ASSERT_EQ(m.triangles.size(), 1u);
      for (auto k : keys) EXPECT_NE(mesher::key_kind(k), 0);
    }
    auto c = opts(iso, binary_table());  // classic: '+' iff value >= iso, exactly
    EXPECT_EQ(mesh_grid(v, c).triangles.size(), f >= iso ? 1u : 0u);
  }
  // thresholds beyond float's range, and non-finite values
  EXPECT_EQ(mesh_grid(corner(f, 0.0f), opts(1e300)).triangles.size(), 0u);
  EXPECT_EQ(mesh_grid(corner(-3e38f, 3e38f), opts(-1e300)).triangles.size(), 0u);
  const float inf = std::numeric_limits<float>::infinity();
  GridMeshStats st;
  EXPECT_EQ(mesh_grid(corner(inf, 0.0f), opts(0.5), &st).triangles.size(), 0u);
  EXPECT_EQ(st.skipped_nonfinite_cells, 1u);
  EXPECT_EQ(mesh_grid(corner(std::nanf(""), 0.0f), opts(-0.5), &st).triangles.size(), 0u);
  EXPECT_EQ(st.skipped_nonfinite_cells, 1u);
}

TEST(GridMesher, NormalsPointToNegativeSide) {
  Volume v;
  v.dims = {16, 17, 18};
  std::vector<float> vals;
  for (int k = 0; k < 18; ++k)
    for (int j = 0; j < 17; ++j)
      for (int i = 0; i < 16; ++i)
        vals.push_back(static_cast<float>(std::sqrt((i - 7.3) * (i - 7.3) + (j - 8.1) * (j - 8.1) + (k - 8.6) * (k - 8.6))));
  v.values = vals;
  for (double gamma : {0.0, 0.3}) {
    auto o = opts(5.3);
    o.normals = true;
    o.snap = gamma;
    const SurfaceMesh m = mesh_grid(v, o);
    ASSERT_EQ(m.normals.size(), m.points.size());
    std::size_t agree = 0;
    for (std::size_t i = 0; i < m.points.size(); ++i) {
      const auto& p = m.points[i];
      const auto& n = m.normals[i];
      const double d = n[0] * (p[0] - 7.3) + n[1] * (p[1] - 8.1) + n[2] * (p[2] - 8.6);
      EXPECT_LT(d, 0);  // '-' is inside the sphere
    }
    for (const auto& t : m.triangles) {
      const auto& a = m.points[t[0]];
      const auto& b = m.points[t[1]];
      const auto& c = m.points[t[2]];
      const std::array<double, 3> e1{b[0] - a[0], b[1] - a[1], b[2] - a[2]}, e2{c[0] - a[0], c[1] - a[1], c[2] - a[2]};
      const std::array<double, 3> fn{e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
      const auto& n = m.normals[t[0]];
      agree += fn[0] * n[0] + fn[1] * n[1] + fn[2] * n[2] > 0;
    }
    EXPECT_EQ(agree, m.triangles.size());
  }
}

TEST(GridMesher, OptionErrorsAndEmpty) {
  Volume v;
  v.dims = {3, 3, 3};
  v.values = std::vector<float>(27, 0.f);
  auto o = opts(0.5);
  o.snap = 0.6;
  EXPECT_THROW((void)mesh_grid(v, o), std::invalid_argument);
  o.snap = -0.1;
  EXPECT_THROW((void)mesh_grid(v, o), std::invalid_argument);
  o.snap = 0.2;
  o.table = &binary_table();
  EXPECT_THROW((void)mesh_grid(v, o), std::invalid_argument);
  o = opts(std::numeric_limits<double>::quiet_NaN());
  EXPECT_THROW((void)mesh_grid(v, o), std::invalid_argument);
  o = opts(0.5);
  o.table = nullptr;
  EXPECT_THROW((void)mesh_grid(v, o), std::invalid_argument);
  o = opts(0.5);
  o.block.offset = {1, 0, 0};
  EXPECT_THROW((void)mesh_grid(v, o), std::invalid_argument);
  o.block.global_dims = {3, 3, 3};
  EXPECT_THROW((void)mesh_grid(v, o), std::invalid_argument);
  tablegen::IsoTable tet = tablegen::generate_table(cells::reference_cell(cells::CellKind::Tetrahedron), {});
  o = opts(0.5, tet);
  EXPECT_THROW((void)mesh_grid(v, o), std::invalid_argument);
  // isovalue outside the data range: empty
  EXPECT_EQ(mesh_grid(v, opts(5.0)).triangles.size(), 0u);
  Volume flat;
  flat.dims = {1, 4, 4};
  flat.values = std::vector<float>(16, 0.f);
  EXPECT_EQ(mesh_grid(flat, opts(0.0)).triangles.size(), 0u);
  // progress is reported, ending at 1
  std::vector<double> seen;
  o = opts(0.5);
  o.progress = [&](double f) { seen.push_back(f); };
  (void)mesh_grid(v, o);
  ASSERT_FALSE(seen.empty());
  EXPECT_DOUBLE_EQ(seen.back(), 1.0);
  EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));
}
