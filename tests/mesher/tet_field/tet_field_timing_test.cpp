// Figures, not limits: build time of unstructured_iso_field on the shared Gmsh meshes
// (../shared/data/meshes/gmsh or $SNAPMC_SHARED_DATA/meshes/gmsh, skipped when missing) and locate() throughput from near and far
// hints and without one. Printed; the assertions only check the answers.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>

#include <snapmc/formats/unstructured_io.hpp>
#include <snapmc/mesher/iso_field.hpp>

#include "sliver_meshes.hpp"

using namespace snapmc;

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

void measure(const std::string& what, const UnstructuredGrid& g) {
  double best = 1e300;
  std::unique_ptr<mesher::IsoField> F;
  for (int r = 0; r < 5; ++r) {
    const auto t0 = Clock::now();
    F = mesher::unstructured_iso_field(g, "radius", 0.3);
    best = std::min(best, since(t0));
  }
  // Queries: a random point of a random tet; hints: a neighbour of it (the pass's case), a
  // random tet (far), none.
  std::mt19937_64 rng(1);
  std::vector<std::int64_t> tets;
  for (std::size_t c = 0; c < g.num_cells(); ++c)
    if (g.cell_types[c] == cells::kVtkTetra) tets.push_back(static_cast<std::int64_t>(c));
  const std::size_t Q = 200000;
  std::vector<Point3> pts(Q);
  std::vector<std::int64_t> near(Q), far(Q), none(Q, -1);
  std::vector<std::int64_t> nb;
  for (std::size_t i = 0; i < Q; ++i) {
    const auto c = tets[std::uniform_int_distribution<std::size_t>(0, tets.size() - 1)(rng)];
    std::exponential_distribution<double> e(1.0);
    double w[4], s = 0;
    for (double& x : w) s += (x = e(rng));
    pts[i] = {0, 0, 0};
    for (int k = 0; k < 4; ++k)
      for (int d = 0; d < 3; ++d)
        pts[i][d] += w[k] / s * g.points[static_cast<std::size_t>(g.connectivity[g.offsets[c] + k])][d];
    F->neighbours(c, nb);
    near[i] = nb.empty() ? c : nb[std::uniform_int_distribution<std::size_t>(0, nb.size() - 1)(rng)];
    far[i] = tets[std::uniform_int_distribution<std::size_t>(0, tets.size() - 1)(rng)];
  }
  std::printf("  %-28s %zu cells (%zu tets), %zu points: build %.2f ms\n", what.c_str(), g.num_cells(), tets.size(),
              g.num_points(), best * 1e3);
  for (const auto& [label, hints] : {std::pair<const char*, const std::vector<std::int64_t>*>{"neighbour hint", &near},
                                     {"random hint", &far},
                                     {"no hint (buckets)", &none}}) {
    std::size_t found = 0;
    const auto t0 = Clock::now();
    for (std::size_t i = 0; i < Q; ++i) {
      const auto l = F->locate(pts[i], (*hints)[i]);
      found += l >= 0 && F->contains(l, pts[i]) ? 1 : 0;
    }
    const double s = since(t0);
    std::printf("    locate, %-18s %6.1f M/s  (%.0f ns each)\n", label, static_cast<double>(Q) / s * 1e-6,
                s / static_cast<double>(Q) * 1e9);
    EXPECT_EQ(found, Q) << label;
  }
}

TEST(TetFieldTiming, SharedGmshMeshesAndASliverMesh) {
  for (const char* m : {"sphere.vtu", "box.vtu"}) {
    const char* env = std::getenv("SNAPMC_SHARED_DATA");  // a worktree's ../shared may not exist
    const auto path = std::filesystem::path(env ? env : SNAPMC_SHARED_DATA) / "meshes" / "gmsh" / m;
    if (!std::filesystem::exists(path)) {
      std::printf("  missing %s\n", path.c_str());
      continue;
    }
    measure(std::string("gmsh/") + m, formats::read_unstructured(path));
  }
  test_meshes::SliverOptions o;
  o.n = 24;
  o.domain = test_meshes::Domain::LShape;
  measure("sliver L n=24", test_meshes::sliver_mesh(o));
}

}  // namespace
