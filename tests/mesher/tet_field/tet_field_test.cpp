// unstructured_iso_field (iso_field.hpp, mesher/src/improve/tet_field.cpp) against oracles written
// the simple way: brute force over all tets, barycentric coordinates from volume ratios.
#include <gtest/gtest.h>

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <set>

#include <snapmc/mesher/iso_field.hpp>

#include "sliver_meshes.hpp"

using namespace snapmc;
using test_meshes::Domain;
using test_meshes::SliverOptions;

namespace {

std::array<Point3, 4> corners(const UnstructuredGrid& g, std::size_t c) {
  std::array<Point3, 4> q;
  for (int k = 0; k < 4; ++k) q[k] = g.points[static_cast<std::size_t>(g.connectivity[g.offsets[c] + k])];
  return q;
}

double dist(const Point3& a, const Point3& b) { return std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]); }

double mean_edge(const std::array<Point3, 4>& q) {
  double L = 0;
  for (int a = 0; a < 4; ++a)
    for (int b = a + 1; b < 4; ++b) L += dist(q[a], q[b]) / 6;
  return L;
}

/// min over faces of the signed distance of p to the face (positive inside), by volume ratios.
double oracle_depth(const std::array<Point3, 4>& q, const Point3& p) {
  const double v = test_meshes::detail::vol6(q[0], q[1], q[2], q[3]);
  double depth = 1e300;
  for (int k = 0; k < 4; ++k) {
    auto r = q;
    r[k] = p;
    const auto& a = q[(k + 1) % 4];
    const auto& b = q[(k + 2) % 4];
    const auto& c = q[(k + 3) % 4];
    const Point3 u{b[0] - a[0], b[1] - a[1], b[2] - a[2]}, w{c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const double area2 = std::hypot(u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]);
    depth = std::min(depth, test_meshes::detail::vol6(r[0], r[1], r[2], r[3]) / area2 * (v > 0 ? 1 : -1));
  }
  return depth;
}

enum class Side { In, Out, Unsure };

Side oracle_side(const UnstructuredGrid& g, std::size_t c, const Point3& p) {
  const auto q = corners(g, c);
  const double d = oracle_depth(q, p), band = 1e-7 * mean_edge(q);
  return d > band ? Side::In : d < -band ? Side::Out : Side::Unsure;
}

Point3 random_in_tet(const std::array<Point3, 4>& q, std::mt19937_64& rng) {
  std::exponential_distribution<double> e(1.0);
  std::array<double, 4> w{};
  double s = 0;
  for (auto& x : w) s += (x = e(rng));
  Point3 p{};
  for (int k = 0; k < 4; ++k)
    for (int d = 0; d < 3; ++d) p[d] += w[k] / s * q[k][d];
  return p;
}

std::vector<SliverOptions> mesh_family() {
  std::vector<SliverOptions> v;
  unsigned seed = 11;
  for (auto dom : {Domain::Box, Domain::LShape, Domain::Hollow})
    for (double keep : {3e-2, 1e-3}) {
      SliverOptions o;
      o.n = 6;
      o.domain = dom;
      o.min_keep = keep / 10;
      o.max_keep = keep;
      o.seed = seed++;
      if (dom == Domain::Hollow) o.origin = {1e4, -2e4, 3e3};  // far from 0: tolerance must scale
      v.push_back(o);
    }
  return v;
}

TEST(TetField, LinearFieldsAreReproducedExactly) {
  std::mt19937_64 rng(5);
  for (const auto& o : mesh_family()) {
    UnstructuredGrid g = test_meshes::sliver_mesh(o);
    const Point3 a{0.3, -1.7, 2.25};
    const double b = -4.5;
    PointField f{"lin", 1, {}};
    for (const auto& p : g.points) f.values.push_back(a[0] * p[0] + a[1] * p[1] + a[2] * p[2] + b);
    g.point_fields.push_back(f);
    const auto F = mesher::unstructured_iso_field(g, "lin", 0.25);
    EXPECT_EQ(F->isovalue(), 0.25);
    double worst_v = 0, worst_g = 0;
    for (std::size_t c = 0; c < g.num_cells(); ++c) {
      const auto q = corners(g, c);
      // The gradient inherits the rounding of the corner values (ε·|f|) over the smallest height
      // (≥ 6V / L_max²): the bound it must meet, as a multiple.
      double fmax = 0, lmax = 0;
      for (int k = 0; k < 4; ++k) {
        fmax = std::max(fmax, std::abs(f.values[static_cast<std::size_t>(g.connectivity[g.offsets[c] + k])]));
        for (int j = 0; j < k; ++j) lmax = std::max(lmax, dist(q[j], q[k]));
      }
      const double gbound = 1e-16 * fmax * lmax * lmax / test_meshes::detail::vol6(q[0], q[1], q[2], q[3]);
      for (int r = 0; r < 4; ++r) {  // inside, and anywhere nearby (the polynomial as it is)
        Point3 p = random_in_tet(q, rng);
        if (r >= 2)
          for (auto& x : p) x += (std::uniform_real_distribution<double>(-2, 2)(rng)) * o.h;
        double v = 0;
        Point3 grad{};
        F->evaluate(static_cast<std::int64_t>(c), p, v, grad);
        const double want = a[0] * p[0] + a[1] * p[1] + a[2] * p[2] + b;
        worst_v = std::max(worst_v, std::abs(v - want) / (1 + std::abs(want)));
        worst_g = std::max(worst_g, dist(grad, a) / gbound);
      }
    }
    EXPECT_LT(worst_v, 1e-9) << "seed " << o.seed;
    EXPECT_LT(worst_g, 100) << "seed " << o.seed;  // in units of the rounding bound
    std::printf("  seed %u: value error %.1e (relative), gradient error %.1f x the rounding bound\n", o.seed, worst_v,
                worst_g);
  }
}

TEST(TetField, ContainsAndLocateAgreeWithBruteForce) {
  std::mt19937_64 rng(7);
  for (const auto& o : mesh_family()) {
    const UnstructuredGrid g = test_meshes::sliver_mesh(o);
    const auto F = mesher::unstructured_iso_field(g, "radius", 2.0);
    const auto C = static_cast<std::int64_t>(g.num_cells());
    std::uniform_int_distribution<std::int64_t> any_cell(0, C - 1);
    std::uniform_real_distribution<double> u(-0.1 * o.n * o.h, 1.1 * o.n * o.h);
    int inside = 0, outside = 0, disagreements = 0;
    for (int it = 0; it < 3000; ++it) {
      Point3 p{};
      for (int d = 0; d < 3; ++d) p[d] = o.origin[d] + u(rng);
      std::vector<std::int64_t> in;
      bool unsure = false;
      for (std::int64_t c = 0; c < C; ++c) {
        const Side s = oracle_side(g, static_cast<std::size_t>(c), p);
        if (s == Side::Unsure) {
          unsure = true;
          continue;
        }
        if ((s == Side::In) != F->contains(c, p)) ++disagreements;
        if (s == Side::In) in.push_back(c);
      }
      if (unsure) continue;
      for (std::int64_t hint : {std::int64_t{-1}, any_cell(rng), std::int64_t{0}, C - 1}) {
        const std::int64_t l = F->locate(p, hint);
        if (in.empty()) {
          EXPECT_EQ(l, -1) << "hint " << hint;
        } else {
          EXPECT_TRUE(std::find(in.begin(), in.end(), l) != in.end()) << "hint " << hint << " got " << l;
        }
      }
      (in.empty() ? outside : inside) += 1;
    }
    EXPECT_EQ(disagreements, 0);
    EXPECT_GT(inside, 300);
    EXPECT_GT(outside, 100);
  }
}

TEST(TetField, LocateFromBadHintsAndNonCells) {
  SliverOptions o;
  o.domain = Domain::LShape;  // the walk must cross the notch: fails, the buckets answer
  UnstructuredGrid g = test_meshes::sliver_mesh(o);
  const auto ntets = static_cast<std::int64_t>(g.num_cells());
  // A triangle and a hexahedron: not cells of the field.
  g.cell_types.push_back(cells::kVtkTriangle);
  g.connectivity.insert(g.connectivity.end(), {0, 1, 2});
  g.offsets.push_back(static_cast<std::int64_t>(g.connectivity.size()));
  g.cell_types.push_back(cells::kVtkHexahedron);
  for (std::int64_t i = 0; i < 8; ++i) g.connectivity.push_back(g.connectivity[static_cast<std::size_t>(i)]);
  g.offsets.push_back(static_cast<std::int64_t>(g.connectivity.size()));
  const auto F = mesher::unstructured_iso_field(g, "", 1.0);  // first scalar field
  std::mt19937_64 rng(3);
  for (int it = 0; it < 500; ++it) {
    const auto c = static_cast<std::size_t>(std::uniform_int_distribution<std::int64_t>(0, ntets - 1)(rng));
    const Point3 p = random_in_tet(corners(g, c), rng);
    for (std::int64_t hint : {std::int64_t{-1}, std::int64_t{0}, ntets - 1, ntets, ntets + 1, std::int64_t{1} << 40,
                              std::int64_t{-7}}) {
      const auto l = F->locate(p, hint);
      ASSERT_GE(l, 0);
      ASSERT_LT(l, ntets);
      EXPECT_TRUE(F->contains(l, p));
    }
  }
  const Point3 mid{0.5, 0.5, 0.5};  // inside the hexahedron (and the tets around it)
  EXPECT_FALSE(F->contains(ntets, mid));
  EXPECT_FALSE(F->contains(ntets + 1, mid));
  EXPECT_FALSE(F->contains(-1, mid));
  double v = 0;
  Point3 gr{1, 1, 1};
  F->evaluate(ntets + 1, mid, v, gr);
  EXPECT_TRUE(std::isnan(v));
  std::vector<std::int64_t> nb{42};
  F->neighbours(ntets, nb);
  EXPECT_TRUE(nb.empty());
  EXPECT_EQ(F->cell_size(ntets + 1), 0.0);
}

TEST(TetField, OutsidePointsAreMinusOne) {
  for (auto dom : {Domain::Box, Domain::LShape, Domain::Hollow}) {
    SliverOptions o;
    o.domain = dom;
    const UnstructuredGrid g = test_meshes::sliver_mesh(o);
    const auto F = mesher::unstructured_iso_field(g, "gyroid", 0.0);
    const double N = o.n * o.h;
    std::vector<Point3> out = {{-0.5, 1, 1}, {N + 1e-3, 1, 1}, {1, 1, -1e-6}, {1e9, 0, 0},
                               {std::numeric_limits<double>::quiet_NaN(), 1, 1}};
    if (dom == Domain::LShape) out.push_back({0.75 * N, 0.75 * N, 0.5 * N});  // the notch
    if (dom == Domain::Hollow) out.push_back({0.5 * N, 0.5 * N, 0.5 * N});    // the cavity
    for (const auto& p : out)
      for (std::int64_t hint : {std::int64_t{-1}, std::int64_t{0}, static_cast<std::int64_t>(g.num_cells() / 2)})
        EXPECT_EQ(F->locate(p, hint), -1) << p[0] << " " << p[1] << " " << p[2];
  }
}

TEST(TetField, PointsOnSharedFacesEdgesAndCornersBelongToEveryTetAround) {
  std::mt19937_64 rng(9);
  for (const auto& o : mesh_family()) {
    const UnstructuredGrid g = test_meshes::sliver_mesh(o);
    const auto F = mesher::unstructured_iso_field(g, "radius", 1.0);
    std::map<std::array<std::int64_t, 3>, std::vector<std::int64_t>> faces;
    for (std::size_t c = 0; c < g.num_cells(); ++c)
      for (int k = 0; k < 4; ++k) {
        std::array<std::int64_t, 3> f{};
        for (int j = 0, n = 0; j < 4; ++j)
          if (j != k) f[n++] = g.connectivity[g.offsets[c] + j];
        std::sort(f.begin(), f.end());
        faces[f].push_back(static_cast<std::int64_t>(c));
      }
    std::size_t shared = 0;
    for (const auto& [f, ts] : faces) {
      ASSERT_LE(ts.size(), 2u);
      if (ts.size() < 2) continue;
      ++shared;
      for (int r = 0; r < 3; ++r) {  // a point inside the face, on one of its edges, at a corner
        std::array<double, 3> w{};
        std::exponential_distribution<double> e(1.0);
        for (auto& x : w) x = e(rng);
        if (r >= 1) w[2] = 0;
        if (r >= 2) w[1] = 0;
        const double s = w[0] + w[1] + w[2];
        Point3 p{};
        for (int k = 0; k < 3; ++k)
          for (int d = 0; d < 3; ++d) p[d] += w[k] / s * g.points[static_cast<std::size_t>(f[k])][d];
        for (auto t : ts) EXPECT_TRUE(F->contains(t, p)) << "tet " << t << " case " << r;
        const auto l = F->locate(p, ts[0]);
        EXPECT_TRUE(F->contains(l, p));
      }
    }
    EXPECT_GT(shared, g.num_cells());
  }
}

TEST(TetField, NeighboursAndCellSize) {
  SliverOptions o;
  o.n = 5;
  o.domain = Domain::Hollow;
  const UnstructuredGrid g = test_meshes::sliver_mesh(o);
  const auto F = mesher::unstructured_iso_field(g, "radius", 1.0);
  std::vector<std::int64_t> got;
  for (std::size_t c = 0; c < g.num_cells(); ++c) {
    std::set<std::int64_t> want;
    const auto* a = &g.connectivity[g.offsets[c]];
    for (std::size_t d = 0; d < g.num_cells(); ++d) {
      if (d == c) continue;
      const auto* b = &g.connectivity[g.offsets[d]];
      bool touch = false;
      for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) touch = touch || a[i] == b[j];
      if (touch) want.insert(static_cast<std::int64_t>(d));
    }
    F->neighbours(static_cast<std::int64_t>(c), got);
    EXPECT_EQ(std::vector<std::int64_t>(want.begin(), want.end()), got) << "cell " << c;
    EXPECT_NEAR(F->cell_size(static_cast<std::int64_t>(c)), mean_edge(corners(g, c)), 1e-12);
  }
}

TEST(TetField, LocalSizeIsThePointsMeanEdgeInterpolated) {
  // local_size(c, p): per mesh point the mean length of the tet edges at it (an edge once per
  // tet holding it), interpolated linearly in the tet; the same from every tet holding p.
  SliverOptions o;
  o.n = 5;
  o.domain = Domain::LShape;
  const UnstructuredGrid g = test_meshes::sliver_mesh(o);
  const auto F = mesher::unstructured_iso_field(g, "radius", 1.0);
  std::vector<double> sum(g.num_points(), 0.0), count(g.num_points(), 0.0);
  for (std::size_t c = 0; c < g.num_cells(); ++c) {
    const auto* a = &g.connectivity[g.offsets[c]];
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) {
        if (i == j) continue;
        const auto &p = g.points[a[i]], &q = g.points[a[j]];
        sum[a[i]] += std::sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2]));
        count[a[i]] += 1;
      }
  }
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  for (std::size_t c = 0; c < g.num_cells(); ++c) {
    const auto* a = &g.connectivity[g.offsets[c]];
    std::array<double, 4> w{};
    double total = 0;
    for (auto& x : w) total += x = u(rng);
    if (c % 7 == 0) w[c % 4] = 0, total = w[0] + w[1] + w[2] + w[3];  // on a face: shared with the tet across
    Point3 p{0, 0, 0};
    double want = 0;
    for (int k = 0; k < 4; ++k) {
      for (int d = 0; d < 3; ++d) p[d] += w[k] / total * g.points[a[k]][d];
      want += w[k] / total * sum[a[k]] / count[a[k]];
    }
    EXPECT_NEAR(F->local_size(static_cast<std::int64_t>(c), p), want, 1e-9 * want) << "cell " << c;
    const auto other = F->locate(p, -1);
    ASSERT_GE(other, 0);
    EXPECT_NEAR(F->local_size(other, p), want, 1e-9 * want) << "cell " << c << " from cell " << other;
  }
}

TEST(TetField, FlatTetsAndNonFiniteValuesAreNotCells) {
  UnstructuredGrid g;
  g.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 0}, {-1, -1, -1}};
  g.offsets = {0};
  for (const std::array<std::int64_t, 4>& t : {std::array<std::int64_t, 4>{0, 1, 2, 3}, {0, 1, 2, 4}, {0, 1, 2, 5}}) {
    g.cell_types.push_back(cells::kVtkTetra);
    g.connectivity.insert(g.connectivity.end(), t.begin(), t.end());
    g.offsets.push_back(static_cast<std::int64_t>(g.connectivity.size()));
  }
  g.point_fields.push_back({"f", 1, {0, 1, 2, 3, 4, std::numeric_limits<double>::infinity()}});
  const auto F = mesher::unstructured_iso_field(g, "f", 0.5);
  const Point3 p{0.1, 0.1, 0.0};  // on the face all three share
  EXPECT_TRUE(F->contains(0, p));
  EXPECT_FALSE(F->contains(1, p));  // flat
  EXPECT_FALSE(F->contains(2, p));  // a corner value is Inf
  EXPECT_EQ(F->locate(p, 1), 0);
  EXPECT_EQ(F->locate(p, 2), 0);
  EXPECT_EQ(F->locate({0.1, 0.1, -0.01}, -1), -1);
  std::vector<std::int64_t> nb;
  F->neighbours(0, nb);
  EXPECT_TRUE(nb.empty());
}

TEST(TetField, QueriesFromManyThreadsAgreeWithSerial) {
  SliverOptions o;
  o.n = 10;
  o.domain = Domain::LShape;
  const UnstructuredGrid g = test_meshes::sliver_mesh(o);
  const auto F = mesher::unstructured_iso_field(g, "radius", 3.0);
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(0, o.n * o.h);
  std::vector<Point3> pts(20000);
  for (auto& p : pts) p = {u(rng), u(rng), u(rng)};
  std::vector<std::int64_t> serial(pts.size()), par(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) serial[i] = F->locate(pts[i], static_cast<std::int64_t>(i % g.num_cells()));
  tbb::parallel_for(std::size_t{0}, pts.size(),
                    [&](std::size_t i) { par[i] = F->locate(pts[i], static_cast<std::int64_t>(i % g.num_cells())); });
  EXPECT_EQ(serial, par);
}

TEST(TetField, BadFieldsAndCellsThrowNamingTheField) {
  SliverOptions o;
  o.n = 4;
  UnstructuredGrid g = test_meshes::sliver_mesh(o);
  g.point_fields.push_back({"velocity", 3, std::vector<double>(3 * g.num_points(), 0.0)});
  g.point_fields.push_back({"short", 1, std::vector<double>(g.num_points() - 1, 0.0)});
  const auto message = [&](const UnstructuredGrid& grid, const std::string& name, double iso = 0.0) {
    try {
      (void)mesher::unstructured_iso_field(grid, name, iso);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  const std::string missing = message(g, "pressure");
  EXPECT_NE(missing.find("'pressure'"), std::string::npos) << missing;
  EXPECT_NE(missing.find("radius, gyroid, linear, velocity (3 components), short"), std::string::npos) << missing;
  const std::string vec = message(g, "velocity");
  EXPECT_NE(vec.find("'velocity' has 3 components"), std::string::npos) << vec;
  const std::string shrt = message(g, "short");
  EXPECT_NE(shrt.find("'short' has " + std::to_string(g.num_points() - 1) + " values"), std::string::npos) << shrt;
  EXPECT_NE(message(g, "radius", std::numeric_limits<double>::quiet_NaN()).find("finite"), std::string::npos);
  UnstructuredGrid none = g;
  none.point_fields = {g.point_fields[3]};
  EXPECT_NE(message(none, "").find("no scalar point field (the grid has: velocity (3 components))"), std::string::npos)
      << message(none, "");
  UnstructuredGrid bad_id = g;
  bad_id.connectivity[5] = static_cast<std::int64_t>(g.num_points());
  EXPECT_NE(message(bad_id, "radius").find("out of range"), std::string::npos);
  UnstructuredGrid three = g;
  three.connectivity.resize(three.connectivity.size() - 1);
  three.offsets.back() -= 1;
  EXPECT_NE(message(three, "radius").find("expected 4"), std::string::npos) << message(three, "radius");
}

}  // namespace
