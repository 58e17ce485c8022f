#pragma once
/// \file volume_stream.hpp
/// Volumes read plane by plane (`snapmc::PlaneSource`, core/streams.hpp) for streamed
/// (out-of-core) and distributed meshing: only the header is read when the stream is opened;
/// each `read_planes` call reads just the planes it asks for, into the caller's buffer, in the
/// host's byte order. Nothing the size of the volume is ever allocated.
///
/// What streams:
///  - raw (`.raw`): one positioned read per call (plus a byte swap for the other byte order);
///  - NRRD (`.nrrd`, `.nhdr`): encodings raw and gzip; attached data, one detached data file, a
///    LIST or a numbered pattern of them; `line skip`, `byte skip` (also -1 for raw); axes that
///    run backwards (negative space directions) except z in gzip data;
///  - VTK legacy STRUCTURED_POINTS in BINARY (big-endian); earlier arrays are skipped by size;
///  - VTI with one piece and its array in `<AppendedData>`, uncompressed or
///    `vtkZLibDataCompressor`, UInt32/UInt64 headers, either byte order. Raw appended data is
///    read at offsets (zlib: only the blocks the planes overlap are read and inflated); base64
///    appended data is decoded forward from the file's mapping (skipped zlib blocks are decoded
///    from base64 but not inflated).
/// Gzip (and base64) data is decoded forward once: a skipped plane is decoded and dropped, so
/// reading z-slabs out of such a file costs the decode of everything before them.
///
/// What does not: text encodings (VTK ASCII, NRRD ascii and hex, VTI format="ascii"), VTI inline
/// base64 (format="binary": the XML parser would hold the whole file), VTI with several pieces,
/// NRRD gzip with z reversed, VTK `bit` arrays. These throw `NotStreamable` naming the file
/// and what to do: read it whole with `read_volume`, or convert it once to a binary encoding
/// (raw, NRRD raw or gzip, VTK BINARY, VTI appended raw).

#include <filesystem>
#include <memory>
#include <string>

#include <snapmc/core/streams.hpp>
#include <snapmc/formats/error.hpp>
#include <snapmc/formats/volume_io.hpp>

namespace snapmc::formats {

/// The file is a valid volume, but its encoding cannot be read a plane at a time; a caller may
/// catch this one and fall back to `read_volume`.
class NotStreamable : public FormatError {
 public:
  using FormatError::FormatError;
};

/// Opens a volume for reading plane by plane: the same extension dispatch, RawOptions and
/// field rule (and the same errors) as read_volume, but only the header is read here. Where the
/// data is uncompressed, a file too short for the header's dims is an error here already;
/// compressed data too short fails at the read that reaches its end ("truncated").
/// `read_planes` throws std::invalid_argument for a request out of order or range, or a `dst` of
/// the wrong size; FormatError (naming the file) for bad data. After a failed read the stream
/// is unusable (every later read throws).
[[nodiscard]] std::unique_ptr<PlaneSource> open_volume_stream(const std::filesystem::path& path,
                                                              const RawOptions& raw = {},
                                                              const std::string& field = {});

}  // namespace snapmc::formats
