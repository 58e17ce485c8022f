#include "vtk_xml.hpp"

#include <bit>
#include <boost/property_tree/xml_parser.hpp>
#include <charconv>
#include <cstring>
#include <fmt/format.h>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <type_traits>
#include <zlib.h>

#include <snapmc/formats/error.hpp>
#include <snapmc/formats/volume_stream.hpp>

#include "base64.hpp"
#include "plane_stream.hpp"

namespace snapmc::formats::detail {

// ---- ScalarArray helpers -------------------------------------------------------------------

ScalarArray make_scalar_array(ScalarType t, std::size_t n) {
  switch (t) {
    case ScalarType::Int8: return std::vector<std::int8_t>(n);
    case ScalarType::UInt8: return std::vector<std::uint8_t>(n);
    case ScalarType::Int16: return std::vector<std::int16_t>(n);
    case ScalarType::UInt16: return std::vector<std::uint16_t>(n);
    case ScalarType::Int32: return std::vector<std::int32_t>(n);
    case ScalarType::UInt32: return std::vector<std::uint32_t>(n);
    case ScalarType::Int64: return std::vector<std::int64_t>(n);
    case ScalarType::UInt64: return std::vector<std::uint64_t>(n);
    case ScalarType::Float32: return std::vector<float>(n);
    case ScalarType::Float64: return std::vector<double>(n);
  }
  return std::vector<std::uint8_t>(n);
}

std::uint8_t* scalar_bytes(ScalarArray& a) {
  return std::visit([](auto& v) { return reinterpret_cast<std::uint8_t*>(v.data()); }, a);
}
std::size_t scalar_byte_size(const ScalarArray& a) {
  return std::visit([](const auto& v) { return v.size() * sizeof(v[0]); }, a);
}
std::size_t scalar_count(const ScalarArray& a) {
  return std::visit([](const auto& v) { return v.size(); }, a);
}

void byte_swap(ScalarArray& a) {
  std::visit(
      [](auto& v) {
        using T = typename std::decay_t<decltype(v)>::value_type;
        if constexpr (sizeof(T) > 1) {
          for (T& x : v) {
            unsigned char b[sizeof(T)];
            std::memcpy(b, &x, sizeof(T));
            for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
            std::memcpy(&x, b, sizeof(T));
          }
        }
      },
      a);
}

void to_native(ScalarArray& a, bool data_big_endian) {
  if (data_big_endian != (std::endian::native == std::endian::big)) byte_swap(a);
}

namespace {

bool is_space(char c) { return c == ' ' || c == '\n' || c == '\r' || c == '\t' || c == '\f' || c == '\v'; }

template <class T>
bool parse_one(const char* b, const char* e, T& out) {
  if constexpr (std::is_floating_point_v<T>) {
    double d = 0;
    if (*b == '+') ++b;  // from_chars rejects a leading '+'
    const auto r = std::from_chars(b, e, d);
    if (r.ec == std::errc::result_out_of_range) {
      // Denormals and huge values: fall back to strtod, which saturates instead of refusing.
      d = std::strtod(std::string(b, e).c_str(), nullptr);
    } else if (r.ec != std::errc() || r.ptr != e) {
      return false;
    }
    out = static_cast<T>(d);
    return true;
  } else {
    if (*b == '+') ++b;
    const auto r = std::from_chars(b, e, out);
    if (r.ec == std::errc() && r.ptr == e) return true;
    // Some writers print integral values of integer arrays as "3.0" or "1e3"; accept exact ones.
    double d = 0;
    const auto rd = std::from_chars(b, e, d);
    if (rd.ec != std::errc() || rd.ptr != e) return false;
    if (!(d >= static_cast<double>(std::numeric_limits<T>::lowest()) &&
          d < static_cast<double>(std::numeric_limits<T>::max()) + 1.0) ||
        static_cast<double>(static_cast<T>(d)) != d)
      return false;
    out = static_cast<T>(d);
    return true;
  }
}

}  // namespace

std::int64_t parse_ascii_values(std::string_view text, ScalarArray& a, bool& extra) {
  extra = false;
  return std::visit(
      [&](auto& v) -> std::int64_t {
        const char* p = text.data();
        const char* end = p + text.size();
        for (std::size_t i = 0; i < v.size(); ++i) {
          while (p != end && is_space(*p)) ++p;
          if (p == end) return static_cast<std::int64_t>(i);
          const char* b = p;
          while (p != end && !is_space(*p)) ++p;
          if (!parse_one(b, p, v[i])) return static_cast<std::int64_t>(i);
        }
        while (p != end && is_space(*p)) ++p;
        extra = p != end;
        return -1;
      },
      a);
}

// ---- XML access ----------------------------------------------------------------------------

std::optional<std::string> attribute(const XmlNode& node, const char* name) {
  const auto attrs = node.get_child_optional("<xmlattr>");
  if (!attrs) return std::nullopt;
  const auto v = attrs->get_child_optional(name);
  if (!v) return std::nullopt;
  return v->data();
}

std::vector<const XmlNode*> children(const XmlNode& node, std::string_view tag) {
  std::vector<const XmlNode*> out;
  for (const auto& [k, v] : node)
    if (k == tag) out.push_back(&v);
  return out;
}

const XmlNode* child(const XmlNode& node, std::string_view tag) {
  for (const auto& [k, v] : node)
    if (k == tag) return &v;
  return nullptr;
}

std::vector<double> number_list_attribute(const VtkXmlFile& f, const XmlNode& node, const char* name, int count,
                                          std::string_view where) {
  const auto s = attribute(node, name);
  if (!s) throw FormatError(fmt::format("{}: {}: attribute {} is missing", f.file, where, name));
  std::vector<double> out;
  const char* p = s->data();
  const char* end = p + s->size();
  while (true) {
    while (p != end && is_space(*p)) ++p;
    if (p == end) break;
    const char* b = p;
    while (p != end && !is_space(*p)) ++p;
    double d = 0;
    if (!parse_one(b, p, d))
      throw FormatError(fmt::format("{}: {}: attribute {}=\"{}\": '{}' is not a number", f.file, where, name, *s,
                                    std::string_view(b, static_cast<std::size_t>(p - b))));
    out.push_back(d);
  }
  if (count >= 0 && out.size() != static_cast<std::size_t>(count))
    throw FormatError(fmt::format("{}: {}: attribute {}=\"{}\": expected {} numbers, found {}", f.file, where, name,
                                  *s, count, out.size()));
  return out;
}

std::int64_t int_attribute(const VtkXmlFile& f, const XmlNode& node, const char* name, std::string_view where) {
  const auto s = attribute(node, name);
  if (!s) throw FormatError(fmt::format("{}: {}: attribute {} is missing", f.file, where, name));
  std::string_view t = *s;
  while (!t.empty() && is_space(t.front())) t.remove_prefix(1);
  while (!t.empty() && is_space(t.back())) t.remove_suffix(1);
  std::int64_t v = 0;
  if (t.empty() || !parse_one(t.data(), t.data() + t.size(), v))
    throw FormatError(fmt::format("{}: {}: attribute {}=\"{}\" is not an integer", f.file, where, name, *s));
  return v;
}

std::optional<ScalarType> vtk_type_from_name(std::string_view n) {
  if (n == "Int8" || n == "Char" || n == "SignedChar") return ScalarType::Int8;
  if (n == "UInt8" || n == "UnsignedChar") return ScalarType::UInt8;
  if (n == "Int16" || n == "Short") return ScalarType::Int16;
  if (n == "UInt16" || n == "UnsignedShort") return ScalarType::UInt16;
  if (n == "Int32" || n == "Int") return ScalarType::Int32;
  if (n == "UInt32" || n == "UnsignedInt") return ScalarType::UInt32;
  if (n == "Int64" || n == "Long" || n == "LongLong" || n == "IdType") return ScalarType::Int64;
  if (n == "UInt64" || n == "UnsignedLong" || n == "UnsignedLongLong") return ScalarType::UInt64;
  if (n == "Float32" || n == "Float") return ScalarType::Float32;
  if (n == "Float64" || n == "Double") return ScalarType::Float64;
  return std::nullopt;
}

std::string_view vtk_type_name(ScalarType t) {
  constexpr std::string_view names[] = {"Int8",   "UInt8", "Int16",  "UInt16",  "Int32",
                                        "UInt32", "Int64", "UInt64", "Float32", "Float64"};
  return names[static_cast<int>(t)];
}

const XmlNode* find_data_array(const XmlNode& parent, std::string_view name) {
  for (const auto& [k, v] : parent)
    if (k == "DataArray" && attribute(v, "Name").value_or("") == name) return &v;
  return nullptr;
}

// ---- loading -------------------------------------------------------------------------------

namespace {

// Parses f.content: the whole file, or at least all of it up to the first byte of appended data.
void parse_vtk_xml(VtkXmlFile& f, std::string_view expected_type) {
  // The appended section is raw bytes, not XML: parse only what precedes it, closed by hand.
  std::string xml;
  std::string appended_tag;
  const std::size_t mark = f.content.find("<AppendedData");
  if (mark != std::string::npos) {
    const std::size_t gt = f.content.find('>', mark);
    if (gt == std::string::npos) throw FormatError(fmt::format("{}: AppendedData: unterminated start tag", f.file));
    appended_tag = f.content.substr(mark, gt + 1 - mark);
    if (appended_tag.size() >= 2 && appended_tag[appended_tag.size() - 2] != '/')
      appended_tag = appended_tag.substr(0, appended_tag.size() - 1) + "/>";  // (not insert: GCC 12 -Wrestrict)
    std::size_t u = gt + 1;
    while (u < f.content.size() && is_space(f.content[u])) ++u;
    if (u >= f.content.size() || f.content[u] != '_')
      throw FormatError(fmt::format("{}: AppendedData: expected '_' before the appended data", f.file));
    f.appended = u + 1;
    xml.assign(f.content, 0, mark);
    xml += "</VTKFile>";
  }
  namespace pt = boost::property_tree;
  XmlNode doc;
  try {
    std::istringstream in(mark == std::string::npos ? f.content : xml);
    pt::read_xml(in, doc, pt::xml_parser::no_comments);
  } catch (const pt::xml_parser_error& e) {
    throw FormatError(fmt::format("{}: line {}: XML error: {}", f.file, e.line(), e.message()));
  }
  const XmlNode* root = child(doc, "VTKFile");
  if (!root) throw FormatError(fmt::format("{}: no <VTKFile> element (not a VTK XML file)", f.file));
  f.root = *root;
  const std::string type = attribute(f.root, "type").value_or("");
  if (type != expected_type)
    throw FormatError(fmt::format("{}: VTKFile type=\"{}\", expected \"{}\"", f.file, type, expected_type));
  const std::string order = attribute(f.root, "byte_order").value_or("LittleEndian");
  if (order == "BigEndian") f.big_endian = true;
  else if (order != "LittleEndian")
    throw FormatError(fmt::format("{}: VTKFile byte_order=\"{}\": expected LittleEndian or BigEndian", f.file, order));
  const std::string header = attribute(f.root, "header_type").value_or("UInt32");
  if (header == "UInt64") f.header64 = true;
  else if (header != "UInt32")
    throw FormatError(fmt::format("{}: VTKFile header_type=\"{}\": expected UInt32 or UInt64", f.file, header));
  if (const auto comp = attribute(f.root, "compressor")) {
    if (*comp == "vtkZLibDataCompressor") f.zlib = true;
    else if (!comp->empty())
      throw FormatError(fmt::format("{}: VTKFile compressor=\"{}\" is not supported (only vtkZLibDataCompressor)",
                                    f.file, *comp));
  }
  if (!appended_tag.empty()) {
    XmlNode tag;
    try {
      std::istringstream in(appended_tag);
      pt::read_xml(in, tag);
    } catch (const pt::xml_parser_error& e) {
      throw FormatError(fmt::format("{}: AppendedData start tag: {}", f.file, e.message()));
    }
    const XmlNode* ad = child(tag, "AppendedData");
    const std::string enc = ad ? attribute(*ad, "encoding").value_or("raw") : "raw";
    if (enc == "base64") f.appended_raw = false;
    else if (enc != "raw")
      throw FormatError(fmt::format("{}: AppendedData encoding=\"{}\": expected raw or base64", f.file, enc));
  }
}

}  // namespace

VtkXmlFile load_vtk_xml(const std::filesystem::path& path, std::string_view expected_type) {
  VtkXmlFile f;
  f.file = path.string();
  {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw FormatError(fmt::format("{}: cannot open file", f.file));
    std::ostringstream ss;
    ss << in.rdbuf();
    f.content = std::move(ss).str();
  }
  parse_vtk_xml(f, expected_type);
  return f;
}

VtkXmlFile load_vtk_xml_header(const std::filesystem::path& path, std::string_view expected_type) {
  VtkXmlFile f;
  f.file = path.string();
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FormatError(fmt::format("{}: cannot open file", f.file));
  // Reads on until the first byte after <AppendedData ...> that is not a space (the '_'), or
  // the end of a file without appended data: the XML is all the parse needs.
  constexpr std::string_view kMark = "<AppendedData";
  std::size_t mark = std::string::npos;
  char buf[1 << 16];
  while (in) {
    const std::size_t old = f.content.size();
    in.read(buf, sizeof buf);
    f.content.append(buf, static_cast<std::size_t>(in.gcount()));
    if (mark == std::string::npos) mark = f.content.find(kMark, old < kMark.size() ? 0 : old - kMark.size());
    if (mark == std::string::npos) continue;
    const std::size_t gt = f.content.find('>', mark);
    if (gt == std::string::npos) continue;
    std::size_t u = gt + 1;
    while (u < f.content.size() && is_space(f.content[u])) ++u;
    if (u < f.content.size()) break;
  }
  parse_vtk_xml(f, expected_type);
  return f;
}

// ---- DataArray decoding --------------------------------------------------------------------

namespace {

// Bytes from either raw appended data or a base64 stream, with bounds checked.
class ByteSource {
 public:
  explicit ByteSource(std::string_view raw) : raw_(raw), b64_(std::string_view{}), is_raw_(true) {}
  explicit ByteSource(Base64Reader r) : b64_(r), is_raw_(false) {}
  /// Raw bytes of a file from `begin` on, read where they are needed (streams).
  ByteSource(const InputFile& file, std::uint64_t begin)
      : b64_(std::string_view{}), is_raw_(true), file_(&file), pos_(static_cast<std::size_t>(begin)) {}

  bool read(void* out, std::size_t n) {
    if (file_) {
      if (n > file_->size() - pos_ || file_->read_some(out, n, pos_) != n) return false;
      pos_ += n;
      return true;
    }
    if (is_raw_) {
      if (n > raw_.size() - pos_) return false;
      std::memcpy(out, raw_.data() + pos_, n);
      pos_ += n;
      return true;
    }
    return b64_.read(out, n);
  }
  /// Upper bound on the bytes left (to refuse absurd sizes before allocating).
  [[nodiscard]] std::size_t max_remaining(std::size_t text_size) const {
    if (file_) return static_cast<std::size_t>(file_->size()) - pos_;
    return is_raw_ ? raw_.size() - pos_ : (text_size / 4 + 1) * 3;
  }
  /// Raw sources: bytes taken so far (file mode: the file offset reached).
  [[nodiscard]] std::size_t position() const { return pos_; }
  /// Base64 sources: the reader where it stands.
  [[nodiscard]] const Base64Reader& base64() const { return b64_; }

 private:
  std::string_view raw_;
  Base64Reader b64_;
  bool is_raw_;
  const InputFile* file_ = nullptr;
  std::size_t pos_ = 0;
};

// What a <DataArray>'s attributes announce, with the prefix that names it in messages.
struct ArrayHead {
  std::string ctx;    // "<file>: <where> DataArray '<name>'"
  std::string tname;  // the type attribute as written
  ScalarType type = ScalarType::UInt8;
  std::size_t tsize = 1;
  std::size_t ncomp = 1;
  bool known = false;  // expected_tuples >= 0: the value count is checked against it
  std::int64_t expected_tuples = -1;
  std::size_t expected_values = 0;
};

// Reads Name, type and NumberOfComponents into `out` and the returned head.
ArrayHead read_array_head(const VtkXmlFile& f, const XmlNode& node, std::int64_t expected_tuples,
                          std::string_view where, DataArray& out) {
  ArrayHead a;
  out.name = attribute(node, "Name").value_or("");
  a.ctx = fmt::format("{}: {} DataArray '{}'", f.file, where, out.name);
  a.tname = attribute(node, "type").value_or("");
  const auto type = vtk_type_from_name(a.tname);
  if (!type)
    throw FormatError(fmt::format("{}: type=\"{}\" is not a supported numeric type (Int8..UInt64, Float32, Float64)",
                                  a.ctx, a.tname));
  a.type = *type;
  if (attribute(node, "NumberOfComponents")) {
    const std::int64_t nc = int_attribute(f, node, "NumberOfComponents", fmt::format("{} DataArray '{}'", where, out.name));
    if (nc < 1 || nc > 1 << 20)
      throw FormatError(fmt::format("{}: NumberOfComponents={} is not a positive count", a.ctx, nc));
    out.components = static_cast<int>(nc);
  }
  a.tsize = static_cast<std::size_t>(scalar_type_size(a.type));
  a.ncomp = static_cast<std::size_t>(out.components);
  a.expected_tuples = expected_tuples;
  a.known = expected_tuples >= 0;
  if (a.known) {
    if (static_cast<std::uint64_t>(expected_tuples) > std::numeric_limits<std::size_t>::max() / a.ncomp / a.tsize)
      throw FormatError(fmt::format("{}: {} tuples overflow", a.ctx, expected_tuples));
    a.expected_values = static_cast<std::size_t>(expected_tuples) * a.ncomp;
  }
  return a;
}

// The whitespace-separated token number `index` of `text`, cut to 40 characters; empty if the
// text has fewer tokens.
std::string ascii_token(const std::string& text, std::int64_t index) {
  std::size_t p = 0;
  std::int64_t idx = 0;
  while (p < text.size()) {
    while (p < text.size() && is_space(text[p])) ++p;
    if (p >= text.size()) break;
    const std::size_t b = p;
    while (p < text.size() && !is_space(text[p])) ++p;
    if (idx++ == index) return text.substr(b, std::min<std::size_t>(p - b, 40));
  }
  return {};
}

// format="ascii": the element's text (ascii values are already native).
void decode_ascii_array(const ArrayHead& a, const std::string& text, DataArray& out) {
  std::size_t n = a.expected_values;
  // Every value takes at least one character and a separator: refuse a count the text cannot
  // hold before allocating for it.
  if (!a.known || a.expected_values > text.size() / 2 + 1) {
    // Count tokens first: one pass, no reallocation while parsing.
    n = 0;
    bool in_tok = false;
    for (char c : text) {
      const bool s = is_space(c);
      if (!s && !in_tok) ++n;
      in_tok = !s;
    }
    if (a.known)
      throw FormatError(fmt::format("{}: ascii data ends after {} values, expected {}", a.ctx, n, a.expected_values));
    if (n % a.ncomp != 0)
      throw FormatError(fmt::format("{}: {} values is not a multiple of NumberOfComponents={}", a.ctx, n, a.ncomp));
  }
  out.values = make_scalar_array(a.type, n);
  bool extra = false;
  const std::int64_t bad = parse_ascii_values(text, out.values, extra);
  if (bad >= 0) {
    // Find the offending token for the message.
    const std::string tok = ascii_token(text, bad);
    if (tok.empty()) throw FormatError(fmt::format("{}: ascii data ends after {} values, expected {}", a.ctx, bad, n));
    throw FormatError(fmt::format("{}: value {}: '{}' is not a valid {} number", a.ctx, bad, tok, a.tname));
  }
  if (extra) throw FormatError(fmt::format("{}: more than the expected {} ascii values", a.ctx, n));
}

// Header words and payload of a binary or appended array, with short data and bad base64 turned
// into messages naming the array.
class BinaryArrayReader {
 public:
  BinaryArrayReader(const VtkXmlFile& f, const ArrayHead& a, ByteSource src, std::size_t text_size)
      : a_(a), src_(src), text_size_(text_size), hsize_(f.header64 ? 8 : 4), big_endian_(f.big_endian) {}

  [[nodiscard]] std::size_t hsize() const { return hsize_; }
  [[nodiscard]] std::size_t position() const { return src_.position(); }
  [[nodiscard]] const Base64Reader& base64() const { return src_.base64(); }
  [[nodiscard]] std::size_t max_remaining() const { return src_.max_remaining(text_size_); }

  std::uint64_t header_word(const char* what) {
    std::uint8_t b[8];
    try {
      if (!src_.read(b, hsize_)) throw FormatError(fmt::format("{}: data ends inside the {} header", a_.ctx, what));
    } catch (const std::invalid_argument& e) {
      throw FormatError(fmt::format("{}: bad base64 in the {} header: {}", a_.ctx, what, e.what()));
    }
    if (big_endian_ != (std::endian::native == std::endian::big)) std::reverse(b, b + hsize_);
    if (hsize_ == 8) {
      std::uint64_t v;
      std::memcpy(&v, b, 8);
      return v;
    }
    std::uint32_t v;
    std::memcpy(&v, b, 4);
    return v;
  }

  void payload(void* dst, std::size_t n, const char* what) {
    try {
      if (!src_.read(dst, n))
        throw FormatError(fmt::format("{}: data ends early: {} of {} bytes expected are missing", a_.ctx, what, n));
    } catch (const std::invalid_argument& e) {
      throw FormatError(fmt::format("{}: bad base64 data: {}", a_.ctx, e.what()));
    }
  }

  /// The value count of `nbytes` decoded bytes, checked against the head.
  [[nodiscard]] std::size_t check_total(std::uint64_t nbytes) const {
    if (nbytes % a_.tsize != 0)
      throw FormatError(fmt::format("{}: {} bytes is not a whole number of {} values", a_.ctx, nbytes, a_.tname));
    const std::uint64_t nvals = nbytes / a_.tsize;
    if (a_.known && nvals != a_.expected_values)
      throw FormatError(fmt::format("{}: holds {} values, expected {} ({} tuples x {} components)", a_.ctx, nvals,
                                    a_.expected_values, a_.expected_tuples, a_.ncomp));
    if (!a_.known && nvals % a_.ncomp != 0)
      throw FormatError(fmt::format("{}: {} values is not a multiple of NumberOfComponents={}", a_.ctx, nvals, a_.ncomp));
    return static_cast<std::size_t>(nvals);
  }

 private:
  const ArrayHead& a_;
  ByteSource src_;
  std::size_t text_size_;
  std::size_t hsize_;
  bool big_endian_;
};

// format="binary" (base64 text) or "appended" (raw or base64 after <AppendedData>): the byte
// stream of the array's header words and data.
BinaryArrayReader open_binary_array(const VtkXmlFile& f, const XmlNode& node, const ArrayHead& a,
                                    const std::string& format, std::string_view where, const std::string& name) {
  if (format == "binary") {
    const std::string_view text = node.data();
    return BinaryArrayReader(f, a, ByteSource(Base64Reader(text)), text.size());
  }
  if (format == "appended") {
    if (f.appended == std::string::npos)
      throw FormatError(fmt::format("{}: format=\"appended\" but the file has no AppendedData section", a.ctx));
    const std::int64_t off = int_attribute(f, node, "offset", fmt::format("{} DataArray '{}'", where, name));
    if (off < 0 || static_cast<std::uint64_t>(off) > f.content.size() - f.appended)
      throw FormatError(fmt::format("{}: offset={} lies outside the appended data ({} bytes)", a.ctx, off,
                                    f.content.size() - f.appended));
    const std::string_view text = std::string_view(f.content).substr(f.appended + static_cast<std::size_t>(off));
    return BinaryArrayReader(f, a, f.appended_raw ? ByteSource(text) : ByteSource(Base64Reader(text)), text.size());
  }
  throw FormatError(fmt::format("{}: format=\"{}\": expected ascii, binary or appended", a.ctx, format));
}

// Uncompressed: one size word, then the values.
// Its size word, checked against the head and the data left.
std::uint64_t uncompressed_size(BinaryArrayReader& rd, const ArrayHead& a) {
  const std::uint64_t nbytes = rd.header_word("size");
  if (nbytes > rd.max_remaining())
    throw FormatError(fmt::format("{}: header announces {} bytes but the data is shorter", a.ctx, nbytes));
  return nbytes;
}

void decode_uncompressed(BinaryArrayReader& rd, const ArrayHead& a, DataArray& out) {
  const std::uint64_t nbytes = uncompressed_size(rd, a);
  const std::size_t n = rd.check_total(nbytes);
  out.values = make_scalar_array(a.type, n);
  rd.payload(scalar_bytes(out.values), static_cast<std::size_t>(nbytes), "array");
}

}  // namespace

void uncompress_block(const std::string& ctx, const ZlibBlocks& z, std::size_t b, const std::uint8_t* src,
                      std::uint8_t* dst) {
  const std::uint64_t want = z.block_size(b);
  uLongf got = static_cast<uLongf>(want);
  const int rc = ::uncompress(dst, &got, src, static_cast<uLong>(z.csize[b]));
  if (rc != Z_OK || got != want)
    throw FormatError(fmt::format("{}: zlib block {} of {} does not decompress to {} bytes ({})", ctx, b,
                                  z.csize.size(), want, rc == Z_OK ? "wrong size" : zError(rc)));
}

namespace {

// vtkZLibDataCompressor: block count, block size, last block size, each compressed size, then
// the compressed blocks.
ZlibBlocks read_zlib_header(BinaryArrayReader& rd, const ArrayHead& a) {
  const std::string& ctx = a.ctx;
  const std::uint64_t nblocks = rd.header_word("compression");
  const std::uint64_t block = rd.header_word("compression");
  const std::uint64_t last = rd.header_word("compression");
  if (nblocks > rd.max_remaining() / rd.hsize())
    throw FormatError(fmt::format("{}: compression header announces {} blocks, more than the data holds", ctx, nblocks));
  std::vector<std::uint64_t> csize(static_cast<std::size_t>(nblocks));
  std::uint64_t csum = 0;
  for (auto& c : csize) {
    c = rd.header_word("compression");
    csum += c;
    if (c > rd.max_remaining())
      throw FormatError(fmt::format("{}: compressed block of {} bytes is longer than the data", ctx, c));
  }
  // A partial last block has size `last`; 0 means the last block is full.
  const std::uint64_t last_size = (last == 0 || nblocks == 0) ? block : last;
  if (last_size > block && nblocks > 1)
    throw FormatError(fmt::format("{}: last block size {} exceeds block size {}", ctx, last, block));
  const std::uint64_t total = nblocks == 0 ? 0 : block * (nblocks - 1) + last_size;
  if (nblocks > 0 && (block == 0 || total / nblocks > block + 1 || total > csum * 1100 + 4096))
    throw FormatError(fmt::format("{}: implausible compression header ({} blocks of {} bytes, last {})", ctx, nblocks,
                                  block, last));
  (void)rd.check_total(total);
  return ZlibBlocks{block, last_size, total, csum, std::move(csize)};
}

void decode_zlib(BinaryArrayReader& rd, const ArrayHead& a, DataArray& out) {
  const ZlibBlocks z = read_zlib_header(rd, a);
  out.values = make_scalar_array(a.type, static_cast<std::size_t>(z.total / a.tsize));
  std::uint8_t* dst = scalar_bytes(out.values);
  std::vector<std::uint8_t> cbuf;
  for (std::size_t b = 0; b < z.csize.size(); ++b) {
    cbuf.resize(static_cast<std::size_t>(z.csize[b]));
    rd.payload(cbuf.data(), cbuf.size(), "compressed block");
    uncompress_block(a.ctx, z, b, cbuf.data(), dst);
    dst += z.block_size(b);
  }
}

}  // namespace

DataArray decode_data_array(const VtkXmlFile& f, const XmlNode& node, std::int64_t expected_tuples,
                            std::string_view where) {
  DataArray out;
  const ArrayHead a = read_array_head(f, node, expected_tuples, where, out);
  const std::string format = attribute(node, "format").value_or("");
  if (format == "ascii") {
    decode_ascii_array(a, node.data(), out);
    return out;  // ascii values are already native
  }
  BinaryArrayReader rd = open_binary_array(f, node, a, format, where, out.name);
  if (!f.zlib) {
    decode_uncompressed(rd, a, out);
  } else {
    decode_zlib(rd, a, out);
  }
  to_native(out.values, f.big_endian);
  return out;
}

AppendedArray locate_appended_array(const VtkXmlFile& f, const XmlNode& node, std::int64_t expected_tuples,
                                    std::string_view where, const InputFile& file, std::string_view mapped) {
  DataArray names;
  const ArrayHead a = read_array_head(f, node, expected_tuples, where, names);
  const std::string format = attribute(node, "format").value_or("");
  const std::string how = "read it whole with read_volume, or write it with appended raw data";
  if (format != "appended")
    throw NotStreamable(fmt::format("{}: format=\"{}\" (inline data) cannot be streamed: the XML parser would hold the "
                                    "whole file; {}", a.ctx, format, how));
  if (f.appended == std::string::npos)
    throw FormatError(fmt::format("{}: format=\"appended\" but the file has no AppendedData section", a.ctx));
  const std::int64_t off = int_attribute(f, node, "offset", fmt::format("{} DataArray '{}'", where, names.name));
  if (off < 0 || static_cast<std::uint64_t>(off) > file.size() - f.appended)
    throw FormatError(fmt::format("{}: offset={} lies outside the appended data ({} bytes)", a.ctx, off,
                                  file.size() - f.appended));
  const std::uint64_t start = f.appended + static_cast<std::uint64_t>(off);
  // Base64 is decoded forward from the mapping: the file's own pages, nothing copied.
  const std::string_view text = f.appended_raw ? std::string_view{} : mapped.substr(static_cast<std::size_t>(start));
  BinaryArrayReader rd = f.appended_raw ? BinaryArrayReader(f, a, ByteSource(file, start), 0)
                                        : BinaryArrayReader(f, a, ByteSource(Base64Reader(text)), text.size());
  AppendedArray out{a.ctx, a.type, names.components, names.name, 0, 0, std::nullopt, std::nullopt};
  if (!f.zlib) {
    out.nbytes = uncompressed_size(rd, a);
    (void)rd.check_total(out.nbytes);
  } else {
    out.zlib = read_zlib_header(rd, a);
    out.nbytes = out.zlib->total;
    // The compressed blocks must all be in the file; its size is known, so say so now.
    if (out.zlib->csum > rd.max_remaining())
      throw FormatError(fmt::format("{}: truncated: the compressed blocks need {} bytes, the file has {} after the "
                                    "compression header", a.ctx, out.zlib->csum, rd.max_remaining()));
  }
  if (f.appended_raw) out.data_offset = rd.position();
  else out.base64 = rd.base64();
  return out;
}

std::vector<double> to_doubles(const ScalarArray& a) {
  return std::visit(
      [](const auto& v) {
        std::vector<double> out(v.size());
        for (std::size_t i = 0; i < v.size(); ++i) out[i] = static_cast<double>(v[i]);
        return out;
      },
      a);
}

std::vector<std::int64_t> to_int64s(const ScalarArray& a, const std::string& what) {
  return std::visit(
      [&](const auto& v) {
        using T = typename std::decay_t<decltype(v)>::value_type;
        std::vector<std::int64_t> out(v.size());
        if constexpr (std::is_floating_point_v<T>) {
          throw FormatError(fmt::format("{}: must have an integer type, not floating point", what));
        } else {
          for (std::size_t i = 0; i < v.size(); ++i) {
            if constexpr (std::is_same_v<T, std::uint64_t>) {
              if (v[i] > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
                throw FormatError(fmt::format("{}: value {} at index {} is out of range", what, v[i], i));
            }
            out[i] = static_cast<std::int64_t>(v[i]);
          }
        }
        return out;
      },
      a);
}

}  // namespace snapmc::formats::detail
