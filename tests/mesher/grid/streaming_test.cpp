// Streamed (slab by slab) meshing equals mesh_grid on the whole volume: the same vertices with the
// same bits in the same order, the same triangles, the same normals and counts, for every slab
// size (1, sizes that do not divide the grid, the whole grid), value type, snap, duplicates policy
// and boundary setting; and slabs split as MPI splits them join to the same mesh.

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <stdexcept>

#include <snapmc/core/streams.hpp>
#include <snapmc/mesher/slabs.hpp>
#include <snapmc/mesher/streaming.hpp>

#include "grid_test_util.hpp"

namespace {

using namespace snapmc;
using namespace snapmc::mesher;
using gridtest::random_level_volume;
using gridtest::smooth_volume;
using gridtest::ternary_table;

/// A PlaneSource over a volume in memory that checks the forward-only contract.
class MemorySource final : public PlaneSource {
 public:
  explicit MemorySource(const Volume& v) : v_(v) {
    info_.dims = v.dims;
    info_.spacing = v.spacing;
    info_.origin = v.origin;
    info_.type = v.type();
  }
  const VolumeInfo& info() const override { return info_; }
  void read_planes(std::int64_t k0, std::int64_t k1, std::span<std::byte> dst) override {
    if (k0 < last_ || k1 < k0 || k1 > info_.dims[2]) throw std::logic_error("read_planes out of order");
    ASSERT_EQ(static_cast<std::int64_t>(dst.size()), (k1 - k0) * info_.plane_bytes());
    std::visit([&](const auto& a) { std::memcpy(dst.data(), a.data() + k0 * info_.plane_points(), dst.size()); }, v_.values);
    planes_read += k1 - k0;
    last_ = k1;
  }
  std::int64_t planes_read = 0;

 private:
  const Volume& v_;
  VolumeInfo info_;
  std::int64_t last_ = 0;
};

/// A SurfaceSink that assembles the mesh and checks ids arrive in order.
class MeshSink final : public SurfaceSink {
 public:
  void vertices(std::span<const Point3> p, std::span<const std::array<float, 3>> n) override {
    mesh.points.insert(mesh.points.end(), p.begin(), p.end());
    mesh.normals.insert(mesh.normals.end(), n.begin(), n.end());
  }
  void triangles(const SurfaceMesh& piece, std::span<const std::uint32_t> ids) override {
    ASSERT_EQ(ids.size(), piece.points.size());
    for (const auto& t : piece.triangles) {
      std::array<std::uint32_t, 3> g{};
      for (int c = 0; c < 3; ++c) {
        g[c] = ids[t[c]];
        ASSERT_LT(g[c], mesh.points.size()) << "a triangle before its vertex";
        ASSERT_EQ(std::memcmp(&mesh.points[g[c]], &piece.points[t[c]], sizeof(Point3)), 0) << "piece point != output point";
      }
      mesh.triangles.push_back(g);
    }
  }
  SurfaceMesh mesh;
};

void expect_same(const SurfaceMesh& a, const SurfaceMesh& b, const std::string& what) {
  ASSERT_EQ(a.points.size(), b.points.size()) << what;
  ASSERT_EQ(a.triangles, b.triangles) << what;
  ASSERT_EQ(a.normals.size(), b.normals.size()) << what;
  if (!a.points.empty()) {
    EXPECT_EQ(std::memcmp(a.points.data(), b.points.data(), a.points.size() * sizeof(Point3)), 0) << what;
  }
  if (!a.normals.empty()) {
    EXPECT_EQ(std::memcmp(a.normals.data(), b.normals.data(), a.normals.size() * sizeof(a.normals[0])), 0) << what;
  }
}

void expect_same_counts(const GridMeshStats& a, const GridMeshStats& b, const std::string& what) {
  EXPECT_EQ(a.triangles, b.triangles) << what;
  EXPECT_EQ(a.vertices, b.vertices) << what;
  EXPECT_EQ(a.snapped_vertices, b.snapped_vertices) << what;
  EXPECT_EQ(a.skipped_nonfinite_cells, b.skipped_nonfinite_cells) << what;
  EXPECT_EQ(a.duplicate_pairs, b.duplicate_pairs) << what;
  EXPECT_EQ(a.boundary_triangles, b.boundary_triangles) << what;
}

/// Streams `v` at every slab size from 1 to the whole grid and compares with mesh_grid.
void check_streamed(const Volume& v, const GridMeshOptions& o, const std::string& what) {
  GridMeshStats ref_st;
  const SurfaceMesh ref = mesh_grid(v, o, &ref_st);
  for (std::int64_t cells = 1; cells <= std::max<std::int64_t>(1, v.dims[2]); ++cells) {
    MemorySource src(v);
    MeshSink sink;
    StreamOptions so;
    so.slab_cells = cells;
    StreamStats ss;
    const GridMeshStats st = mesh_grid_streamed(src, o, so, sink, &ss);
    const std::string w = what + " slab " + std::to_string(cells);
    expect_same(sink.mesh, ref, w);
    expect_same_counts(st, ref_st, w);
    EXPECT_EQ(src.planes_read, v.dims[2]) << w << ": every plane read once";
    if (::testing::Test::HasFailure()) return;
  }
}

GridMeshOptions options(double iso, double snap) {
  GridMeshOptions o;
  o.table = &ternary_table();
  o.isovalue = iso;
  o.snap = snap;
  return o;
}

std::array<std::int64_t, 3> dims_of(std::mt19937& rng, int lo, int hi) {
  std::uniform_int_distribution<int> d(lo, hi);
  return {d(rng), d(rng), d(rng)};
}

TEST(Streaming, EqualsInMemoryOnTieHeavyVolumes) {
  using Dup = GridMeshOptions::Duplicates;
  for (std::uint32_t s = 0; s < 12; ++s) {
    std::mt19937 rng(900 + s);
    Volume v = random_level_volume<std::uint8_t>(rng, dims_of(rng, 2, 9), {0, 1, 2, 3});
    v.spacing = {0.7, 1.1, 0.3};
    v.origin = {0.25, -2.0, 5.0};
    for (double snap : {0.0, 0.3, 0.5})
      for (Dup dup : {Dup::KeepBoth, Dup::KeepOne, Dup::DropBoth})
        for (bool normals : {false, true})
          for (bool boundary : {true, false}) {
            auto o = options(1.0 + (s % 2) * 0.5, snap);
            o.duplicates = dup;
            o.normals = normals;
            o.boundary_triangles = boundary;
            check_streamed(v, o, "seed " + std::to_string(s) + " snap " + std::to_string(snap) + " dup " +
                                     std::to_string(static_cast<int>(dup)) + " normals " + std::to_string(normals) +
                                     " boundary " + std::to_string(boundary));
            if (HasFailure()) return;
          }
  }
}

TEST(Streaming, EqualsInMemoryForEveryValueTypeAndNonFiniteValues) {
  for (std::uint32_t s = 0; s < 6; ++s) {
    std::mt19937 rng(950 + s);
    const auto d = dims_of(rng, 3, 10);
    auto o = options(1.0, 0.3);
    o.normals = s % 2 == 0;
    check_streamed(random_level_volume<std::int16_t>(rng, d, {-1, 0, 1, 2}), o, "int16");
    check_streamed(random_level_volume<std::uint16_t>(rng, d, {0, 1, 2}), o, "uint16");
    check_streamed(random_level_volume<std::int64_t>(rng, d, {0, 1, 2}), o, "int64");
    Volume f = random_level_volume<float>(rng, d, {0.0, 0.5, 1.0, 1.5, 2.0});
    auto& fv = std::get<std::vector<float>>(f.values);
    for (std::size_t i = 0; i < fv.size(); i += 7) fv[i] = std::numeric_limits<float>::quiet_NaN();
    check_streamed(f, o, "float32 with NaN");
    Volume sm = smooth_volume(rng, d, 4);
    check_streamed(sm, options(0.4, 0.3), "smooth float64");
  }
}

TEST(Streaming, SeamThroughAFlatEqualsPlaneAndSnappedVertices) {
  // a plane of '=' values at z = 3 and, above it, crossings close to every other vertex, which
  // snap: every slab size puts a seam through both
  Volume v;
  v.dims = {6, 5, 8};
  std::vector<float> vals;
  for (std::int64_t k = 0; k < v.dims[2]; ++k)
    for (std::int64_t j = 0; j < v.dims[1]; ++j)
      for (std::int64_t i = 0; i < v.dims[0]; ++i)
        vals.push_back(k == 3   ? 1.0f   // the flat '=' plane
                       : k < 3  ? 0.5f   // strict '-' below it
                       : (i + j + k) % 2 ? 0.97f : 1.6f);  // a checkerboard whose crossings snap to the 0.97s
  v.values = vals;
  for (double snap : {0.0, 0.2, 0.5})
    for (auto dup : {GridMeshOptions::Duplicates::KeepBoth, GridMeshOptions::Duplicates::KeepOne,
                     GridMeshOptions::Duplicates::DropBoth}) {
      auto o = options(1.0, snap);
      o.duplicates = dup;
      o.normals = true;
      check_streamed(v, o, "flat plane snap " + std::to_string(snap));
      GridMeshStats st;
      (void)mesh_grid(v, o, &st);
      if (snap == 0.2) {
        EXPECT_GT(st.snapped_vertices, 0u);
      }
    }
}

/// What the MPI mesher does with the parts' meshes, done here in one process: join each part
/// with the seam of the one below, number owned vertices by an exclusive scan, map triangles.
SurfaceMesh join_parts(std::vector<SlabMesh>& m, const std::array<std::int64_t, 3>& dims) {
  std::vector<std::vector<std::uint32_t>> in_next(m.size());
  for (std::size_t p = 1; p < m.size(); ++p) in_next[p - 1] = join_seam(seam_above(m[p - 1]), m[p], dims);
  SurfaceMesh joined;
  std::vector<std::uint64_t> base(m.size() + 1, 0);
  for (std::size_t p = 0; p < m.size(); ++p) {
    const std::size_t owned = p + 1 == m.size() ? m[p].keys.size() : m[p].seam_above;
    base[p + 1] = base[p] + owned;
    joined.points.insert(joined.points.end(), m[p].mesh.points.begin(), m[p].mesh.points.begin() + static_cast<std::ptrdiff_t>(owned));
    joined.normals.insert(joined.normals.end(), m[p].mesh.normals.begin(),
                          m[p].mesh.normals.begin() + static_cast<std::ptrdiff_t>(m[p].mesh.normals.empty() ? 0 : owned));
  }
  for (std::size_t p = 0; p < m.size(); ++p)
    for (auto t : m[p].mesh.triangles) {
      for (auto& x : t) {
        // a vertex past seam_above is the next part's
        const bool mine = p + 1 == m.size() || x < m[p].seam_above;
        x = static_cast<std::uint32_t>(mine ? base[p] + x : base[p + 1] + in_next[p][x - m[p].seam_above]);
      }
      joined.triangles.push_back(t);
    }
  return joined;
}

TEST(Streaming, SlabsSplitAsMpiSplitsJoinToTheWholeMesh) {
  for (std::uint32_t s = 0; s < 8; ++s) {
    std::mt19937 rng(990 + s);
    Volume v = random_level_volume<std::uint8_t>(rng, dims_of(rng, 2, 9), {0, 1, 2});
    const auto o = options(1.0, 0.3);
    const SurfaceMesh ref = mesh_grid(v, o);
    VolumeInfo info{v.dims, v.spacing, v.origin, v.type(), {}};
    const auto& bytes = std::get<std::vector<std::uint8_t>>(v.values);
    for (int parts : {1, 2, 3, 4, 7}) {
      const auto slabs = split_slabs(v.dims[2], parts);
      ASSERT_EQ(slabs.size(), static_cast<std::size_t>(parts));
      std::vector<SlabMesh> m;
      for (const auto& r : slabs)
        m.push_back(mesh_slab(info, r,
                              std::as_bytes(std::span(bytes.data() + r.p0 * info.plane_points(),
                                                      static_cast<std::size_t>((r.p1 - r.p0) * info.plane_points()))),
                              o));
      expect_same(join_parts(m, v.dims), ref, "parts " + std::to_string(parts));
    }
  }
}

TEST(Streaming, CellRangesStreamedInSubSlabsJoinToTheWholeMesh) {
  // each MPI process's way: stream its range of split_slabs in sub-slabs, its first and last
  // plane's vertices handed over as its own (found by key), then the seams joined
  for (std::uint32_t s = 0; s < 6; ++s) {
    std::mt19937 rng(1200 + s);
    Volume v = random_level_volume<std::uint8_t>(rng, dims_of(rng, 3, 12), {0, 1, 2, 3});
    auto o = options(1.5, 0.3);
    o.normals = s % 2 == 1;
    const SurfaceMesh ref = mesh_grid(v, o);
    for (int parts : {1, 2, 3, 7})
      for (std::int64_t sub : {1, 2, 5}) {
        std::vector<SlabMesh> m;
        for (const auto& r : split_slabs(v.dims[2], parts)) {
          MemorySource src(v);
          MeshSink sink;
          SlabMesh part;
          StreamOptions so;
          so.slab_cells = sub;
          so.first_cell_plane = r.c0;
          so.end_cell_plane = r.c1;
          so.vertex_keys = [&](std::span<const std::uint64_t> k) { part.keys.insert(part.keys.end(), k.begin(), k.end()); };
          (void)mesh_grid_streamed(src, o, so, sink, nullptr);
          ASSERT_EQ(part.keys.size(), sink.mesh.points.size());
          part.mesh = std::move(sink.mesh);
          const auto z = [&](std::uint64_t key) { return key_plane(key, v.dims); };
          if (r.c0 > 0)
            while (part.seam_below < part.keys.size() && z(part.keys[part.seam_below]) == r.c0) ++part.seam_below;
          part.seam_above = part.keys.size();
          if (r.c1 < v.dims[2] - 1)
            while (part.seam_above > part.seam_below && z(part.keys[part.seam_above - 1]) == r.c1) --part.seam_above;
          m.push_back(std::move(part));
        }
        expect_same(join_parts(m, v.dims), ref, "parts " + std::to_string(parts) + " sub-slabs " + std::to_string(sub));
        if (HasFailure()) return;
      }
  }
}

TEST(Streaming, PlansCoverTheGridOnce) {
  for (std::int64_t nz : {0, 1, 2, 3, 10, 17})
    for (std::int64_t cells : {1, 2, 3, 5, 100}) {
      const auto p = plan_slabs(nz, cells);
      ASSERT_FALSE(p.empty());
      EXPECT_EQ(p.front().c0, 0);
      EXPECT_EQ(p.back().c1, std::max<std::int64_t>(nz - 1, 0));
      for (std::size_t i = 0; i < p.size(); ++i) {
        EXPECT_LE(p[i].c1 - p[i].c0, cells);
        EXPECT_EQ(p[i].p0, std::max<std::int64_t>(0, p[i].c0 - kSlabGhost));
        EXPECT_EQ(p[i].p1, std::min<std::int64_t>(nz, p[i].c1 + 1 + kSlabGhost));
        if (i > 0) {
          EXPECT_EQ(p[i].c0, p[i - 1].c1);
        }
      }
    }
  EXPECT_THROW((void)plan_slabs(10, 0), std::invalid_argument);
  const auto s = split_slabs(4, 7);  // 3 cell planes, 7 parts: 3 of one plane, 4 empty at the end
  for (int i = 0; i < 7; ++i) EXPECT_EQ(s[static_cast<std::size_t>(i)].c1 - s[static_cast<std::size_t>(i)].c0, i < 3 ? 1 : 0);
}

TEST(Streaming, RefusesWhatNeedsTheWholeGridAndSizesSlabsByBudget) {
  std::mt19937 rng(5);
  Volume v = random_level_volume<std::uint8_t>(rng, {5, 5, 5}, {0, 1, 2});
  MemorySource src(v);
  MeshSink sink;
  auto o = options(1.0, 0.3);
  o.keep_components = true;
  EXPECT_THROW((void)mesh_grid_streamed(src, o, {}, sink), std::invalid_argument);
  VolumeInfo big;
  big.dims = {2048, 2048, 1024};
  const std::int64_t c = slab_cells_for(big, std::int64_t{256} << 20);
  EXPECT_LE(slab_bytes(big, c), std::int64_t{256} << 20);
  EXPECT_GT(slab_bytes(big, c + 1), std::int64_t{256} << 20);
  EXPECT_EQ(slab_cells_for(big, 1), 1);  // at least one cell plane whatever the budget
}

}  // namespace
