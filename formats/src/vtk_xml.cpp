// VTK XML ImageData (.vti) and UnstructuredGrid (.vtu) readers.

#include <cmath>
#include <cstring>
#include <memory>
#include <fmt/format.h>
#include <limits>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <variant>

#include <snapmc/core/vtk_order.hpp>
#include <snapmc/formats/unstructured_io.hpp>
#include <snapmc/formats/volume_io.hpp>

#include <snapmc/formats/volume_stream.hpp>

#include "detail/plane_stream.hpp"
#include "detail/vtk_xml.hpp"
#include "detail/vtu_piece.hpp"

namespace snapmc::formats {

using detail::XmlNode;

namespace {

std::string array_names(const XmlNode& parent) {
  std::string s;
  for (const auto& [k, v] : parent) {
    if (k != "DataArray") continue;
    if (!s.empty()) s += ", ";
    s += '\'';
    s += detail::attribute(v, "Name").value_or("");
    s += '\'';
  }
  return s.empty() ? "none" : s;
}

std::array<std::int64_t, 6> extent_attribute(const detail::VtkXmlFile& f, const XmlNode& node, const char* name,
                                             const std::string& where) {
  const auto v = detail::number_list_attribute(f, node, name, 6, where);
  std::array<std::int64_t, 6> e{};
  for (int i = 0; i < 6; ++i) {
    if (v[static_cast<std::size_t>(i)] != std::floor(v[static_cast<std::size_t>(i)]) ||
        std::abs(v[static_cast<std::size_t>(i)]) > 1e15)
      throw FormatError(fmt::format("{}: {}: {} must hold integers", f.file, where, name));
    e[static_cast<std::size_t>(i)] = static_cast<std::int64_t>(v[static_cast<std::size_t>(i)]);
  }
  for (int a = 0; a < 3; ++a)
    if (e[static_cast<std::size_t>(2 * a + 1)] < e[static_cast<std::size_t>(2 * a)])
      throw FormatError(fmt::format("{}: {}: {} has an empty range on axis {}", f.file, where, name, a));
  return e;
}

// The point array a volume reads: by name, else the Scalars attribute, else the first 1-component.
const XmlNode* choose_scalar_array(const detail::VtkXmlFile& f, const XmlNode& pd, const std::string& field,
                                   const std::string& where) {
  if (!field.empty()) {
    const XmlNode* a = detail::find_data_array(pd, field);
    if (!a)
      throw FormatError(fmt::format("{}: {} PointData: no DataArray named '{}' (arrays: {})", f.file, where, field,
                                    array_names(pd)));
    return a;
  }
  if (const auto s = detail::attribute(pd, "Scalars"); s && !s->empty())
    if (const XmlNode* a = detail::find_data_array(pd, *s)) return a;
  for (const auto& [k, v] : pd)
    if (k == "DataArray" && detail::attribute(v, "NumberOfComponents").value_or("1") == "1") return &v;
  throw FormatError(fmt::format("{}: {} PointData: no scalar (1-component) DataArray (arrays: {})", f.file, where,
                                array_names(pd)));
}

// What <ImageData> says before any piece: geometry (in `vol`, no values) and extents.
struct VtiGeometry {
  Volume vol;
  std::array<std::int64_t, 6> whole{};
  std::uint64_t total = 1;  // points
  std::vector<const XmlNode*> pieces;
};

VtiGeometry vti_geometry(const detail::VtkXmlFile& f) {
  const XmlNode* img = detail::child(f.root, "ImageData");
  if (!img) throw FormatError(fmt::format("{}: no <ImageData> element", f.file));
  const auto whole = extent_attribute(f, *img, "WholeExtent", "ImageData");
  std::array<double, 3> origin{0, 0, 0}, spacing{1, 1, 1};
  if (detail::attribute(*img, "Origin")) {
    const auto o = detail::number_list_attribute(f, *img, "Origin", 3, "ImageData");
    origin = {o[0], o[1], o[2]};
  }
  if (detail::attribute(*img, "Spacing")) {
    const auto s = detail::number_list_attribute(f, *img, "Spacing", 3, "ImageData");
    spacing = {s[0], s[1], s[2]};
  }
  for (int a = 0; a < 3; ++a)
    if (!(spacing[static_cast<std::size_t>(a)] > 0) || !std::isfinite(spacing[static_cast<std::size_t>(a)]))
      throw FormatError(fmt::format("{}: ImageData: Spacing must be positive, found {} on axis {}", f.file,
                                    spacing[static_cast<std::size_t>(a)], a));
  if (detail::attribute(*img, "Direction")) {
    const auto d = detail::number_list_attribute(f, *img, "Direction", 9, "ImageData");
    for (int i = 0; i < 9; ++i)
      if (std::abs(d[static_cast<std::size_t>(i)] - (i % 4 == 0 ? 1.0 : 0.0)) > 1e-12)
        throw FormatError(fmt::format(
            "{}: ImageData: Direction=\"{}\" is not the identity; rotated or flipped image axes are not supported",
            f.file, detail::attribute(*img, "Direction").value_or("")));
  }

  VtiGeometry g;
  Volume& vol = g.vol;
  std::uint64_t& total = g.total;
  g.whole = whole;
  for (int a = 0; a < 3; ++a) {
    const std::int64_t n = whole[static_cast<std::size_t>(2 * a + 1)] - whole[static_cast<std::size_t>(2 * a)] + 1;
    vol.dims[static_cast<std::size_t>(a)] = n;
    if (static_cast<std::uint64_t>(n) > (std::uint64_t{1} << 40) / total)
      throw FormatError(fmt::format("{}: ImageData: WholeExtent gives too many points", f.file));
    total *= static_cast<std::uint64_t>(n);
    vol.spacing[static_cast<std::size_t>(a)] = spacing[static_cast<std::size_t>(a)];
    // VTK's Origin is the position of index 0, which need not be inside the extent.
    vol.origin[static_cast<std::size_t>(a)] = origin[static_cast<std::size_t>(a)] +
                                              static_cast<double>(whole[static_cast<std::size_t>(2 * a)]) *
                                                  spacing[static_cast<std::size_t>(a)];
  }

  g.pieces = detail::children(*img, "Piece");
  if (g.pieces.empty()) throw FormatError(fmt::format("{}: ImageData has no <Piece>", f.file));
  return g;
}

// A piece's Extent (default: the whole extent), checked to lie inside the whole extent.
std::array<std::int64_t, 6> piece_extent(const detail::VtkXmlFile& f, const VtiGeometry& g, std::size_t p) {
  const std::string where = fmt::format("Piece {}", p);
  const auto& whole = g.whole;
  const auto ext = detail::attribute(*g.pieces[p], "Extent") ? extent_attribute(f, *g.pieces[p], "Extent", where) : whole;
  for (int a = 0; a < 3; ++a)
    if (ext[static_cast<std::size_t>(2 * a)] < whole[static_cast<std::size_t>(2 * a)] ||
        ext[static_cast<std::size_t>(2 * a + 1)] > whole[static_cast<std::size_t>(2 * a + 1)])
      throw FormatError(fmt::format("{}: {}: Extent lies outside WholeExtent", f.file, where));
  return ext;
}

const XmlNode& piece_point_data(const detail::VtkXmlFile& f, const XmlNode& piece, const std::string& where) {
  const XmlNode* pd = detail::child(piece, "PointData");
  if (!pd) throw FormatError(fmt::format("{}: {}: no <PointData> (a volume needs point values)", f.file, where));
  return *pd;
}

[[noreturn]] void fail_components(const detail::VtkXmlFile& f, const std::string& where, const std::string& name,
                                  int components) {
  throw FormatError(fmt::format("{}: {} PointData DataArray '{}' has {} components; a volume needs a scalar", f.file,
                                where, name, components));
}

}  // namespace

Volume read_vti(const std::filesystem::path& path, const std::string& field) {
  const detail::VtkXmlFile f = detail::load_vtk_xml(path, "ImageData");
  VtiGeometry g = vti_geometry(f);
  Volume& vol = g.vol;
  const auto& whole = g.whole;
  const auto& pieces = g.pieces;
  const std::uint64_t total = g.total;
  std::uint64_t covered = 0;
  bool have_values = false;
  ScalarType vtype = ScalarType::UInt8;
  for (std::size_t p = 0; p < pieces.size(); ++p) {
    const std::string where = fmt::format("Piece {}", p);
    const auto ext = piece_extent(f, g, p);
    const std::int64_t px = ext[1] - ext[0] + 1, py = ext[3] - ext[2] + 1, pz = ext[5] - ext[4] + 1;
    const XmlNode* arr = choose_scalar_array(f, piece_point_data(f, *pieces[p], where), field, where);
    detail::DataArray da = detail::decode_data_array(f, *arr, px * py * pz, where + " PointData");
    if (da.components != 1) fail_components(f, where, da.name, da.components);
    if (!have_values) {
      vol.field_name = da.name;
      vtype = static_cast<ScalarType>(da.values.index());
    } else if (static_cast<ScalarType>(da.values.index()) != vtype) {
      throw FormatError(fmt::format("{}: {} DataArray '{}' has another type than in piece 0", f.file, where, da.name));
    }
    if (pieces.size() == 1 && ext == whole) {
      vol.values = std::move(da.values);
      have_values = true;
      covered = total;
      break;
    }
    if (!have_values) vol.values = detail::make_scalar_array(vtype, static_cast<std::size_t>(total));
    have_values = true;
    // Copy the piece's rows into the whole grid (pieces share their boundary points).
    std::visit(
        [&](auto& dst) {
          const auto& src = std::get<std::decay_t<decltype(dst)>>(da.values);
          for (std::int64_t k = 0; k < pz; ++k)
            for (std::int64_t j = 0; j < py; ++j) {
              const std::int64_t gi = (ext[0] - whole[0]) +
                                      vol.dims[0] * ((ext[2] - whole[2] + j) + vol.dims[1] * (ext[4] - whole[4] + k));
              std::copy_n(src.begin() + (j + py * k) * px, px, dst.begin() + gi);
            }
        },
        vol.values);
    covered += static_cast<std::uint64_t>(px * py * pz);
  }
  if (covered < total)
    throw FormatError(fmt::format("{}: the pieces do not cover the WholeExtent ({} of {} points)", f.file, covered, total));
  return vol;
}

// ---- VTI streams -----------------------------------------------------------------------------

namespace {

// One appended array. Raw data: uncompressed, a pread per call; zlib, only the blocks the planes
// overlap are read and inflated (the last one kept, as the next call usually starts in it).
// Base64 data is decoded forward from the file's mapping: skipped bytes (or skipped compressed
// blocks, never inflated) are decoded and dropped.
class VtiStream final : public detail::PlaneStream {
 public:
  VtiStream(std::shared_ptr<detail::InputFile> in, std::unique_ptr<detail::MappedFile> map, const Volume& geo,
            detail::AppendedArray a, bool big)
      : PlaneStream(in->name(), VolumeInfo{geo.dims, geo.spacing, geo.origin, a.type, a.name}), in_(std::move(in)),
        map_(std::move(map)), a_(std::move(a)), big_(big) {
    if (a_.zlib) {
      starts_.reserve(a_.zlib->csize.size() + 1);
      std::uint64_t at = a_.data_offset;
      for (const std::uint64_t c : a_.zlib->csize) {
        starts_.push_back(at);
        at += c;
      }
    }
  }

 private:
  void read(std::int64_t k0, std::int64_t k1, std::span<std::byte> dst) override {
    const std::uint64_t off = static_cast<std::uint64_t>(k0) * static_cast<std::uint64_t>(info_.plane_bytes());
    if (a_.zlib) {
      read_blocks(off, dst);
    } else if (a_.base64) {
      if (off > b64_pos_) decode(nullptr, off - b64_pos_, "array");
      decode(dst.data(), dst.size(), "array");
    } else {
      in_->read_exact(dst.data(), dst.size(), a_.data_offset + off, fmt::format("{} planes {}..{}", a_.ctx, k0, k1 - 1));
    }
    detail::to_host(dst, scalar_type_size(info_.type), big_);
  }

  void read_blocks(std::uint64_t off, std::span<std::byte> dst) {
    const detail::ZlibBlocks& z = *a_.zlib;
    auto* out = reinterpret_cast<std::uint8_t*>(dst.data());
    std::uint64_t done = 0;
    while (done < dst.size()) {
      const std::uint64_t pos = off + done;
      const std::size_t b = static_cast<std::size_t>(pos / z.block);
      const std::uint64_t in_block = pos - b * z.block;
      const std::uint64_t m = std::min<std::uint64_t>(dst.size() - done, z.block_size(b) - in_block);
      if (in_block == 0 && m == z.block_size(b)) {
        inflate(b, out + done);  // a whole block: straight into place
      } else {
        if (cached_ != b) {
          cache_.resize(static_cast<std::size_t>(z.block));
          inflate(b, cache_.data());
          cached_ = b;
        }
        std::memcpy(out + done, cache_.data() + in_block, static_cast<std::size_t>(m));
      }
      done += m;
    }
  }

  // Block b's compressed bytes into cbuf_ (base64: the blocks before it decoded and dropped).
  void inflate(std::size_t b, std::uint8_t* to) {
    cbuf_.resize(static_cast<std::size_t>(a_.zlib->csize[b]));
    if (a_.base64) {
      for (; next_block_ < b; ++next_block_) decode(nullptr, a_.zlib->csize[next_block_], "compressed block");
      decode(reinterpret_cast<std::byte*>(cbuf_.data()), cbuf_.size(), "compressed block");
      ++next_block_;
    } else {
      in_->read_exact(cbuf_.data(), cbuf_.size(), starts_[b], fmt::format("{} compressed block {}", a_.ctx, b));
    }
    detail::uncompress_block(a_.ctx, *a_.zlib, b, cbuf_.data(), to);
  }

  // The next `n` base64-decoded bytes into dst (nullptr: dropped).
  void decode(std::byte* dst, std::uint64_t n, const char* what) {
    std::vector<std::byte> scratch(dst ? 0 : static_cast<std::size_t>(std::min<std::uint64_t>(n, 1 << 16)));
    for (std::uint64_t done = 0; done < n;) {
      const std::size_t m = static_cast<std::size_t>(dst ? n - done : std::min<std::uint64_t>(n - done, scratch.size()));
      bool ok = false;
      try {
        ok = a_.base64->read(dst ? dst + done : scratch.data(), m);
      } catch (const std::invalid_argument& e) {
        throw FormatError(fmt::format("{}: bad base64 data: {}", a_.ctx, e.what()));
      }
      if (!ok) throw FormatError(fmt::format("{}: truncated: the base64 {} data ends early", a_.ctx, what));
      done += m;
    }
    b64_pos_ += n;
  }

  std::shared_ptr<detail::InputFile> in_;
  std::unique_ptr<detail::MappedFile> map_;  // base64: the text a_.base64 reads
  detail::AppendedArray a_;
  bool big_;
  std::vector<std::uint64_t> starts_;  // raw: file offset of each compressed block
  std::vector<std::uint8_t> cbuf_, cache_;
  std::size_t cached_ = static_cast<std::size_t>(-1);
  std::uint64_t b64_pos_ = 0;   // base64 uncompressed: decoded bytes consumed
  std::size_t next_block_ = 0;  // base64 zlib: the block the reader stands at
};

}  // namespace

std::unique_ptr<PlaneSource> detail::open_vti_stream(const std::filesystem::path& path, const std::string& field) {
  const detail::VtkXmlFile f = detail::load_vtk_xml_header(path, "ImageData");
  const VtiGeometry g = vti_geometry(f);
  if (g.pieces.size() != 1 || piece_extent(f, g, 0) != g.whole)
    throw NotStreamable(fmt::format("{}: an ImageData of {} pieces cannot be streamed (only one piece covering the "
                                    "WholeExtent); read it whole with read_volume", f.file, g.pieces.size()));
  const std::string where = "Piece 0";
  const XmlNode* arr = choose_scalar_array(f, piece_point_data(f, *g.pieces[0], where), field, where);
  auto in = std::make_shared<detail::InputFile>(path);
  auto map = f.appended_raw ? nullptr : std::make_unique<detail::MappedFile>(path);
  detail::AppendedArray a = detail::locate_appended_array(f, *arr, static_cast<std::int64_t>(g.total),
                                                          where + " PointData", *in, map ? map->view() : "");
  if (a.components != 1) fail_components(f, where, a.name, a.components);
  return std::make_unique<VtiStream>(std::move(in), std::move(map), g.vol, std::move(a), f.big_endian);
}

// ---------------------------------------------------------------------------------------------

namespace {

// Corner count of each 3-D type after conversion, and the linear type it becomes.
struct CellMap {
  int min_points;   // points the VTK cell must list (-1: variable)
  std::uint8_t to;  // type stored
  int keep;         // leading points kept (-1: all)
};

CellMap cell_map(int t) {
  using namespace cells;
  switch (t) {
    case kVtkVertex: return {1, kVtkVertex, -1};
    case kVtkLine: return {2, kVtkLine, -1};
    case kVtkTriangle: return {3, kVtkTriangle, -1};
    case kVtkPixel: case kVtkQuad: return {4, static_cast<std::uint8_t>(t), -1};
    case kVtkTetra: return {4, kVtkTetra, -1};
    case kVtkVoxel: return {8, kVtkHexahedron, -1};  // bit order already
    case kVtkHexahedron: return {8, kVtkHexahedron, -1};
    case kVtkWedge: return {6, kVtkWedge, -1};
    case kVtkPyramid: return {5, kVtkPyramid, -1};
    case kVtkPentagonalPrism: return {10, kVtkPentagonalPrism, -1};
    case kVtkHexagonalPrism: return {12, kVtkHexagonalPrism, -1};
    case kVtkQuadraticTetra: return {10, kVtkTetra, 4};
    case kVtkQuadraticHexahedron: return {20, kVtkHexahedron, 8};
    case kVtkTriquadraticHexahedron: return {27, kVtkHexahedron, 8};
    case kVtkBiquadraticQuadraticHexahedron: return {24, kVtkHexahedron, 8};
    case kVtkQuadraticWedge: return {15, kVtkWedge, 6};
    case kVtkQuadraticLinearWedge: return {12, kVtkWedge, 6};
    case kVtkBiquadraticQuadraticWedge: return {18, kVtkWedge, 6};
    case kVtkQuadraticPyramid: return {13, kVtkPyramid, 5};
    case 37: return {19, kVtkPyramid, 5};  // VTK_TRIQUADRATIC_PYRAMID
    // Lagrange and Bezier cells list their corners first, in the linear cell's order.
    case 71: case 78: return {4, kVtkTetra, 4};
    case 72: case 79: return {8, kVtkHexahedron, 8};
    case 73: case 80: return {6, kVtkWedge, 6};
    case 74: case 81: return {5, kVtkPyramid, 5};
    case kVtkQuadraticEdge: return {3, static_cast<std::uint8_t>(t), -1};
    case kVtkQuadraticTriangle: return {6, static_cast<std::uint8_t>(t), -1};
    case kVtkQuadraticQuad: return {8, static_cast<std::uint8_t>(t), -1};
    case kVtkBiquadraticQuad: return {9, static_cast<std::uint8_t>(t), -1};
    case kVtkPolyhedron: return {4, kVtkPolyhedron, -1};
    default: return {-1, static_cast<std::uint8_t>(t), -1};  // kept as is (the mesher skips it)
  }
}

bool is_vtk_hex_order(int t) { return t == cells::kVtkHexahedron || t == 25 || t == 29 || t == 33 || t == 72 || t == 79; }

std::vector<std::int64_t> int_array(const detail::VtkXmlFile& f, const XmlNode& cellsnode, const char* name,
                                    std::int64_t expected, const std::string& where, bool required = true) {
  const XmlNode* a = detail::find_data_array(cellsnode, name);
  if (!a) {
    if (!required) return {};
    throw FormatError(fmt::format("{}: {} Cells: DataArray '{}' is missing", f.file, where, name));
  }
  detail::DataArray da = detail::decode_data_array(f, *a, expected, where + " Cells");
  return detail::to_int64s(da.values, fmt::format("{}: {} Cells DataArray '{}'", f.file, where, name));
}

// VTK >= 9.4 stores polyhedra as faces shared by index (face_connectivity + face_offsets, and per
// cell polyhedron_to_faces + polyhedron_offsets). Rebuild the classic per-cell face stream
// ('faces' with end offsets 'faceoffsets', -1 for other cells), which the reader then validates.
void polyhedra_to_face_stream(const detail::VtkXmlFile& f, const XmlNode& cn, const std::string& where,
                              const std::vector<std::int64_t>& types, std::vector<std::int64_t>& faces,
                              std::vector<std::int64_t>& faceoffs) {
  auto p2f = int_array(f, cn, "polyhedron_to_faces", -1, where);
  auto poffs = int_array(f, cn, "polyhedron_offsets", -1, where);
  auto fconn = int_array(f, cn, "face_connectivity", -1, where);
  auto foffs = int_array(f, cn, "face_offsets", -1, where);
  const std::size_t nc = types.size();
  if (poffs.size() == nc + 1 && poffs[0] == 0) poffs.erase(poffs.begin());
  if (!foffs.empty() && foffs[0] == 0) foffs.erase(foffs.begin());  // a face is never empty
  if (poffs.size() != nc)
    throw FormatError(fmt::format("{}: {} Cells DataArray 'polyhedron_offsets': {} entries, expected NumberOfCells={}",
                                  f.file, where, poffs.size(), nc));
  faceoffs.assign(nc, -1);
  std::int64_t pb = 0;
  for (std::size_t c = 0; c < nc; ++c) {
    const std::int64_t pe = poffs[c];
    if (pe < pb || pe > static_cast<std::int64_t>(p2f.size()))
      throw FormatError(fmt::format("{}: {} Cells DataArray 'polyhedron_offsets': entry {} = {} is decreasing or beyond "
                                    "'polyhedron_to_faces'", f.file, where, c, pe));
    if (types[c] == cells::kVtkPolyhedron) {
      faces.push_back(pe - pb);
      for (std::int64_t q = pb; q < pe; ++q) {
        const std::int64_t fid = p2f[static_cast<std::size_t>(q)];
        if (fid < 0 || fid >= static_cast<std::int64_t>(foffs.size()))
          throw FormatError(fmt::format("{}: {} Cells DataArray 'polyhedron_to_faces': face id {} of cell {} is out of "
                                        "range [0, {})", f.file, where, fid, c, foffs.size()));
        const std::int64_t fb = fid == 0 ? 0 : foffs[static_cast<std::size_t>(fid - 1)];
        const std::int64_t fe = foffs[static_cast<std::size_t>(fid)];
        if (fb < 0 || fe < fb || fe > static_cast<std::int64_t>(fconn.size()))
          throw FormatError(fmt::format("{}: {} Cells DataArray 'face_offsets': face {} spans [{}, {}) outside "
                                        "'face_connectivity' ({} ids)", f.file, where, fid, fb, fe, fconn.size()));
        faces.push_back(fe - fb);
        faces.insert(faces.end(), fconn.begin() + fb, fconn.begin() + fe);
      }
      faceoffs[c] = static_cast<std::int64_t>(faces.size());
    }
    pb = pe;
  }
}

// The <Cells> arrays of one piece, the polyhedron faces in the classic per-cell stream layout.
struct VtuCellArrays {
  std::vector<std::int64_t> types;
  std::vector<std::int64_t> offs;  // end offsets, one per cell
  std::vector<std::int64_t> conn;
  std::vector<std::int64_t> faces;
  std::vector<std::int64_t> faceoffs;
};

VtuCellArrays read_cell_arrays(const detail::VtkXmlFile& f, const XmlNode& cn, const std::string& where,
                               std::int64_t nc) {
  VtuCellArrays ca;
  ca.types = int_array(f, cn, "types", nc, where);
  ca.offs = int_array(f, cn, "offsets", -1, where);
  ca.conn = int_array(f, cn, "connectivity", -1, where);
  // VTK XML stores end offsets; accept also a leading 0 (ncells+1 entries).
  if (ca.offs.size() == static_cast<std::size_t>(nc) + 1 && !ca.offs.empty() && ca.offs[0] == 0)
    ca.offs.erase(ca.offs.begin());
  if (ca.offs.size() != static_cast<std::size_t>(nc))
    throw FormatError(fmt::format("{}: {} Cells DataArray 'offsets': {} entries, expected NumberOfCells={}", f.file,
                                  where, ca.offs.size(), nc));
  ca.faces = int_array(f, cn, "faces", -1, where, false);
  ca.faceoffs = int_array(f, cn, "faceoffsets", -1, where, false);
  if (ca.faces.empty() && detail::find_data_array(cn, "polyhedron_offsets"))
    polyhedra_to_face_stream(f, cn, where, ca.types, ca.faces, ca.faceoffs);
  if (!ca.faceoffs.empty() && ca.faceoffs.size() != static_cast<std::size_t>(nc))
    throw FormatError(fmt::format("{}: {} Cells DataArray 'faceoffsets': {} entries, expected NumberOfCells={}",
                                  f.file, where, ca.faceoffs.size(), nc));
  return ca;
}

// Reads the pieces of an UnstructuredGrid one after the other into one grid (point ids of later
// pieces shifted past the earlier pieces' points). Given PieceIdNames (the file is a piece of a
// partitioned mesh), it also takes out the global ids and ghost flags of each piece, appended as
// the points and cells are, and leaves those arrays out of the point fields.
class VtuReader {
 public:
  explicit VtuReader(const detail::VtkXmlFile& f, const detail::PieceIdNames* ids = nullptr) : f_(f), ids_(ids) {
    g_.offsets.push_back(0);
  }

  void piece(const XmlNode& piece, std::size_t p) {
    p_ = p;
    where_ = fmt::format("Piece {}", p);
    np_ = detail::int_attribute(f_, piece, "NumberOfPoints", where_);
    nc_ = detail::int_attribute(f_, piece, "NumberOfCells", where_);
    if (np_ < 0 || nc_ < 0)
      throw FormatError(fmt::format("{}: {}: NumberOfPoints/NumberOfCells must not be negative", f_.file, where_));
    base_ = static_cast<std::int64_t>(g_.points.size());
    const std::size_t cells_before = g_.cell_types.size();
    read_points(piece);
    read_cells(piece);
    if (ids_) {
      read_point_ids(piece);
      read_cell_ids(piece, cells_before);
      read_cell_ghosts(piece, cells_before);
    }
    read_point_data(piece);
    if (p == 0)
      if (const XmlNode* cd = detail::child(piece, "CellData"))
        for (const auto& [k, v] : *cd) {
          if (k != "DataArray") continue;
          const std::string name = detail::attribute(v, "Name").value_or("");
          if (ids_ && ((!cell_id_array_.empty() && name == cell_id_array_) || name == kGhostArray)) continue;
          g_.other_arrays.push_back(name);
        }
  }

  /// Cells, points and fields held in memory (unstructured_from_vtk): one piece, checked and
  /// converted as a file's.
  void arrays(std::vector<std::array<double, 3>> points, const VtuCellArrays& ca, std::vector<PointField> fields) {
    where_ = "cells";
    np_ = static_cast<std::int64_t>(points.size());
    nc_ = static_cast<std::int64_t>(ca.types.size());
    g_.points = std::move(points);
    add_cells(ca);
    for (auto& pf : fields) {
      if (pf.components < 1 || pf.values.size() != static_cast<std::size_t>(np_) * static_cast<std::size_t>(pf.components))
        throw FormatError(fmt::format("{}: point field '{}': {} values for {} points of {} component(s)", f_.file,
                                      pf.name, pf.values.size(), np_, pf.components));
      g_.point_fields.push_back(std::move(pf));
    }
  }

  UnstructuredGrid take() { return std::move(g_); }

  /// The grid and, when read with PieceIdNames, its ids and ghost flags.
  GridPiece take_piece() {
    GridPiece out;
    out.source = f_.file;
    out.point_ids = std::move(point_ids_);
    out.cell_ids = std::move(cell_ids_);
    out.cell_ghost = std::move(cell_ghost_);
    out.grid = std::move(g_);
    return out;
  }

 private:
  void read_points(const XmlNode& piece) {
    const XmlNode* pts = detail::child(piece, "Points");
    const XmlNode* parr = pts ? detail::child(*pts, "DataArray") : nullptr;
    if (np_ > 0 && !parr) throw FormatError(fmt::format("{}: {}: <Points> DataArray is missing", f_.file, where_));
    if (!parr) return;
    detail::DataArray da = detail::decode_data_array(f_, *parr, np_, where_ + " Points");
    if (da.components != 3)
      throw FormatError(fmt::format("{}: {} Points DataArray '{}': NumberOfComponents={}, expected 3", f_.file, where_,
                                    da.name, da.components));
    const std::vector<double> xyz = detail::to_doubles(da.values);
    g_.points.reserve(g_.points.size() + static_cast<std::size_t>(np_));
    for (std::size_t i = 0; i + 2 < xyz.size(); i += 3) g_.points.push_back({xyz[i], xyz[i + 1], xyz[i + 2]});
  }

  void read_cells(const XmlNode& piece) {
    const XmlNode* cn = detail::child(piece, "Cells");
    if (nc_ > 0 && !cn) throw FormatError(fmt::format("{}: {}: <Cells> is missing", f_.file, where_));
    if (!cn) return;
    add_cells(read_cell_arrays(f_, *cn, where_, nc_));
  }

  void add_cells(const VtuCellArrays& ca) {
    std::int64_t begin = 0;
    std::int64_t face_pos = 0;  // start of the next polyhedron's face stream
    for (std::size_t c = 0; c < static_cast<std::size_t>(nc_); ++c) {
      const std::int64_t end = ca.offs[c];
      if (end < begin || end > static_cast<std::int64_t>(ca.conn.size()))
        throw FormatError(fmt::format(
            "{}: {} Cells DataArray 'offsets': entry {} = {} is {} (previous {}, connectivity has {} ids)", f_.file,
            where_, c, end, end < begin ? "decreasing" : "beyond the connectivity", begin, ca.conn.size()));
      add_cell(ca, c, begin, end, face_pos);
      begin = end;
    }
    if (begin != static_cast<std::int64_t>(ca.conn.size()))
      throw FormatError(fmt::format("{}: {} Cells DataArray 'connectivity': {} ids, but 'offsets' ends at {}", f_.file,
                                    where_, ca.conn.size(), begin));
  }

  // Cell c, its point ids in conn[begin, end): checked, converted and appended.
  void add_cell(const VtuCellArrays& ca, std::size_t c, std::int64_t begin, std::int64_t end, std::int64_t& face_pos) {
    const std::vector<std::int64_t>& conn = ca.conn;
    const std::int64_t t = ca.types[c];
    if (t < 0 || t > 255)
      throw FormatError(fmt::format("{}: {} Cells DataArray 'types': entry {} = {} is not a VTK cell type", f_.file,
                                    where_, c, t));
    const std::int64_t npts = end - begin;
    const CellMap m = cell_map(static_cast<int>(t));
    const bool variable = t == cells::kVtkPolyVertex || t == cells::kVtkPolyLine || t == cells::kVtkTriangleStrip ||
                          t == cells::kVtkPolygon || t == cells::kVtkPolyhedron || (t >= 68 && t <= 81);
    if (m.min_points >= 0 && (variable ? npts < m.min_points : npts != m.min_points))
      throw FormatError(fmt::format("{}: {} Cells: cell {} of VTK type {} has {} points, expected {}{}", f_.file, where_,
                                    c, t, npts, variable ? "at least " : "", m.min_points));
    for (std::int64_t q = begin; q < end; ++q)
      if (conn[static_cast<std::size_t>(q)] < 0 || conn[static_cast<std::size_t>(q)] >= np_)
        throw FormatError(fmt::format(
            "{}: {} Cells DataArray 'connectivity': id {} of cell {} is out of range [0, NumberOfPoints={})", f_.file,
            where_, conn[static_cast<std::size_t>(q)], c, np_));
    const std::int64_t keep = m.keep >= 0 ? m.keep : npts;
    const std::size_t gc = g_.cell_types.size();
    if (is_vtk_hex_order(static_cast<int>(t))) {
      for (int i = 0; i < 8; ++i)
        g_.connectivity.push_back(base_ + conn[static_cast<std::size_t>(begin + cells::kHexFromVtk[static_cast<std::size_t>(i)])]);
    } else {
      for (std::int64_t q = begin; q < begin + keep; ++q) g_.connectivity.push_back(base_ + conn[static_cast<std::size_t>(q)]);
    }
    g_.cell_types.push_back(m.to);
    g_.offsets.push_back(static_cast<std::int64_t>(g_.connectivity.size()));
    if (t == cells::kVtkPolyhedron) {
      add_polyhedron(ca, c, gc, face_pos);
    } else if (has_poly_) {
      g_.face_offsets.push_back(-1);
    }
  }

  // Polyhedron cell c (grid cell gc): its face stream faces[face_pos, faceoffs[c]) checked and
  // appended; face_pos moves past it.
  void add_polyhedron(const VtuCellArrays& ca, std::size_t c, std::size_t gc, std::int64_t& face_pos) {
    const std::vector<std::int64_t>& faces = ca.faces;
    if (faces.empty() || ca.faceoffs.empty())
      throw FormatError(fmt::format(
          "{}: {} Cells: cell {} is a polyhedron but DataArray 'faces' or 'faceoffsets' is missing", f_.file, where_, c));
    if (!has_poly_) {
      g_.face_offsets.assign(gc, -1);
      has_poly_ = true;
    }
    const std::int64_t fend = ca.faceoffs[c];
    const std::string fw = fmt::format("{}: {} Cells DataArray 'faces': polyhedron cell {}", f_.file, where_, c);
    if (fend <= face_pos || fend > static_cast<std::int64_t>(faces.size()))
      throw FormatError(fmt::format("{}: {} Cells DataArray 'faceoffsets': entry {} = {} is out of order or beyond "
                                    "'faces' ({} entries)", f_.file, where_, c, fend, faces.size()));
    g_.face_offsets.push_back(static_cast<std::int64_t>(g_.faces.size()));
    std::int64_t q = face_pos;
    const std::int64_t nf = faces[static_cast<std::size_t>(q++)];
    if (nf < 4) throw FormatError(fmt::format("{}: {} faces, expected at least 4", fw, nf));
    g_.faces.push_back(nf);
    for (std::int64_t k = 0; k < nf; ++k) {
      if (q >= fend) throw FormatError(fmt::format("{}: face stream ends inside face {}", fw, k));
      const std::int64_t fn = faces[static_cast<std::size_t>(q++)];
      if (fn < 3 || q + fn > fend)
        throw FormatError(fmt::format("{}: face {} has {} points (at least 3, within the stream)", fw, k, fn));
      g_.faces.push_back(fn);
      for (std::int64_t i = 0; i < fn; ++i) {
        const std::int64_t id = faces[static_cast<std::size_t>(q++)];
        if (id < 0 || id >= np_)
          throw FormatError(fmt::format("{}: face {}: point id {} is out of range [0, {})", fw, k, id, np_));
        g_.faces.push_back(base_ + id);
      }
    }
    if (q != fend)
      throw FormatError(fmt::format("{}: face stream has {} entries, 'faceoffsets' says {}", fw, q - face_pos,
                                    fend - face_pos));
    face_pos = fend;
  }

  // ---- pieces of a partitioned mesh (ids_ set)

  static constexpr const char* kGhostArray = "vtkGhostType";

  static std::string name_list(std::span<const char* const> names) {
    std::string s;
    for (std::size_t i = 0; i < names.size(); ++i)
      s += fmt::format("{}{}", i == 0 ? "" : i + 1 == names.size() ? " or " : ", ", names[i]);
    return s;
  }

  // The id array of `data` (a piece's PointData or CellData, may be null): the one its GlobalIds
  // attribute names, else the one the index's names, else the first of `fallback` present.
  // Sets `chosen` to its name; nullptr when there is none. An attribute naming an array the
  // section lacks is an error (unless the section holds no tuples, e.g. an empty piece).
  const XmlNode* find_id_array(const XmlNode* data, const char* section, const std::string& index_name,
                               const char* index_attr, std::span<const char* const> fallback, std::int64_t tuples,
                               std::string& chosen) const {
    chosen.clear();
    if (const auto own = data ? detail::attribute(*data, "GlobalIds") : std::nullopt; own && !own->empty()) {
      const XmlNode* a = detail::find_data_array(*data, *own);
      if (!a)
        throw FormatError(fmt::format("{}: {} {}: GlobalIds=\"{}\" names no DataArray (arrays: {})", f_.file, where_,
                                      section, *own, array_names(*data)));
      chosen = *own;
      return a;
    }
    if (!index_name.empty()) {
      const XmlNode* a = data ? detail::find_data_array(*data, index_name) : nullptr;
      if (!a && tuples > 0)
        throw FormatError(fmt::format("{}: {} {}: no DataArray '{}', which the index {} names as the global ids "
                                      "({} GlobalIds) (arrays: {})", f_.file, where_, section, index_name,
                                      ids_->index, index_attr, data ? array_names(*data) : "none"));
      if (a) chosen = index_name;
      return a;
    }
    if (data)
      for (const char* n : fallback)
        if (const XmlNode* a = detail::find_data_array(*data, n)) {
          chosen = n;
          return a;
        }
    return nullptr;
  }

  // A global id array: integers of any width, one component, one per tuple, none negative.
  std::vector<std::int64_t> id_array(const XmlNode& node, const char* section, std::int64_t tuples,
                                     const char* what) const {
    const std::string sect = fmt::format("{} {}", where_, section);
    detail::DataArray da = detail::decode_data_array(f_, node, -1, sect);
    const std::string ctx = fmt::format("{}: {} DataArray '{}' ({})", f_.file, sect, da.name, what);
    std::vector<std::int64_t> ids = detail::to_int64s(da.values, ctx);
    if (da.components != 1)
      throw FormatError(fmt::format("{}: NumberOfComponents={}, expected 1", ctx, da.components));
    if (ids.size() != static_cast<std::size_t>(tuples))
      throw FormatError(fmt::format("{}: {} ids, expected one per {} ({})", ctx, ids.size(),
                                    std::string_view(section) == "PointData" ? "point" : "cell", tuples));
    for (std::size_t i = 0; i < ids.size(); ++i)
      if (ids[i] < 0) throw FormatError(fmt::format("{}: entry {} is negative ({})", ctx, i, ids[i]));
    return ids;
  }

  void read_point_ids(const XmlNode& piece) {
    const XmlNode* pd = detail::child(piece, "PointData");
    const XmlNode* a = find_id_array(pd, "PointData", ids_->point_ids, "PPointData", detail::kPointIdNames, np_,
                                     point_id_array_);
    if (!a) {
      if (np_ == 0) return;
      throw FormatError(fmt::format(
          "{}: {} PointData: no global point ids (a GlobalIds attribute, or an array named {}; ParaView: Generate "
          "Global Ids) (arrays: {})", f_.file, where_, name_list(detail::kPointIdNames),
          pd ? array_names(*pd) : "none"));
    }
    const auto ids = id_array(*a, "PointData", np_, "global point ids");
    point_ids_.insert(point_ids_.end(), ids.begin(), ids.end());
  }

  // Optional, but all or none: a piece with cells and without ids after one with them, or the
  // other way round, is an error.
  void read_cell_ids(const XmlNode& piece, std::size_t cells_before) {
    const XmlNode* cd = detail::child(piece, "CellData");
    const XmlNode* a =
        find_id_array(cd, "CellData", ids_->cell_ids, "PCellData", detail::kCellIdNames, nc_, cell_id_array_);
    if (!a) {
      if (nc_ > 0 && !cell_ids_.empty())
        throw FormatError(fmt::format("{}: {} CellData: no global cell ids, but the pieces before it have them",
                                      f_.file, where_));
      return;
    }
    if (cell_ids_.size() != cells_before)
      throw FormatError(fmt::format("{}: {} CellData: global cell ids '{}', but the pieces before it have none",
                                    f_.file, where_, cell_id_array_));
    const auto ids = id_array(*a, "CellData", nc_, "global cell ids");
    cell_ids_.insert(cell_ids_.end(), ids.begin(), ids.end());
  }

  // CellData vtkGhostType: one UInt8 per cell. A piece without it owns all its cells (0 flags
  // when another piece of the file has them).
  void read_cell_ghosts(const XmlNode& piece, std::size_t cells_before) {
    const XmlNode* cd = detail::child(piece, "CellData");
    const XmlNode* a = cd ? detail::find_data_array(*cd, kGhostArray) : nullptr;
    if (!a) {
      if (!cell_ghost_.empty()) cell_ghost_.resize(cells_before + static_cast<std::size_t>(nc_), 0);
      return;
    }
    detail::DataArray da = detail::decode_data_array(f_, *a, -1, where_ + " CellData");
    const std::string ctx = fmt::format("{}: {} CellData DataArray '{}'", f_.file, where_, kGhostArray);
    const auto* flags = std::get_if<std::vector<std::uint8_t>>(&da.values);
    if (!flags)
      throw FormatError(fmt::format("{}: type {}, expected UInt8 (one ghost flag per cell)", ctx,
                                    detail::vtk_type_name(static_cast<ScalarType>(da.values.index()))));
    if (da.components != 1)
      throw FormatError(fmt::format("{}: NumberOfComponents={}, expected 1 (one ghost flag per cell)", ctx,
                                    da.components));
    if (flags->size() != static_cast<std::size_t>(nc_))
      throw FormatError(fmt::format("{}: {} values, expected one per cell ({})", ctx, flags->size(), nc_));
    cell_ghost_.resize(cells_before, 0);
    cell_ghost_.insert(cell_ghost_.end(), flags->begin(), flags->end());
  }

  // Point data: every numeric array becomes a field; later pieces must repeat piece 0's arrays.
  // Reading a partitioned mesh's piece, its point id array and vtkGhostType are left out.
  void read_point_data(const XmlNode& piece) {
    const XmlNode* pd = detail::child(piece, "PointData");
    if (!pd) {
      if (p_ > 0 && !g_.point_fields.empty())
        throw FormatError(fmt::format("{}: {}: PointData is missing (piece 0 has point arrays)", f_.file, where_));
      return;
    }
    std::size_t fi = 0;
    for (const auto& [k, v] : *pd) {
      if (k != "DataArray") continue;
      const std::string name = detail::attribute(v, "Name").value_or("");
      if (ids_ && ((!point_id_array_.empty() && name == point_id_array_) || name == kGhostArray)) continue;
      if (!detail::vtk_type_from_name(detail::attribute(v, "type").value_or(""))) {
        if (p_ == 0) g_.other_arrays.push_back(name);
        continue;
      }
      detail::DataArray da = detail::decode_data_array(f_, v, np_, where_ + " PointData");
      std::vector<double> vals = detail::to_doubles(da.values);
      if (p_ == 0) {
        g_.point_fields.push_back(PointField{name, da.components, std::move(vals)});
      } else {
        if (fi >= g_.point_fields.size() || g_.point_fields[fi].name != name ||
            g_.point_fields[fi].components != da.components)
          throw FormatError(fmt::format("{}: {} PointData: array '{}' does not match piece 0's arrays", f_.file, where_,
                                        name));
        auto& dst = g_.point_fields[fi].values;
        dst.insert(dst.end(), vals.begin(), vals.end());
      }
      ++fi;
    }
    if (p_ > 0 && fi != g_.point_fields.size())
      throw FormatError(fmt::format("{}: {} PointData has {} numeric arrays, piece 0 has {}", f_.file, where_, fi,
                                    g_.point_fields.size()));
  }

  const detail::VtkXmlFile& f_;
  const detail::PieceIdNames* ids_;  // set: a partitioned mesh's piece
  UnstructuredGrid g_;
  bool has_poly_ = false;
  std::vector<std::int64_t> point_ids_, cell_ids_;
  std::vector<std::uint8_t> cell_ghost_;
  // The piece being read.
  std::size_t p_ = 0;
  std::string where_;
  std::int64_t np_ = 0;
  std::int64_t nc_ = 0;
  std::int64_t base_ = 0;  // its first point's id in the grid
  std::string point_id_array_, cell_id_array_;  // its id arrays' names (ids_ set), or empty
};

}  // namespace

UnstructuredGrid unstructured_from_vtk(std::vector<std::array<double, 3>> points, VtkCells cells,
                                      std::vector<PointField> fields, const std::string& source) {
  detail::VtkXmlFile f;
  f.file = source;
  VtuCellArrays ca{std::move(cells.types), std::move(cells.offsets), std::move(cells.connectivity),
                   std::move(cells.faces), std::move(cells.faceoffsets)};
  const std::size_t nc = ca.types.size();
  if (ca.offs.size() == nc + 1 && ca.offs[0] == 0) ca.offs.erase(ca.offs.begin());  // prefix sums from 0
  if (ca.offs.size() != nc)
    throw FormatError(fmt::format("{}: {} offsets for {} cells, expected {} (end offsets) or {} (from 0)", source,
                                  ca.offs.size(), nc, nc, nc + 1));
  if (!ca.faceoffs.empty() && ca.faceoffs.size() != nc)
    throw FormatError(fmt::format("{}: {} faceoffsets for {} cells", source, ca.faceoffs.size(), nc));
  VtuReader reader(f);
  reader.arrays(std::move(points), ca, std::move(fields));
  return reader.take();
}

namespace {

// The <Piece>s of an UnstructuredGrid file.
std::vector<const XmlNode*> vtu_pieces(const detail::VtkXmlFile& f) {
  const XmlNode* ugn = detail::child(f.root, "UnstructuredGrid");
  if (!ugn) throw FormatError(fmt::format("{}: no <UnstructuredGrid> element", f.file));
  auto pieces = detail::children(*ugn, "Piece");
  if (pieces.empty()) throw FormatError(fmt::format("{}: UnstructuredGrid has no <Piece>", f.file));
  return pieces;
}

}  // namespace

UnstructuredGrid read_vtu(const std::filesystem::path& path) {
  const detail::VtkXmlFile f = detail::load_vtk_xml(path, "UnstructuredGrid");
  const auto pieces = vtu_pieces(f);
  VtuReader reader(f);
  for (std::size_t p = 0; p < pieces.size(); ++p) reader.piece(*pieces[p], p);
  return reader.take();
}

GridPiece detail::read_vtu_piece(const std::filesystem::path& path, const PieceIdNames& names) {
  const detail::VtkXmlFile f = detail::load_vtk_xml(path, "UnstructuredGrid");
  const auto pieces = vtu_pieces(f);
  VtuReader reader(f, &names);
  for (std::size_t p = 0; p < pieces.size(); ++p) reader.piece(*pieces[p], p);
  return reader.take_piece();
}

}  // namespace snapmc::formats
