#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

#include <snapmc/quality/distance.hpp>

#include "test_meshes.hpp"

using namespace snapmc;
using quality::directed_distance;

TEST(Distance, ParallelPlanes) {
  const auto a = testmesh::plane(1, 1, 0.0, 10);
  const auto b = testmesh::plane(1, 1, 0.25, 7);
  const auto d = directed_distance(a, b);
  EXPECT_NEAR(d.hausdorff, 0.25, 1e-12);
  EXPECT_NEAR(d.mean, 0.25, 1e-12);
  EXPECT_NEAR(d.rms, 0.25, 1e-12);
  EXPECT_EQ(d.face_samples, 10u * a.triangles.size());
  EXPECT_GT(d.total_samples, d.face_samples);

  quality::DistanceOptions opt;
  opt.length_unit = 0.5;
  opt.samples = 1234;
  const auto e = directed_distance(a, b, opt);
  EXPECT_NEAR(e.hausdorff, 0.5, 1e-12);
  EXPECT_EQ(e.face_samples, 1234u);
}

TEST(Distance, LargerPlaneOverhang) {
  // From a 2x1 plane to a 1x1 plane 0.1 above: the far corner (2,0,0) is at distance
  // sqrt(1 + 0.01) from the closest point (1,0,0.1); the mean is between 0.1 and that.
  const auto a = testmesh::plane(2, 1, 0.0, 8);
  const auto b = testmesh::plane(1, 1, 0.1, 8);
  quality::DistanceOptions opt;
  opt.samples = 200000;
  const auto d = directed_distance(a, b, opt);
  EXPECT_NEAR(d.hausdorff, std::sqrt(1.01), 1e-12);
  EXPECT_GT(d.mean, 0.1);
  EXPECT_LT(d.mean, d.hausdorff);
  EXPECT_GE(d.rms, d.mean);
  // exact mean: half the area at 0.1, the other half at sqrt(x^2+0.01), x in [0,1] uniformly
  const double tail = 0.5 * (std::sqrt(1.01) + 0.01 * std::asinh(10.0));  // ∫0^1 sqrt(x²+c²) dx
  EXPECT_NEAR(d.mean, 0.5 * 0.1 + 0.5 * tail, 5e-4);
}

TEST(Distance, SphereVsFinerSphere) {
  const auto coarse = testmesh::sphere(1.0, 2);
  const auto fine = testmesh::sphere(1.0, 5);
  // The coarse mesh lies inside the unit sphere; the fine mesh is within 1 - cos(small) of it.
  const auto d = directed_distance(coarse, fine);
  // the coarse faces' centres are inside the sphere by about 1 - r_in; bound it generously
  double min_inradius = 1.0;
  for (const auto& t : coarse.triangles) {
    const auto& a = coarse.points[t[0]];
    const auto& b = coarse.points[t[1]];
    const auto& c = coarse.points[t[2]];
    const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
    const double ln = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    min_inradius = std::min(min_inradius, (n[0] * a[0] + n[1] * a[1] + n[2] * a[2]) / ln);
  }
  EXPECT_GT(d.hausdorff, 0.5 * (1.0 - min_inradius));
  EXPECT_LT(d.hausdorff, 1.0 - min_inradius + 1e-3);
  EXPECT_GT(d.mean, 0.0);
  EXPECT_LT(d.mean, d.hausdorff);
  // the other way round, the fine vertices are outside the coarse mesh by at most the same gap
  const auto e = directed_distance(fine, coarse);
  EXPECT_LT(e.hausdorff, 1.0 - min_inradius + 1e-3);
  // a mesh against itself: zero
  const auto z = directed_distance(fine, fine);
  EXPECT_LT(z.hausdorff, 1e-12);
}

TEST(Distance, BadInput) {
  SurfaceMesh empty;
  EXPECT_THROW((void)directed_distance(testmesh::square(), empty), std::invalid_argument);
  auto bad = testmesh::square();
  bad.triangles.push_back({0, 1, 7});
  EXPECT_THROW((void)directed_distance(bad, testmesh::square()), std::invalid_argument);
  quality::DistanceOptions opt;
  opt.length_unit = -1;
  EXPECT_THROW((void)directed_distance(testmesh::square(), testmesh::square(), opt), std::invalid_argument);
  // an empty source has no samples
  const auto d = directed_distance(empty, testmesh::square());
  EXPECT_EQ(d.total_samples, 0u);
}

TEST(Distance, FineSphereToCoarserSphere) {
  const auto a = testmesh::sphere(1.0, 6);
  const auto b = testmesh::sphere(1.0, 5);
  const auto d = directed_distance(a, b, quality::DistanceOptions{});
  EXPECT_GT(d.total_samples, a.triangles.size());
  EXPECT_LT(d.hausdorff, 2e-3);
  EXPECT_LE(d.mean, d.rms);
  EXPECT_LE(d.rms, d.hausdorff);
}
