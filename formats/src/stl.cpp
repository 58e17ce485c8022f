// STL. Writer: binary (80-byte header, triangle count, per facet a normal computed from the
// geometry, three float vertices, a zero attribute word) or ASCII `solid` with full-precision
// coordinates. Reader: both; STL has no shared vertices, so corners are merged by exact
// coordinate equality into an indexed mesh. Facet normals are not kept (they are per facet,
// and a SurfaceMesh holds per-point normals).

#include <cmath>

#include <fmt/compile.h>
#include <fmt/format.h>

#include "detail/surface_formats.hpp"

namespace snapmc::formats::detail {

namespace {

std::array<double, 3> facet_normal(const Point3& a, const Point3& b, const Point3& c) {
  const std::array<double, 3> u{b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  const std::array<double, 3> v{c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  std::array<double, 3> n{u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
  const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  if (len > 0 && std::isfinite(len)) {
    for (double& x : n) x /= len;
  } else {
    n = {0, 0, 0};  // degenerate facet: STL readers accept a zero normal
  }
  return n;
}

bool starts_with_solid(std::string_view bytes) {
  std::size_t i = 0;
  while (i < bytes.size() && Tokens::is_space(bytes[i])) ++i;
  return bytes.substr(i, 5) == "solid" && (i + 5 == bytes.size() || Tokens::is_space(bytes[i + 5]));
}

SurfaceMesh read_binary(const std::filesystem::path& path, std::string_view bytes) {
  const std::uint32_t n = get_bytes<std::uint32_t>(bytes.data() + 80, false);
  SurfaceMesh mesh;
  mesh.triangles.reserve(n);
  PointMerger merger(mesh.points, n / 2 + 3);
  const char* p = bytes.data() + 84;
  for (std::uint32_t t = 0; t < n; ++t, p += 50) {
    std::array<std::uint32_t, 3> tri{};
    for (std::size_t k = 0; k < 3; ++k) {
      const char* q = p + 12 + 12 * k;
      const Point3 x{static_cast<double>(get_bytes<float>(q, false)), static_cast<double>(get_bytes<float>(q + 4, false)),
                     static_cast<double>(get_bytes<float>(q + 8, false))};
      tri[k] = merger.insert(x);
    }
    mesh.triangles.push_back(tri);
  }
  (void)path;
  return mesh;
}

/// Token stream over an ASCII STL with line numbers, for keyword checks with clear messages.
class AsciiStl {
 public:
  AsciiStl(const std::filesystem::path& path, std::string_view text) : path_(path), tok_(text) {}

  bool next(std::string_view& token) { return tok_.next(token); }
  std::string_view expect_any(std::string_view context) {
    std::string_view tok;
    if (!next(tok)) fail(fmt::format("unexpected end of file {} (truncated file?)", context));
    return tok;
  }
  void expect(std::string_view keyword, std::string_view context) {
    const std::string_view tok = expect_any(context);
    if (tok != keyword) fail(fmt::format("expected '{}' {}, found '{}'", keyword, context, tok));
  }
  double number(std::string_view context) {
    const std::string_view tok = expect_any(context);
    double v = 0;
    if (!parse_double(tok, v)) fail(fmt::format("expected a number {}, found '{}'", context, tok));
    return v;
  }
  /// Skips the rest of the current line (the name after `solid` / `endsolid`).
  void skip_line() { tok_.skip_line(); }
  [[noreturn]] void fail(std::string_view what) const {
    throw FormatError(fmt::format("{}: line {}: {}", path_.string(), tok_.line(), what));
  }

 private:
  const std::filesystem::path& path_;
  LineTokens tok_;
};

SurfaceMesh read_ascii(const std::filesystem::path& path, std::string_view text) {
  SurfaceMesh mesh;
  // An ASCII facet takes well over 100 bytes: a generous estimate of the point count.
  PointMerger merger(mesh.points, text.size() / 200 + 3);
  AsciiStl in(path, text);
  std::string_view tok;
  std::vector<std::uint32_t> corners;
  std::size_t facet = 0;
  bool any_solid = false;
  while (in.next(tok)) {
    if (tok != "solid") in.fail(fmt::format("expected 'solid', found '{}'", tok));
    any_solid = true;
    in.skip_line();
    for (;;) {
      tok = in.expect_any("inside 'solid' (expected 'facet' or 'endsolid')");
      if (tok == "endsolid") {
        in.skip_line();
        break;
      }
      if (tok != "facet") in.fail(fmt::format("expected 'facet' or 'endsolid', found '{}'", tok));
      const std::string ctx = fmt::format("in facet {}", facet);
      in.expect("normal", ctx);
      for (int k = 0; k < 3; ++k) (void)in.number(ctx + " normal");
      in.expect("outer", ctx);
      in.expect("loop", ctx);
      corners.clear();
      for (;;) {
        tok = in.expect_any(ctx);
        if (tok == "endloop") break;
        if (tok != "vertex") in.fail(fmt::format("expected 'vertex' or 'endloop' {}, found '{}'", ctx, tok));
        Point3 x{};
        for (double& c : x) c = in.number(ctx + " vertex");
        corners.push_back(merger.insert(x));
      }
      if (corners.size() < 3) in.fail(fmt::format("{}: {} vertices, expected at least 3", ctx, corners.size()));
      in.expect("endfacet", ctx);
      for (std::size_t k = 1; k + 1 < corners.size(); ++k)
        mesh.triangles.push_back({corners[0], corners[k], corners[k + 1]});
      ++facet;
    }
  }
  if (!any_solid) throw FormatError(fmt::format("{}: empty file, not an STL file", path.string()));
  return mesh;
}

}  // namespace

SurfaceMesh read_stl(const std::filesystem::path& path) {
  const FileBytes file = read_file_bytes(path);
  const std::string_view bytes = file.view();
  // Binary files may also begin with "solid" in their header, so the exact size of a binary
  // file decides first.
  if (bytes.size() >= 84) {
    const std::uint64_t n = get_bytes<std::uint32_t>(bytes.data() + 80, false);
    const std::uint64_t expected = 84 + 50 * n;
    if (bytes.size() == expected) return read_binary(path, bytes);
    if (!starts_with_solid(bytes)) {
      // Some exporters pad binary files; missing bytes are truncation.
      if (bytes.size() > expected) return read_binary(path, std::string_view(bytes).substr(0, expected));
      throw FormatError(fmt::format("{}: truncated binary STL: the header says {} triangles ({} bytes) but the file has "
                                    "{} bytes",
                                    path.string(), n, expected, bytes.size()));
    }
  } else if (!starts_with_solid(bytes)) {
    throw FormatError(fmt::format("{}: not an STL file: {} bytes, too short for a binary STL and no ASCII 'solid'",
                                  path.string(), bytes.size()));
  }
  return read_ascii(path, bytes);
}

namespace {

/// Binary: 80-byte title, triangle count, per facet its normal, three float corners and a zero
/// attribute word. ASCII: `solid snapmc`, facets with full-precision corners, `endsolid snapmc`.
/// Positions are per facet, so vertex runs add nothing.
class StlEncoder final : public SurfaceEncoder {
 public:
  StlEncoder(bool ascii, bool normals) : SurfaceEncoder(normals), ascii_(ascii) {}

  void header(std::string& out, std::uint64_t vertices, std::uint64_t triangles) const override {
    if (vertices > 0xffffffffu) throw FormatError(fmt::format("{} vertices; at most 2^32-1 can be indexed", vertices));
    if (ascii_) {
      out += "solid snapmc\n";
      return;
    }
    if (triangles > 0xffffffffu)
      throw FormatError(fmt::format("{} triangles; binary STL holds at most 2^32-1", triangles));
    char* h = grow(out, 84);
    std::memset(h, ' ', 80);
    static constexpr std::string_view title = "binary STL written by snapmc";
    std::memcpy(h, title.data(), title.size());
    put_le(h + 80, static_cast<std::uint32_t>(triangles));
  }
  void footer(std::string& out) const override {
    if (ascii_) out += "endsolid snapmc\n";
  }
  [[nodiscard]] bool stores_vertices() const override { return false; }

 protected:
  void encode_vertices(std::string&, std::span<const Point3>, std::span<const Normal>) const override {}

  // The corners are piece-local (or output ids with `points` the whole output): either way
  // they index `points`, so the ids are not needed.
  void encode_triangles(std::string& out, std::span<const Triangle> triangles, std::span<const Point3> points,
                        std::span<const std::uint32_t> /*ids*/) const override {
    if (ascii_) {
      put_text_facets(out, triangles, points);
    } else {
      put_binary_facets(out, triangles, points);
    }
  }

 private:
  static void put_text_facets(std::string& out, std::span<const Triangle> triangles, std::span<const Point3> points) {
    constexpr std::size_t kFacet = 3 * kMaxFloatText + 9 * kMaxDoubleText + 128;  // + the keywords
    append_lines(out, triangles.size(), kFacet, [&](char* at, std::size_t i) {
      const Triangle& t = triangles[i];
      const Point3& a = points[t[0]];
      const Point3& b = points[t[1]];
      const Point3& c = points[t[2]];
      const auto n = facet_normal(a, b, c);
      at = fmt::format_to(at, FMT_COMPILE("facet normal {} {} {}\n outer loop\n"), static_cast<float>(n[0]),
                          static_cast<float>(n[1]), static_cast<float>(n[2]));
      for (const Point3* v : {&a, &b, &c})
        at = fmt::format_to(at, FMT_COMPILE("  vertex {} {} {}\n"), (*v)[0], (*v)[1], (*v)[2]);
      return fmt::format_to(at, FMT_COMPILE(" endloop\nendfacet\n"));
    });
  }

  static void put_binary_facets(std::string& out, std::span<const Triangle> triangles, std::span<const Point3> points) {
    char* d = grow(out, 50 * triangles.size());
    for (const Triangle& t : triangles) {
      const Point3& a = points[t[0]];
      const Point3& b = points[t[1]];
      const Point3& c = points[t[2]];
      const auto n = facet_normal(a, b, c);
      for (std::size_t k = 0; k < 3; ++k) put_le(d + 4 * k, static_cast<float>(n[k]));
      std::size_t at = 12;
      for (const Point3* v : {&a, &b, &c}) {
        for (std::size_t k = 0; k < 3; ++k, at += 4) put_le(d + at, static_cast<float>((*v)[k]));
      }
      put_le(d + 48, std::uint16_t{0});
      d += 50;
    }
  }

 private:
  bool ascii_;
};

}  // namespace

std::unique_ptr<SurfaceEncoder> make_stl_encoder(bool ascii, bool normals) {
  return std::make_unique<StlEncoder>(ascii, normals);
}

void write_stl(const std::filesystem::path& path, const SurfaceMesh& mesh, bool ascii) {
  if (!ascii && mesh.triangles.size() > 0xffffffffu)
    throw FormatError(fmt::format("{}: {} triangles; binary STL holds at most 2^32-1", path.string(),
                                  mesh.triangles.size()));
  write_encoded(path, mesh, StlEncoder(ascii, !mesh.normals.empty()));
}

}  // namespace snapmc::formats::detail
