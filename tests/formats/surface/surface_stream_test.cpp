// Surfaces written in pieces must be write_surface's file byte for byte: through
// StreamedSurfaceWriter (random runs of vertices and piece-local triangles) and through the
// encoders into buffers concatenated the way MPI ranks will write them. Also: nothing is left
// behind without finish(), an existing target survives failures, bad input is rejected.

#include <algorithm>
#include <iterator>
#include <limits>
#include <numeric>
#include <random>
#include <stdexcept>

#include <csignal>
#include <sys/resource.h>

#include <snapmc/formats/surface_stream.hpp>

#include "surface_test_util.hpp"

namespace snapmc::formats::test {
namespace {

using Normal = std::array<float, 3>;

std::string file_bytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// Coordinates that stress shortest round-trip printing, -0.0 and denormals.
double awkward(std::mt19937_64& rng) {
  static constexpr double pool[] = {0.0, -0.0, 1.0 / 3.0, 1e-300, -1e-300, 5e-324, 1e308, -2.5, 0.1, 123456789.0};
  std::uniform_int_distribution<int> pick(0, 12);
  const int k = pick(rng);
  if (k < 10) return pool[k];
  return std::uniform_real_distribution<double>(-1e3, 1e3)(rng) * (k == 12 ? 1e-7 : 1.0);
}

/// A random mesh: duplicate points, awkward coordinates, any index pattern (degenerate triangles too).
SurfaceMesh random_mesh(std::mt19937_64& rng, bool normals, std::size_t max_points, std::size_t max_triangles) {
  SurfaceMesh m;
  const std::size_t np = std::uniform_int_distribution<std::size_t>(0, max_points)(rng);
  for (std::size_t i = 0; i < np; ++i) {
    if (i > 0 && rng() % 5 == 0) {
      m.points.push_back(m.points[rng() % i]);  // duplicate point
    } else {
      m.points.push_back({awkward(rng), awkward(rng), awkward(rng)});
    }
    if (normals)
      m.normals.push_back({static_cast<float>(awkward(rng)), -0.0f, std::uniform_real_distribution<float>(-1, 1)(rng)});
  }
  const std::size_t nt = np == 0 ? 0 : std::uniform_int_distribution<std::size_t>(0, max_triangles)(rng);
  for (std::size_t t = 0; t < nt; ++t)
    m.triangles.push_back({static_cast<std::uint32_t>(rng() % np), static_cast<std::uint32_t>(rng() % np),
                           static_cast<std::uint32_t>(rng() % np)});
  return m;
}

/// Triangles [t0, t1) of `mesh` as a piece: the points they use plus a few unused ones (output
/// ids below `arrived`), in shuffled order, some ids twice; the triangles index the piece.
struct Piece {
  SurfaceMesh mesh;
  std::vector<std::uint32_t> ids;
};
Piece make_piece(const SurfaceMesh& mesh, std::size_t t0, std::size_t t1, std::size_t arrived, std::mt19937_64& rng) {
  Piece p;
  for (std::size_t t = t0; t < t1; ++t) p.ids.insert(p.ids.end(), mesh.triangles[t].begin(), mesh.triangles[t].end());
  for (int k = 0; k < 3 && arrived > 0; ++k) p.ids.push_back(static_cast<std::uint32_t>(rng() % arrived));
  std::sort(p.ids.begin(), p.ids.end());
  p.ids.erase(std::unique(p.ids.begin(), p.ids.end()), p.ids.end());
  if (!p.ids.empty() && rng() % 2) p.ids.push_back(p.ids[rng() % p.ids.size()]);  // one id as two piece points
  std::shuffle(p.ids.begin(), p.ids.end(), rng);
  for (const std::uint32_t id : p.ids) p.mesh.points.push_back(mesh.points[id]);
  // Any piece point with a corner's id will do: pick one at random among (id, slot) pairs.
  std::vector<std::pair<std::uint32_t, std::uint32_t>> slots;
  for (std::size_t i = 0; i < p.ids.size(); ++i) slots.emplace_back(p.ids[i], static_cast<std::uint32_t>(i));
  std::sort(slots.begin(), slots.end());
  for (std::size_t t = t0; t < t1; ++t) {
    std::array<std::uint32_t, 3> local{};
    for (std::size_t k = 0; k < 3; ++k) {
      const std::uint32_t id = mesh.triangles[t][k];
      const auto lo = std::lower_bound(slots.begin(), slots.end(), std::pair<std::uint32_t, std::uint32_t>{id, 0});
      const auto hi = std::lower_bound(lo, slots.end(), std::pair<std::uint32_t, std::uint32_t>{id + 1, 0});
      local[k] = (lo + static_cast<std::ptrdiff_t>(rng() % static_cast<std::size_t>(hi - lo)))->second;
    }
    p.mesh.triangles.push_back(local);
  }
  return p;
}

/// Random run lengths summing to n, empty runs included.
std::vector<std::size_t> random_runs(std::size_t n, std::mt19937_64& rng) {
  std::vector<std::size_t> runs;
  while (n > 0 || rng() % 3 == 0) {
    const std::size_t r = std::min(n, std::uniform_int_distribution<std::size_t>(0, 1 + n / 2)(rng));
    runs.push_back(r);
    n -= r;
    if (n == 0 && rng() % 2) break;
  }
  return runs;
}

/// Streams `mesh` into `w`: vertex and triangle runs interleaved at random, each triangle after
/// the vertices it uses.
void stream_mesh(SurfaceSink& w, const SurfaceMesh& mesh, std::mt19937_64& rng) {
  const std::span<const Point3> points(mesh.points);
  const std::span<const Normal> normals(mesh.normals);
  std::size_t sent = 0;
  std::size_t t = 0;
  for (const std::size_t run : random_runs(mesh.points.size(), rng)) {
    w.vertices(points.subspan(sent, run), normals.empty() ? normals : normals.subspan(sent, run));
    sent += run;
    // Then some of the triangles that have all their vertices now.
    std::size_t ready = t;
    while (ready < mesh.triangles.size() && *std::max_element(mesh.triangles[ready].begin(), mesh.triangles[ready].end()) < sent)
      ++ready;
    for (const std::size_t trun : random_runs(ready - t, rng)) {
      const Piece p = make_piece(mesh, t, t + trun, sent, rng);
      w.triangles(p.mesh, p.ids);
      t += trun;
    }
  }
  ASSERT_EQ(sent, mesh.points.size());
  for (const std::size_t trun : random_runs(mesh.triangles.size() - t, rng)) {
    const Piece p = make_piece(mesh, t, t + trun, sent, rng);
    w.triangles(p.mesh, p.ids);
    t += trun;
  }
}

/// What distributed ranks do: each encodes a contiguous share of the vertices (its own runs)
/// and of the triangles (piece-local) into its own buffers; the file is header + every rank's
/// vertex bytes + every rank's normal bytes + every rank's triangle bytes + footer.
std::string encode_as_ranks(const SurfaceEncoder& enc, const SurfaceMesh& mesh, std::size_t ranks, std::mt19937_64& rng) {
  auto cuts = [&](std::size_t n) {
    std::vector<std::size_t> c{0, n};
    for (std::size_t r = 1; r < ranks; ++r) c.push_back(n == 0 ? 0 : rng() % (n + 1));
    std::sort(c.begin(), c.end());
    return c;
  };
  const auto vc = cuts(mesh.points.size());
  const auto tc = cuts(mesh.triangles.size());
  std::vector<std::string> vbuf(ranks), nbuf(ranks), tbuf(ranks);
  const std::span<const Point3> points(mesh.points);
  const std::span<const Normal> normals(mesh.normals);
  for (std::size_t r = 0; r < ranks; ++r) {
    std::size_t at = vc[r];
    for (const std::size_t run : random_runs(vc[r + 1] - vc[r], rng)) {
      enc.vertices(vbuf[r], points.subspan(at, run), normals.empty() ? normals : normals.subspan(at, run));
      if (!normals.empty()) enc.normals(nbuf[r], normals.subspan(at, run));
      at += run;
    }
    at = tc[r];
    for (const std::size_t run : random_runs(tc[r + 1] - tc[r], rng)) {
      const Piece p = make_piece(mesh, at, at + run, mesh.points.size(), rng);
      enc.triangles(tbuf[r], p.mesh, p.ids);
      at += run;
    }
  }
  std::string file;
  enc.header(file, mesh.points.size(), mesh.triangles.size());
  for (const auto* bufs : {&vbuf, &nbuf, &tbuf})
    for (const std::string& b : *bufs) file += b;
  enc.footer(file);
  return file;
}

struct Case {
  const char* ext;
  bool ascii;
  bool normals;
};

void PrintTo(const Case& c, std::ostream* os) {
  *os << c.ext << (c.ascii ? " ascii" : " binary") << (c.normals ? " normals" : "");
}

class StreamIdentity : public ScratchDir, public ::testing::WithParamInterface<Case> {
 protected:
  /// write_surface's bytes for `mesh`, with the streamed and rank-encoded files compared to them.
  void check(const SurfaceMesh& mesh, std::mt19937_64& rng, const std::string& what) {
    const auto [ext, ascii, normals] = GetParam();
    const WriteOptions options{ascii};
    const auto ref_path = file(std::string("ref") + ext);
    const auto path = file(std::string("streamed") + ext);
    write_surface(ref_path, mesh, options);
    const std::string expected = file_bytes(ref_path);
    {
      StreamedSurfaceWriter w(path, options, normals);
      stream_mesh(w, mesh, rng);
      EXPECT_EQ(w.num_vertices(), mesh.points.size());
      EXPECT_EQ(w.num_triangles(), mesh.triangles.size());
      w.finish();
    }
    const std::string got = file_bytes(path);
    ASSERT_EQ(got.size(), expected.size()) << what;
    ASSERT_TRUE(got == expected) << what << ": streamed bytes differ at "
                                 << std::mismatch(got.begin(), got.end(), expected.begin()).first - got.begin();
    const auto enc = SurfaceEncoder::make(surface_format_from_path(path), options, normals);
    const std::string ranked = encode_as_ranks(*enc, mesh, 1 + rng() % 4, rng);
    ASSERT_TRUE(ranked == expected) << what << ": rank-encoded bytes differ";
    // Nothing but the two files: every temporary is gone.
    EXPECT_EQ(entries().size(), 2u) << what;
  }
};

TEST_P(StreamIdentity, RandomMeshesInRandomRuns) {
  std::mt19937_64 rng(20261218);
  for (int round = 0; round < 150; ++round) {
    const SurfaceMesh mesh = random_mesh(rng, GetParam().normals, round < 50 ? 4 : 60, round < 50 ? 3 : 90);
    check(mesh, rng, "round " + std::to_string(round));
    if (HasFatalFailure()) return;
  }
}

TEST_P(StreamIdentity, EdgeCases) {
  std::mt19937_64 rng(7);
  const bool normals = GetParam().normals;
  check(SurfaceMesh{}, rng, "empty mesh");
  SurfaceMesh m = sample_mesh(normals);
  m.triangles.clear();
  check(m, rng, "no triangles");
  m = sample_mesh(normals);
  m.triangles.resize(1);
  check(m, rng, "single triangle");
  check(sample_mesh(normals), rng, "sample mesh");
}

// Big enough that every spill and the output buffer are flushed several times (4 MiB each).
TEST_P(StreamIdentity, MeshBiggerThanTheBuffers) {
  std::mt19937_64 rng(3);
  check(grid_mesh(520, GetParam().normals), rng, "grid 520");
}

INSTANTIATE_TEST_SUITE_P(Formats, StreamIdentity,
                         ::testing::Values(Case{".ply", false, false}, Case{".ply", false, true}, Case{".ply", true, false},
                                           Case{".ply", true, true}, Case{".stl", false, false}, Case{".stl", false, true},
                                           Case{".stl", true, false}, Case{".stl", true, true}, Case{".off", false, false},
                                           Case{".off", false, true}, Case{".obj", false, false},
                                           Case{".obj", false, true}),
                         [](const ::testing::TestParamInfo<Case>& p) {
                           return std::string(p.param.ext + 1) + (p.param.ascii ? "_ascii" : "_binary") +
                                  (p.param.normals ? "_normals" : "");
                         });

// ---- the header decides from the totals ------------------------------------------------------

TEST(SurfaceEncoderHeader, PlyIndicesAreIntUpTo2To31Minus1ThenUint) {
  const auto enc = SurfaceEncoder::make(SurfaceFormat::Ply, WriteOptions{}, false);
  std::string small, big;
  enc->header(small, 0x7fffffffu, 1);
  enc->header(big, 0x80000000u, 1);
  EXPECT_NE(small.find("property list uchar int vertex_indices"), std::string::npos) << small;
  EXPECT_NE(big.find("property list uchar uint vertex_indices"), std::string::npos) << big;
}

TEST(SurfaceEncoderHeader, BinaryStlHoldsAtMost2To32Minus1Triangles) {
  std::string out;
  const auto binary = SurfaceEncoder::make(SurfaceFormat::Stl, WriteOptions{false});
  EXPECT_NO_THROW(binary->header(out, 0, 0xffffffffu));
  EXPECT_TRUE(throws_format_error([&] { binary->header(out, 0, 0x100000000u); }, {"2^32-1"}));
  const auto ascii = SurfaceEncoder::make(SurfaceFormat::Stl, WriteOptions{true});
  EXPECT_NO_THROW(ascii->header(out, 0, 0x100000000u));
}

TEST(SurfaceEncoderHeader, MoreThan2To32Minus1VerticesAreRefused) {
  for (const SurfaceFormat f : {SurfaceFormat::Ply, SurfaceFormat::Off, SurfaceFormat::Obj, SurfaceFormat::Stl}) {
    std::string out;
    EXPECT_TRUE(throws_format_error([&] { SurfaceEncoder::make(f, WriteOptions{})->header(out, 0x100000000u, 0); },
                                    {"2^32-1"}));
  }
}

TEST(SurfaceEncoder, VtpCannotBeStreamed) {
  EXPECT_TRUE(throws_format_error([] { (void)SurfaceEncoder::make(SurfaceFormat::Vtp, WriteOptions{}); },
                                  {"VTP", ".ply"}));
}

TEST(SurfaceEncoder, ReportsWhatItStores) {
  EXPECT_FALSE(SurfaceEncoder::make(SurfaceFormat::Stl, WriteOptions{})->stores_vertices());
  EXPECT_TRUE(SurfaceEncoder::make(SurfaceFormat::Ply, WriteOptions{})->stores_vertices());
  EXPECT_TRUE(SurfaceEncoder::make(SurfaceFormat::Obj, WriteOptions{}, true)->separate_normals());
  EXPECT_FALSE(SurfaceEncoder::make(SurfaceFormat::Obj, WriteOptions{}, false)->separate_normals());
  EXPECT_FALSE(SurfaceEncoder::make(SurfaceFormat::Ply, WriteOptions{}, true)->separate_normals());
}

TEST(SurfaceEncoder, RejectsBadRuns) {
  const auto enc = SurfaceEncoder::make(SurfaceFormat::Ply, WriteOptions{}, true);
  const SurfaceMesh m = sample_mesh(true);
  std::string out;
  EXPECT_THROW(enc->vertices(out, m.points, {}), std::invalid_argument);
  EXPECT_THROW(enc->vertices(out, m.points, std::span<const Normal>(m.normals).first(2)), std::invalid_argument);
  const std::vector<std::uint32_t> ids{0, 1, 2, 3, 4};
  EXPECT_THROW(enc->triangles(out, m, std::span<const std::uint32_t>(ids).first(4)), std::invalid_argument);
  SurfaceMesh bad = m;
  bad.triangles.push_back({0, 1, 5});
  EXPECT_THROW(enc->triangles(out, bad, ids), std::invalid_argument);
  SurfaceMesh no_points;
  no_points.triangles.push_back({0, 0, 0});
  EXPECT_THROW(enc->triangles(out, no_points, {}), std::invalid_argument);
  EXPECT_TRUE(out.empty());
}

// ---- the writer's guarantees -----------------------------------------------------------------

class StreamedWriter : public ScratchDir {
 protected:
  static void send_sample(StreamedSurfaceWriter& w, bool normals) {
    const SurfaceMesh m = sample_mesh(normals);
    w.vertices(m.points, m.normals);
    const std::vector<std::uint32_t> ids{0, 1, 2, 3, 4};
    w.triangles(m, ids);
  }
};

TEST_F(StreamedWriter, WithoutFinishLeavesNothing) {
  for (const char* ext : {".ply", ".stl", ".off", ".obj"}) {
    {
      StreamedSurfaceWriter w(file(std::string("mesh") + ext), WriteOptions{}, true);
      send_sample(w, true);
      EXPECT_FALSE(entries().empty()) << "spills are expected beside the target";
    }
    EXPECT_TRUE(entries().empty()) << ext;
  }
}

TEST_F(StreamedWriter, WithoutFinishKeepsAnExistingTarget) {
  const auto path = write_text("mesh.obj", "previous content\n");
  {
    StreamedSurfaceWriter w(path, WriteOptions{}, true);
    send_sample(w, true);
  }
  EXPECT_EQ(file_bytes(path), "previous content\n");
  EXPECT_EQ(entries(), std::vector<std::string>{"mesh.obj"});
}

TEST_F(StreamedWriter, FailedFinishKeepsTheTargetAndRemovesTemporaries) {
  const auto path = file("taken.ply");
  std::filesystem::create_directory(path);  // the rename onto it fails after all data is written
  std::ofstream(path / "keep.txt") << "x";
  StreamedSurfaceWriter w(path, WriteOptions{}, false);
  const SurfaceMesh m = grid_mesh(40, false);
  w.vertices(m.points, {});
  std::vector<std::uint32_t> ids(m.points.size());
  std::iota(ids.begin(), ids.end(), 0u);
  w.triangles(m, ids);
  EXPECT_TRUE(throws_format_error([&] { w.finish(); }, {path.string()}));
  EXPECT_EQ(entries(), std::vector<std::string>{"taken.ply"});
  EXPECT_TRUE(std::filesystem::exists(path / "keep.txt"));
  EXPECT_THROW(w.finish(), std::logic_error);
}

TEST_F(StreamedWriter, BadIdsAndNormalsAreRejectedNamingTheFileAndChangeNothing) {
  const auto path = file("mesh.ply");
  const SurfaceMesh m = sample_mesh(true);
  StreamedSurfaceWriter w(path, WriteOptions{}, true);
  const std::span<const Point3> points(m.points);
  const std::span<const Normal> normals(m.normals);
  EXPECT_TRUE(throws_format_error([&] { w.vertices(points.first(3), normals.first(2)); }, {path.string(), "normals"}));
  EXPECT_TRUE(throws_format_error([&] { w.vertices(points.first(3), {}); }, {path.string(), "normals"}));
  w.vertices(points.first(3), normals.first(3));
  // Triangle {0, 2, 3} uses vertex 3, which has not arrived.
  SurfaceMesh piece;
  piece.points = {m.points[0], m.points[2], m.points[3]};
  piece.triangles = {{0, 1, 2}};
  const std::vector<std::uint32_t> early{0, 2, 3};
  EXPECT_TRUE(throws_format_error([&] { w.triangles(piece, early); }, {path.string(), "vertex id 3", "3 vertices"}));
  const std::vector<std::uint32_t> short_ids{0, 2};
  EXPECT_TRUE(throws_format_error([&] { w.triangles(piece, short_ids); }, {path.string(), "2 output ids"}));
  piece.triangles = {{0, 1, 7}};
  const std::vector<std::uint32_t> fine{0, 2, 1};
  EXPECT_TRUE(throws_format_error([&] { w.triangles(piece, fine); }, {path.string(), "piece point 7"}));
  EXPECT_EQ(w.num_vertices(), 3u);
  EXPECT_EQ(w.num_triangles(), 0u);
  // The rejected calls left no trace: the rest of the mesh gives write_surface's file.
  w.vertices(points.subspan(3), normals.subspan(3));
  const std::vector<std::uint32_t> ids{0, 1, 2, 3, 4};
  w.triangles(m, ids);
  w.finish();
  write_surface(file("ref.ply"), m);
  EXPECT_EQ(file_bytes(path), file_bytes(file("ref.ply")));
  EXPECT_THROW(w.vertices(points, normals), std::logic_error);
  EXPECT_THROW(w.triangles(m, ids), std::logic_error);
}

/// Limits the size of files this process writes (EFBIG instead of SIGXFSZ): a full disk.
class FileSizeLimit {
 public:
  explicit FileSizeLimit(rlim_t bytes) {
    old_handler_ = std::signal(SIGXFSZ, SIG_IGN);
    ::getrlimit(RLIMIT_FSIZE, &old_);
    rlimit lim = old_;
    lim.rlim_cur = bytes;
    ::setrlimit(RLIMIT_FSIZE, &lim);
  }
  ~FileSizeLimit() {
    ::setrlimit(RLIMIT_FSIZE, &old_);
    std::signal(SIGXFSZ, old_handler_);
  }
  FileSizeLimit(const FileSizeLimit&) = delete;
  FileSizeLimit& operator=(const FileSizeLimit&) = delete;

 private:
  rlimit old_{};
  void (*old_handler_)(int) = SIG_DFL;
};

TEST_F(StreamedWriter, DiskFullThrowsNamingTheFileAndKeepsTheOldTarget) {
  const auto path = write_text("mesh.ply", "previous content\n");
  const SurfaceMesh m = grid_mesh(520, true);  // about 10 MB of vertices
  std::vector<std::uint32_t> ids(m.points.size());
  std::iota(ids.begin(), ids.end(), 0u);
  {
    const FileSizeLimit limit(1 << 20);
    StreamedSurfaceWriter w(path, WriteOptions{}, true);
    EXPECT_TRUE(throws_format_error([&] { w.vertices(m.points, m.normals); }, {path.string(), "write failed"}));
    EXPECT_TRUE(throws_format_error([&] { w.triangles(m, ids); }, {path.string(), "earlier write failed"}));
    EXPECT_TRUE(throws_format_error([&] { w.finish(); }, {path.string()}));
  }
  EXPECT_EQ(file_bytes(path), "previous content\n");
  EXPECT_EQ(entries(), std::vector<std::string>{"mesh.ply"});
}

// Each spill fits under the limit, the assembled file does not: finish() fails while copying.
TEST_F(StreamedWriter, DiskFullInFinishKeepsTheOldTargetAndRemovesTemporaries) {
  const auto path = write_text("mesh.ply", "previous content\n");
  const SurfaceMesh m = grid_mesh(400, true);  // vertices 5.8 MB, triangles 4.1 MB
  std::vector<std::uint32_t> ids(m.points.size());
  std::iota(ids.begin(), ids.end(), 0u);
  {
    const FileSizeLimit limit(6 << 20);
    StreamedSurfaceWriter w(path, WriteOptions{}, true);
    w.vertices(m.points, m.normals);
    w.triangles(m, ids);
    EXPECT_TRUE(throws_format_error([&] { w.finish(); }, {path.string(), "write failed"}));
    EXPECT_EQ(entries(), std::vector<std::string>{"mesh.ply"});
  }
  EXPECT_EQ(file_bytes(path), "previous content\n");
}

TEST_F(StreamedWriter, CannotCreateOrStreamVtpNamesTheFile) {
  const auto missing = file("no_such_dir") / "mesh.ply";
  EXPECT_TRUE(throws_format_error([&] { StreamedSurfaceWriter w(missing, WriteOptions{}, false); }, {missing.string()}));
  const auto vtp = file("mesh.vtp");
  EXPECT_TRUE(throws_format_error([&] { StreamedSurfaceWriter w(vtp, WriteOptions{}, false); }, {vtp.string(), "VTP"}));
  const auto bad = file("mesh.xyz");
  EXPECT_TRUE(throws_format_error([&] { StreamedSurfaceWriter w(bad, WriteOptions{}, false); }, {bad.string()}));
  EXPECT_TRUE(entries().empty());
}

TEST_F(StreamedWriter, NormalsIgnoredWhereTheFormatHasNone) {
  // OFF and STL drop normals, exactly as write_surface does for a mesh that has them.
  for (const char* ext : {".off", ".stl"}) {
    const auto path = file(std::string("mesh") + ext);
    StreamedSurfaceWriter w(path, WriteOptions{}, true);
    send_sample(w, true);
    w.finish();
    write_surface(file(std::string("ref") + ext), sample_mesh(true));
    EXPECT_EQ(file_bytes(path), file_bytes(file(std::string("ref") + ext))) << ext;
  }
}

}  // namespace
}  // namespace snapmc::formats::test
