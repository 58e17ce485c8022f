#pragma once
// A file beside a target, written through a POSIX descriptor: the streamed surface writer's
// spills and assembled file, and the surface writers' output. Removed on destruction unless
// renamed onto the target by commit().

#include <cstdint>
#include <filesystem>
#include <string_view>

namespace snapmc::formats::detail {

class TempFile {
 public:
  /// Creates `target`.`tag`-PID-N (exclusively, read-write); FormatError naming the target if it
  /// cannot be created.
  TempFile(const std::filesystem::path& target, std::string_view tag);
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  ~TempFile();

  /// Appends `bytes`; FormatError naming the target on failure (disk full?).
  void write(std::string_view bytes);
  /// Appends the whole content of `src` (kernel-side copy when possible).
  void append(const TempFile& src);
  [[nodiscard]] std::uint64_t size() const { return size_; }
  /// Closes (checking) and renames onto the target; FormatError naming the target on failure.
  void commit();

 private:
  void copy_by_reading(const TempFile& src, std::uint64_t from);
  [[noreturn]] void fail(std::string_view what) const;

  std::filesystem::path target_;
  std::filesystem::path tmp_;
  int fd_ = -1;
  std::uint64_t size_ = 0;
  bool committed_ = false;
};

}  // namespace snapmc::formats::detail
