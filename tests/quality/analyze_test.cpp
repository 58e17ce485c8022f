#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

#include <snapmc/quality/analyze.hpp>

#include "test_meshes.hpp"

using namespace snapmc;
using snapmc::quality::analyze;

TEST(Analyze, EquilateralTriangle) {
  SurfaceMesh m;
  m.points = {{0, 0, 0}, {2, 0, 0}, {1, std::sqrt(3.0), 0}};
  m.triangles = {{0, 1, 2}};
  const auto q = analyze(m);
  EXPECT_NEAR(q.min_radius_ratio, 1.0, 1e-12);
  EXPECT_NEAR(q.mean_radius_ratio, 1.0, 1e-12);
  EXPECT_NEAR(q.min_angle_deg, 60.0, 1e-9);
  EXPECT_NEAR(q.max_angle_deg, 60.0, 1e-9);
  EXPECT_NEAR(q.min_edge_length, 2.0, 1e-12);
  EXPECT_NEAR(q.min_area, std::sqrt(3.0), 1e-12);
  EXPECT_EQ(q.boundary_edges, 3u);
  EXPECT_EQ(q.edges, 3u);
  EXPECT_EQ(q.euler_characteristic, 1);
  EXPECT_EQ(q.components, 1u);
  EXPECT_EQ(q.non_manifold_vertices, 0u);
  EXPECT_EQ(q.degenerate_triangles, 0u);
  // 60 degrees falls in bin [60, 61)
  EXPECT_EQ(q.min_angle_histogram.counts.size(), 180u);
  EXPECT_EQ(q.min_angle_histogram.total(), 1u);
  EXPECT_EQ(q.min_angle_histogram.counts[59] + q.min_angle_histogram.counts[60], 1u);
}

TEST(Analyze, RightIsoscelesAndLengthUnit) {
  SurfaceMesh m;
  m.points = {{0, 0, 0}, {2, 0, 0}, {0, 2, 0}};
  m.triangles = {{0, 1, 2}};
  quality::AnalyzeOptions opt;
  opt.length_unit = 2.0;
  const auto q = analyze(m, opt);
  EXPECT_NEAR(q.min_angle_deg, 45.0, 1e-9);
  EXPECT_NEAR(q.max_angle_deg, 90.0, 1e-9);
  EXPECT_NEAR(q.min_edge_length, 1.0, 1e-12);       // 2 / unit 2
  EXPECT_NEAR(q.max_edge_length, std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(q.min_area, 0.5, 1e-12);              // 2 / 2^2
  // 2r/R for the right isosceles triangle: 2(√2−1)
  EXPECT_NEAR(q.min_radius_ratio, 2.0 * (std::sqrt(2.0) - 1.0), 1e-12);
  EXPECT_EQ(q.max_angle_histogram.counts[90], 1u);
  EXPECT_EQ(q.min_angle_histogram.counts[45], 1u);
}

TEST(Analyze, CubeSurface) {
  const auto q = analyze(testmesh::cube());
  EXPECT_EQ(q.points, 8u);
  EXPECT_EQ(q.triangles, 12u);
  EXPECT_EQ(q.edges, 18u);
  EXPECT_EQ(q.euler_characteristic, 2);
  EXPECT_EQ(q.components, 1u);
  EXPECT_EQ(q.boundary_edges, 0u);
  EXPECT_EQ(q.non_manifold_edges, 0u);
  EXPECT_EQ(q.inconsistent_edges, 0u);
  EXPECT_EQ(q.non_manifold_vertices, 0u);
  EXPECT_EQ(q.duplicate_triangles, 0u);
  EXPECT_TRUE(q.is_closed_oriented_manifold());
  EXPECT_NEAR(q.total_area, 6.0, 1e-12);
  EXPECT_NEAR(q.min_angle_deg, 45.0, 1e-9);
  EXPECT_NEAR(q.max_angle_deg, 90.0, 1e-9);
}

TEST(Analyze, TetrahedronSurface) {
  const auto q = analyze(testmesh::tetrahedron({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}));
  EXPECT_EQ(q.edges, 6u);
  EXPECT_EQ(q.euler_characteristic, 2);
  EXPECT_TRUE(q.is_closed_oriented_manifold());
  EXPECT_NEAR(q.min_angle_deg, 45.0, 1e-9);
  EXPECT_NEAR(q.max_angle_deg, 90.0, 1e-9);
  EXPECT_NEAR(q.min_area, 0.5, 1e-12);
}

TEST(Analyze, OpenSquare) {
  const auto q = analyze(testmesh::square());
  EXPECT_EQ(q.edges, 5u);
  EXPECT_EQ(q.boundary_edges, 4u);
  EXPECT_EQ(q.euler_characteristic, 1);
  EXPECT_EQ(q.components, 1u);
  EXPECT_EQ(q.non_manifold_vertices, 0u);
  EXPECT_FALSE(q.is_closed_oriented_manifold());
}

TEST(Analyze, FlippedTriangleIsInconsistent) {
  auto m = testmesh::cube();
  std::swap(m.triangles[0][1], m.triangles[0][2]);
  const auto q = analyze(m);
  EXPECT_EQ(q.inconsistent_edges, 3u);
  EXPECT_EQ(q.boundary_edges, 0u);
}

TEST(Analyze, Duplicates) {
  SurfaceMesh m;
  m.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {5, 5, 5}};
  // opposite pair (a collapsed '=' facet), and a third same-orientation copy
  m.triangles = {{0, 1, 2}, {0, 2, 1}, {1, 2, 0}};
  auto q = analyze(m);
  EXPECT_EQ(q.duplicate_groups, 1u);
  EXPECT_EQ(q.duplicate_triangles, 3u);
  EXPECT_EQ(q.opposite_duplicate_pairs, 1u);
  EXPECT_EQ(q.same_orientation_duplicates, 1u);
  EXPECT_EQ(q.unreferenced_points, 1u);
  EXPECT_EQ(q.non_manifold_edges, 3u);

  m.triangles = {{0, 1, 2}, {2, 1, 0}};  // alone: a closed thin surface
  q = analyze(m);
  EXPECT_EQ(q.opposite_duplicate_pairs, 1u);
  EXPECT_EQ(q.same_orientation_duplicates, 0u);
  EXPECT_EQ(q.boundary_edges, 0u);
  EXPECT_EQ(q.inconsistent_edges, 0u);
  EXPECT_EQ(q.euler_characteristic, 2);
  EXPECT_TRUE(q.is_closed_oriented_manifold());
}

TEST(Analyze, DegenerateTriangles) {
  SurfaceMesh m;
  m.points = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {0, 1, 0}, {1, 0, 0}};
  m.triangles = {{0, 1, 2},   // collinear, distinct points
                 {0, 0, 3},   // repeated index
                 {1, 4, 3},   // distinct indices, two coincident points
                 {0, 1, 3}};  // fine
  auto q = analyze(m);
  EXPECT_EQ(q.repeated_index_triangles, 1u);
  EXPECT_EQ(q.collinear_triangles, 2u);
  EXPECT_EQ(q.degenerate_triangles, 3u);
  EXPECT_EQ(q.measured_triangles, 3u);
  EXPECT_DOUBLE_EQ(q.min_angle_deg, 0.0);
  EXPECT_DOUBLE_EQ(q.max_angle_deg, 180.0);
  EXPECT_DOUBLE_EQ(q.min_area, 0.0);
  EXPECT_DOUBLE_EQ(q.min_edge_length, 0.0);
  EXPECT_DOUBLE_EQ(q.min_radius_ratio, 0.0);

  quality::AnalyzeOptions opt;
  opt.skip_degenerate = true;
  q = analyze(m, opt);
  EXPECT_EQ(q.measured_triangles, 1u);
  EXPECT_NEAR(q.min_angle_deg, 45.0, 1e-9);
  EXPECT_EQ(q.collinear_triangles, 2u);

  // nearly collinear but not exactly: not degenerate
  SurfaceMesh n;
  n.points = {{0, 0, 0}, {1, 1e-300, 0}, {2, 0, 0}};
  n.triangles = {{0, 1, 2}};
  EXPECT_EQ(analyze(n).collinear_triangles, 0u);
  // distinct points exactly on the line y = x
  n.points = {{0, 0, 0}, {0.1 * 3, 0.1 * 3, 0}, {0.7, 0.7, 0}};
  EXPECT_EQ(analyze(n).collinear_triangles, 1u);
}

TEST(Analyze, BowTieVertexAndNonManifoldEdge) {
  testmesh::Builder b;
  b.add(testmesh::tetrahedron({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}));
  b.add(testmesh::tetrahedron({0, 0, 0}, {-1, 0, 0}, {0, -1, 0}, {0, 0, -1}));
  auto q = analyze(b.mesh);
  EXPECT_EQ(q.non_manifold_vertices, 1u);
  EXPECT_EQ(q.non_manifold_edges, 0u);
  EXPECT_EQ(q.components, 1u);
  EXPECT_EQ(q.euler_characteristic, 3);  // 7 - 12 + 8

  testmesh::Builder c;
  c.add(testmesh::cube({0, 0, 0}));
  c.add(testmesh::cube({1, 1, 0}));  // shares the edge x=y=1
  q = analyze(c.mesh);
  EXPECT_EQ(q.non_manifold_edges, 1u);
  EXPECT_EQ(q.non_manifold_vertices, 2u);
  EXPECT_EQ(q.boundary_edges, 0u);
}

TEST(Analyze, BadInput) {
  SurfaceMesh m = testmesh::square();
  m.triangles.push_back({0, 1, 9});
  EXPECT_THROW((void)analyze(m), std::invalid_argument);
  quality::AnalyzeOptions opt;
  opt.length_unit = 0;
  EXPECT_THROW((void)analyze(testmesh::square(), opt), std::invalid_argument);
  opt.length_unit = 1;
  opt.histogram_bin_degrees = 7;
  EXPECT_THROW((void)analyze(testmesh::square(), opt), std::invalid_argument);
  const auto q = analyze(SurfaceMesh{});
  EXPECT_EQ(q.triangles, 0u);
  EXPECT_EQ(q.euler_characteristic, 0);
}

TEST(Analyze, JsonAndText) {
  const auto q = analyze(testmesh::cube());
  const std::string j = quality::to_json(q);
  EXPECT_NE(j.find("\"triangles\": 12"), std::string::npos);
  EXPECT_NE(j.find("\"euler_characteristic\": 2"), std::string::npos);
  EXPECT_NE(j.find("\"min_angle_histogram\": {\"bin_degrees\": 1, \"counts\": ["), std::string::npos);
  EXPECT_NE(j.find("\"min_radius_ratio\": "), std::string::npos);
  EXPECT_EQ(j.front(), '{');
  // balanced braces and brackets
  int depth = 0;
  for (char ch : j) {
    if (ch == '{' || ch == '[') ++depth;
    if (ch == '}' || ch == ']') --depth;
    EXPECT_GE(depth, 0);
  }
  EXPECT_EQ(depth, 0);
  const std::string t = quality::to_text(q, "cube");
  EXPECT_NE(t.find("cube"), std::string::npos);
  EXPECT_NE(t.find("Euler characteristic 2"), std::string::npos);
}

TEST(Analyze, LargePlaneGridTopology) {
  // Parallel passes over a mesh of many blocks agree with the closed-form topology.
  const auto m = testmesh::plane(1, 1, 0, 300);
  const auto q = analyze(m);
  EXPECT_EQ(q.euler_characteristic, 1);
  EXPECT_EQ(q.boundary_edges, 4u * 300u);
  EXPECT_EQ(q.non_manifold_vertices, 0u);
}

TEST(Analyze, NonFinitePointsAreCountedAndTheirTrianglesLeftOutOfTheShapeFigures) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  SurfaceMesh m;
  // an equilateral triangle 0-1-2, and two triangles sharing its edge 1-2 through a NaN / Inf point
  m.points = {{0, 0, 0}, {2, 0, 0}, {1, std::sqrt(3.0), 0}, {nan, 0, 0}, {1, inf, 0}, {nan, nan, nan}};
  m.triangles = {{0, 1, 2}, {2, 1, 3}, {1, 4, 2}, {3, 3, 4}};
  const auto q = analyze(m);
  EXPECT_EQ(q.nonfinite_points, 3u);  // point 5 is unreferenced, still counted
  EXPECT_EQ(q.nonfinite_triangles, 2u);
  EXPECT_EQ(q.repeated_index_triangles, 1u);  // a repeated index is degenerate whatever its points
  EXPECT_EQ(q.collinear_triangles, 0u);
  EXPECT_EQ(q.measured_triangles, 1u);
  EXPECT_NEAR(q.min_angle_deg, 60.0, 1e-9);
  EXPECT_NEAR(q.max_angle_deg, 60.0, 1e-9);
  EXPECT_NEAR(q.min_edge_length, 2.0, 1e-12);
  EXPECT_NEAR(q.max_edge_length, 2.0, 1e-12);
  EXPECT_NEAR(q.total_area, std::sqrt(3.0), 1e-12);
  EXPECT_EQ(q.min_angle_histogram.total(), 1u);
  EXPECT_EQ(q.non_manifold_edges, 1u);  // topology is by index: edge 1-2 has three triangles
  const std::string j = quality::to_json(q);
  EXPECT_NE(j.find("\"nonfinite_points\": 3"), std::string::npos) << j;
  EXPECT_NE(j.find("\"nonfinite_triangles\": 2"), std::string::npos) << j;
  EXPECT_EQ(j.find("inf"), std::string::npos) << j;
  const std::string t = quality::to_text(q, "m");
  EXPECT_NE(t.find("NON-FINITE POINTS 3"), std::string::npos) << t;
  EXPECT_EQ(t.find(" inf "), std::string::npos) << t;
  EXPECT_EQ(t.find("-inf"), std::string::npos) << t;
  EXPECT_NE(t.find("min 60.000 deg"), std::string::npos) << t;

  // only non-finite triangles: nothing measured, the shape figures stay 0 (never inf / -inf)
  m.triangles = {{2, 1, 3}};
  const auto e = analyze(m);
  EXPECT_EQ(e.measured_triangles, 0u);
  EXPECT_EQ(e.nonfinite_triangles, 1u);
  EXPECT_EQ(e.min_angle_deg, 0.0);
  EXPECT_EQ(e.max_angle_deg, 0.0);
  EXPECT_EQ(e.min_edge_length, 0.0);

  // a finite mesh says nothing about non-finite points
  EXPECT_EQ(quality::to_text(analyze(testmesh::cube())).find("NON-FINITE"), std::string::npos);
}
