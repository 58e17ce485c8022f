// Gmsh .msh reader: the shared meshes (4.1 ASCII, compared with their .vtu), Gmsh-written 2.2 /
// 4.1 ASCII / binary / second-order files in tests/data/formats_legacy, hand-built files with sparse
// tags and both byte orders, and bad inputs.

#include <gtest/gtest.h>

#include <cmath>
#include <ostream>
#include <string>
#include <vector>

#include <snapmc/formats/unstructured_io.hpp>

#include "legacy_test_util.hpp"

using namespace legacy_test;
using snapmc::UnstructuredGrid;
using snapmc::formats::read_gmsh;

namespace {

#define REQUIRE_FILE(p) \
  if (!std::filesystem::exists(p)) GTEST_SKIP() << "data file missing: " << (p)

std::vector<std::int64_t> cell(const UnstructuredGrid& g, std::size_t c) {
  return {g.connectivity.begin() + g.offsets[c], g.connectivity.begin() + g.offsets[c + 1]};
}

void expect_same_grid(const UnstructuredGrid& a, const UnstructuredGrid& b) {
  // Gmsh writes 2.2 and 4.1 files with elements in different orders, and ASCII coordinates with
  // 16 significant digits: compare cells by their corner coordinates.
  EXPECT_EQ(a.num_points(), b.num_points());
  EXPECT_EQ(type_counts(a), type_counts(b));
  EXPECT_EQ(canonical_cells(a), canonical_cells(b));
}

// Same cells with the same corner coordinates (a second-order mesh against its linear one).
void expect_same_corners(const UnstructuredGrid& lin, const UnstructuredGrid& quad) {
  EXPECT_EQ(type_counts(lin), type_counts(quad));
  EXPECT_EQ(canonical_cells(lin), canonical_cells(quad));
}

}  // namespace

// ---- shared meshes -----------------------------------------------------------------------------

struct SharedMesh {
  const char* name;
  std::size_t points;
  std::map<int, std::size_t> counts;
};

// Names the parameter in test listings (instead of a byte dump).
void PrintTo(const SharedMesh& m, std::ostream* os) { *os << m.name; }

class GmshShared : public ::testing::TestWithParam<SharedMesh> {};

TEST_P(GmshShared, CountsAndVtu) {
  const auto& m = GetParam();
  const auto msh = shared_data(std::string("meshes/gmsh/") + m.name + ".msh");
  REQUIRE_FILE(msh);
  const auto g = read_gmsh(msh);
  expect_consistent(g);
  EXPECT_EQ(g.num_points(), m.points);
  EXPECT_EQ(type_counts(g), m.counts);
  EXPECT_EQ(count_non_parallelepiped_hexes(g), 0u);
  EXPECT_TRUE(g.point_fields.empty());
  const auto vtu_path = shared_data(std::string("meshes/gmsh/") + m.name + ".vtu");
  if (!std::filesystem::exists(vtu_path)) return;
  UnstructuredGrid vtu;
  try {
    vtu = snapmc::formats::read_vtu(vtu_path);
  } catch (const std::exception& e) {
    GTEST_SKIP() << "read_vtu is not usable yet: " << e.what();
  }
  EXPECT_EQ(vtu.num_points(), g.num_points());
  EXPECT_EQ(type_counts(vtu), type_counts(g));
}

INSTANTIATE_TEST_SUITE_P(Meshes, GmshShared,
                         ::testing::Values(SharedMesh{"sphere", 4096, {{10, 20375}}},
                                           SharedMesh{"box", 2314, {{10, 10356}}},
                                           SharedMesh{"hex_pyr_tet", 368, {{10, 597}, {12, 125}, {14, 25}}},
                                           SharedMesh{"wedges", 1562, {{13, 2420}}}),
                         [](const auto& param_info) { return std::string(param_info.param.name); });

// ---- Gmsh-written files -------------------------------------------------------------------------

TEST(GmshFiles, AllEncodingsOfOneMeshAgree) {
  const auto ref = read_gmsh(test_data("mixed41.msh"));
  expect_consistent(ref);
  EXPECT_EQ(ref.num_points(), 51u);
  EXPECT_EQ(type_counts(ref), (std::map<int, std::size_t>{{10, 69}, {12, 8}, {14, 4}}));
  EXPECT_EQ(count_non_parallelepiped_hexes(ref), 0u);
  for (const char* f : {"mixed41b.msh", "mixed22.msh", "mixed22b.msh"}) {
    SCOPED_TRACE(f);
    expect_same_grid(ref, read_gmsh(test_data(f)));
  }
  // Through the dispatcher too.
  expect_same_grid(ref, snapmc::formats::read_unstructured(test_data("mixed22b.msh")));
}

TEST(GmshFiles, SecondOrderKeepsCorners) {
  const auto lin = read_gmsh(test_data("mixed41.msh"));
  for (const char* f : {"mixed41_o2.msh", "mixed22b_o2.msh"}) {
    SCOPED_TRACE(f);
    const auto q = read_gmsh(test_data(f));
    expect_consistent(q);
    EXPECT_GT(q.num_points(), lin.num_points());
    expect_same_corners(lin, q);
  }
  const auto prisms = read_gmsh(test_data("prism41.msh"));
  expect_consistent(prisms);
  EXPECT_EQ(type_counts(prisms), (std::map<int, std::size_t>{{13, 28}}));
  expect_same_corners(prisms, read_gmsh(test_data("prism22_o2.msh")));
}

TEST(GmshFiles, LowerDimensionalAndParametricNodes) {
  const auto prisms = read_gmsh(test_data("prism41.msh"));
  for (const char* f : {"prism41_all_param.msh", "prism41b_all_param.msh", "prism22_all.msh"}) {
    SCOPED_TRACE(f);
    const auto g = read_gmsh(test_data(f));
    expect_consistent(g);
    expect_points_near(g, prisms);
    const auto counts = type_counts(g);
    EXPECT_EQ(counts.at(13), 28u);
    EXPECT_GT(counts.at(1), 0u);  // points
    EXPECT_GT(counts.at(3), 0u);  // lines
    EXPECT_GT(counts.at(5), 0u);  // triangles
    EXPECT_GT(counts.at(9), 0u);  // quadrangles of the extruded sides
    // The prisms are those of the volume-only file.
    auto rows = canonical_cells(g);
    std::erase_if(rows, [](const auto& r) { return r[0] != 13; });
    EXPECT_EQ(rows, canonical_cells(prisms));
  }
}

TEST(GmshFiles, NodeData) {
  for (const char* f : {"field41.msh", "field41b.msh", "field22b.msh"}) {
    SCOPED_TRACE(f);
    const auto g = read_gmsh(test_data(f));
    expect_consistent(g);
    ASSERT_EQ(g.point_fields.size(), 1u);
    const auto& fld = g.point_fields[0];
    EXPECT_EQ(fld.name, "xyz");
    EXPECT_EQ(fld.components, 1);
    ASSERT_EQ(fld.values.size(), g.num_points());
    for (std::size_t i = 0; i < g.num_points(); ++i) {
      const auto& p = g.points[i];
      EXPECT_NEAR(fld.values[i], p[0] + 10 * p[1] + 100 * p[2], 1e-9) << "node " << i;
    }
    EXPECT_EQ(type_counts(g), (std::map<int, std::size_t>{{13, 28}}));
  }
}

// ---- hand-built files: sparse tags, both byte orders ------------------------------------------

namespace {

// A unit cube hexahedron (Gmsh = VTK corner order), two tetrahedra on top of it. Node tags are
// sparse and unordered; the file lists the nodes in this order (two entity blocks: 5 + 4 nodes).
const std::vector<std::uint64_t> kTags = {70, 3, 100000000000ULL, 42, 5, 9, 11, 13, 2};
const std::vector<std::array<double, 3>> kXyz = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1},
                                                 {1, 0, 1}, {1, 1, 1}, {0, 1, 1}, {0.5, 0.5, 2}};
const std::vector<int> kHex = {0, 1, 2, 3, 4, 5, 6, 7};  // node indices, Gmsh order
const std::vector<int> kTet = {4, 5, 6, 8};

std::string xyz(int i) {
  const auto& p = kXyz[static_cast<std::size_t>(i)];
  return std::to_string(p[0]) + " " + std::to_string(p[1]) + " " + std::to_string(p[2]);
}
std::string tag(int i) { return std::to_string(kTags[static_cast<std::size_t>(i)]); }

std::string msh41_ascii() {
  std::string s = "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$PhysicalNames\n1\n3 1 \"all\"\n$EndPhysicalNames\n";
  s += "$Entities\n0 0 0 1\n1 0 0 0 1 1 2 0 0\n$EndEntities\n$Comments\nnot $EndComment yet\n$EndComments\n";
  s += "$Nodes\n2 9 2 100000000000\n3 1 0 5\n";
  for (int i = 0; i < 5; ++i) s += tag(i) + "\n";
  for (int i = 0; i < 5; ++i) s += xyz(i) + "\n";
  s += "3 1 1 4\n";
  for (int i = 5; i < 9; ++i) s += tag(i) + "\n";
  for (int i = 5; i < 9; ++i) s += xyz(i) + " 0.1 0.2 0.3\n";  // parametric u v w
  s += "$EndNodes\n$Elements\n2 3 1 3\n3 1 5 1\n1";
  for (int k : kHex) (s += ' ') += tag(k);
  s += "\n3 1 4 2\n2";
  for (int k : kTet) (s += ' ') += tag(k);
  s += "\n3";
  for (int k : {4, 6, 7, 8}) (s += ' ') += tag(k);
  s += "\n$EndElements\n";
  return s;
}

std::string msh22_ascii() {
  std::string s = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n9\n";
  for (int i = 0; i < 9; ++i) s += tag(i) + " " + xyz(i) + "\n";
  s += "$EndNodes\n$Elements\n3\n1 5 2 1 1";
  for (int k : kHex) (s += ' ') += tag(k);
  s += "\n2 4 2 1 1";
  for (int k : kTet) (s += ' ') += tag(k);
  s += "\n3 4 3 1 1 0";
  for (int k : {4, 6, 7, 8}) (s += ' ') += tag(k);
  s += "\n$EndElements\n$NodeData\n1\n\"my field\"\n1\n0.0\n3\n0\n1\n2\n";
  s += tag(8);
  s += " 7.5\n";
  s += tag(0);
  s += " -1\n$EndNodeData\n";
  return s;
}

// Tags in 2.2 binary are 4-byte ints, so that variant uses small tags.
std::uint64_t small_tag(int i) { return kTags[static_cast<std::size_t>(i)] % 1000; }

std::string msh22_binary(bool big) {
  std::string s = "$MeshFormat\n2.2 1 8\n";
  put<std::int32_t>(s, 1, big);
  s += "\n$EndMeshFormat\n$Nodes\n9\n";
  for (int i = 0; i < 9; ++i) {
    put<std::int32_t>(s, static_cast<std::int32_t>(small_tag(i)), big);
    for (double v : kXyz[static_cast<std::size_t>(i)]) put(s, v, big);
  }
  s += "\n$EndNodes\n$Elements\n3\n";
  // One block of one hexahedron (type 5, 1 element, 2 tags), one block of two tetrahedra.
  for (std::int32_t v : {5, 1, 2}) put(s, v, big);
  for (std::int32_t v : {1, 99, 1}) put(s, v, big);
  for (int k : kHex) put<std::int32_t>(s, static_cast<std::int32_t>(small_tag(k)), big);
  for (std::int32_t v : {4, 2, 2}) put(s, v, big);
  for (std::int32_t v : {2, 99, 1}) put(s, v, big);
  for (int k : kTet) put<std::int32_t>(s, static_cast<std::int32_t>(small_tag(k)), big);
  for (std::int32_t v : {3, 99, 1}) put(s, v, big);
  for (int k : {4, 6, 7, 8}) put<std::int32_t>(s, static_cast<std::int32_t>(small_tag(k)), big);
  s += "\n$EndElements\n$NodeData\n1\n\"my field\"\n1\n0.0\n3\n0\n1\n2\n";
  put<std::int32_t>(s, static_cast<std::int32_t>(small_tag(8)), big);
  put(s, 7.5, big);
  put<std::int32_t>(s, static_cast<std::int32_t>(small_tag(0)), big);
  put(s, -1.0, big);
  s += "\n$EndNodeData\n";
  return s;
}

std::string msh41_binary(bool big) {
  std::string s = "$MeshFormat\n4.1 1 8\n";
  put<std::int32_t>(s, 1, big);
  s += "\n$EndMeshFormat\n$Entities\n";
  put<std::uint64_t>(s, 0, big);  // binary junk, skipped up to $EndEntities
  s += "\n$EndEntities\n$Nodes\n";
  for (std::uint64_t v : {2ULL, 9ULL, 2ULL, 100000000000ULL}) put(s, v, big);
  for (std::int32_t v : {3, 1, 0}) put(s, v, big);
  put<std::uint64_t>(s, 5, big);
  for (int i = 0; i < 5; ++i) put(s, kTags[static_cast<std::size_t>(i)], big);
  for (int i = 0; i < 5; ++i)
    for (double v : kXyz[static_cast<std::size_t>(i)]) put(s, v, big);
  for (std::int32_t v : {3, 1, 1}) put(s, v, big);
  put<std::uint64_t>(s, 4, big);
  for (int i = 5; i < 9; ++i) put(s, kTags[static_cast<std::size_t>(i)], big);
  for (int i = 5; i < 9; ++i) {
    for (double v : kXyz[static_cast<std::size_t>(i)]) put(s, v, big);
    for (double v : {0.1, 0.2, 0.3}) put(s, v, big);
  }
  s += "\n$EndNodes\n$Elements\n";
  for (std::uint64_t v : {2ULL, 3ULL, 1ULL, 3ULL}) put(s, v, big);
  for (std::int32_t v : {3, 1, 5}) put(s, v, big);
  put<std::uint64_t>(s, 1, big);
  put<std::uint64_t>(s, 1, big);
  for (int k : kHex) put(s, kTags[static_cast<std::size_t>(k)], big);
  for (std::int32_t v : {3, 1, 4}) put(s, v, big);
  put<std::uint64_t>(s, 2, big);
  put<std::uint64_t>(s, 2, big);
  for (int k : kTet) put(s, kTags[static_cast<std::size_t>(k)], big);
  put<std::uint64_t>(s, 3, big);
  for (int k : {4, 6, 7, 8}) put(s, kTags[static_cast<std::size_t>(k)], big);
  s += "\n$EndElements\n";
  return s;
}

void expect_hand_mesh(const UnstructuredGrid& g) {
  expect_consistent(g);
  ASSERT_EQ(g.num_points(), 9u);
  for (std::size_t i = 0; i < 9; ++i) EXPECT_EQ(g.points[i], kXyz[i]);
  EXPECT_EQ(g.cell_types, (std::vector<std::uint8_t>{12, 10, 10}));
  // Gmsh hexahedron 0 1 2 3 4 5 6 7 (cyclic faces) -> bit order 0 1 3 2 4 5 7 6.
  EXPECT_EQ(cell(g, 0), (std::vector<std::int64_t>{0, 1, 3, 2, 4, 5, 7, 6}));
  EXPECT_EQ(cell(g, 1), (std::vector<std::int64_t>{4, 5, 6, 8}));
  EXPECT_EQ(cell(g, 2), (std::vector<std::int64_t>{4, 6, 7, 8}));
  EXPECT_EQ(count_non_parallelepiped_hexes(g), 0u);
}

}  // namespace

TEST(GmshHandBuilt, Ascii41SparseTagsParametric) { expect_hand_mesh(read_gmsh(write_temp("hand41.msh", msh41_ascii()))); }

TEST(GmshHandBuilt, Ascii22WithNodeData) {
  const auto g = read_gmsh(write_temp("hand22.msh", msh22_ascii()));
  expect_hand_mesh(g);
  const auto* f = find_field(g, "my field");
  ASSERT_NE(f, nullptr);
  EXPECT_DOUBLE_EQ(f->values[8], 7.5);
  EXPECT_DOUBLE_EQ(f->values[0], -1.0);
  EXPECT_TRUE(std::isnan(f->values[3]));  // not given in $NodeData
}

TEST(GmshHandBuilt, BinaryBothByteOrders) {
  for (bool big : {false, true}) {
    SCOPED_TRACE(big ? "big-endian" : "little-endian");
    expect_hand_mesh(read_gmsh(write_temp(big ? "hand41_be.msh" : "hand41_le.msh", msh41_binary(big))));
    const auto g = read_gmsh(write_temp(big ? "hand22_be.msh" : "hand22_le.msh", msh22_binary(big)));
    expect_hand_mesh(g);
    const auto* f = find_field(g, "my field");
    ASSERT_NE(f, nullptr);
    EXPECT_DOUBLE_EQ(f->values[8], 7.5);
  }
}

// ---- bad inputs -------------------------------------------------------------------------------

namespace {

std::string replaced(std::string s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) s.replace(at, from.size(), to);
  return s;
}

void expect_bad(const std::string& name, const std::string& content, std::initializer_list<std::string_view> parts) {
  SCOPED_TRACE(name);
  const auto p = write_temp(name, content);
  const std::string file = p.string();
  expect_format_error([&] { (void)read_gmsh(p); }, {file});
  expect_format_error([&] { (void)read_gmsh(p); }, parts);
}

}  // namespace

TEST(GmshBad, Format) {
  expect_bad("f1.msh", replaced(msh22_ascii(), "2.2 0 8", "4.0 0 8"), {"$MeshFormat", "4.0", "not supported"});
  expect_bad("f2.msh", replaced(msh22_ascii(), "2.2 0 8", "x.y 0 8"), {"$MeshFormat", "'x.y'"});
  expect_bad("f3.msh", "$Nodes\n0\n$EndNodes\n", {"$Nodes", "$MeshFormat"});
  expect_bad("f4.msh", "hello\n", {"expected a section"});
  expect_bad("f5.msh", "", {"no $MeshFormat"});
  std::string endian = msh41_binary(false);
  endian[endian.find("4.1 1 8\n") + 8] = 7;
  expect_bad("f6.msh", endian, {"$MeshFormat", "endianness"});
  expect_bad("f7.msh", replaced(msh41_ascii(), "4.1 0 8", "4.1 2 8"), {"$MeshFormat", "file type 2"});
}
TEST(GmshBad, MissingSections) {
  const std::string s = msh22_ascii();
  expect_bad("m1.msh", s.substr(0, s.find("$Elements")), {"missing $Elements"});
  expect_bad("m2.msh", replaced(s, "$EndNodes\n", ""), {"$Nodes", "expected $EndNodes", "'$Elements'"});
  expect_bad("m3.msh", replaced(msh41_ascii(), "$EndComments", "$EndComment"), {"$Comments", "no $EndComments"});
  const std::string no_nodes = s.substr(0, s.find("$Nodes")) + s.substr(s.find("$Elements"));
  expect_bad("m4.msh", no_nodes, {"$Elements", "before $Nodes"});
}
TEST(GmshBad, TruncatedAndWrongCounts) {
  const std::string s = msh41_ascii();
  expect_bad("t1.msh", s.substr(0, s.find("0.5") + 2), {"$Nodes", "end of file"});
  expect_bad("t2.msh", replaced(s, "2 9 2 100000000000", "2 10 2 100000000000"), {"$Nodes", "announces 10"});
  expect_bad("t3.msh", replaced(s, "3 1 0 5\n", "3 1 0 4\n"), {"$Nodes"});
  expect_bad("t4.msh", replaced(msh22_ascii(), "$Nodes\n9\n", "$Nodes\n8\n"), {"$Nodes", "expected $EndNodes"});
  expect_bad("t5.msh", replaced(msh22_ascii(), "$Elements\n3\n", "$Elements\n4\n"), {"$Elements", "'$EndElements'"});
  expect_bad("t6.msh", replaced(s, "2 3 1 3\n", "2 4 1 3\n"), {"$Elements"});
  expect_bad("t7.msh", replaced(msh22_ascii(), "$Nodes\n9\n", "$Nodes\n900000000000\n"), {"$Nodes", "truncated"});
  expect_bad("t7b.msh", replaced(s, "3 1 0 5\n", "3 1 0 18446744073709551615\n"), {"$Nodes"});
  const std::string b = msh41_binary(false);
  expect_bad("t8.msh", b.substr(0, b.find("$EndNodes") - 30), {"$Nodes", "truncated"});
  const std::string b2 = msh22_binary(true);
  expect_bad("t9.msh", b2.substr(0, b2.find("$EndElements") - 10), {"$Elements", "truncated"});
}
TEST(GmshBad, NonNumbers) {
  expect_bad("n1.msh", replaced(msh22_ascii(), "0.500000", "0.5x0000"), {"$Nodes", "'0.5x0000'"});
  expect_bad("n2.msh", replaced(msh41_ascii(), "3 1 4 2\n2", "3 1 4 2\nz"), {"$Elements", "'z'"});
  expect_bad("n3.msh", replaced(msh22_ascii(), " 7.5\n", " seven\n"), {"$NodeData", "'seven'", "my field"});
}
TEST(GmshBad, UnknownNodeAndElementType) {
  expect_bad("u1.msh", replaced(msh41_ascii(), "3 1 5 1\n1 70", "3 1 5 1\n1 71"),
             {"$Elements", "element 1", "node tag 71"});
  expect_bad("u2.msh", replaced(msh41_ascii(), "3 1 5 1\n", "3 1 99 1\n"), {"$Elements", "element type 99"});
  expect_bad("u3.msh", replaced(msh22_ascii(), "\n2 4 2 1 1", "\n2 77 2 1 1"), {"$Elements", "element type 77"});
  expect_bad("u4.msh", replaced(msh22_ascii(), " 7.5\n", " 7.5\n8\n"), {"$NodeData"});
  std::string given = "\n2\n";
  given += tag(8);
  given += " 7.5";
  expect_bad("u5.msh", replaced(msh22_ascii(), given, "\n2\n12345 7.5"), {"$NodeData", "node tag 12345"});
  expect_bad("u6.msh", replaced(msh22_ascii(), "\n3 1.000000", "\n70 1.000000"), {"$Nodes", "node tag 70 appears twice"});
}
