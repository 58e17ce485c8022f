// Gmsh .msh reader: file format 2.x (2.0-2.2) and 4.1, ASCII and binary.
//
// Sections read: $MeshFormat, $Nodes, $Elements, $NodeData (a point field named by its first
// string tag). Every other section ($PhysicalNames, $Entities, $PartitionedEntities, $Periodic,
// $GhostElements, $ElementData, $InterpolationScheme, ...) is skipped up to its $End line.
//
// Binary files: after the format line comes the integer 1 in the writer's byte order, from which
// the byte order of the file is taken. Format 2 stores tags as 4-byte int; format 4.1 stores
// counts and tags as size_t of the file's data-size (4 or 8 bytes), entity ids and types as int.
// $NodeData node tags are 4-byte int in both versions (that is what Gmsh writes).
//
// Node tags may be sparse and in any order: they are mapped to dense indices in file order.
// Element types become VTK types (tetrahedron 10, hexahedron 12 in snapmc bit order, prism 13,
// pyramid 14, triangle 5, quadrangle 9, line 3, point 1); higher-order volume and surface cells
// keep their corner nodes (Gmsh lists them first) and take the linear type; second-order lines,
// triangles and quadrangles become the matching VTK quadratic types (same node order).
// The Gmsh prism lists its first triangle with the opposite orientation of VTK's wedge; the nodes
// are kept in Gmsh order (same combinatorial cell) and the mesher detects and flips mirrored cells.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include <snapmc/core/vtk_order.hpp>
#include <snapmc/formats/unstructured_io.hpp>

#include "detail/text_scan.hpp"

namespace snapmc::formats {
namespace {

namespace scan = detail::scan;

struct ElementRule {
  int nodes;  // nodes per element in the file
  int keep;   // leading nodes kept
  std::uint8_t vtk;
  bool hex;  // convert Gmsh (= VTK) hexahedron order to bit order
};

std::optional<ElementRule> element_rule(std::int64_t t) {
  using namespace cells;
  const auto r = [](int n, int keep, int vtk, bool hex = false) {
    return ElementRule{n, keep, static_cast<std::uint8_t>(vtk), hex};
  };
  switch (t) {
    case 1: return r(2, 2, kVtkLine);
    case 2: return r(3, 3, kVtkTriangle);
    case 3: return r(4, 4, kVtkQuad);
    case 4: return r(4, 4, kVtkTetra);
    case 5: return r(8, 8, kVtkHexahedron, true);
    case 6: return r(6, 6, kVtkWedge);
    case 7: return r(5, 5, kVtkPyramid);
    case 8: return r(3, 3, kVtkQuadraticEdge);
    case 9: return r(6, 6, kVtkQuadraticTriangle);
    case 10: return r(9, 9, kVtkBiquadraticQuad);
    case 11: return r(10, 4, kVtkTetra);
    case 12: return r(27, 8, kVtkHexahedron, true);
    case 13: return r(18, 6, kVtkWedge);
    case 14: return r(14, 5, kVtkPyramid);
    case 15: return r(1, 1, kVtkVertex);
    case 16: return r(8, 8, kVtkQuadraticQuad);
    case 17: return r(20, 8, kVtkHexahedron, true);
    case 18: return r(15, 6, kVtkWedge);
    case 19: return r(13, 5, kVtkPyramid);
    case 20: return r(9, 3, kVtkTriangle);
    case 21: return r(10, 3, kVtkTriangle);
    case 22: return r(12, 3, kVtkTriangle);
    case 23: return r(15, 3, kVtkTriangle);
    case 24: return r(15, 3, kVtkTriangle);
    case 25: return r(21, 3, kVtkTriangle);
    case 26: return r(4, 2, kVtkLine);
    case 27: return r(5, 2, kVtkLine);
    case 28: return r(6, 2, kVtkLine);
    case 29: return r(20, 4, kVtkTetra);
    case 30: return r(35, 4, kVtkTetra);
    case 31: return r(56, 4, kVtkTetra);
    case 36: return r(16, 4, kVtkQuad);
    case 37: return r(25, 4, kVtkQuad);
    case 38: return r(36, 4, kVtkQuad);
    case 90: return r(40, 6, kVtkWedge);
    case 91: return r(75, 6, kVtkWedge);
    case 92: return r(64, 8, kVtkHexahedron, true);
    case 93: return r(125, 8, kVtkHexahedron, true);
    case 118: return r(30, 5, kVtkPyramid);
    case 119: return r(55, 5, kVtkPyramid);
    default: return std::nullopt;
  }
}

class GmshReader {
 public:
  explicit GmshReader(const std::filesystem::path& path)
      : path_(path.string()), data_(scan::read_file(path)), c_(data_) {}

  UnstructuredGrid read() {
    bool have_format = false;
    bool have_nodes = false;
    bool have_elements = false;
    while (true) {
      c_.skip_space();
      if (c_.at_end()) break;
      const char* at = c_.pos();
      const std::string_view tok = c_.token();
      if (tok.size() < 2 || tok.front() != '$') {
        section_ = "file";
        fail_at(at, fmt::format("expected a section such as $Nodes, found {}", scan::show(tok)));
      }
      const std::string name(tok.substr(1));
      section_ = "$" + name;
      section_at_ = at;
      if (name == "MeshFormat") {
        mesh_format();
        have_format = true;
      } else if (name == "NOD" || name == "ELM") {
        fail_at(at, "Gmsh file format 1 is not supported; save the mesh as format 2.2 or 4.1");
      } else if (!have_format) {
        fail_at(at, "the file must start with $MeshFormat");
      } else if (name == "Nodes") {
        if (have_nodes) fail_at(at, "second $Nodes section");
        if (v4_) nodes41(); else nodes2();
        build_tag_map();
        have_nodes = true;
      } else if (name == "Elements") {
        if (!have_nodes) fail_at(at, "$Elements before $Nodes");
        if (have_elements) fail_at(at, "second $Elements section");
        if (v4_) elements41(); else elements2();
        have_elements = true;
      } else if (name == "NodeData") {
        if (!have_nodes) fail_at(at, "$NodeData before $Nodes");
        node_data();
      } else {
        skip_section(name, at);
        if (name == "ElementData" || name == "ElementNodeData") grid_.other_arrays.push_back("$" + name);
        continue;
      }
      expect_end(name);
    }
    section_ = "file";
    if (!have_format) fail_at(c_.pos(), "no $MeshFormat section (not a Gmsh .msh file?)");
    if (!have_nodes) fail_at(c_.pos(), "missing $Nodes section");
    if (!have_elements) fail_at(c_.pos(), "missing $Elements section");
    grid_.offsets.push_back(0);
    for (std::size_t i = 0; i < cell_sizes_.size(); ++i)
      grid_.offsets.push_back(grid_.offsets.back() + cell_sizes_[i]);
    return std::move(grid_);
  }

 private:
  [[noreturn]] void fail_at(const char* where, const std::string& what) const {
    throw FormatError(fmt::format("{}: {} (line {}): {}", path_, section_, c_.line_of(where), what));
  }
  [[noreturn]] void fail(const std::string& what) const { fail_at(c_.pos(), what); }
  // Binary payload errors are reported at the section's header line.
  [[noreturn]] void fail_binary(const std::string& what) const {
    fail_at(section_at_, fmt::format("{} (byte offset {})", what, c_.offset()));
  }

  void expect_end(const std::string& name) {
    c_.skip_space();
    const char* at = c_.pos();
    const std::string_view tok = c_.token();
    if (tok != "$End" + name)
      fail_at(at, fmt::format("expected $End{}, found {} (wrong counts in the section?)", name, scan::show(tok)));
  }

  void skip_section(const std::string& name, const char* at) {
    const std::string end = "$End" + name;
    const std::string_view rest(c_.pos(), c_.remaining());
    std::size_t p = 0;
    while (true) {
      p = rest.find(end, p);
      if (p == std::string_view::npos) fail_at(at, fmt::format("section ${} has no {}", name, end));
      const bool starts_line = p == 0 || rest[p - 1] == '\n' || rest[p - 1] == '\r';
      const bool ends_token = p + end.size() == rest.size() || scan::is_space(rest[p + end.size()]);
      if (starts_line && ends_token) break;
      p += end.size();
    }
    c_.seek(c_.pos() + p + end.size());
  }

  // ---- ASCII items ----------------------------------------------------------------------------
  // The description is formatted only on failure: these run once per number.
  template <class T, class... A>
  T ascii(fmt::format_string<A...> what, A&&... args) {
    T v{};
    if (!c_.number(v))
      fail(fmt::format("expected {}, found {}", fmt::format(what, std::forward<A>(args)...),
                       scan::show(c_.peek_token())));
    return v;
  }
  template <class... A>
  std::int64_t count(fmt::format_string<A...> what, A&&... args) {
    const auto v = ascii<std::int64_t>("{}", fmt::format(what, std::forward<A>(args)...));
    if (v < 0) fail(fmt::format("{} is negative ({})", fmt::format(what, std::forward<A>(args)...), v));
    return v;
  }

  // ---- binary items ---------------------------------------------------------------------------
  const char* take(std::size_t n, std::string_view what) {
    const char* p = c_.bytes(n);
    if (p == nullptr)
      fail_binary(fmt::format("file ends inside {}: {} bytes needed, {} remain (truncated file or wrong count)",
                              what, n, c_.remaining()));
    return p;
  }
  std::int32_t bin_int(const char* p) const { return scan::load<std::int32_t>(p, big_); }
  double bin_double(const char* p) const { return scan::load<double>(p, big_); }
  std::uint64_t bin_size(const char* p) const {
    return size_bytes_ == 8 ? scan::load<std::uint64_t>(p, big_) : scan::load<std::uint32_t>(p, big_);
  }
  std::uint64_t read_size(std::string_view what) { return bin_size(take(size_bytes_, what)); }
  std::int32_t read_int(std::string_view what) { return bin_int(take(4, what)); }

  /// A count announced in the file must fit in the bytes left (guards allocations).
  void check_room(std::uint64_t n, std::size_t min_bytes_each, std::string_view what) {
    if (n > c_.remaining() / min_bytes_each + 1)
      fail(fmt::format("{} {} announced but only {} bytes remain (truncated file or wrong count)", n, what,
                       c_.remaining()));
  }

  // ---- sections -------------------------------------------------------------------------------
  void mesh_format() {
    const char* at = c_.pos();
    const std::string_view ver = c_.token();
    double v = 0;
    if (!scan::parse_number(ver, v)) fail_at(at, fmt::format("expected a version number, found {}", scan::show(ver)));
    if (v >= 2.0 && v < 3.0) {
      v4_ = false;
    } else if (std::abs(v - 4.1) < 1e-9) {
      v4_ = true;
    } else {
      fail_at(at, fmt::format("file format version {} is not supported (2.0-2.2 and 4.1 are)", ver));
    }
    const auto file_type = ascii<int>("the file type (0 ASCII, 1 binary)");
    if (file_type != 0 && file_type != 1) fail(fmt::format("file type {} (expected 0 or 1)", file_type));
    binary_ = file_type == 1;
    const char* ds_at = c_.pos();
    const auto ds = ascii<int>("the data size");
    if (binary_) {
      if (v4_ ? (ds != 4 && ds != 8) : ds != 8)
        fail_at(ds_at, fmt::format("binary data size {} is not supported ({})", ds, v4_ ? "4 or 8" : "8"));
      size_bytes_ = static_cast<std::size_t>(ds);
      c_.skip_line();
      const char* p = c_.bytes(4);
      if (p == nullptr) fail("file ends before the binary endianness check");
      if (scan::load<std::int32_t>(p, false) == 1) {
        big_ = false;
      } else if (scan::load<std::int32_t>(p, true) == 1) {
        big_ = true;
      } else {
        fail_at(p, "binary endianness check: expected the integer 1 after the format line");
      }
    }
  }

  // Adds a node (file tag, position) in file order.
  void add_node(std::uint64_t tag, double x, double y, double z) {
    tags_.push_back(tag);
    grid_.points.push_back({x, y, z});
  }

  void nodes2() {
    const auto n = static_cast<std::uint64_t>(count("the number of nodes"));
    check_room(n, binary_ ? 28 : 8, "nodes");
    tags_.reserve(n);
    grid_.points.reserve(n);
    if (binary_) {
      c_.skip_line();
      const char* p = take(n * 28, "the node records");
      for (std::uint64_t i = 0; i < n; ++i, p += 28) {
        const std::int32_t tag = bin_int(p);
        if (tag < 0) fail_binary(fmt::format("node {} has negative tag {}", i + 1, tag));
        add_node(static_cast<std::uint64_t>(tag), bin_double(p + 4), bin_double(p + 12), bin_double(p + 20));
      }
      return;
    }
    for (std::uint64_t i = 0; i < n; ++i) {
      const auto tag = ascii<std::uint64_t>("node {} of {}: a node tag", i + 1, n);
      const double x = ascii<double>("node {} (tag {}): x", i + 1, tag);
      const double y = ascii<double>("node {} (tag {}): y", i + 1, tag);
      const double z = ascii<double>("node {} (tag {}): z", i + 1, tag);
      add_node(tag, x, y, z);
    }
  }

  void nodes41() {
    std::uint64_t blocks = 0;
    std::uint64_t total = 0;
    if (binary_) {
      c_.skip_line();
      blocks = read_size("the $Nodes header");
      total = read_size("the $Nodes header");
      (void)read_size("the $Nodes header");
      (void)read_size("the $Nodes header");
    } else {
      blocks = static_cast<std::uint64_t>(count("the number of node blocks"));
      total = static_cast<std::uint64_t>(count("the number of nodes"));
      (void)count("the minimum node tag");
      (void)count("the maximum node tag");
    }
    check_room(total, binary_ ? 32 : 8, "nodes");
    check_room(blocks, binary_ ? 20 : 8, "node blocks");
    tags_.reserve(total);
    grid_.points.reserve(total);
    for (std::uint64_t b = 0; b < blocks; ++b) {
      int dim = 0;
      int parametric = 0;
      std::uint64_t n = 0;
      const char* block_at = c_.pos();
      if (binary_) {
        dim = read_int("a node block header");
        (void)read_int("a node block header");
        parametric = read_int("a node block header");
        n = read_size("a node block header");
      } else {
        dim = ascii<int>("node block {}: the entity dimension", b + 1);
        (void)ascii<int>("node block {}: the entity tag", b + 1);
        parametric = ascii<int>("node block {}: the parametric flag", b + 1);
        n = static_cast<std::uint64_t>(count("node block {}: the number of nodes", b + 1));
      }
      if (dim < 0 || dim > 3) fail_at(block_at, fmt::format("node block {}: entity dimension {}", b + 1, dim));
      if (parametric != 0 && parametric != 1)
        fail_at(block_at, fmt::format("node block {}: parametric flag {} (expected 0 or 1)", b + 1, parametric));
      if (n > total - tags_.size())
        fail_at(block_at, fmt::format("node block {} has {} nodes, more than the {} announced in total", b + 1, n,
                                      total));
      const std::size_t extra = parametric != 0 ? static_cast<std::size_t>(dim) : 0;
      const std::size_t first = tags_.size();
      if (binary_) {
        const char* p = take(n * size_bytes_, "the node tags");
        for (std::uint64_t i = 0; i < n; ++i) tags_.push_back(bin_size(p + i * size_bytes_));
        const std::size_t stride = 8 * (3 + extra);
        const char* q = take(n * stride, "the node coordinates");
        for (std::uint64_t i = 0; i < n; ++i, q += stride)
          grid_.points.push_back({bin_double(q), bin_double(q + 8), bin_double(q + 16)});
      } else {
        for (std::uint64_t i = 0; i < n; ++i)
          tags_.push_back(ascii<std::uint64_t>("node block {}: node tag {} of {}", b + 1, i + 1, n));
        for (std::uint64_t i = 0; i < n; ++i) {
          const std::uint64_t tag = tags_[first + i];
          std::array<double, 3> x{};
          for (int k = 0; k < 3; ++k) x[k] = ascii<double>("node tag {}: coordinate {}", tag, "xyz"[k]);
          for (std::size_t k = 0; k < extra; ++k)
            (void)ascii<double>("node tag {}: parametric coordinate {}", tag, k + 1);
          grid_.points.push_back(x);
        }
      }
    }
    if (tags_.size() != total)
      fail(fmt::format("the node blocks hold {} nodes but the header announces {}", tags_.size(), total));
  }

  void build_tag_map() {
    if (tags_.empty()) return;
    std::uint64_t lo = tags_[0];
    std::uint64_t hi = tags_[0];
    for (const auto t : tags_) {
      lo = std::min(lo, t);
      hi = std::max(hi, t);
    }
    tag_lo_ = lo;
    // Dense lookup when the tags are not too sparse (the usual case), a hash map otherwise.
    if (hi - lo < 4 * static_cast<std::uint64_t>(tags_.size()) + 1024) {
      dense_.assign(hi - lo + 1, -1);
      for (std::size_t i = 0; i < tags_.size(); ++i) {
        auto& slot = dense_[tags_[i] - lo];
        if (slot >= 0) fail_at(section_at_, fmt::format("node tag {} appears twice", tags_[i]));
        slot = static_cast<std::int64_t>(i);
      }
    } else {
      use_hash_ = true;
      sparse_.reserve(tags_.size());
      for (std::size_t i = 0; i < tags_.size(); ++i)
        if (!sparse_.emplace(tags_[i], static_cast<std::int64_t>(i)).second)
          fail_at(section_at_, fmt::format("node tag {} appears twice", tags_[i]));
    }
  }

  /// Dense index of a node tag, or -1.
  std::int64_t node_index(std::uint64_t tag) const {
    if (use_hash_) {
      const auto it = sparse_.find(tag);
      return it == sparse_.end() ? -1 : it->second;
    }
    if (tag < tag_lo_ || tag - tag_lo_ >= dense_.size()) return -1;
    return dense_[tag - tag_lo_];
  }

  /// Appends one element given its file node tags.
  void add_element(const ElementRule& rule, std::uint64_t elem_tag, const std::uint64_t* node_tags,
                   const char* where) {
    std::int64_t ids[125];
    for (int k = 0; k < rule.keep; ++k) {
      ids[k] = node_index(node_tags[k]);
      if (ids[k] < 0)
        fail_at(where, fmt::format("element {} refers to node tag {}, which is not in $Nodes", elem_tag, node_tags[k]));
    }
    // Higher-order nodes are dropped, but they must still exist.
    for (int k = rule.keep; k < rule.nodes; ++k)
      if (node_index(node_tags[k]) < 0)
        fail_at(where, fmt::format("element {} refers to node tag {}, which is not in $Nodes", elem_tag, node_tags[k]));
    if (rule.hex) {
      for (int k = 0; k < 8; ++k) grid_.connectivity.push_back(ids[cells::kHexFromVtk[static_cast<std::size_t>(k)]]);
    } else {
      grid_.connectivity.insert(grid_.connectivity.end(), ids, ids + rule.keep);
    }
    grid_.cell_types.push_back(rule.vtk);
    cell_sizes_.push_back(rule.keep);
  }

  ElementRule rule_for(std::int64_t type, const char* where, std::uint64_t elem) {
    const auto rule = element_rule(type);
    if (!rule) fail_at(where, fmt::format("element {}: unsupported Gmsh element type {}", elem, type));
    return *rule;
  }

  void elements2() {
    const auto n = static_cast<std::uint64_t>(count("the number of elements"));
    check_room(n, binary_ ? 12 : 6, "elements");
    grid_.cell_types.reserve(n);
    std::uint64_t node_tags[125];
    if (binary_) {
      c_.skip_line();
      std::uint64_t done = 0;
      while (done < n) {
        const char* at = c_.pos();
        const char* h = take(12, "an element block header");
        const std::int32_t type = bin_int(h);
        const std::int32_t follow = bin_int(h + 4);
        const std::int32_t ntags = bin_int(h + 8);
        const ElementRule rule = rule_for(type, section_at_, done + 1);
        if (follow < 0 || static_cast<std::uint64_t>(follow) > n - done)
          fail_binary(fmt::format("element block at byte {} has {} elements, more than the {} left of {}",
                                  at - c_.begin(), follow, n - done, n));
        if (ntags < 0 || ntags > 1000) fail_binary(fmt::format("element block with {} tags", ntags));
        const std::size_t rec = 4 * static_cast<std::size_t>(1 + ntags + rule.nodes);
        const char* p = take(rec * static_cast<std::size_t>(follow), "the element records");
        for (std::int32_t e = 0; e < follow; ++e, p += rec) {
          const auto tag = static_cast<std::uint64_t>(bin_int(p));
          const char* q = p + 4 * static_cast<std::size_t>(1 + ntags);
          for (int k = 0; k < rule.nodes; ++k) node_tags[k] = static_cast<std::uint32_t>(bin_int(q + 4 * k));
          add_element(rule, tag, node_tags, section_at_);
        }
        done += static_cast<std::uint64_t>(follow);
      }
      return;
    }
    for (std::uint64_t i = 0; i < n; ++i) {
      const char* at = c_.pos();
      const auto tag = ascii<std::uint64_t>("element {} of {}: an element tag", i + 1, n);
      const auto type = ascii<std::int64_t>("element {}: the element type", tag);
      const ElementRule rule = rule_for(type, at, tag);
      const auto ntags = ascii<std::int64_t>("element {}: the number of tags", tag);
      if (ntags < 0 || ntags > 1000) fail_at(at, fmt::format("element {}: {} tags", tag, ntags));
      for (std::int64_t k = 0; k < ntags; ++k) (void)ascii<std::int64_t>("element {}: tag {}", tag, k + 1);
      for (int k = 0; k < rule.nodes; ++k)
        node_tags[k] = ascii<std::uint64_t>("element {} (type {}): node {} of {}", tag, type, k + 1, rule.nodes);
      add_element(rule, tag, node_tags, at);
    }
  }

  void elements41() {
    std::uint64_t blocks = 0;
    std::uint64_t total = 0;
    if (binary_) {
      c_.skip_line();
      blocks = read_size("the $Elements header");
      total = read_size("the $Elements header");
      (void)read_size("the $Elements header");
      (void)read_size("the $Elements header");
    } else {
      blocks = static_cast<std::uint64_t>(count("the number of element blocks"));
      total = static_cast<std::uint64_t>(count("the number of elements"));
      (void)count("the minimum element tag");
      (void)count("the maximum element tag");
    }
    check_room(total, binary_ ? 16 : 4, "elements");
    check_room(blocks, binary_ ? 20 : 8, "element blocks");
    grid_.cell_types.reserve(total);
    std::uint64_t node_tags[125];
    std::uint64_t done = 0;
    for (std::uint64_t b = 0; b < blocks; ++b) {
      const char* block_at = c_.pos();
      std::int64_t type = 0;
      std::uint64_t n = 0;
      if (binary_) {
        (void)read_int("an element block header");
        (void)read_int("an element block header");
        type = read_int("an element block header");
        n = read_size("an element block header");
      } else {
        (void)ascii<int>("element block {}: the entity dimension", b + 1);
        (void)ascii<int>("element block {}: the entity tag", b + 1);
        type = ascii<std::int64_t>("element block {}: the element type", b + 1);
        n = static_cast<std::uint64_t>(count("element block {}: the number of elements", b + 1));
      }
      const auto rule = element_rule(type);
      if (!rule) fail_at(binary_ ? section_at_ : block_at, fmt::format("element block {}: unsupported Gmsh element type {}", b + 1, type));
      if (n > total - done)
        fail_at(binary_ ? section_at_ : block_at,
                fmt::format("element block {} has {} elements, more than the {} announced in total", b + 1, n, total));
      if (binary_) {
        const std::size_t rec = size_bytes_ * static_cast<std::size_t>(1 + rule->nodes);
        check_room(n, rec, "elements");
        const char* p = take(rec * n, "the element records");
        for (std::uint64_t e = 0; e < n; ++e, p += rec) {
          const std::uint64_t tag = bin_size(p);
          for (int k = 0; k < rule->nodes; ++k) node_tags[k] = bin_size(p + size_bytes_ * static_cast<std::size_t>(1 + k));
          add_element(*rule, tag, node_tags, section_at_);
        }
      } else {
        for (std::uint64_t e = 0; e < n; ++e) {
          const char* at = c_.pos();
          const auto tag = ascii<std::uint64_t>("element block {}: element {} of {}: an element tag", b + 1, e + 1, n);
          for (int k = 0; k < rule->nodes; ++k)
            node_tags[k] =
                ascii<std::uint64_t>("element {} (type {}): node {} of {}", tag, type, k + 1, rule->nodes);
          add_element(*rule, tag, node_tags, at);
        }
      }
      done += n;
    }
    if (done != total) fail(fmt::format("the element blocks hold {} elements but the header announces {}", done, total));
  }

  std::string string_tag() {
    c_.skip_space();
    if (!c_.at_end() && *c_.pos() == '"') {
      const char* s = c_.pos() + 1;
      const char* p = s;
      const char* end = c_.begin() + data_.size();
      while (p < end && *p != '"' && *p != '\n') ++p;
      if (p >= end || *p != '"') fail("unterminated string tag");
      c_.seek(p + 1);
      return std::string(s, p);
    }
    return std::string(c_.token());
  }

  void node_data() {
    const auto nstr = count("the number of string tags");
    if (nstr > 100) fail(fmt::format("{} string tags", nstr));
    std::string name;
    for (std::int64_t i = 0; i < nstr; ++i) {
      std::string s = string_tag();
      if (i == 0) name = std::move(s);
    }
    if (name.empty()) name = fmt::format("NodeData{}", node_data_count_);
    ++node_data_count_;
    const auto nreal = count("the number of real tags");
    if (nreal > 100) fail(fmt::format("{} real tags", nreal));
    for (std::int64_t i = 0; i < nreal; ++i) (void)ascii<double>("a real tag");
    const auto nint = count("the number of integer tags");
    if (nint < 3 || nint > 100) fail(fmt::format("{} integer tags (expected time step, components, nodes)", nint));
    std::int64_t itags[4] = {0, 0, 0, 0};
    for (std::int64_t i = 0; i < nint; ++i) {
      const auto v = ascii<std::int64_t>("an integer tag");
      if (i < 4) itags[i] = v;
    }
    const std::int64_t step = itags[0];
    const std::int64_t ncomp = itags[1];
    const std::int64_t nnodes = itags[2];
    if (ncomp < 1 || ncomp > 9) fail(fmt::format("field '{}': {} components (expected 1 to 9)", name, ncomp));
    if (nnodes < 0) fail(fmt::format("field '{}': negative node count", name));
    const std::size_t nc = static_cast<std::size_t>(ncomp);
    check_room(static_cast<std::uint64_t>(nnodes), binary_ ? 4 + 8 * nc : 2 * (1 + nc), "node values");

    // Several $NodeData with one name and time step (partitioned files) fill one field; later
    // time steps of a name already read are skipped.
    PointField* field = nullptr;
    bool ignore = false;
    for (std::size_t i = 0; i < field_steps_.size(); ++i) {
      if (grid_.point_fields[i].name != name) continue;
      if (field_steps_[i] == step && grid_.point_fields[i].components == static_cast<int>(ncomp)) {
        field = &grid_.point_fields[i];
      } else {
        ignore = true;
      }
    }
    std::vector<double> scratch;
    if (field == nullptr && !ignore) {
      PointField f;
      f.name = name;
      f.components = static_cast<int>(ncomp);
      f.values.assign(grid_.points.size() * nc, std::numeric_limits<double>::quiet_NaN());
      grid_.point_fields.push_back(std::move(f));
      field_steps_.push_back(step);
      field = &grid_.point_fields.back();
    }
    const auto store = [&](std::uint64_t tag, std::size_t k, double v, const char* where) {
      const std::int64_t idx = node_index(tag);
      if (idx < 0) fail_at(where, fmt::format("field '{}': node tag {} is not in $Nodes", name, tag));
      if (field != nullptr) field->values[static_cast<std::size_t>(idx) * nc + k] = v;
    };
    if (binary_) {
      c_.skip_line();
      const std::size_t rec = 4 + 8 * nc;
      const char* p = take(rec * static_cast<std::size_t>(nnodes), "the node values");
      for (std::int64_t i = 0; i < nnodes; ++i, p += rec) {
        const std::int32_t tag = bin_int(p);
        if (tag < 0) fail_binary(fmt::format("field '{}': negative node tag {}", name, tag));
        for (std::size_t k = 0; k < nc; ++k) store(static_cast<std::uint64_t>(tag), k, bin_double(p + 4 + 8 * k), section_at_);
      }
      return;
    }
    for (std::int64_t i = 0; i < nnodes; ++i) {
      const char* at = c_.pos();
      const auto tag = ascii<std::uint64_t>("field '{}': value {} of {}: a node tag", name, i + 1, nnodes);
      for (std::size_t k = 0; k < nc; ++k)
        store(tag, k, ascii<double>("field '{}': node tag {}: component {}", name, tag, k + 1), at);
    }
  }

  std::string path_;
  std::string data_;
  scan::Cursor c_;
  std::string section_ = "file";
  const char* section_at_ = nullptr;
  bool v4_ = false;
  bool binary_ = false;
  bool big_ = false;
  std::size_t size_bytes_ = 8;

  UnstructuredGrid grid_;
  std::vector<std::int64_t> cell_sizes_;
  std::vector<std::uint64_t> tags_;  // file tag per dense node index
  std::uint64_t tag_lo_ = 0;
  std::vector<std::int64_t> dense_;
  std::unordered_map<std::uint64_t, std::int64_t> sparse_;
  bool use_hash_ = false;
  std::vector<std::int64_t> field_steps_;  // time step per point field
  int node_data_count_ = 0;
};

}  // namespace

UnstructuredGrid read_gmsh(const std::filesystem::path& path) { return GmshReader(path).read(); }

}  // namespace snapmc::formats
