// OFF (Geomview Object File Format), ASCII. Writer: plain `OFF`, one vertex or face per line.
// Reader: OFF with the ST/C/N prefixes (texture, colour and normal variants; colours and texture
// coordinates are ignored), '#' comments, counts on the keyword line or the next, polygons
// fan-triangulated, trailing per-face colours ignored.

#include <fmt/compile.h>
#include <fmt/format.h>

#include "detail/surface_formats.hpp"

namespace snapmc::formats::detail {

namespace {

[[noreturn]] void fail(const std::filesystem::path& path, std::size_t line, std::string_view what) {
  throw FormatError(fmt::format("{}: line {}: {}", path.string(), line, what));
}

/// The next line with content, comments removed; false at the end of the file.
bool next_content_line(LineReader& lines, std::string_view& line) {
  while (lines.next(line)) {
    const std::size_t hash = line.find('#');
    if (hash != std::string_view::npos) line = line.substr(0, hash);
    Tokens t(line);
    std::string_view first;
    if (t.next(first)) return true;
  }
  return false;
}

/// Header keyword [ST][C][N][4][n]OFF: whether the vertices carry normals.
bool off_keyword_normals(const std::filesystem::path& path, const LineReader& lines, std::string_view keyword) {
  if (keyword.size() < 3 || keyword.substr(keyword.size() - 3) != "OFF")
    fail(path, lines.line_number(), fmt::format("expected the keyword OFF (or NOFF, COFF, ...), found '{}'", keyword));
  bool normals = false;
  std::string_view prefix = keyword.substr(0, keyword.size() - 3);
  if (prefix.starts_with("ST")) prefix.remove_prefix(2);
  if (prefix.starts_with("C")) prefix.remove_prefix(1);
  if (prefix.starts_with("N")) {
    normals = true;
    prefix.remove_prefix(1);
  }
  if (prefix == "4" || prefix == "n" || prefix == "4n")
    fail(path, lines.line_number(), fmt::format("'{}': only 3-dimensional OFF files are supported", keyword));
  if (!prefix.empty()) fail(path, lines.line_number(), fmt::format("unknown OFF keyword '{}'", keyword));
  return normals;
}

struct OffHeader {
  bool normals = false;
  std::size_t nv = 0;
  std::size_t nf = 0;
};

/// The keyword (optional in Geomview's spec, so a first line that starts with a number is taken
/// as the counts) and the counts 'vertices faces edges', on `line` or the lines after it.
OffHeader read_off_header(const std::filesystem::path& path, LineReader& lines, std::string_view line) {
  OffHeader h;
  Tokens head(line);
  std::string_view keyword;
  (void)head.next(keyword);
  std::vector<std::string_view> counts;
  std::int64_t probe = 0;
  if (parse_int64(keyword, probe)) {
    counts.push_back(keyword);
  } else {
    h.normals = off_keyword_normals(path, lines, keyword);
  }
  std::string_view tok;
  while (head.next(tok)) {
    if (tok == "BINARY") fail(path, lines.line_number(), "binary OFF is not supported");
    counts.push_back(tok);
  }
  while (counts.size() < 3) {
    if (!next_content_line(lines, line))
      fail(path, lines.line_number(), "unexpected end of file: expected the counts 'vertices faces edges'");
    Tokens t(line);
    while (t.next(tok)) counts.push_back(tok);
  }
  if (counts.size() > 3) fail(path, lines.line_number(), fmt::format("unexpected '{}' after the counts", counts[3]));
  std::array<std::int64_t, 3> n{};
  static constexpr std::array<std::string_view, 3> count_names{"vertex", "face", "edge"};
  for (std::size_t k = 0; k < 3; ++k) {
    if (!parse_int64(counts[k], n[k]) || n[k] < 0)
      fail(path, lines.line_number(),
           fmt::format("{} count must be a non-negative integer, found '{}'", count_names[k], counts[k]));
  }
  if (n[0] > 0xffffffffll) fail(path, lines.line_number(), fmt::format("{} vertices; at most 2^32-1 are supported", n[0]));
  h.nv = static_cast<std::size_t>(n[0]);
  h.nf = static_cast<std::size_t>(n[1]);
  return h;
}

/// `nv` vertex lines: x y z, then nx ny nz for NOFF.
void read_off_vertices(const std::filesystem::path& path, LineReader& lines, const OffHeader& h,
                       std::size_t file_size, SurfaceMesh& mesh) {
  const std::size_t nv = h.nv;
  // Each vertex needs a line of at least 6 characters: bounds the reservation by the file size.
  mesh.points.reserve(std::min(nv, file_size / 6 + 1));
  if (h.normals) mesh.normals.reserve(std::min(nv, file_size / 6 + 1));
  const std::size_t ncoord = h.normals ? 6 : 3;
  std::string_view line;
  std::string_view tok;
  for (std::size_t i = 0; i < nv; ++i) {
    if (!next_content_line(lines, line))
      fail(path, lines.line_number(), fmt::format("unexpected end of file: found {} of {} vertices", i, nv));
    Tokens t(line);
    std::array<double, 6> v{};
    for (std::size_t k = 0; k < ncoord; ++k) {
      if (!t.next(tok))
        fail(path, lines.line_number(),
             fmt::format("vertex {}: expected {} numbers, found {}", i, ncoord, k));
      if (!parse_double(tok, v[k]))
        fail(path, lines.line_number(), fmt::format("vertex {}: expected a number, found '{}'", i, tok));
    }
    mesh.points.push_back({v[0], v[1], v[2]});
    if (h.normals) mesh.normals.push_back({static_cast<float>(v[3]), static_cast<float>(v[4]), static_cast<float>(v[5])});
  }
}

/// `nf` face lines: corner count, vertex indices, then an optional colour (ignored); polygons
/// are fan-triangulated.
void read_off_faces(const std::filesystem::path& path, LineReader& lines, const OffHeader& h, std::size_t file_size,
                    SurfaceMesh& mesh) {
  const std::size_t nv = h.nv;
  const std::size_t nf = h.nf;
  mesh.triangles.reserve(std::min(nf, file_size / 8 + 1));
  std::vector<std::uint32_t> corners;
  std::string_view line;
  std::string_view tok;
  for (std::size_t f = 0; f < nf; ++f) {
    if (!next_content_line(lines, line))
      fail(path, lines.line_number(), fmt::format("unexpected end of file: found {} of {} faces", f, nf));
    Tokens t(line);
    std::int64_t count = 0;
    (void)t.next(tok);
    if (!parse_int64(tok, count))
      fail(path, lines.line_number(), fmt::format("face {}: expected the corner count, found '{}'", f, tok));
    if (count < 3) fail(path, lines.line_number(), fmt::format("face {}: {} corners, expected at least 3", f, count));
    corners.clear();
    for (std::int64_t k = 0; k < count; ++k) {
      std::int64_t v = 0;
      if (!t.next(tok))
        fail(path, lines.line_number(), fmt::format("face {}: expected {} vertex indices, found {}", f, count, k));
      if (!parse_int64(tok, v))
        fail(path, lines.line_number(), fmt::format("face {}: expected a vertex index, found '{}'", f, tok));
      if (v < 0 || static_cast<std::uint64_t>(v) >= nv)
        fail(path, lines.line_number(),
             fmt::format("face {}: vertex index {} out of range (the file has {} vertices)", f, v, nv));
      corners.push_back(static_cast<std::uint32_t>(v));
    }
    // Anything after the indices is a face colour: ignored.
    for (std::size_t k = 1; k + 1 < corners.size(); ++k) mesh.triangles.push_back({corners[0], corners[k], corners[k + 1]});
  }
}

}  // namespace

SurfaceMesh read_off(const std::filesystem::path& path) {
  const FileBytes file = read_file_bytes(path);
  const std::string_view bytes = file.view();
  LineReader lines(bytes);
  std::string_view line;
  if (!next_content_line(lines, line)) throw FormatError(fmt::format("{}: empty file, not an OFF file", path.string()));
  const OffHeader h = read_off_header(path, lines, line);
  SurfaceMesh mesh;
  read_off_vertices(path, lines, h, bytes.size(), mesh);
  read_off_faces(path, lines, h, bytes.size(), mesh);
  return mesh;
}

namespace {

/// Plain `OFF`: the counts, one vertex per line, one `3 a b c` face per line; no normals.
class OffEncoder final : public SurfaceEncoder {
 public:
  explicit OffEncoder(bool normals) : SurfaceEncoder(normals) {}

  void header(std::string& out, std::uint64_t vertices, std::uint64_t triangles) const override {
    if (vertices > 0xffffffffu) throw FormatError(fmt::format("{} vertices; at most 2^32-1 can be indexed", vertices));
    fmt::format_to(std::back_inserter(out), "OFF\n{} {} 0\n", vertices, triangles);
  }

 protected:
  void encode_vertices(std::string& out, std::span<const Point3> points, std::span<const Normal> /*normals*/) const override {
    append_lines(out, points.size(), 3 * kMaxDoubleText + 3, [&](char* at, std::size_t i) {
      const Point3& p = points[i];
      return fmt::format_to(at, FMT_COMPILE("{} {} {}\n"), p[0], p[1], p[2]);
    });
  }

  void encode_triangles(std::string& out, std::span<const Triangle> triangles, std::span<const Point3> /*points*/,
                        std::span<const std::uint32_t> ids) const override {
    with_output_ids(ids, [&](auto id) { put_faces(out, triangles, id); });
  }

 private:
  template <class Id>
  static void put_faces(std::string& out, std::span<const Triangle> triangles, Id id) {
    append_lines(out, triangles.size(), 3 * kMaxIntText + 5, [&](char* at, std::size_t i) {
      const Triangle& t = triangles[i];
      return fmt::format_to(at, FMT_COMPILE("3 {} {} {}\n"), id(t[0]), id(t[1]), id(t[2]));
    });
  }
};

}  // namespace

std::unique_ptr<SurfaceEncoder> make_off_encoder(bool normals) { return std::make_unique<OffEncoder>(normals); }

void write_off(const std::filesystem::path& path, const SurfaceMesh& mesh) {
  write_encoded(path, mesh, OffEncoder(!mesh.normals.empty()));
}

}  // namespace snapmc::formats::detail
