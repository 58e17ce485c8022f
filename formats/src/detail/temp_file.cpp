#include "temp_file.hpp"

#include <atomic>
#include <cerrno>
#include <cstring>
#include <memory>
#include <system_error>

#include <fcntl.h>
#include <unistd.h>

#include <fmt/format.h>

#include <snapmc/formats/error.hpp>

namespace snapmc::formats::detail {

namespace {
std::atomic<unsigned> g_counter{0};
constexpr std::size_t kCopyChunk = std::size_t{1} << 22;
}  // namespace

TempFile::TempFile(const std::filesystem::path& target, std::string_view tag) : target_(target) {
  // Exclusive creation never clobbers another writer's file; a name left behind by a crashed
  // process with the same pid only moves us to the next counter.
  for (int attempt = 0; attempt < 1000 && fd_ < 0; ++attempt) {
    tmp_ = target_;
    tmp_ += fmt::format(".{}-{}-{}", tag, static_cast<long>(::getpid()), g_counter++);
    fd_ = ::open(tmp_.c_str(), O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd_ < 0 && errno != EEXIST) break;
  }
  if (fd_ < 0)
    throw FormatError(fmt::format("{}: cannot open for writing (directory missing or not writable?): {}",
                                  target_.string(), std::strerror(errno)));
}

TempFile::~TempFile() {
  if (fd_ >= 0) ::close(fd_);
  if (!committed_) {
    std::error_code ec;
    std::filesystem::remove(tmp_, ec);
  }
}

void TempFile::fail(std::string_view what) const {
  throw FormatError(fmt::format("{}: {}: {}", target_.string(), what, std::strerror(errno)));
}

void TempFile::write(std::string_view bytes) {
  while (!bytes.empty()) {
    const ::ssize_t n = ::write(fd_, bytes.data(), bytes.size());
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) fail("write failed (disk full?)");
    bytes.remove_prefix(static_cast<std::size_t>(n));
    size_ += static_cast<std::uint64_t>(n);
  }
}

void TempFile::append(const TempFile& src) {
  // copy_file_range copies inside the kernel (or shares extents); it is refused across file
  // systems and by some of them, so a plain read/write loop is the fallback.
  ::loff_t from = 0;
  const auto total = static_cast<::loff_t>(src.size_);
  while (from < total) {
    const ::ssize_t n = ::copy_file_range(src.fd_, &from, fd_, nullptr, static_cast<std::size_t>(total - from), 0);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EXDEV || errno == ENOSYS || errno == EINVAL || errno == EOPNOTSUPP)) {
      copy_by_reading(src, static_cast<std::uint64_t>(from));
      return;
    }
    if (n <= 0) fail("write failed (disk full?)");
    size_ += static_cast<std::uint64_t>(n);
  }
}

void TempFile::copy_by_reading(const TempFile& src, std::uint64_t from) {
  const std::unique_ptr<char[]> buf(new char[kCopyChunk]);
  while (from < src.size_) {
    const std::size_t want = static_cast<std::size_t>(std::min<std::uint64_t>(kCopyChunk, src.size_ - from));
    const ::ssize_t n = ::pread(src.fd_, buf.get(), want, static_cast<::off_t>(from));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) fail("cannot read back a temporary file");
    write(std::string_view(buf.get(), static_cast<std::size_t>(n)));
    from += static_cast<std::uint64_t>(n);
  }
}

void TempFile::commit() {
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) fail("write failed (disk full?)");
  std::error_code ec;
  std::filesystem::rename(tmp_, target_, ec);
  if (ec) throw FormatError(fmt::format("{}: cannot rename temporary file: {}", target_.string(), ec.message()));
  committed_ = true;
}

}  // namespace snapmc::formats::detail
