#pragma once
// The files one run reads and writes, checked together before any work and committed together
// at the end. Every subcommand that writes goes through a RunFiles:
//
//   RunFiles files;
//   files.input("input", a.input);          // every file the run reads (flag names it in errors)
//   files.output("-o", a.output);           // every file the run writes
//   files.validate();                       // before reading anything: throws one line
//   ... read inputs, compute ...
//   files.write("-o", [&](const std::filesystem::path& tmp) { write_surface(tmp, mesh); });
//   files.commit();                         // only now do the targets change, all of them
//
// validate(): each input exists and is a regular file; each output is not an existing
// directory, its directory exists and is writable, and no output is the same file as an input or
// as another output (compared after resolving ".", "..", symlinks and hard links). Inputs that
// name other files (an NRRD header's detached "data file") count those files too.
// write(): calls the writer on a temporary beside the target with the same extension (the
// writers choose the format by extension); errors name the target, not the temporary. commit(): renames every staged temporary onto its target. If the run throws
// before commit(), the destructor removes every temporary and no existing file has changed.
#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace snapmc::cli {

class RunFiles {
 public:
  RunFiles() = default;
  RunFiles(const RunFiles&) = delete;
  RunFiles& operator=(const RunFiles&) = delete;
  ~RunFiles();

  /// A file the run reads; `what` names it in errors (a flag such as "--table", or "input").
  void input(std::string what, const std::filesystem::path& path);
  /// A file the run writes; `what` names it in errors and in stage().
  void output(std::string what, const std::filesystem::path& path);
  /// Checks everything registered (see above); std::runtime_error naming the file and flag.
  void validate() const;
  /// Writes output `what` to its temporary through `writer(temporary_path)`; an exception from
  /// the writer is rethrown as std::runtime_error with the temporary's name replaced by the target's.
  void write(const std::string& what, const std::function<void(const std::filesystem::path&)>& writer);
  /// write() of a text file.
  void write_text(const std::string& what, const std::string& text);
  /// Renames every staged temporary onto its target; an output never staged is left alone.
  void commit();

 private:
  struct File {
    std::string what;
    std::filesystem::path path;
    std::filesystem::path tmp;  ///< empty until staged
  };
  File& find_output(const std::string& what);
  std::vector<File> inputs_, outputs_;
  bool committed_ = false;
};

}  // namespace snapmc::cli
