#include "detail/grid_table.hpp"

#include <mutex>
#include <stdexcept>
#include <string>

namespace snapmc::mesher::detail {
namespace {

[[noreturn]] void fail(const std::string& what) { throw std::invalid_argument("grid mesher table: " + what); }

void check_cube(const cells::Cell& cell) {
  if (cell.num_vertices() != 8 || cell.num_edges() != 12)
    fail("expected a cube cell (8 vertices, 12 edges), got '" + cell.name + "' with " +
         std::to_string(cell.num_vertices()) + " vertices and " + std::to_string(cell.num_edges()) + " edges");
  const auto& v = cell.vertices;
  const std::int64_t s = v[1][0] - v[0][0];
  if (s <= 0) fail("cube vertex 1 must be the +x neighbour of vertex 0 (bit order)");
  for (int i = 0; i < 8; ++i)
    for (int d = 0; d < 3; ++d)
      if (v[i][d] - v[0][d] != s * ((i >> d) & 1))
        fail("cube vertices are not in bit order (vertex i at (i&1, i>>1&1, i>>2&1)), vertex " + std::to_string(i));
  for (const auto& e : cell.edges) {
    const int x = e[0] ^ e[1];
    if (x != 1 && x != 2 && x != 4) fail("cube edge (" + std::to_string(e[0]) + "," + std::to_string(e[1]) + ") is not an edge of the bit-order cube");
  }
}

int axis_of(int bit) { return bit == 1 ? 0 : bit == 2 ? 1 : 2; }

}  // namespace

CubeFlatTable make_flat_table(const tablegen::IsoTable& table) {
  check_cube(table.cell);
  CubeFlatTable ft;
  ft.ternary = table.labels == tablegen::Labels::Ternary;
  ft.toward_negative = table.orientation == tablegen::Orientation::TowardNegative;
  const std::size_t expect = ft.ternary ? 6561u : 256u;
  if (table.num_entries() != expect)
    fail("expected " + std::to_string(expect) + " entries for a " + (ft.ternary ? "ternary" : "binary") +
         " cube table, got " + std::to_string(table.num_entries()));
  if (table.offsets.back() != table.triangles.size()) fail("offsets do not end at the triangle count");

  // iso-vertex id -> slot
  std::vector<int> slot_of(table.iso_vertices.size(), -1);
  for (std::size_t id = 0; id < table.iso_vertices.size(); ++id) {
    const auto& iv = table.iso_vertices[id];
    if (iv.kind == tablegen::IsoVertex::Kind::Vertex) {
      if (iv.index < 0 || iv.index >= 8) fail("iso-vertex " + std::to_string(id) + " on a vertex out of range");
      slot_of[id] = iv.index;
    } else {
      if (iv.index < 0 || iv.index >= 12) fail("iso-vertex " + std::to_string(id) + " on an edge out of range");
      const auto& e = table.cell.edges[iv.index];
      slot_of[id] = edge_slot(axis_of(e[0] ^ e[1]), std::min(e[0], e[1]));
    }
  }

  ft.info.assign(kCubeCodes, 0);
  ft.offset.assign(kCubeCodes + 1, 0);
  ft.edge_mask.assign(kCubeCodes, 0);
  ft.corner_used.assign(kCubeCodes, 0);
  ft.flat_face.assign(kCubeCodes, -1);
  for (int code = 0; code < kCubeCodes; ++code) {
    ft.offset[code] = static_cast<std::uint32_t>(ft.tris.size());
    std::array<unsigned, 8> lab{};
    bool has_eq = false;
    std::size_t binary_entry = 0;
    for (int c = 0; c < 8; ++c) {
      lab[c] = static_cast<unsigned>((code / kPow3[c]) % 3);
      has_eq |= lab[c] == 1;
      if (lab[c] != 0) binary_entry |= std::size_t{1} << c;
    }
    std::uint16_t emask = 0;
    for (int a = 0; a < 3; ++a)
      for (int q = 0; q < 4; ++q) {
        const int lo = edge_slot_lower_corner(a, q);
        if (bipolar(lab[lo], lab[lo | (1 << a)])) emask = static_cast<std::uint16_t>(emask | (1u << (4 * a + q)));
      }
    ft.edge_mask[code] = emask;
    if (!ft.ternary && has_eq) continue;  // classic labelling never produces '='
    const std::size_t entry = ft.ternary ? static_cast<std::size_t>(code) : binary_entry;
    std::uint32_t used_slots = 0;
    const auto tris = table.entry(entry);
    if (tris.size() > 127) fail("entry " + std::to_string(entry) + " has more than 127 triangles");
    for (const auto& t : tris) {
      SlotTri st{};
      for (int i = 0; i < 3; ++i) {
        const auto id = t[i];
        if (id >= slot_of.size()) fail("entry " + std::to_string(entry) + " uses iso-vertex " + std::to_string(id) + " out of range");
        const int s = slot_of[id];
        if (s < 8) {
          if (lab[s] != 1)
            fail("entry " + std::to_string(entry) + " has an iso-vertex on cube vertex " + std::to_string(s) + " which is not '='");
        } else if (!(emask >> (s - 8) & 1u)) {
          fail("entry " + std::to_string(entry) + " has an iso-vertex on a cube edge that is not bipolar");
        }
        used_slots |= 1u << s;
        st[i] = static_cast<std::uint8_t>(s);
      }
      ft.tris.push_back(st);
    }
    if ((used_slots >> 8) != emask)
      fail("entry " + std::to_string(entry) + " does not use every bipolar edge (every crossing must be a vertex)");
    ft.corner_used[code] = static_cast<std::uint8_t>(used_slots & 0xffu);
    int flat = -1;
    if (!tris.empty() && (used_slots >> 8) == 0) {
      for (int f = 0; f < 6 && flat < 0; ++f) {
        const int a = f >> 1, side = f & 1;
        bool in = true;
        for (int c = 0; c < 8; ++c)
          if ((used_slots >> c & 1u) && ((c >> a) & 1) != side) in = false;
        if (in) flat = f;
      }
    }
    ft.flat_face[code] = static_cast<std::int8_t>(flat);
    ft.info[code] = static_cast<std::uint8_t>(tris.size() | (flat >= 0 ? 0x80u : 0u));
  }
  ft.offset[kCubeCodes] = static_cast<std::uint32_t>(ft.tris.size());

  // Boundary squares: derived from the table's own entry for "face labels, other corners '-'".
  for (int f = 0; f < 6; ++f) {
    auto& cnt = ft.bnd_count[f];
    auto& off = ft.bnd_offset[f];
    cnt.assign(kCubeCodes, 0);
    off.assign(kCubeCodes, 0);
    if (!ft.ternary) continue;
    const int a = f >> 1, side = f & 1;
    for (int code = 0; code < kCubeCodes; ++code) {
      int n_eq = 0, n_neg = 0;
      bool other_neg = true;
      for (int c = 0; c < 8; ++c) {
        const int l = (code / kPow3[c]) % 3;
        if (((c >> a) & 1) == side) {
          n_eq += l == 1;
          n_neg += l == 0;
        } else if (l != 0) {
          other_neg = false;
        }
      }
      if (!other_neg || !(n_eq == 4 || (n_eq == 3 && n_neg == 1))) continue;
      off[code] = static_cast<std::uint32_t>(ft.bnd_tris.size());
      for (std::uint32_t t = ft.offset[code]; t < ft.offset[code + 1]; ++t) {
        const auto& st = ft.tris[t];
        bool in = true;
        for (auto s : st)
          if (s >= 8 || ((s >> a) & 1) != side) in = false;
        if (in) ft.bnd_tris.push_back({st[0], st[2], st[1]});  // reversed: faces out of the domain
      }
      cnt[code] = static_cast<std::uint8_t>(ft.bnd_tris.size() - off[code]);
    }
  }
  return ft;
}

std::shared_ptr<const CubeFlatTable> cached_flat_table(const tablegen::IsoTable& table) {
  struct Entry {
    tablegen::IsoTable table;
    std::shared_ptr<const CubeFlatTable> flat;
  };
  static std::mutex mutex;
  static std::vector<Entry> cache;  // most recent last; a handful of tables at most
  constexpr std::size_t kCapacity = 4;
  {
    const std::lock_guard<std::mutex> lock(mutex);
    for (std::size_t i = cache.size(); i-- > 0;)
      if (cache[i].table == table) return cache[i].flat;
  }
  auto flat = std::make_shared<const CubeFlatTable>(make_flat_table(table));  // throws for a bad table
  const std::lock_guard<std::mutex> lock(mutex);
  if (cache.size() == kCapacity) cache.erase(cache.begin());
  cache.push_back({table, flat});
  return flat;
}

}  // namespace snapmc::mesher::detail
