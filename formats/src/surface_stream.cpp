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
