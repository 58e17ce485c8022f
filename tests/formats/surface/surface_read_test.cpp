// Reading files as other tools write them: extra elements and properties, both byte orders,
// comments, CRLF line ends, polygons, OBJ slashes and negative indices, ASCII STL.

#include <bit>

#include "surface_test_util.hpp"

namespace snapmc::formats::test {
namespace {

using ReadOthers = ScratchDir;

/// Builds binary file content value by value in a chosen byte order.
class Bytes {
 public:
  explicit Bytes(bool big_endian) : big_(big_endian) {}
  Bytes& text(std::string_view s) {
    data_.append(s);
    return *this;
  }
  template <class T>
  Bytes& put(T v) {
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    if (big_ != (std::endian::native == std::endian::big))
      for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
    data_.append(b, sizeof(T));
    return *this;
  }
  [[nodiscard]] const std::string& str() const { return data_; }

 private:
  bool big_;
  std::string data_;
};

const std::vector<Point3> kSquarePoints{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.5, 0.5, 1}};
// A square pyramid: a quad base (fan-triangulated) and four triangles.
const std::vector<std::array<std::uint32_t, 3>> kPyramidTriangles{{0, 3, 2}, {0, 2, 1}, {0, 1, 4},
                                                                  {1, 2, 4}, {2, 3, 4}, {3, 0, 4}};

TEST_F(ReadOthers, PlyAsciiWithExtraPropertiesElementsCommentsAndCrlf) {
  std::string text =
      "ply\r\n"
      "format ascii 1.0\r\n"
      "comment made by hand in the style of MeshLab\r\n"
      "obj_info a pyramid\r\n"
      "element vertex 5\r\n"
      "property float x\r\n"
      "property float y\r\n"
      "property float z\r\n"
      "property uchar red\r\n"
      "property uchar green\r\n"
      "property uchar blue\r\n"
      "property list uchar float weights\r\n"
      "property float quality\r\n"
      "element face 5\r\n"
      "property uchar flags\r\n"
      "property list uchar int vertex_index\r\n"
      "property list uchar float texcoord\r\n"
      "element edge 1\r\n"
      "property int vertex1\r\n"
      "property int vertex2\r\n"
      "end_header\r\n"
      "0 0 0 255 0 0 2 0.5 0.5 1.5\r\n"
      "1 0 0 0 255 0 0 2.5\r\n"
      "1 1 0 0 0 255 1 1 3.5\r\n"
      "0 1 0 10 10 10 3 1 2 3 4.5\r\n"
      "0.5 0.5 1 1 2 3 0 5.5\r\n"
      "0 4 0 3 2 1 0\r\n"
      "0 3 0 1 4 6 0 0 1 0 0.5 1\r\n"
      "1 3 1 2 4 0\r\n"
      "0 3 2 3 4 0\r\n"
      "7 3 3 0 4 0\r\n"
      "0 4\r\n";
  const SurfaceMesh m = read_surface(write_text("pyramid.ply", text));
  EXPECT_EQ(m.points, kSquarePoints);
  EXPECT_EQ(m.triangles, kPyramidTriangles);
  EXPECT_TRUE(m.normals.empty());
}

/// The same pyramid in binary, with float positions, uint32 indices, extra properties and a
/// list before the indices, and an extra element after the faces.
std::string binary_pyramid(bool big) {
  Bytes b(big);
  b.text("ply\n")
      .text(big ? "format binary_big_endian 1.0\n" : "format binary_little_endian 1.0\n")
      .text("comment VCGLIB generated\n")
      .text("element vertex 5\nproperty float32 x\nproperty double y\nproperty float z\n")
      .text("property float nx\nproperty float ny\nproperty float nz\n")
      .text("property ushort id\nproperty list int short extra\nproperty char s\n")
      .text("element face 5\nproperty list uint8 uint32 junk\nproperty int16 tag\n")
      .text("property list uchar uint vertex_indices\nproperty uint16 mat\n")
      .text("element material 2\nproperty double shininess\nproperty list ushort uchar name\n")
      .text("end_header\n");
  for (std::size_t i = 0; i < kSquarePoints.size(); ++i) {
    const Point3& p = kSquarePoints[i];
    b.put(static_cast<float>(p[0])).put(p[1]).put(static_cast<float>(p[2]));
    b.put(0.0f).put(static_cast<float>(i)).put(-1.0f);
    b.put(static_cast<std::uint16_t>(i)).put(static_cast<std::int32_t>(i % 3));
    for (std::size_t k = 0; k < i % 3; ++k) b.put(static_cast<std::int16_t>(-7));
    b.put(static_cast<std::int8_t>(-3));
  }
  const std::vector<std::vector<std::uint32_t>> faces{{0, 3, 2, 1}, {0, 1, 4}, {1, 2, 4}, {2, 3, 4}, {3, 0, 4}};
  for (std::size_t f = 0; f < faces.size(); ++f) {
    b.put(static_cast<std::uint8_t>(f));  // a list of f junk values, skipped
    for (std::size_t k = 0; k < f; ++k) b.put(static_cast<std::uint32_t>(0xffffffffu - k));
    b.put(static_cast<std::int16_t>(-1));
    b.put(static_cast<std::uint8_t>(faces[f].size()));
    for (const std::uint32_t v : faces[f]) b.put(v);
    b.put(static_cast<std::uint16_t>(f));
  }
  for (int k = 0; k < 2; ++k) {
    b.put(0.25 * k).put(std::uint16_t{3}).text("abc");
  }
  return b.str();
}

TEST_F(ReadOthers, PlyBinaryLittleEndianAnyTypesAndExtras) {
  const SurfaceMesh m = read_surface(write_text("le.ply", binary_pyramid(false)));
  EXPECT_EQ(m.points, kSquarePoints);
  EXPECT_EQ(m.triangles, kPyramidTriangles);
  ASSERT_EQ(m.normals.size(), 5u);
  EXPECT_EQ(m.normals[3], (std::array<float, 3>{0.0f, 3.0f, -1.0f}));
}

TEST_F(ReadOthers, PlyBinaryBigEndian) {
  const SurfaceMesh m = read_surface(write_text("be.ply", binary_pyramid(true)));
  EXPECT_EQ(m.points, kSquarePoints);
  EXPECT_EQ(m.triangles, kPyramidTriangles);
  ASSERT_EQ(m.normals.size(), 5u);
  EXPECT_EQ(m.normals[4], (std::array<float, 3>{0.0f, 4.0f, -1.0f}));
}

TEST_F(ReadOthers, PlyFacesBeforeVerticesAndPartialNormalsIgnored) {
  const std::string text =
      "ply\nformat ascii 1.0\n"
      "element face 1\nproperty list uchar int vertex_indices\n"
      "element vertex 3\nproperty double z\nproperty double y\nproperty double x\nproperty double nx\n"
      "end_header\n"
      "3 2 1 0\n"
      "3 2 1 9\n"
      "6 5 4 9\n"
      "-1e-3 +8 7.5e2 9\n";
  const SurfaceMesh m = read_surface(write_text("order.ply", text));
  EXPECT_EQ(m.points, (std::vector<Point3>{{1, 2, 3}, {4, 5, 6}, {750, 8, -1e-3}}));
  EXPECT_EQ(m.triangles, (std::vector<std::array<std::uint32_t, 3>>{{2, 1, 0}}));
  EXPECT_TRUE(m.normals.empty());  // nx alone is no normal
}

TEST_F(ReadOthers, PlyVertexOnlyPointCloud) {
  const SurfaceMesh m = read_surface(write_text(
      "cloud.ply", "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\n"
                   "end_header\n1 2 3\n4 5 6\n"));
  EXPECT_EQ(m.points.size(), 2u);
  EXPECT_TRUE(m.triangles.empty());
}

TEST_F(ReadOthers, OffWithCommentsCountsOnKeywordLineAndFaceColours) {
  const std::string text =
      "# made by hand\n"
      "OFF 5 5 8   # counts on the keyword line\n"
      "\n"
      "0 0 0\n"
      "1 0 0\n"
      "  1 1 0 # a comment after a vertex\n"
      "0 1 0\n"
      "0.5 0.5 1\n"
      "4 0 3 2 1 255 0 0\n"
      "3 0 1 4 0.5 0.5 0.5 1\n"
      "3 1 2 4\n"
      "3\t2\t3\t4\n"
      "3 3 0 4\n";
  const SurfaceMesh m = read_surface(write_text("pyramid.off", text));
  EXPECT_EQ(m.points, kSquarePoints);
  EXPECT_EQ(m.triangles, kPyramidTriangles);
}

TEST_F(ReadOthers, OffCountsOnNextLineCrlf) {
  const SurfaceMesh m = read_surface(
      write_text("tri.off", "OFF\r\n# comment\r\n3 1 0\r\n0 0 0\r\n1 0 0\r\n0 1 0\r\n3 0 1 2\r\n"));
  EXPECT_EQ(m.points.size(), 3u);
  EXPECT_EQ(m.triangles, (std::vector<std::array<std::uint32_t, 3>>{{0, 1, 2}}));
}

TEST_F(ReadOthers, NoffKeepsNormals) {
  const SurfaceMesh m = read_surface(
      write_text("tri.off", "NOFF\n3 1 3\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 1 0\n3 0 1 2\n"));
  ASSERT_EQ(m.normals.size(), 3u);
  EXPECT_EQ(m.normals[2], (std::array<float, 3>{0, 1, 0}));
}

TEST_F(ReadOthers, CoffAndCnoffIgnoreColours) {
  const SurfaceMesh c = read_surface(
      write_text("c.off", "COFF\n3 1 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n0 1 0 0 0 255 255\n3 0 1 2\n"));
  EXPECT_EQ(c.points[1], (Point3{1, 0, 0}));
  EXPECT_TRUE(c.normals.empty());
  const SurfaceMesh cn = read_surface(write_text(
      "cn.off", "CNOFF\n3 1 0\n0 0 0 0 0 1 1 0 0 1\n1 0 0 0 0 1 1 0 0 1\n0 1 0 0 0 1 1 0 0 1\n3 0 1 2\n"));
  ASSERT_EQ(cn.normals.size(), 3u);
  EXPECT_EQ(cn.normals[0], (std::array<float, 3>{0, 0, 1}));
  const SurfaceMesh st = read_surface(write_text("st.off", "STOFF\n3 1 0\n0 0 0 0 0\n1 0 0 1 0\n0 1 0 0 1\n3 0 1 2\n"));
  EXPECT_EQ(st.triangles.size(), 1u);
}

TEST_F(ReadOthers, ObjWithSlashesNegativeIndicesPolygonsAndOtherStatements) {
  const std::string text =
      "# Blender-style export\n"
      "mtllib pyramid.mtl\n"
      "o Pyramid\n"
      "v 0 0 0\n"
      "v 1 0 0 1.0\n"           // w
      "v 1 1 0 0.5 0.5 0.5\n"   // vertex colour
      "v 0 1 0\n"
      "vt 0 0\nvt 1 0\nvt 1 1\n"
      "vn 0 0 -1\n"
      "usemtl stone\n"
      "s off\n"
      "f 1/1/1 4/2/1 3/3/1 2/1/1\n"   // quad base, v/vt/vn
      "v 0.5 0.5 1\r\n"
      "vn 0 -1 0.5\n"
      "f -5//-1 -4//-1 -1//-1\n"      // negative indices, v//vn
      "g side\n"
      "f 2/2 3/3 5/1\n"               // v/vt
      "f -3 -2 -1\n"
      "f 4 1 5   # trailing comment\n"
      "l 1 2\n"
      "p 3\n";
  const SurfaceMesh m = read_surface(write_text("pyramid.obj", text));
  EXPECT_EQ(m.points, kSquarePoints);
  EXPECT_EQ(m.triangles, kPyramidTriangles);
  ASSERT_EQ(m.normals.size(), 5u);
  EXPECT_EQ(m.normals[0], (std::array<float, 3>{0, 0, -1}));    // first corner naming one wins
  EXPECT_EQ(m.normals[4], (std::array<float, 3>{0, -1, 0.5f}));
}

TEST_F(ReadOthers, ObjPerPointNormalsWithoutFaceReferences) {
  const SurfaceMesh m =
      read_surface(write_text("n.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nvn 0 0 1\nvn 1 0 0\nf 1 2 3\n"));
  ASSERT_EQ(m.normals.size(), 3u);
  EXPECT_EQ(m.normals[2], (std::array<float, 3>{1, 0, 0}));
  const SurfaceMesh k = read_surface(write_text("k.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1 2 3\n"));
  EXPECT_TRUE(k.normals.empty());  // one vn for three points: not per-point normals
}

TEST_F(ReadOthers, AsciiStlMergesSharedCorners) {
  const std::string text =
      "solid two triangles exported by some CAD tool\n"
      "  facet normal 0.000000e+00 0.000000e+00 1.000000e+00\n"
      "    outer loop\n"
      "      vertex 0.000000e+00 0.000000e+00 0.000000e+00\n"
      "      vertex 1.000000e+00 0.000000e+00 0.000000e+00\n"
      "      vertex 1.000000e+00 1.000000e+00 0.000000e+00\n"
      "    endloop\n"
      "  endfacet\n"
      "  facet normal 0 0 1\r\n"
      "    outer loop\r\n"
      "      vertex 0 0 -0\r\n"
      "      vertex 1 1 0\r\n"
      "      vertex 0 1 0\r\n"
      "    endloop\r\n"
      "  endfacet\r\n"
      "endsolid two triangles exported by some CAD tool\n"
      "solid second\n"
      "facet normal 0 0 0\nouter loop\nvertex 1 1 0\nvertex 0 1 0\nvertex 0 2 0\nvertex 1 2 0\nendloop\nendfacet\n"
      "endsolid\n";
  const SurfaceMesh m = read_surface(write_text("square.stl", text));
  EXPECT_EQ(m.points, (std::vector<Point3>{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 2, 0}, {1, 2, 0}}));
  EXPECT_EQ(m.triangles,
            (std::vector<std::array<std::uint32_t, 3>>{{0, 1, 2}, {0, 2, 3}, {2, 3, 4}, {2, 4, 5}}));
  EXPECT_TRUE(m.normals.empty());
}

TEST_F(ReadOthers, BinaryStlWhoseHeaderStartsWithSolid) {
  Bytes b(false);
  std::string header = "solid this binary header fools naive readers";
  header.resize(80, '\0');
  b.text(header).put(std::uint32_t{2});
  const float tris[2][9] = {{0, 0, 0, 1, 0, 0, 1, 1, 0}, {0, 0, 0, 1, 1, 0, 0, 1, 0}};
  for (const auto& t : tris) {
    b.put(0.0f).put(0.0f).put(1.0f);
    for (const float x : t) b.put(x);
    b.put(std::uint16_t{0x7fff});  // colour attribute some tools write
  }
  const SurfaceMesh m = read_surface(write_text("binary.stl", b.str()));
  EXPECT_EQ(m.points.size(), 4u);
  EXPECT_EQ(m.triangles, (std::vector<std::array<std::uint32_t, 3>>{{0, 1, 2}, {0, 2, 3}}));
}

TEST_F(ReadOthers, BinaryStlWithTrailingPadding) {
  Bytes b(false);
  b.text(std::string(80, 'x')).put(std::uint32_t{1});
  b.put(0.0f).put(0.0f).put(1.0f);
  for (const float x : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f}) b.put(x);
  b.put(std::uint16_t{0}).text(std::string(16, '\0'));
  const SurfaceMesh m = read_surface(write_text("padded.stl", b.str()));
  EXPECT_EQ(m.triangles.size(), 1u);
}

TEST_F(ReadOthers, WrittenBinaryStlHasComputedNormals) {
  SurfaceMesh in;
  in.points = {{0, 0, 0}, {2, 0, 0}, {0, 3, 0}, {0, 0, 0}};
  in.triangles = {{0, 1, 2}, {0, 0, 3}};  // the second is degenerate: zero normal
  const auto path = file("n.stl");
  write_surface(path, in);
  std::ifstream f(path, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  ASSERT_EQ(bytes.size(), 84u + 2 * 50u);
  EXPECT_NE(bytes.substr(0, 5), "solid");  // a binary header must not look like ASCII STL
  float n[6];
  std::memcpy(n, bytes.data() + 84, 12);
  std::memcpy(n + 3, bytes.data() + 134, 12);
  EXPECT_EQ(n[0], 0.0f);
  EXPECT_EQ(n[1], 0.0f);
  EXPECT_EQ(n[2], 1.0f);
  EXPECT_EQ(n[3], 0.0f);
  EXPECT_EQ(n[4], 0.0f);
  EXPECT_EQ(n[5], 0.0f);
}

TEST_F(ReadOthers, WrittenPlyHeaderIsTheDocumentedOne) {
  const auto path = file("h.ply");
  write_surface(path, sample_mesh(true));
  std::ifstream f(path, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const std::string header = bytes.substr(0, bytes.find("end_header\n") + 11);
  EXPECT_EQ(header,
            "ply\nformat binary_little_endian 1.0\ncomment written by snapmc\nelement vertex 5\n"
            "property double x\nproperty double y\nproperty double z\n"
            "property float nx\nproperty float ny\nproperty float nz\n"
            "element face 6\nproperty list uchar int vertex_indices\nend_header\n");
  EXPECT_EQ(bytes.size(), header.size() + 5 * 36 + 6 * 13);
}

}  // namespace
}  // namespace snapmc::formats::test
