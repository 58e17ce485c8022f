// remove_pillows: hand-built pillows, and the property on tie-heavy SnapMC output: after ungluing
// and removing pillows no duplicate triangle is left, and nothing else changes.
#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include <tbb/task_arena.h>

#include <snapmc/repair/manifold.hpp>
#include <snapmc/repair/pillows.hpp>
#include <snapmc/quality/analyze.hpp>

#include "grid_test_util.hpp"
#include "reference_pillows.hpp"
#include "test_meshes.hpp"

using namespace snapmc;
namespace tmesh = snapmc::testmesh;

namespace {

// A tetrahedron and a flat two-triangle pillow that shares one of its vertices.
SurfaceMesh tetra_with_pillow() {
  SurfaceMesh m = tmesh::tetrahedron({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1});
  const auto a = static_cast<std::uint32_t>(m.points.size());
  m.points.push_back({2, 0, 0});
  m.points.push_back({2, 1, 0});
  m.triangles.push_back({1, a, a + 1});  // shares vertex 1 (1,0,0) with the tetrahedron
  m.triangles.push_back({1, a + 1, a});
  return m;
}

// Random one-voxel-thick '+' plates (value 1.5) in '-' (0) and random '+' blobs: at isovalue 1
// a plate voxel's crossings lie 1/3 of an edge away, so SnapMC (gamma > 1/3) collapses every
// plate to a sheet of '=' vertices with '-' on both sides, Fig. 5 pairs everywhere, with rims
// where a plate ends and edges where it meets a blob.
Volume thin_plates(std::mt19937& rng, std::array<std::int64_t, 3> d, double fill) {
  Volume v;
  v.dims = d;
  std::vector<float> vals(static_cast<std::size_t>(d[0] * d[1] * d[2]), 0.0f);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const auto at = [&](std::int64_t i, std::int64_t j, std::int64_t k) -> float& {
    return vals[static_cast<std::size_t>(i + d[0] * (j + d[1] * k))];
  };
  for (int p = 0; p < 3; ++p) {
    const int axis = static_cast<int>(u(rng) * 3) % 3;
    const auto pos = 1 + static_cast<std::int64_t>(u(rng) * static_cast<double>(d[static_cast<std::size_t>(axis)] - 2));
    for (std::int64_t a = 1; a + 1 < d[static_cast<std::size_t>((axis + 1) % 3)]; ++a)
      for (std::int64_t b = 1; b + 1 < d[static_cast<std::size_t>((axis + 2) % 3)]; ++b) {
        if (u(rng) > fill) continue;
        std::array<std::int64_t, 3> c{};
        c[static_cast<std::size_t>(axis)] = pos;
        c[static_cast<std::size_t>((axis + 1) % 3)] = a;
        c[static_cast<std::size_t>((axis + 2) % 3)] = b;
        at(c[0], c[1], c[2]) = 1.5f;
      }
  }
  for (int b = 0; b < 2; ++b) {  // a few solid blobs the plates may run into
    const std::int64_t x = 1 + static_cast<std::int64_t>(u(rng) * static_cast<double>(d[0] - 4));
    const std::int64_t y = 1 + static_cast<std::int64_t>(u(rng) * static_cast<double>(d[1] - 4));
    const std::int64_t z = 1 + static_cast<std::int64_t>(u(rng) * static_cast<double>(d[2] - 4));
    for (std::int64_t k = z; k < z + 3; ++k)
      for (std::int64_t j = y; j < y + 3; ++j)
        for (std::int64_t i = x; i < x + 3; ++i) at(i, j, k) = 3.0f;
  }
  v.values = std::move(vals);
  return v;
}

/// SnapMC (γ 0.5 every third seed, else 0.4) of thin_plates: collapsed sheets everywhere.
SurfaceMesh plates_mesh(std::uint32_t seed, std::array<std::int64_t, 3> dims, double fill, bool normals = false) {
  std::mt19937 rng(seed);
  Volume v = thin_plates(rng, dims, fill);
  mesher::GridMeshOptions o;
  o.table = &gridtest::ternary_table();
  o.isovalue = 1.0;
  o.snap = seed % 3 == 0 ? 0.5 : 0.4;
  o.normals = normals;
  return mesher::mesh_grid(v, o);
}

}  // namespace

TEST(Pillows, PillowTouchingAtAVertexIsRemoved) {
  const SurfaceMesh in = tetra_with_pillow();
  const auto r = repair::make_manifold(in);
  const auto q = quality::analyze(r.mesh);
  EXPECT_EQ(q.duplicate_triangles, 2u);  // ungluing alone cannot help
  const auto p = repair::remove_pillows(r.mesh);
  EXPECT_EQ(p.pillows, 1u);
  EXPECT_EQ(p.triangles_removed, 2u);
  EXPECT_EQ(p.duplicate_triangles_left, 0u);
  EXPECT_EQ(p.mesh.triangles.size(), 4u);
  EXPECT_EQ(p.points_removed, 3u);  // the pillow's two own points and its copy of vertex 1
  const auto qp = quality::analyze(p.mesh);
  EXPECT_EQ(qp.duplicate_triangles, 0u);
  EXPECT_EQ(qp.boundary_edges, 0u);
  EXPECT_EQ(qp.non_manifold_vertices, 0u);
  EXPECT_EQ(qp.components, 1u);
  for (std::size_t t = 0; t < p.mesh.triangles.size(); ++t)
    for (std::size_t j = 0; j < 3; ++j)
      EXPECT_EQ(p.mesh.points[p.mesh.triangles[t][j]], r.mesh.points[r.mesh.triangles[p.kept_triangles[t]][j]]);
}

TEST(Pillows, NothingToRemove) {
  const SurfaceMesh in = tmesh::cube();
  const auto p = repair::remove_pillows(in);
  EXPECT_EQ(p.pillows, 0u);
  EXPECT_EQ(p.mesh.triangles, in.triangles);
  EXPECT_EQ(p.mesh.points, in.points);
}

TEST(Pillows, DuplicatesThatAreNotAPillowStay) {
  // a cube with one face doubled: the twins are in a component with other triangles
  SurfaceMesh m = tmesh::cube();
  const auto t0 = m.triangles[0];
  m.triangles.push_back({t0[0], t0[2], t0[1]});
  const auto p = repair::remove_pillows(m);
  EXPECT_EQ(p.pillows, 0u);
  EXPECT_EQ(p.mesh.triangles.size(), m.triangles.size());
  EXPECT_EQ(p.duplicate_triangles_left, 2u);
}

TEST(Pillows, UnusedInputPointsStayAndBadIndexThrows) {
  SurfaceMesh m = tetra_with_pillow();
  m.points.push_back({9, 9, 9});  // used by nothing: not ours to drop
  const auto p = repair::remove_pillows(m);
  EXPECT_EQ(p.points_removed, 2u);
  EXPECT_EQ(p.mesh.points.back(), (Point3{9, 9, 9}));
  m.triangles.push_back({0, 1, 99});
  EXPECT_THROW((void)repair::remove_pillows(m), std::invalid_argument);
}

// The property the --manifold --drop-pillows output promises, on fields where snapping collapses
// many thin regions: no duplicates, no non-manifold edge or vertex, no new boundary, same shapes.
TEST(Pillows, SnapMCOutputUngluedHasNoDuplicatesLeft) {
  std::uint64_t removed = 0, dup_in = 0;
  for (std::uint32_t s = 0; s < 30; ++s) {
    const SurfaceMesh m = plates_mesh(900 + s, {11, 10, 12}, s % 2 ? 0.5 : 0.2);
    const auto r = repair::make_manifold(m);
    const auto p = repair::remove_pillows(r.mesh);
    const auto qr = quality::analyze(r.mesh);
    const auto qp = quality::analyze(p.mesh);
    dup_in += qr.duplicate_triangles;
    removed += p.triangles_removed;
    EXPECT_EQ(p.duplicate_triangles_left, 0u) << "seed " << s;
    EXPECT_EQ(qp.duplicate_triangles, 0u) << "seed " << s;
    EXPECT_EQ(qp.non_manifold_edges, 0u);
    EXPECT_EQ(qp.non_manifold_vertices, 0u);
    EXPECT_EQ(qp.inconsistent_edges, 0u);
    EXPECT_EQ(qp.boundary_edges, qr.boundary_edges) << "seed " << s;
    EXPECT_EQ(p.mesh.triangles.size() + p.triangles_removed, r.mesh.triangles.size());
    EXPECT_EQ(p.triangles_removed, qr.duplicate_triangles - p.duplicate_triangles_left);
    if (!p.mesh.triangles.empty()) {
      EXPECT_GE(qp.min_angle_deg, qr.min_angle_deg);
      EXPECT_LE(qp.max_angle_deg, qr.max_angle_deg);
    }
  }
  std::printf("duplicates after ungluing %llu, removed %llu\n", static_cast<unsigned long long>(dup_in), static_cast<unsigned long long>(removed));
  EXPECT_GT(dup_in, 0u) << "the fields should produce collapsed sheets";
  EXPECT_EQ(removed, dup_in);
}

namespace {

void expect_same(const repair::PillowRemoval& a, const repair::PillowRemoval& b, const std::string& what) {
  SCOPED_TRACE(what);
  EXPECT_EQ(a.mesh.points, b.mesh.points);
  EXPECT_EQ(a.mesh.normals, b.mesh.normals);
  EXPECT_EQ(a.mesh.triangles, b.mesh.triangles);
  EXPECT_EQ(a.kept_triangles, b.kept_triangles);
  EXPECT_EQ(a.kept_points, b.kept_points);
  EXPECT_EQ(a.pillows, b.pillows);
  EXPECT_EQ(a.triangles_removed, b.triangles_removed);
  EXPECT_EQ(a.points_removed, b.points_removed);
  EXPECT_EQ(a.duplicate_triangles_left, b.duplicate_triangles_left);
}

}  // namespace

// The fast remove_pillows (buckets by smallest vertex, a table of the twins' vertices only, in
// place) equals the reference, the straightforward method, field for field: on SnapMC output
// glued and unglued, with normals, and on triangle soups full of twins, repeated corners and
// edges of three or more triangles; for 1 and 2 threads.
TEST(Pillows, EqualsTheReference) {
  std::uint64_t pillows = 0;
  for (std::uint32_t s = 0; s < 24; ++s) {
    const SurfaceMesh glued = plates_mesh(300 + s, {12, 11, 10}, s % 2 ? 0.6 : 0.3, s % 4 == 0);
    const SurfaceMesh unglued = repair::make_manifold(glued).mesh;
    for (const SurfaceMesh* m : {&glued, &unglued}) {
      const auto ref = repair::reference::remove_pillows(*m);
      pillows += ref.pillows;
      for (int threads : {1, 2}) {
        tbb::task_arena arena(threads);
        const auto got = arena.execute([&] { return repair::remove_pillows(*m); });
        expect_same(got, ref, "seed " + std::to_string(s) + (m == &glued ? " glued" : " unglued") + ", " +
                                  std::to_string(threads) + " threads");
      }
    }
  }
  EXPECT_GT(pillows, 0u);
  // soups: few points, so twins, repeated corners and crowded edges are everywhere
  for (std::uint32_t s = 0; s < 200; ++s) {
    std::mt19937 rng(s);
    SurfaceMesh m;
    const auto np = static_cast<std::uint32_t>(4 + rng() % 8);
    for (std::uint32_t i = 0; i < np + static_cast<std::uint32_t>(rng() % 3); ++i) m.points.push_back({double(i), double(i * i % 7), double(i % 3)});
    const auto nt = static_cast<std::uint32_t>(1 + rng() % 30);
    for (std::uint32_t t = 0; t < nt; ++t) {
      std::array<std::uint32_t, 3> tri{static_cast<std::uint32_t>(rng() % np), static_cast<std::uint32_t>(rng() % np),
                                       static_cast<std::uint32_t>(rng() % np)};
      m.triangles.push_back(tri);
      if (rng() % 2) m.triangles.push_back({tri[0], tri[2], tri[1]});  // its reverse twin
    }
    expect_same(repair::remove_pillows(m), repair::reference::remove_pillows(m), "soup " + std::to_string(s));
  }
}

// Large enough that the buckets are filled by several chunks and the compaction runs over several
// blocks: isolated pillows, pillows touching the rest at a vertex or along an edge, degenerate
// triangles, unused points, normals.
TEST(Pillows, LargeMeshesEqualTheReference) {
  for (std::uint32_t s = 0; s < 2; ++s) {
    std::mt19937 rng(900 + s);
    SurfaceMesh m;
    const std::uint32_t np = 60000;
    for (std::uint32_t i = 0; i < np; ++i) {
      m.points.push_back({double(i % 97), double(i / 97 % 89), double(i / 8633)});
      m.normals.push_back({0.f, 0.f, float(i % 5)});
    }
    while (m.triangles.size() < 200000) {
      const std::uint32_t a = static_cast<std::uint32_t>(rng() % (np - 400));
      std::array<std::uint32_t, 3> tri{a, a + 1 + static_cast<std::uint32_t>(rng() % 300), a + 1 + static_cast<std::uint32_t>(rng() % 300)};
      if (rng() % 50 == 0) tri[2] = tri[1];  // degenerate
      m.triangles.push_back(tri);
      if (rng() % 3 == 0) m.triangles.push_back({tri[0], tri[2], tri[1]});  // a reverse twin
    }
    const auto ref = repair::reference::remove_pillows(m);
    EXPECT_GT(ref.pillows, 100u);
    EXPECT_GT(ref.points_removed, 0u);
    for (int threads : {1, 2, 3}) {
      tbb::task_arena arena(threads);
      const auto got = arena.execute([&] { return repair::remove_pillows(m); });
      expect_same(got, ref, "large " + std::to_string(s) + ", " + std::to_string(threads) + " threads");
    }
  }
}
