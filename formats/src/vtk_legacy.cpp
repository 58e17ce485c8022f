// VTK legacy (.vtk) readers: DATASET STRUCTURED_POINTS (a volume) and DATASET UNSTRUCTURED_GRID.
//
// The legacy format is a sequence of keyword lines; in BINARY files the data of a keyword starts
// on the line after it and is big-endian, in ASCII files it is whitespace-separated numbers. The
// whole file is read into memory once and walked with a cursor; numbers go through
// std::from_chars. Layouts handled:
//  - CELLS n size with the point count inline before each cell (file versions up to 4.2), and
//    CELLS n_offsets n_connectivity followed by OFFSETS / CONNECTIVITY arrays (version 5.x);
//  - POINT_DATA / CELL_DATA attributes SCALARS, COLOR_SCALARS, LOOKUP_TABLE, VECTORS, NORMALS,
//    TEXTURE_COORDINATES, TENSORS, TENSORS6, GLOBAL_IDS, PEDIGREE_IDS, EDGE_FLAGS and FIELD;
//  - METADATA blocks after an array (VTK 8.1+), skipped up to their terminating blank line.
// Type names: bit, char, signed_char, unsigned_char, short, unsigned_short, int, unsigned_int,
// long and unsigned_long (8 bytes, as VTK writes them on LP64 systems), vtktypeint8 ...
// vtktypeuint64, vtktypefloat32/64, float, double, and vtkIdType (VTK writes ids as 4-byte int).

#include <algorithm>
#include <array>
#include <memory>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include <fmt/format.h>

#include <snapmc/core/vtk_order.hpp>
#include <snapmc/formats/unstructured_io.hpp>
#include <snapmc/formats/volume_io.hpp>

#include <snapmc/formats/volume_stream.hpp>

#include "detail/plane_stream.hpp"
#include "detail/text_scan.hpp"

namespace snapmc::formats {
namespace {

namespace scan = detail::scan;

// Same order as ScalarType after Bit, so a non-bit type converts by index.
enum class VType : std::uint8_t { Bit, Int8, UInt8, Int16, UInt16, Int32, UInt32, Int64, UInt64, Float32, Float64 };

struct TypeName {
  std::string_view name;
  VType type;
};
constexpr TypeName kTypeNames[] = {
    {"bit", VType::Bit},
    {"char", VType::Int8},
    {"signed_char", VType::Int8},
    {"unsigned_char", VType::UInt8},
    {"short", VType::Int16},
    {"unsigned_short", VType::UInt16},
    {"int", VType::Int32},
    {"unsigned_int", VType::UInt32},
    {"long", VType::Int64},
    {"unsigned_long", VType::UInt64},
    {"long_long", VType::Int64},
    {"unsigned_long_long", VType::UInt64},
    {"vtkidtype", VType::Int32},
    {"vtktypeint8", VType::Int8},
    {"vtktypeuint8", VType::UInt8},
    {"vtktypeint16", VType::Int16},
    {"vtktypeuint16", VType::UInt16},
    {"vtktypeint32", VType::Int32},
    {"vtktypeuint32", VType::UInt32},
    {"vtktypeint64", VType::Int64},
    {"vtktypeuint64", VType::UInt64},
    {"vtktypefloat32", VType::Float32},
    {"vtktypefloat64", VType::Float64},
    {"float", VType::Float32},
    {"double", VType::Float64},
};

std::optional<VType> vtype_from_name(std::string_view s) {
  for (const auto& t : kTypeNames)
    if (scan::iequals(s, t.name)) return t.type;
  return std::nullopt;
}

std::string_view vtype_label(VType t) {
  constexpr std::string_view names[] = {"bit",    "int8",  "uint8",  "int16",   "uint16", "int32",
                                        "uint32", "int64", "uint64", "float32", "float64"};
  return names[static_cast<int>(t)];
}

bool is_integer(VType t) { return t != VType::Float32 && t != VType::Float64; }

// Calls f(std::type_identity<T>{}) with the C++ type of `t` (bits are unpacked to uint8).
template <class F>
decltype(auto) visit_vtype(VType t, F&& f) {
  switch (t) {
    case VType::Bit:
    case VType::UInt8: return f(std::type_identity<std::uint8_t>{});
    case VType::Int8: return f(std::type_identity<std::int8_t>{});
    case VType::Int16: return f(std::type_identity<std::int16_t>{});
    case VType::UInt16: return f(std::type_identity<std::uint16_t>{});
    case VType::Int32: return f(std::type_identity<std::int32_t>{});
    case VType::UInt32: return f(std::type_identity<std::uint32_t>{});
    case VType::Int64: return f(std::type_identity<std::int64_t>{});
    case VType::UInt64: return f(std::type_identity<std::uint64_t>{});
    case VType::Float32: return f(std::type_identity<float>{});
    case VType::Float64: break;
  }
  return f(std::type_identity<double>{});
}

// Array names are percent-encoded since VTK 8 ("my%20field").
std::string decode_name(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%' && i + 2 < s.size()) {
      unsigned v = 0;
      const auto [p, ec] = std::from_chars(s.data() + i + 1, s.data() + i + 3, v, 16);
      if (ec == std::errc{} && p == s.data() + i + 3) {
        out.push_back(static_cast<char>(v));
        i += 2;
        continue;
      }
    }
    out.push_back(s[i]);
  }
  return out;
}

// Where attribute arrays go.
enum class Assoc : std::uint8_t { Dataset, Point, Cell };

/// One attribute array about to be read: the handler must consume its data with
/// Legacy::read_vector or Legacy::skip.
struct ArrayInfo {
  std::string name;
  std::string_view kind;  // "SCALARS", "VECTORS", "FIELD", ...
  VType type = VType::Float32;
  std::size_t components = 1;
  std::size_t tuples = 0;
  Assoc assoc = Assoc::Point;
  bool color_binary = false;  // COLOR_SCALARS in a binary file: uint8 to be scaled by 1/255
};

class Legacy {
 public:
  explicit Legacy(const std::filesystem::path& path) : path_(path.string()), owned_(scan::read_file(path)), c_(owned_) {}
  /// Locate mode (streams): the file is mapped, not read, and arrays are skipped or located by
  /// their sizes without touching their bytes; text (ASCII) data cannot be located.
  Legacy(const std::filesystem::path& path, std::unique_ptr<detail::MappedFile> map)
      : path_(path.string()), map_(std::move(map)), c_(map_->view()), locate_(true) {}

  // ---- errors -------------------------------------------------------------------------------
  [[noreturn]] void fail_at(const char* where, const std::string& what) const {
    throw FormatError(fmt::format("{}: {} (line {}): {}", path_, section_, c_.line_of(where), what));
  }
  [[noreturn]] void fail(const std::string& what) const { fail_at(c_.pos(), what); }
  void begin_section(std::string name, const char* at) {
    section_ = std::move(name);
    section_at_ = at;
  }

  // ---- header -------------------------------------------------------------------------------
  /// Reads the four header lines; returns the DATASET type (as written).
  std::string header() {
    begin_section("header", c_.pos());
    const std::string_view first = c_.line();
    constexpr std::string_view magic = "# vtk DataFile Version";
    if (!scan::istarts_with(first, magic))
      fail_at(c_.begin(), fmt::format("expected '{} x.y' on the first line, found {}", magic, scan::show(first)));
    std::string_view ver = first.substr(magic.size());
    while (!ver.empty() && scan::is_space(ver.front())) ver.remove_prefix(1);
    const auto [p, ec] = std::from_chars(ver.data(), ver.data() + ver.size(), major_);
    if (ec != std::errc{}) fail_at(c_.begin(), fmt::format("cannot read the file version in {}", scan::show(first)));
    if (p < ver.data() + ver.size() && *p == '.') (void)std::from_chars(p + 1, ver.data() + ver.size(), minor_);
    (void)c_.line();  // title
    const char* at = c_.pos();
    const std::string_view mode = c_.token();
    if (scan::iequals(mode, "BINARY")) {
      binary_ = true;
    } else if (!scan::iequals(mode, "ASCII")) {
      fail_at(at, fmt::format("expected ASCII or BINARY on the third line, found {}", scan::show(mode)));
    }
    at = c_.pos();
    const std::string_view kw = c_.token();
    if (!scan::iequals(kw, "DATASET")) fail_at(at, fmt::format("expected DATASET, found {}", scan::show(kw)));
    return std::string(c_.token());
  }

  // ---- small header items -------------------------------------------------------------------
  std::size_t read_count(std::string_view what) {
    c_.skip_space();
    const char* at = c_.pos();
    const std::string_view tok = c_.token();
    std::int64_t v = 0;
    if (!scan::parse_number(tok, v) || v < 0)
      fail_at(at, fmt::format("expected {} (a non-negative integer), found {}", what, scan::show(tok)));
    // Larger counts cannot be real and would overflow size computations.
    if (v > (std::int64_t{1} << 48)) fail_at(at, fmt::format("{} {} is too large", what, v));
    return static_cast<std::size_t>(v);
  }
  double read_real(std::string_view what) {
    double v = 0;
    if (!c_.number(v)) fail(fmt::format("expected {} (a number), found {}", what, scan::show(c_.peek_token())));
    return v;
  }
  VType read_type() {
    const char* at = c_.pos();
    const std::string_view tok = c_.token();
    const auto t = vtype_from_name(tok);
    if (!t) {
      if (scan::iequals(tok, "string") || scan::iequals(tok, "utf8_string") || scan::iequals(tok, "variant"))
        fail_at(at, fmt::format("{} arrays are not supported", tok));
      fail_at(at, fmt::format("expected a data type (float, double, int, unsigned_char, ...), found {}",
                              scan::show(tok)));
    }
    return *t;
  }
  std::string read_name(std::string_view what) {
    const std::string_view tok = c_.token();
    if (tok.empty()) fail(fmt::format("expected {}, found end of file", what));
    return decode_name(tok);
  }

  // ---- arrays -------------------------------------------------------------------------------
  /// Reads `count` values of file type `t` converted to Out. Checks first that the file can hold
  /// them, so a wrong count never allocates absurd memory.
  template <class Out>
  std::vector<Out> read_vector(VType t, std::size_t count, std::string_view what) {
    const char* header_at = c_.pos();
    if (binary_) c_.skip_line();  // binary data starts on the next line
    check_room(t, count, what, header_at);
    std::vector<Out> out(count);
    if (binary_) {
      read_binary(t, count, out.data());
    } else {
      read_ascii(t, count, out.data(), what);
    }
    skip_metadata();
    return out;
  }
  /// The file must hold `count` values of type `t` from the cursor (checked before reading or
  /// allocating, so a wrong count never asks for absurd memory).
  void check_room(VType t, std::size_t count, std::string_view what, const char* header_at) const {
    const std::size_t room = c_.remaining();
    const bool fits = binary_ ? (t == VType::Bit ? (count + 7) / 8 <= room
                                                 : count <= room / static_cast<std::size_t>(byte_size(t)))
                              : count <= room / 2 + 1;
    if (!fits)
      fail_at(header_at, fmt::format("{}: {} {} values announced but only {} bytes remain (truncated file "
                                     "or wrong count)",
                                     what, count, vtype_label(t), room));
  }

  void skip(const ArrayInfo& a) {
    if (locate_) (void)locate_vector(a.type, a.tuples * a.components, a.name);
    else (void)read_vector<double>(a.type, a.tuples * a.components, a.name);
  }

  /// Locate mode: the offset of `count` binary values of type `t`, checked to fit in the file as
  /// read_vector checks them, and moves past them without reading them.
  std::size_t locate_vector(VType t, std::size_t count, std::string_view what) {
    if (!binary_)
      throw NotStreamable(fmt::format("{}: an ASCII VTK file cannot be streamed (its values must be parsed one by one "
                                      "from the start); read it whole with read_volume, or convert it to BINARY",
                                      path_));
    const char* header_at = c_.pos();
    c_.skip_line();  // binary data starts on the next line
    check_room(t, count, what, header_at);
    const std::size_t bytes = t == VType::Bit ? (count + 7) / 8 : count * static_cast<std::size_t>(byte_size(t));
    const std::size_t at = c_.offset();
    (void)c_.bytes(bytes);
    skip_metadata();
    return at;
  }

  static int byte_size(VType t) {
    constexpr int sizes[] = {1, 1, 1, 2, 2, 4, 4, 8, 8, 4, 8};
    return sizes[static_cast<int>(t)];
  }

  template <class Out>
  void read_binary(VType t, std::size_t count, Out* out) {
    if (t == VType::Bit) {
      const char* p = c_.bytes((count + 7) / 8);
      // vtkBitArray packs the first value in the most significant bit.
      for (std::size_t i = 0; i < count; ++i)
        out[i] = static_cast<Out>((static_cast<unsigned char>(p[i / 8]) >> (7 - i % 8)) & 1u);
      return;
    }
    visit_vtype(t, [&]<class T>(std::type_identity<T>) {
      const char* p = c_.bytes(count * sizeof(T));
      for (std::size_t i = 0; i < count; ++i) out[i] = static_cast<Out>(scan::load<T>(p + i * sizeof(T), true));
    });
  }

  template <class Out>
  void read_ascii(VType t, std::size_t count, Out* out, std::string_view what) {
    const auto bad = [&](std::size_t i) {
      fail(fmt::format("{}: value {} of {}: expected a {} number, found {}", what, i + 1, count, vtype_label(t),
                       scan::show(c_.peek_token())));
    };
    if (t == VType::Bit) {
      for (std::size_t i = 0; i < count; ++i) {
        int v = 0;
        if (!c_.number(v) || (v != 0 && v != 1)) bad(i);
        out[i] = static_cast<Out>(v);
      }
      return;
    }
    visit_vtype(t, [&]<class T>(std::type_identity<T>) {
      if constexpr (std::is_floating_point_v<T>) {
        for (std::size_t i = 0; i < count; ++i) {
          double v = 0;
          if (!c_.number(v)) bad(i);
          if constexpr (std::is_same_v<Out, float>) {
            if (std::isfinite(v) && std::abs(v) > static_cast<double>(std::numeric_limits<float>::max())) bad(i);
          }
          if constexpr (std::is_integral_v<Out>) {
            out[i] = static_cast<Out>(std::isfinite(v) ? v : 0.0);
          } else {
            out[i] = static_cast<Out>(v);
          }
        }
      } else {
        for (std::size_t i = 0; i < count; ++i) {
          T v{};
          if (!c_.number(v)) bad(i);
          out[i] = static_cast<Out>(v);
        }
      }
    });
  }

  /// Skips a METADATA block (COMPONENT_NAMES / INFORMATION), which ends at a blank line.
  void skip_metadata() {
    const scan::Cursor save = c_;
    if (!scan::iequals(c_.token(), "METADATA")) {
      c_ = save;
      return;
    }
    c_.skip_line();
    while (!c_.at_end()) {
      std::string_view l = c_.line();
      while (!l.empty() && scan::is_space(l.back())) l.remove_suffix(1);
      while (!l.empty() && scan::is_space(l.front())) l.remove_prefix(1);
      if (l.empty()) break;
    }
  }

  /// If `kw` is an attribute keyword, parses its header and calls handle(ArrayInfo) for each
  /// array (the handler reads or skips its data); false if `kw` is not an attribute keyword.
  /// `tuples` is the POINT_DATA / CELL_DATA count (unused for dataset-level FIELD).
  template <class H>
  bool attribute(std::string_view kw, const char* kw_at, Assoc assoc, std::size_t tuples, H&& handle) {
    const auto need_assoc = [&] {
      if (assoc == Assoc::Dataset)
        fail_at(kw_at, fmt::format("{} before any POINT_DATA or CELL_DATA", kw));
    };
    ArrayInfo a;
    a.assoc = assoc;
    a.tuples = tuples;
    std::string kind_upper(kw.size(), ' ');
    for (std::size_t i = 0; i < kw.size(); ++i)
      kind_upper[i] = static_cast<char>(std::toupper(static_cast<unsigned char>(kw[i])));
    const auto kind_is = [&](std::string_view k) { return kind_upper == k; };
    if (kind_is("SCALARS")) {
      need_assoc();
      begin_section("SCALARS", kw_at);
      a.kind = "SCALARS";
      a.name = read_name("the SCALARS name");
      a.type = read_type();
      const char* at = c_.pos();
      std::string_view tok = c_.token();
      if (!scan::iequals(tok, "LOOKUP_TABLE")) {
        std::int64_t nc = 0;
        if (!scan::parse_number(tok, nc) || nc < 1 || nc > 4096)
          fail_at(at, fmt::format("expected a component count (1..4096) or LOOKUP_TABLE, found {}", scan::show(tok)));
        a.components = static_cast<std::size_t>(nc);
        at = c_.pos();
        tok = c_.token();
        if (!scan::iequals(tok, "LOOKUP_TABLE"))
          fail_at(at, fmt::format("expected LOOKUP_TABLE after SCALARS, found {}", scan::show(tok)));
      }
      (void)read_name("a lookup table name");
      handle(a);
    } else if (kind_is("COLOR_SCALARS")) {
      need_assoc();
      begin_section("COLOR_SCALARS", kw_at);
      a.kind = "COLOR_SCALARS";
      a.name = read_name("the COLOR_SCALARS name");
      a.components = read_count("the number of color components");
      if (a.components < 1 || a.components > 4) fail("COLOR_SCALARS needs 1 to 4 components");
      // ASCII color scalars are floats in [0,1]; binary ones are bytes.
      a.type = binary_ ? VType::UInt8 : VType::Float32;
      a.color_binary = binary_;
      handle(a);
    } else if (kind_is("LOOKUP_TABLE")) {
      need_assoc();
      begin_section("LOOKUP_TABLE", kw_at);
      a.kind = "LOOKUP_TABLE";
      a.name = read_name("the lookup table name");
      a.tuples = read_count("the lookup table size");
      a.components = 4;
      a.type = binary_ ? VType::UInt8 : VType::Float32;
      handle(a);
    } else if (kind_is("VECTORS") || kind_is("NORMALS") || kind_is("TENSORS") || kind_is("TENSORS6")) {
      need_assoc();
      begin_section(kind_upper, kw_at);
      a.kind = kind_is("VECTORS") ? "VECTORS" : kind_is("NORMALS") ? "NORMALS" : kind_is("TENSORS") ? "TENSORS" : "TENSORS6";
      a.name = read_name("the array name");
      a.type = read_type();
      a.components = kind_is("TENSORS") ? 9 : kind_is("TENSORS6") ? 6 : 3;
      handle(a);
    } else if (kind_is("TEXTURE_COORDINATES")) {
      need_assoc();
      begin_section("TEXTURE_COORDINATES", kw_at);
      a.kind = "TEXTURE_COORDINATES";
      a.name = read_name("the array name");
      a.components = read_count("the texture dimension");
      if (a.components < 1 || a.components > 3) fail("TEXTURE_COORDINATES dimension must be 1, 2 or 3");
      a.type = read_type();
      handle(a);
    } else if (kind_is("GLOBAL_IDS") || kind_is("PEDIGREE_IDS") || kind_is("EDGE_FLAGS")) {
      need_assoc();
      begin_section(kind_upper, kw_at);
      a.kind = kind_is("GLOBAL_IDS") ? "GLOBAL_IDS" : kind_is("PEDIGREE_IDS") ? "PEDIGREE_IDS" : "EDGE_FLAGS";
      a.name = read_name("the array name");
      a.type = read_type();
      handle(a);
    } else if (kind_is("FIELD")) {
      begin_section("FIELD", kw_at);
      (void)read_name("the FIELD name");
      const std::size_t n = read_count("the number of FIELD arrays");
      for (std::size_t k = 0; k < n; ++k) {
        const char* at = c_.pos();
        const std::string name = read_name("a FIELD array name");
        if (name == "NULL_ARRAY") continue;
        begin_section(fmt::format("FIELD array '{}'", name), at);
        ArrayInfo f;
        f.kind = "FIELD";
        f.assoc = assoc;
        f.name = name;
        f.components = read_count("the number of components");
        if (f.components < 1 || f.components > 4096) fail_at(at, "the number of components must be 1..4096");
        f.tuples = read_count("the number of tuples");
        f.type = read_type();
        handle(f);
      }
    } else {
      return false;
    }
    return true;
  }

  std::string path_;
  std::string owned_;                        // the whole file (whole-volume reads)
  std::unique_ptr<detail::MappedFile> map_;  // or its mapping (locate mode)
  scan::Cursor c_;
  bool locate_ = false;
  bool binary_ = false;
  int major_ = 0;
  int minor_ = 0;
  std::string section_ = "header";
  const char* section_at_ = nullptr;
};

// ---- cell types -----------------------------------------------------------------------------

struct CellRule {
  int nodes;       // exact node count, or -1 for a variable count of at least min_nodes
  int min_nodes;   // for variable counts
  int keep;        // leading nodes kept (-1: all)
  std::uint8_t out_type;
  bool hex;        // corners converted from VTK hexahedron order to bit order
  int alt = -1;    // another accepted node count, of which the leading `nodes` are kept
};

std::optional<CellRule> cell_rule(int t) {
  using namespace cells;
  const auto fixed = [](int n, int type) { return CellRule{n, n, -1, static_cast<std::uint8_t>(type), false}; };
  const auto var = [](int min, int type) { return CellRule{-1, min, -1, static_cast<std::uint8_t>(type), false}; };
  const auto corners = [](int n, int keep, int type, bool hex) {
    return CellRule{n, n, keep, static_cast<std::uint8_t>(type), hex};
  };
  const auto corners_var = [](int min, int type, bool hex) {
    return CellRule{-1, min, min, static_cast<std::uint8_t>(type), hex};
  };
  switch (t) {
    case 0: return var(0, 0);
    case 1: return fixed(1, 1);
    case 2: return var(1, 2);
    case 3: return fixed(2, 3);
    case 4: return var(2, 4);
    case 5: return fixed(3, 5);
    case 6: return var(3, 6);
    case 7: return var(3, 7);
    case 8: return fixed(4, 8);
    case 9: return fixed(4, 9);
    case 10: return fixed(4, 10);
    case 11: return corners(8, 8, kVtkHexahedron, false);  // voxel: already bit order
    case 12: return corners(8, 8, kVtkHexahedron, true);
    case 13: return fixed(6, 13);
    // Gmsh exports its 14-node pyramid as VTK_PYRAMID with 14 points: accept it, keep the corners.
    case 14: return CellRule{5, 5, 5, 14, false, 14};
    case 15: return fixed(10, 15);
    case 16: return fixed(12, 16);
    case 21: return fixed(3, 21);
    case 22: return fixed(6, 22);
    case 23: return fixed(8, 23);
    case 24: return corners(10, 4, kVtkTetra, false);
    case 25: return corners(20, 8, kVtkHexahedron, true);
    case 26: return corners(15, 6, kVtkWedge, false);
    case 27: return corners(13, 5, kVtkPyramid, false);
    case 28: return fixed(9, 28);
    case 29: return corners(27, 8, kVtkHexahedron, true);
    case 30: return fixed(6, 30);
    case 31: return corners(12, 6, kVtkWedge, false);
    case 32: return corners(18, 6, kVtkWedge, false);
    case 33: return corners(24, 8, kVtkHexahedron, true);
    case 34: return fixed(7, 34);
    case 35: return fixed(4, 35);
    case 36: return var(6, 36);
    case 37: return corners(19, 5, kVtkPyramid, false);  // triquadratic pyramid
    case 41: return var(1, 41);                          // convex point set: kept, the mesher skips it
    case 68: return var(2, 68);                          // Lagrange / Bezier curves and surfaces kept
    case 69: return var(3, 69);
    case 70: return var(4, 70);
    case 75: return var(2, 75);
    case 76: return var(3, 76);
    case 77: return var(4, 77);
    // Lagrange and Bezier volumes list their corners first, in the linear cell's order.
    case 71: case 78: return corners_var(4, kVtkTetra, false);
    case 72: case 79: return corners_var(8, kVtkHexahedron, true);
    case 73: case 80: return corners_var(6, kVtkWedge, false);
    case 74: case 81: return corners_var(5, kVtkPyramid, false);
    default: return std::nullopt;
  }
}

// ---- keyword loop shared by both datasets --------------------------------------------------

/// Calls step(kw, kw_at) for each keyword up to the end of the file.
template <class F>
void for_each_keyword(Legacy& r, F&& step) {
  while (true) {
    r.c_.skip_space();
    if (r.c_.at_end()) break;
    const char* kw_at = r.c_.pos();
    const std::string_view kw = r.c_.token();
    step(kw, kw_at);
  }
}

/// The keywords after a dataset's own: METADATA, the attributes (each array to `handler`), else
/// an unknown keyword.
template <class H>
void common_keyword(Legacy& r, std::string_view kw, const char* kw_at, Assoc assoc, std::size_t assoc_count,
                    H&& handler) {
  if (scan::iequals(kw, "METADATA")) {
    r.c_.seek(kw_at);
    r.skip_metadata();
  } else if (!r.attribute(kw, kw_at, assoc, assoc_count, handler)) {
    r.begin_section("keyword", kw_at);
    r.fail_at(kw_at, fmt::format("unknown keyword {}", scan::show(kw)));
  }
}

// =============================================================================================
// UNSTRUCTURED_GRID
// =============================================================================================

/// The UNSTRUCTURED_GRID sections as read, before assembly. Cells: `raw` holds the point
/// stream; `raw_offsets` (size ncells+1) the start of each cell's point ids in it. For the pre-5
/// layout the count is skipped over (raw_offsets point past it).
struct UgridSections {
  bool have_points = false;
  std::vector<double> coords;
  bool have_cells = false;
  bool have_types = false;
  const char* cells_at = nullptr;
  const char* types_at = nullptr;
  std::vector<std::int64_t> raw;
  std::vector<std::int64_t> raw_offsets;
  std::vector<std::int32_t> types;
  bool inline_counts = true;

  Assoc assoc = Assoc::Dataset;
  std::size_t assoc_count = 0;
  std::size_t point_data_count = 0;
  bool have_point_data = false;
  const char* point_data_at = nullptr;
  std::size_t cell_data_count = 0;
  bool have_cell_data = false;
  const char* cell_data_at = nullptr;
};

void read_points(Legacy& r, UgridSections& sec, const char* kw_at) {
  r.begin_section("POINTS", kw_at);
  if (sec.have_points) r.fail_at(kw_at, "second POINTS section");
  const std::size_t n = r.read_count("the number of points");
  const VType t = r.read_type();
  if (t == VType::Bit) r.fail("bit points are not supported");
  sec.coords = r.read_vector<double>(t, 3 * n, "POINTS");
  sec.have_points = true;
}

/// Version 5.x OFFSETS: start at 0, never decrease, end at the CONNECTIVITY size `b`.
void check_v5_offsets(Legacy& r, std::vector<std::int64_t>& raw_offsets, const char* off_at, std::size_t a,
                      std::size_t b) {
  r.begin_section("CELLS/OFFSETS", off_at);
  if (a == 0) raw_offsets.push_back(0);
  if (raw_offsets.front() != 0) r.fail_at(off_at, fmt::format("first offset is {}, expected 0", raw_offsets.front()));
  for (std::size_t i = 1; i < raw_offsets.size(); ++i)
    if (raw_offsets[i] < raw_offsets[i - 1])
      r.fail_at(off_at, fmt::format("offsets decrease at cell {} ({} after {})", i - 1, raw_offsets[i],
                                    raw_offsets[i - 1]));
  if (static_cast<std::size_t>(raw_offsets.back()) != b)
    r.fail_at(off_at, fmt::format("last offset is {} but CONNECTIVITY has {} values", raw_offsets.back(), b));
}

/// Version 5.x: CELLS <offsets count> <connectivity count>, then two typed arrays.
void read_cells_v5(Legacy& r, UgridSections& sec, std::size_t a, std::size_t b) {
  sec.inline_counts = false;
  const char* off_at = r.c_.pos();
  (void)r.c_.token();
  r.begin_section("CELLS/OFFSETS", off_at);
  const VType ot = r.read_type();
  if (!is_integer(ot)) r.fail_at(off_at, fmt::format("OFFSETS must be an integer type, found {}", vtype_label(ot)));
  sec.raw_offsets = r.read_vector<std::int64_t>(ot, a, "OFFSETS");
  r.c_.skip_space();
  const char* conn_at = r.c_.pos();
  const std::string_view ck = r.c_.token();
  r.begin_section("CELLS/CONNECTIVITY", conn_at);
  if (!scan::iequals(ck, "CONNECTIVITY"))
    r.fail_at(conn_at, fmt::format("expected CONNECTIVITY after OFFSETS, found {}", scan::show(ck)));
  const VType ct = r.read_type();
  if (!is_integer(ct))
    r.fail_at(conn_at, fmt::format("CONNECTIVITY must be an integer type, found {}", vtype_label(ct)));
  sec.raw = r.read_vector<std::int64_t>(ct, b, "CONNECTIVITY");
  check_v5_offsets(r, sec.raw_offsets, off_at, a, b);
}

/// Versions up to 4.2: CELLS <cells> <size>, each cell as "count id id ...".
void read_cells_inline(Legacy& r, UgridSections& sec, const char* kw_at, std::size_t a, std::size_t b) {
  if (a > b) r.fail_at(kw_at, fmt::format("{} cells cannot fit in CELLS size {} (wrong counts?)", a, b));
  sec.raw = r.read_vector<std::int64_t>(VType::Int32, b, "CELLS");
  const std::vector<std::int64_t>& raw = sec.raw;
  std::vector<std::int64_t>& raw_offsets = sec.raw_offsets;
  raw_offsets.resize(a + 1);
  std::size_t pos = 0;
  for (std::size_t i = 0; i < a; ++i) {
    if (pos >= b) r.fail_at(kw_at, fmt::format("CELLS size {} is used up after {} of {} cells (wrong counts?)", b, i, a));
    const std::int64_t k = raw[pos];
    if (k < 0 || static_cast<std::size_t>(k) > b - pos - 1)
      r.fail_at(kw_at, fmt::format("cell {} announces {} points but only {} values remain of CELLS size {}", i, k,
                                   b - pos - 1, b));
    raw_offsets[i] = static_cast<std::int64_t>(pos + 1);
    pos += 1 + static_cast<std::size_t>(k);
  }
  if (pos != b) r.fail_at(kw_at, fmt::format("CELLS size is {} but its {} cells use {} values (wrong counts?)", b, a, pos));
  raw_offsets[a] = static_cast<std::int64_t>(b + 1);  // end of last cell's ids, +1 for its count
}

void read_cells(Legacy& r, UgridSections& sec, const char* kw_at) {
  r.begin_section("CELLS", kw_at);
  if (sec.have_cells) r.fail_at(kw_at, "second CELLS section");
  sec.cells_at = kw_at;
  const std::size_t a = r.read_count("the number of cells");
  const std::size_t b = r.read_count("the CELLS size");
  sec.have_cells = true;
  if (scan::iequals(r.c_.peek_token(), "OFFSETS")) {
    read_cells_v5(r, sec, a, b);
  } else {
    read_cells_inline(r, sec, kw_at, a, b);
  }
}

void read_cell_types(Legacy& r, UgridSections& sec, const char* kw_at) {
  r.begin_section("CELL_TYPES", kw_at);
  if (sec.have_types) r.fail_at(kw_at, "second CELL_TYPES section");
  sec.types_at = kw_at;
  const std::size_t n = r.read_count("the number of cell types");
  sec.types = r.read_vector<std::int32_t>(VType::Int32, n, "CELL_TYPES");
  sec.have_types = true;
}

void read_point_data(Legacy& r, UgridSections& sec, const char* kw_at) {
  r.begin_section("POINT_DATA", kw_at);
  sec.assoc = Assoc::Point;
  sec.assoc_count = r.read_count("the number of points with data");
  if (sec.have_points && sec.assoc_count != sec.coords.size() / 3)
    r.fail_at(kw_at, fmt::format("POINT_DATA {} but the file has {} points", sec.assoc_count, sec.coords.size() / 3));
  sec.point_data_count = sec.assoc_count;
  sec.point_data_at = kw_at;
  sec.have_point_data = true;
}

void read_cell_data(Legacy& r, UgridSections& sec, const char* kw_at) {
  r.begin_section("CELL_DATA", kw_at);
  sec.assoc = Assoc::Cell;
  sec.assoc_count = r.read_count("the number of cells with data");
  if (sec.have_cells && sec.assoc_count + 1 != sec.raw_offsets.size())
    r.fail_at(kw_at, fmt::format("CELL_DATA {} but the file has {} cells", sec.assoc_count, sec.raw_offsets.size() - 1));
  sec.cell_data_count = sec.assoc_count;
  sec.cell_data_at = kw_at;
  sec.have_cell_data = true;
}

/// A point array with one tuple per point becomes a field; any other array is skipped and named
/// in other_arrays (lookup tables are just skipped).
void take_ugrid_array(Legacy& r, UnstructuredGrid& g, std::size_t assoc_count, const ArrayInfo& a) {
  if (a.kind == "LOOKUP_TABLE") {
    r.skip(a);
    return;
  }
  if (a.assoc == Assoc::Point && a.tuples == assoc_count) {
    PointField f;
    f.name = a.name;
    f.components = static_cast<int>(a.components);
    f.values = r.read_vector<double>(a.type, a.tuples * a.components, a.name);
    if (a.color_binary)
      for (double& v : f.values) v /= 255.0;
    g.point_fields.push_back(std::move(f));
  } else {
    r.skip(a);
    g.other_arrays.push_back(a.assoc == Assoc::Cell ? "cell:" + a.name
                             : a.assoc == Assoc::Point ? "point:" + a.name
                                                       : "field:" + a.name);
  }
}

void ugrid_keyword(Legacy& r, UgridSections& sec, UnstructuredGrid& g, std::string_view kw, const char* kw_at) {
  if (scan::iequals(kw, "POINTS")) {
    read_points(r, sec, kw_at);
  } else if (scan::iequals(kw, "CELLS")) {
    read_cells(r, sec, kw_at);
  } else if (scan::iequals(kw, "CELL_TYPES")) {
    read_cell_types(r, sec, kw_at);
  } else if (scan::iequals(kw, "POINT_DATA")) {
    read_point_data(r, sec, kw_at);
  } else if (scan::iequals(kw, "CELL_DATA")) {
    read_cell_data(r, sec, kw_at);
  } else {
    common_keyword(r, kw, kw_at, sec.assoc, sec.assoc_count,
                   [&](const ArrayInfo& a) { take_ugrid_array(r, g, sec.assoc_count, a); });
  }
}

/// The checks between sections once all are read; returns the number of cells.
std::size_t check_ugrid_sections(Legacy& r, const UgridSections& sec, std::size_t npoints) {
  if (sec.have_point_data && sec.point_data_count != npoints) {
    r.begin_section("POINT_DATA", sec.point_data_at);
    r.fail_at(sec.point_data_at, fmt::format("POINT_DATA {} but the file has {} points", sec.point_data_count, npoints));
  }
  if (sec.have_cells != sec.have_types) {
    r.begin_section(sec.have_cells ? "CELL_TYPES" : "CELLS", sec.have_cells ? sec.cells_at : sec.types_at);
    r.fail_at(sec.have_cells ? sec.cells_at : sec.types_at,
              sec.have_cells ? "missing CELL_TYPES section (CELLS given)" : "missing CELLS section (CELL_TYPES given)");
  }
  const std::size_t ncells = sec.have_cells ? sec.raw_offsets.size() - 1 : 0;
  if (sec.have_types && sec.types.size() != ncells) {
    r.begin_section("CELL_TYPES", sec.types_at);
    r.fail_at(sec.types_at, fmt::format("CELL_TYPES has {} entries but CELLS has {} cells", sec.types.size(), ncells));
  }
  if (sec.have_cell_data && sec.cell_data_count != ncells) {
    r.begin_section("CELL_DATA", sec.cell_data_at);
    r.fail_at(sec.cell_data_at, fmt::format("CELL_DATA {} but the file has {} cells", sec.cell_data_count, ncells));
  }
  if (ncells > 0 && !sec.have_points) {
    r.begin_section("POINTS", sec.cells_at);
    r.fail_at(sec.cells_at, "missing POINTS section (cells given)");
  }
  return ncells;
}

/// Converts the cells read into the grid's cell arrays: corners in snapmc's orders, leading
/// nodes of higher-order cells, polyhedron face streams.
class UgridCells {
 public:
  UgridCells(Legacy& r, const UgridSections& sec, std::size_t npoints, UnstructuredGrid& g)
      : r_(r), sec_(sec), npoints_(npoints), g_(g) {}

  void convert(std::size_t ncells) {
    g_.cell_types.resize(ncells);
    g_.offsets.assign(ncells + 1, 0);
    g_.connectivity.reserve(sec_.raw.size());
    for (std::size_t i = 0; i < ncells; ++i) {
      // In the pre-5 layout raw_offsets[i] points past the count and the next cell starts one further.
      const std::size_t s = static_cast<std::size_t>(sec_.raw_offsets[i]);
      const std::size_t e = static_cast<std::size_t>(sec_.raw_offsets[i + 1]) - (sec_.inline_counts ? 1 : 0);
      if (sec_.types[i] == cells::kVtkPolyhedron) {
        polyhedron(i, s, e);
      } else {
        cell(i, s, e);
      }
    }
  }

 private:
  void check_id(std::size_t cell, std::int64_t id) const {
    if (id < 0 || static_cast<std::size_t>(id) >= npoints_) {
      r_.begin_section("CELLS", sec_.cells_at);
      r_.fail_at(sec_.cells_at, fmt::format("cell {} (VTK type {}) has point id {}, but there are {} points", cell,
                                            sec_.types[cell], id, npoints_));
    }
  }

  /// Cell i of a fixed or minimum node count, its ids in raw[s, e).
  void cell(std::size_t i, std::size_t s, std::size_t e) {
    const std::vector<std::int64_t>& raw = sec_.raw;
    const std::size_t k = e - s;
    const int t = sec_.types[i];
    const auto rule = cell_rule(t);
    if (!rule) {
      r_.begin_section("CELL_TYPES", sec_.types_at);
      r_.fail_at(sec_.types_at, fmt::format("cell {} has unknown VTK cell type {}", i, t));
    }
    const bool alt = rule->alt >= 0 && k == static_cast<std::size_t>(rule->alt);
    if (!alt && ((rule->nodes >= 0 && k != static_cast<std::size_t>(rule->nodes)) ||
                 (rule->nodes < 0 && k < static_cast<std::size_t>(rule->min_nodes)))) {
      r_.begin_section("CELLS", sec_.cells_at);
      r_.fail_at(sec_.cells_at, fmt::format("cell {} of VTK type {} has {} points, expected {}{}", i, t, k,
                                            rule->nodes >= 0 ? "" : "at least ",
                                            rule->nodes >= 0 ? rule->nodes : rule->min_nodes));
    }
    for (std::size_t j = s; j < e; ++j) check_id(i, raw[j]);
    const std::size_t keep = rule->keep < 0 ? k : static_cast<std::size_t>(rule->keep);
    if (rule->hex) {
      for (std::size_t j = 0; j < 8; ++j)
        g_.connectivity.push_back(raw[s + static_cast<std::size_t>(cells::kHexFromVtk[j])]);
    } else {
      g_.connectivity.insert(g_.connectivity.end(), raw.begin() + static_cast<std::ptrdiff_t>(s),
                             raw.begin() + static_cast<std::ptrdiff_t>(s + keep));
    }
    g_.cell_types[i] = rule->out_type;
    g_.offsets[i + 1] = static_cast<std::int64_t>(g_.connectivity.size());
  }

  /// Cell i, a VTK_POLYHEDRON: raw[s, e) is its face stream: nfaces, then per face npts, ids...
  void polyhedron(std::size_t i, std::size_t s, std::size_t e) {
    const std::vector<std::int64_t>& raw = sec_.raw;
    const std::size_t k = e - s;
    if (!sec_.inline_counts) {
      r_.begin_section("CELL_TYPES", sec_.types_at);
      r_.fail_at(sec_.types_at, fmt::format("cell {}: VTK_POLYHEDRON in a legacy 5.x file is not supported", i));
    }
    if (!any_poly_) {
      any_poly_ = true;
      g_.face_offsets.assign(g_.cell_types.size(), -1);
    }
    g_.face_offsets[i] = static_cast<std::int64_t>(g_.faces.size());
    std::size_t p = s;
    const auto bad = [&](const std::string& what) {
      r_.begin_section("CELLS", sec_.cells_at);
      r_.fail_at(sec_.cells_at, fmt::format("polyhedron cell {}: {}", i, what));
    };
    if (k < 1) bad("empty face stream");
    const std::int64_t nf = raw[p++];
    if (nf < 1) bad(fmt::format("{} faces", nf));
    g_.faces.push_back(nf);
    poly_points_.clear();
    for (std::int64_t f = 0; f < nf; ++f) {
      if (p >= e) bad("face stream ends early");
      const std::int64_t np = raw[p++];
      if (np < 3 || static_cast<std::size_t>(np) > e - p) bad(fmt::format("face {} has a bad point count {}", f, np));
      g_.faces.push_back(np);
      for (std::int64_t q = 0; q < np; ++q) {
        const std::int64_t id = raw[p++];
        check_id(i, id);
        g_.faces.push_back(id);
        if (std::find(poly_points_.begin(), poly_points_.end(), id) == poly_points_.end()) poly_points_.push_back(id);
      }
    }
    if (p != e) bad(fmt::format("face stream has {} values but the cell has {}", p - s, k));
    g_.connectivity.insert(g_.connectivity.end(), poly_points_.begin(), poly_points_.end());
    g_.cell_types[i] = cells::kVtkPolyhedron;
    g_.offsets[i + 1] = static_cast<std::int64_t>(g_.connectivity.size());
  }

  Legacy& r_;
  const UgridSections& sec_;
  std::size_t npoints_;
  UnstructuredGrid& g_;
  bool any_poly_ = false;
  std::vector<std::int64_t> poly_points_;  // a polyhedron's distinct point ids, in first-use order
};

}  // namespace

UnstructuredGrid read_vtk_unstructured(const std::filesystem::path& path) {
  Legacy r(path);
  const char* dataset_at = r.c_.pos();
  const std::string dataset = r.header();
  if (!scan::iequals(dataset, "UNSTRUCTURED_GRID"))
    r.fail_at(dataset_at, fmt::format("expected DATASET UNSTRUCTURED_GRID, found {}{}", scan::show(dataset),
                                      scan::iequals(dataset, "STRUCTURED_POINTS") ? " (a volume: read it as one)" : ""));

  UnstructuredGrid g;
  UgridSections sec;
  for_each_keyword(r, [&](std::string_view kw, const char* kw_at) { ugrid_keyword(r, sec, g, kw, kw_at); });

  const std::size_t npoints = sec.coords.size() / 3;
  g.points.resize(npoints);
  for (std::size_t i = 0; i < npoints; ++i)
    g.points[i] = {sec.coords[3 * i], sec.coords[3 * i + 1], sec.coords[3 * i + 2]};
  const std::size_t ncells = check_ugrid_sections(r, sec, npoints);
  UgridCells(r, sec, npoints, g).convert(ncells);
  return g;
}

// =============================================================================================
// STRUCTURED_POINTS
// =============================================================================================

namespace {

/// What a STRUCTURED_POINTS read has found so far.
struct SpState {
  Volume vol;
  bool have_dims = false;
  Assoc assoc = Assoc::Dataset;
  std::size_t assoc_count = 0;
  std::vector<std::string> present;  // "name (KIND type, N components)" for messages
  bool found = false;
  // The default array: the first one-component SCALARS, else the first one-component point
  // FIELD array.
  bool found_is_scalars = false;
  // Locate mode: where the taken array's binary (big-endian) values start, and their type.
  std::size_t data_offset = 0;
  VType data_type = VType::UInt8;
};

/// Reads the point array the volume takes (`field` by name, else the default) into st.vol and
/// skips every other array.
void take_volume_array(Legacy& r, SpState& st, const std::string& field, const ArrayInfo& a) {
  if (a.kind == "LOOKUP_TABLE" || a.assoc != Assoc::Point) {
    r.skip(a);
    return;
  }
  st.present.push_back(fmt::format("{} ({} {}, {} component{})", a.name, a.kind, vtype_label(a.type), a.components,
                                   a.components == 1 ? "" : "s"));
  bool take = false;
  if (!field.empty()) {
    take = !st.found && a.name == field;
    if (take && a.components != 1)
      r.fail_at(r.section_at_, fmt::format("array '{}' has {} components; a volume needs one scalar per point",
                                           a.name, a.components));
  } else if (a.components == 1 && a.tuples == st.assoc_count) {
    take = !st.found || (!st.found_is_scalars && a.kind == "SCALARS");
  }
  if (take && a.tuples != st.assoc_count)
    r.fail_at(r.section_at_, fmt::format("array '{}' has {} tuples but POINT_DATA is {}", a.name, a.tuples,
                                         st.assoc_count));
  if (!take) {
    r.skip(a);
    return;
  }
  if (r.locate_) {
    st.data_offset = r.locate_vector(a.type, a.tuples, a.name);
    st.data_type = a.type;
  } else {
    visit_vtype(a.type, [&]<class T>(std::type_identity<T>) {
      st.vol.values = r.read_vector<T>(a.type, a.tuples, a.name);
    });
  }
  st.vol.field_name = a.name;
  st.found = true;
  st.found_is_scalars = a.kind == "SCALARS";
}

void read_dimensions(Legacy& r, SpState& st, const char* kw_at) {
  Volume& vol = st.vol;
  r.begin_section("DIMENSIONS", kw_at);
  for (auto& d : vol.dims) {
    const std::size_t v = r.read_count("a dimension");
    if (v < 1 || v > (std::size_t{1} << 31)) r.fail_at(kw_at, fmt::format("dimension {} out of range", v));
    d = static_cast<std::int64_t>(v);
  }
  if (vol.dims[0] * vol.dims[1] > (std::int64_t{1} << 48) / vol.dims[2])
    r.fail_at(kw_at, fmt::format("DIMENSIONS {} {} {} are too large", vol.dims[0], vol.dims[1], vol.dims[2]));
  st.have_dims = true;
}

void read_volume_point_data(Legacy& r, SpState& st, const char* kw_at) {
  const Volume& vol = st.vol;
  r.begin_section("POINT_DATA", kw_at);
  if (!st.have_dims) r.fail_at(kw_at, "POINT_DATA before DIMENSIONS");
  st.assoc = Assoc::Point;
  st.assoc_count = r.read_count("the number of points with data");
  if (static_cast<std::int64_t>(st.assoc_count) != vol.num_points())
    r.fail_at(kw_at, fmt::format("POINT_DATA {} but DIMENSIONS {} {} {} make {} points", st.assoc_count, vol.dims[0],
                                 vol.dims[1], vol.dims[2], vol.num_points()));
}

void volume_keyword(Legacy& r, SpState& st, const std::string& field, std::string_view kw, const char* kw_at) {
  if (scan::iequals(kw, "DIMENSIONS")) {
    read_dimensions(r, st, kw_at);
  } else if (scan::iequals(kw, "SPACING") || scan::iequals(kw, "ASPECT_RATIO")) {
    r.begin_section(scan::iequals(kw, "SPACING") ? "SPACING" : "ASPECT_RATIO", kw_at);
    for (auto& s : st.vol.spacing) s = r.read_real("a spacing");
  } else if (scan::iequals(kw, "ORIGIN")) {
    r.begin_section("ORIGIN", kw_at);
    for (auto& o : st.vol.origin) o = r.read_real("an origin coordinate");
  } else if (scan::iequals(kw, "POINT_DATA")) {
    read_volume_point_data(r, st, kw_at);
  } else if (scan::iequals(kw, "CELL_DATA")) {
    r.begin_section("CELL_DATA", kw_at);
    st.assoc = Assoc::Cell;
    st.assoc_count = r.read_count("the number of cells with data");
  } else {
    common_keyword(r, kw, kw_at, st.assoc, st.assoc_count,
                   [&](const ArrayInfo& a) { take_volume_array(r, st, field, a); });
  }
}

/// No array was taken: names what was wanted and the point arrays there are.
[[noreturn]] void fail_no_volume_array(const Legacy& r, const SpState& st, const std::string& field) {
  std::string list;
  for (const auto& p : st.present) list += (list.empty() ? "" : ", ") + p;
  if (list.empty()) list = "none";
  throw FormatError(fmt::format("{}: POINT_DATA: {}; point arrays present: {}", r.path_,
                                field.empty() ? std::string("no one-component point array")
                                              : fmt::format("no point array named '{}'", field),
                                list));
}

}  // namespace

namespace {

// The one walk over a STRUCTURED_POINTS file: header, geometry, and the array taken (read, or
// in locate mode located), every other array skipped.
SpState walk_structured_points(Legacy& r, const std::string& field) {
  const char* dataset_at = r.c_.pos();
  const std::string dataset = r.header();
  if (!scan::iequals(dataset, "STRUCTURED_POINTS"))
    r.fail_at(dataset_at, fmt::format("expected DATASET STRUCTURED_POINTS, found {}", scan::show(dataset)));

  SpState st;
  for_each_keyword(r, [&](std::string_view kw, const char* kw_at) { volume_keyword(r, st, field, kw, kw_at); });
  if (!st.have_dims) {
    r.begin_section("DIMENSIONS", r.c_.pos());
    throw FormatError(fmt::format("{}: DIMENSIONS: missing (a STRUCTURED_POINTS file needs DIMENSIONS nx ny nz)", r.path_));
  }
  if (!st.found) fail_no_volume_array(r, st, field);
  return st;
}

// The located array's planes are contiguous big-endian values: one pread per call and a swap.
class StructuredPointsStream final : public detail::PlaneStream {
 public:
  StructuredPointsStream(const std::filesystem::path& path, const SpState& st)
      : PlaneStream(path.string(), VolumeInfo{st.vol.dims, st.vol.spacing, st.vol.origin,
                                              static_cast<ScalarType>(static_cast<int>(st.data_type) - 1),
                                              st.vol.field_name}),
        in_(path), start_(st.data_offset) {}

 private:
  void read(std::int64_t k0, std::int64_t k1, std::span<std::byte> dst) override {
    const auto pb = static_cast<std::uint64_t>(info_.plane_bytes());
    in_.read_exact(dst.data(), dst.size(), start_ + static_cast<std::uint64_t>(k0) * pb,
                   fmt::format("array '{}' planes {}..{}", info_.field_name, k0, k1 - 1));
    detail::to_host(dst, scalar_type_size(info_.type), true);
  }

  detail::InputFile in_;
  std::uint64_t start_;
};

}  // namespace

Volume read_vtk_structured_points(const std::filesystem::path& path, const std::string& field) {
  Legacy r(path);
  return std::move(walk_structured_points(r, field).vol);
}

std::unique_ptr<PlaneSource> detail::open_vtk_structured_points_stream(const std::filesystem::path& path,
                                                                       const std::string& field) {
  Legacy r(path, std::make_unique<detail::MappedFile>(path));
  const SpState st = walk_structured_points(r, field);
  if (st.data_type == VType::Bit)
    throw NotStreamable(fmt::format("{}: array '{}' is of type bit, which cannot be streamed; read it whole with "
                                    "read_volume", r.path_, st.vol.field_name));
  return std::make_unique<StructuredPointsStream>(path, st);
}

}  // namespace snapmc::formats
