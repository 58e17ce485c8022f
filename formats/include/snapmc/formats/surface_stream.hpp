#pragma once
/// \file surface_stream.hpp
/// Surface files written in pieces, byte-identical to `write_surface`:
///
///  - `SurfaceEncoder`: the bytes of a surface file's four sections (header, vertices, triangles,
///    footer; OBJ with normals has a fifth, the `vn` lines after the `v` lines), each appended to a
///    caller's buffer. An element's bytes never depend on its neighbours, so header + every
///    vertex run + every normal run + every triangle run + footer is the file `write_surface`
///    writes, however the elements are split into runs. Distributed writers encode their runs
///    into buffers and write them at offsets from exclusive scans of the byte counts;
///  - `StreamedSurfaceWriter`: a `SurfaceSink` that encodes pieces as they arrive, spills them to
///    temporary files beside the target and assembles the file on `finish()`.
///
/// `write_surface` itself is these encoders over runs of the whole mesh (PLY, STL, OFF, OBJ), so
/// the identity holds by construction; the tests check it for random splits.
///
/// PLY (binary / ASCII), STL (binary / ASCII), OFF and OBJ can be streamed. VTP cannot: its
/// binary arrays are single base64 runs behind a byte-count header and its ASCII arrays break
/// lines by position in the whole array, so no piece has bytes of its own; `make` throws.

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>

#include <snapmc/core/streams.hpp>
#include <snapmc/core/surface_mesh.hpp>
#include <snapmc/formats/error.hpp>
#include <snapmc/formats/surface_io.hpp>

namespace snapmc::formats {

/// One format's encoder for a surface with or without normals. Holds no state beyond that: the
/// methods are const and may be called from many threads, on many copies (one per MPI rank).
class SurfaceEncoder {
 public:
  using Normal = std::array<float, 3>;
  using Triangle = std::array<std::uint32_t, 3>;

  virtual ~SurfaceEncoder() = default;

  /// The encoder for `format` (PLY, OFF, OBJ, STL); FormatError for VTP (see the file comment).
  /// `normals`: the surface has per-vertex normals (PLY and OBJ write them, OFF and STL ignore
  /// them). It is fixed here, not per call, because it decides more than the header: OBJ faces
  /// read `f a//a ...` with normals and `f a ...` without.
  [[nodiscard]] static std::unique_ptr<SurfaceEncoder> make(SurfaceFormat format, const WriteOptions& options,
                                                            bool normals = false);

  /// Appends the header of a surface of `vertices` vertices and `triangles` triangles; it
  /// decides the layout (PLY: `int` indices, `uint` beyond 2^31-1 vertices; no normal properties
  /// without vertices, as for an empty SurfaceMesh, which cannot hold normals). Throws FormatError
  /// if the format cannot hold the counts (more than 2^32-1 vertices; binary STL with more than
  /// 2^32-1 triangles).
  virtual void header(std::string& out, std::uint64_t vertices, std::uint64_t triangles) const = 0;

  /// Appends a run of vertices. `normals` has one per point with normals, none without
  /// (std::invalid_argument otherwise). Appends nothing when `stores_vertices()` is false.
  void vertices(std::string& out, std::span<const Point3> points, std::span<const Normal> normals) const;

  /// Appends a run of the normal section, for formats with `separate_normals()` (OBJ's `vn`
  /// lines, which follow all `v` lines); appends nothing for the others or without normals.
  void normals(std::string& out, std::span<const Normal> normals) const;

  /// Appends a run of triangles, exactly as `SurfaceSink::triangles`: `piece.triangles` index
  /// `piece.points` and piece point i is output vertex `ids[i]` (ids.size() == piece.points.size(),
  /// every index < piece.points.size(); std::invalid_argument otherwise). STL reads positions
  /// from `piece.points`.
  void triangles(std::string& out, const SurfaceMesh& piece, std::span<const std::uint32_t> ids) const;

  /// The same over spans. With `ids` empty the triangles already hold output ids and `points`
  /// are the output's points (only STL reads them, and checks the indices against them).
  void triangles(std::string& out, std::span<const Triangle> triangles, std::span<const Point3> points,
                 std::span<const std::uint32_t> ids) const;

  /// Appends what follows the triangles (ASCII STL's `endsolid`; nothing for the others).
  virtual void footer(std::string& out) const;

  /// False for STL: positions are stored per triangle, so vertex runs add no bytes.
  [[nodiscard]] virtual bool stores_vertices() const { return true; }
  /// True for OBJ with normals: normals have a section of their own (see `normals`).
  [[nodiscard]] virtual bool separate_normals() const { return false; }
  [[nodiscard]] bool has_normals() const { return normals_; }

 protected:
  explicit SurfaceEncoder(bool normals) : normals_(normals) {}

  /// Format-specific bodies of the public calls, after their argument checks. `ids` empty:
  /// identity (see `triangles`).
  virtual void encode_vertices(std::string& out, std::span<const Point3> points, std::span<const Normal> normals) const = 0;
  virtual void encode_triangles(std::string& out, std::span<const Triangle> triangles, std::span<const Point3> points,
                                std::span<const std::uint32_t> ids) const = 0;
  virtual void encode_normals(std::string& /*out*/, std::span<const Normal> /*normals*/) const {}

 private:
  bool normals_;
};

/// A `SurfaceSink` writing one surface file (.ply .stl .off .obj from the extension) whatever its
/// size, in bounded memory: vertices and triangles are encoded as they arrive and spilled to
/// temporary files beside the target; `finish()` writes header + vertices + triangles + footer
/// into a temporary file and renames it onto the target. Without `finish()` (an exception, an
/// abandoned run) the destructor removes every temporary and leaves the target as it was.
///
/// Errors are FormatError naming the file: cannot create, write failed (disk full?), VTP, a
/// normals run of the wrong length, a triangle using a vertex id that has not arrived, counts
/// the format cannot hold. A rejected call changes nothing; after a failed write every call
/// throws. Calls after `finish()` throw std::logic_error.
class StreamedSurfaceWriter final : public SurfaceSink {
 public:
  /// `normals`: whether vertex runs carry normals (written by PLY and OBJ).
  StreamedSurfaceWriter(std::filesystem::path path, const WriteOptions& options, bool normals);
  ~StreamedSurfaceWriter() override;
  StreamedSurfaceWriter(const StreamedSurfaceWriter&) = delete;
  StreamedSurfaceWriter& operator=(const StreamedSurfaceWriter&) = delete;

  void vertices(std::span<const Point3> points, std::span<const std::array<float, 3>> normals) override;
  void triangles(const SurfaceMesh& piece, std::span<const std::uint32_t> ids) override;
  /// Assembles the file and renames it onto the target; the temporaries are removed either way.
  void finish();

  [[nodiscard]] std::uint64_t num_vertices() const;
  [[nodiscard]] std::uint64_t num_triangles() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace snapmc::formats
