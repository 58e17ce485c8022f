#pragma once
/// \file streams.hpp
/// The two interfaces streamed (out-of-core) and distributed meshing are built on, so that the
/// mesher reads a volume and writes a surface piece by piece without knowing any file format:
///
///  - `PlaneSource`: a regular volume delivered a z-plane range at a time (formats/ implements it
///    for raw, NRRD, VTK legacy and VTI files: `formats::open_volume_stream`);
///  - `SurfaceSink`: a surface received piece by piece, vertices in id order, triangles in order
///    (formats/ implements it for PLY, STL, OFF, OBJ: `formats::StreamedSurfaceWriter`).
///
/// Plain interfaces, no algorithm: the mesher drives them (mesher/streaming.hpp).

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include <snapmc/core/surface_mesh.hpp>
#include <snapmc/core/volume.hpp>

namespace snapmc {

/// What a volume is without its values: the geometry and value type of `Volume`.
struct VolumeInfo {
  std::array<std::int64_t, 3> dims{0, 0, 0};
  std::array<double, 3> spacing{1.0, 1.0, 1.0};
  std::array<double, 3> origin{0.0, 0.0, 0.0};
  ScalarType type = ScalarType::UInt8;
  std::string field_name;

  [[nodiscard]] std::int64_t plane_points() const { return dims[0] * dims[1]; }
  [[nodiscard]] std::int64_t plane_bytes() const { return plane_points() * scalar_type_size(type); }
  [[nodiscard]] std::int64_t num_points() const { return dims[0] * dims[1] * dims[2]; }
};

/// A regular volume read a range of z-planes at a time. Planes are read in increasing order:
/// every call's k0 is at least the previous call's k1 (a forward skip is allowed; a compressed
/// stream decodes what it skips). Implementations throw (formats::FormatError, naming the file)
/// on a short or corrupt file; a failed read leaves `dst` unspecified.
class PlaneSource {
 public:
  virtual ~PlaneSource() = default;
  [[nodiscard]] virtual const VolumeInfo& info() const = 0;
  /// Reads planes [k0, k1) into `dst`: (k1 - k0) * info().plane_bytes() bytes, values in the
  /// volume's own type and the host's byte order, x fastest, then y, then z.
  virtual void read_planes(std::int64_t k0, std::int64_t k1, std::span<std::byte> dst) = 0;
};

/// A surface received in pieces. Vertices arrive in output id order (ids 0, 1, 2, ... across
/// calls); triangles arrive in output order, each after every vertex it uses has arrived.
class SurfaceSink {
 public:
  virtual ~SurfaceSink() = default;
  /// The next vertices (and their normals when the surface has normals: same length, else empty).
  virtual void vertices(std::span<const Point3> points, std::span<const std::array<float, 3>> normals) = 0;
  /// The next triangles: `piece.triangles` index `piece.points`; output id of piece point i is
  /// `ids[i]` (ids.size() == piece.points.size()). Formats that store positions per triangle
  /// (STL) read them from `piece.points`.
  virtual void triangles(const SurfaceMesh& piece, std::span<const std::uint32_t> ids) = 0;
};

}  // namespace snapmc
