#pragma once
// What kind of input a file is, from its extension (and, for legacy .vtk, its DATASET line).
#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <string>

namespace snapmc::cli {

inline std::string lower_extension(const std::filesystem::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return e;
}

/// True for .vtu, .pvtu (a partitioned mesh), .msh and a legacy .vtk whose dataset is
/// UNSTRUCTURED_GRID.
inline bool is_unstructured_input(const std::filesystem::path& p) {
  const std::string e = lower_extension(p);
  if (e == ".vtu" || e == ".pvtu" || e == ".msh") return true;
  if (e != ".vtk") return false;
  std::ifstream in(p, std::ios::binary);
  std::string line;
  for (int i = 0; i < 8 && std::getline(in, line); ++i)
    if (line.find("UNSTRUCTURED_GRID") != std::string::npos) return true;
  return false;
}

}  // namespace snapmc::cli
