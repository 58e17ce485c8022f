#pragma once
/// \file volume_io.hpp
/// Reading regular scalar volumes: raw, NRRD (.nrrd attached, .nhdr detached; raw and gzip
/// encodings), VTK legacy STRUCTURED_POINTS (.vtk, ASCII and BINARY), VTK XML ImageData (.vti).
/// Every reader throws formats::FormatError with the file and field named; nothing is returned
/// half-read.

#include <array>
#include <filesystem>
#include <optional>
#include <string>

#include <snapmc/formats/error.hpp>
#include <snapmc/core/volume.hpp>

namespace snapmc::formats {

enum class Endian : std::uint8_t { Little, Big };

/// Options for a headerless raw file. Missing dims/type are inferred from a file name such as
/// `bonsai_256x256x256_uint8.raw` (dims `NxNxN`, type one of int8 uint8 int16 uint16 int32 uint32
/// int64 uint64 float32 float64); if they can be neither given nor inferred, FormatError.
struct RawOptions {
  std::optional<std::array<std::int64_t, 3>> dims;
  std::optional<ScalarType> type;
  Endian endian = Endian::Little;
  std::array<double, 3> spacing{1.0, 1.0, 1.0};
  std::array<double, 3> origin{0.0, 0.0, 0.0};
  std::int64_t header_bytes = 0;  ///< bytes to skip at the start
};

[[nodiscard]] Volume read_raw(const std::filesystem::path& path, const RawOptions& options);
[[nodiscard]] Volume read_nrrd(const std::filesystem::path& path);  ///< .nrrd or .nhdr
[[nodiscard]] Volume read_vtk_structured_points(const std::filesystem::path& path,
                                                const std::string& field = {});
[[nodiscard]] Volume read_vti(const std::filesystem::path& path, const std::string& field = {});

/// Chooses the reader by extension (.raw .nrrd .nhdr .vtk .vti); `field` picks a named point array
/// (default: the first scalar one) and is an error naming what the file has if there is no such
/// array (a raw volume has one unnamed field, a NRRD volume one named by its "content" if any);
/// `raw` is used for .raw files (and any unknown extension is an error naming the supported ones).
[[nodiscard]] Volume read_volume(const std::filesystem::path& path, const RawOptions& raw = {},
                                 const std::string& field = {});

/// Parses "uint8", "float32", ... (also NRRD spellings such as "unsigned char", "float", "short").
[[nodiscard]] std::optional<ScalarType> parse_scalar_type(std::string_view name);

}  // namespace snapmc::formats
