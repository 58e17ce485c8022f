// NRRD volumes (teem's format): attached .nrrd and detached .nhdr headers; raw, gzip, ascii and
// hex encodings; one data file, a LIST of them, or a numbered file pattern.

#include <cctype>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fmt/format.h>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>
#include <zlib.h>

#include <snapmc/formats/volume_io.hpp>

#include <snapmc/formats/volume_stream.hpp>

#include "detail/plane_stream.hpp"
#include "detail/vtk_xml.hpp"

namespace snapmc::formats {

namespace {

enum class Encoding { Raw, Gzip, Ascii, Hex };

std::string trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return std::string(s);
}

std::vector<std::string> split_ws(std::string_view s) {
  std::vector<std::string> out;
  std::istringstream in{std::string(s)};
  std::string t;
  while (in >> t) out.push_back(t);
  return out;
}

struct Header {
  std::string file;  // for messages
  std::map<std::string, std::string> fields;
  std::vector<std::string> list_files;  // "data file: LIST" names
  std::streamoff data_offset = -1;       // attached data start
};

[[noreturn]] void fail(const Header& h, std::string_view field, const std::string& what) {
  throw FormatError(fmt::format("{}: NRRD field '{}': {}", h.file, field, what));
}

std::int64_t parse_int(const Header& h, std::string_view field, const std::string& tok) {
  std::int64_t v = 0;
  const auto r = std::from_chars(tok.data(), tok.data() + tok.size(), v);
  if (r.ec != std::errc() || r.ptr != tok.data() + tok.size()) fail(h, field, fmt::format("'{}' is not an integer", tok));
  return v;
}

double parse_double(const Header& h, std::string_view field, std::string tok) {
  std::string low = tok;
  for (char& c : low) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (low == "nan") return std::numeric_limits<double>::quiet_NaN();
  char* end = nullptr;
  const double v = std::strtod(tok.c_str(), &end);
  if (tok.empty() || end != tok.c_str() + tok.size()) fail(h, field, fmt::format("'{}' is not a number", tok));
  return v;
}

// "(1,0,0) none (0,2.5,0)" -> per-axis vectors (empty for none).
std::vector<std::vector<double>> parse_vectors(const Header& h, std::string_view field, const std::string& value) {
  std::vector<std::vector<double>> out;
  std::size_t p = 0;
  while (true) {
    while (p < value.size() && std::isspace(static_cast<unsigned char>(value[p]))) ++p;
    if (p >= value.size()) break;
    if (value.compare(p, 4, "none") == 0) {
      out.emplace_back();
      p += 4;
      continue;
    }
    if (value[p] != '(') fail(h, field, fmt::format("expected '(' or 'none' in \"{}\"", value));
    const std::size_t q = value.find(')', p);
    if (q == std::string::npos) fail(h, field, fmt::format("missing ')' in \"{}\"", value));
    std::vector<double> v;
    std::string inner = value.substr(p + 1, q - p - 1);
    std::size_t s = 0;
    while (true) {
      const std::size_t c = inner.find(',', s);
      v.push_back(parse_double(h, field, trim(inner.substr(s, c == std::string::npos ? std::string::npos : c - s))));
      if (c == std::string::npos) break;
      s = c + 1;
    }
    out.push_back(std::move(v));
    p = q + 1;
  }
  return out;
}

Header read_header(const std::filesystem::path& path) {
  Header h;
  h.file = path.string();
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FormatError(fmt::format("{}: cannot open file", h.file));
  char magic[8] = {};
  in.read(magic, 8);
  if (in.gcount() != 8 || std::memcmp(magic, "NRRD000", 7) != 0 || magic[7] < '1' || magic[7] > '9')
    throw FormatError(fmt::format("{}: not a NRRD file (expected magic NRRD000X on the first line)", h.file));
  std::string line;
  std::getline(in, line);  // rest of the magic line
  bool in_list = false;
  bool blank = false;
  std::size_t line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) {
      blank = true;
      break;
    }
    if (line.size() > 1 << 20) throw FormatError(fmt::format("{}: line {}: header line too long", h.file, line_no));
    if (in_list) {  // a LIST ends the header; each line names one data file
      h.list_files.push_back(trim(line));
      continue;
    }
    if (line[0] == '#') continue;
    if (line.find(":=") != std::string::npos) continue;  // key/value pairs carry no geometry
    const std::size_t colon = line.find(": ");
    if (colon == std::string::npos)
      throw FormatError(fmt::format("{}: line {}: expected 'field: value', found \"{}\"", h.file, line_no, line));
    std::string key = line.substr(0, colon);
    for (char& c : key) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    // Teem accepts the old run-together spellings too.
    if (key == "datafile") key = "data file";
    else if (key == "byteskip") key = "byte skip";
    else if (key == "lineskip") key = "line skip";
    else if (key == "axismins") key = "axis mins";
    else if (key == "spacedirections") key = "space directions";
    else if (key == "spaceorigin") key = "space origin";
    const std::string value = trim(line.substr(colon + 2));
    if (h.fields.count(key)) throw FormatError(fmt::format("{}: line {}: field '{}' appears twice", h.file, line_no, key));
    h.fields[key] = value;
    if (key == "data file") {
      const auto toks = split_ws(value);
      if (!toks.empty() && toks[0] == "LIST") in_list = true;
    }
  }
  if (blank) h.data_offset = in.tellg();
  return h;
}

// Data files named by "data file: fmt min max step [subdim]" (fmt has one %d-like conversion).
std::vector<std::string> pattern_files(const Header& h, const std::vector<std::string>& toks) {
  const std::string& pat = toks[0];
  const std::size_t pc = pat.find('%');
  std::size_t q = pc + 1;
  bool zero = false;
  if (q < pat.size() && pat[q] == '0') zero = true;
  std::size_t width = 0;
  while (q < pat.size() && std::isdigit(static_cast<unsigned char>(pat[q]))) width = width * 10 + static_cast<std::size_t>(pat[q++] - '0');
  if (q >= pat.size() || (pat[q] != 'd' && pat[q] != 'i' && pat[q] != 'u') ||
      pat.find('%', q + 1) != std::string::npos)
    fail(h, "data file", fmt::format("pattern '{}' must contain exactly one %d conversion", pat));
  const std::int64_t lo = parse_int(h, "data file", toks[1]);
  const std::int64_t hi = parse_int(h, "data file", toks[2]);
  const std::int64_t step = parse_int(h, "data file", toks[3]);
  if (step == 0 || (hi - lo) / step < 0 || (hi - lo) / step > 1000000)
    fail(h, "data file", fmt::format("bad range {} {} {}", lo, hi, step));
  std::vector<std::string> out;
  for (std::int64_t i = lo; step > 0 ? i <= hi : i >= hi; i += step) {
    std::string num = std::to_string(i < 0 ? -i : i);
    if (num.size() + (i < 0 ? 1 : 0) < width) num.insert(0, width - num.size() - (i < 0 ? 1 : 0), zero ? '0' : ' ');
    if (i < 0) num.insert(zero ? 0 : num.find_first_not_of(' '), 1, '-');
    out.push_back(pat.substr(0, pc) + num + pat.substr(q + 1));
  }
  return out;
}

// How every data stream of the volume is encoded and where its data starts.
struct StreamFormat {
  Encoding enc = Encoding::Raw;
  ScalarType type = ScalarType::UInt8;
  std::int64_t line_skip = 0;
  std::int64_t byte_skip = 0;
};

// Raw data: where the `want` bytes after `byte_skip` bytes from `pos` start (byte skip -1: the
// last `want` bytes of the file); they must end the file.
std::streamoff raw_data_begin(const Header& h, const std::string& dfile, std::streamoff pos, std::streamoff fsize,
                              const StreamFormat& sf, std::size_t want) {
  std::streamoff begin = pos;
  if (sf.byte_skip == -1) {
    begin = fsize - static_cast<std::streamoff>(want);
    if (begin < pos)
      fail(h, "sizes", fmt::format("{}: data truncated: {} bytes needed, the file holds {}", dfile, want, fsize - pos));
  } else {
    begin = pos + sf.byte_skip;
  }
  const std::streamoff avail = fsize - begin;
  if (avail != static_cast<std::streamoff>(want))
    fail(h, "sizes", fmt::format("{}: expected {} bytes of {} data (sizes x type size) after {} skipped bytes, the "
                                 "file has {} ({})",
                                 dfile, want, scalar_type_name(sf.type), begin, avail < 0 ? 0 : avail,
                                 avail < static_cast<std::streamoff>(want) ? "truncated" : "too large; check byte skip"));
  return begin;
}

void read_raw_stream(const Header& h, const std::string& dfile, std::ifstream& in, std::streamoff pos,
                     std::streamoff fsize, const StreamFormat& sf, std::uint8_t* dst, std::size_t want) {
  in.seekg(raw_data_begin(h, dfile, pos, fsize, sf, want));
  in.read(reinterpret_cast<char*>(dst), static_cast<std::streamsize>(want));
  if (in.gcount() != static_cast<std::streamsize>(want)) fail(h, "data file", fmt::format("{}: read error", dfile));
}

// Gzip data: inflates `rest` (concatenated members continue the stream), drops the first
// `byte_skip` decoded bytes and needs exactly `want` more.
void inflate_stream(const Header& h, const std::string& dfile, std::string& rest, std::int64_t byte_skip,
                    std::uint8_t* dst, std::size_t want) {
  if (byte_skip < 0) fail(h, "byte skip", "-1 is only allowed with raw encoding");
  z_stream zs{};
  if (inflateInit2(&zs, 15 + 32) != Z_OK) fail(h, "encoding", "zlib initialisation failed");
  zs.next_in = reinterpret_cast<Bytef*>(rest.data());
  zs.avail_in = static_cast<uInt>(rest.size());  // NRRD files here are < 4 GiB compressed
  std::vector<std::uint8_t> skipbuf(static_cast<std::size_t>(std::min<std::int64_t>(byte_skip, 1 << 16)));
  std::int64_t to_skip = byte_skip;
  std::size_t done = 0;
  std::uint8_t probe[64];
  bool ended = false;
  while (true) {
    std::uint8_t* out;
    std::size_t room;
    if (to_skip > 0) {
      out = skipbuf.data();
      room = static_cast<std::size_t>(std::min<std::int64_t>(to_skip, static_cast<std::int64_t>(skipbuf.size())));
    } else if (done < want) {
      out = dst + done;
      room = std::min<std::size_t>(want - done, 1u << 30);
    } else {
      out = probe;  // anything beyond `want` is an error
      room = sizeof probe;
    }
    zs.next_out = out;
    zs.avail_out = static_cast<uInt>(room);
    int rc = inflate(&zs, Z_NO_FLUSH);
    const std::size_t got = room - zs.avail_out;
    if (to_skip > 0) to_skip -= static_cast<std::int64_t>(got);
    else if (out != probe) done += got;
    else if (got > 0) {
      inflateEnd(&zs);
      fail(h, "sizes", fmt::format("{}: gzip data holds more than the {} bytes the header's sizes need", dfile, want));
    }
    if (rc == Z_STREAM_END) {
      // Concatenated gzip members continue the stream.
      if (zs.avail_in > 0 && inflateReset(&zs) == Z_OK) continue;
      ended = true;
      break;
    }
    if (rc == Z_BUF_ERROR && zs.avail_in == 0) break;
    if (rc != Z_OK) {
      const std::string msg = zs.msg ? zs.msg : zError(rc);
      inflateEnd(&zs);
      fail(h, "encoding", fmt::format("{}: corrupt gzip data: {}", dfile, msg));
    }
  }
  inflateEnd(&zs);
  if (done < want || to_skip > 0)
    fail(h, "sizes", fmt::format("{}: gzip data {}: {} of {} bytes decoded", dfile, ended ? "too short" : "truncated",
                                 done, want));
}

// Hex data: two digits a byte, whitespace anywhere; exactly `want` bytes.
void decode_hex(const Header& h, const std::string& dfile, const std::string& rest, std::uint8_t* dst,
                std::size_t want) {
  std::size_t done = 0;
  int nib = -1;
  for (char c : rest) {
    if (std::isspace(static_cast<unsigned char>(c))) continue;
    int v;
    if (c >= '0' && c <= '9') v = c - '0';
    else if (c >= 'a' && c <= 'f') v = c - 'a' + 10;
    else if (c >= 'A' && c <= 'F') v = c - 'A' + 10;
    else fail(h, "encoding", fmt::format("{}: '{}' is not a hex digit", dfile, c));
    if (nib < 0) {
      nib = v;
      continue;
    }
    if (done >= want) fail(h, "sizes", fmt::format("{}: more hex data than the {} bytes expected", dfile, want));
    dst[done++] = static_cast<std::uint8_t>(nib * 16 + v);
    nib = -1;
  }
  if (done < want) fail(h, "sizes", fmt::format("{}: hex data truncated: {} of {} bytes", dfile, done, want));
}

// Ascii data: parsed into a temporary of the right type, then copied into place.
void decode_ascii(const Header& h, const std::string& dfile, const std::string& rest, ScalarType type,
                  ScalarArray* ascii_dst, std::size_t ascii_offset, std::size_t ascii_count) {
  ScalarArray tmp = detail::make_scalar_array(type, ascii_count);
  bool extra = false;
  const std::int64_t bad = detail::parse_ascii_values(rest, tmp, extra);
  if (bad >= 0)
    fail(h, "encoding", fmt::format("{}: ascii value {} is missing or not a {} number", dfile, bad, scalar_type_name(type)));
  if (extra) fail(h, "sizes", fmt::format("{}: more ascii values than the {} expected", dfile, ascii_count));
  std::memcpy(detail::scalar_bytes(*ascii_dst) + ascii_offset, detail::scalar_bytes(tmp), detail::scalar_byte_size(tmp));
}

// Moves `in` past the line skip from `start`; returns that position and sets the file's size.
std::streamoff skip_lines(const Header& h, const std::string& dfile, std::ifstream& in, std::streamoff start,
                          const StreamFormat& sf, std::streamoff& fsize) {
  in.clear();
  in.seekg(0, std::ios::end);
  fsize = in.tellg();
  in.seekg(start);
  for (std::int64_t l = 0; l < sf.line_skip; ++l) {
    in.ignore(std::numeric_limits<std::streamsize>::max(), '\n');
    if (!in) fail(h, "line skip", fmt::format("{}: file ends before skipping {} lines", dfile, sf.line_skip));
  }
  return in.tellg();
}

// Reads `want` decoded bytes (after `byte_skip` decoded bytes) of one data stream into `dst`.
void decode_stream(const Header& h, const std::string& dfile, std::ifstream& in, std::streamoff start,
                   const StreamFormat& sf, std::uint8_t* dst, std::size_t want, ScalarArray* ascii_dst,
                   std::size_t ascii_offset, std::size_t ascii_count) {
  std::streamoff fsize = 0;
  const std::streamoff pos = skip_lines(h, dfile, in, start, sf, fsize);
  if (sf.enc == Encoding::Raw) {
    read_raw_stream(h, dfile, in, pos, fsize, sf, dst, want);
    return;
  }
  std::string rest(static_cast<std::size_t>(fsize - pos), '\0');
  in.read(rest.data(), static_cast<std::streamsize>(rest.size()));
  if (sf.enc == Encoding::Gzip) {
    inflate_stream(h, dfile, rest, sf.byte_skip, dst, want);
  } else if (sf.enc == Encoding::Hex) {
    decode_hex(h, dfile, rest, dst, want);
  } else {
    decode_ascii(h, dfile, rest, sf.type, ascii_dst, ascii_offset, ascii_count);
  }
}
template <class T>
void flip_axis(std::vector<T>& v, const std::array<std::int64_t, 3>& d, int axis) {
  const std::int64_t stride = axis == 0 ? 1 : axis == 1 ? d[0] : d[0] * d[1];
  const std::int64_t n = d[static_cast<std::size_t>(axis)];
  for (std::int64_t k = 0; k < d[2]; ++k)
    for (std::int64_t j = 0; j < d[1]; ++j)
      for (std::int64_t i = 0; i < d[0]; ++i) {
        const std::int64_t c = axis == 0 ? i : axis == 1 ? j : k;
        if (2 * c >= n - 1) continue;
        const std::int64_t a = i + d[0] * (j + d[1] * k);
        std::swap(v[static_cast<std::size_t>(a)], v[static_cast<std::size_t>(a + (n - 1 - 2 * c) * stride)]);
      }
}

const std::string* get_field(const Header& h, const char* k) {
  const auto it = h.fields.find(k);
  return it == h.fields.end() ? nullptr : &it->second;
}

const std::string& need_field(const Header& h, const char* k) {
  const std::string* v = get_field(h, k);
  if (!v) throw FormatError(fmt::format("{}: NRRD field '{}' is missing", h.file, k));
  return *v;
}

// What the data is and how much of it: type, dimension and sizes.
struct Layout {
  ScalarType type = ScalarType::UInt8;
  std::int64_t dim = 0;
  std::vector<std::string> size_toks;
  std::size_t first = 0;  // the spatial axes start here
  std::int64_t n = 1;     // number of values
  std::int64_t tsize = 0;
  std::int64_t nbytes = 0;
};

// Reads type, dimension and sizes; sets vol.dims.
Layout read_layout(const Header& h, Volume& vol) {
  Layout l;
  const std::string& tname = need_field(h, "type");
  const auto type = parse_scalar_type(tname);
  if (!type) fail(h, "type", fmt::format("'{}' is not a supported scalar type", tname));
  l.type = *type;
  l.dim = parse_int(h, "dimension", need_field(h, "dimension"));
  const std::int64_t dim = l.dim;
  if (dim != 3 && dim != 4) fail(h, "dimension", fmt::format("{}: only 3-D volumes (or 4-D with a first axis of size 1) are supported", dim));
  l.size_toks = split_ws(need_field(h, "sizes"));
  if (static_cast<std::int64_t>(l.size_toks.size()) != dim)
    fail(h, "sizes", fmt::format("{} values for dimension {}", l.size_toks.size(), dim));
  l.first = dim == 4 ? 1 : 0;
  if (dim == 4 && parse_int(h, "sizes", l.size_toks[0]) != 1)
    fail(h, "sizes", fmt::format("4-D data with {} values per sample; only a first axis of size 1 is supported", l.size_toks[0]));
  for (std::size_t a = 0; a < 3; ++a) {
    const std::int64_t s = parse_int(h, "sizes", l.size_toks[l.first + a]);
    if (s <= 0) fail(h, "sizes", fmt::format("size {} on axis {} must be positive", s, a));
    vol.dims[a] = s;
    if (__builtin_mul_overflow(l.n, s, &l.n)) fail(h, "sizes", "the product of the sizes overflows");
  }
  l.tsize = scalar_type_size(l.type);
  if (__builtin_mul_overflow(l.n, l.tsize, &l.nbytes) || l.nbytes > (std::int64_t{1} << 42))
    fail(h, "sizes", "the data would be larger than 4 TiB");
  return l;
}

Encoding read_encoding(const Header& h) {
  const std::string& e = need_field(h, "encoding");
  if (e == "raw") return Encoding::Raw;
  if (e == "gzip" || e == "gz") return Encoding::Gzip;
  if (e == "ascii" || e == "text" || e == "txt") return Encoding::Ascii;
  if (e == "hex") return Encoding::Hex;
  fail(h, "encoding", fmt::format("'{}' is not supported (raw, gzip, ascii, hex)", e));
}

// A missing endian field on multi-byte data is an error for teem; we read it as little-endian,
// the order of every machine that writes such files today.
bool read_big_endian(const Header& h) {
  bool big = false;
  if (const std::string* e = get_field(h, "endian")) {
    if (*e == "big") big = true;
    else if (*e != "little") fail(h, "endian", fmt::format("'{}': expected little or big", *e));
  }
  return big;
}

// "space directions": sets the spacings; returns which axes run backwards. Axis-aligned only.
std::array<bool, 3> read_space_directions(const Header& h, const Layout& l, const std::string& sd, Volume& vol) {
  std::array<bool, 3> flip{false, false, false};
  const auto vecs = parse_vectors(h, "space directions", sd);
  if (static_cast<std::int64_t>(vecs.size()) != l.dim)
    fail(h, "space directions", fmt::format("{} entries for dimension {}", vecs.size(), l.dim));
  if (l.dim == 4 && !vecs[0].empty()) fail(h, "space directions", "the non-spatial first axis must be 'none'");
  for (std::size_t a = 0; a < 3; ++a) {
    const auto& v = vecs[l.first + a];
    if (v.size() != 3) fail(h, "space directions", fmt::format("axis {} needs a 3-vector, found {} components", a, v.size()));
    for (std::size_t c = 0; c < 3; ++c)
      if (c != a && v[c] != 0.0)
        fail(h, "space directions",
             fmt::format("\"{}\" is not axis-aligned (axis {} has a component along world axis {}); only diagonal "
                         "directions are supported", sd, a, c));
    if (!(v[a] != 0.0) || !std::isfinite(v[a])) fail(h, "space directions", fmt::format("axis {} has zero or non-finite length", a));
    vol.spacing[a] = std::abs(v[a]);
    flip[a] = v[a] < 0;
  }
  return flip;
}

void read_spacings(const Header& h, const Layout& l, const std::string& sp, Volume& vol) {
  const auto toks = split_ws(sp);
  if (static_cast<std::int64_t>(toks.size()) != l.dim) fail(h, "spacings", fmt::format("{} values for dimension {}", toks.size(), l.dim));
  for (std::size_t a = 0; a < 3; ++a) {
    const double s = parse_double(h, "spacings", toks[l.first + a]);
    if (std::isnan(s)) continue;  // unknown spacing: keep 1
    if (!(s > 0) || !std::isfinite(s)) fail(h, "spacings", fmt::format("spacing {} on axis {} must be positive", s, a));
    vol.spacing[a] = s;
  }
}

// Geometry: space directions win over spacings; space origin over axis mins. Returns which axes
// run backwards.
std::array<bool, 3> read_geometry(const Header& h, const Layout& l, Volume& vol) {
  std::array<bool, 3> flip{false, false, false};
  if (const std::string* sd = get_field(h, "space directions")) {
    flip = read_space_directions(h, l, *sd, vol);
  } else if (const std::string* sp = get_field(h, "spacings")) {
    read_spacings(h, l, *sp, vol);
  }
  if (const std::string* so = get_field(h, "space origin")) {
    const auto v = parse_vectors(h, "space origin", *so);
    if (v.size() != 1 || v[0].size() != 3) fail(h, "space origin", fmt::format("expected one 3-vector, found \"{}\"", *so));
    vol.origin = {v[0][0], v[0][1], v[0][2]};
  } else if (const std::string* am = get_field(h, "axis mins")) {
    const auto toks = split_ws(*am);
    if (static_cast<std::int64_t>(toks.size()) == l.dim)
      for (std::size_t a = 0; a < 3; ++a) {
        const double m = parse_double(h, "axis mins", toks[l.first + a]);
        if (std::isfinite(m)) vol.origin[a] = m;
      }
  }
  return flip;
}

void read_skips(const Header& h, StreamFormat& sf) {
  if (const std::string* s = get_field(h, "line skip")) {
    sf.line_skip = parse_int(h, "line skip", *s);
    if (sf.line_skip < 0) fail(h, "line skip", "must not be negative");
  }
  if (const std::string* s = get_field(h, "byte skip")) {
    sf.byte_skip = parse_int(h, "byte skip", *s);
    if (sf.byte_skip < -1) fail(h, "byte skip", "must be -1 or non-negative");
    if (sf.byte_skip == -1 && sf.enc != Encoding::Raw) fail(h, "byte skip", "-1 is only allowed with raw encoding");
  }
}

// The detached data files (none: the data is attached) and the values each holds.
struct DataFiles {
  std::vector<std::filesystem::path> files;
  std::int64_t per_file = 0;
};

DataFiles data_files(const Header& h, const std::filesystem::path& path, const Layout& l) {
  DataFiles d;
  std::vector<std::filesystem::path>& files = d.files;
  const std::int64_t dim = l.dim;
  std::int64_t subdim = dim - 1;
  const std::filesystem::path dir = path.parent_path();
  if (const std::string* df = get_field(h, "data file")) {
    const auto toks = split_ws(*df);
    if (toks.empty()) fail(h, "data file", "empty");
    if (toks[0] == "LIST") {
      if (toks.size() > 1) subdim = parse_int(h, "data file", toks[1]);
      for (const auto& name : h.list_files) files.push_back(dir / name);
    } else if (toks.size() >= 4 && toks[0].find('%') != std::string::npos) {
      if (toks.size() > 4) subdim = parse_int(h, "data file", toks[4]);
      for (const auto& name : pattern_files(h, toks)) files.push_back(dir / name);
    } else {
      const std::filesystem::path p = trim(*df);
      files.push_back(p.is_absolute() ? p : dir / p);
      subdim = dim;
    }
  } else {
    if (h.data_offset < 0)
      throw FormatError(fmt::format("{}: NRRD header has neither a 'data file' field nor attached data after a blank line",
                                    h.file));
  }
  if (files.empty() && get_field(h, "data file")) fail(h, "data file", "lists no files");
  if (subdim < 1 || subdim > dim) fail(h, "data file", fmt::format("sub-dimension {} is out of range 1..{}", subdim, dim));
  // Each file holds the product of the first `subdim` axes' sizes.
  d.per_file = l.n;
  if (!files.empty()) {
    d.per_file = 1;
    for (std::int64_t a = 0; a < subdim; ++a) d.per_file *= parse_int(h, "sizes", l.size_toks[static_cast<std::size_t>(a)]);
    if (d.per_file * static_cast<std::int64_t>(files.size()) != l.n)
      fail(h, "data file", fmt::format("{} files of {} values each do not make the {} values of the sizes", files.size(),
                                       d.per_file, l.n));
  }
  return d;
}

// Refuses sizes the data cannot hold before allocating for them (a wrong header must not ask for
// terabytes). The exact checks come while decoding.
void check_room(const Header& h, const std::filesystem::path& path, const DataFiles& d, const Layout& l, Encoding enc) {
  std::uintmax_t avail = 0;
  std::error_code ec;
  if (d.files.empty()) {
    const auto s = std::filesystem::file_size(path, ec);
    if (!ec) avail = s - std::min<std::uintmax_t>(s, static_cast<std::uintmax_t>(h.data_offset));
  } else {
    for (const auto& fp : d.files) {
      const auto s = std::filesystem::file_size(fp, ec);
      if (ec) fail(h, "data file", fmt::format("cannot open data file {}", fp.string()));
      avail += s;
    }
  }
  const double limit = enc == Encoding::Gzip ? 1100.0 * static_cast<double>(avail) + 65536.0
                       : enc == Encoding::Raw ? static_cast<double>(avail)
                                              : static_cast<double>(avail) / 2.0 * static_cast<double>(l.tsize) + 16;
  if (static_cast<double>(l.nbytes) > limit)
    fail(h, "sizes", fmt::format("{} values of {} ({} bytes) cannot fit in {} bytes of {} data: truncated?", l.n,
                                 scalar_type_name(l.type), l.nbytes, avail, enc == Encoding::Gzip ? "gzip" : "file"));
}

// Allocates vol.values and decodes the attached data or each data file into it.
void read_values(const Header& h, const std::filesystem::path& path, const DataFiles& d, const Layout& l,
                 const StreamFormat& sf, Volume& vol) {
  vol.values = detail::make_scalar_array(l.type, static_cast<std::size_t>(l.n));
  std::uint8_t* dst = detail::scalar_bytes(vol.values);
  const std::size_t file_bytes = static_cast<std::size_t>(d.per_file * l.tsize);
  if (d.files.empty()) {
    std::ifstream in(path, std::ios::binary);
    decode_stream(h, h.file, in, h.data_offset, sf, dst, file_bytes, &vol.values, 0, static_cast<std::size_t>(d.per_file));
  } else {
    for (std::size_t i = 0; i < d.files.size(); ++i) {
      std::ifstream in(d.files[i], std::ios::binary);
      if (!in) fail(h, "data file", fmt::format("cannot open data file {}", d.files[i].string()));
      decode_stream(h, d.files[i].string(), in, 0, sf, dst + i * file_bytes, file_bytes, &vol.values, i * file_bytes,
                    static_cast<std::size_t>(d.per_file));
    }
  }
}

// A negative direction walks the axis backwards: the volume stores it forwards from the far end,
// so its origin is the far end's position.
void shift_flipped_origins(Volume& vol, const std::array<bool, 3>& flip) {
  for (std::size_t a = 0; a < 3; ++a)
    if (flip[a]) vol.origin[a] -= static_cast<double>(vol.dims[a] - 1) * vol.spacing[a];
}

void apply_flips(Volume& vol, const std::array<bool, 3>& flip) {
  for (int a = 0; a < 3; ++a)
    if (flip[static_cast<std::size_t>(a)]) std::visit([&](auto& v) { flip_axis(v, vol.dims, a); }, vol.values);
}

// Everything the header says, every rule checked, before any value is read: the whole-file
// reader and the stream share it. `vol` has the final geometry and field name, no values.
struct NrrdPlan {
  Header h;
  Volume vol;
  Layout l;
  StreamFormat sf;
  bool big = false;
  std::array<bool, 3> flip{false, false, false};
  DataFiles d;
};

NrrdPlan plan_nrrd(const std::filesystem::path& path) {
  NrrdPlan p;
  p.h = read_header(path);
  p.l = read_layout(p.h, p.vol);
  p.sf.type = p.l.type;
  p.sf.enc = read_encoding(p.h);
  p.big = read_big_endian(p.h);
  p.flip = read_geometry(p.h, p.l, p.vol);
  read_skips(p.h, p.sf);
  p.d = data_files(p.h, path, p.l);
  check_room(p.h, path, p.d, p.l, p.sf.enc);
  shift_flipped_origins(p.vol, p.flip);
  if (const std::string* c = get_field(p.h, "content")) p.vol.field_name = *c;
  return p;
}

}  // namespace

Volume read_nrrd(const std::filesystem::path& path) {
  NrrdPlan p = plan_nrrd(path);
  read_values(p.h, path, p.d, p.l, p.sf, p.vol);
  if (p.sf.enc != Encoding::Ascii) detail::to_native(p.vol.values, p.big);
  apply_flips(p.vol, p.flip);
  return std::move(p.vol);
}

// ---- streaming ---------------------------------------------------------------------------

namespace {

// Reverses the x and/or y order of one plane of `tsize`-byte values in place.
void flip_plane(std::byte* plane, std::int64_t nx, std::int64_t ny, std::size_t tsize, bool fx, bool fy) {
  const std::size_t row = static_cast<std::size_t>(nx) * tsize;
  if (fy)
    for (std::int64_t j = 0; 2 * j < ny - 1; ++j)
      std::swap_ranges(plane + static_cast<std::size_t>(j) * row, plane + static_cast<std::size_t>(j + 1) * row,
                       plane + static_cast<std::size_t>(ny - 1 - j) * row);
  if (fx)
    for (std::int64_t j = 0; j < ny; ++j) {
      std::byte* r = plane + static_cast<std::size_t>(j) * row;
      for (std::int64_t i = 0; 2 * i < nx - 1; ++i)
        std::swap_ranges(r + static_cast<std::size_t>(i) * tsize, r + static_cast<std::size_t>(i + 1) * tsize,
                         r + static_cast<std::size_t>(nx - 1 - i) * tsize);
    }
}

// The data streams of a NRRD volume, concatenated: the attached data or each data file in turn,
// each holding `seg_bytes` decoded bytes. Raw data is read at offsets; gzip data forward.
class NrrdStream final : public detail::PlaneStream {
 public:
  NrrdStream(const std::filesystem::path& path, NrrdPlan p)
      : PlaneStream(p.h.file, VolumeInfo{p.vol.dims, p.vol.spacing, p.vol.origin, p.l.type, p.vol.field_name}),
        p_(std::move(p)), seg_bytes_(static_cast<std::uint64_t>(p_.d.per_file * p_.l.tsize)) {
    if (p_.d.files.empty()) segs_.push_back(Segment{path, h().data_offset, h().file});
    for (const auto& f : p_.d.files) segs_.push_back(Segment{f, 0, f.string()});
    // Raw data: every file's data start and exact size are checked now, as the whole reader does.
    for (auto& s : segs_) s.begin = data_begin(s);
  }

 private:
  struct Segment {
    std::filesystem::path path;
    std::streamoff begin;  // the header's data offset, then: raw, the data; gzip, the compressed data
    std::string name;      // for messages
  };

  [[nodiscard]] const Header& h() const { return p_.h; }

  std::streamoff data_begin(const Segment& s) const {
    std::ifstream in(s.path, std::ios::binary);
    if (!in) fail(h(), "data file", fmt::format("cannot open data file {}", s.name));
    std::streamoff fsize = 0;
    const std::streamoff pos = skip_lines(h(), s.name, in, s.begin, p_.sf, fsize);
    if (p_.sf.enc != Encoding::Raw) return pos;
    return raw_data_begin(h(), s.name, pos, fsize, p_.sf, static_cast<std::size_t>(seg_bytes_));
  }

  const detail::InputFile& file(std::size_t seg) {
    if (!open_ || open_seg_ != seg) {
      open_ = std::make_shared<detail::InputFile>(segs_[seg].path);
      open_seg_ = seg;
    }
    return *open_;
  }

  void read(std::int64_t k0, std::int64_t k1, std::span<std::byte> dst) override {
    const std::int64_t nz = info_.dims[2];
    const auto pb = static_cast<std::uint64_t>(info_.plane_bytes());
    const bool fz = p_.flip[2];
    // Reversed z: the planes asked for are the file's planes [nz - k1, nz - k0), backwards.
    const std::int64_t f0 = fz ? nz - k1 : k0;
    if (p_.sf.enc == Encoding::Raw) read_raw(static_cast<std::uint64_t>(f0) * pb, dst);
    else read_gzip(static_cast<std::uint64_t>(f0) * pb, dst);
    const std::int64_t n = k1 - k0;
    if (fz)
      for (std::int64_t i = 0; 2 * i < n - 1; ++i)
        std::swap_ranges(dst.data() + i * pb, dst.data() + (i + 1) * pb, dst.data() + (n - 1 - i) * pb);
    const int tsize = scalar_type_size(info_.type);
    detail::to_host(dst, tsize, p_.big);
    if (p_.flip[0] || p_.flip[1])
      for (std::int64_t i = 0; i < n; ++i)
        flip_plane(dst.data() + i * pb, info_.dims[0], info_.dims[1], static_cast<std::size_t>(tsize), p_.flip[0],
                   p_.flip[1]);
  }

  // Decoded bytes [off, off + dst.size()) of the concatenated streams: one pread per file touched.
  void read_raw(std::uint64_t off, std::span<std::byte> dst) {
    std::size_t done = 0;
    while (done < dst.size()) {
      const std::size_t seg = static_cast<std::size_t>((off + done) / seg_bytes_);
      const std::uint64_t in_seg = (off + done) % seg_bytes_;
      const std::size_t m = static_cast<std::size_t>(std::min<std::uint64_t>(dst.size() - done, seg_bytes_ - in_seg));
      file(seg).read_exact(dst.data() + done, m, static_cast<std::uint64_t>(segs_[seg].begin) + in_seg, "NRRD data");
      done += m;
    }
  }

  // Gzip: decodes forward to `off` (dropping what lies before), then into dst.
  void read_gzip(std::uint64_t off, std::span<std::byte> dst) {
    if (off > pos_) advance(nullptr, off - pos_);
    advance(dst.data(), dst.size());
  }

  void advance(std::byte* dst, std::uint64_t n) {
    while (n > 0) {
      const std::size_t seg = static_cast<std::size_t>(pos_ / seg_bytes_);
      if (!gz_ || gz_seg_ != seg) open_gzip(seg);
      const std::uint64_t seg_end = (seg + 1) * seg_bytes_;
      const std::uint64_t m = std::min(n, seg_end - pos_);
      gz_->read(dst, m);
      pos_ += m;
      n -= m;
      if (dst) dst += m;
      if (pos_ == seg_end && !gz_->at_end())
        fail(h(), "sizes", fmt::format("{}: gzip data holds more than the {} bytes the header's sizes need",
                                       segs_[seg].name, seg_bytes_));
    }
  }

  void open_gzip(std::size_t seg) {
    const std::string what = fmt::format("{}: NRRD field 'sizes': {}", h().file, segs_[seg].name);
    (void)file(seg);
    gz_ = std::make_unique<detail::GzipReader>(open_, static_cast<std::uint64_t>(segs_[seg].begin), what);
    gz_seg_ = seg;
    gz_->read(nullptr, static_cast<std::uint64_t>(p_.sf.byte_skip));  // byte skip counts decoded bytes
  }

  NrrdPlan p_;
  std::uint64_t seg_bytes_;
  std::vector<Segment> segs_;
  std::shared_ptr<detail::InputFile> open_;  // the file last read (one open at a time)
  std::size_t open_seg_ = 0;
  std::unique_ptr<detail::GzipReader> gz_;
  std::size_t gz_seg_ = 0;
  std::uint64_t pos_ = 0;  // gzip: decoded bytes consumed so far, over all streams
};

}  // namespace

std::unique_ptr<PlaneSource> detail::open_nrrd_stream(const std::filesystem::path& path) {
  NrrdPlan p = plan_nrrd(path);
  if (p.sf.enc == Encoding::Ascii || p.sf.enc == Encoding::Hex)
    throw NotStreamable(fmt::format("{}: NRRD encoding '{}' cannot be streamed (text must be parsed value by value "
                                    "from the start); read it whole with read_volume, or convert it to raw or gzip "
                                    "encoding", p.h.file, need_field(p.h, "encoding")));
  if (p.sf.enc == Encoding::Gzip && p.flip[2])
    throw NotStreamable(fmt::format("{}: NRRD axis z runs backwards (a negative space direction) in gzip data, which "
                                    "decodes only forward; read it whole with read_volume, or store it raw", p.h.file));
  return std::make_unique<NrrdStream>(path, std::move(p));
}

}  // namespace snapmc::formats
