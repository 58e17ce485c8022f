// improve_mesh: every invariant of improve.hpp, checked on random tie-heavy SnapMC surfaces
// (after the manifold repair) and on smooth analytic fields.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <functional>
#include <algorithm>
#include <limits>
#include <random>
#include <string>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <snapmc/mesher/builtin_tables.hpp>
#include <snapmc/mesher/grid_mesher.hpp>
#include <snapmc/mesher/improve.hpp>
#include <snapmc/mesher/iso_field.hpp>
#include <snapmc/quality/analyze.hpp>
#include <snapmc/quality/distance.hpp>
#include <snapmc/mesher/unstructured_mesher.hpp>
#include <snapmc/repair/manifold.hpp>
#include <snapmc/repair/pillows.hpp>

#include "grid_test_util.hpp"
#include "sliver_meshes.hpp"

namespace {

using namespace snapmc;

SurfaceMesh snapmc_manifold(const Volume& v, double iso, double gamma) {
  mesher::GridMeshOptions o;
  o.isovalue = iso;
  o.snap = gamma;
  o.table = &mesher::cube_table(tablegen::Labels::Ternary);
  return repair::make_manifold(mesher::mesh_grid(v, o)).mesh;
}

std::size_t degenerate(const SurfaceMesh& m) {
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  std::size_t n = 0;
  for (const auto& t : m.triangles) {
    const auto p = [&](int k) { const auto& q = m.points[t[k]]; return K::Point_3(q[0], q[1], q[2]); };
    n += t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || CGAL::collinear(p(0), p(1), p(2));
  }
  return n;
}

Point3 unit_normal(const SurfaceMesh& m, const std::array<std::uint32_t, 3>& t) {
  const auto &a = m.points[t[0]], &b = m.points[t[1]], &c = m.points[t[2]];
  const Point3 u{b[0] - a[0], b[1] - a[1], b[2] - a[2]}, w{c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  Point3 n{u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
  const double l = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  for (auto& x : n) x /= l;
  return n;
}

struct Totals {
  std::uint64_t flips = 0, relocations = 0, collapses = 0, moved = 0, slid = 0, copies_moved = 0;
  double max_travel = 0;  ///< largest distance a vertex moved, in cell sizes
};

/// Runs the pass (1 and 2 threads) and checks every invariant of improve.hpp; returns its stats.
mesher::ImproveStats check_pass(const SurfaceMesh& in, const mesher::IsoField& field, mesher::ImproveOptions o,
                                const std::string& what, Totals* totals = nullptr) {
  std::vector<std::uint32_t> src_tri, src_pt, src_tri2, src_pt2;
  std::vector<Point3> ref;
  o.source_triangle = &src_tri, o.source_point = &src_pt, o.reference_normal = &ref, o.threads = 1;
  mesher::ImproveStats st;
  const SurfaceMesh out = mesher::improve_mesh(in, field, o, &st);
  o.source_triangle = &src_tri2, o.source_point = &src_pt2, o.reference_normal = nullptr, o.threads = 2;
  const SurfaceMesh out2 = mesher::improve_mesh(in, field, o);
  // deterministic: byte-identical whatever the thread count
  EXPECT_TRUE(out.points.size() == out2.points.size() &&
              std::memcmp(out.points.data(), out2.points.data(), out.points.size() * sizeof(Point3)) == 0) << what;
  EXPECT_EQ(out.triangles, out2.triangles) << what;
  EXPECT_EQ(src_tri, src_tri2) << what;
  // degenerate triangles, topology, orientation
  const std::size_t deg_in = degenerate(in);
  EXPECT_LE(degenerate(out), deg_in) << what;
  const auto qi = quality::analyze(in), qo = quality::analyze(out);
  // no new boundary: a boundary collapse only replaces two boundary edges in a face by one
  EXPECT_LE(qo.boundary_edges, qi.boundary_edges) << what;
  EXPECT_LE(qi.boundary_edges - qo.boundary_edges, st.collapses) << what;
  EXPECT_LE(qo.non_manifold_edges, qi.non_manifold_edges) << what;
  EXPECT_LE(qo.non_manifold_vertices, qi.non_manifold_vertices) << what;
  EXPECT_LE(qo.inconsistent_edges, qi.inconsistent_edges) << what;
  EXPECT_LE(qo.duplicate_triangles, qi.duplicate_triangles) << what;
  // the overall minimum angle never decreases (below the target); the figures agree with quality::analyze
  EXPECT_GE(qo.min_angle_deg, std::min(qi.min_angle_deg, o.target_angle_deg) - 1e-9) << what;  // (fidelity flips: min(target, ...))
  if (!in.triangles.empty()) {
    EXPECT_NEAR(st.min_angle_before_deg, qi.min_angle_deg, 1e-6) << what;
    EXPECT_NEAR(st.min_angle_after_deg, qo.min_angle_deg, 1e-6) << what;
  }
  // no fold-over: each triangle's normal within the bound of its reference normal, which is its
  // input slot's normal unless a collapse rewrote the triangle
  EXPECT_EQ(src_tri.size(), out.triangles.size());
  EXPECT_EQ(ref.size(), out.triangles.size());
  const double cos_bound = std::cos((o.max_normal_change_deg + 1e-6) * M_PI / 180);
  for (std::size_t t = 0; t < out.triangles.size() && t < ref.size(); ++t) {
    const Point3 a = unit_normal(out, out.triangles[t]), b = unit_normal(in, in.triangles[src_tri[t]]), r = ref[t];
    EXPECT_NEAR(r[0] * r[0] + r[1] * r[1] + r[2] * r[2], 1.0, 1e-9) << what;
    if (std::abs(r[0] - b[0]) + std::abs(r[1] - b[1]) + std::abs(r[2] - b[2]) > 1e-12) {
      EXPECT_GT(st.collapses + st.fidelity_flips, 0u)
          << what << " triangle " << t << ": a reference other than the input's without a collapse or fidelity flip";
    }
    if (out.triangles[t] == in.triangles[src_tri[t]] && a == b) continue;
    EXPECT_GE(a[0] * r[0] + a[1] * r[1] + a[2] * r[2], cos_bound) << what << " triangle " << t;
  }
  // a moved vertex of the input's boundary slides: it has two boundary edges and stays in their
  // plane (bit for bit in the coordinate the three points share, if they share one)
  {
    std::map<std::pair<std::uint32_t, std::uint32_t>, int> uses;
    for (const auto& t : in.triangles)
      for (int k = 0; k < 3; ++k) ++uses[std::minmax(t[k], t[(k + 1) % 3])];
    std::vector<std::vector<std::uint32_t>> ends(in.points.size());
    for (const auto& [e, n] : uses)
      if (n == 1) ends[e.first].push_back(e.second), ends[e.second].push_back(e.first);
    for (std::size_t v = 0; v < out.points.size(); ++v) {
      const std::uint32_t i = src_pt[v];
      const Point3 &p = out.points[v], &p0 = in.points[i];
      if (ends[i].empty() || p == p0) continue;
      if (totals) ++totals->slid;
      EXPECT_EQ(ends[i].size(), 2u) << what << " boundary vertex " << v << " with " << ends[i].size() << " boundary edges moved";
      if (ends[i].size() != 2) continue;
      const Point3 &a = in.points[ends[i][0]], &b = in.points[ends[i][1]];
      int shared = -1;
      for (int k = 0; k < 3 && shared < 0; ++k)
        if (p0[k] == a[k] && p0[k] == b[k]) shared = k;
      if (shared >= 0) {
        EXPECT_EQ(p[shared], p0[shared]) << what << " boundary vertex " << v << " left its face";
        continue;
      }
      const Point3 u{a[0] - p0[0], a[1] - p0[1], a[2] - p0[2]}, w{b[0] - p0[0], b[1] - p0[1], b[2] - p0[2]};
      const Point3 n{u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
      const double ln = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      const Point3 d{p[0] - p0[0], p[1] - p0[1], p[2] - p0[2]};
      EXPECT_LE(std::abs(d[0] * n[0] + d[1] * n[1] + d[2] * n[2]) / ln, 1e-8 * std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]))
          << what << " boundary vertex " << v << " left the plane of its boundary edges";
    }
  }
  // copies stay together: input points at one position are at one position after the pass
  {
    std::map<Point3, Point3> moved_to;
    for (std::size_t v = 0; v < out.points.size(); ++v) {
      const auto [it, fresh] = moved_to.emplace(in.points[src_pt[v]], out.points[v]);
      if (!fresh) {
        EXPECT_EQ(it->second, out.points[v]) << what << " copies of one point separated, vertex " << v;
      }
      if (!fresh && totals && out.points[v] != in.points[src_pt[v]]) ++totals->copies_moved;
    }
  }
  // moved vertices: on the isosurface of the cell they lie in, and not far from where they were:
  // each move stays in the cell it is made in or a neighbour; over all moves a vertex travels
  // along the surface by at most kTravel cell sizes (measured: see the README)
  constexpr double kTravel = 2.0;
  for (std::size_t v = 0; v < out.points.size(); ++v) {
    const Point3 &p = out.points[v], &p0 = in.points[src_pt[v]];
    if (p == p0) continue;
    if (totals) ++totals->moved;
    const auto c = field.locate(p, -1);
    EXPECT_GE(c, 0) << what;
    if (c < 0) continue;
    double f = 0;
    Point3 g{};
    field.evaluate(c, p, f, g);
    EXPECT_LE(std::abs(f - field.isovalue()), o.iso_tolerance * std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]) * field.cell_size(c))
        << what << " vertex " << v;
    const double d = std::sqrt((p[0] - p0[0]) * (p[0] - p0[0]) + (p[1] - p0[1]) * (p[1] - p0[1]) + (p[2] - p0[2]) * (p[2] - p0[2]));
    const double travel = d / field.cell_size(field.locate(p0, -1));
    if (totals) totals->max_travel = std::max(totals->max_travel, travel);
    EXPECT_LE(travel, kTravel) << what << " vertex " << v;
  }
  EXPECT_EQ(st.remaining_below_target, static_cast<std::uint64_t>(std::count_if(
                                           out.triangles.begin(), out.triangles.end(), [&](const auto& t) {
                                             const auto &a = out.points[t[0]], &b = out.points[t[1]], &c = out.points[t[2]];
                                             const auto ang = [](const Point3& x, const Point3& y, const Point3& z) {
                                               const Point3 u{y[0] - x[0], y[1] - x[1], y[2] - x[2]}, w{z[0] - x[0], z[1] - x[1], z[2] - x[2]};
                                               return std::acos((u[0] * w[0] + u[1] * w[1] + u[2] * w[2]) /
                                                                std::sqrt((u[0] * u[0] + u[1] * u[1] + u[2] * u[2]) * (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]))) * 180 / M_PI;
                                             };
                                             return std::min({ang(a, b, c), ang(b, c, a), ang(c, a, b)}) < o.target_angle_deg - 1e-9;
                                           })))
      << what;
  if (totals) totals->flips += st.flips, totals->relocations += st.relocations, totals->collapses += st.collapses;
  return st;
}

template <class T>
Volume level_volume(std::mt19937& rng, std::array<std::int64_t, 3> dims, const std::vector<double>& levels, double nan_rate) {
  Volume v;
  v.dims = dims;
  std::vector<T> a(static_cast<std::size_t>(dims[0] * dims[1] * dims[2]));
  std::uniform_int_distribution<std::size_t> pick(0, levels.size() - 1);
  std::uniform_real_distribution<double> u(0, 1);
  for (auto& x : a) {
    x = static_cast<T>(levels[pick(rng)]);
    if constexpr (std::is_floating_point_v<T>)
      if (u(rng) < nan_rate) x = std::numeric_limits<T>::quiet_NaN();
  }
  v.values = std::move(a);
  return v;
}

TEST(Improve, RandomTieHeavyVolumesKeepEveryInvariant) {
  std::mt19937 rng(20240611);
  std::uniform_int_distribution<std::int64_t> dim(3, 9);
  const double gammas[] = {0.1, 0.3, 0.5};
  Totals totals;
  int meshed = 0;
  for (int n = 0; n < 240; ++n) {
    const std::array<std::int64_t, 3> dims{dim(rng), dim(rng), dim(rng)};
    const bool floats = n % 3 == 2;
    Volume v = floats ? level_volume<float>(rng, dims, {-1, 0, 1, 2}, n % 6 == 5 ? 0.05 : 0.0)
                      : level_volume<std::uint8_t>(rng, dims, {0, 1, 2, 3}, 0);
    v.spacing = {1.0, n % 4 == 1 ? 0.7 : 1.0, n % 5 == 2 ? 1.6 : 1.0};
    v.origin = {n % 2 ? -2.5 : 0.0, 0.25, 0.0};
    const double iso = floats ? (n % 2 ? 0.0 : 0.5) : (n % 2 ? 1.0 : 1.5);
    const double gamma = gammas[n % 3];
    const SurfaceMesh in = snapmc_manifold(v, iso, gamma);
    if (in.triangles.empty()) continue;
    ++meshed;
    const auto field = mesher::grid_iso_field(v, iso);
    mesher::ImproveOptions o;
    o.target_angle_deg = n % 2 ? 30 : 20;  // 30: the pass works on far more triangles
    check_pass(in, *field, o, "volume " + std::to_string(n), &totals);
    if (HasFatalFailure() || HasFailure()) return;
  }
  EXPECT_GE(meshed, 200);
  // every operation was exercised
  EXPECT_GT(totals.flips, 0u);
  EXPECT_GT(totals.relocations, 0u);
  EXPECT_GT(totals.collapses, 0u);
  EXPECT_GT(totals.moved, 0u);
  EXPECT_GT(totals.slid, 0u);          // boundary vertices slid in their faces
  EXPECT_GT(totals.copies_moved, 0u);  // copies moved together
  std::printf("  largest travel of a vertex: %.3f cell sizes\n", totals.max_travel);
}

// The fidelity guard (ImproveOptions::reference): on SnapMC surfaces that keep thin pieces
// (keep_components) the pass keeps the unsnapped surface within one grid unit, which it does not
// without the guard (so the test can fail), and keeps every other invariant.
TEST(Improve, ReferenceGuardKeepsKeptThinPiecesWithinOneGridUnit) {
  std::mt19937 rng(20261218);
  std::uniform_int_distribution<std::int64_t> dim(6, 14);
  int cases = 0, unguarded_beyond = 0;
  std::uint64_t refusals = 0;
  for (int i = 0; i < 120; ++i) {
    const std::array<std::int64_t, 3> dims{dim(rng), dim(rng), dim(rng)};
    const bool gaps = i % 3 == 2;  // thin '-' gaps in a '+' background
    // thin pieces whose crossings lie just inside γ·L of them (the pass's collapses and moves
    // could take them away), or very close (tiny kept pieces)
    const double thin = i % 4 == 3 ? 0.02 : 0.4;
    Volume v = gaps ? gridtest::planted_volume(rng, dims, 1.0, -thin) : gridtest::planted_volume(rng, dims, -1.0, thin);
    if (i % 5 == 4) v.spacing = {1.0, 1.0, 0.5};
    if (i % 2 == 1) v.origin = {4.0e6, -3.0e5, 1.0e6};  // world coordinates far from 0 (UTM-like)
    const double unit = std::min({v.spacing[0], v.spacing[1], v.spacing[2]});
    mesher::GridMeshOptions o = gridtest::opts(0.0);
    o.snap = 0.3;
    o.keep_components = true;
    const SurfaceMesh in = repair::make_manifold(mesher::mesh_grid(v, o)).mesh;
    o.snap = 0;
    o.keep_components = false;
    const SurfaceMesh unsnapped = mesher::mesh_grid(v, o);
    if (in.triangles.empty() || unsnapped.triangles.empty()) continue;
    ++cases;
    const std::string what = "planted " + std::to_string(i);
    quality::DistanceOptions d;
    d.length_unit = unit;
    ASSERT_LE(quality::directed_distance(unsnapped, in, d).hausdorff, 1.0 + 1e-9) << what;
    const auto field = mesher::grid_iso_field(v, 0.0);
    mesher::ImproveOptions io;
    unguarded_beyond += quality::directed_distance(unsnapped, mesher::improve_mesh(in, *field, io), d).hausdorff > 1.0;
    io.reference = &unsnapped;
    io.reference_distance = unit;
    refusals += check_pass(in, *field, io, what).reference_refusals;
    const SurfaceMesh out = mesher::improve_mesh(in, *field, io);
    const auto dist = quality::directed_distance(unsnapped, out, d);
    EXPECT_LE(dist.hausdorff, 1.0 + 1e-9) << what << ": farthest unsnapped point (" << dist.farthest_point[0] << ", "
                                          << dist.farthest_point[1] << ", " << dist.farthest_point[2] << ")";
    if (HasFatalFailure()) return;
  }
  EXPECT_GE(cases, 100);
  EXPECT_GT(unguarded_beyond, 0) << "no case where the pass alone leaves the unsnapped surface beyond one unit";
  EXPECT_GT(refusals, 0u);
  std::printf("  %d cases; without the guard %d beyond one grid unit; %llu proposals refused\n", cases,
              unguarded_beyond, static_cast<unsigned long long>(refusals));
}

Volume analytic(std::int64_t n, const std::function<double(double, double, double)>& f) {
  Volume v;
  v.dims = {n, n, n};
  std::vector<double> a;
  for (std::int64_t k = 0; k < n; ++k)
    for (std::int64_t j = 0; j < n; ++j)
      for (std::int64_t i = 0; i < n; ++i) a.push_back(f(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k)));
  v.values = std::move(a);
  return v;
}

void smooth_case(const Volume& v, double iso, const std::string& what) {
  const auto field = mesher::grid_iso_field(v, iso);
  for (const double gamma : {0.1, 0.3, 0.5}) {
    const SurfaceMesh in = snapmc_manifold(v, iso, gamma);
    ASSERT_FALSE(in.triangles.empty());
    const auto st = check_pass(in, *field, {}, what + " gamma " + std::to_string(gamma));
    EXPECT_GE(st.min_angle_after_deg, 20.0) << what << " gamma " << gamma;
    EXPECT_EQ(st.remaining_below_target, 0u);
    if (st.min_angle_before_deg < 20) {
      EXPECT_GT(st.min_angle_after_deg, st.min_angle_before_deg);
    }
  }
}

TEST(Improve, SphereReachesTwentyDegrees) {
  smooth_case(analytic(28, [](double x, double y, double z) {
                return std::sqrt((x - 13.3) * (x - 13.3) + (y - 13.6) * (y - 13.6) + (z - 12.9) * (z - 12.9));
              }),
              10.7, "sphere");
}

TEST(Improve, TorusReachesTwentyDegrees) {
  smooth_case(analytic(32, [](double x, double y, double z) {
                const double a = std::sqrt((x - 15.5) * (x - 15.5) + (y - 15.2) * (y - 15.2)) - 9.0;
                return a * a + (z - 15.7) * (z - 15.7);
              }),
              12.0, "torus");
}

TEST(Improve, SurfaceLeavingTheBoxSlidesAlongItsFaces) {
  // A sphere cut by three faces of the grid: the surface has boundary curves on the faces, and
  // the triangles there reach the target only if their boundary vertices slide along them.
  Totals totals;
  for (const double gamma : {0.1, 0.3, 0.5}) {
    const Volume v = analytic(20, [](double x, double y, double z) {
      return std::sqrt((x - 2.3) * (x - 2.3) + (y - 1.7) * (y - 1.7) + (z - 3.1) * (z - 3.1));
    });
    const SurfaceMesh in = snapmc_manifold(v, 11.3, gamma);
    const auto field = mesher::grid_iso_field(v, 11.3);
    const auto st = check_pass(in, *field, {}, "cut sphere gamma " + std::to_string(gamma), &totals);
    EXPECT_GE(st.min_angle_after_deg, 20.0) << gamma;
  }
  EXPECT_GT(totals.slid, 0u);
}

TEST(Improve, SliverTetMeshesReachFifteenDegrees) {
  // Random sliver-rich tetrahedral meshes of a box, a non-convex L and a hollow box: SnapMC's
  // triangles cut out of slivers go down to ~1 deg; the pass, moving vertices on the linear
  // interpolant's isosurface, must reach 15 deg (the mark) with every invariant kept.
  using test_meshes::Domain;
  Totals totals;
  for (const auto dom : {Domain::Box, Domain::LShape, Domain::Hollow})
    for (const unsigned seed : {1u, 2u}) {
      test_meshes::SliverOptions so;
      so.domain = dom, so.n = 10, so.seed = seed;
      const UnstructuredGrid g = test_meshes::sliver_mesh(so);
      for (const char* field : {"radius", "gyroid"}) {
        mesher::UnstructuredMeshOptions mo;
        mo.field = field;
        mo.isovalue = std::string(field) == "radius" ? 0.37 * so.n * so.h : 0.2;
        mo.snap = 0.3;
        const SurfaceMesh in = repair::remove_pillows(repair::make_manifold(mesher::mesh_unstructured(g, mo)).mesh).mesh;
        ASSERT_GT(in.num_triangles(), 100u);
        const auto f = mesher::unstructured_iso_field(g, field, mo.isovalue);
        const std::string what = std::string(field) + " domain " + std::to_string(static_cast<int>(dom)) + " seed " +
                                 std::to_string(seed);
        const auto st = check_pass(in, *f, {}, what, &totals);
        if (std::getenv("DUMP") && st.min_angle_after_deg < 15) {
          const SurfaceMesh out = mesher::improve_mesh(in, *f, {});
          for (auto [m, name] : {std::pair{&in, "/tmp/sl_in.obj"}, std::pair{&out, "/tmp/sl_out.obj"}}) {
            FILE* fp = std::fopen(name, "w");
            for (auto& p : m->points) std::fprintf(fp, "v %.17g %.17g %.17g\n", p[0], p[1], p[2]);
            for (auto& t : m->triangles) std::fprintf(fp, "f %u %u %u\n", t[0] + 1, t[1] + 1, t[2] + 1);
            std::fclose(fp);
          }
        }
        EXPECT_LT(st.min_angle_before_deg, 10.0) << what << ": expected bad SnapMC triangles";
        EXPECT_GE(st.min_angle_after_deg, 15.0) << what;
      }
    }
  EXPECT_GT(totals.collapses + totals.flips, 0u);
  std::printf("  largest travel of a vertex: %.3f cell sizes\n", totals.max_travel);
}

TEST(Improve, SliverTetMeshesOfCurvedDomainsReachFifteenDegrees) {
  // The same on curved, faceted domains (a ball, an L with a curved outside, a ball with a ball
  // cavity: convex and concave boundaries where no two faces are coplanar, as in a tetgen mesh
  // of a curved part), with fields whose isosurfaces the boundary cuts: there the surface's
  // boundary curve bends at each boundary face it crosses, and flat ears (a boundary vertex
  // with one triangle) can only go. 54 cases; one is known to stay short, where SnapMC's
  // surface folds over itself inside slivers (L, seed 5, gyroid -0.45: 10.96 deg; the pass
  // keeps each triangle's normal near its input normal, so a fold stays), and it is reported
  // (check_pass: remaining_below_target counts it). Before ears could go, three were short.
  using test_meshes::Domain;
  Totals totals;
  std::vector<std::string> short_cases;
  for (const auto dom : {Domain::Box, Domain::LShape, Domain::Hollow})
    for (const unsigned seed : {1u, 2u, 3u, 4u, 5u, 6u}) {
      test_meshes::SliverOptions so;
      so.domain = dom, so.n = 10, so.seed = seed, so.curved = true;
      const UnstructuredGrid g = test_meshes::sliver_mesh(so);
      for (const auto& [field, iso] : {std::pair{"gyroid", 0.2}, std::pair{"gyroid", -0.45}, std::pair{"linear", 31.0}}) {
        mesher::UnstructuredMeshOptions mo;
        mo.field = field, mo.isovalue = iso, mo.snap = 0.3;
        const SurfaceMesh in = repair::remove_pillows(repair::make_manifold(mesher::mesh_unstructured(g, mo)).mesh).mesh;
        ASSERT_GT(in.num_triangles(), 50u);
        ASSERT_GT(quality::analyze(in).boundary_edges, 10u) << "expected a surface the domain boundary cuts";
        const auto f = mesher::unstructured_iso_field(g, field, mo.isovalue);
        const std::string what = std::string(field) + " " + std::to_string(iso) + " curved domain " +
                                 std::to_string(static_cast<int>(dom)) + " seed " + std::to_string(seed);
        const auto st = check_pass(in, *f, {}, what, &totals);
        EXPECT_LT(st.min_angle_before_deg, 5.0) << what << ": expected bad SnapMC triangles";
        if (st.min_angle_after_deg < 15.0) short_cases.push_back(what + ": " + std::to_string(st.min_angle_after_deg));
      }
    }
  for (const auto& s : short_cases) std::printf("  short of 15 deg: %s\n", s.c_str());
  EXPECT_LE(short_cases.size(), 1u);
  EXPECT_GT(totals.slid, 0u);
  EXPECT_GT(totals.collapses, 0u);
  std::printf("  largest travel of a vertex: %.3f cell sizes\n", totals.max_travel);
}

/// The largest distance from a sample of `m` (each triangle's centroid and edge middles) to the
/// surface `iso`, over the local size there (IsoField::local_size, tested in tet_field_test); samples outside the domain
/// are not counted (the pass cannot judge them either). Brute force over iso's triangles, with a
/// bounding-box cut.
double farthest_sample(const SurfaceMesh& m, const SurfaceMesh& iso, const mesher::IsoField& field) {
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  struct Box {
    Point3 lo, hi;
  };
  std::vector<Box> boxes;
  for (const auto& t : iso.triangles) {
    Box b{iso.points[t[0]], iso.points[t[0]]};
    for (const auto v : t)
      for (int k = 0; k < 3; ++k) b.lo[k] = std::min(b.lo[k], iso.points[v][k]), b.hi[k] = std::max(b.hi[k], iso.points[v][k]);
    boxes.push_back(b);
  }
  double worst = 0;
  for (const auto& t : m.triangles) {
    const Point3 &a = m.points[t[0]], &b = m.points[t[1]], &c = m.points[t[2]];
    const auto mid = [](const Point3& p, const Point3& q) { return Point3{(p[0] + q[0]) / 2, (p[1] + q[1]) / 2, (p[2] + q[2]) / 2}; };
    for (const Point3& p : {Point3{(a[0] + b[0] + c[0]) / 3, (a[1] + b[1] + c[1]) / 3, (a[2] + b[2] + c[2]) / 3}, mid(a, b),
                            mid(b, c), mid(c, a)}) {
      const auto cell = field.locate(p, -1);
      if (cell < 0) continue;
      double best2 = std::numeric_limits<double>::infinity();
      for (std::size_t i = 0; i < iso.triangles.size(); ++i) {
        double box2 = 0;
        for (int k = 0; k < 3; ++k) {
          const double d = std::max({boxes[i].lo[k] - p[k], 0.0, p[k] - boxes[i].hi[k]});
          box2 += d * d;
        }
        if (box2 >= best2) continue;
        const auto& q = iso.triangles[i];
        const auto P = [&](const Point3& x) { return K::Point_3(x[0], x[1], x[2]); };
        best2 = std::min(best2, CGAL::to_double(CGAL::squared_distance(
                                    P(p), K::Triangle_3(P(iso.points[q[0]]), P(iso.points[q[1]]), P(iso.points[q[2]])))));
      }
      worst = std::max(worst, std::sqrt(best2) / field.local_size(cell, p));
    }
  }
  return worst;
}

TEST(Improve, TetDistanceWithinIsTheDistanceToTheUnsnappedSurface) {
  // IsoField::distance_within on tetrahedra against the simple way (CGAL's distance to every
  // triangle of the unsnapped surface): equal on a convex domain, never less on a non-convex
  // one, and exactly the radius where nothing is nearer (what surface_gap caps at).
  using test_meshes::Domain;
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  for (const auto dom : {Domain::Box, Domain::LShape}) {
    test_meshes::SliverOptions so;
    so.domain = dom, so.n = 6, so.seed = 4;
    const UnstructuredGrid g = test_meshes::sliver_mesh(so);
    mesher::UnstructuredMeshOptions mo;
    mo.field = "gyroid", mo.isovalue = 0.2;
    const SurfaceMesh iso = mesher::mesh_unstructured(g, mo);
    ASSERT_GT(iso.num_triangles(), 100u);
    const auto f = mesher::unstructured_iso_field(g, "gyroid", 0.2);
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> u(0.0, so.n * so.h);
    int measured = 0, capped = 0;
    for (int i = 0; i < 400; ++i) {
      const Point3 p{u(rng), u(rng), u(rng)};
      const auto cell = f->locate(p, -1);
      if (cell < 0) continue;
      const double radius = 0.3 * so.h;
      const auto d = f->distance_within(p, cell, radius);
      ASSERT_TRUE(d.has_value());
      double best2 = std::numeric_limits<double>::infinity();
      const auto P = [](const Point3& x) { return K::Point_3(x[0], x[1], x[2]); };
      for (const auto& t : iso.triangles)
        best2 = std::min(best2, CGAL::to_double(CGAL::squared_distance(
                                    P(p), K::Triangle_3(P(iso.points[t[0]]), P(iso.points[t[1]]), P(iso.points[t[2]])))));
      const double want = std::min(std::sqrt(best2), radius);
      if (want == radius) {
        EXPECT_EQ(*d, radius) << "point " << i;  // bit for bit: nothing nearer
        ++capped;
        continue;
      }
      ++measured;
      if (dom == Domain::Box) EXPECT_NEAR(*d, want, 1e-9 * so.h) << "point " << i;
      else EXPECT_GE(*d, want - 1e-9 * so.h) << "point " << i;
    }
    EXPECT_GT(measured, 50);
    EXPECT_GT(capped, 50);
  }
}

TEST(Improve, TetSurfaceStaysNearTheIsosurface) {
  // On tetrahedra the pass keeps the surface between its vertices near the isosurface
  // (ImproveOptions::surface_distance, 0.4 tet sizes by default): the farthest sample of the
  // output (centroids, edge middles) from the unsnapped surface is at most the bound or as far
  // as SnapMC's own farthest. Without the bound (0), vertices moved across a few tets of the
  // curved gyroid surface span chords that cut across it, beyond both in some of these cases.
  // The fidelity flips then bring the farthest sample nearer where they can.
  using test_meshes::Domain;
  int beyond_without = 0, nearer = 0;
  std::uint64_t fidelity_flips = 0, again_flips = 0;
  for (const auto dom : {Domain::Box, Domain::LShape, Domain::Hollow})
    for (const unsigned seed : {1u, 2u, 3u})
      for (const bool curved : {false, true}) {
        test_meshes::SliverOptions so;
        so.domain = dom, so.n = 8, so.seed = seed, so.curved = curved;
        const UnstructuredGrid g = test_meshes::sliver_mesh(so);
        mesher::UnstructuredMeshOptions mo;
        mo.field = "gyroid", mo.isovalue = 0.2;
        const SurfaceMesh iso = mesher::mesh_unstructured(g, mo);
        mo.snap = 0.3;
        const SurfaceMesh in = repair::remove_pillows(repair::make_manifold(mesher::mesh_unstructured(g, mo)).mesh).mesh;
        const auto f = mesher::unstructured_iso_field(g, "gyroid", mo.isovalue);
        const std::string what = "domain " + std::to_string(static_cast<int>(dom)) + " seed " + std::to_string(seed) +
                                 (curved ? " curved" : "");
        const double before = farthest_sample(in, iso, *f);
        mesher::ImproveOptions o;
        const auto st = check_pass(in, *f, o, what);
        fidelity_flips += st.fidelity_flips;
        const double with = farthest_sample(mesher::improve_mesh(in, *f, o), iso, *f);
        EXPECT_LE(with, std::max(mesher::kTetSurfaceDistance, before) + 1e-9) << what << " (SnapMC's own: " << before << ")";
        // the fidelity flips (last) only bring the farthest sample nearer (up to the cap, 2 bounds)
        o.fidelity_flips = false;
        const SurfaceMesh unflipped = mesher::improve_mesh(in, *f, o);
        const double no_flips = farthest_sample(unflipped, iso, *f);
        o.fidelity_flips = true;
        if (st.remaining_below_target == 0) {  // that again: nothing below the target, only fidelity flips run
          const auto again = check_pass(unflipped, *f, o, what + " again");
          EXPECT_EQ(again.flips + again.relocations + again.collapses, 0u) << what;
          again_flips += again.fidelity_flips;
        }
        EXPECT_LE(std::min(with, 2 * mesher::kTetSurfaceDistance), std::min(no_flips, 2 * mesher::kTetSurfaceDistance) + 1e-9) << what;
        nearer += with < no_flips - 1e-9;
        o.surface_distance = 0;
        beyond_without += farthest_sample(mesher::improve_mesh(in, *f, o), iso, *f) > std::max(mesher::kTetSurfaceDistance, before) + 1e-9;
      }
  EXPECT_GT(beyond_without, 0) << "expected cases the bound decides";
  EXPECT_GT(fidelity_flips, 0u);
  EXPECT_GT(nearer, 0) << "expected cases the fidelity flips bring nearer";
  EXPECT_GT(again_flips, 0u) << "expected fidelity flips on surfaces with nothing below the target";
  std::printf("  fidelity flips: %llu, on the outputs without them: %llu\n", static_cast<unsigned long long>(fidelity_flips),
              static_cast<unsigned long long>(again_flips));
}

/// A strip of triangles in the plane x + y + z = 10.5 (the isosurface of f = x + y + z), drawn
/// in plane coordinates (u, w): bottom P0..P4 at w = 1, top Q0, Q1, Q3, Q4 and an ear
/// (Q1, Q3, b) over the chord Q1 Q3 = (2, 2) (4, 2) (b = (bu, 2 + h), the last point). Q0, Q1, b and
/// Q4, Q3, b are collinear, so no boundary collapse applies at Q1 or Q3 (a straight boundary
/// has no slide plane), and the plane is no axis plane (which every boundary would share).
SurfaceMesh strip_with_ear(double bu, double h) {
  const double r2 = std::sqrt(2.0), r6 = std::sqrt(6.0);
  const auto at = [&](double u, double w) {
    const double a = u - 3, b = w - 1.5;
    return Point3{3.5 + a / r2 + b / r6, 3.5 - a / r2 + b / r6, 3.5 - 2 * b / r6};
  };
  SurfaceMesh m;
  for (double u = 1; u <= 5; ++u) m.points.push_back(at(u, 1));  // P0..P4: 0..4
  m.points.push_back(at(4 - bu, 2 - h));  // Q0: 5 (Q1 + (Q1 - b))
  m.points.push_back(at(2, 2));           // Q1: 6
  m.points.push_back(at(4, 2));           // Q3: 7
  m.points.push_back(at(8 - bu, 2 - h));  // Q4: 8 (Q3 + (Q3 - b))
  m.points.push_back(at(bu, 2 + h));      // b: 9
  m.triangles = {{0, 1, 6}, {0, 6, 5}, {1, 2, 6}, {2, 7, 6}, {2, 3, 7}, {3, 4, 8}, {3, 8, 7}, {6, 7, 9}};
  return m;
}

TEST(Improve, FlatEarsOnTheBoundaryGo) {
  const Volume v = analytic(8, [](double x, double y, double z) { return x + y + z; });
  const auto field = mesher::grid_iso_field(v, 10.5);
  mesher::ImproveOptions o;
  o.flips = o.relocations = false;  // collapses only
  // apex 163 deg, base angles 8.5 deg, b 0.15 over the chord: b goes with its triangle, and
  // nothing else changes
  const SurfaceMesh in = strip_with_ear(3, 0.15);
  const auto st = check_pass(in, *field, o, "flat ear");
  const SurfaceMesh out = mesher::improve_mesh(in, *field, o);
  EXPECT_EQ(st.collapses, 1u);
  EXPECT_GE(st.min_angle_after_deg, 20.0);
  EXPECT_EQ(out.points, std::vector<Point3>(in.points.begin(), in.points.end() - 1));
  const std::vector<std::array<std::uint32_t, 3>> first7(in.triangles.begin(), in.triangles.end() - 1);
  EXPECT_EQ(out.triangles, first7);
  // what went lies within its height (0.15) of what is left
  EXPECT_LE(quality::directed_distance(in, out).hausdorff, 0.15 + 1e-9);
  // an ear with angles 15 and 40 deg at Q1 and Q3 is not flat (its corner at Q3 is over 30 deg,
  // though b is only 0.41 over the chord): it stays, reported; no other operation here can remove
  // a point (every other boundary vertex lies on a straight boundary)
  {
    const double d = 2 * std::sin(40 * M_PI / 180) / std::sin(125 * M_PI / 180);
    const SurfaceMesh tall = strip_with_ear(2 + d * std::cos(15 * M_PI / 180), d * std::sin(15 * M_PI / 180));
    const auto st2 = check_pass(tall, *field, o, "tall ear");
    const SurfaceMesh out2 = mesher::improve_mesh(tall, *field, o);
    EXPECT_EQ(out2.points.size(), tall.points.size());
    EXPECT_EQ(std::count(out2.points.begin(), out2.points.end(), tall.points[9]), 1);
    EXPECT_GE(st2.remaining_below_target, 1u);
  }
  // a lone triangle is no ear: removing it would take a piece of surface
  SurfaceMesh lone;
  lone.points = {in.points[6], in.points[7], in.points[9]};
  lone.triangles = {{0, 1, 2}};
  const auto st1 = check_pass(lone, *field, o, "lone triangle");
  EXPECT_EQ(st1.collapses, 0u);
  EXPECT_EQ(st1.remaining_below_target, 1u);
}

TEST(Improve, NothingToDoIsTheIdentity) {
  const Volume v = analytic(12, [](double x, double y, double z) { return x + 0.1 * y + 0.05 * z; });
  const SurfaceMesh in = snapmc_manifold(v, 5.5, 0.3);
  const auto field = mesher::grid_iso_field(v, 5.5);
  mesher::ImproveOptions o;
  o.target_angle_deg = 1;
  mesher::ImproveStats st;
  const SurfaceMesh out = mesher::improve_mesh(in, *field, o, &st);
  EXPECT_EQ(out.triangles, in.triangles);
  EXPECT_EQ(out.points, in.points);
  EXPECT_EQ(st.flips + st.relocations + st.collapses, 0u);
}

TEST(Improve, RejectsBadOptionsAndIndices) {
  const Volume v = analytic(6, [](double x, double, double) { return x; });
  const auto field = mesher::grid_iso_field(v, 2.5);
  SurfaceMesh m;
  m.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.triangles = {{0, 1, 3}};
  EXPECT_THROW((void)mesher::improve_mesh(m, *field), std::invalid_argument);
  m.triangles = {{0, 1, 2}};
  mesher::ImproveOptions o;
  o.target_angle_deg = 75;
  EXPECT_THROW((void)mesher::improve_mesh(m, *field, o), std::invalid_argument);
}

TEST(Improve, ReferenceGuardRejectsABadDistance) {
  const Volume v = analytic(8, [](double x, double y, double z) { return std::hypot(x - 3.5, y - 3.5, z - 3.5); });
  const auto field = mesher::grid_iso_field(v, 2.2);
  const SurfaceMesh in = snapmc_manifold(v, 2.2, 0.3);
  mesher::ImproveOptions o;
  o.reference = &in;
  for (const double bad : {0.0, -1.0, std::nan(""), HUGE_VAL}) {
    o.reference_distance = bad;
    EXPECT_THROW((void)mesher::improve_mesh(in, *field, o), std::invalid_argument) << bad;
  }
  // the surface itself as the reference: no proposal on this smooth sphere moves it a grid unit,
  // so the guard refuses nothing and the result is the unguarded one
  o.reference_distance = 1.0;
  mesher::ImproveStats st;
  const SurfaceMesh guarded = mesher::improve_mesh(in, *field, o, &st);
  EXPECT_EQ(st.reference_refusals, 0u);
  EXPECT_GE(st.min_angle_after_deg, 20.0);
  const SurfaceMesh plain = mesher::improve_mesh(in, *field, {});
  EXPECT_EQ(guarded.triangles, plain.triangles);
  EXPECT_EQ(guarded.points, plain.points);
}

// A needle: a tip (0, 0, 1.6) with three triangles of 18° over an equilateral base of side 0.5
// at z = 0, closed by a bottom apex; a collapse of the tip into the base fixes it.
SurfaceMesh needle() {
  SurfaceMesh m;
  const double r = 0.5 / std::sqrt(3.0);
  for (int k = 0; k < 3; ++k) {
    const double a = 2 * 3.14159265358979323846 * k / 3;
    m.points.push_back({r * std::cos(a), r * std::sin(a), 0.0});
  }
  m.points.push_back({0, 0, 1.6});   // 3: the tip
  m.points.push_back({0, 0, -0.3});  // 4: the bottom apex
  m.triangles = {{0, 1, 3}, {1, 2, 3}, {2, 0, 3}, {1, 0, 4}, {2, 1, 4}, {0, 2, 4}};
  return m;
}

// A regular tetrahedron of edge `edge` centred at c, outward oriented.
SurfaceMesh tetrahedron(const Point3& c, double edge) {
  SurfaceMesh m;
  const double e = edge / (2 * std::sqrt(2.0));
  for (const Point3 d : {Point3{e, e, e}, Point3{e, -e, -e}, Point3{-e, e, -e}, Point3{-e, -e, e}})
    m.points.push_back({c[0] + d[0], c[1] + d[1], c[2] + d[2]});
  m.triangles = {{0, 1, 2}, {0, 3, 1}, {0, 2, 3}, {1, 3, 2}};
  return m;
}

SurfaceMesh joined(const SurfaceMesh& a, const SurfaceMesh& b) {
  SurfaceMesh m = a;
  const auto n = static_cast<std::uint32_t>(a.points.size());
  m.points.insert(m.points.end(), b.points.begin(), b.points.end());
  for (const auto& q : b.triangles) m.triangles.push_back({q[0] + n, q[1] + n, q[2] + n});
  return m;
}

// The guard counts the whole surface that stays, not only the triangles around a change: a needle
// whose tip a collapse removes, and near the tip a small closed piece of the surface that no
// change touches. The reference is held by that piece after the collapse, so the guard must let
// it through (the result is the unguarded one); without the piece it must refuse. Three ways the
// piece holds it: (a) the reference is the piece itself (one piece triangle holds each reference
// triangle whole); (b) a reference triangle through the piece's inside, within 0.85·D of the
// piece at every sample but of no single piece triangle at all three corners (the per-sample
// test); (c) a piece more than D but less than 2·D from the tip's triangles, holding a reference
// triangle between the two.
TEST(Improve, ReferenceGuardCountsTheSurfaceOutsideTheRegion) {
  struct Case {
    const char* what;
    SurfaceMesh piece, reference;
    double distance;
  };
  std::vector<Case> cases;
  {
    SurfaceMesh p = tetrahedron({0.35, 0, 1.6}, 0.3);
    cases.push_back({"(a) the piece itself", p, p, 1.0});
  }
  {
    // edge 0.6 around the tip: inradius 0.12 < 0.85·D; a mid-edge corner lies 0.24 > 0.85·D from
    // the face of the other two
    SurfaceMesh p = tetrahedron({0, 0, 1.6}, 0.6), ref;
    const auto mid = [&](int i, int j) {
      return Point3{(p.points[i][0] + p.points[j][0]) / 2, (p.points[i][1] + p.points[j][1]) / 2,
                    (p.points[i][2] + p.points[j][2]) / 2};
    };
    ref.points = {mid(0, 1), mid(2, 3), mid(0, 2)};
    ref.triangles = {{0, 1, 2}};
    cases.push_back({"(b) held by several piece triangles", p, ref, 0.2});
  }
  {
    SurfaceMesh p = tetrahedron({1.75, 0, 1.6}, 0.3), ref;  // 1.36 from the tip's triangles' box
    ref.points = {{0.9, -0.05, 1.5}, {0.9, 0.05, 1.5}, {0.9, 0, 1.6}};
    ref.triangles = {{0, 1, 2}};
    cases.push_back({"(c) a piece between D and 2·D away", p, ref, 1.0});
  }
  // only collapses: the midpoint options project onto the field's isosurface, which is nowhere
  // near (the needle lies outside the volume), so a collapse keeps one end where it is
  const Volume v = analytic(12, [](double x, double y, double z) { return x + y + z; });
  const auto field = mesher::grid_iso_field(v, 1.0);
  for (const auto& c : cases) {
    const SurfaceMesh both = joined(needle(), c.piece);
    mesher::ImproveOptions o;
    o.flips = o.relocations = false;
    const SurfaceMesh plain = mesher::improve_mesh(both, *field, o);
    ASSERT_EQ(plain.triangles.size(), 8u) << c.what;  // the needle became a tetrahedron, the piece is untouched
    o.reference = &c.reference;
    o.reference_distance = c.distance;
    mesher::ImproveStats st;
    const SurfaceMesh guarded = mesher::improve_mesh(both, *field, o, &st);
    EXPECT_EQ(guarded.triangles, plain.triangles) << c.what;
    EXPECT_EQ(guarded.points, plain.points) << c.what;
    EXPECT_EQ(st.collapses, 1u) << c.what;
    EXPECT_GE(st.min_angle_after_deg, 20.0) << c.what;
    // the needle alone: nothing else holds the reference when the tip goes, so the tip stays
    const SurfaceMesh alone = mesher::improve_mesh(needle(), *field, o, &st);
    EXPECT_EQ(alone.triangles, needle().triangles) << c.what;
    EXPECT_GT(st.reference_refusals, 0u) << c.what;
    EXPECT_EQ(st.collapses, 0u) << c.what;
  }
}

}  // namespace
