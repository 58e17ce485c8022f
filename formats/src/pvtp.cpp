// The .pvtp index of a surface written in pieces (pvtp.hpp). The arrays it declares are the ones
// write_vtp writes: Float64 points, Float32 "Normals", Int64 connectivity and offsets.

#include <snapmc/formats/pvtp.hpp>

#include <bit>

#include <fmt/format.h>

#include "detail/atomic_file.hpp"

namespace snapmc::formats {
namespace {

std::string xml_escaped(const std::string& s) {
  std::string out;
  for (const char c : s) {
    if (c == '&') out += "&amp;";
    else if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '"') out += "&quot;";
    else out += c;
  }
  return out;
}

}  // namespace

std::string pvtp_piece_name(const std::filesystem::path& index, int rank) {
  const std::string stem = index.stem().string();
  return fmt::format("{}/{}_{}.vtp", stem, stem, rank);
}

std::filesystem::path pvtp_piece_path(const std::filesystem::path& index, int rank) {
  return index.parent_path() / pvtp_piece_name(index, rank);
}

void write_pvtp_index(const std::filesystem::path& index, const std::vector<std::string>& pieces, bool normals) {
  detail::AtomicFile file(index);
  std::ostream& out = file.stream();
  out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"PPolyData\" version=\"1.0\" byte_order=\""
      << (std::endian::native == std::endian::big ? "BigEndian" : "LittleEndian") << "\" header_type=\"UInt64\">\n"
      << "  <PPolyData GhostLevel=\"0\">\n";
  if (normals)
    out << "    <PPointData Normals=\"Normals\">\n"
        << "      <PDataArray type=\"Float32\" Name=\"Normals\" NumberOfComponents=\"3\"/>\n"
        << "    </PPointData>\n";
  out << "    <PPoints>\n      <PDataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\"/>\n    </PPoints>\n"
      << "    <PPolys>\n      <PDataArray type=\"Int64\" Name=\"connectivity\"/>\n"
      << "      <PDataArray type=\"Int64\" Name=\"offsets\"/>\n    </PPolys>\n";
  for (const auto& p : pieces) out << "    <Piece Source=\"" << xml_escaped(p) << "\"/>\n";
  out << "  </PPolyData>\n</VTKFile>\n";
  file.commit();
}

}  // namespace snapmc::formats
