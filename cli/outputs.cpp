#include "outputs.hpp"

#include "input_kind.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <fstream>
#include <stdexcept>
#include <system_error>

namespace snapmc::cli {

namespace fs = std::filesystem;

namespace {

std::atomic<unsigned> g_counter{0};

/// ".", "..", symlinks resolved as far as the path exists; the rest normalised lexically.
fs::path resolved(const fs::path& p) {
  std::error_code ec;
  fs::path r = fs::weakly_canonical(fs::absolute(p, ec), ec);
  return ec ? fs::absolute(p).lexically_normal() : r;
}

/// True if the two paths name the same file: same resolved path, or (both existing) the same inode.
bool same_file(const fs::path& a, const fs::path& b) {
  if (resolved(a) == resolved(b)) return true;
  std::error_code ec;
  const bool eq = fs::equivalent(a, b, ec);
  return !ec && eq;
}

std::string trim(std::string s) {
  const auto not_space = [](unsigned char c) { return !std::isspace(c); };
  s.erase(s.begin(), std::find_if(s.begin(), s.end(), not_space));
  s.erase(std::find_if(s.rbegin(), s.rend(), not_space).base(), s.end());
  return s;
}

/// The detached data files an NRRD header names ("data file: NAME" or "data file: LIST"); the
/// printf-pattern form is not expanded. Best effort: a malformed header is the reader's to report.
std::vector<fs::path> nrrd_data_files(const fs::path& header) {
  std::vector<fs::path> files;
  std::ifstream in(header, std::ios::binary);
  std::string line;
  if (!std::getline(in, line) || line.rfind("NRRD", 0) != 0) return files;
  bool list = false;
  for (int n = 0; n < 10000 && std::getline(in, line); ++n) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) break;
    if (list) {
      files.push_back(header.parent_path() / trim(line));
      continue;
    }
    const auto colon = line.find(": ");
    if (line[0] == '#' || colon == std::string::npos) continue;
    std::string key = line.substr(0, colon);
    std::transform(key.begin(), key.end(), key.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (key != "data file" && key != "datafile") continue;
    const std::string value = trim(line.substr(colon + 2));
    if (value.rfind("LIST", 0) == 0) {
      list = true;
    } else if (value.find('%') == std::string::npos && !value.empty()) {
      const fs::path p = value;
      files.push_back(p.is_absolute() ? p : header.parent_path() / p);
    }
  }
  return files;
}

}  // namespace

RunFiles::~RunFiles() {
  if (committed_) return;
  for (const auto& o : outputs_) {
    std::error_code ec;
    if (!o.tmp.empty()) fs::remove(o.tmp, ec);
  }
}

void RunFiles::input(std::string what, const fs::path& path) {
  if (path.empty()) return;
  const std::string e = lower_extension(path);
  const bool nrrd = e == ".nhdr" || e == ".nrrd";
  inputs_.push_back({what, path, {}});
  if (nrrd)
    for (auto& d : nrrd_data_files(path)) inputs_.push_back({what + " (its data file)", std::move(d), {}});
}

void RunFiles::output(std::string what, const fs::path& path) {
  if (path.empty()) return;
  outputs_.push_back({std::move(what), path, {}});
}

void RunFiles::validate() const {
  for (const auto& i : inputs_) {
    std::error_code ec;
    const auto st = fs::status(i.path, ec);
    if (!fs::exists(st)) throw std::runtime_error(fmt::format("{}: no such file ({})", i.path.string(), i.what));
    if (fs::is_directory(st))
      throw std::runtime_error(fmt::format("{}: is a directory, not a file ({})", i.path.string(), i.what));
  }
  for (std::size_t k = 0; k < outputs_.size(); ++k) {
    const auto& o = outputs_[k];
    const std::string name = o.path.string();
    std::error_code ec;
    if (fs::is_directory(o.path, ec))
      throw std::runtime_error(fmt::format("{}: {} is a directory, not a file", name, o.what));
    const fs::path dir = fs::absolute(o.path, ec).parent_path();
    if (!fs::is_directory(dir, ec))
      throw std::runtime_error(fmt::format("{}: {}: directory {} does not exist", name, o.what, dir.string()));
    if (::access(dir.c_str(), W_OK | X_OK) != 0)
      throw std::runtime_error(fmt::format("{}: {}: directory {} is not writable", name, o.what, dir.string()));
    const long name_max = ::pathconf(dir.c_str(), _PC_NAME_MAX);
    if (name_max > 0 && o.path.filename().string().size() > static_cast<std::size_t>(name_max))
      throw std::runtime_error(fmt::format("{}: {}: file name longer than {} bytes", name, o.what, name_max));
    for (const auto& i : inputs_)
      if (same_file(o.path, i.path))
        throw std::runtime_error(fmt::format("{}: {} would overwrite the {} {}", name, o.what, i.what,
                                             i.path.string()));
    for (std::size_t j = 0; j < k; ++j)
      if (same_file(o.path, outputs_[j].path))
        throw std::runtime_error(fmt::format("{}: {} and {} name the same file", name, outputs_[j].what, o.what));
  }
}

RunFiles::File& RunFiles::find_output(const std::string& what) {
  for (auto& o : outputs_)
    if (o.what == what) return o;
  throw std::logic_error("RunFiles: no output registered as " + what);
}

void RunFiles::write(const std::string& what, const std::function<void(const fs::path&)>& writer) {
  File& o = find_output(what);
  if (o.tmp.empty()) {
    // Beside the target (so the rename stays on one file system), hidden, same extension, short
    // (a target name near the length limit must still leave room for the writer's own suffix).
    std::string ext = o.path.extension().string();
    if (ext.size() > 16) ext.clear();
    o.tmp = o.path.parent_path() / fmt::format(".snapmc-{}-{}{}", static_cast<long>(::getpid()), g_counter++, ext);
  }
  try {
    writer(o.tmp);
  } catch (const std::exception& e) {
    const std::string tmp = o.tmp.string(), target = o.path.string();
    std::string msg = e.what();
    if (msg.find(tmp) == std::string::npos) throw;  // as it was (an MPI run's agreed failure stays one)
    for (std::size_t at = msg.find(tmp); at != std::string::npos; at = msg.find(tmp, at + target.size()))
      msg.replace(at, tmp.size(), target);
    throw std::runtime_error(msg);
  }
}

void RunFiles::write_text(const std::string& what, const std::string& text) {
  write(what, [&](const fs::path& tmp) {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error(fmt::format("{}: cannot open for writing", tmp.string()));
    out << text;
    out.close();
    if (!out) throw std::runtime_error(fmt::format("{}: write failed (disk full?)", tmp.string()));
  });
}

void RunFiles::commit() {
  for (auto& o : outputs_) {
    if (o.tmp.empty()) continue;
    std::error_code ec;
    if (!fs::exists(o.tmp, ec))
      throw std::runtime_error(fmt::format("{}: {} was not written", o.path.string(), o.what));
  }
  for (auto& o : outputs_) {
    if (o.tmp.empty()) continue;
    std::error_code ec;
    fs::rename(o.tmp, o.path, ec);
    if (ec) throw std::runtime_error(fmt::format("{}: cannot rename temporary file: {}", o.path.string(), ec.message()));
    o.tmp.clear();
  }
  committed_ = true;
}

}  // namespace snapmc::cli
