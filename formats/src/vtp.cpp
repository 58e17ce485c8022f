// VTK XML PolyData surface meshes.

#include "detail/vtp.hpp"

#include <bit>
#include <cstring>
#include <fmt/format.h>
#include <limits>
#include <string>
#include <vector>

#include <snapmc/formats/error.hpp>

#include "detail/atomic_file.hpp"
#include "detail/base64.hpp"
#include "detail/vtk_xml.hpp"

namespace snapmc::formats::detail {

namespace {

// One inline DataArray, base64 with a UInt64 byte-count header, or ascii.
template <class T>
void write_array(std::ostream& out, const char* type, const char* name, int components, const std::vector<T>& v,
                 bool ascii, std::string& buf) {
  out << "        <DataArray type=\"" << type << "\" Name=\"" << name << "\"";
  if (components != 1) out << " NumberOfComponents=\"" << components << "\"";
  out << " format=\"" << (ascii ? "ascii" : "binary") << "\">\n";
  buf.clear();
  if (ascii) {
    const std::size_t per_line = components == 1 ? 12 : static_cast<std::size_t>(components) * 2;
    for (std::size_t i = 0; i < v.size(); ++i) {
      buf += i % per_line == 0 ? "          " : " ";
      fmt::format_to(std::back_inserter(buf), "{}", v[i]);  // shortest round-trip form
      if (i % per_line == per_line - 1 || i + 1 == v.size()) buf += '\n';
    }
  } else {
    const std::uint64_t nbytes = v.size() * sizeof(T);
    // Header and data as one base64 run (what VTK writes for uncompressed arrays).
    std::vector<std::uint8_t> raw(sizeof nbytes + nbytes);
    std::memcpy(raw.data(), &nbytes, sizeof nbytes);
    if (nbytes) std::memcpy(raw.data() + sizeof nbytes, v.data(), nbytes);
    buf += "          ";
    base64_encode(raw.data(), raw.size(), buf);
    buf += '\n';
  }
  out << buf << "        </DataArray>\n";
}

}  // namespace

void write_vtp(const std::filesystem::path& path, const SurfaceMesh& mesh, bool ascii) {
  const bool normals = !mesh.normals.empty();
  if (normals && mesh.normals.size() != mesh.points.size())
    throw FormatError(fmt::format("{}: mesh has {} normals for {} points", path.string(), mesh.normals.size(),
                                  mesh.points.size()));
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
    for (std::uint32_t id : mesh.triangles[t])
      if (id >= mesh.points.size())
        throw FormatError(fmt::format("{}: triangle {} has point id {} out of range ({} points)", path.string(), t, id,
                                      mesh.points.size()));
  AtomicFile file(path);
  std::ostream& out = file.stream();
  out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\""
      << (std::endian::native == std::endian::big ? "BigEndian" : "LittleEndian") << "\" header_type=\"UInt64\">\n"
      << "  <PolyData>\n"
      << "    <Piece NumberOfPoints=\"" << mesh.points.size() << "\" NumberOfVerts=\"0\" NumberOfLines=\"0\" "
      << "NumberOfStrips=\"0\" NumberOfPolys=\"" << mesh.triangles.size() << "\">\n";
  std::string buf;
  if (normals) {
    out << "      <PointData Normals=\"Normals\">\n";
    std::vector<float> nv;
    nv.reserve(mesh.normals.size() * 3);
    for (const auto& n : mesh.normals) nv.insert(nv.end(), n.begin(), n.end());
    write_array(out, "Float32", "Normals", 3, nv, ascii, buf);
    out << "      </PointData>\n";
  }
  {
    out << "      <Points>\n";
    std::vector<double> xyz;
    xyz.reserve(mesh.points.size() * 3);
    for (const auto& p : mesh.points) xyz.insert(xyz.end(), p.begin(), p.end());
    write_array(out, "Float64", "Points", 3, xyz, ascii, buf);
    out << "      </Points>\n";
  }
  {
    out << "      <Polys>\n";
    std::vector<std::int64_t> conn, offs;
    conn.reserve(mesh.triangles.size() * 3);
    offs.reserve(mesh.triangles.size());
    for (const auto& t : mesh.triangles) {
      conn.insert(conn.end(), t.begin(), t.end());
      offs.push_back(static_cast<std::int64_t>(conn.size()));
    }
    write_array(out, "Int64", "connectivity", 1, conn, ascii, buf);
    write_array(out, "Int64", "offsets", 1, offs, ascii, buf);
    out << "      </Polys>\n";
  }
  out << "    </Piece>\n  </PolyData>\n</VTKFile>\n";
  file.commit();
}

SurfaceMesh read_vtp(const std::filesystem::path& path) {
  const VtkXmlFile f = load_vtk_xml(path, "PolyData");
  const XmlNode* pdn = child(f.root, "PolyData");
  if (!pdn) throw FormatError(fmt::format("{}: no <PolyData> element", f.file));
  const auto pieces = children(*pdn, "Piece");
  if (pieces.empty()) throw FormatError(fmt::format("{}: PolyData has no <Piece>", f.file));
  SurfaceMesh mesh;
  bool normals_everywhere = true;
  std::vector<std::array<float, 3>> normals;
  for (std::size_t p = 0; p < pieces.size(); ++p) {
    const XmlNode& piece = *pieces[p];
    const std::string where = fmt::format("Piece {}", p);
    const std::int64_t np = int_attribute(f, piece, "NumberOfPoints", where);
    if (np < 0 || np > std::numeric_limits<std::uint32_t>::max() - static_cast<std::int64_t>(mesh.points.size()))
      throw FormatError(fmt::format("{}: {}: NumberOfPoints={} is out of range", f.file, where, np));
    const auto base = static_cast<std::uint32_t>(mesh.points.size());
    const XmlNode* pts = child(piece, "Points");
    const XmlNode* parr = pts ? child(*pts, "DataArray") : nullptr;
    if (np > 0 && !parr) throw FormatError(fmt::format("{}: {}: <Points> DataArray is missing", f.file, where));
    if (parr) {
      DataArray da = decode_data_array(f, *parr, np, where + " Points");
      if (da.components != 3)
        throw FormatError(fmt::format("{}: {} Points DataArray '{}': NumberOfComponents={}, expected 3", f.file, where,
                                      da.name, da.components));
      const auto xyz = to_doubles(da.values);
      for (std::size_t i = 0; i + 2 < xyz.size(); i += 3) mesh.points.push_back({xyz[i], xyz[i + 1], xyz[i + 2]});
    }
    // Normals
    const XmlNode* narr = nullptr;
    if (const XmlNode* pd = child(piece, "PointData")) {
      if (const auto nn = attribute(*pd, "Normals")) narr = find_data_array(*pd, *nn);
      if (!narr) {
        narr = find_data_array(*pd, "Normals");
        if (narr && attribute(*narr, "NumberOfComponents").value_or("1") != "3") narr = nullptr;
      }
    }
    if (narr && normals_everywhere) {
      DataArray da = decode_data_array(f, *narr, np, where + " PointData");
      if (da.components != 3)
        throw FormatError(fmt::format("{}: {} PointData DataArray '{}': normals need 3 components, found {}", f.file,
                                      where, da.name, da.components));
      const auto nv = to_doubles(da.values);
      for (std::size_t i = 0; i + 2 < nv.size(); i += 3)
        normals.push_back({static_cast<float>(nv[i]), static_cast<float>(nv[i + 1]), static_cast<float>(nv[i + 2])});
    } else {
      normals_everywhere = false;
    }
    // Polys (fans) and Strips (alternating orientation).
    for (const char* section : {"Polys", "Strips"}) {
      const XmlNode* sec = child(piece, section);
      if (!sec) continue;
      const std::string sw = where + " " + section;
      const XmlNode* ca = find_data_array(*sec, "connectivity");
      const XmlNode* oa = find_data_array(*sec, "offsets");
      if (!ca || !oa) {
        if (!ca && !oa && !child(*sec, "DataArray")) continue;  // an empty section
        throw FormatError(fmt::format("{}: {}: DataArray '{}' is missing", f.file, sw, ca ? "offsets" : "connectivity"));
      }
      const std::string count_attr = std::string("NumberOf") + section;
      const std::int64_t ncells = attribute(piece, count_attr.c_str()) ? int_attribute(f, piece, count_attr.c_str(), where) : -1;
      const auto conn = to_int64s(decode_data_array(f, *ca, -1, sw).values,
                                  fmt::format("{}: {} DataArray 'connectivity'", f.file, sw));
      const auto offs = to_int64s(decode_data_array(f, *oa, ncells, sw).values,
                                  fmt::format("{}: {} DataArray 'offsets'", f.file, sw));
      std::int64_t begin = 0;
      for (std::size_t c = 0; c < offs.size(); ++c) {
        const std::int64_t end = offs[c];
        if (end < begin || end > static_cast<std::int64_t>(conn.size()))
          throw FormatError(fmt::format("{}: {} DataArray 'offsets': entry {} = {} is {}", f.file, sw, c, end,
                                        end < begin ? "decreasing" : "beyond the connectivity"));
        for (std::int64_t q = begin; q < end; ++q)
          if (conn[static_cast<std::size_t>(q)] < 0 || conn[static_cast<std::size_t>(q)] >= np)
            throw FormatError(fmt::format("{}: {} DataArray 'connectivity': id {} of cell {} is out of range [0, {})",
                                          f.file, sw, conn[static_cast<std::size_t>(q)], c, np));
        auto id = [&](std::int64_t q) { return base + static_cast<std::uint32_t>(conn[static_cast<std::size_t>(q)]); };
        if (section[0] == 'P') {
          for (std::int64_t q = begin + 1; q + 1 < end; ++q) mesh.triangles.push_back({id(begin), id(q), id(q + 1)});
        } else {
          for (std::int64_t q = begin; q + 2 < end; ++q) {
            if ((q - begin) % 2 == 0) mesh.triangles.push_back({id(q), id(q + 1), id(q + 2)});
            else mesh.triangles.push_back({id(q + 1), id(q), id(q + 2)});
          }
        }
        begin = end;
      }
      if (begin != static_cast<std::int64_t>(conn.size()))
        throw FormatError(fmt::format("{}: {} DataArray 'connectivity': {} ids, but 'offsets' ends at {}", f.file, sw,
                                      conn.size(), begin));
    }
  }
  if (normals_everywhere && normals.size() == mesh.points.size()) mesh.normals = std::move(normals);
  return mesh;
}

}  // namespace snapmc::formats::detail
