#pragma once
// Writes a file through a temporary beside it; the target appears only on commit().

#include <filesystem>
#include <fstream>

namespace snapmc::formats::detail {

class AtomicFile {
 public:
  /// Opens `target`.tmp-XXXX for binary writing; FormatError if it cannot be created.
  explicit AtomicFile(std::filesystem::path target);
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  /// Removes the temporary unless committed.
  ~AtomicFile();

  std::ofstream& stream() { return out_; }
  /// Flushes, checks the stream, renames onto the target; FormatError on any failure.
  void commit();

 private:
  std::filesystem::path target_;
  std::filesystem::path tmp_;
  std::ofstream out_;
  bool committed_ = false;
};

}  // namespace snapmc::formats::detail
