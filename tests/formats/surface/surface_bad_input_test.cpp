// Every reader on bad input: FormatError naming the file and the line / element / field.

#include <bit>

#include "surface_test_util.hpp"

namespace snapmc::formats::test {
namespace {

struct Bad {
  const char* name;
  const char* file;
  std::string content;
  std::vector<std::string> fragments;  // besides the file name
};

void PrintTo(const Bad& b, std::ostream* os) { *os << b.name; }

std::string le32(std::uint32_t v) {
  std::string s(4, '\0');
  for (int i = 0; i < 4; ++i) s[static_cast<std::size_t>(i)] = static_cast<char>((v >> (8 * i)) & 0xff);
  return s;
}
std::string f32(float v) { return le32(std::bit_cast<std::uint32_t>(v)); }
std::string f64(double v) {
  const auto u = std::bit_cast<std::uint64_t>(v);
  return le32(static_cast<std::uint32_t>(u)) + le32(static_cast<std::uint32_t>(u >> 32));
}

const std::string kPlyAsciiHead =
    "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
    "element face 1\nproperty list uchar int vertex_indices\nend_header\n";  // 9 header lines
const std::string kPlyBinHead =
    "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty double x\nproperty double y\n"
    "property double z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
std::string ply_bin_vertices(int n) {
  std::string s;
  for (int i = 0; i < n; ++i) s += f64(i) + f64(0.5) + f64(-1);
  return s;
}
std::string ply_bin_face(std::uint32_t a, std::uint32_t b, std::uint32_t c) {
  return std::string(1, '\3') + le32(a) + le32(b) + le32(c);
}

std::string stl_binary(std::uint32_t declared, std::uint32_t actual) {
  std::string s(80, ' ');
  s += le32(declared);
  for (std::uint32_t t = 0; t < actual; ++t) {
    for (int k = 0; k < 12; ++k) s += f32(static_cast<float>(k));
    s += std::string(2, '\0');
  }
  return s;
}

const std::string kStlFacet = "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n";

std::vector<Bad> bad_inputs() {
  return {
      // ---- PLY header
      {"ply_empty", "a.ply", "", {"empty"}},
      {"ply_magic", "a.ply", "plx\nformat ascii 1.0\nend_header\n", {"not a PLY file"}},
      {"ply_no_end_header", "a.ply", "ply\nformat ascii 1.0\nelement vertex 0\n", {"end_header"}},
      {"ply_no_format", "a.ply", "ply\nelement vertex 0\nproperty float x\nend_header\n", {"format"}},
      {"ply_unknown_format", "a.ply", "ply\nformat binary_middle_endian 1.0\nend_header\n",
       {"header line 2", "binary_middle_endian"}},
      {"ply_unknown_type", "a.ply",
       "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty quad y\nend_header\n",
       {"header line 5", "unknown property type 'quad'"}},
      {"ply_unknown_list_type", "a.ply",
       "ply\nformat ascii 1.0\nelement face 1\nproperty list uchar long vertex_indices\nend_header\n",
       {"header line 4", "'long'"}},
      {"ply_float_list_count", "a.ply",
       "ply\nformat ascii 1.0\nelement face 1\nproperty list float int vertex_indices\nend_header\n",
       {"header line 4", "count type"}},
      {"ply_float_indices", "a.ply",
       "ply\nformat ascii 1.0\nelement face 1\nproperty list uchar float vertex_indices\nend_header\n",
       {"face", "vertex_indices", "integers"}},
      {"ply_property_before_element", "a.ply", "ply\nformat ascii 1.0\nproperty float x\nend_header\n",
       {"header line 3", "before any element"}},
      {"ply_bad_element_count", "a.ply", "ply\nformat ascii 1.0\nelement vertex lots\nend_header\n",
       {"header line 3", "vertex", "'lots'"}},
      {"ply_negative_element_count", "a.ply", "ply\nformat ascii 1.0\nelement vertex -3\nend_header\n",
       {"header line 3", "'-3'"}},
      {"ply_unknown_keyword", "a.ply", "ply\nformat ascii 1.0\nelemnt vertex 3\nend_header\n",
       {"header line 3", "'elemnt'"}},
      {"ply_vertex_without_z", "a.ply",
       "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n1 2\n",
       {"vertex", "'z'"}},
      {"ply_face_without_indices", "a.ply",
       "ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int corners\nend_header\n3 0 1 2\n",
       {"face", "vertex_indices"}},
      {"ply_duplicate_element", "a.ply",
       "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nelement vertex 0\nend_header\n",
       {"header line 5", "twice"}},
      // ---- PLY ASCII body
      {"ply_ascii_non_number", "a.ply", kPlyAsciiHead + "0 0 0\n1 zero 0\n0 1 0\n3 0 1 2\n",
       {"line 11", "element 'vertex' 1", "property 'y'", "'zero'"}},
      {"ply_ascii_truncated", "a.ply", kPlyAsciiHead + "0 0 0\n1 0 0\n",
       {"end of file", "element 'vertex' 2 of 3"}},
      {"ply_ascii_truncated_face", "a.ply", kPlyAsciiHead + "0 0 0\n1 0 0\n0 1 0\n3 0 1",
       {"end of file", "element 'face' 0 of 1", "vertex_indices"}},
      {"ply_ascii_index_out_of_range", "a.ply", kPlyAsciiHead + "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n",
       {"line 13", "element 'face' 0", "index 3 out of range", "3 vertices"}},
      {"ply_ascii_negative_index", "a.ply", kPlyAsciiHead + "0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n",
       {"line 13", "index -1 out of range"}},
      {"ply_ascii_fractional_index", "a.ply", kPlyAsciiHead + "0 0 0\n1 0 0\n0 1 0\n3 0 1.5 2\n",
       {"index 1.5"}},
      {"ply_ascii_two_corners", "a.ply", kPlyAsciiHead + "0 0 0\n1 0 0\n0 1 0\n2 0 1\n",
       {"element 'face' 0", "2 corners"}},
      {"ply_ascii_bad_list_length", "a.ply", kPlyAsciiHead + "0 0 0\n1 0 0\n0 1 0\n-3 0 1 2\n",
       {"element 'face' 0", "invalid length"}},
      {"ply_ascii_extra_data", "a.ply", kPlyAsciiHead + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1 2\n",
       {"line 14", "after the last element"}},
      // ---- PLY binary body
      {"ply_binary_truncated_vertices", "a.ply", kPlyBinHead + ply_bin_vertices(2) + "\1\2",
       {"truncated", "vertex"}},
      {"ply_binary_truncated_face", "a.ply", kPlyBinHead + ply_bin_vertices(3) + ply_bin_face(0, 1, 2).substr(0, 9),
       {"truncated", "element 'face' 0 of 1", "vertex_indices"}},
      {"ply_binary_index_out_of_range", "a.ply", kPlyBinHead + ply_bin_vertices(3) + ply_bin_face(0, 7, 2),
       {"element 'face' 0", "index 7 out of range"}},
      {"ply_binary_negative_index", "a.ply", kPlyBinHead + ply_bin_vertices(3) + ply_bin_face(0, 0xffffffffu, 2),
       {"element 'face' 0", "index -1 out of range"}},
      {"ply_binary_trailing_bytes", "a.ply", kPlyBinHead + ply_bin_vertices(3) + ply_bin_face(0, 1, 2) + "xyz",
       {"3 bytes after the last element"}},
      {"ply_binary_huge_count", "a.ply",
       "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000000\nproperty double x\nproperty double y\n"
       "property double z\nend_header\n" + ply_bin_vertices(1),
       {"vertex", "4000000000000", "supported"}},
      {"ply_binary_count_beyond_file", "a.ply",
       "ply\nformat binary_little_endian 1.0\nelement vertex 1000000\nproperty double x\nproperty double y\n"
       "property double z\nend_header\n" + ply_bin_vertices(1),
       {"truncated", "'vertex'", "1000000"}},
      // ---- OFF
      {"off_empty", "a.off", "# only a comment\n", {"empty"}},
      {"off_bad_keyword", "a.off", "OFFF\n3 1 0\n", {"line 1", "'OFFF'"}},
      {"off_keyword_typo", "a.off", "XOFF\n3 1 0\n", {"line 1", "unknown OFF keyword 'XOFF'"}},
      {"off_4d", "a.off", "4OFF\n3 1 0\n", {"line 1", "3-dimensional"}},
      {"off_binary", "a.off", "OFF BINARY\n", {"line 1", "binary"}},
      {"off_missing_counts", "a.off", "OFF\n3 1\n", {"end of file", "counts"}},
      {"off_bad_count", "a.off", "OFF\n3 one 0\n0 0 0\n", {"line 2", "face count", "'one'"}},
      {"off_too_many_counts", "a.off", "OFF\n3 1 0 7\n", {"line 2", "'7'"}},
      {"off_truncated_vertices", "a.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n", {"found 2 of 3 vertices"}},
      {"off_short_vertex", "a.off", "OFF\n3 1 0\n0 0 0\n1 0\n0 1 0\n3 0 1 2\n", {"line 4", "vertex 1", "3 numbers"}},
      {"off_non_number", "a.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 one 0\n3 0 1 2\n",
       {"line 5", "vertex 2", "'one'"}},
      {"off_truncated_faces", "a.off", "OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", {"found 1 of 2 faces"}},
      {"off_index_out_of_range", "a.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n",
       {"line 6", "face 0", "index 3 out of range"}},
      {"off_negative_index", "a.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n", {"line 6", "index -1"}},
      {"off_two_corners", "a.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n", {"line 6", "face 0", "2 corners"}},
      {"off_missing_indices", "a.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4 0 1 2\n",
       {"line 6", "face 0", "expected 4 vertex indices, found 3"}},
      {"off_non_integer_index", "a.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1.0 2\n",
       {"line 6", "face 0", "'1.0'"}},
      {"off_noff_missing_normal", "a.off", "NOFF\n3 1 0\n0 0 0 0 0 1\n1 0 0 0 0\n0 1 0 0 0 1\n3 0 1 2\n",
       {"line 4", "vertex 1", "6 numbers"}},
      // ---- OBJ
      {"obj_index_zero", "a.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", {"line 4", "index 0"}},
      {"obj_index_out_of_range", "a.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n",
       {"line 4", "vertex index 4 out of range", "3 vertices defined"}},
      {"obj_forward_reference", "a.obj", "v 0 0 0\nv 1 0 0\nf 1 2 3\nv 0 1 0\n", {"line 3", "index 3 out of range"}},
      {"obj_negative_out_of_range", "a.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n",
       {"line 4", "vertex index -4 out of range"}},
      {"obj_normal_out_of_range", "a.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//2 3//1\n",
       {"line 5", "normal index 2 out of range"}},
      {"obj_non_number_vertex", "a.obj", "v 0 0 0\nv 1 O 0\n", {"line 2", "'O'"}},
      {"obj_short_vertex", "a.obj", "v 0 0 0\nv 1 0\n", {"line 2", "3 coordinates, found 2"}},
      {"obj_short_normal", "a.obj", "vn 0 0\n", {"line 1", "'vn'", "found 2"}},
      {"obj_two_corners", "a.obj", "v 0 0 0\nv 1 0 0\nf 1 2\n", {"line 3", "2 corners"}},
      {"obj_junk_index", "a.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 a 3\n", {"line 4", "'a'"}},
      {"obj_empty_vertex_part", "a.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 /2/3 3\n", {"line 4", "vertex index"}},
      // ---- STL
      {"stl_empty", "a.stl", "", {"not an STL file"}},
      {"stl_short_garbage", "a.stl", "hello", {"not an STL file", "5 bytes"}},
      {"stl_truncated_binary", "a.stl", stl_binary(3, 2), {"truncated binary STL", "3 triangles", "234 bytes"}},
      {"stl_truncated_binary_header", "a.stl", stl_binary(1, 0).substr(0, 60) + std::string(30, 'x'),
       {"truncated binary STL"}},
      {"stl_ascii_no_endsolid", "a.stl", "solid x\n" + kStlFacet, {"end of file", "truncated"}},
      {"stl_ascii_truncated_facet", "a.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n",
       {"facet 0", "end of file"}},
      {"stl_ascii_non_number", "a.stl", "solid x\n" + kStlFacet + "facet normal 0 0 1\nouter loop\nvertex 0 x 0\n",
       {"line 11", "facet 1 vertex", "'x'"}},
      {"stl_ascii_bad_keyword", "a.stl", "solid x\nfacet normal 0 0 1\nouter loops\n",
       {"line 3", "expected 'loop'", "'loops'"}},
      {"stl_ascii_two_vertices", "a.stl",
       "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\nendfacet\nendsolid\n",
       {"line 6", "facet 0", "2 vertices"}},
      {"stl_ascii_junk_between_solids", "a.stl", "solid x\n" + kStlFacet + "endsolid x\njunk\n",
       {"line 10", "expected 'solid'", "'junk'"}},
      {"stl_ascii_junk_in_solid", "a.stl", "solid x\n" + kStlFacet + "facett\n",
       {"line 9", "expected 'facet' or 'endsolid'", "'facett'"}},
  };
}

class BadInput : public ScratchDir, public ::testing::WithParamInterface<Bad> {};

TEST_P(BadInput, ThrowsFormatErrorNamingFileAndPlace) {
  const Bad& b = GetParam();
  const auto path = write_text(b.file, b.content);
  try {
    (void)read_surface(path);
    FAIL() << "no exception";
  } catch (const FormatError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path.string()), std::string::npos) << msg;
    for (const std::string& frag : b.fragments) EXPECT_NE(msg.find(frag), std::string::npos) << "'" << frag << "' not in: " << msg;
  } catch (const std::exception& e) {
    FAIL() << "not a FormatError: " << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(Readers, BadInput, ::testing::ValuesIn(bad_inputs()),
                         [](const ::testing::TestParamInfo<Bad>& p) { return std::string(p.param.name); });

// Every truncation of valid files fails cleanly (FormatError), never crashes or reads past the end.
class Truncation : public ScratchDir, public ::testing::WithParamInterface<std::pair<const char*, bool>> {};

TEST_P(Truncation, EveryPrefixOfAValidFileFailsCleanly) {
  const auto [ext, ascii] = GetParam();
  const bool stl = std::string_view(ext) == ".stl";
  const bool obj = std::string_view(ext) == ".obj";  // no counts: a cut between lines is undetectable
  const auto full = file(std::string("full") + ext);
  write_surface(full, stl ? float_mesh() : sample_mesh(true), WriteOptions{ascii});
  std::ifstream f(full, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  std::size_t accepted = 0;
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    const auto part = write_text(std::string("part") + ext, std::string_view(bytes).substr(0, n));
    try {
      const SurfaceMesh m = read_surface(part);
      // ASCII files cut inside the last number or after the last complete line still parse.
      ++accepted;
      if (!obj) {
        EXPECT_EQ(m.triangles.size(), 6u) << "prefix " << n;
      }
    } catch (const FormatError& e) {
      EXPECT_NE(std::string(e.what()).find(part.string()), std::string::npos);
    }
  }
  if (!ascii && !obj && std::string_view(ext) != ".off") {
    EXPECT_EQ(accepted, 0u);  // binary: every missing byte is detected
  } else if (!obj) {
    EXPECT_LT(accepted, 24u);  // only a cut within the final newline or `endsolid` name
  }
}

INSTANTIATE_TEST_SUITE_P(Formats, Truncation,
                         ::testing::Values(std::pair{".ply", false}, std::pair{".ply", true}, std::pair{".off", false},
                                           std::pair{".obj", false}, std::pair{".stl", false},
                                           std::pair{".stl", true}),
                         [](const auto& p) {
                           return std::string(p.param.first + 1) + (p.param.second ? "_ascii" : "_binary");
                         });

using ReadErrors = ScratchDir;

TEST_F(ReadErrors, MissingFileAndDirectory) {
  EXPECT_TRUE(throws_format_error([&] { (void)read_surface(file("nope.ply")); }, {"nope.ply", "cannot open"}));
  std::filesystem::create_directory(file("dir.obj"));
  EXPECT_TRUE(throws_format_error([&] { (void)read_surface(file("dir.obj")); }, {"dir.obj", "directory"}));
  EXPECT_TRUE(throws_format_error([&] { (void)read_surface(write_text("mesh.xyz", "1 2 3\n")); }, {"mesh.xyz", ".xyz"}));
}

TEST_F(ReadErrors, WriterRefusesInvalidMeshes) {
  SurfaceMesh m = sample_mesh(false);
  m.triangles.push_back({0, 1, 5});
  for (const char* ext : {".ply", ".off", ".obj", ".stl"}) {
    const auto path = file(std::string("bad") + ext);
    EXPECT_TRUE(throws_format_error([&] { write_surface(path, m); }, {path.string(), "triangle 6", "point 5"}));
  }
  SurfaceMesh n = sample_mesh(true);
  n.normals.pop_back();
  EXPECT_TRUE(throws_format_error([&] { write_surface(file("n.ply"), n); }, {"n.ply", "4 normals for 5 points"}));
  EXPECT_TRUE(entries().empty());
}

}  // namespace
}  // namespace snapmc::formats::test
