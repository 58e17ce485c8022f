// .xit isosurface lookup tables (XML layout version 2 of R. Wenger's IJK / ISO3D tools).
//
// What the IJK tools read and write (learned from their reader and writer, ijkMCtable_xitIO /
// iso3D_MCtable_xitIO; no code taken over):
//
//   <?xml version="1.0"?>
//   <isotable>
//   <!-- Isosurface lookup table -->
//   <version> 2.0 </version>
//   <creationDate> 2026-12-14 </creationDate>        strftime "%Y-%m-%d", local time
//   <tableType> ISOSURFACE </tableType>              (IVOL = interval volume: not for us)
//   <dimension> 3  2 </dimension>                    polytope dim, simplex dim (two spaces)
//   <poly>
//   <polyShape> Cube </polyShape>                    Cube | Simplex | Pyramid | SimplexPrism | UndefinedShape
//   <vertices>
//   <numVertices> 8 </numVertices>
//   <c> 0 0 0 </c>                                   one per vertex, integer coordinates
//   </vertices>
//   <edges>
//   <numEdges> 12 </numEdges>
//   <v> 0 1 </v>                                     endpoints
//   </edges>
//   <facets>
//   <numFacets> 6 </numFacets>
//   <f> 4 0 2 4 6 </f>                               vertex count, then the vertices
//   </facets>
//   </poly>
//   <isoVertices>
//   <numVertices> 20 </numVertices>
//   <w> <inV> 0 </inV> </w>                          also <inE> e, <inF> f, <c> point; optional <L> label
//   </isoVertices>
//   <table>
//   <encoding> BASE3 </encoding>                     BINARY | BASE3 | NONSTANDARD
//   <tableProperties>
//   <polyVertexLabelType> NegEqualsPos </polyVertexLabelType>   (NegPos for binary tables)
//   <triangulationType> ... </triangulationType>     these three only when defined
//   <separationType> ... </separationType>
//   <separateOpposite> ... </separateOpposite>       cubes only
//   <isoPolyOrientation> NegativeOrient </isoPolyOrientation>   PositiveOrient | NoOrient
//   </tableProperties>
//   <numEntries> 6561 </numEntries>
//   <s> 2 8 9 10 8 10 11 </s>                        #simplices, then 3 iso-vertex ids each
//   </table>
//   </isotable>
//
// Every value is written as "<tag> value </tag>" (spaces inside), one element per line, no
// attributes. Their reader feeds tags to expat one at a time, skips elements it does not know and
// reads the values after a start tag with operator>>, so extra elements are harmless to it.
// Version 1 files are the same without tableType, polyShape and tableProperties.
//
// Coordinates. The IJK polytope classes store *even* integer coordinates ("vertex coordinates
// must all be even so that midpoints are integers"; the IJK cube is 0/2, the simplex 0/2, the
// pyramid 0/4 with apex 2) and read them with `int >>`: that is exactly snapmc's doubled-integer
// convention, so coordinates are written and read unchanged -- not halved, since 0.5 or 1 would
// not load in the IJK tools. A snapmc cell with an odd coordinate (the catalogue pyramid's apex is
// (1,1,2)) is written doubled, all even, with <snapmcCoordDivisor> 2 </snapmcCoordDivisor> inside
// <vertices>; the IJK tools skip that element and see a scaled copy of the cell (same table), and
// read_xit divides back so the round trip is exact. Reading is lenient: decimal coordinates (not
// IJK, but hand-written files) are parsed exactly and all scaled by the smallest common power of
// ten that makes them integers.
//
// Mapping to tablegen::IsoTable:
//  - labels: BASE3 <-> Ternary, BINARY <-> Binary; numEntries must be 3^n or 2^n.
//  - orientation: <isoPolyOrientation> PositiveOrient <-> TowardPositive, NegativeOrient <->
//    TowardNegative; NoOrient, Undefined or absent read as TowardNegative (the default).
//  - cell name: Cube, Simplex, Pyramid, SimplexPrism <-> cube, tetrahedron, pyramid, wedge;
//    UndefinedShape <-> ""; any other name both ways unchanged.
//  - edges: read as sorted pairs in lexicographic order (the Cell invariant; the IJK cube lists
//    its edges by direction), with <inE> indices renumbered to match.
//  - facets: the IJK writer lists a facet's vertices in increasing order, not as a loop. A facet
//    that is already a counter-clockwise loop seen from outside is kept as it is; otherwise it is
//    reordered into one (exact integer arithmetic), starting at its smallest vertex. Degenerate
//    facets are kept as in the file.
//  - iso-vertices: the file's list, <inV> -> IsoVertex::Vertex, <inE> -> IsoVertex::Edge; <inF>
//    and <c> iso-vertices are rejected. Their labels <L> are ignored.
//  - other table properties are written only when snapmc knows them (polyVertexLabelType,
//    isoPolyOrientation) and ignored on reading.

#include <snapmc/formats/xit.hpp>

#include <algorithm>
#include <array>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <ctime>
#include <fmt/format.h>
#include <fstream>
#include <iterator>
#include <limits>
#include <optional>
#include <ostream>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "detail/atomic_file.hpp"
#include "detail/xml_lite.hpp"

namespace snapmc::formats {

namespace {

using tablegen::IsoTable;
using tablegen::IsoVertex;
using tablegen::Labels;
using tablegen::Orientation;
using XmlDoc = detail::xml::Document;

__extension__ using i128 = __int128;

constexpr std::int64_t kMaxCoord = std::int64_t{1} << 50;  // Cell's bound for exact predicates
constexpr std::size_t kMaxIsoVertices = 256;               // Triangle stores uint8 ids

// ---------------------------------------------------------------------------------------------
// Shape names

struct ShapeName {
  std::string_view ijk;
  std::string_view snapmc;
};
constexpr std::array<ShapeName, 5> kShapes{{{"Cube", "cube"},
                                            {"Simplex", "tetrahedron"},
                                            {"Pyramid", "pyramid"},
                                            {"SimplexPrism", "wedge"},
                                            {"UndefinedShape", ""}}};

std::string shape_to_ijk(const std::string& name) {
  for (const auto& s : kShapes)
    if (s.snapmc == name) return std::string(s.ijk);
  return name;
}

std::string shape_from_ijk(std::string_view s) {
  for (const auto& k : kShapes)
    if (k.ijk == s) return std::string(k.snapmc);
  return std::string(s);
}

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    auto lo = [](char c) { return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c; };
    if (lo(a[i]) != lo(b[i])) return false;
  }
  return true;
}

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

/// Whitespace-separated tokens of a text.
class Tokens {
 public:
  explicit Tokens(std::string_view s) : s_(s) {}
  bool next(std::string_view& tok) {
    while (p_ < s_.size() && is_space(s_[p_])) ++p_;
    if (p_ >= s_.size()) return false;
    const std::size_t b = p_;
    while (p_ < s_.size() && !is_space(s_[p_])) ++p_;
    tok = s_.substr(b, p_ - b);
    return true;
  }

 private:
  std::string_view s_;
  std::size_t p_ = 0;
};

std::optional<std::int64_t> to_int(std::string_view tok) {
  if (!tok.empty() && tok.front() == '+') tok.remove_prefix(1);
  std::int64_t v = 0;
  const auto [p, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), v);
  if (ec != std::errc() || p != tok.data() + tok.size() || tok.empty()) return std::nullopt;
  return v;
}

/// An exact decimal m / 10^d.
struct Decimal {
  std::int64_t mantissa = 0;
  int decimals = 0;
};

std::optional<Decimal> to_decimal(std::string_view tok) {
  bool neg = false;
  if (!tok.empty() && (tok.front() == '+' || tok.front() == '-')) {
    neg = tok.front() == '-';
    tok.remove_prefix(1);
  }
  const std::size_t dot = tok.find('.');
  std::string_view ip = tok.substr(0, dot);
  std::string_view fp = dot == std::string_view::npos ? std::string_view{} : tok.substr(dot + 1);
  if (ip.empty() && fp.empty()) return std::nullopt;
  while (!fp.empty() && fp.back() == '0') fp.remove_suffix(1);  // 1.50 == 1.5
  Decimal d;
  for (std::string_view part : {ip, fp}) {
    for (char c : part) {
      if (c < '0' || c > '9') return std::nullopt;
      if (d.mantissa > (std::numeric_limits<std::int64_t>::max() - 9) / 10) return std::nullopt;
      d.mantissa = d.mantissa * 10 + (c - '0');
    }
  }
  d.decimals = static_cast<int>(fp.size());
  if (neg) d.mantissa = -d.mantissa;
  return d;
}

std::string_view show(std::string_view tok) { return tok.size() > 40 ? tok.substr(0, 40) : tok; }

// ---------------------------------------------------------------------------------------------
// Facet loops

using IPoint = cells::IPoint;
using V3 = std::array<i128, 3>;

V3 sub(const IPoint& a, const IPoint& b) { return {i128{a[0]} - b[0], i128{a[1]} - b[1], i128{a[2]} - b[2]}; }
V3 cross(const V3& a, const V3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
i128 dot(const V3& a, const V3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/// The facet's vertices as a counter-clockwise loop seen from outside the cell, starting at its
/// smallest vertex index; nullopt when that is not well defined (degenerate facet or cell, or
/// coordinates too large for exact 128-bit arithmetic).
std::optional<std::vector<int>> ccw_loop(const std::vector<IPoint>& pts, const std::vector<int>& f) {
  constexpr std::int64_t lim = std::int64_t{1} << 30;
  for (const auto& p : pts)
    for (auto c : p)
      if (c <= -lim || c >= lim) return std::nullopt;
  if (f.size() < 3) return std::nullopt;
  const IPoint& a = pts[static_cast<std::size_t>(f[0])];
  V3 n{0, 0, 0};
  for (std::size_t j = 1; j < f.size() && n == V3{0, 0, 0}; ++j)
    for (std::size_t k = j + 1; k < f.size() && n == V3{0, 0, 0}; ++k)
      n = cross(sub(pts[static_cast<std::size_t>(f[j])], a), sub(pts[static_cast<std::size_t>(f[k])], a));
  if (n == V3{0, 0, 0}) return std::nullopt;
  for (int v : f)
    if (dot(n, sub(pts[static_cast<std::size_t>(v)], a)) != 0) return std::nullopt;
  bool pos = false, neg = false;
  for (const auto& p : pts) {
    const i128 s = dot(n, sub(p, a));
    pos |= s > 0;
    neg |= s < 0;
  }
  if (pos == neg) return std::nullopt;  // flat cell, or the facet is not on the hull
  if (pos) n = {-n[0], -n[1], -n[2]};   // make n point away from the cell

  std::vector<int> loop(f);
  std::iter_swap(loop.begin(), std::min_element(loop.begin(), loop.end()));
  const IPoint& o = pts[static_cast<std::size_t>(loop[0])];
  auto turn = [&](int u, int v) {
    return dot(n, cross(sub(pts[static_cast<std::size_t>(u)], o), sub(pts[static_cast<std::size_t>(v)], o)));
  };
  // Seen from the first vertex of a convex polygon the others span less than a half-turn, so
  // "u before v if (u - o) x (v - o) points outward" orders them counter-clockwise.
  std::sort(loop.begin() + 1, loop.end(), [&](int u, int v) { return turn(u, v) > 0; });
  for (std::size_t i = 1; i + 1 < loop.size(); ++i)
    if (turn(loop[i], loop[i + 1]) <= 0) return std::nullopt;  // collinear vertices
  return loop;
}

bool is_rotation_of(const std::vector<int>& a, const std::vector<int>& b) {
  if (a.size() != b.size()) return false;
  const auto it = std::find(a.begin(), a.end(), b[0]);
  if (it == a.end()) return false;
  const std::size_t s = static_cast<std::size_t>(it - a.begin());
  for (std::size_t i = 0; i < b.size(); ++i)
    if (a[(s + i) % a.size()] != b[i]) return false;
  return true;
}

// ---------------------------------------------------------------------------------------------
// Reader

class Reader {
 public:
  Reader(const XmlDoc& doc, const std::string& source) : doc_(doc), src_(source) {}

  IsoTable read() {
    const int root = doc_.root();
    if (name(root) != "isotable") fail(root, fmt::format("root element is <{}>, expected <isotable>", name(root)));
    read_version(root);
    if (version_ >= 2) read_table_type(root);
    read_dimension(root);

    IsoTable t;
    const int poly = child(root, "poly");
    if (version_ >= 2) {
      t.cell.name = shape_from_ijk(text(child(poly, "polyShape")));
    } else if (const int ps = optional_child(poly, "polyShape"); ps >= 0) {
      t.cell.name = shape_from_ijk(text(ps));
    }
    read_vertices(child(poly, "vertices"), t.cell);
    std::vector<int> edge_map = read_edges(child(poly, "edges"), t.cell);
    read_facets(child(poly, "facets"), t.cell);
    read_iso_vertices(child(root, "isoVertices"), t, edge_map);

    const int table = child(root, "table");
    read_encoding(child(table, "encoding"), t);
    if (version_ >= 2) read_properties(child(table, "tableProperties"), t);
    else if (const int p = optional_child(table, "tableProperties"); p >= 0) read_properties(p, t);
    read_entries(table, t);
    return t;
  }

 private:
  const XmlDoc& doc_;
  const std::string& src_;
  int version_ = 2;

  const detail::xml::Node& node(int n) const { return doc_.node(n); }
  std::string_view name(int n) const { return node(n).name; }
  std::string_view text(int n) const { return trim(node(n).text); }

  std::string path(int n) const {
    std::string p;
    for (int i = n; i >= 0; i = node(i).parent) p.insert(0, fmt::format("/{}", node(i).name));
    return p;
  }

  [[noreturn]] void fail(int n, const std::string& msg) const {
    throw FormatError(fmt::format("{}: line {}: <{}> ({}): {}", src_, doc_.line_of(node(n).offset), name(n),
                                  path(n), msg));
  }

  int optional_child(int parent, std::string_view nm) const {
    int found = -1;
    for (int c = node(parent).first_child; c >= 0; c = node(c).next_sibling) {
      if (name(c) != nm) continue;
      if (found >= 0) fail(c, fmt::format("more than one <{}> in <{}>", nm, name(parent)));
      found = c;
    }
    return found;
  }

  int child(int parent, std::string_view nm) const {
    const int c = optional_child(parent, nm);
    if (c < 0) fail(parent, fmt::format("missing element <{}>", nm));
    return c;
  }

  std::vector<int> children(int parent, std::string_view nm) const {
    std::vector<int> out;
    for (int c = node(parent).first_child; c >= 0; c = node(c).next_sibling)
      if (name(c) == nm) out.push_back(c);
    return out;
  }

  /// The single integer inside element n.
  std::int64_t int_value(int n, std::int64_t lo, std::int64_t hi) const {
    Tokens tk(node(n).text);
    std::string_view tok;
    if (!tk.next(tok)) fail(n, "empty, expected an integer");
    const auto v = to_int(tok);
    if (!v) fail(n, fmt::format("expected an integer, found '{}'", show(tok)));
    std::string_view extra;
    if (tk.next(extra)) fail(n, fmt::format("expected one integer, found also '{}'", show(extra)));
    if (*v < lo || *v > hi) fail(n, fmt::format("{} is out of range [{}, {}]", *v, lo, hi));
    return *v;
  }

  /// Exactly `count` integers in [lo, hi] inside element n; `what` names them in messages.
  void ints(int n, std::size_t count, std::int64_t lo, std::int64_t hi, const char* what,
            std::vector<std::int64_t>& out) const {
    out.clear();
    Tokens tk(node(n).text);
    std::string_view tok;
    while (tk.next(tok)) {
      const auto v = to_int(tok);
      if (!v) fail(n, fmt::format("expected an integer ({}), found '{}'", what, show(tok)));
      if (out.size() == count)
        fail(n, fmt::format("more values than expected: {} {} expected, found also '{}'", count, what, show(tok)));
      if (*v < lo || *v > hi) fail(n, fmt::format("{} {} is out of range [{}, {}]", what, *v, lo, hi));
      out.push_back(*v);
    }
    if (out.size() != count) fail(n, fmt::format("{} {} expected, found {}", count, what, out.size()));
  }

  /// Items `item` of a list element with a count element `count_name`.
  std::vector<int> counted(int list, std::string_view count_name, std::string_view item, std::int64_t max) const {
    const int cnt = child(list, count_name);
    const auto n = int_value(cnt, 0, max);
    std::vector<int> items = children(list, item);
    if (static_cast<std::int64_t>(items.size()) != n)
      fail(items.size() > static_cast<std::size_t>(n) ? items[static_cast<std::size_t>(n)] : list,
           fmt::format("<{}> declares {} <{}> elements, found {}", count_name, n, item, items.size()));
    return items;
  }

  void read_version(int root) {
    const int v = child(root, "version");
    const std::string_view s = text(v);
    const std::string_view major = s.substr(0, s.find('.'));
    if (major == "1") version_ = 1;
    else if (major == "2") version_ = 2;
    else fail(v, fmt::format("unsupported .xit version '{}' (snapmc reads versions 1 and 2)", show(s)));
  }

  void read_table_type(int root) const {
    const int tt = child(root, "tableType");
    const std::string_view s = text(tt);
    if (iequals(s, "IVOL"))
      fail(tt, "interval volume tables (IVOL) are not supported; snapmc reads isosurface tables");
    if (!iequals(s, "ISOSURFACE")) fail(tt, fmt::format("unknown table type '{}', expected ISOSURFACE", show(s)));
  }

  void read_dimension(int root) const {
    const int d = child(root, "dimension");
    std::vector<std::int64_t> v;
    ints(d, 2, 0, 1000, "dimensions", v);
    if (v[0] != 3) fail(d, fmt::format("polytope dimension {}, snapmc reads 3-D tables only", v[0]));
    if (v[1] != 2) fail(d, fmt::format("simplex dimension {}, expected 2 (triangles) for an isosurface table", v[1]));
  }

  void read_vertices(int verts, cells::Cell& cell) const {
    const std::vector<int> cs = counted(verts, "numVertices", "c", 62);
    std::int64_t divisor = 1;
    const int div = optional_child(verts, "snapmcCoordDivisor");
    if (div >= 0) divisor = int_value(div, 1, 1 << 20);

    std::vector<Decimal> raw;
    raw.reserve(cs.size() * 3);
    int max_decimals = 0;
    for (std::size_t i = 0; i < cs.size(); ++i) {
      Tokens tk(node(cs[i]).text);
      std::string_view tok;
      int k = 0;
      while (tk.next(tok)) {
        if (k == 3) fail(cs[i], fmt::format("vertex {}: more than 3 coordinates (found also '{}')", i, show(tok)));
        const auto d = to_decimal(tok);
        if (!d) fail(cs[i], fmt::format("vertex {}: coordinate {} is not a number: '{}'", i, k, show(tok)));
        raw.push_back(*d);
        max_decimals = std::max(max_decimals, d->decimals);
        ++k;
      }
      if (k != 3) fail(cs[i], fmt::format("vertex {}: 3 coordinates expected, found {}", i, k));
    }
    if (max_decimals > 0 && div >= 0)
      fail(div, "a coordinate divisor needs integer coordinates");
    cell.vertices.assign(cs.size(), IPoint{});
    for (std::size_t i = 0; i < raw.size(); ++i) {
      const int el = cs[i / 3];
      i128 v = raw[i].mantissa;
      for (int e = raw[i].decimals; e < max_decimals; ++e) v *= 10;
      if (v % divisor != 0)
        fail(el, fmt::format("vertex {}: coordinate {} is not divisible by <snapmcCoordDivisor> {}", i / 3,
                             raw[i].mantissa, divisor));
      v /= divisor;
      if (v <= -kMaxCoord || v >= kMaxCoord)
        fail(el, fmt::format("vertex {}: coordinate too large (snapmc needs |x| < 2^50 after scaling)", i / 3));
      cell.vertices[i / 3][i % 3] = static_cast<std::int64_t>(v);
    }
  }

  /// Reads the edges sorted; returns file edge index -> Cell edge index.
  std::vector<int> read_edges(int edges, cells::Cell& cell) const {
    const std::int64_t nv = cell.num_vertices();
    const std::vector<int> vs = counted(edges, "numEdges", "v", 100000);
    std::vector<cells::Edge> file(vs.size());
    std::vector<std::int64_t> v;
    for (std::size_t i = 0; i < vs.size(); ++i) {
      ints(vs[i], 2, 0, nv - 1, fmt::format("edge {} endpoint", i).c_str(), v);
      if (v[0] == v[1]) fail(vs[i], fmt::format("edge {} has both endpoints at vertex {}", i, v[0]));
      file[i] = {static_cast<int>(std::min(v[0], v[1])), static_cast<int>(std::max(v[0], v[1]))};
    }
    std::vector<int> order(file.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
    std::stable_sort(order.begin(), order.end(),
                     [&](int a, int b) { return file[static_cast<std::size_t>(a)] < file[static_cast<std::size_t>(b)]; });
    std::vector<int> map(file.size());
    cell.edges.clear();
    for (std::size_t k = 0; k < order.size(); ++k) {
      const auto& e = file[static_cast<std::size_t>(order[k])];
      if (k > 0 && e == cell.edges.back())
        fail(vs[static_cast<std::size_t>(order[k])],
             fmt::format("edge {} repeats edge {} ({} {})", order[k], order[k - 1], e[0], e[1]));
      map[static_cast<std::size_t>(order[k])] = static_cast<int>(k);
      cell.edges.push_back(e);
    }
    return map;
  }

  void read_facets(int facets, cells::Cell& cell) const {
    const std::int64_t nv = cell.num_vertices();
    const std::vector<int> fs = counted(facets, "numFacets", "f", 100000);
    cell.facets.assign(fs.size(), {});
    for (std::size_t i = 0; i < fs.size(); ++i) {
      Tokens tk(node(fs[i]).text);
      std::string_view tok;
      if (!tk.next(tok)) fail(fs[i], fmt::format("facet {} is empty, expected its vertex count", i));
      const auto k = to_int(tok);
      if (!k) fail(fs[i], fmt::format("facet {}: vertex count is not an integer: '{}'", i, show(tok)));
      if (*k < 3 || *k > nv) fail(fs[i], fmt::format("facet {}: vertex count {} out of range [3, {}]", i, *k, nv));
      auto& f = cell.facets[i];
      while (tk.next(tok)) {
        const auto v = to_int(tok);
        if (!v) fail(fs[i], fmt::format("facet {}: vertex is not an integer: '{}'", i, show(tok)));
        if (static_cast<std::int64_t>(f.size()) == *k)
          fail(fs[i], fmt::format("facet {}: more than the {} vertices declared (found also '{}')", i, *k, show(tok)));
        if (*v < 0 || *v >= nv) fail(fs[i], fmt::format("facet {}: vertex index {} out of range [0, {}]", i, *v, nv - 1));
        if (std::find(f.begin(), f.end(), static_cast<int>(*v)) != f.end())
          fail(fs[i], fmt::format("facet {}: vertex {} listed twice", i, *v));
        f.push_back(static_cast<int>(*v));
      }
      if (static_cast<std::int64_t>(f.size()) != *k)
        fail(fs[i], fmt::format("facet {}: {} vertices declared, found {}", i, *k, f.size()));
      if (auto loop = ccw_loop(cell.vertices, f); loop && !is_rotation_of(f, *loop)) f = std::move(*loop);
    }
  }

  void read_iso_vertices(int iso, IsoTable& t, const std::vector<int>& edge_map) const {
    const std::vector<int> ws = counted(iso, "numVertices", "w", static_cast<std::int64_t>(kMaxIsoVertices));
    t.iso_vertices.assign(ws.size(), IsoVertex{});
    for (std::size_t i = 0; i < ws.size(); ++i) {
      int where = -1;
      for (int c = node(ws[i]).first_child; c >= 0; c = node(c).next_sibling) {
        const std::string_view nm = name(c);
        if (nm == "L") continue;
        if (nm == "inF")
          fail(c, fmt::format("iso-vertex {} lies in a facet; snapmc supports iso-vertices <inV> and <inE> only", i));
        if (nm == "c")
          fail(c, fmt::format("iso-vertex {} is a point; snapmc supports iso-vertices <inV> and <inE> only", i));
        if (nm != "inV" && nm != "inE")
          fail(c, fmt::format("iso-vertex {}: unknown element <{}>, expected <inV> or <inE>", i, nm));
        if (where >= 0) fail(c, fmt::format("iso-vertex {} has more than one location", i));
        where = c;
      }
      if (where < 0) fail(ws[i], fmt::format("iso-vertex {} has no <inV> or <inE>", i));
      if (!trim(node(ws[i]).text).empty()) fail(ws[i], fmt::format("iso-vertex {}: unexpected text '{}'", i, show(text(ws[i]))));
      IsoVertex& iv = t.iso_vertices[i];
      if (name(where) == "inV") {
        iv.kind = IsoVertex::Kind::Vertex;
        iv.index = static_cast<int>(int_value(where, 0, t.cell.num_vertices() - 1));
      } else {
        iv.kind = IsoVertex::Kind::Edge;
        const auto e = int_value(where, 0, t.cell.num_edges() - 1);
        iv.index = edge_map[static_cast<std::size_t>(e)];
      }
    }
  }

  void read_encoding(int enc, IsoTable& t) const {
    const std::string_view s = text(enc);
    if (s == "BASE3") t.labels = Labels::Ternary;
    else if (s == "BINARY") t.labels = Labels::Binary;
    else fail(enc, fmt::format("unsupported encoding '{}', expected BASE3 or BINARY", show(s)));
  }

  void read_properties(int props, IsoTable& t) const {
    t.orientation = Orientation::TowardNegative;
    const int o = optional_child(props, "isoPolyOrientation");
    if (o < 0) return;
    const std::string_view s = text(o);
    if (s == "PositiveOrient") t.orientation = Orientation::TowardPositive;
    else if (s == "NegativeOrient" || s == "NoOrient" || s == "Undefined" || s.empty())
      t.orientation = Orientation::TowardNegative;
    else
      fail(o, fmt::format("unknown orientation '{}', expected PositiveOrient, NegativeOrient or NoOrient", show(s)));
  }

  void read_entries(int table, IsoTable& t) const {
    const int ne = child(table, "numEntries");
    const auto declared = int_value(ne, 0, std::numeric_limits<std::uint32_t>::max());
    const int nv = t.cell.num_vertices();
    // 3^n or 2^n, saturated: a table that large could not be in a file anyway.
    std::uint64_t expected = 1;
    for (int i = 0; i < nv && expected <= std::numeric_limits<std::uint32_t>::max(); ++i)
      expected *= t.labels == Labels::Ternary ? 3u : 2u;
    if (static_cast<std::uint64_t>(declared) != expected)
      fail(ne, fmt::format("{} entries declared; a {} table over {} vertices has {}^{} = {}", declared,
                           t.labels == Labels::Ternary ? "BASE3" : "BINARY", nv,
                           t.labels == Labels::Ternary ? 3 : 2, nv, expected));

    // Not reserved from `declared`: a 20-vertex BASE3 header would ask for 3^20 entries.
    const std::vector<int> ss = children(table, "s");
    if (static_cast<std::int64_t>(ss.size()) != declared)
      fail(ss.size() > static_cast<std::size_t>(declared) ? ss[static_cast<std::size_t>(declared)] : table,
           fmt::format("<numEntries> declares {} <s> entries, found {}", declared, ss.size()));

    const auto niso = static_cast<unsigned>(t.iso_vertices.size());
    t.offsets.assign(ss.size() + 1, 0);
    t.triangles.clear();
    for (std::size_t e = 0; e < ss.size(); ++e) {
      const int n = ss[e];
      if (node(n).first_child >= 0) fail(node(n).first_child, fmt::format("entry {}: unexpected element inside <s>", e));
      const std::string_view s = node(n).text;
      const char* p = s.data();
      const char* end = s.data() + s.size();
      auto skip = [&] {
        while (p < end && is_space(*p)) ++p;
      };
      auto bad_token = [&](const char* what) {
        const char* q = p;
        while (q < end && !is_space(*q)) ++q;
        fail(n, fmt::format("entry {}: {} is not a non-negative integer: '{}'", e, what,
                            show(std::string_view(p, static_cast<std::size_t>(q - p)))));
      };
      skip();
      if (p == end) fail(n, fmt::format("entry {}: empty, expected the number of triangles", e));
      unsigned count = 0;
      {
        const auto [q, ec] = std::from_chars(p, end, count);
        if (ec != std::errc() || (q < end && !is_space(*q))) bad_token("number of triangles");
        p = q;
      }
      if (count > 100000) fail(n, fmt::format("entry {}: {} triangles is implausibly many", e, count));
      const std::size_t want = std::size_t{count} * 3;
      const std::size_t base = t.triangles.size();
      t.triangles.resize(base + count);
      std::size_t got = 0;
      for (;;) {
        skip();
        if (p == end) break;
        if (got == want) {
          const char* q = p;
          while (q < end && !is_space(*q)) ++q;
          fail(n, fmt::format("entry {}: {} triangles declared (3*{} = {} iso-vertex ids), found more ('{}')", e,
                              count, count, want, show(std::string_view(p, static_cast<std::size_t>(q - p)))));
        }
        unsigned id = 0;
        const auto [q, ec] = std::from_chars(p, end, id);
        if (ec != std::errc() || (q < end && !is_space(*q))) bad_token("iso-vertex id");
        if (id >= niso)
          fail(n, fmt::format("entry {}: triangle {} uses iso-vertex {}, but there are only {} (0..{})", e, got / 3, id,
                              niso, niso == 0 ? 0 : niso - 1));
        t.triangles[base + got / 3][got % 3] = static_cast<std::uint8_t>(id);
        ++got;
        p = q;
      }
      if (got != want)
        fail(n, fmt::format("entry {}: {} triangles declared (3*{} = {} iso-vertex ids), found {} ids", e, count,
                            count, want, got));
      if (t.triangles.size() > std::numeric_limits<std::uint32_t>::max())
        fail(n, "too many triangles in the table");
      t.offsets[e + 1] = static_cast<std::uint32_t>(t.triangles.size());
    }
  }
};

// ---------------------------------------------------------------------------------------------
// Writer

std::string xml_escape(std::string_view s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '&': out += "&amp;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string today() {
  std::time_t now = std::time(nullptr);
  std::tm tm{};
  localtime_r(&now, &tm);
  char buf[16];
  if (std::strftime(buf, sizeof buf, "%Y-%m-%d", &tm) == 0) return "unknown";
  return buf;
}

[[noreturn]] void bad_table(const std::string& msg) { throw FormatError("write_xit: invalid table: " + msg); }

void check_table(const IsoTable& t) {
  const int nv = t.cell.num_vertices();
  if (nv < 1 || nv > 40) bad_table(fmt::format("cell has {} vertices", nv));
  for (const auto& p : t.cell.vertices)
    for (auto c : p)
      if (c <= -kMaxCoord || c >= kMaxCoord) bad_table("vertex coordinate out of range");
  for (std::size_t i = 0; i < t.cell.edges.size(); ++i) {
    const auto& e = t.cell.edges[i];
    if (e[0] < 0 || e[1] < 0 || e[0] >= nv || e[1] >= nv) bad_table(fmt::format("edge {} has a bad endpoint", i));
  }
  for (std::size_t i = 0; i < t.cell.facets.size(); ++i)
    for (int v : t.cell.facets[i])
      if (v < 0 || v >= nv) bad_table(fmt::format("facet {} has a bad vertex", i));
  if (t.iso_vertices.size() > kMaxIsoVertices) bad_table("more than 256 iso-vertices");
  for (std::size_t i = 0; i < t.iso_vertices.size(); ++i) {
    const auto& iv = t.iso_vertices[i];
    const int lim = iv.kind == IsoVertex::Kind::Vertex ? nv : t.cell.num_edges();
    if (iv.index < 0 || iv.index >= lim) bad_table(fmt::format("iso-vertex {} has index {} out of range", i, iv.index));
  }
  const std::size_t want = tablegen::num_entries(t.labels, nv);
  if (t.num_entries() != want)
    bad_table(fmt::format("{} entries, a {} table over {} vertices has {}", t.num_entries(),
                          t.labels == Labels::Ternary ? "ternary" : "binary", nv, want));
  if (t.offsets.front() != 0 || t.offsets.back() != t.triangles.size()) bad_table("offsets do not span the triangles");
  for (std::size_t e = 0; e + 1 < t.offsets.size(); ++e)
    if (t.offsets[e] > t.offsets[e + 1]) bad_table(fmt::format("offsets decrease at entry {}", e));
  for (const auto& tri : t.triangles)
    for (auto id : tri)
      if (id >= t.iso_vertices.size()) bad_table(fmt::format("a triangle uses iso-vertex {} of {}", id, t.iso_vertices.size()));
}

}  // namespace

void write_xit(std::ostream& out, const IsoTable& t) {
  check_table(t);
  const auto& cell = t.cell;
  // Odd coordinates would be rejected by the IJK tools (even coordinates only): write them
  // doubled and say so in an element those tools skip.
  bool odd = false;
  for (const auto& p : cell.vertices)
    for (auto c : p) odd |= (c % 2) != 0;
  const std::int64_t scale = odd ? 2 : 1;

  fmt::memory_buffer b;
  b.reserve(4096 + t.num_entries() * 12 + t.triangles.size() * 10);
  auto put = [&b](std::string_view s) { b.append(s.data(), s.data() + s.size()); };
  put("<?xml version=\"1.0\"?>\n<isotable>\n<!-- Isosurface lookup table -->\n<version> 2.0 </version>\n");
  fmt::format_to(std::back_inserter(b), "<creationDate> {} </creationDate>\n", today());
  put("<tableType> ISOSURFACE </tableType>\n<dimension> 3  2 </dimension>\n<poly>\n");
  std::string shape = xml_escape(shape_to_ijk(cell.name));
  if (trim(shape).empty()) shape = "UndefinedShape";
  fmt::format_to(std::back_inserter(b), "<polyShape> {} </polyShape>\n<vertices>\n", shape);
  if (odd) fmt::format_to(std::back_inserter(b), "<snapmcCoordDivisor> {} </snapmcCoordDivisor>\n", scale);
  fmt::format_to(std::back_inserter(b), "<numVertices> {} </numVertices>\n", cell.vertices.size());
  for (const auto& p : cell.vertices)
    fmt::format_to(std::back_inserter(b), "<c> {} {} {} </c>\n", p[0] * scale, p[1] * scale, p[2] * scale);
  fmt::format_to(std::back_inserter(b), "</vertices>\n<edges>\n<numEdges> {} </numEdges>\n", cell.edges.size());
  for (const auto& e : cell.edges) fmt::format_to(std::back_inserter(b), "<v> {} {} </v>\n", e[0], e[1]);
  fmt::format_to(std::back_inserter(b), "</edges>\n<facets>\n<numFacets> {} </numFacets>\n", cell.facets.size());
  for (const auto& f : cell.facets) {
    fmt::format_to(std::back_inserter(b), "<f> {} ", f.size());
    for (int v : f) fmt::format_to(std::back_inserter(b), "{} ", v);
    put("</f>\n");
  }
  put("</facets>\n</poly>\n");
  fmt::format_to(std::back_inserter(b), "<isoVertices>\n<numVertices> {} </numVertices>\n", t.iso_vertices.size());
  for (const auto& iv : t.iso_vertices) {
    if (iv.kind == IsoVertex::Kind::Vertex) fmt::format_to(std::back_inserter(b), "<w> <inV> {} </inV> </w>\n", iv.index);
    else fmt::format_to(std::back_inserter(b), "<w> <inE> {} </inE> </w>\n", iv.index);
  }
  put("</isoVertices>\n<table>\n");
  put(t.labels == Labels::Ternary ? "<encoding> BASE3 </encoding>\n" : "<encoding> BINARY </encoding>\n");
  put("<tableProperties>\n");
  put(t.labels == Labels::Ternary ? "<polyVertexLabelType> NegEqualsPos </polyVertexLabelType>\n"
                                  : "<polyVertexLabelType> NegPos </polyVertexLabelType>\n");
  put(t.orientation == Orientation::TowardPositive ? "<isoPolyOrientation> PositiveOrient </isoPolyOrientation>\n"
                                                   : "<isoPolyOrientation> NegativeOrient </isoPolyOrientation>\n");
  put("</tableProperties>\n");
  fmt::format_to(std::back_inserter(b), "<numEntries> {} </numEntries>\n", t.num_entries());
  // The entries are nearly all of the file: plain to_chars into a stack buffer per entry.
  std::vector<char> line;
  for (std::size_t e = 0; e < t.num_entries(); ++e) {
    const auto tris = t.entry(e);
    line.resize(32 + tris.size() * 12);
    char* p = line.data();
    char* const end = line.data() + line.size();
    auto num = [&](std::size_t v) {
      p = std::to_chars(p, end, v).ptr;
      *p++ = ' ';
    };
    std::memcpy(p, "<s> ", 4);
    p += 4;
    num(tris.size());
    for (const auto& tri : tris)
      for (auto id : tri) num(id);
    std::memcpy(p, "</s>\n", 5);
    p += 5;
    b.append(line.data(), p);
  }
  put("</table>\n</isotable>\n");
  out.write(b.data(), static_cast<std::streamsize>(b.size()));
  if (!out) throw FormatError("write_xit: write failed");
}

void write_xit(const std::filesystem::path& path, const IsoTable& table) {
  detail::AtomicFile f(path);
  try {
    write_xit(f.stream(), table);
  } catch (const FormatError& e) {
    throw FormatError(fmt::format("{}: {}", path.string(), e.what()));
  }
  f.commit();
}

IsoTable read_xit(std::istream& in, const std::string& source) {
  // Chunked reads: istreambuf_iterator goes byte by byte and cost more than all the parsing.
  std::string buf;
  if (std::streambuf* sb = in.rdbuf()) {
    // Reserve when the stream knows its size: growing a 0.5 MB string by doubling costs more
    // page faults and copies than the parse.
    const auto here = sb->pubseekoff(0, std::ios::cur, std::ios::in);
    const auto end = sb->pubseekoff(0, std::ios::end, std::ios::in);
    if (here != std::streampos(-1) && end != std::streampos(-1)) {
      if (end > here) buf.reserve(static_cast<std::size_t>(end - here));
      sb->pubseekpos(here, std::ios::in);
    }
    char chunk[1 << 16];
    for (;;) {
      const std::streamsize got = sb->sgetn(chunk, sizeof chunk);
      if (got <= 0) break;
      buf.append(chunk, static_cast<std::size_t>(got));
    }
  }
  if (in.bad()) throw FormatError(fmt::format("{}: read error", source));
  try {
    const detail::xml::Document doc(buf);
    return Reader(doc, source).read();
  } catch (const detail::xml::ParseError& e) {
    // Count lines on the raw text: the document could not be built.
    int line = 1;
    for (std::size_t i = 0; i < e.offset() && i < buf.size(); ++i)
      if (buf[i] == '\n') ++line;
    throw FormatError(fmt::format("{}: line {}: malformed XML: {}", source, line, e.what()));
  }
}

IsoTable read_xit(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FormatError(fmt::format("{}: cannot open for reading", path.string()));
  return read_xit(in, path.string());
}

}  // namespace snapmc::formats
