// Spill (internal.hpp): a temporary file beside the output, appended through a buffer and read
// back at offsets with pread.

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <stdexcept>

#include <fmt/format.h>

#include "internal.hpp"

namespace snapmc::mpi {
namespace {
std::atomic<unsigned> g_counter{0};
constexpr std::size_t kBuffer = std::size_t{4} << 20;
}  // namespace

Spill::Spill(const std::filesystem::path& near, std::string_view tag, int rank) {
  for (int attempt = 0; attempt < 100 && fd_ < 0; ++attempt) {
    path_ = near;
    path_ += fmt::format(".{}-{}-{}-{}", tag, rank, static_cast<long>(::getpid()), g_counter++);
    fd_ = ::open(path_.c_str(), O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
    if (fd_ < 0 && errno != EEXIST) break;
  }
  if (fd_ < 0)
    throw std::runtime_error(fmt::format("{}: cannot create a temporary file beside it: {}", near.string(), std::strerror(errno)));
}

Spill::~Spill() {
  ::close(fd_);
  ::unlink(path_.c_str());
}

void Spill::append(std::string_view bytes) {
  buf_.append(bytes);
  size_ += bytes.size();
  if (buf_.size() >= kBuffer) flush();
}

void Spill::flush() {
  for (std::size_t done = 0; done < buf_.size();) {
    const ssize_t n = ::pwrite(fd_, buf_.data() + done, buf_.size() - done, static_cast<off_t>(written_ + done));
    if (n <= 0) throw std::runtime_error(fmt::format("{}: write failed (disk full?): {}", path_.string(), std::strerror(errno)));
    done += static_cast<std::size_t>(n);
  }
  written_ += buf_.size();
  buf_.clear();
}

void Spill::read(std::uint64_t offset, std::size_t n, char* dst) {
  flush();
  for (std::size_t done = 0; done < n;) {
    const ssize_t r = ::pread(fd_, dst + done, n - done, static_cast<off_t>(offset + done));
    if (r <= 0) throw std::runtime_error(fmt::format("{}: read failed: {}", path_.string(), std::strerror(errno)));
    done += static_cast<std::size_t>(r);
  }
}

}  // namespace snapmc::mpi
