// read_unstructured: chooses the unstructured-mesh reader by file extension.

#include <string>

#include <fmt/format.h>

#include <snapmc/formats/unstructured_io.hpp>

namespace snapmc::formats {

UnstructuredGrid read_unstructured(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  for (char& c : ext)
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  if (ext == ".vtu") return read_vtu(path);
  if (ext == ".vtk") return read_vtk_unstructured(path);
  if (ext == ".msh") return read_gmsh(path);
  throw FormatError(fmt::format("{}: unknown unstructured mesh extension '{}'; supported: .vtu (VTK XML "
                                "UnstructuredGrid), .vtk (VTK legacy UNSTRUCTURED_GRID), .msh (Gmsh 2.2 / 4.1)",
                                path.string(), ext.empty() ? std::string("(none)") : ext));
}

}  // namespace snapmc::formats
