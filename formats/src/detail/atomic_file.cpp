#include "atomic_file.hpp"

#include <atomic>
#include <fmt/format.h>
#include <system_error>
#include <unistd.h>

#include <snapmc/formats/error.hpp>

namespace snapmc::formats::detail {

namespace {
std::atomic<unsigned> g_counter{0};
}

AtomicFile::AtomicFile(std::filesystem::path target) : target_(std::move(target)) {
  tmp_ = target_;
  tmp_ += fmt::format(".tmp-{}-{}", static_cast<long>(::getpid()), g_counter++);
  out_.open(tmp_, std::ios::binary | std::ios::trunc);
  if (!out_)
    throw FormatError(fmt::format("{}: cannot open for writing (directory missing or not writable?)",
                                  target_.string()));
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    out_.close();
    std::error_code ec;
    std::filesystem::remove(tmp_, ec);
  }
}

void AtomicFile::commit() {
  out_.flush();
  const bool ok = static_cast<bool>(out_);
  out_.close();
  if (!ok || out_.fail())
    throw FormatError(fmt::format("{}: write failed (disk full?)", target_.string()));
  std::error_code ec;
  std::filesystem::rename(tmp_, target_, ec);
  if (ec) throw FormatError(fmt::format("{}: cannot rename temporary file: {}", target_.string(), ec.message()));
  committed_ = true;
}

}  // namespace snapmc::formats::detail
