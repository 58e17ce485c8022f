// Wavefront OBJ. Writer: `v`, `vn` (when the mesh has normals) and `f` with 1-based indices
// (`f a//a b//b c//c` with normals). Reader: `v` (extra w or colour values ignored), `vn`,
// `f` with `a`, `a/b`, `a//c` or `a/b/c` corners and negative (relative) indices, polygons
// fan-triangulated; every other statement (vt, g, o, s, usemtl, mtllib, l, p, ...) ignored.
//
// OBJ indexes normals per face corner, a mesh per point: a point takes the normal of the first
// corner that names one. If no face names normals but there are as many `vn` as `v` (a common
// export style), the i-th normal belongs to the i-th point.

#include <fmt/compile.h>
#include <fmt/format.h>

#include "detail/surface_formats.hpp"

namespace snapmc::formats::detail {

namespace {

[[noreturn]] void fail(const std::filesystem::path& path, std::size_t line, std::string_view what) {
  throw FormatError(fmt::format("{}: line {}: {}", path.string(), line, what));
}

/// Resolves a 1-based or negative (relative to the `count` defined so far) OBJ index to 0-based.
std::uint32_t resolve(const std::filesystem::path& path, std::size_t line, std::string_view token, std::string_view kind,
                      std::string_view plural, std::size_t count) {
  std::int64_t i = 0;
  if (!parse_int64(token, i)) fail(path, line, fmt::format("expected a {} index, found '{}'", kind, token));
  const auto n = static_cast<std::int64_t>(count);
  if (i == 0) fail(path, line, fmt::format("{} index 0 is invalid (OBJ indices start at 1)", kind));
  const std::int64_t r = i > 0 ? i - 1 : n + i;
  if (r < 0 || r >= n)
    fail(path, line, fmt::format("{} index {} out of range ({} {} defined so far)", kind, i, count, plural));
  return static_cast<std::uint32_t>(r);
}

}  // namespace

SurfaceMesh read_obj(const std::filesystem::path& path) {
  const FileBytes file = read_file_bytes(path);
  const std::string_view bytes = file.view();
  LineReader lines(bytes);
  SurfaceMesh mesh;
  std::vector<std::array<float, 3>> vn;
  std::vector<std::uint32_t> point_normal;  // per point: vn index + 1, 0 = none yet
  bool faces_name_normals = false;
  std::vector<std::uint32_t> corners;
  std::string_view line;
  std::string_view tok;
  while (lines.next(line)) {
    const std::size_t hash = line.find('#');
    if (hash != std::string_view::npos) line = line.substr(0, hash);
    Tokens t(line);
    std::string_view key;
    if (!t.next(key)) continue;
    const std::size_t ln = lines.line_number();
    if (key == "v" || key == "vn") {
      std::array<double, 3> c{};
      for (std::size_t k = 0; k < 3; ++k) {
        if (!t.next(tok)) fail(path, ln, fmt::format("'{}' needs 3 coordinates, found {}", key, k));
        if (!parse_double(tok, c[k])) fail(path, ln, fmt::format("'{}': expected a number, found '{}'", key, tok));
      }
      if (key == "v") {
        if (mesh.points.size() >= 0xffffffffu) fail(path, ln, "more than 2^32-1 vertices");
        mesh.points.push_back({c[0], c[1], c[2]});
      } else {
        vn.push_back({static_cast<float>(c[0]), static_cast<float>(c[1]), static_cast<float>(c[2])});
      }
    } else if (key == "f") {
      corners.clear();
      while (t.next(tok)) {
        // a, a/b, a//c, a/b/c
        const std::size_t s1 = tok.find('/');
        const std::string_view vpart = tok.substr(0, s1);
        const std::uint32_t v = resolve(path, ln, vpart, "vertex", "vertices", mesh.points.size());
        corners.push_back(v);
        if (s1 != std::string_view::npos) {
          const std::size_t s2 = tok.find('/', s1 + 1);
          if (s2 != std::string_view::npos && s2 + 1 < tok.size()) {
            const std::uint32_t n = resolve(path, ln, tok.substr(s2 + 1), "normal", "normals", vn.size());
            faces_name_normals = true;
            if (point_normal.size() < mesh.points.size()) point_normal.resize(mesh.points.size(), 0);
            if (point_normal[v] == 0) point_normal[v] = n + 1;
          }
        }
      }
      if (corners.size() < 3) fail(path, ln, fmt::format("face with {} corners, expected at least 3", corners.size()));
      for (std::size_t k = 1; k + 1 < corners.size(); ++k)
        mesh.triangles.push_back({corners[0], corners[k], corners[k + 1]});
    }
    // Other statements carry nothing a triangle mesh holds.
  }
  if (faces_name_normals) {
    point_normal.resize(mesh.points.size(), 0);
    mesh.normals.assign(mesh.points.size(), {0.0f, 0.0f, 0.0f});
    for (std::size_t i = 0; i < mesh.points.size(); ++i)
      if (point_normal[i] != 0) mesh.normals[i] = vn[point_normal[i] - 1];
  } else if (!vn.empty() && vn.size() == mesh.points.size()) {
    mesh.normals = std::move(vn);
  }
  return mesh;
}

namespace {

/// `v` lines, then `vn` lines (a section of their own), then `f` with 1-based indices
/// (`f a//a b//b c//c` with normals).
class ObjEncoder final : public SurfaceEncoder {
 public:
  explicit ObjEncoder(bool normals) : SurfaceEncoder(normals) {}

  void header(std::string& out, std::uint64_t vertices, std::uint64_t triangles) const override {
    if (vertices > 0xffffffffu) throw FormatError(fmt::format("{} vertices; at most 2^32-1 can be indexed", vertices));
    fmt::format_to(std::back_inserter(out), "# written by snapmc: {} vertices, {} triangles\n", vertices, triangles);
  }
  [[nodiscard]] bool separate_normals() const override { return has_normals(); }

 protected:
  void encode_vertices(std::string& out, std::span<const Point3> points, std::span<const Normal> /*normals*/) const override {
    append_lines(out, points.size(), 3 * kMaxDoubleText + 5, [&](char* at, std::size_t i) {
      const Point3& p = points[i];
      return fmt::format_to(at, FMT_COMPILE("v {} {} {}\n"), p[0], p[1], p[2]);
    });
  }
  void encode_normals(std::string& out, std::span<const Normal> normals) const override {
    append_lines(out, normals.size(), 3 * kMaxFloatText + 6, [&](char* at, std::size_t i) {
      const Normal& n = normals[i];
      return fmt::format_to(at, FMT_COMPILE("vn {} {} {}\n"), n[0], n[1], n[2]);
    });
  }
  void encode_triangles(std::string& out, std::span<const Triangle> triangles, std::span<const Point3> /*points*/,
                        std::span<const std::uint32_t> ids) const override {
    with_output_ids(ids, [&](auto id) { put_faces(out, triangles, id); });
  }

 private:
  template <class Id>
  void put_faces(std::string& out, std::span<const Triangle> triangles, Id id) const {
    append_lines(out, triangles.size(), 6 * kMaxIntText + 14, [&](char* at, std::size_t i) {
      const Triangle& t = triangles[i];
      const std::uint64_t a = std::uint64_t{id(t[0])} + 1;
      const std::uint64_t b = std::uint64_t{id(t[1])} + 1;
      const std::uint64_t c = std::uint64_t{id(t[2])} + 1;
      if (has_normals()) return fmt::format_to(at, FMT_COMPILE("f {}//{} {}//{} {}//{}\n"), a, a, b, b, c, c);
      return fmt::format_to(at, FMT_COMPILE("f {} {} {}\n"), a, b, c);
    });
  }
};

}  // namespace

std::unique_ptr<SurfaceEncoder> make_obj_encoder(bool normals) { return std::make_unique<ObjEncoder>(normals); }

void write_obj(const std::filesystem::path& path, const SurfaceMesh& mesh) {
  write_encoded(path, mesh, ObjEncoder(!mesh.normals.empty()));
}

}  // namespace snapmc::formats::detail
