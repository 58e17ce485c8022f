// The parts of every file-backed PlaneSource that do not depend on the format.

#include "plane_stream.hpp"

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <fmt/format.h>
#include <stdexcept>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

namespace snapmc::formats::detail {

// ---- request checks ------------------------------------------------------------------------

void PlaneStream::read_planes(std::int64_t k0, std::int64_t k1, std::span<std::byte> dst) {
  if (broken_) throw FormatError(fmt::format("{}: an earlier read of this stream failed; it cannot continue", file_));
  const std::int64_t nz = info_.dims[2];
  if (k0 < 0 || k1 < k0 || k1 > nz)
    throw std::invalid_argument(fmt::format("{}: read_planes({}, {}): not a plane range of a volume with {} planes",
                                            file_, k0, k1, nz));
  if (k0 < next_)
    throw std::invalid_argument(fmt::format("{}: read_planes({}, {}): planes are read forward, and the previous call "
                                            "ended at plane {}", file_, k0, k1, next_));
  const std::uint64_t want = static_cast<std::uint64_t>(k1 - k0) * static_cast<std::uint64_t>(info_.plane_bytes());
  if (dst.size() != want)
    throw std::invalid_argument(fmt::format("{}: read_planes({}, {}): dst holds {} bytes; {} planes of {} bytes need {}",
                                            file_, k0, k1, dst.size(), k1 - k0, info_.plane_bytes(), want));
  if (k0 == k1) {  // nothing to read, but the order rule counts it like any call
    next_ = k1;
    return;
  }
  try {
    read(k0, k1, dst);
  } catch (...) {
    broken_ = true;
    throw;
  }
  next_ = k1;
}

// ---- positioned reads ----------------------------------------------------------------------

InputFile::InputFile(const std::filesystem::path& path) : name_(path.string()) {
  fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) throw FormatError(fmt::format("{}: cannot open file: {}", name_, std::strerror(errno)));
  struct stat st {};
  if (::fstat(fd_, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd_);
    throw FormatError(fmt::format("{}: not a regular file (a stream reads at offsets)", name_));
  }
  size_ = static_cast<std::uint64_t>(st.st_size);
}

InputFile::~InputFile() { ::close(fd_); }

std::size_t InputFile::read_some(void* dst, std::size_t n, std::uint64_t offset) const {
  auto* p = static_cast<char*>(dst);
  std::size_t done = 0;
  // One pread normally; Linux returns at most ~2 GiB per call, and a signal may cut it short.
  while (done < n) {
    const ssize_t r = ::pread(fd_, p + done, n - done, static_cast<off_t>(offset + done));
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) throw FormatError(fmt::format("{}: read error at offset {}: {}", name_, offset + done, std::strerror(errno)));
    if (r == 0) break;
    done += static_cast<std::size_t>(r);
  }
  return done;
}

void InputFile::read_exact(void* dst, std::size_t n, std::uint64_t offset, std::string_view what) const {
  const std::size_t got = read_some(dst, n, offset);
  if (got != n)
    throw FormatError(fmt::format("{}: truncated: {} needs {} bytes at offset {}, the file has {} bytes", name_, what, n,
                                  offset, size_));
}

MappedFile::MappedFile(const std::filesystem::path& path) {
  const InputFile f(path);
  size_ = static_cast<std::size_t>(f.size());
  if (size_ == 0) return;
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  void* p = fd < 0 ? MAP_FAILED : ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE, fd, 0);
  if (fd >= 0) ::close(fd);  // the mapping keeps the file
  if (p == MAP_FAILED) throw FormatError(fmt::format("{}: cannot map file: {}", f.name(), std::strerror(errno)));
  data_ = static_cast<const char*>(p);
}

MappedFile::~MappedFile() {
  if (data_) ::munmap(const_cast<char*>(data_), size_);
}

// ---- byte order ----------------------------------------------------------------------------

namespace {
template <class U, U (*Swap)(U)>
void swap_all(std::span<std::byte> d) {
  const std::size_t n = d.size() / sizeof(U);
  std::byte* p = d.data();
  for (std::size_t i = 0; i < n; ++i) {  // memcpy: the buffer need not be aligned
    U v;
    std::memcpy(&v, p + i * sizeof(U), sizeof(U));
    v = Swap(v);
    std::memcpy(p + i * sizeof(U), &v, sizeof(U));
  }
}
std::uint16_t bswap16(std::uint16_t v) { return __builtin_bswap16(v); }
std::uint32_t bswap32(std::uint32_t v) { return __builtin_bswap32(v); }
std::uint64_t bswap64(std::uint64_t v) { return __builtin_bswap64(v); }
}  // namespace

void swap_bytes(std::span<std::byte> data, int size) {
  if (size == 2) swap_all<std::uint16_t, bswap16>(data);
  else if (size == 4) swap_all<std::uint32_t, bswap32>(data);
  else if (size == 8) swap_all<std::uint64_t, bswap64>(data);
}

void to_host(std::span<std::byte> data, int size, bool big) {
  if (big != (std::endian::native == std::endian::big)) swap_bytes(data, size);
}

// ---- forward gzip --------------------------------------------------------------------------

GzipReader::GzipReader(std::shared_ptr<const InputFile> file, std::uint64_t offset, std::string what)
    : file_(std::move(file)), what_(std::move(what)), zs_(std::make_unique<z_stream>()), in_(1 << 18),
      in_pos_(offset) {
  // 15 + 32: gzip or zlib headers, detected, as the whole-file reader does.
  if (inflateInit2(zs_.get(), 15 + 32) != Z_OK) throw FormatError(fmt::format("{}: zlib initialisation failed", what_));
}

GzipReader::~GzipReader() { inflateEnd(zs_.get()); }

std::size_t GzipReader::inflate_some(std::byte* dst, std::size_t room) {
  z_stream& zs = *zs_;
  while (!ended_ && !truncated_) {
    if (zs.avail_in == 0) {
      const std::size_t n = file_->read_some(in_.data(), in_.size(), in_pos_);
      in_pos_ += n;
      zs.next_in = in_.data();
      zs.avail_in = static_cast<uInt>(n);
      if (n == 0) {
        truncated_ = true;  // the file ended before the member did
        break;
      }
    }
    zs.next_out = reinterpret_cast<Bytef*>(dst);
    zs.avail_out = static_cast<uInt>(std::min<std::size_t>(room, 1u << 30));
    const uInt before = zs.avail_out;
    const int rc = inflate(&zs, Z_NO_FLUSH);
    const std::size_t got = before - zs.avail_out;
    if (rc == Z_STREAM_END) {
      // Concatenated members continue the stream; anything else after a member is corrupt.
      if (zs.avail_in == 0) {
        const std::size_t n = file_->read_some(in_.data(), in_.size(), in_pos_);
        in_pos_ += n;
        zs.next_in = in_.data();
        zs.avail_in = static_cast<uInt>(n);
      }
      if (zs.avail_in == 0) ended_ = true;
      else inflateReset(&zs);
    } else if (rc != Z_OK && rc != Z_BUF_ERROR) {
      throw FormatError(fmt::format("{}: corrupt gzip data: {}", what_, zs.msg ? zs.msg : zError(rc)));
    }
    if (got > 0) return got;
  }
  return 0;
}

void GzipReader::read(std::byte* dst, std::uint64_t n) {
  std::uint64_t done = 0;
  if (n > 0 && probe_ >= 0) {
    if (dst) dst[0] = static_cast<std::byte>(probe_);
    probe_ = -1;
    done = 1;
  }
  std::vector<std::byte> scratch(dst ? 0 : static_cast<std::size_t>(std::min<std::uint64_t>(n, 1 << 16)));
  while (done < n) {
    std::byte* out = dst ? dst + done : scratch.data();
    const std::size_t room = static_cast<std::size_t>(std::min<std::uint64_t>(n - done, dst ? 1u << 30 : scratch.size()));
    const std::size_t got = inflate_some(out, room);
    if (got == 0)
      throw FormatError(fmt::format("{}: gzip data {}: it ends after {} decoded bytes, {} needed", what_,
                                    truncated_ ? "truncated (the file ends inside the compressed stream)" : "too short",
                                    decoded_ + done, decoded_ + n));
    done += got;
  }
  decoded_ += n;
}

bool GzipReader::at_end() {
  if (probe_ >= 0) return false;
  std::byte b{};
  if (inflate_some(&b, 1) == 0) return true;
  probe_ = static_cast<int>(b);
  return false;
}

}  // namespace snapmc::formats::detail
