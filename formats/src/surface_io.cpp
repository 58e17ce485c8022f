// Surface mesh formats: dispatch on the file extension, and the helpers the per-format files share.

#include <snapmc/formats/surface_io.hpp>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstdio>
#include <memory>
#include <system_error>

#include <fmt/format.h>

#include "detail/surface_formats.hpp"
#include "detail/vtp.hpp"

namespace snapmc::formats {

SurfaceFormat surface_format_from_path(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".ply") return SurfaceFormat::Ply;
  if (ext == ".off") return SurfaceFormat::Off;
  if (ext == ".obj") return SurfaceFormat::Obj;
  if (ext == ".stl") return SurfaceFormat::Stl;
  if (ext == ".vtp") return SurfaceFormat::Vtp;
  throw FormatError(fmt::format("{}: unknown surface mesh extension '{}' (expected .ply, .off, .obj, .stl or .vtp)",
                                path.string(), ext));
}

void write_surface(const std::filesystem::path& path, const SurfaceMesh& mesh, const WriteOptions& options) {
  const SurfaceFormat format = surface_format_from_path(path);
  detail::check_mesh_for_writing(path, mesh);
  switch (format) {
    case SurfaceFormat::Ply: detail::write_ply(path, mesh, options.ascii); return;
    case SurfaceFormat::Off: detail::write_off(path, mesh); return;
    case SurfaceFormat::Obj: detail::write_obj(path, mesh); return;
    case SurfaceFormat::Stl: detail::write_stl(path, mesh, options.ascii); return;
    case SurfaceFormat::Vtp: detail::write_vtp(path, mesh, options.ascii); return;
  }
}

SurfaceMesh read_surface(const std::filesystem::path& path) {
  switch (surface_format_from_path(path)) {
    case SurfaceFormat::Ply: return detail::read_ply(path);
    case SurfaceFormat::Off: return detail::read_off(path);
    case SurfaceFormat::Obj: return detail::read_obj(path);
    case SurfaceFormat::Stl: return detail::read_stl(path);
    case SurfaceFormat::Vtp: return detail::read_vtp(path);
  }
  throw FormatError(fmt::format("{}: unknown surface format", path.string()));
}

}  // namespace snapmc::formats

namespace snapmc::formats::detail {

void check_mesh_for_writing(const std::filesystem::path& path, const SurfaceMesh& mesh) {
  if (mesh.points.size() > std::size_t{0xffffffffu})
    throw FormatError(fmt::format("{}: {} points; at most 2^32-1 can be indexed", path.string(), mesh.points.size()));
  if (!mesh.normals.empty() && mesh.normals.size() != mesh.points.size())
    throw FormatError(fmt::format("{}: mesh has {} normals for {} points (expected none or one per point)",
                                  path.string(), mesh.normals.size(), mesh.points.size()));
  const auto n = static_cast<std::uint32_t>(mesh.points.size());
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    for (const std::uint32_t v : mesh.triangles[t]) {
      if (v >= n)
        throw FormatError(fmt::format("{}: triangle {} refers to point {} but the mesh has {} points",
                                      path.string(), t, v, n));
    }
  }
}

FileBytes read_file_bytes(const std::filesystem::path& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw FormatError(fmt::format("{}: is a directory, not a file", path.string()));
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!f) throw FormatError(fmt::format("{}: cannot open for reading", path.string()));
  FileBytes bytes;
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) throw FormatError(fmt::format("{}: cannot determine the file size: {}", path.string(), ec.message()));
  bytes.size = static_cast<std::size_t>(size);
  bytes.data.reset(new char[bytes.size + 1]);  // uninitialised on purpose; +1: never a null pointer
  if (bytes.size > 0 && std::fread(bytes.data.get(), 1, bytes.size, f.get()) != bytes.size)
    throw FormatError(fmt::format("{}: read error (file shorter than its size?)", path.string()));
  return bytes;
}

bool parse_double(std::string_view token, double& value) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  if (token.empty()) return false;
  const auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  return ec == std::errc() && ptr == token.data() + token.size();
}

bool parse_int64(std::string_view token, std::int64_t& value) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  if (token.empty()) return false;
  const auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  return ec == std::errc() && ptr == token.data() + token.size();
}

// ---- PointMerger ----------------------------------------------------------------------------

PointMerger::PointMerger(std::vector<Point3>& points, std::size_t expected_points) : points_(points) {
  std::size_t capacity = 16;
  while (capacity < 2 * expected_points) capacity *= 2;
  rehash(capacity);
}

std::uint64_t PointMerger::hash(const Point3& p) {
  std::uint64_t h = 0x9e3779b97f4a7c15ull;
  for (double c : p) {
    if (c == 0.0) c = 0.0;  // -0 and +0 are the same coordinate
    std::uint64_t bits;
    std::memcpy(&bits, &c, sizeof bits);
    h ^= bits;
    h *= 0xff51afd7ed558ccdull;
    h ^= h >> 32;
  }
  return h;
}

void PointMerger::rehash(std::size_t capacity) {
  slots_.assign(capacity, 0);
  mask_ = capacity - 1;
  for (std::size_t i = 0; i < points_.size(); ++i) {
    std::size_t s = hash(points_[i]) & mask_;
    while (slots_[s] != 0) s = (s + 1) & mask_;
    slots_[s] = static_cast<std::uint32_t>(i + 1);
  }
}

std::uint32_t PointMerger::insert(const Point3& p) {
  std::size_t s = hash(p) & mask_;
  while (slots_[s] != 0) {
    const std::uint32_t i = slots_[s] - 1;
    if (points_[i] == p) return i;
    s = (s + 1) & mask_;
  }
  if (points_.size() >= std::size_t{0xfffffffeu}) throw std::length_error("PointMerger: too many points");
  const auto index = static_cast<std::uint32_t>(points_.size());
  points_.push_back(p);
  slots_[s] = index + 1;
  if (2 * points_.size() > slots_.size()) rehash(2 * slots_.size());
  return index;
}

}  // namespace snapmc::formats::detail
