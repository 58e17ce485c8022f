// Tests of the .xit reader and writer: exact round trips of hand-built tables, files in the IJK
// tools' own layout, and every kind of malformed input.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <ostream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <snapmc/formats/xit.hpp>


namespace {

using snapmc::cells::Cell;
using snapmc::cells::IPoint;
using snapmc::formats::FormatError;
using snapmc::formats::read_xit;
using snapmc::formats::write_xit;
using snapmc::tablegen::IsoTable;
using snapmc::tablegen::IsoVertex;
using snapmc::tablegen::Labels;
using snapmc::tablegen::Orientation;
using snapmc::tablegen::Triangle;

const std::filesystem::path kData = std::filesystem::path(SNAPMC_TEST_DATA) / "formats_xit";

// ---- hand-built cells (doubled coordinates, lexicographic edges, ccw facets) ----------------

std::vector<snapmc::cells::Edge> lex_edges(std::vector<snapmc::cells::Edge> e) {
  std::sort(e.begin(), e.end());
  return e;
}

Cell tetrahedron() {
  Cell c;
  c.name = "tetrahedron";
  c.vertices = {{0, 0, 0}, {2, 0, 0}, {0, 2, 0}, {0, 0, 2}};
  c.edges = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
  c.facets = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  return c;
}

Cell cube() {
  Cell c;
  c.name = "cube";
  for (int i = 0; i < 8; ++i) c.vertices.push_back({2 * (i & 1), 2 * ((i >> 1) & 1), 2 * ((i >> 2) & 1)});
  c.edges = lex_edges({{0, 1}, {0, 2}, {1, 3}, {2, 3}, {0, 4}, {1, 5}, {2, 6}, {3, 7}, {4, 5}, {4, 6}, {5, 7}, {6, 7}});
  c.facets = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
  return c;
}

Cell pyramid() {  // the catalogue's: apex at (1,1,2), an odd coordinate
  Cell c;
  c.name = "pyramid";
  c.vertices = {{0, 0, 0}, {2, 0, 0}, {2, 2, 0}, {0, 2, 0}, {1, 1, 2}};
  c.edges = {{0, 1}, {0, 3}, {0, 4}, {1, 2}, {1, 4}, {2, 3}, {2, 4}, {3, 4}};
  c.facets = {{0, 3, 2, 1}, {0, 1, 4}, {1, 2, 4}, {2, 3, 4}, {0, 4, 3}};
  return c;
}

std::size_t power(std::size_t b, int n) {
  std::size_t r = 1;
  for (int i = 0; i < n; ++i) r *= b;
  return r;
}

/// A table with the given per-entry triangles (missing entries are empty).
IsoTable make_table(Cell cell, Labels labels, Orientation o,
                    const std::vector<std::pair<std::size_t, std::vector<Triangle>>>& entries) {
  IsoTable t;
  t.labels = labels;
  t.orientation = o;
  const int n = cell.num_vertices();
  if (labels == Labels::Ternary)
    for (int v = 0; v < n; ++v) t.iso_vertices.push_back({IsoVertex::Kind::Vertex, v});
  for (int e = 0; e < cell.num_edges(); ++e) t.iso_vertices.push_back({IsoVertex::Kind::Edge, e});
  const std::size_t ne = power(labels == Labels::Ternary ? 3 : 2, n);
  std::vector<std::vector<Triangle>> per(ne);
  for (const auto& [e, tris] : entries) per.at(e) = tris;
  t.offsets.push_back(0);
  for (const auto& tris : per) {
    t.triangles.insert(t.triangles.end(), tris.begin(), tris.end());
    t.offsets.push_back(static_cast<std::uint32_t>(t.triangles.size()));
  }
  t.cell = std::move(cell);
  return t;
}

IsoTable tet_ternary() {
  // entry index = sum label_j 3^j ('-'=0 '='=1 '+'=2); iso-vertex 4 + e on edge e.
  return make_table(tetrahedron(), Labels::Ternary, Orientation::TowardNegative,
                    {{2, {{4, 5, 6}}},                    // + - - -
                     {1 + 3 + 9, {{0, 2, 1}}},            // = = = -
                     {2 + 6, {{5, 6, 8}, {6, 9, 8}}},     // + + - -
                     {80, {}},
                     {79, {{1, 2, 3}}}});
}

IsoTable cube_binary() {
  return make_table(cube(), Labels::Binary, Orientation::TowardPositive,
                    {{1, {{0, 1, 2}}}, {254, {{2, 1, 0}}}, {3, {{1, 2, 4}, {2, 6, 4}}}, {128, {{9, 10, 11}}}});
}

std::string to_text(const IsoTable& t) {
  std::ostringstream s;
  write_xit(s, t);
  return s.str();
}

IsoTable from_text(const std::string& text, const std::string& source = "test.xit") {
  std::istringstream s(text);
  return read_xit(s, source);
}

std::filesystem::path temp_dir() {
  auto d = std::filesystem::temp_directory_path() /
           ("snapmc_xit_test_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
  std::filesystem::create_directories(d);
  return d;
}

/// Is every facet a ccw loop seen from outside (checked with the facet's first three vertices)?
bool facets_ccw(const Cell& c) {
  for (const auto& f : c.facets) {
    auto d = [&](int a, int b) {
      std::array<std::int64_t, 3> r{};
      for (int k = 0; k < 3; ++k) r[k] = c.vertices[b][k] - c.vertices[a][k];
      return r;
    };
    const auto u = d(f[0], f[1]), v = d(f[0], f[2]);
    const std::array<std::int64_t, 3> n{u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
    for (int p = 0; p < c.num_vertices(); ++p) {
      const auto w = d(f[0], p);
      if (n[0] * w[0] + n[1] * w[1] + n[2] * w[2] > 0) return false;  // some vertex outside
    }
  }
  return true;
}

// ---- round trips ----------------------------------------------------------------------------

TEST(XitRoundTrip, TetrahedronTernaryThroughStream) {
  const IsoTable t = tet_ternary();
  ASSERT_TRUE(facets_ccw(t.cell));
  EXPECT_EQ(from_text(to_text(t)), t);
}

TEST(XitRoundTrip, CubeBinaryPositiveOrientationThroughFile) {
  const IsoTable t = cube_binary();
  ASSERT_TRUE(facets_ccw(t.cell));
  const auto path = temp_dir() / "cube.xit";
  write_xit(path, t);
  EXPECT_EQ(read_xit(path), t);
  // Nothing left behind but the file itself (AtomicFile renamed its temporary).
  int files = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(path.parent_path())) ++files;
  EXPECT_EQ(files, 1);
  std::filesystem::remove_all(path.parent_path());
}

TEST(XitRoundTrip, OddCoordinatesAreWrittenEvenWithADivisor) {
  IsoTable t = make_table(pyramid(), Labels::Ternary, Orientation::TowardNegative,
                          {{2, {{5, 6, 7}}}, {242, {{0, 1, 2}, {0, 2, 3}}}});
  ASSERT_TRUE(facets_ccw(t.cell));
  const std::string text = to_text(t);
  // The IJK tools read only even integer coordinates: the apex (1,1,2) goes out as (2,2,4).
  EXPECT_NE(text.find("<snapmcCoordDivisor> 2 </snapmcCoordDivisor>"), std::string::npos);
  EXPECT_NE(text.find("<c> 2 2 4 </c>"), std::string::npos);
  EXPECT_NE(text.find("<c> 4 4 0 </c>"), std::string::npos);
  EXPECT_EQ(from_text(text), t);
}

TEST(XitRoundTrip, FacetLoopsKeepTheirStartAndUserNamesSurvive) {
  IsoTable t = tet_ternary();
  t.cell.name = "my-cell";
  t.cell.facets[0] = {2, 1, 0};  // same loop as {0, 2, 1}, another start
  const std::string text = to_text(t);
  EXPECT_NE(text.find("<polyShape> my-cell </polyShape>"), std::string::npos);
  EXPECT_EQ(from_text(text), t);
}

TEST(XitRoundTrip, EmptyNameIsUndefinedShapeAndEscapedNames) {
  IsoTable t = tet_ternary();
  t.cell.name = "";
  std::string text = to_text(t);
  EXPECT_NE(text.find("<polyShape> UndefinedShape </polyShape>"), std::string::npos);
  EXPECT_EQ(from_text(text), t);
  t.cell.name = "a<b&c";
  text = to_text(t);
  EXPECT_NE(text.find("a&lt;b&amp;c"), std::string::npos);
  EXPECT_EQ(from_text(text).cell.name, "a<b&c");
}

TEST(XitRoundTrip, AllShapeNames) {
  const std::vector<std::pair<std::string, std::string>> names{
      {"cube", "Cube"}, {"tetrahedron", "Simplex"}, {"pyramid", "Pyramid"}, {"wedge", "SimplexPrism"},
      {"bipyramid", "bipyramid"}, {"octahedron", "octahedron"}};
  for (const auto& [ours, theirs] : names) {
    IsoTable t = tet_ternary();
    t.cell.name = ours;
    const std::string text = to_text(t);
    EXPECT_NE(text.find("<polyShape> " + theirs + " </polyShape>"), std::string::npos) << ours;
    EXPECT_EQ(from_text(text).cell.name, ours);
  }
}

// ---- the writer's layout is the IJK writer's ------------------------------------------------

TEST(XitWriter, LayoutMatchesTheIjkWriter) {
  // A binary tetrahedron table: 16 entries over 6 edge iso-vertices.
  const IsoTable t = make_table(tetrahedron(), Labels::Binary, Orientation::TowardNegative,
                                {{1, {{0, 1, 2}}}, {14, {{2, 1, 0}}}, {3, {{1, 2, 3}, {2, 4, 3}}}});
  std::string text = to_text(t);
  const std::regex date("<creationDate> ([0-9]{4}-[0-9]{2}-[0-9]{2}) </creationDate>\n");
  ASSERT_TRUE(std::regex_search(text, date));
  text = std::regex_replace(text, date, "<creationDate> DATE </creationDate>\n");
  const std::string expected =
      "<?xml version=\"1.0\"?>\n"
      "<isotable>\n"
      "<!-- Isosurface lookup table -->\n"
      "<version> 2.0 </version>\n"
      "<creationDate> DATE </creationDate>\n"
      "<tableType> ISOSURFACE </tableType>\n"
      "<dimension> 3  2 </dimension>\n"
      "<poly>\n"
      "<polyShape> Simplex </polyShape>\n"
      "<vertices>\n"
      "<numVertices> 4 </numVertices>\n"
      "<c> 0 0 0 </c>\n"
      "<c> 2 0 0 </c>\n"
      "<c> 0 2 0 </c>\n"
      "<c> 0 0 2 </c>\n"
      "</vertices>\n"
      "<edges>\n"
      "<numEdges> 6 </numEdges>\n"
      "<v> 0 1 </v>\n"
      "<v> 0 2 </v>\n"
      "<v> 0 3 </v>\n"
      "<v> 1 2 </v>\n"
      "<v> 1 3 </v>\n"
      "<v> 2 3 </v>\n"
      "</edges>\n"
      "<facets>\n"
      "<numFacets> 4 </numFacets>\n"
      "<f> 3 0 2 1 </f>\n"
      "<f> 3 0 1 3 </f>\n"
      "<f> 3 0 3 2 </f>\n"
      "<f> 3 1 2 3 </f>\n"
      "</facets>\n"
      "</poly>\n"
      "<isoVertices>\n"
      "<numVertices> 6 </numVertices>\n"
      "<w> <inE> 0 </inE> </w>\n"
      "<w> <inE> 1 </inE> </w>\n"
      "<w> <inE> 2 </inE> </w>\n"
      "<w> <inE> 3 </inE> </w>\n"
      "<w> <inE> 4 </inE> </w>\n"
      "<w> <inE> 5 </inE> </w>\n"
      "</isoVertices>\n"
      "<table>\n"
      "<encoding> BINARY </encoding>\n"
      "<tableProperties>\n"
      "<polyVertexLabelType> NegPos </polyVertexLabelType>\n"
      "<isoPolyOrientation> NegativeOrient </isoPolyOrientation>\n"
      "</tableProperties>\n"
      "<numEntries> 16 </numEntries>\n"
      "<s> 0 </s>\n"
      "<s> 1 0 1 2 </s>\n"
      "<s> 0 </s>\n"
      "<s> 2 1 2 3 2 4 3 </s>\n"
      "<s> 0 </s>\n<s> 0 </s>\n<s> 0 </s>\n<s> 0 </s>\n<s> 0 </s>\n<s> 0 </s>\n<s> 0 </s>\n"
      "<s> 0 </s>\n<s> 0 </s>\n<s> 0 </s>\n"
      "<s> 1 2 1 0 </s>\n"
      "<s> 0 </s>\n"
      "</table>\n"
      "</isotable>\n";
  EXPECT_EQ(text, expected);
}

TEST(XitWriter, TernaryVertexIsoVerticesAndProperties) {
  const std::string text = to_text(tet_ternary());
  EXPECT_NE(text.find("<w> <inV> 0 </inV> </w>\n"), std::string::npos);
  EXPECT_NE(text.find("<w> <inE> 5 </inE> </w>\n"), std::string::npos);
  EXPECT_NE(text.find("<encoding> BASE3 </encoding>\n"), std::string::npos);
  EXPECT_NE(text.find("<polyVertexLabelType> NegEqualsPos </polyVertexLabelType>\n"), std::string::npos);
  EXPECT_NE(text.find("<numEntries> 81 </numEntries>\n"), std::string::npos);
  EXPECT_EQ(text.find("snapmcCoordDivisor"), std::string::npos);  // all coordinates even
  EXPECT_NE(to_text(cube_binary()).find("<isoPolyOrientation> PositiveOrient </isoPolyOrientation>"),
            std::string::npos);
}

TEST(XitWriter, RejectsInconsistentTables) {
  IsoTable t = tet_ternary();
  t.offsets.pop_back();  // 80 entries
  EXPECT_THROW(to_text(t), FormatError);
  t = tet_ternary();
  t.triangles[0][1] = 10;  // only 10 iso-vertices
  EXPECT_THROW(to_text(t), FormatError);
  t = tet_ternary();
  t.iso_vertices[5].index = 6;  // edge 6 of 6
  EXPECT_THROW(to_text(t), FormatError);
  t = tet_ternary();
  t.offsets.back() = 1;
  EXPECT_THROW(to_text(t), FormatError);
}

TEST(XitWriter, UnwritablePathIsAFormatError) {
  try {
    write_xit(std::filesystem::path("/nonexistent-dir/x/table.xit"), tet_ternary());
    FAIL() << "no exception";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-dir/x/table.xit"), std::string::npos) << e.what();
  }
}

// ---- files in the IJK tools' own layout -----------------------------------------------------

TEST(XitIjkFiles, BinaryCubeWithIjkEdgeOrderAndSortedFacets) {
  const IsoTable t = read_xit(kData / "ijk_cube_binary.xit");
  const Cell ref = cube();
  EXPECT_EQ(t.cell.name, "cube");
  EXPECT_EQ(t.cell.vertices, ref.vertices);
  EXPECT_EQ(t.cell.edges, ref.edges);  // sorted, although the IJK cube lists edges by direction
  // Facets were vertex sets "0 2 4 6", ...; now ccw loops from their smallest vertex.
  EXPECT_EQ(t.cell.facets, ref.facets);
  EXPECT_TRUE(facets_ccw(t.cell));
  EXPECT_EQ(t.labels, Labels::Binary);
  EXPECT_EQ(t.orientation, Orientation::TowardPositive);
  ASSERT_EQ(t.num_entries(), 256u);
  ASSERT_EQ(t.iso_vertices.size(), 12u);
  // File iso-vertex k is on IJK edge k; the edge indices are renumbered to the sorted edges.
  const std::vector<snapmc::cells::Edge> ijk{{0, 1}, {0, 2}, {1, 3}, {2, 3}, {0, 4}, {1, 5},
                                             {2, 6}, {3, 7}, {4, 5}, {4, 6}, {5, 7}, {6, 7}};
  for (int k = 0; k < 12; ++k) {
    EXPECT_EQ(t.iso_vertices[k].kind, IsoVertex::Kind::Edge);
    EXPECT_EQ(t.cell.edges[t.iso_vertices[k].index], ijk[k]) << k;
  }
  // Entry 1 (only vertex 0 '+'): one triangle on the three edges at vertex 0.
  ASSERT_EQ(t.entry(1).size(), 1u);
  std::vector<snapmc::cells::Edge> at0;
  for (auto id : t.entry(1)[0]) at0.push_back(t.cell.edges[t.iso_vertices[id].index]);
  std::sort(at0.begin(), at0.end());
  EXPECT_EQ(at0, (std::vector<snapmc::cells::Edge>{{0, 1}, {0, 2}, {0, 4}}));
  std::size_t total = 0;
  for (std::size_t e = 0; e < t.num_entries(); ++e) total += t.entry(e).size();
  EXPECT_EQ(total, 16u);
  // Read back what we write: the same table.
  EXPECT_EQ(from_text(to_text(t)), t);
}

TEST(XitIjkFiles, TernarySimplexVersion2) {
  const IsoTable t = read_xit(kData / "ijk_simplex_base3.xit");
  const Cell ref = tetrahedron();
  EXPECT_EQ(t.cell.name, "tetrahedron");
  EXPECT_EQ(t.cell.vertices, ref.vertices);
  EXPECT_EQ(t.cell.edges, ref.edges);
  EXPECT_TRUE(facets_ccw(t.cell));
  for (const auto& f : t.cell.facets) EXPECT_EQ(*std::min_element(f.begin(), f.end()), f[0]);
  EXPECT_EQ(t.labels, Labels::Ternary);
  EXPECT_EQ(t.orientation, Orientation::TowardNegative);
  ASSERT_EQ(t.iso_vertices.size(), 10u);
  EXPECT_EQ(t.iso_vertices[3], (IsoVertex{IsoVertex::Kind::Vertex, 3}));  // its <L> label ignored
  EXPECT_EQ(t.iso_vertices[4], (IsoVertex{IsoVertex::Kind::Edge, 0}));
  ASSERT_EQ(t.num_entries(), 81u);
  ASSERT_EQ(t.entry(2).size(), 1u);
  EXPECT_EQ(t.entry(2)[0], (Triangle{4, 5, 6}));
  ASSERT_EQ(t.entry(8).size(), 2u);
  EXPECT_EQ(t.entry(8)[1], (Triangle{6, 9, 8}));
  // Same content as the hand-built table, but its facets are in the order of the IJK file.
  IsoTable expected = tet_ternary();
  expected.triangles.pop_back();  // the hand-built one has a triangle in entry 79
  expected.offsets[80] = expected.offsets[79];
  expected.offsets[81] = expected.offsets[79];
  expected.cell.facets = t.cell.facets;
  EXPECT_EQ(t, expected);
}

TEST(XitIjkFiles, Version1HasNoShapeTypeOrProperties) {
  const IsoTable v1 = read_xit(kData / "ijk_simplex_base3_v1.xit");
  IsoTable v2 = read_xit(kData / "ijk_simplex_base3.xit");
  EXPECT_EQ(v1.cell.name, "");
  v2.cell.name = "";
  EXPECT_EQ(v1, v2);
}

TEST(XitIjkFiles, DecimalCoordinatesAreScaledExactly) {
  std::string text = to_text(tet_ternary());
  text.replace(text.find("<c> 2 0 0 </c>"), 14, "<c> 0.5 0 0 </c>");
  text.replace(text.find("<c> 0 2 0 </c>"), 14, "<c> 0 1.25 0 </c>");
  const IsoTable t = from_text(text);
  EXPECT_EQ(t.cell.vertices, (std::vector<IPoint>{{0, 0, 0}, {50, 0, 0}, {0, 125, 0}, {0, 0, 200}}));
}

TEST(XitIjkFiles, ClockwiseFacetInFileIsReordered) {
  std::string text = to_text(tet_ternary());
  text.replace(text.find("<f> 3 1 2 3 </f>"), 16, "<f> 3 3 2 1 </f>");
  const IsoTable t = from_text(text);
  EXPECT_EQ(t.cell.facets[3], (std::vector<int>{1, 2, 3}));
}

TEST(XitIjkFiles, ToleratesCommentsUnknownElementsAndEntities) {
  std::string text = to_text(tet_ternary());
  text.replace(text.find("<poly>\n"), 7, "<poly>\n<extra a=\"1\"><deep/></extra>\n<!-- note -->\n");
  text.replace(text.find("<s> 1 4 5 6 </s>"), 16, "<s> 1 4 <!-- c --> 5 &#54; </s>");
  EXPECT_EQ(from_text(text), tet_ternary());
}

TEST(XitIjkFiles, WindowsLineEndingsAndByteOrderMark) {
  const std::string text = to_text(tet_ternary());
  std::string crlf = "\xEF\xBB\xBF";
  for (char c : text) {
    if (c == '\n') crlf += '\r';
    crlf += c;
  }
  EXPECT_EQ(from_text(crlf), tet_ternary());
}

TEST(XitIjkFiles, MissingFileIsAFormatError) {
  try {
    (void)read_xit(kData / "no-such-file.xit");
    FAIL();
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("no-such-file.xit"), std::string::npos);
  }
}

// ---- malformed input ------------------------------------------------------------------------

struct Bad {
  const char* what;
  const char* find;     // text of the good file to replace ("" = see `truncate`)
  const char* replace;
  const char* expect;   // must appear in the message
  const char* find2 = nullptr;  // an optional second replacement
  const char* replace2 = nullptr;
};

void PrintTo(const Bad& b, std::ostream* os) { *os << b.what; }

class XitMalformed : public ::testing::TestWithParam<Bad> {};

TEST_P(XitMalformed, ThrowsFormatErrorNamingFileAndElement) {
  const Bad& b = GetParam();
  std::string text = to_text(tet_ternary());
  const std::string find = b.find;
  const auto at = text.find(find);
  ASSERT_NE(at, std::string::npos) << "test bug: '" << find << "' not in the good file";
  text.replace(at, find.size(), b.replace);
  if (b.find2 != nullptr) {
    const std::string f2 = b.find2;
    const auto at2 = text.find(f2);
    ASSERT_NE(at2, std::string::npos) << "test bug: '" << f2 << "' not in the good file";
    text.replace(at2, f2.size(), b.replace2);
  }
  try {
    (void)from_text(text, "bad-input.xit");
    FAIL() << b.what << ": no exception";
  } catch (const FormatError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("bad-input.xit"), std::string::npos) << m;
    EXPECT_NE(m.find(b.expect), std::string::npos) << b.what << ": " << m;
  } catch (const std::exception& e) {
    FAIL() << b.what << ": wrong exception type: " << e.what();
  }
}

const Bad kBad[] = {
    {"wrong root", "<isotable>\n<!--", "<isotablex>\n<!--", "</isotable> does not match <isotablex>"},
    {"wrong root 2", "</isotable>\n", "</isotable>\n<other/>\n", "second root"},
    {"missing version", "<version> 2.0 </version>\n", "", "missing element <version>"},
    {"bad version", "<version> 2.0 </version>", "<version> 3.1 </version>", "unsupported .xit version '3.1'"},
    {"missing tableType", "<tableType> ISOSURFACE </tableType>\n", "", "missing element <tableType>"},
    {"interval volume", "<tableType> ISOSURFACE </tableType>", "<tableType> IVOL </tableType>", "interval volume"},
    {"bad tableType", "<tableType> ISOSURFACE </tableType>", "<tableType> FOO </tableType>", "unknown table type 'FOO'"},
    {"bad dimension", "<dimension> 3  2 </dimension>", "<dimension> 4  3 </dimension>", "<dimension>"},
    {"dimension not a number", "<dimension> 3  2 </dimension>", "<dimension> 3 x </dimension>", "found 'x'"},
    {"missing polyShape", "<polyShape> Simplex </polyShape>\n", "", "missing element <polyShape>"},
    {"missing poly", "<poly>\n", "<polyX>\n", "missing element <poly>", "</poly>\n", "</polyX>\n"},
    {"numVertices not a number", "<numVertices> 4 </numVertices>", "<numVertices> four </numVertices>",
     "expected an integer, found 'four'"},
    {"fewer vertices than declared", "<numVertices> 4 </numVertices>", "<numVertices> 5 </numVertices>",
     "declares 5 <c> elements, found 4"},
    {"more vertices than declared", "<numVertices> 4 </numVertices>", "<numVertices> 3 </numVertices>",
     "declares 3 <c> elements, found 4"},
    {"two coordinates", "<c> 2 0 0 </c>", "<c> 2 0 </c>", "vertex 1: 3 coordinates expected, found 2"},
    {"four coordinates", "<c> 2 0 0 </c>", "<c> 2 0 0 7 </c>", "more than 3 coordinates"},
    {"coordinate not a number", "<c> 2 0 0 </c>", "<c> 2 zero 0 </c>", "not a number: 'zero'"},
    {"missing edges", "<edges>\n", "<edgesX>\n", "missing element <edges>", "</edges>\n", "</edgesX>\n"},
    {"missing facets", "<facets>\n", "<facetsX>\n", "missing element <facets>", "</facets>\n", "</facetsX>\n"},
    {"missing isoVertices", "<isoVertices>\n", "<isoVerticesX>\n", "missing element <isoVertices>",
     "</isoVertices>\n", "</isoVerticesX>\n"},
    {"missing vertices", "<vertices>\n", "<verticesX>\n", "missing element <vertices>", "</vertices>\n",
     "</verticesX>\n"},
    {"duplicate numEntries", "<numEntries> 81 </numEntries>\n", "<numEntries> 81 </numEntries>\n<numEntries> 81 </numEntries>\n",
     "more than one <numEntries>"},
    {"edge out of range", "<v> 2 3 </v>", "<v> 2 9 </v>", "edge 5 endpoint 9 is out of range"},
    {"edge degenerate", "<v> 2 3 </v>", "<v> 2 2 </v>", "both endpoints"},
    {"edge repeated", "<v> 2 3 </v>", "<v> 3 2 </v>\n<v> 2 3 </v>", "<numEdges> declares 6 <v> elements, found 7"},
    {"edge duplicate", "<v> 2 3 </v>", "<v> 1 2 </v>", "repeats edge"},
    {"edge one endpoint", "<v> 2 3 </v>", "<v> 2 </v>", "2 edge 5 endpoint expected, found 1"},
    {"facet out of range", "<f> 3 1 2 3 </f>", "<f> 3 1 2 4 </f>", "facet 3: vertex index 4 out of range"},
    {"facet too few", "<f> 3 1 2 3 </f>", "<f> 3 1 2 </f>", "facet 3: 3 vertices declared, found 2"},
    {"facet too many", "<f> 3 1 2 3 </f>", "<f> 3 1 2 3 0 </f>", "more than the 3 vertices declared"},
    {"facet repeated vertex", "<f> 3 1 2 3 </f>", "<f> 3 1 2 2 </f>", "listed twice"},
    {"facet count", "<numFacets> 4 </numFacets>", "<numFacets> 9 </numFacets>", "declares 9 <f> elements"},
    {"iso-vertex in facet", "<w> <inE> 5 </inE> </w>", "<w> <inF> 2 </inF> </w>", "lies in a facet"},
    {"iso-vertex point", "<w> <inE> 5 </inE> </w>", "<w> <c> 1 1 1 </c> </w>", "is a point"},
    {"iso-vertex edge out of range", "<w> <inE> 5 </inE> </w>", "<w> <inE> 6 </inE> </w>", "6 is out of range [0, 5]"},
    {"iso-vertex vertex out of range", "<w> <inV> 3 </inV> </w>", "<w> <inV> -1 </inV> </w>", "-1 is out of range"},
    {"iso-vertex empty", "<w> <inE> 5 </inE> </w>", "<w> </w>", "iso-vertex 9 has no <inV> or <inE>"},
    {"iso-vertex two places", "<w> <inE> 5 </inE> </w>", "<w> <inE> 5 </inE> <inV> 1 </inV> </w>",
     "more than one location"},
    {"iso-vertex count", "<numVertices> 10 </numVertices>", "<numVertices> 11 </numVertices>",
     "declares 11 <w> elements, found 10"},
    {"too many iso-vertices", "<numVertices> 10 </numVertices>", "<numVertices> 300 </numVertices>",
     "300 is out of range [0, 256]"},
    {"missing table", "<table>\n", "<tableX>\n", "missing element <table>", "</table>\n", "</tableX>\n"},
    {"bad encoding", "<encoding> BASE3 </encoding>", "<encoding> NONSTANDARD </encoding>", "unsupported encoding"},
    {"missing encoding", "<encoding> BASE3 </encoding>\n", "", "missing element <encoding>"},
    {"missing properties", "<tableProperties>\n<polyVertexLabelType> NegEqualsPos </polyVertexLabelType>\n"
                           "<isoPolyOrientation> NegativeOrient </isoPolyOrientation>\n</tableProperties>\n",
     "", "missing element <tableProperties>"},
    {"bad orientation", "NegativeOrient", "Sideways", "unknown orientation 'Sideways'"},
    {"missing numEntries", "<numEntries> 81 </numEntries>\n", "", "missing element <numEntries>"},
    {"numEntries not 3^n", "<numEntries> 81 </numEntries>", "<numEntries> 80 </numEntries>", "3^4 = 81"},
    {"binary numEntries", "<encoding> BASE3 </encoding>", "<encoding> BINARY </encoding>", "2^4 = 16"},
    {"fewer entries", "<s> 1 1 2 3 </s>\n", "", "declares 81 <s> entries, found 80"},
    {"more entries", "<s> 1 1 2 3 </s>\n", "<s> 1 1 2 3 </s>\n<s> 0 </s>\n", "declares 81 <s> entries, found 82"},
    {"iso id out of range", "<s> 1 4 5 6 </s>", "<s> 1 4 5 10 </s>", "entry 2: triangle 0 uses iso-vertex 10"},
    {"fewer ids", "<s> 2 5 6 8 6 9 8 </s>", "<s> 2 5 6 8 6 9 </s>", "entry 8: 2 triangles declared"},
    {"more ids", "<s> 1 4 5 6 </s>", "<s> 1 4 5 6 7 </s>", "entry 2: 1 triangles declared (3*1 = 3 iso-vertex ids), found more ('7')"},
    {"id not a number", "<s> 1 4 5 6 </s>", "<s> 1 4 five 6 </s>", "entry 2: iso-vertex id is not a non-negative integer: 'five'"},
    {"negative id", "<s> 1 4 5 6 </s>", "<s> 1 4 -5 6 </s>", "entry 2: iso-vertex id"},
    {"count not a number", "<s> 1 4 5 6 </s>", "<s> one 4 5 6 </s>", "entry 2: number of triangles"},
    {"empty entry", "<s> 1 4 5 6 </s>", "<s> </s>", "entry 2: empty"},
    {"huge count", "<s> 1 4 5 6 </s>", "<s> 99999999999 4 5 6 </s>", "entry 2: number of triangles"},
    {"element in entry", "<s> 1 4 5 6 </s>", "<s> 1 4 5 6 <x/> </s>", "entry 2: unexpected element"},
    {"mismatched tag", "<numEdges> 6 </numEdges>", "<numEdges> 6 </numEdge>", "does not match <numEdges>"},
    {"unknown entity", "<s> 1 4 5 6 </s>", "<s> 1 4 5 &six; </s>", "unknown entity &six;"},
    {"unclosed comment", "<!-- Isosurface lookup table -->", "<!-- Isosurface lookup table", "unterminated comment"},
    {"text after root", "</isotable>\n", "</isotable>\ntrailing", "text after the root element"},
    {"unquoted attribute", "<poly>", "<poly a=1>", "not quoted"},
};

std::string bad_name(const ::testing::TestParamInfo<Bad>& p) {
  std::string n = p.param.what;
  for (char& c : n)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return n + "_" + std::to_string(p.index);
}

INSTANTIATE_TEST_SUITE_P(All, XitMalformed, ::testing::ValuesIn(kBad), bad_name);

TEST(XitMalformedWhole, RootNotIsotable) {
  try {
    (void)from_text("<?xml version=\"1.0\"?>\n<table> </table>\n", "bad-input.xit");
    FAIL();
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("root element is <table>, expected <isotable>"), std::string::npos) << e.what();
  }
}

TEST(XitMalformedWhole, EmptyAndTruncatedFilesAtEveryLength) {
  const std::string good = to_text(tet_ternary());
  EXPECT_THROW(from_text(""), FormatError);
  EXPECT_THROW(from_text("   \n"), FormatError);
  // Every prefix of a good file must fail cleanly (or, at the very end, succeed).
  std::size_t step = 1;
  for (std::size_t len = 0; len + 1 < good.size(); len += step) {
    try {
      (void)from_text(good.substr(0, len), "cut.xit");
      // Only cuts inside the final newline(s) may succeed.
      EXPECT_GE(len, good.rfind("</isotable>") + 11) << "prefix of length " << len << " was accepted";
    } catch (const FormatError& e) {
      EXPECT_NE(std::string(e.what()).find("cut.xit"), std::string::npos);
    }
  }
  try {
    (void)from_text(good.substr(0, good.size() / 2), "cut.xit");
    FAIL();
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("unexpected end of file"), std::string::npos) << e.what();
  }
}

TEST(XitMalformedWhole, BinaryGarbageNeverCrashes) {
  std::string good = to_text(cube_binary());
  std::uint32_t x = 12345;
  for (int round = 0; round < 300; ++round) {
    std::string s = good;
    for (int k = 0; k < 5; ++k) {
      x = x * 1664525u + 1013904223u;
      s[x % s.size()] = static_cast<char>(x >> 24);
    }
    try {
      (void)from_text(s);
    } catch (const FormatError&) {
    }
  }
}

// ---- speed ----------------------------------------------------------------------------------

TEST(XitSpeed, CubeTernarySizedTableReadsAndWritesInMilliseconds) {
  // The size of the real thing: 6561 entries, ~40k triangles over 20 iso-vertices.
  std::vector<std::pair<std::size_t, std::vector<Triangle>>> entries;
  std::uint32_t x = 7;
  for (std::size_t e = 0; e < 6561; ++e) {
    std::vector<Triangle> tris((e * 7) % 12);
    for (auto& t : tris)
      for (auto& id : t) {
        x = x * 1664525u + 1013904223u;
        id = static_cast<std::uint8_t>((x >> 16) % 20);
      }
    entries.emplace_back(e, std::move(tris));
  }
  const IsoTable t = make_table(cube(), Labels::Ternary, Orientation::TowardNegative, entries);
  ASSERT_GT(t.triangles.size(), 35000u);
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  const std::string text = to_text(t);
  const auto t1 = clock::now();
  const IsoTable back = from_text(text);
  const auto t2 = clock::now();
  EXPECT_EQ(back, t);
  const double w = std::chrono::duration<double, std::milli>(t1 - t0).count();
  const double r = std::chrono::duration<double, std::milli>(t2 - t1).count();
  std::printf("  %zu triangles, %zu bytes: write %.2f ms, read %.2f ms\n", t.triangles.size(), text.size(), w, r);
  // Generous bounds: a shared, loaded machine; a few milliseconds is typical.
  EXPECT_LT(w, 250.0);
  EXPECT_LT(r, 250.0);
}


}  // namespace
