#pragma once
// Internal: what every PlaneSource over a file shares — request checking (forward order, range,
// buffer size) in one place, a file read by positioned reads, byte swapping, and a forward gzip
// decoder that keeps its z_stream between calls. The per-format streams live beside their
// whole-file readers (volume_raw.cpp, nrrd.cpp, vtk_legacy.cpp, vtk_xml.cpp), so each header rule
// is written once.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <snapmc/core/streams.hpp>
#include <snapmc/formats/volume_io.hpp>

struct z_stream_s;

namespace snapmc::formats::detail {

/// Checks each request, then calls `read`. A failed read marks the stream broken: its decoder
/// state is unknown, so every later call throws rather than return wrong planes.
class PlaneStream : public PlaneSource {
 public:
  [[nodiscard]] const VolumeInfo& info() const final { return info_; }
  void read_planes(std::int64_t k0, std::int64_t k1, std::span<std::byte> dst) final;

 protected:
  PlaneStream(std::string file, VolumeInfo info) : file_(std::move(file)), info_(std::move(info)) {}
  /// Planes [k0, k1), k0 < k1, already checked; dst is exactly their size.
  virtual void read(std::int64_t k0, std::int64_t k1, std::span<std::byte> dst) = 0;

  std::string file_;  // for messages
  VolumeInfo info_;

 private:
  std::int64_t next_ = 0;  // the previous call's k1
  bool broken_ = false;
};

/// A file read at byte offsets (pread): no shared position, so nothing to seek.
class InputFile {
 public:
  explicit InputFile(const std::filesystem::path& path);  // FormatError "cannot open"
  ~InputFile();
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;

  [[nodiscard]] const std::string& name() const { return name_; }
  [[nodiscard]] std::uint64_t size() const { return size_; }
  /// Up to `n` bytes at `offset`; fewer only at the end of the file.
  std::size_t read_some(void* dst, std::size_t n, std::uint64_t offset) const;
  /// Exactly `n` bytes at `offset`, else FormatError "<file>: truncated: <what> ...".
  void read_exact(void* dst, std::size_t n, std::uint64_t offset, std::string_view what) const;

 private:
  std::string name_;
  int fd_ = -1;
  std::uint64_t size_ = 0;
};

/// A file mapped read-only: a header walk over it touches (pages in) only the bytes it looks at,
/// so skipping an array by its size costs nothing. Empty files map to an empty view.
class MappedFile {
 public:
  explicit MappedFile(const std::filesystem::path& path);  // FormatError "cannot open"
  ~MappedFile();
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;
  [[nodiscard]] std::string_view view() const { return {data_, size_}; }

 private:
  const char* data_ = nullptr;
  std::size_t size_ = 0;
};

/// Reverses the bytes of each `size`-byte value in place (no-op for size 1).
void swap_bytes(std::span<std::byte> data, int size);
/// Swaps when data stored big-endian (`big`) differs from the host's order.
void to_host(std::span<std::byte> data, int size, bool big);

/// A gzip (or zlib) stream decoded forward from a file offset; concatenated members continue it.
/// Reads the file in blocks, so nothing but the decoder's window and one block is held.
class GzipReader {
 public:
  /// `what` names the data in messages (e.g. the data file).
  GzipReader(std::shared_ptr<const InputFile> file, std::uint64_t offset, std::string what);
  ~GzipReader();
  GzipReader(const GzipReader&) = delete;
  GzipReader& operator=(const GzipReader&) = delete;

  /// Decodes exactly `n` bytes into dst (nullptr: decode and drop them); FormatError naming
  /// `what` if the data ends first ("truncated" when the compressed input stops mid-stream).
  void read(std::byte* dst, std::uint64_t n);
  /// True when the stream has no decoded byte left (decodes at most one byte to find out; the
  /// probed byte is kept for the next read).
  [[nodiscard]] bool at_end();
  [[nodiscard]] std::uint64_t decoded() const { return decoded_; }

 private:
  std::size_t inflate_some(std::byte* dst, std::size_t room);  // 0 only at the end of the data

  std::shared_ptr<const InputFile> file_;
  std::string what_;
  std::unique_ptr<z_stream_s> zs_;
  std::vector<unsigned char> in_;
  std::uint64_t in_pos_;  // next file offset to read compressed bytes from
  std::uint64_t decoded_ = 0;
  bool ended_ = false;      // a member ended and no input follows
  bool truncated_ = false;  // the file ended inside a member
  int probe_ = -1;          // a byte decoded by at_end(), not yet delivered
};

// The per-format streams (each beside its whole-file reader; `field` already checked for the
// one-field formats by the dispatcher).
[[nodiscard]] std::unique_ptr<PlaneSource> open_raw_stream(const std::filesystem::path& path, const RawOptions& o);
[[nodiscard]] std::unique_ptr<PlaneSource> open_nrrd_stream(const std::filesystem::path& path);
[[nodiscard]] std::unique_ptr<PlaneSource> open_vtk_structured_points_stream(const std::filesystem::path& path,
                                                                             const std::string& field);
[[nodiscard]] std::unique_ptr<PlaneSource> open_vti_stream(const std::filesystem::path& path, const std::string& field);

}  // namespace snapmc::formats::detail
