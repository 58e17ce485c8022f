// Surface files in pieces: the encoders' shared argument checks, the whole-mesh writer every
// format's write_* is, and StreamedSurfaceWriter (spill files assembled on finish()).

#include <snapmc/formats/surface_stream.hpp>

#include <algorithm>
#include <optional>
#include <stdexcept>

#include <fmt/format.h>

#include "detail/surface_formats.hpp"
#include "detail/temp_file.hpp"

namespace snapmc::formats {

namespace {

// Elements per encoder call and buffer size before a write: big enough that calls and system
// calls cost nothing, small enough that memory stays a few MiB whatever the surface's size.
constexpr std::size_t kRun = std::size_t{1} << 15;
constexpr std::size_t kFlush = std::size_t{1} << 22;

/// Calls f(offset, count) for consecutive runs of at most kRun of n elements.
template <class F>
void for_runs(std::size_t n, F&& f) {
  for (std::size_t i = 0; i < n; i += kRun) f(i, std::min(kRun, n - i));
}

template <class T>
std::span<const T> run_of(std::span<const T> all, std::size_t offset, std::size_t count) {
  return all.empty() ? all : all.subspan(offset, count);
}

/// The largest corner index of `triangles` (0 for none): one branch-free pass.
std::uint32_t max_corner(std::span<const SurfaceEncoder::Triangle> triangles) {
  std::uint32_t m = 0;
  for (const auto& t : triangles) m = std::max({m, t[0], t[1], t[2]});
  return m;
}

}  // namespace

std::unique_ptr<SurfaceEncoder> SurfaceEncoder::make(SurfaceFormat format, const WriteOptions& options, bool normals) {
  switch (format) {
    case SurfaceFormat::Ply: return detail::make_ply_encoder(options.ascii, normals);
    case SurfaceFormat::Off: return detail::make_off_encoder(normals);
    case SurfaceFormat::Obj: return detail::make_obj_encoder(normals);
    case SurfaceFormat::Stl: return detail::make_stl_encoder(options.ascii, normals);
    case SurfaceFormat::Vtp: break;
  }
  // VTP arrays are one base64 run each behind a byte-count header (ASCII: lines broken by the
  // position in the whole array), so a piece's bytes depend on everything before it.
  throw FormatError("VTP surfaces cannot be written in pieces (streamed or distributed); write .ply, .stl, .off or "
                    ".obj, or the whole mesh with write_surface");
}

void SurfaceEncoder::vertices(std::string& out, std::span<const Point3> points, std::span<const Normal> normals) const {
  if (normals.size() != (normals_ ? points.size() : 0))
    throw std::invalid_argument(fmt::format("SurfaceEncoder::vertices: {} normals for {} points of a surface {} normals",
                                            normals.size(), points.size(), normals_ ? "with" : "without"));
  encode_vertices(out, points, normals);
}

void SurfaceEncoder::normals(std::string& out, std::span<const Normal> normals) const {
  if (normals_) encode_normals(out, normals);
}

void SurfaceEncoder::triangles(std::string& out, const SurfaceMesh& piece, std::span<const std::uint32_t> ids) const {
  if (ids.size() != piece.points.size())
    throw std::invalid_argument(fmt::format("SurfaceEncoder::triangles: {} ids for {} piece points", ids.size(),
                                            piece.points.size()));
  if (ids.empty() && !piece.triangles.empty())
    throw std::invalid_argument("SurfaceEncoder::triangles: triangles in a piece without points");
  triangles(out, piece.triangles, piece.points, ids);
}

void SurfaceEncoder::triangles(std::string& out, std::span<const Triangle> triangles, std::span<const Point3> points,
                               std::span<const std::uint32_t> ids) const {
  if (!ids.empty() && !stores_vertices() && points.size() != ids.size())
    throw std::invalid_argument(fmt::format("SurfaceEncoder::triangles: {} ids for {} points", ids.size(), points.size()));
  const bool bounded = !ids.empty() || !stores_vertices();
  const std::size_t bound = ids.empty() ? points.size() : ids.size();
  if (bounded && !triangles.empty() && max_corner(triangles) >= bound)
    throw std::invalid_argument(fmt::format("SurfaceEncoder::triangles: corner index {} out of range ({} points)",
                                            max_corner(triangles), bound));
  encode_triangles(out, triangles, points, ids);
}

void SurfaceEncoder::footer(std::string& /*out*/) const {}

}  // namespace snapmc::formats

namespace snapmc::formats::detail {

void write_encoded(const std::filesystem::path& path, const SurfaceMesh& mesh, const SurfaceEncoder& encoder) {
  TempFile file(path, "tmp");
  std::string buf;
  buf.reserve(2 * kFlush);
  auto maybe_flush = [&] {
    if (buf.size() >= kFlush) {
      file.write(buf);
      buf.clear();
    }
  };
  const std::span<const Point3> points(mesh.points);
  const std::span<const SurfaceEncoder::Normal> normals =
      encoder.has_normals() ? std::span<const SurfaceEncoder::Normal>(mesh.normals) : std::span<const SurfaceEncoder::Normal>();
  encoder.header(buf, mesh.points.size(), mesh.triangles.size());
  if (encoder.stores_vertices()) {
    for_runs(points.size(), [&](std::size_t i, std::size_t n) {
      encoder.vertices(buf, points.subspan(i, n), run_of(normals, i, n));
      maybe_flush();
    });
  }
  if (encoder.separate_normals()) {
    for_runs(normals.size(), [&](std::size_t i, std::size_t n) {
      encoder.normals(buf, normals.subspan(i, n));
      maybe_flush();
    });
  }
  const std::span<const SurfaceEncoder::Triangle> triangles(mesh.triangles);
  for_runs(triangles.size(), [&](std::size_t i, std::size_t n) {
    encoder.triangles(buf, triangles.subspan(i, n), points, {});
    maybe_flush();
  });
  encoder.footer(buf);
  file.write(buf);
  file.commit();
}

}  // namespace snapmc::formats::detail

namespace snapmc::formats {

namespace {

/// One section's bytes on their way to a temporary file.
class Spill {
 public:
  Spill(const std::filesystem::path& target, std::string_view tag) : file_(target, tag) { buf_.reserve(2 * kFlush); }
  std::string& buffer() { return buf_; }
  void maybe_flush() {
    if (buf_.size() >= kFlush) flush();
  }
  void flush() {
    file_.write(buf_);
    buf_.clear();
  }
  [[nodiscard]] const detail::TempFile& file() const { return file_; }

 private:
  detail::TempFile file_;
  std::string buf_;
};

}  // namespace

struct StreamedSurfaceWriter::State {
  std::filesystem::path path;
  std::unique_ptr<SurfaceEncoder> encoder;
  bool binary_stl = false;  // the one format with a triangle limit below the 2^32-1 vertex ids
  bool normals = false;
  // Sections in file order; absent when the format has no bytes there.
  std::optional<Spill> vertices, normal_lines, triangles;
  std::uint64_t num_vertices = 0;
  std::uint64_t num_triangles = 0;
  bool finished = false;
  bool broken = false;  // a write failed: the spills are incomplete

  [[noreturn]] void fail(std::string_view what) const {
    throw FormatError(fmt::format("{}: {}", path.string(), what));
  }
  void check_usable(const char* call) const {
    if (finished) throw std::logic_error(fmt::format("StreamedSurfaceWriter::{} after finish() ({})", call, path.string()));
    if (broken) fail("an earlier write failed; the file cannot be completed");
  }
  /// Runs `f`, marking the writer broken if it throws (a spill may hold part of a run).
  template <class F>
  void guarded(F&& f) {
    try {
      f();
    } catch (...) {
      broken = true;
      throw;
    }
  }
};

StreamedSurfaceWriter::StreamedSurfaceWriter(std::filesystem::path path, const WriteOptions& options, bool normals)
    : state_(std::make_unique<State>()) {
  State& s = *state_;
  s.path = std::move(path);
  s.normals = normals;
  const SurfaceFormat format = surface_format_from_path(s.path);
  s.binary_stl = format == SurfaceFormat::Stl && !options.ascii;
  if (format == SurfaceFormat::Vtp)
    s.fail("VTP surfaces cannot be streamed (every array is one base64 run); write .ply, .stl, .off or .obj");
  s.encoder = SurfaceEncoder::make(format, options, normals);
  // Created now, so an unwritable directory fails before any meshing.
  if (s.encoder->stores_vertices()) s.vertices.emplace(s.path, "vertices-tmp");
  if (s.encoder->separate_normals()) s.normal_lines.emplace(s.path, "normals-tmp");
  s.triangles.emplace(s.path, "triangles-tmp");
}

StreamedSurfaceWriter::~StreamedSurfaceWriter() = default;  // the spills remove themselves

std::uint64_t StreamedSurfaceWriter::num_vertices() const { return state_->num_vertices; }
std::uint64_t StreamedSurfaceWriter::num_triangles() const { return state_->num_triangles; }

void StreamedSurfaceWriter::vertices(std::span<const Point3> points, std::span<const std::array<float, 3>> normals) {
  State& s = *state_;
  s.check_usable("vertices");
  if (normals.size() != (s.normals ? points.size() : 0))
    s.fail(fmt::format("{} normals for {} vertices (the surface was opened {} normals)", normals.size(), points.size(),
                       s.normals ? "with" : "without"));
  if (points.size() > 0xffffffffu - s.num_vertices)
    s.fail(fmt::format("more than 2^32-1 vertices ({} + {})", s.num_vertices, points.size()));
  s.guarded([&] {
    for_runs(points.size(), [&](std::size_t i, std::size_t n) {
      if (s.vertices) {
        s.encoder->vertices(s.vertices->buffer(), points.subspan(i, n), run_of(normals, i, n));
        s.vertices->maybe_flush();
      }
      if (s.normal_lines) {
        s.encoder->normals(s.normal_lines->buffer(), normals.subspan(i, n));
        s.normal_lines->maybe_flush();
      }
    });
  });
  s.num_vertices += points.size();
}

void StreamedSurfaceWriter::triangles(const SurfaceMesh& piece, std::span<const std::uint32_t> ids) {
  State& s = *state_;
  s.check_usable("triangles");
  if (ids.size() != piece.points.size())
    s.fail(fmt::format("a piece of {} points comes with {} output ids", piece.points.size(), ids.size()));
  for (std::size_t t = 0; t < piece.triangles.size(); ++t) {
    for (const std::uint32_t v : piece.triangles[t]) {
      if (v >= ids.size())
        s.fail(fmt::format("piece triangle {} uses piece point {} of {}", t, v, ids.size()));
      if (ids[v] >= s.num_vertices)
        s.fail(fmt::format("piece triangle {} uses vertex id {}, but only {} vertices have arrived", t, ids[v],
                           s.num_vertices));
    }
  }
  if (s.binary_stl && piece.triangles.size() > 0xffffffffu - s.num_triangles)
    s.fail(fmt::format("more than 2^32-1 triangles ({} + {}); binary STL holds at most 2^32-1", s.num_triangles,
                       piece.triangles.size()));
  const std::span<const SurfaceEncoder::Triangle> tris(piece.triangles);
  s.guarded([&] {
    for_runs(tris.size(), [&](std::size_t i, std::size_t n) {
      s.encoder->triangles(s.triangles->buffer(), tris.subspan(i, n), piece.points, ids);
      s.triangles->maybe_flush();
    });
  });
  s.num_triangles += piece.triangles.size();
}

void StreamedSurfaceWriter::finish() {
  State& s = *state_;
  s.check_usable("finish");
  s.finished = true;
  try {
    std::string edge;
    try {
      s.encoder->header(edge, s.num_vertices, s.num_triangles);
    } catch (const FormatError& e) {
      s.fail(e.what());
    }
    detail::TempFile out(s.path, "tmp");
    out.write(edge);
    for (std::optional<Spill>* spill : {&s.vertices, &s.normal_lines, &s.triangles}) {
      if (!*spill) continue;
      (*spill)->flush();
      out.append((*spill)->file());
      spill->reset();  // frees the disk space as early as possible
    }
    edge.clear();
    s.encoder->footer(edge);
    out.write(edge);
    out.commit();
  } catch (...) {
    s.vertices.reset();
    s.normal_lines.reset();
    s.triangles.reset();
    throw;
  }
}

}  // namespace snapmc::formats
