// PLY (Stanford polygon file format). Writer: binary little-endian (or ASCII), vertex x y z as
// double, optional nx ny nz as float, faces as `list uchar int vertex_indices`. Reader: ASCII and
// both binary byte orders, any property types, unknown elements and properties (lists included)
// skipped, polygons fan-triangulated.

#include <cmath>
#include <limits>
#include <optional>

#include <fmt/compile.h>
#include <fmt/format.h>

#include "detail/surface_formats.hpp"

namespace snapmc::formats::detail {

namespace {

enum class PlyType : std::uint8_t { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };
enum class PlyEncoding : std::uint8_t { Ascii, BinaryLittle, BinaryBig };

std::optional<PlyType> ply_type_from_name(std::string_view name) {
  if (name == "char" || name == "int8") return PlyType::Int8;
  if (name == "uchar" || name == "uint8") return PlyType::UInt8;
  if (name == "short" || name == "int16") return PlyType::Int16;
  if (name == "ushort" || name == "uint16") return PlyType::UInt16;
  if (name == "int" || name == "int32") return PlyType::Int32;
  if (name == "uint" || name == "uint32") return PlyType::UInt32;
  if (name == "float" || name == "float32") return PlyType::Float32;
  if (name == "double" || name == "float64") return PlyType::Float64;
  return std::nullopt;
}

std::size_t ply_type_size(PlyType t) {
  switch (t) {
    case PlyType::Int8:
    case PlyType::UInt8: return 1;
    case PlyType::Int16:
    case PlyType::UInt16: return 2;
    case PlyType::Int32:
    case PlyType::UInt32:
    case PlyType::Float32: return 4;
    case PlyType::Float64: return 8;
  }
  return 1;
}

bool ply_type_is_integer(PlyType t) { return t != PlyType::Float32 && t != PlyType::Float64; }

struct PlyProperty {
  std::string name;
  bool is_list = false;
  PlyType count_type = PlyType::UInt8;  // lists only
  PlyType type = PlyType::Float32;      // the value type, or the item type of a list
};

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;
  std::size_t line = 0;  // header line declaring it
};

struct PlyHeader {
  PlyEncoding encoding = PlyEncoding::Ascii;
  std::vector<PlyElement> elements;
  std::size_t body_offset = 0;  // first byte after the end_header line
  std::size_t body_line = 1;    // line number of the first body line (ASCII)
};

[[noreturn]] void fail(const std::filesystem::path& path, std::string_view what) {
  throw FormatError(fmt::format("{}: {}", path.string(), what));
}

PlyHeader parse_header(const std::filesystem::path& path, std::string_view bytes) {
  PlyHeader header;
  std::size_t pos = 0;
  std::size_t line_no = 0;
  bool have_format = false;
  bool have_end = false;
  while (pos < bytes.size()) {
    std::size_t end = bytes.find('\n', pos);
    if (end == std::string_view::npos) end = bytes.size();
    std::string_view line = bytes.substr(pos, end - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos = end + 1;
    ++line_no;
    if (line_no == 1) {
      if (line != "ply") fail(path, "not a PLY file (the first line must be 'ply')");
      continue;
    }
    Tokens tok(line);
    std::string_view key;
    if (!tok.next(key)) continue;
    if (key == "comment" || key == "obj_info") continue;
    if (key == "end_header") {
      have_end = true;
      break;
    }
    if (key == "format") {
      std::string_view enc;
      std::string_view version;
      if (!tok.next(enc) || !tok.next(version))
        fail(path, fmt::format("header line {}: expected 'format <encoding> 1.0'", line_no));
      if (enc == "ascii") header.encoding = PlyEncoding::Ascii;
      else if (enc == "binary_little_endian") header.encoding = PlyEncoding::BinaryLittle;
      else if (enc == "binary_big_endian") header.encoding = PlyEncoding::BinaryBig;
      else
        fail(path, fmt::format("header line {}: unknown format '{}' (expected ascii, binary_little_endian or "
                               "binary_big_endian)", line_no, enc));
      have_format = true;
      continue;
    }
    if (key == "element") {
      std::string_view name;
      std::string_view count;
      std::int64_t n = 0;
      if (!tok.next(name) || !tok.next(count))
        fail(path, fmt::format("header line {}: expected 'element <name> <count>'", line_no));
      if (!parse_int64(count, n) || n < 0)
        fail(path, fmt::format("header line {}: element '{}': count must be a non-negative integer, found '{}'",
                               line_no, name, count));
      for (const PlyElement& e : header.elements)
        if (e.name == name) fail(path, fmt::format("header line {}: element '{}' declared twice", line_no, name));
      header.elements.push_back(PlyElement{std::string(name), static_cast<std::uint64_t>(n), {}, line_no});
      continue;
    }
    if (key == "property") {
      if (header.elements.empty())
        fail(path, fmt::format("header line {}: property before any element", line_no));
      PlyElement& element = header.elements.back();
      PlyProperty prop;
      std::string_view type_name;
      if (!tok.next(type_name)) fail(path, fmt::format("header line {}: property without a type", line_no));
      if (type_name == "list") {
        std::string_view count_name;
        std::string_view item_name;
        if (!tok.next(count_name) || !tok.next(item_name))
          fail(path, fmt::format("header line {}: expected 'property list <count type> <item type> <name>'", line_no));
        const auto ct = ply_type_from_name(count_name);
        const auto it = ply_type_from_name(item_name);
        if (!ct) fail(path, fmt::format("header line {}: unknown property type '{}'", line_no, count_name));
        if (!it) fail(path, fmt::format("header line {}: unknown property type '{}'", line_no, item_name));
        if (!ply_type_is_integer(*ct))
          fail(path, fmt::format("header line {}: list count type must be an integer type, found '{}'", line_no,
                                 count_name));
        prop.is_list = true;
        prop.count_type = *ct;
        prop.type = *it;
      } else {
        const auto t = ply_type_from_name(type_name);
        if (!t) fail(path, fmt::format("header line {}: unknown property type '{}'", line_no, type_name));
        prop.type = *t;
      }
      std::string_view name;
      if (!tok.next(name)) fail(path, fmt::format("header line {}: property without a name", line_no));
      prop.name = std::string(name);
      element.properties.push_back(std::move(prop));
      continue;
    }
    fail(path, fmt::format("header line {}: unknown header keyword '{}'", line_no, key));
  }
  if (line_no == 0) fail(path, "empty file, not a PLY file");
  if (!have_end) fail(path, "header has no 'end_header' line (truncated file?)");
  if (!have_format) fail(path, "header has no 'format' line");
  header.body_offset = std::min(pos, bytes.size());
  header.body_line = line_no + 1;
  return header;
}

/// Where the body values go: the vertex roles (x y z nx ny nz) and the face index list.
struct Roles {
  std::vector<int> slot;  // per property: 0..5 for x y z nx ny nz, 6 for the face index list, -1 to skip
  bool has_normals = false;
  bool is_vertex = false;
  bool is_face = false;
};

constexpr int kFaceList = 6;

Roles roles_of(const std::filesystem::path& path, const PlyElement& e) {
  Roles r;
  r.slot.assign(e.properties.size(), -1);
  if (e.name == "vertex") {
    r.is_vertex = true;
    static constexpr std::array<std::string_view, 6> names{"x", "y", "z", "nx", "ny", "nz"};
    std::array<bool, 6> found{};
    for (std::size_t j = 0; j < e.properties.size(); ++j) {
      for (int k = 0; k < 6; ++k) {
        if (e.properties[j].name == names[static_cast<std::size_t>(k)] && !found[static_cast<std::size_t>(k)]) {
          if (e.properties[j].is_list)
            fail(path, fmt::format("header line {}: element 'vertex': property '{}' must be a scalar, not a list",
                                   e.line, e.properties[j].name));
          r.slot[j] = k;
          found[static_cast<std::size_t>(k)] = true;
        }
      }
    }
    for (int k = 0; k < 3; ++k)
      if (!found[static_cast<std::size_t>(k)])
        fail(path, fmt::format("header line {}: element 'vertex' has no property '{}'", e.line,
                               names[static_cast<std::size_t>(k)]));
    r.has_normals = found[3] && found[4] && found[5];
    if (!r.has_normals)  // a partial normal is no normal
      for (int& s : r.slot)
        if (s >= 3) s = -1;
  } else if (e.name == "face") {
    r.is_face = true;
    bool found = false;
    for (std::size_t j = 0; j < e.properties.size(); ++j) {
      const PlyProperty& p = e.properties[j];
      if ((p.name == "vertex_indices" || p.name == "vertex_index") && !found) {
        if (!p.is_list)
          fail(path, fmt::format("header line {}: element 'face': property '{}' must be a list", e.line, p.name));
        if (!ply_type_is_integer(p.type))
          fail(path, fmt::format("header line {}: element 'face': property '{}' must be a list of integers", e.line,
                                 p.name));
        r.slot[j] = kFaceList;
        found = true;
      }
    }
    if (!found && e.count > 0)
      fail(path, fmt::format("header line {}: element 'face' has no list property 'vertex_indices'", e.line));
  }
  return r;
}

/// Collects what the body gives: points, normals, and triangles of fan-triangulated polygons.
class MeshBuilder {
 public:
  MeshBuilder(const std::filesystem::path& path, std::uint64_t num_vertices) : path_(path), nv_(num_vertices) {}

  void polygon_begin() { corners_.clear(); }
  /// `where`/`pos` locate the value for messages ("line" 12, or "byte offset" 345).
  void corner(double v, std::uint64_t face, const char* where, std::size_t pos) {
    if (!(v >= 0.0) || v >= static_cast<double>(nv_) || v != std::floor(v))
      fail(path_, fmt::format("{} {}: element 'face' {}: vertex index {} out of range (the file has {} vertices)",
                              where, pos, face, v, nv_));
    corners_.push_back(static_cast<std::uint32_t>(v));
  }
  void polygon_end(SurfaceMesh& mesh, std::uint64_t face, const char* where, std::size_t pos) {
    if (corners_.size() < 3)
      fail(path_, fmt::format("{} {}: element 'face' {}: {} corners, expected at least 3", where, pos, face,
                              corners_.size()));
    for (std::size_t k = 1; k + 1 < corners_.size(); ++k)
      mesh.triangles.push_back({corners_[0], corners_[k], corners_[k + 1]});
  }

 private:
  const std::filesystem::path& path_;
  std::uint64_t nv_;
  std::vector<std::uint32_t> corners_;
};

double decode(PlyType t, const char* p, bool big) {
  switch (t) {
    case PlyType::Int8: return static_cast<double>(static_cast<std::int8_t>(*p));
    case PlyType::UInt8: return static_cast<double>(static_cast<std::uint8_t>(*p));
    case PlyType::Int16: return get_bytes<std::int16_t>(p, big);
    case PlyType::UInt16: return get_bytes<std::uint16_t>(p, big);
    case PlyType::Int32: return get_bytes<std::int32_t>(p, big);
    case PlyType::UInt32: return get_bytes<std::uint32_t>(p, big);
    case PlyType::Float32: return static_cast<double>(get_bytes<float>(p, big));
    case PlyType::Float64: return get_bytes<double>(p, big);
  }
  return 0;
}

// ---- binary body ------------------------------------------------------------------------------

class BinaryBody {
 public:
  BinaryBody(const std::filesystem::path& path, std::string_view bytes, std::size_t offset, bool big)
      : path_(path), begin_(bytes.data()), p_(bytes.data() + offset), end_(bytes.data() + bytes.size()), big_(big) {}

  void need(std::size_t n, const PlyElement& e, std::uint64_t i, const PlyProperty& prop) const {
    if (static_cast<std::size_t>(end_ - p_) < n)
      fail(path_, fmt::format("truncated binary data in element '{}' {} of {}, property '{}' (byte offset {})", e.name,
                              i, e.count, prop.name, p_ - begin_));
  }
  double value(PlyType t) {
    const double v = decode(t, p_, big_);
    p_ += ply_type_size(t);
    return v;
  }
  void skip(std::size_t n) { p_ += n; }
  [[nodiscard]] const char* pos() const { return p_; }
  [[nodiscard]] bool big() const { return big_; }
  [[nodiscard]] std::size_t remaining() const { return static_cast<std::size_t>(end_ - p_); }
  [[nodiscard]] std::size_t offset() const { return static_cast<std::size_t>(p_ - begin_); }

 private:
  const std::filesystem::path& path_;
  const char* begin_;
  const char* p_;
  const char* end_;
  bool big_;
};

/// Fast path: a vertex element without lists has fixed-size records (count already bounded).
void read_fixed_vertices(BinaryBody& body, const PlyElement& e, const Roles& roles, SurfaceMesh& mesh) {
  std::array<std::size_t, 6> off{};
  std::array<PlyType, 6> type{};
  std::size_t record = 0;
  for (std::size_t j = 0; j < e.properties.size(); ++j) {
    const int slot = roles.slot[j];
    if (slot >= 0) {
      off[static_cast<std::size_t>(slot)] = record;
      type[static_cast<std::size_t>(slot)] = e.properties[j].type;
    }
    record += ply_type_size(e.properties[j].type);
  }
  const bool big = body.big();
  const char* p = body.pos();
  for (std::uint64_t i = 0; i < e.count; ++i, p += record) {
    mesh.points.push_back({decode(type[0], p + off[0], big), decode(type[1], p + off[1], big),
                           decode(type[2], p + off[2], big)});
    if (roles.has_normals)
      mesh.normals.push_back({static_cast<float>(decode(type[3], p + off[3], big)),
                              static_cast<float>(decode(type[4], p + off[4], big)),
                              static_cast<float>(decode(type[5], p + off[5], big))});
  }
  body.skip(static_cast<std::size_t>(e.count) * record);
}

/// Fast path: a face element whose only list is the index list (fixed-size properties around it).
void read_single_list_faces(const std::filesystem::path& path, BinaryBody& body, const PlyElement& e,
                            const Roles& roles, std::uint64_t num_vertices, MeshBuilder& builder, SurfaceMesh& mesh) {
  std::size_t list = 0;
  for (std::size_t j = 0; j < e.properties.size(); ++j)
    if (roles.slot[j] == kFaceList) list = j;
  std::size_t prefix = 0;
  std::size_t suffix = 0;
  for (std::size_t j = 0; j < e.properties.size(); ++j)
    if (j != list) (j < list ? prefix : suffix) += ply_type_size(e.properties[j].type);
  const PlyProperty& lp = e.properties[list];
  const std::size_t cs = ply_type_size(lp.count_type);
  const std::size_t is = ply_type_size(lp.type);
  const bool big = body.big();
  const auto nv = static_cast<double>(num_vertices);
  for (std::uint64_t i = 0; i < e.count; ++i) {
    const std::size_t at = body.offset();
    body.need(prefix + cs, e, i, lp);
    const double n = decode(lp.count_type, body.pos() + prefix, big);
    if (n < 0) fail(path, fmt::format("element '{}' {}: list '{}' has negative length {}", e.name, i, lp.name, n));
    const auto count = static_cast<std::size_t>(n);
    body.need(prefix + cs + count * is + suffix, e, i, lp);
    const char* q = body.pos() + prefix + cs;
    if (count == 3) {
      const double a = decode(lp.type, q, big);
      const double b = decode(lp.type, q + is, big);
      const double c = decode(lp.type, q + 2 * is, big);
      if (a >= 0 && a < nv && b >= 0 && b < nv && c >= 0 && c < nv) {
        mesh.triangles.push_back(
            {static_cast<std::uint32_t>(a), static_cast<std::uint32_t>(b), static_cast<std::uint32_t>(c)});
        body.skip(prefix + cs + 3 * is + suffix);
        continue;
      }
    }
    builder.polygon_begin();  // polygons, and the error message of a bad index
    for (std::size_t k = 0; k < count; ++k) builder.corner(decode(lp.type, q + k * is, big), i, "byte offset", at);
    builder.polygon_end(mesh, i, "byte offset", at);
    body.skip(prefix + cs + count * is + suffix);
  }
}

void read_binary_element(const std::filesystem::path& path, BinaryBody& body, const PlyElement& e, const Roles& roles,
                         std::uint64_t num_vertices, MeshBuilder& builder, SurfaceMesh& mesh) {
  // The smallest record size bounds the count before anything is reserved: a corrupt count
  // fails as truncation instead of exhausting memory.
  std::size_t min_record = 0;
  for (const PlyProperty& p : e.properties) min_record += p.is_list ? ply_type_size(p.count_type) : ply_type_size(p.type);
  if (min_record > 0 && e.count > body.remaining() / min_record)
    fail(path, fmt::format("truncated binary data: element '{}' declares {} records of at least {} bytes but only {} "
                           "bytes remain", e.name, e.count, min_record, body.remaining()));
  if (roles.is_vertex) {
    mesh.points.reserve(e.count);
    if (roles.has_normals) mesh.normals.reserve(e.count);
  } else if (roles.is_face) {
    mesh.triangles.reserve(e.count);
  }
  std::size_t lists = 0;
  for (const PlyProperty& p : e.properties) lists += p.is_list ? 1 : 0;
  if (roles.is_vertex && lists == 0) return read_fixed_vertices(body, e, roles, mesh);
  if (roles.is_face && lists == 1) return read_single_list_faces(path, body, e, roles, num_vertices, builder, mesh);
  for (std::uint64_t i = 0; i < e.count; ++i) {
    std::array<double, 6> v{};
    const std::size_t record_at = body.offset();
    if (roles.is_face) builder.polygon_begin();
    for (std::size_t j = 0; j < e.properties.size(); ++j) {
      const PlyProperty& p = e.properties[j];
      const int slot = roles.slot[j];
      if (p.is_list) {
        body.need(ply_type_size(p.count_type), e, i, p);
        const double n = body.value(p.count_type);
        if (n < 0)
          fail(path, fmt::format("element '{}' {}: list '{}' has negative length {}", e.name, i, p.name, n));
        const auto count = static_cast<std::size_t>(n);
        const std::size_t item = ply_type_size(p.type);
        body.need(count * item, e, i, p);
        if (slot == kFaceList) {
          for (std::size_t k = 0; k < count; ++k)
            {
            const std::size_t at = body.offset();
            builder.corner(body.value(p.type), i, "byte offset", at);
          }
        } else {
          body.skip(count * item);
        }
      } else {
        body.need(ply_type_size(p.type), e, i, p);
        if (slot >= 0) {
          v[static_cast<std::size_t>(slot)] = body.value(p.type);
        } else {
          body.skip(ply_type_size(p.type));
        }
      }
    }
    if (roles.is_vertex) {
      mesh.points.push_back({v[0], v[1], v[2]});
      if (roles.has_normals)
        mesh.normals.push_back({static_cast<float>(v[3]), static_cast<float>(v[4]), static_cast<float>(v[5])});
    } else if (roles.is_face) {
      builder.polygon_end(mesh, i, "byte offset", record_at);
    }
  }
}

// ---- ASCII body -------------------------------------------------------------------------------

using TextBody = LineTokens;

double text_value(const std::filesystem::path& path, TextBody& body, const PlyElement& e, std::uint64_t i,
                  const PlyProperty& p) {
  std::string_view tok;
  if (!body.next(tok))
    fail(path, fmt::format("line {}: unexpected end of file in element '{}' {} of {}, property '{}'", body.line(),
                           e.name, i, e.count, p.name));
  double v = 0;
  if (!parse_double(tok, v))
    fail(path, fmt::format("line {}: element '{}' {}, property '{}': expected a number, found '{}'", body.line(), e.name,
                           i, p.name, tok));
  return v;
}

void read_text_element(const std::filesystem::path& path, TextBody& body, std::size_t text_size, const PlyElement& e,
                       const Roles& roles, MeshBuilder& builder, SurfaceMesh& mesh) {
  // Every value takes at least two characters (a digit and a separator): this caps reservations.
  const std::uint64_t cap = text_size / (2 * std::max<std::size_t>(1, e.properties.size())) + 1;
  if (roles.is_vertex) {
    mesh.points.reserve(std::min(e.count, cap));
    if (roles.has_normals) mesh.normals.reserve(std::min(e.count, cap));
  } else if (roles.is_face) {
    mesh.triangles.reserve(std::min(e.count, cap));
  }
  for (std::uint64_t i = 0; i < e.count; ++i) {
    std::array<double, 6> v{};
    if (roles.is_face) builder.polygon_begin();
    for (std::size_t j = 0; j < e.properties.size(); ++j) {
      const PlyProperty& p = e.properties[j];
      const int slot = roles.slot[j];
      if (p.is_list) {
        const double n = text_value(path, body, e, i, p);
        if (n < 0 || n != std::floor(n) || n > 1e9)
          fail(path, fmt::format("line {}: element '{}' {}: list '{}' has invalid length {}", body.line(), e.name, i,
                                 p.name, n));
        const auto count = static_cast<std::size_t>(n);
        for (std::size_t k = 0; k < count; ++k) {
          const double x = text_value(path, body, e, i, p);
          if (slot == kFaceList) builder.corner(x, i, "line", body.line());
        }
      } else {
        const double x = text_value(path, body, e, i, p);
        if (slot >= 0) v[static_cast<std::size_t>(slot)] = x;
      }
    }
    if (roles.is_vertex) {
      mesh.points.push_back({v[0], v[1], v[2]});
      if (roles.has_normals)
        mesh.normals.push_back({static_cast<float>(v[3]), static_cast<float>(v[4]), static_cast<float>(v[5])});
    } else if (roles.is_face) {
      builder.polygon_end(mesh, i, "line", body.line());
    }
  }
}

}  // namespace

SurfaceMesh read_ply(const std::filesystem::path& path) {
  const FileBytes file = read_file_bytes(path);
  const std::string_view bytes = file.view();
  const PlyHeader header = parse_header(path, bytes);

  std::uint64_t num_vertices = 0;
  for (const PlyElement& e : header.elements)
    if (e.name == "vertex") num_vertices = e.count;
  if (num_vertices > 0xffffffffull)
    fail(path, fmt::format("element 'vertex': {} vertices; at most 2^32-1 are supported", num_vertices));

  std::vector<Roles> roles;
  roles.reserve(header.elements.size());
  for (const PlyElement& e : header.elements) roles.push_back(roles_of(path, e));

  SurfaceMesh mesh;
  MeshBuilder builder(path, num_vertices);
  if (header.encoding == PlyEncoding::Ascii) {
    TextBody body(bytes, header.body_offset, header.body_line);
    for (std::size_t k = 0; k < header.elements.size(); ++k)
      read_text_element(path, body, bytes.size() - header.body_offset, header.elements[k], roles[k], builder, mesh);
    std::string_view extra;
    if (body.next(extra))
      fail(path, fmt::format("line {}: unexpected data '{}' after the last element (wrong element counts?)",
                             body.line(), extra));
  } else {
    BinaryBody body(path, bytes, header.body_offset, header.encoding == PlyEncoding::BinaryBig);
    for (std::size_t k = 0; k < header.elements.size(); ++k)
      read_binary_element(path, body, header.elements[k], roles[k], num_vertices, builder, mesh);
    if (body.remaining() != 0)
      fail(path, fmt::format("{} bytes after the last element at byte offset {} (wrong element counts?)",
                             body.remaining(), body.offset()));
  }
  return mesh;
}

// ---- writer -----------------------------------------------------------------------------------

namespace {

/// x y z as double, optional nx ny nz as float, faces as `list uchar int vertex_indices`.
class PlyEncoder final : public SurfaceEncoder {
 public:
  PlyEncoder(bool ascii, bool normals) : SurfaceEncoder(normals), ascii_(ascii) {}

  void header(std::string& out, std::uint64_t vertices, std::uint64_t triangles) const override {
    if (vertices > 0xffffffffu) throw FormatError(fmt::format("{} vertices; at most 2^32-1 can be indexed", vertices));
    auto it = std::back_inserter(out);
    fmt::format_to(it, "ply\nformat {} 1.0\ncomment written by snapmc\nelement vertex {}\n",
                   ascii_ ? "ascii" : "binary_little_endian", vertices);
    fmt::format_to(it, "property double x\nproperty double y\nproperty double z\n");
    // A surface without vertices has no normals (a SurfaceMesh cannot hold them), so
    // write_surface of an empty mesh and a stream of nothing agree.
    if (has_normals() && vertices > 0) fmt::format_to(it, "property float nx\nproperty float ny\nproperty float nz\n");
    // 'int' indices are what every reader expects; only meshes beyond 2^31 points need 'uint'.
    const bool wide = vertices > static_cast<std::uint64_t>(std::numeric_limits<std::int32_t>::max());
    fmt::format_to(it, "element face {}\nproperty list uchar {} vertex_indices\nend_header\n", triangles,
                   wide ? "uint" : "int");
  }

 protected:
  void encode_vertices(std::string& out, std::span<const Point3> points, std::span<const Normal> normals) const override {
    if (ascii_ && normals.empty()) {
      append_lines(out, points.size(), 3 * kMaxDoubleText + 3, [&](char* at, std::size_t i) {
        const Point3& p = points[i];
        return fmt::format_to(at, FMT_COMPILE("{} {} {}\n"), p[0], p[1], p[2]);
      });
      return;
    }
    if (ascii_) {
      append_lines(out, points.size(), 3 * kMaxDoubleText + 3 * kMaxFloatText + 6, [&](char* at, std::size_t i) {
        const Point3& p = points[i];
        const Normal& n = normals[i];
        return fmt::format_to(at, FMT_COMPILE("{} {} {} {} {} {}\n"), p[0], p[1], p[2], n[0], n[1], n[2]);
      });
      return;
    }
    const std::size_t rec = normals.empty() ? 24 : 36;
    char* d = grow(out, rec * points.size());
    for (std::size_t i = 0; i < points.size(); ++i, d += rec) {
      for (std::size_t k = 0; k < 3; ++k) put_le(d + 8 * k, points[i][k]);
      if (!normals.empty()) {
        for (std::size_t k = 0; k < 3; ++k) put_le(d + 24 + 4 * k, normals[i][k]);
      }
    }
  }

  void encode_triangles(std::string& out, std::span<const Triangle> triangles, std::span<const Point3> /*points*/,
                        std::span<const std::uint32_t> ids) const override {
    with_output_ids(ids, [&](auto id) { put_triangles(out, triangles, id); });
  }

 private:
  template <class Id>
  void put_triangles(std::string& out, std::span<const Triangle> triangles, Id id) const {
    if (ascii_) {
      append_lines(out, triangles.size(), 3 * kMaxIntText + 5, [&](char* at, std::size_t i) {
        const Triangle& t = triangles[i];
        return fmt::format_to(at, FMT_COMPILE("3 {} {} {}\n"), id(t[0]), id(t[1]), id(t[2]));
      });
      return;
    }
    char* d = grow(out, 13 * triangles.size());
    for (const Triangle& t : triangles) {
      d[0] = 3;
      // Same bytes for 'int' and 'uint' (indices below 2^31 when 'int' is declared).
      for (std::size_t k = 0; k < 3; ++k) put_le(d + 1 + 4 * k, id(t[k]));
      d += 13;
    }
  }

  bool ascii_;
};

}  // namespace

std::unique_ptr<SurfaceEncoder> make_ply_encoder(bool ascii, bool normals) {
  return std::make_unique<PlyEncoder>(ascii, normals);
}

void write_ply(const std::filesystem::path& path, const SurfaceMesh& mesh, bool ascii) {
  write_encoded(path, mesh, PlyEncoder(ascii, !mesh.normals.empty()));
}

}  // namespace snapmc::formats::detail
