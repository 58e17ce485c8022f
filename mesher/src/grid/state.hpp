#pragma once
// The grid mesher's shared state (private to mesher/): the grid's geometry, the per-row arrays the
// passes fill one after the other, and the helpers that read packed labels a 64-bit word (32
// vertices) at a time. The passes themselves are declared in passes.hpp.

#include <algorithm>
#include <array>
#include <bit>
#include <cassert>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <snapmc/core/huge_pages.hpp>
#include <snapmc/core/label.hpp>
#include <snapmc/mesher/grid_mesher.hpp>

#include "detail/grid_table.hpp"

namespace snapmc::mesher::grid {

using i64 = std::int64_t;
using u64 = std::uint64_t;
using detail::CubeFlatTable;
using detail::kPow3;
using detail::SlotTri;

// ---- packed labels

/// Per x-row summary: labels are `a` on [0, xl) and `b` on (xr, nx-1]; xl = nx, xr = -1 for a
/// uniform row. Everything a pass needs to skip uniform runs without touching the row.
struct RowInfo {
  std::int32_t xl = 0, xr = -1;
  std::uint8_t a = 0, b = 0, nonfinite = 0;
};

/// A row of labels, packed 4 to a byte (2 bits each): the label array costs a quarter of a uint8
/// volume. Rows start on a byte, so two threads never write the same byte.
struct PRow {
  const std::uint8_t* p;
  [[nodiscard]] std::uint8_t operator[](i64 x) const {
    return static_cast<std::uint8_t>((p[x >> 2] >> ((x & 3) << 1)) & 3u);
  }
};
inline void set_label(std::uint8_t* p, i64 x, std::uint8_t v) {
  const int sh = static_cast<int>((x & 3) << 1);
  p[x >> 2] = static_cast<std::uint8_t>((p[x >> 2] & ~(3u << sh)) | (static_cast<unsigned>(v) << sh));
}

// Word-parallel label tests: a 64-bit word holds the labels of 32 consecutive x (lane i = bits
// 2i, 2i+1). Masks have bit 2i set for lane i. Rows are padded to whole words with '-' lanes,
// so every mask is clipped to the x range it is used for.

/// Bit 2i of every lane: the mask of "lane i is set", and kLo·label broadcasts a label.
inline constexpr u64 kLo = 0x5555555555555555ull;
static_assert(std::endian::native == std::endian::little, "label words assume a little-endian byte order");

/// Word w (labels of x = 32w … 32w+31) of a packed row.
inline u64 load_word(const std::uint8_t* row, i64 w) {
  u64 v;
  std::memcpy(&v, row + 8 * w, 8);
  return v;
}
/// The labels of x+1 in lane x: word w shifted down one lane, the next word's first lane on top.
inline u64 next_lanes(const std::uint8_t* row, i64 w, i64 lw) {
  return (load_word(row, w) >> 2) | (w + 1 < lw ? load_word(row, w + 1) << 62 : 0);
}
/// The labels of x-1 in lane x: word w shifted up one lane, the previous word's last lane below.
inline u64 prev_lanes(const std::uint8_t* row, i64 w) {
  return (load_word(row, w) << 2) | (w > 0 ? load_word(row, w - 1) >> 62 : 0);
}
/// bipolar(a, b) per lane: a ^ b == 2 and a even.
inline u64 bip_mask(u64 a, u64 b) {
  const u64 x = a ^ b;
  return (x >> 1) & ~x & ~a & kLo;
}
/// Lanes whose label is strict ('-' or '+': even codes).
inline u64 strict_mask(u64 a) { return ~a & kLo; }
/// Lanes where a and b hold the same label.
inline u64 same_mask(u64 a, u64 b) {
  const u64 e = ~(a ^ b);
  return e & (e >> 1) & kLo;
}
/// Lanes labelled '=' (kZeroCode: low bit only).
inline u64 eq_mask(u64 a) { return a & ~(a >> 1) & kLo; }
/// Lanes with both label bits set: kInvalidCode (non-finite).
inline u64 invalid_mask(u64 a) { return a & (a >> 1) & kLo; }
/// Lanes [lo, hi] of word w (x = 32w + lane), as a mask.
inline u64 lane_range(i64 w, i64 lo, i64 hi) {
  const i64 a = std::max<i64>(lo - 32 * w, 0), b = std::min<i64>(hi - 32 * w, 31);
  if (a > b) return 0;
  return (~u64{0} << (2 * a)) & (~u64{0} >> (62 - 2 * b)) & kLo;
}
/// Calls fn(x) for every lane set in m of word w.
template <class Fn>
inline void for_lanes(u64 m, i64 w, Fn&& fn) {
  while (m) {
    fn(32 * w + (std::countr_zero(m) >> 1));
    m &= m - 1;
  }
}

/// Row labels -> RowInfo, a word (32 labels) at a time (labels.cpp).
[[nodiscard]] RowInfo summarize_row(const std::uint8_t* p, i64 nx, i64 lw, bool may_have_bad);

struct Span {
  i64 s, e;  ///< inclusive vertex range / cells [s, e)
};

/// Positions where a neighbourhood of rows is not uniformly strict: vertices [s, e] (and cells
/// [s, e)) outside which every label of every row equals one strict label.
inline Span strict_span(const RowInfo* const* rows, int n, i64 nx) {
  i64 mnl = nx, mxr = -1;
  bool left_same = true, right_same = true;
  for (int i = 0; i < n; ++i) {
    mnl = std::min<i64>(mnl, rows[i]->xl);
    mxr = std::max<i64>(mxr, rows[i]->xr);
    left_same &= rows[i]->a == rows[0]->a;
    right_same &= rows[i]->b == rows[0]->b;
  }
  const bool ls = left_same && (rows[0]->a == kNegCode || rows[0]->a == kPosCode);
  const bool rs = right_same && (rows[0]->b == kNegCode || rows[0]->b == kPosCode);
  return {ls ? std::max<i64>(mnl - 1, 0) : 0, rs ? std::min<i64>(mxr + 1, nx - 1) : nx - 1};
}

/// Positions where two rows may differ.
inline Span pair_span(const RowInfo& p, const RowInfo& q, i64 nx) {
  const i64 s = p.a == q.a ? std::min<i64>(p.xl, q.xl) : 0;
  const i64 e = p.b == q.b ? std::max<i64>(p.xr, q.xr) : nx - 1;
  return {s, e};
}

// ---- geometry

/// Everything about the grid that does not depend on the scalar type.
struct Grid {
  i64 nx = 0, ny = 0, nz = 0, sxy = 0;
  std::array<i64, 3> off{}, gd{};
  std::array<i64, 3> lo{}, hi{};  ///< owned cells (local lowest corners), inclusive
  std::array<double, 3> org{}, sp{};
  i64 words = 0;  ///< 64-bit words per row of the used-'=' bitset
  i64 rb = 0;     ///< bytes per row of packed labels (whole 64-bit words)
  i64 lw = 0;     ///< label words per row
  [[nodiscard]] i64 num_rows() const { return ny * nz; }
  [[nodiscard]] i64 row(i64 j, i64 k) const { return j + ny * k; }
  [[nodiscard]] i64 idx(i64 x, i64 j, i64 k) const { return x + nx * (j + ny * k); }
  [[nodiscard]] std::array<i64, 3> dims() const { return {nx, ny, nz}; }
  [[nodiscard]] std::array<i64, 3> strides() const { return {1, nx, sxy}; }
  [[nodiscard]] u64 gid(i64 x, i64 j, i64 k) const {
    return static_cast<u64>((x + off[0]) + gd[0] * ((j + off[1]) + gd[1] * (k + off[2])));
  }
  /// The vertices this grid owns along axis a, [first, second): the lowest corners of its cells,
  /// and the last plane too where the grid ends at the global boundary. Blocks that stitch own
  /// disjoint vertex sets whose union is the whole grid, so per-vertex counts add up.
  [[nodiscard]] std::pair<i64, i64> owned_vertices(int a) const {
    return {lo[a], hi[a] + 1 + (off[a] + hi[a] + 2 == gd[a] ? 1 : 0)};
  }
  /// Whether face f (2·axis + side) of the cell with lowest corner c lies on the global boundary.
  [[nodiscard]] bool bnd_face(const std::array<i64, 3>& c, int f) const {
    const int a = f >> 1;
    const i64 g = c[a] + off[a];
    return (f & 1) ? g == gd[a] - 2 : g == 0;
  }
};

// ---- the state the passes share

/// A flat duplicate pair (§5, Fig. 5): the face `face` (2·axis + side) of the cell with lowest
/// corner `cell` (local vertex index) carries the same triangles twice, from this cell and from the
/// cell across it (or from the §5 boundary triangles of a global boundary face).
struct FlatFace {
  i64 cell;
  int face;
};

/// Counters of the special cells (boundary or flat), summed over a slab; with keep_components the
/// count pass also lists the flat duplicate faces in `flats`.
struct CellExtra {
  u64 dup_pairs = 0, bnd_tris = 0;
  std::vector<FlatFace>* flats = nullptr;
};

/// Iso-vertex kinds of a vertex row, in id order: used '=' vertices, then x-, y-, z-edge crossings.
enum ItemKind : int { kEqVertex = 0, kXEdge = 1, kYEdge = 2, kZEdge = 3 };

/// The pipeline state: filled pass by pass, every array indexed by row r = j + ny·k.
/// The bit of local vertex o in a per-row, word-aligned vertex bitset (g.words words per row), as
/// the snap decisions, the used-'=' marks and the protected set lay them out.
struct VertexBit {
  i64 word;
  u64 mask;
  [[nodiscard]] bool in(const std::vector<u64>& bits) const { return (bits[word] & mask) != 0; }
  void set(std::vector<u64>& bits) const { bits[word] |= mask; }
  void clear(std::vector<u64>& bits) const { bits[word] &= ~mask; }
};
[[nodiscard]] inline VertexBit vertex_bit(const Grid& g, i64 o) {
  const i64 x = o % g.nx, r = o / g.nx;
  return {r * g.words + (x >> 6), u64{1} << (x & 63)};
}

/// keep_components: the snap-back point of every vertex that snaps after pass 2b, found by its
/// rank among the set bits of `bits` (laid out like the snap decisions): the keep rounds ask for
/// them many times, and they depend on the original field only.
struct SnapBackPoints {
  std::vector<u64> bits;
  std::vector<std::uint32_t> base;  ///< per row: the points of earlier rows
  std::vector<std::array<double, 3>> point;
};

struct State {
  const Grid& g;
  const CubeFlatTable& ft;
  const GridMeshOptions& opt;
  std::vector<std::uint8_t> F;                      ///< packed labels per local vertex (PRow), g.rb bytes per row
  std::vector<RowInfo> rows;                        ///< per row (j,k)
  std::vector<u64> used;                            ///< per row: bitset of '=' vertices used by a triangle
  std::vector<std::array<std::int32_t, 4>> vcount;  ///< per row: iso-vertices per ItemKind
  std::vector<i64> vbase;                           ///< per row: first vertex id
  std::vector<i64> tcount, tbase;                   ///< per cell row: triangles, first triangle id
  /// keep_components: per row, bitset of the vertices whose crossings are clamped to snap·L (empty
  /// otherwise): snapped vertices kept strict ("protected") and '=' vertices given a '+' label
  /// ("lifted"), see components.cpp and keep.cpp.
  std::vector<u64> protect;
  std::vector<FlatFace> flat_faces;  ///< keep_components: the count pass's flat duplicate faces, in cell order
  std::vector<std::uint8_t> F0;      ///< keep_components: the original labels (packed like F)
  std::vector<i64> changed;          ///< keep_components: vertices changed since the last keep round
  SnapBackPoints snap_back;          ///< keep_components
  int keep_rounds = 0;
  u64 protected_components = 0, reconnected_components = 0, protected_vertices = 0, lifted_vertices = 0;

  State(const Grid& grid, const CubeFlatTable& table, const GridMeshOptions& options)
      : g(grid), ft(table), opt(options) {}

  [[nodiscard]] std::uint8_t* label_row(i64 r) { return F.data() + g.rb * r; }
  [[nodiscard]] PRow prow(i64 r) const { return PRow{F.data() + g.rb * r}; }
  /// The current label of local vertex o.
  [[nodiscard]] std::uint8_t label(i64 o) const { return prow(o / g.nx)[o % g.nx]; }
  [[nodiscard]] bool is_used(i64 r, i64 x) const { return (used[r * g.words + (x >> 6)] >> (x & 63)) & 1u; }
  [[nodiscard]] bool is_protected(i64 o) const { return vertex_bit(g, o).in(protect); }
  /// keep_components: the snap-back point of vertex o, which snapped in pass 2 (snap_back).
  [[nodiscard]] const std::array<double, 3>& snap_back_point(i64 o) const {
    const i64 r = o / g.nx, x = o % g.nx, w0 = r * g.words, w = x >> 6;
    std::uint32_t rank = snap_back.base[r];
    for (i64 i = 0; i < w; ++i) rank += static_cast<std::uint32_t>(std::popcount(snap_back.bits[w0 + i]));
    rank += static_cast<std::uint32_t>(std::popcount(snap_back.bits[w0 + w] & ((u64{1} << (x & 63)) - 1)));
    assert((snap_back.bits[w0 + w] >> (x & 63)) & 1);
    return snap_back.point[rank];
  }
  /// Whether the cell with lowest corner (x,j,k) is meshed (GridMeshOptions::cell_mask).
  [[nodiscard]] bool cell_kept(i64 x, i64 j, i64 k) const { return !opt.cell_mask || opt.cell_mask[g.idx(x, j, k)] != 0; }
};

/// Vertex and triangle totals after the prefix sums.
struct Totals {
  i64 vertices = 0, triangles = 0;
};

// ---- parallel loops and big arrays

/// Sizes a big output/scratch vector. Fresh pages cost a fault each (expensive under
/// virtualisation); asking for transparent huge pages before the first touch makes that one fault
/// per 2 MiB. Only a hint: without THP nothing changes. `room` more elements are reserved (address
/// space only, never touched here) for what a later step appends in place.
template <class V>
void big_resize(V& v, i64 n, i64 room = 0) {
  assert(n >= 0 && room >= 0);
  v.clear();
  v.reserve(n + room);
  memory::advise_huge(v.data(), (n + room) * sizeof(typename V::value_type));
  v.resize(n);
}

/// body(k) for every z-slab k in [k0, k1), in parallel.
template <class Body>
void for_slabs(i64 k0, i64 k1, Body&& body) {
  if (k1 <= k0) return;
  tbb::parallel_for(tbb::blocked_range<i64>(k0, k1, 1), [&](const tbb::blocked_range<i64>& rg) {
    for (i64 k = rg.begin(); k != rg.end(); ++k) body(k);
  });
}

}  // namespace snapmc::mesher::grid
