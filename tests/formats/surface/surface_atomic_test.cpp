// The atomic-write guarantee: a failed write leaves neither a partial target nor a temporary.

#include <sys/stat.h>

#include "surface_test_util.hpp"

namespace snapmc::formats::test {
namespace {

struct Target {
  const char* ext;
  bool ascii;
};

void PrintTo(const Target& t, std::ostream* os) { *os << t.ext << (t.ascii ? " ascii" : " binary"); }

class AtomicWrite : public ScratchDir, public ::testing::WithParamInterface<Target> {};

TEST_P(AtomicWrite, MissingDirectoryThrowsNamingTheFileAndCreatesNothing) {
  const auto [ext, ascii] = GetParam();
  const auto path = file("no_such_dir") / (std::string("mesh") + ext);
  EXPECT_TRUE(throws_format_error([&] { write_surface(path, sample_mesh(false), WriteOptions{ascii}); },
                                  {path.string()}));
  EXPECT_FALSE(std::filesystem::exists(path.parent_path()));
  EXPECT_TRUE(entries().empty());
}

// Renaming onto an existing directory fails after all the data was written: the temporary
// beside it must be removed and the directory left alone.
TEST_P(AtomicWrite, FailedCommitLeavesNoTemporary) {
  const auto [ext, ascii] = GetParam();
  const auto path = file(std::string("taken") + ext);
  std::filesystem::create_directory(path);
  std::ofstream(path / "keep.txt") << "x";
  EXPECT_TRUE(throws_format_error([&] { write_surface(path, grid_mesh(300, true), WriteOptions{ascii}); },
                                  {path.string()}));
  EXPECT_EQ(entries(), std::vector<std::string>{path.filename().string()});
  EXPECT_TRUE(std::filesystem::is_directory(path));
  EXPECT_TRUE(std::filesystem::exists(path / "keep.txt"));
}

// A failed rewrite keeps the previous file intact.
TEST_P(AtomicWrite, FailedRewriteKeepsTheOldFile) {
  const auto [ext, ascii] = GetParam();
  const auto path = file(std::string("mesh") + ext);
  const SurfaceMesh good = float_mesh();
  write_surface(path, good, WriteOptions{ascii});
  const auto size = std::filesystem::file_size(path);
  SurfaceMesh bad = good;
  bad.triangles.push_back({0, 1, 99});
  EXPECT_TRUE(throws_format_error([&] { write_surface(path, bad, WriteOptions{ascii}); }, {path.string(), "99"}));
  EXPECT_EQ(std::filesystem::file_size(path), size);
  EXPECT_EQ(read_surface(path).triangles.size(), good.triangles.size());
  EXPECT_EQ(entries(), std::vector<std::string>{path.filename().string()});
}

TEST_P(AtomicWrite, ReadOnlyDirectoryThrows) {
  if (::geteuid() == 0) GTEST_SKIP() << "running as root: directory permissions are not enforced";
  const auto [ext, ascii] = GetParam();
  const auto ro = file("ro");
  std::filesystem::create_directory(ro);
  std::filesystem::permissions(ro, std::filesystem::perms::owner_read | std::filesystem::perms::owner_exec);
  const auto path = ro / (std::string("mesh") + ext);
  EXPECT_TRUE(throws_format_error([&] { write_surface(path, sample_mesh(false), WriteOptions{ascii}); },
                                  {path.string()}));
  std::filesystem::permissions(ro, std::filesystem::perms::owner_all);
  EXPECT_TRUE(std::filesystem::is_empty(ro));
}

INSTANTIATE_TEST_SUITE_P(Formats, AtomicWrite,
                         ::testing::Values(Target{".ply", false}, Target{".ply", true}, Target{".off", false},
                                           Target{".obj", false}, Target{".stl", false}, Target{".stl", true},
                                           Target{".vtp", false}, Target{".vtp", true}),
                         [](const ::testing::TestParamInfo<Target>& p) {
                           return std::string(p.param.ext + 1) + (p.param.ascii ? "_ascii" : "_binary");
                         });

}  // namespace
}  // namespace snapmc::formats::test
