// Regular-grid mesher: extended Marching Cubes, classic Marching Cubes and SnapMC, with the pass
// structure of flying edges (classify rows, count per row, prefix sums, write into preallocated
// arrays), each pass parallel over z-slabs. See grid_mesher.hpp for the semantics.

#include <snapmc/mesher/grid_mesher.hpp>

#include <algorithm>
#include <atomic>
#include <bit>
#include <chrono>
#include <cstring>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_group.h>
#include <tbb/task_arena.h>

#include "detail/grid_table.hpp"
#include <snapmc/core/huge_pages.hpp>

namespace snapmc::mesher {
namespace {

using i64 = std::int64_t;
using u64 = std::uint64_t;
using detail::CubeFlatTable;
using detail::kCubeCodes;
using detail::kPow3;
using detail::SlotTri;
using Dup = GridMeshOptions::Duplicates;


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
constexpr u64 kLo = 0x5555555555555555ull;
static_assert(std::endian::native == std::endian::little, "label words assume a little-endian byte order");
inline u64 load_word(const std::uint8_t* row, i64 w) {
  u64 v;
  std::memcpy(&v, row + 8 * w, 8);
  return v;
}
/// bipolar(a, b) per lane: a ^ b == 2 and a even.
inline u64 bip_mask(u64 a, u64 b) {
  const u64 x = a ^ b;
  return (x >> 1) & ~x & ~a & kLo;
}
inline u64 eq_mask(u64 a) { return a & ~(a >> 1) & kLo; }
inline u64 strict_mask(u64 a) { return ~a & kLo; }
inline u64 same_mask(u64 a, u64 b) {
  const u64 e = ~(a ^ b);
  return e & (e >> 1) & kLo;
}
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

/// Row labels -> RowInfo, a word (32 labels) at a time.
RowInfo summarize_row(const std::uint8_t* p, i64 nx, i64 lw, bool may_have_bad) {
  RowInfo ri;
  const PRow row{p};
  ri.a = row[0];
  ri.b = row[nx - 1];
  const u64 A = kLo * ri.a, B = kLo * ri.b;  // the label broadcast to every lane
  i64 xl = nx, xr = -1;
  for (i64 w = 0; w < lw; ++w) {
    const u64 d = ~same_mask(load_word(p, w), A) & lane_range(w, 0, nx - 1);
    if (d) {
      xl = 32 * w + (std::countr_zero(d) >> 1);
      break;
    }
  }
  for (i64 w = lw - 1; w >= 0; --w) {
    const u64 d = ~same_mask(load_word(p, w), B) & lane_range(w, 0, nx - 1);
    if (d) {
      xr = 32 * w + ((63 - std::countl_zero(d)) >> 1);
      break;
    }
  }
  ri.xl = static_cast<std::int32_t>(xl);
  ri.xr = static_cast<std::int32_t>(xr);
  if (may_have_bad)
    for (i64 w = 0; w < lw; ++w) {
      const u64 a = load_word(p, w);
      if (a & (a >> 1) & lane_range(w, 0, nx - 1)) {
        ri.nonfinite = 1;
        break;
      }
    }
  return ri;
}

struct Span {
  i64 s, e;  ///< inclusive vertex range / cells [s, e)
};

/// Positions where a neighbourhood of rows is not uniformly strict: vertices [s, e] (and cells
/// [s, e)) outside which every label of every row equals one strict label.
Span strict_span(const RowInfo* const* rows, int n, i64 nx) {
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
Span pair_span(const RowInfo& p, const RowInfo& q, i64 nx) {
  const i64 s = p.a == q.a ? std::min<i64>(p.xl, q.xl) : 0;
  const i64 e = p.b == q.b ? std::max<i64>(p.xr, q.xr) : nx - 1;
  return {s, e};
}

/// label(v) = (v >= ge) + (v > gt), exact in the value's own type (floats promoted to double,
/// which is exact); NaN/Inf -> kInvalidCode.
template <class T>
struct Labeler {
  using U = std::conditional_t<std::is_floating_point_v<T>, double, T>;
  U ge{}, gt{};
  [[nodiscard]] std::uint8_t operator()(T v) const {
    if constexpr (std::is_floating_point_v<T>) {
      if (!std::isfinite(v)) return kInvalidCode;
      const double d = v;
      return static_cast<std::uint8_t>(static_cast<int>(d >= ge) + static_cast<int>(d > gt));
    } else {
      return static_cast<std::uint8_t>(static_cast<int>(v >= ge) + static_cast<int>(v > gt));
    }
  }
};

/// False when every value has the same strict label (isovalue outside the type's range), so the
/// mesh is empty.
template <class T>
bool make_labeler(double iso, bool classic, Labeler<T>& lab) {
  if constexpr (std::is_floating_point_v<T>) {
    lab.ge = iso;
    // classic: '=' counts as '+', i.e. 2·(v >= iso); v > prev(iso) <=> v >= iso for doubles
    lab.gt = classic ? std::nextafter(iso, -std::numeric_limits<double>::infinity()) : iso;
    return true;
  } else {
    const double lim = std::ldexp(1.0, std::numeric_limits<T>::digits);  // exclusive upper bound
    const double lo = std::is_signed_v<T> ? -lim : 0.0;
    if (iso >= lim || iso < lo) return false;
    const double fl = std::floor(iso);
    const T f = static_cast<T>(fl);
    if (fl == iso) {
      lab.ge = f;
      if (!classic) {
        lab.gt = f;
      } else {
        if (f == std::numeric_limits<T>::min()) return false;  // all '+'
        lab.gt = static_cast<T>(f - 1);
      }
    } else {
      if (f == std::numeric_limits<T>::max()) return false;  // all '-'
      lab.ge = static_cast<T>(f + 1);
      lab.gt = f;
    }
    return true;
  }
}

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

/// Everything about the grid that does not depend on the scalar type.
struct Grid {
  i64 nx = 0, ny = 0, nz = 0, sxy = 0;
  std::array<i64, 3> off{}, gd{};
  std::array<i64, 3> lo{}, hi{};  ///< owned cells (local lowest corners), inclusive
  std::array<double, 3> org{}, sp{};
  i64 words = 0;  ///< 64-bit words per row of the used-'=' bitset
  i64 rb = 0;     ///< bytes per row of packed labels (whole 64-bit words)
  i64 lw = 0;     ///< label words per row
  [[nodiscard]] i64 row(i64 j, i64 k) const { return j + ny * k; }
  [[nodiscard]] i64 idx(i64 x, i64 j, i64 k) const { return x + nx * (j + ny * k); }
  [[nodiscard]] u64 gid(i64 x, i64 j, i64 k) const {
    return static_cast<u64>((x + off[0]) + gd[0] * ((j + off[1]) + gd[1] * (k + off[2])));
  }
  [[nodiscard]] bool bnd_face(const std::array<i64, 3>& c, int f) const {
    const int a = f >> 1;
    const i64 g = c[static_cast<std::size_t>(a)] + off[static_cast<std::size_t>(a)];
    return (f & 1) ? g == gd[static_cast<std::size_t>(a)] - 2 : g == 0;
  }
  [[nodiscard]] bool on_boundary(const std::array<i64, 3>& c) const {
    for (int f = 0; f < 6; ++f)
      if (bnd_face(c, f)) return true;
    return false;
  }
};

struct CellExtra {
  u64 dup_pairs = 0, bnd_tris = 0;
};

/// The pipeline state shared by the passes.
struct Mesher {
  const Grid& g;
  const CubeFlatTable& ft;
  const GridMeshOptions& opt;
  std::vector<std::uint8_t> F;      ///< packed labels per local vertex (PRow), g.rb bytes per row
  std::vector<RowInfo> rows;        ///< per row (j,k)
  std::vector<u64> used;            ///< per row: bitset of '=' vertices used by a triangle
  std::vector<std::array<std::int32_t, 4>> vcount;  ///< per row: items per kind
  std::vector<i64> vbase;           ///< per row: first vertex id
  std::vector<i64> tcount, tbase;   ///< per cell row: triangles, first triangle id

  [[nodiscard]] PRow prow(i64 r) const { return PRow{F.data() + g.rb * r}; }
  [[nodiscard]] bool is_used(i64 r, i64 x) const {
    return (used[static_cast<std::size_t>(r * g.words + (x >> 6))] >> (x & 63)) & 1u;
  }

  void gather(i64 cx, i64 cy, i64 cz, std::uint8_t L[8]) const {
    for (int c = 0; c < 8; ++c)
      L[c] = prow(g.row(cy + ((c >> 1) & 1), cz + (c >> 2)))[cx + (c & 1)];
  }

  /// Gathers the 8 corner labels of cell (cx,cy,cz) and their ternary entry index `cd`; false if a
  /// corner is non-finite (the cell is skipped).
  bool gather_code(i64 cx, i64 cy, i64 cz, std::uint8_t L[8], int& cd) const {
    gather(cx, cy, cz, L);
    bool bad = false;
    cd = 0;
    for (int q = 0; q < 8; ++q) {
      bad |= L[q] == kInvalidCode;
      cd += L[q] * kPow3[static_cast<std::size_t>(q)];
    }
    return !bad;
  }

  /// Triangles (slots) of a cell that needs care: on the global boundary and/or with a flat
  /// entry. `code` has no kInvalidCode digit. Appends to `out`, returns the count.
  int emit_special(const std::array<i64, 3>& c, const std::uint8_t L[8], int code, SlotTri* out,
                   CellExtra& ex) const {
    const int flat = ft.flat_face[static_cast<std::size_t>(code)];
    const int ntri = ft.ntri(code);
    bool keep_cell = true;
    SlotTri bt[16];
    int nb = 0;
    bool flat_on_boundary = false;
    for (int f = 0; f < 6; ++f) {
      if (!g.bnd_face(c, f)) continue;
      if (f == flat) flat_on_boundary = true;
      if (!opt.boundary_triangles) continue;
      const int a = f >> 1, side = f & 1;
      int bcode = 0;
      for (int q = 0; q < 8; ++q)
        if (((q >> a) & 1) == side) bcode += L[q] * kPow3[static_cast<std::size_t>(q)];
      const int bc = ft.bnd_count[static_cast<std::size_t>(f)][static_cast<std::size_t>(bcode)];
      if (bc == 0) continue;
      if (f == flat) {  // the cell's flat patch and the boundary square coincide
        ex.dup_pairs += static_cast<u64>(ntri);
        if (opt.duplicates == Dup::KeepOne) continue;  // keep the cell's
        if (opt.duplicates == Dup::DropBoth) {
          keep_cell = false;
          continue;
        }
      }
      const auto o = ft.bnd_offset[static_cast<std::size_t>(f)][static_cast<std::size_t>(bcode)];
      for (int t = 0; t < bc; ++t) bt[nb++] = ft.bnd_tris[o + static_cast<std::size_t>(t)];
    }
    if (flat >= 0 && !flat_on_boundary) {
      // the neighbour across the flat face: is it flat on the same face?
      const int a = flat >> 1, side = flat & 1;
      std::array<i64, 3> n = c;
      n[static_cast<std::size_t>(a)] += side ? 1 : -1;
      const std::array<i64, 3> dims{g.nx, g.ny, g.nz};
      if (n[static_cast<std::size_t>(a)] >= 0 && n[static_cast<std::size_t>(a)] + 1 < dims[static_cast<std::size_t>(a)]) {
        std::uint8_t NL[8];
        int ncode = 0;
        if (gather_code(n[0], n[1], n[2], NL, ncode) && ft.flat_face[static_cast<std::size_t>(ncode)] == (flat ^ 1)) {
          if (side) ex.dup_pairs += static_cast<u64>(ntri);  // counted once, at the lower cell
          if (opt.duplicates == Dup::KeepOne) keep_cell = side == 1;
          if (opt.duplicates == Dup::DropBoth) keep_cell = false;
        }
      }
    }
    int k = 0;
    if (keep_cell)
      for (auto t = ft.offset[static_cast<std::size_t>(code)]; t < ft.offset[static_cast<std::size_t>(code) + 1]; ++t)
        out[k++] = ft.tris[t];
    for (int t = 0; t < nb; ++t) out[k++] = bt[t];
    ex.bnd_tris += static_cast<u64>(nb);
    return k;
  }

  /// Iso-vertices of vertex row (j,k) in id order: used '=' vertices, then x-, y-, z-edge
  /// crossings, each by increasing x. fn(kind, x).
  template <class Fn>
  void for_each_item(i64 j, i64 k, Fn&& fn) const {
    const i64 r = g.row(j, k);
    const PRow R = prow(r);
    const RowInfo& ri = rows[static_cast<std::size_t>(r)];
    const u64* ub = used.data() + r * g.words;
    for (i64 wi = 0; wi < g.words; ++wi) {
      u64 m = ub[wi];
      while (m) {
        fn(0, wi * 64 + std::countr_zero(m));
        m &= m - 1;
      }
    }
    const std::uint8_t* Rp = R.p;
    {
      const i64 s = std::max<i64>(g.lo[0], ri.xl - 1), e = std::min<i64>(g.hi[0], ri.xr);
      for (i64 w = s >> 5; w <= (e >> 5) && s <= e; ++w) {
        const u64 a = load_word(Rp, w);
        const u64 b = (a >> 2) | (w + 1 < g.lw ? load_word(Rp, w + 1) << 62 : 0);  // labels of x+1
        for_lanes(bip_mask(a, b) & lane_range(w, s, e), w, [&](i64 x) { fn(1, x); });
      }
    }
    for (int kind = 2; kind <= 3; ++kind) {
      if (kind == 2 ? j > g.hi[1] : k > g.hi[2]) continue;
      const i64 rq = kind == 2 ? r + 1 : r + g.ny;
      const Span sp = pair_span(ri, rows[static_cast<std::size_t>(rq)], g.nx);
      const i64 s = std::max<i64>(g.lo[0], sp.s), e = std::min<i64>(g.hi[0] + 1, sp.e);
      const std::uint8_t* Qp = prow(rq).p;
      for (i64 w = s >> 5; w <= (e >> 5) && s <= e; ++w)
        for_lanes(bip_mask(load_word(Rp, w), load_word(Qp, w)) & lane_range(w, s, e), w, [&](i64 x) { fn(kind, x); });
    }
  }

  struct CellRow {
    PRow R[4];
    i64 r[4];
    i64 cs, ce;
    bool special;
  };

  /// Entry index of cell c of a cell row from the packed rows (the fast path, no '=' special cases).
  static int cell_code(const CellRow& cr, i64 c) {
    const auto col = [&](i64 x) { return cr.R[0][x] + 9 * cr.R[1][x] + 81 * cr.R[2][x] + 729 * cr.R[3][x]; };
    return col(c) + 3 * col(c + 1);
  }

  /// cell_code along a row visited in increasing x: a cell's right column is the next one's left,
  /// so consecutive cells read 4 labels instead of 8.
  struct CodeCursor {
    const CellRow& cr;
    i64 next = -2;  ///< the cell whose left column is `col_next`
    int col_next = 0;
    [[nodiscard]] int col(i64 x) const { return cr.R[0][x] + 9 * cr.R[1][x] + 81 * cr.R[2][x] + 729 * cr.R[3][x]; }
    int operator()(i64 c) {
      const int left = c == next ? col_next : col(c);
      col_next = col(c + 1);
      next = c + 1;
      return left + 3 * col_next;
    }
  };

  [[nodiscard]] CellRow cell_row(i64 j, i64 k) const {
    CellRow cr{};
    const RowInfo* ri[4];
    cr.special = false;
    for (int q = 0; q < 4; ++q) {
      cr.r[q] = g.row(j + (q & 1), k + (q >> 1));
      cr.R[q] = prow(cr.r[q]);
      ri[q] = &rows[static_cast<std::size_t>(cr.r[q])];
      cr.special |= ri[q]->nonfinite != 0;
    }
    const Span sp = strict_span(ri, 4, g.nx);
    cr.cs = std::max(sp.s, g.lo[0]);
    cr.ce = std::min(sp.e, g.hi[0] + 1);
    const i64 gj = j + g.off[1], gk = k + g.off[2];
    cr.special |= gj == 0 || gj == g.gd[1] - 2 || gk == 0 || gk == g.gd[2] - 2;
    return cr;
  }

  /// Calls fn(c) for every cell of the row in [cs, ce) that is not uniformly '-' or '+' (such a
  /// cell has no triangle, no crossing and no '=' corner, so skipping it changes nothing).
  template <class Fn>
  void for_each_nontrivial_cell(const CellRow& cr, Fn&& fn) const {
    if (cr.cs >= cr.ce) return;
    // u(w): lanes whose 4 labels (one per row) are equal and strict
    const auto u = [&](i64 w) {
      if (w >= g.lw) return u64{0};
      const u64 a = load_word(cr.R[0].p, w);
      return strict_mask(a) & same_mask(a, load_word(cr.R[1].p, w)) & same_mask(a, load_word(cr.R[2].p, w)) &
             same_mask(a, load_word(cr.R[3].p, w));
    };
    const i64 w0 = cr.cs >> 5, w1 = (cr.ce - 1) >> 5;
    u64 uw = u(w0);
    for (i64 w = w0; w <= w1; ++w) {
      const u64 un = u(w + 1);
      const u64 a = load_word(cr.R[0].p, w);
      const u64 an = (a >> 2) | (w + 1 < g.lw ? load_word(cr.R[0].p, w + 1) << 62 : 0);
      const u64 trivial = uw & ((uw >> 2) | (un << 62)) & same_mask(a, an);
      for_lanes(~trivial & lane_range(w, cr.cs, cr.ce - 1), w, fn);
      uw = un;
    }
  }

  /// Triangles of cell row (j,k) (and its stats). Marks the '=' corners its triangles use in
  /// `acc`: 4 rows of g.words words (and one spare), vertex rows (j,k), (j+1,k), (j,k+1),
  /// (j+1,k+1), which the caller ORs into `used` and clears.
  i64 count_cell_row(i64 j, i64 k, CellExtra& ex, u64& skipped, u64* acc) const {
    const CellRow cr = cell_row(j, k);
    if (cr.cs >= cr.ce) return 0;
    const i64 xb0 = -g.off[0], xb1 = g.gd[0] - 2 - g.off[0];
    i64 n = 0;
    SlotTri out[64];
    // corner q = dx | dy<<1 | dz<<2: bits 2r, 2r+1 are row r's corners at x = c, c+1. No loop
    // over the set bits (its exit mispredicts); `acc` has a spare word after its last row.
    const auto mark = [&](i64 c, unsigned corners) {
      const auto sh = static_cast<unsigned>(c & 63);
      const u64 carry = sh == 63 ? 1u : 0u;
      u64* a = acc + (c >> 6);
      for (int r = 0; r < 4; ++r, a += g.words) {
        const u64 m2 = (corners >> (2 * r)) & 3u;
        a[0] |= m2 << sh;
        a[1] |= (m2 >> 1) & carry;
      }
    };
    CodeCursor code_of{cr};
    for_each_nontrivial_cell(cr, [&](i64 c) {
      const int code = code_of(c);
      const std::uint8_t inf = cr.special ? 0x80 : ft.info[static_cast<std::size_t>(code)];
      if (!(inf & 0x80) && c != xb0 && c != xb1) {
        n += inf;
        mark(c, ft.corner_used[static_cast<std::size_t>(code)]);
        return;
      }
      std::uint8_t L[8];
      int cd = 0;
      if (!gather_code(c, j, k, L, cd)) {
        ++skipped;
        return;
      }
      const int nt = emit_special({c, j, k}, L, cd, out, ex);
      unsigned corners = 0;
      for (int t = 0; t < nt; ++t)
        for (auto sl : out[t])
          if (sl < 8) corners |= 1u << sl;
      mark(c, corners);
      n += nt;
    });
    return n;
  }

  /// Writes the triangles of cell row (j,k) from tbase.
  void write_cell_row(i64 j, i64 k, std::array<std::uint32_t, 3>* tris) const {
    const CellRow cr = cell_row(j, k);
    if (cr.cs >= cr.ce) return;
    i64 eqc[4], xc[4], yc[2], zc[2];
    for (int q = 0; q < 4; ++q) {
      const auto& cnt = vcount[static_cast<std::size_t>(cr.r[q])];
      const i64 b = vbase[static_cast<std::size_t>(cr.r[q])];
      eqc[q] = b;
      xc[q] = b + cnt[0];
      if (q == 0 || q == 2) yc[q >> 1] = b + cnt[0] + cnt[1];
      if (q == 0 || q == 1) zc[q] = b + cnt[0] + cnt[1] + cnt[2];
    }
    const i64 xb0 = -g.off[0], xb1 = g.gd[0] - 2 - g.off[0];
    std::array<std::uint32_t, 3>* out = tris + tbase[static_cast<std::size_t>(g.row(j, k))];
    SlotTri buf[64];
    CellExtra ex;
    CodeCursor code_of{cr};
    for_each_nontrivial_cell(cr, [&](i64 c) {
      const int code = code_of(c);
      const SlotTri* st = nullptr;
      int nt = 0;
      unsigned emask = 0;
      if (!cr.special && !(ft.info[static_cast<std::size_t>(code)] & 0x80) && c != xb0 && c != xb1) {
        emask = ft.edge_mask[static_cast<std::size_t>(code)];
        nt = ft.info[static_cast<std::size_t>(code)];
        st = ft.tris.data() + ft.offset[static_cast<std::size_t>(code)];
      } else {
        std::uint8_t L[8];
        int cd = 0;
        const bool finite = gather_code(c, j, k, L, cd);
        for (int a = 0; a < 3; ++a)
          for (int q = 0; q < 4; ++q) {
            const int l0 = detail::edge_slot_lower_corner(a, q);
            if (bipolar(L[l0], L[l0 | (1 << a)])) emask |= 1u << (4 * a + q);
          }
        if (finite) {
          nt = emit_special({c, j, k}, L, cd, buf, ex);
          st = buf;
        }
      }
      if (nt > 0) {
        const std::uint32_t u1[4] = {static_cast<std::uint32_t>(is_used(cr.r[0], c)), static_cast<std::uint32_t>(is_used(cr.r[1], c)),
                                     static_cast<std::uint32_t>(is_used(cr.r[2], c)), static_cast<std::uint32_t>(is_used(cr.r[3], c))};
        // the id of every slot, straight-line (a branch per triangle corner on the slot's kind
        // mispredicts), then the triangles are plain lookups
        std::uint32_t id[20];
        for (int q = 0; q < 4; ++q) {
          id[2 * q] = static_cast<std::uint32_t>(eqc[q]);
          id[2 * q + 1] = static_cast<std::uint32_t>(eqc[q]) + u1[q];
          id[8 + q] = static_cast<std::uint32_t>(xc[q]);
        }
        for (int h = 0; h < 2; ++h) {
          id[12 + 2 * h] = static_cast<std::uint32_t>(yc[h]);
          id[13 + 2 * h] = static_cast<std::uint32_t>(yc[h]) + ((emask >> (4 + 2 * h)) & 1u);
          id[16 + 2 * h] = static_cast<std::uint32_t>(zc[h]);
          id[17 + 2 * h] = static_cast<std::uint32_t>(zc[h]) + ((emask >> (8 + 2 * h)) & 1u);
        }
        for (int t = 0; t < nt; ++t) *out++ = {id[st[t][0]], id[st[t][1]], id[st[t][2]]};
      }
      for (int q = 0; q < 4; ++q) {
        eqc[q] += is_used(cr.r[q], c);
        xc[q] += (emask >> q) & 1u;
      }
      yc[0] += (emask >> 4) & 1u;
      yc[1] += (emask >> 6) & 1u;
      zc[0] += (emask >> 8) & 1u;
      zc[1] += (emask >> 10) & 1u;
    });
  }
};

/// Sizes a big output/scratch vector. Fresh pages cost a fault each (expensive under
/// virtualisation); asking for transparent huge pages before the first touch makes that one fault
/// per 2 MiB. Only a hint: without THP nothing changes.
template <class V>
void big_resize(V& v, std::size_t n) {
  v.clear();
  v.reserve(n);
  memory::advise_huge(v.data(), n * sizeof(typename V::value_type));
  v.resize(n);
}

template <class Body>
void for_slabs(i64 k0, i64 k1, Body&& body) {
  if (k1 <= k0) return;
  tbb::parallel_for(tbb::blocked_range<i64>(k0, k1, 1), [&](const tbb::blocked_range<i64>& rg) {
    for (i64 k = rg.begin(); k != rg.end(); ++k) body(k);
  });
}

template <class T>
SurfaceMesh run(const std::vector<T>& values, const GridMeshOptions& opt, const Grid& g,
                const CubeFlatTable& ft, GridMeshStats& st) {
  SurfaceMesh mesh;
  const auto report = [&](double f) {
    if (opt.progress) opt.progress(f);
  };
  Labeler<T> lab;
  if (!make_labeler<T>(opt.isovalue, !ft.ternary, lab)) return mesh;
  const T* V = values.data();
  const double iso = opt.isovalue;
  constexpr bool kMayBeBad = std::is_floating_point_v<T>;

  Mesher M{g, ft, opt, {}, {}, {}, {}, {}, {}, {}};
  const i64 nrows = g.ny * g.nz;
  big_resize(M.F, static_cast<std::size_t>(g.rb * nrows));
  big_resize(M.rows, static_cast<std::size_t>(nrows));

  // ---- pass 1: labels and row summaries
  auto t0 = Clock::now();
  for_slabs(0, g.nz, [&](i64 k) {
    // labels one byte each first (a loop the compiler vectorises), then packed 8 at a time
    std::vector<std::uint8_t> lb(static_cast<std::size_t>(32 * g.lw), 0);
    for (i64 j = 0; j < g.ny; ++j) {
      const i64 o = g.idx(0, j, k);
      std::uint8_t* R = M.F.data() + g.rb * g.row(j, k);
      const T* src = V + o;
      std::uint8_t* L = lb.data();
      for (i64 x = 0; x < g.nx; ++x) L[x] = lab(src[x]);
      i64 c0 = 0;
#if defined(__SSE2__)
      // 64 labels -> 16 bytes: in each 32-bit lane b0 | b1<<8 | b2<<16 | b3<<24 (each <= 3)
      // becomes b0 | b1<<2 | b2<<4 | b3<<6 in its low byte, then two packs gather the bytes.
      for (; 8 * (c0 + 8) <= 32 * g.lw; c0 += 8) {
        __m128i t[4];
        for (int h = 0; h < 4; ++h) {
          const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(L + 8 * c0 + 16 * h));
          __m128i x = _mm_or_si128(v, _mm_srli_epi32(v, 6));
          x = _mm_or_si128(x, _mm_srli_epi32(x, 12));
          t[h] = _mm_and_si128(x, _mm_set1_epi32(0xFF));
        }
        const __m128i p = _mm_packus_epi16(_mm_packs_epi32(t[0], t[1]), _mm_packs_epi32(t[2], t[3]));
        _mm_storeu_si128(reinterpret_cast<__m128i*>(R + 2 * c0), p);
      }
#endif
      for (i64 c = c0; c < 4 * g.lw; ++c) {
        u64 w8;
        std::memcpy(&w8, L + 8 * c, 8);
        w8 = (w8 | (w8 >> 6)) & 0x000F000F000F000Full;
        w8 = (w8 | (w8 >> 12)) & 0x000000FF000000FFull;
        w8 = (w8 | (w8 >> 24)) & 0xFFFFull;
        const auto v16 = static_cast<std::uint16_t>(w8);
        std::memcpy(R + 2 * c, &v16, 2);
      }
      M.rows[static_cast<std::size_t>(g.row(j, k))] = summarize_row(R, g.nx, g.lw, kMayBeBad);
    }
  });
  st.label_s = seconds_since(t0);
  report(0.15);

  // ---- pass 2: SnapMC, decisions from the original values only
  if (opt.snap > 0) {
    t0 = Clock::now();
    // Phase A reads the original labels only and records decisions in a bitset (one bit per
    // vertex, rows word-aligned); phase B applies them. Candidates are found a word (32 x) at a
    // time: strict vertices with a bipolar incident edge in the original labels.
    std::vector<u64> snapbits;
    big_resize(snapbits, static_cast<std::size_t>(nrows * g.words));
    std::atomic<u64> snapped{0};
    const double gamma = opt.snap;
    for_slabs(0, g.nz, [&](i64 k) {
      u64 local = 0;
      for (i64 j = 0; j < g.ny; ++j) {
        const i64 r = g.row(j, k);
        const RowInfo* nb[5];
        int n = 0;
        nb[n++] = &M.rows[static_cast<std::size_t>(r)];
        if (j > 0) nb[n++] = &M.rows[static_cast<std::size_t>(r - 1)];
        if (j + 1 < g.ny) nb[n++] = &M.rows[static_cast<std::size_t>(r + 1)];
        if (k > 0) nb[n++] = &M.rows[static_cast<std::size_t>(r - g.ny)];
        if (k + 1 < g.nz) nb[n++] = &M.rows[static_cast<std::size_t>(r + g.ny)];
        const Span sp = strict_span(nb, n, g.nx);
        if (sp.s > sp.e) continue;
        const i64 o = g.idx(0, j, k);
        const std::uint8_t* R = M.F.data() + g.rb * r;
        const std::uint8_t* Rn[4] = {j > 0 ? R - g.rb : nullptr, j + 1 < g.ny ? R + g.rb : nullptr,
                                     k > 0 ? R - g.rb * g.ny : nullptr, k + 1 < g.nz ? R + g.rb * g.ny : nullptr};
        u64* sb = snapbits.data() + r * g.words;
        for (i64 w = sp.s >> 5; w <= (sp.e >> 5); ++w) {
          const u64 a = load_word(R, w);
          const u64 left = (a << 2) | (w > 0 ? load_word(R, w - 1) >> 62 : 0);
          const u64 right = (a >> 2) | (w + 1 < g.lw ? load_word(R, w + 1) << 62 : 0);
          // which incident edges are bipolar, per direction (-x, +x, -y, +y, -z, +z)
          u64 dm[6] = {bip_mask(a, left), bip_mask(a, right), 0, 0, 0, 0};
          for (int q = 0; q < 4; ++q)
            if (Rn[q]) dm[2 + q] = bip_mask(a, load_word(Rn[q], w));
          const u64 cand = dm[0] | dm[1] | dm[2] | dm[3] | dm[4] | dm[5];
          for_lanes(cand & lane_range(w, sp.s, sp.e), w, [&](i64 x) {
            const u64 bit = u64{1} << (2 * (x & 31));
            const double fu = static_cast<double>(V[o + x]);
            // one bipolar incident edge: neighbour at linear offset d, u is its lower endpoint iff up
            const auto test = [&](i64 d, bool up, double L) {
              const double fn = static_cast<double>(V[o + x + d]);
              // Division-free answer away from the threshold: the formula below computes the
              // crossing's fraction from u, |iso-fu|/|fn-fu| in (0,1), within a few ulps of 1,
              // so it can only disagree with exact arithmetic within 1e-12 of gamma. Only such a
              // near tie evaluates it; it is the one the snap-back winner search uses, and the
              // two must agree bit for bit.
              const double du = std::abs(iso - fu), D = std::abs(fn - fu);
              if (du < (gamma - 1e-12) * D) return true;
              if (du > (gamma + 1e-12) * D) return false;
              const double t = up ? (iso - fu) / (fn - fu) : (iso - fn) / (fu - fn);
              return (up ? t : 1.0 - t) * L < gamma * L;
            };
            const bool snap = (x > 0 && (dm[0] & bit) && test(-1, false, g.sp[0])) ||
                              (x + 1 < g.nx && (dm[1] & bit) && test(1, true, g.sp[0])) ||
                              ((dm[2] & bit) && test(-g.nx, false, g.sp[1])) || ((dm[3] & bit) && test(g.nx, true, g.sp[1])) ||
                              ((dm[4] & bit) && test(-g.sxy, false, g.sp[2])) || ((dm[5] & bit) && test(g.sxy, true, g.sp[2]));
            if (snap) {
              sb[x >> 6] |= u64{1} << (x & 63);
              ++local;
            }
          });
        }
      }
      snapped += local;
    });
    for_slabs(0, g.nz, [&](i64 k) {
      for (i64 j = 0; j < g.ny; ++j) {
        const i64 r = g.row(j, k);
        const u64* sb = snapbits.data() + r * g.words;
        std::uint8_t* R = M.F.data() + g.rb * r;
        bool changed = false;
        for (i64 w = 0; w < g.words; ++w)
          for (u64 m = sb[w]; m; m &= m - 1) {
            set_label(R, 64 * w + std::countr_zero(m), kZeroCode);
            changed = true;
          }
        if (changed) M.rows[static_cast<std::size_t>(r)] = summarize_row(R, g.nx, g.lw, kMayBeBad);
      }
    });
    st.snapped_vertices = snapped.load();
    st.snap_s = seconds_since(t0);
  }
  report(0.3);

  // ---- pass 3: used '=' vertices, iso-vertex counts per row, triangle counts per cell row
  t0 = Clock::now();
  big_resize(M.used, static_cast<std::size_t>(nrows * g.words));
  big_resize(M.vcount, static_cast<std::size_t>(nrows));
  big_resize(M.tcount, static_cast<std::size_t>(nrows));
  std::atomic<u64> a_skipped{0}, a_dup{0}, a_bnd{0};
  // 3a: cell rows. A '=' vertex is an iso-vertex when a triangle of an owned cell uses it: each
  // cell marks the corners its triangles use (one pass over the cells instead of a search over
  // the 8 cells of every '=' vertex). Vertex rows on a slab's z planes are shared with the next
  // slab, so the marks go in with an atomic OR per non-zero word (OR commutes: deterministic).
  for_slabs(g.lo[2], g.hi[2] + 1, [&](i64 k) {
    CellExtra ex;
    u64 skipped = 0;
    std::vector<u64> acc(static_cast<std::size_t>(4 * g.words + 1), 0);
    for (i64 j = g.lo[1]; j <= g.hi[1]; ++j) {
      M.tcount[static_cast<std::size_t>(g.row(j, k))] = M.count_cell_row(j, k, ex, skipped, acc.data());
      for (int q = 0; q < 4; ++q) {
        u64* dst = M.used.data() + g.row(j + (q & 1), k + (q >> 1)) * g.words;
        u64* src = acc.data() + q * g.words;
        for (i64 w = 0; w < g.words; ++w)
          if (src[w]) {
            std::atomic_ref<u64>(dst[w]).fetch_or(src[w], std::memory_order_relaxed);
            src[w] = 0;
          }
      }
    }
    a_skipped += skipped;
    a_dup += ex.dup_pairs;
    a_bnd += ex.bnd_tris;
  });
  // 3b: iso-vertex counts per vertex row
  for_slabs(g.lo[2], g.hi[2] + 2, [&](i64 k) {
    for (i64 j = g.lo[1]; j <= g.hi[1] + 1; ++j) {
      auto& cnt = M.vcount[static_cast<std::size_t>(g.row(j, k))];
      M.for_each_item(j, k, [&](int kind, i64) { ++cnt[static_cast<std::size_t>(kind)]; });
    }
  });
  st.skipped_nonfinite_cells = a_skipped.load();
  st.duplicate_pairs = a_dup.load();
  st.boundary_triangles = a_bnd.load();
  st.count_s = seconds_since(t0);
  report(0.5);

  // ---- prefix sums over rows (k, then j): ids never depend on thread timing
  t0 = Clock::now();
  big_resize(M.vbase, static_cast<std::size_t>(nrows));
  big_resize(M.tbase, static_cast<std::size_t>(nrows));
  i64 nv = 0, nt = 0;
  for (i64 k = g.lo[2]; k <= g.hi[2] + 1; ++k)
    for (i64 j = g.lo[1]; j <= g.hi[1] + 1; ++j) {
      const auto r = static_cast<std::size_t>(g.row(j, k));
      M.vbase[r] = nv;
      const auto& c = M.vcount[r];
      nv += c[0] + c[1] + c[2] + c[3];
      M.tbase[r] = nt;
      nt += M.tcount[r];
    }
  if (nv > static_cast<i64>(std::numeric_limits<std::uint32_t>::max()))
    throw std::length_error("mesh_grid: more than 2^32-1 vertices (" + std::to_string(nv) + ")");
  st.prefix_s = seconds_since(t0);

  // ---- pass 4: triangles
  t0 = Clock::now();
  big_resize(mesh.triangles, static_cast<std::size_t>(nt));
  // Sizing (zero-filling) the vertex arrays is serial: let one task do it while the others write
  // the triangles.
  tbb::task_group sizing;
  sizing.run([&] {
    big_resize(mesh.points, static_cast<std::size_t>(nv));
    if (opt.vertex_keys) big_resize(*opt.vertex_keys, static_cast<std::size_t>(nv));
    if (opt.normals) big_resize(mesh.normals, static_cast<std::size_t>(nv));
  });
  for_slabs(g.lo[2], g.hi[2] + 1, [&](i64 k) {
    for (i64 j = g.lo[1]; j <= g.hi[1]; ++j)
      if (M.tcount[static_cast<std::size_t>(g.row(j, k))] > 0) M.write_cell_row(j, k, mesh.triangles.data());
  });
  sizing.wait();
  st.write_s = seconds_since(t0);
  report(0.7);

  // ---- pass 5: positions (and keys)
  t0 = Clock::now();
  u64* keys = opt.vertex_keys ? opt.vertex_keys->data() : nullptr;
  const std::array<i64, 3> dims{g.nx, g.ny, g.nz};
  const std::array<i64, 3> stride{1, g.nx, g.sxy};
  // crossing fraction from the lower endpoint: the one formula every block uses for an edge
  const auto cross_t = [&](double flo, double fhi) { return (iso - flo) / (fhi - flo); };
  const auto grid_point = [&](i64 x, i64 j, i64 k) {
    return Point3{g.org[0] + static_cast<double>(x + g.off[0]) * g.sp[0],
                  g.org[1] + static_cast<double>(j + g.off[1]) * g.sp[1],
                  g.org[2] + static_cast<double>(k + g.off[2]) * g.sp[2]};
  };
  const auto edge_point = [&](i64 x, i64 j, i64 k, int a, double t) {
    Point3 p = grid_point(x, j, k);
    const std::array<i64, 3> c{x, j, k};
    p[static_cast<std::size_t>(a)] = g.org[static_cast<std::size_t>(a)] +
        (static_cast<double>(c[static_cast<std::size_t>(a)] + g.off[static_cast<std::size_t>(a)]) + t) *
            g.sp[static_cast<std::size_t>(a)];
    return p;
  };
  // The winning original crossing of snapped vertex (x,j,k): among the crossings closer than
  // snap·L (those that made it snap; with anisotropic spacing a crossing on a short edge can be
  // nearer without qualifying), the nearest in world distance, ties to the smaller global id of
  // the other endpoint. Returns {axis, lower corner offset, t}.
  struct Winner {
    int axis = -1;
    bool u_lower = true;
    double t = 0;
  };
  const auto winner = [&](i64 x, i64 j, i64 k) {
    Winner best;
    double bd = std::numeric_limits<double>::infinity();
    std::array<i64, 3> bn{};  // the best crossing's other endpoint (its global id breaks ties)
    const i64 o = g.idx(x, j, k);
    const std::uint8_t lu = lab(V[o]);
    const double fu = static_cast<double>(V[o]);
    const double du = std::abs(iso - fu);
    const std::array<i64, 3> c{x, j, k};
    for (int a = 0; a < 3; ++a)
      for (int up = 0; up < 2; ++up) {
        const auto A = static_cast<std::size_t>(a);
        const i64 ca = c[A] + (up ? 1 : -1);
        if (ca < 0 || ca >= dims[A]) continue;
        const i64 on = o + (up ? 1 : -1) * stride[A];
        if (!bipolar(lu, lab(V[on]))) continue;
        const double fn = static_cast<double>(V[on]);
        // far from the threshold: not one of the crossings that made u snap (see pass 2)
        if (du > (opt.snap + 1e-12) * std::abs(fn - fu)) continue;
        const double t = up ? cross_t(fu, fn) : cross_t(fn, fu);
        const double L = g.sp[A];
        const double d = (up ? t : 1.0 - t) * L;
        if (!(d < opt.snap * L)) continue;  // only the crossings that made u snap compete
        std::array<i64, 3> cn = c;
        cn[A] = ca;
        if (d < bd || (d == bd && g.gid(cn[0], cn[1], cn[2]) < g.gid(bn[0], bn[1], bn[2]))) {
          bd = d;
          bn = cn;
          best = {a, up == 1, t};
        }
      }
    return best;
  };
  std::atomic<u64> a_nosnapwin{0};
  for_slabs(g.lo[2], g.hi[2] + 2, [&](i64 k) {
    for (i64 j = g.lo[1]; j <= g.hi[1] + 1; ++j) {
      i64 id = M.vbase[static_cast<std::size_t>(g.row(j, k))];
      M.for_each_item(j, k, [&](int kind, i64 x) {
        const i64 o = g.idx(x, j, k);
        Point3 p;
        u64 key;
        if (kind == 0) {
          key = grid_vertex_key(g.gid(x, j, k), 0);
          if (lab(V[o]) == kZeroCode) {
            p = grid_point(x, j, k);
          } else {
            const Winner w = winner(x, j, k);
            if (w.axis < 0) {  // cannot happen: a snapped vertex has a close crossing
              p = grid_point(x, j, k);
              ++a_nosnapwin;
            } else {
              const i64 lx = x - (w.axis == 0 && !w.u_lower), ly = j - (w.axis == 1 && !w.u_lower),
                        lz = k - (w.axis == 2 && !w.u_lower);
              p = edge_point(lx, ly, lz, w.axis, w.t);
            }
          }
        } else {
          const int a = kind - 1;
          const double flo = static_cast<double>(V[o]);
          const double fhi = static_cast<double>(V[o + stride[static_cast<std::size_t>(a)]]);
          p = edge_point(x, j, k, a, cross_t(flo, fhi));
          key = grid_vertex_key(g.gid(x, j, k), kind);
        }
        mesh.points[static_cast<std::size_t>(id)] = p;
        if (keys) keys[id] = key;
        ++id;
      });
    }
  });
  st.position_s = seconds_since(t0);
  report(0.85);

  // ---- pass 6: normals from the central-difference gradient, pointing to the '-' side (the
  // side the triangles face, for a TowardNegative table)
  if (opt.normals) {
    t0 = Clock::now();
    const double sign = ft.toward_negative ? -1.0 : 1.0;
    const auto grad = [&](i64 x, i64 j, i64 k) {
      std::array<double, 3> gr{0, 0, 0};
      const std::array<i64, 3> c{x, j, k};
      const i64 o = g.idx(x, j, k);
      const double f0 = static_cast<double>(V[o]);
      for (int a = 0; a < 3; ++a) {
        const auto A = static_cast<std::size_t>(a);
        const bool hm = c[A] > 0 && std::isfinite(static_cast<double>(V[o - stride[A]]));
        const bool hp = c[A] + 1 < dims[A] && std::isfinite(static_cast<double>(V[o + stride[A]]));
        const double fm = hm ? static_cast<double>(V[o - stride[A]]) : f0;
        const double fp = hp ? static_cast<double>(V[o + stride[A]]) : f0;
        const double h = static_cast<double>(static_cast<int>(hm) + static_cast<int>(hp)) * g.sp[A];
        gr[A] = h > 0 ? (fp - fm) / h : 0.0;
      }
      return gr;
    };
    for_slabs(g.lo[2], g.hi[2] + 2, [&](i64 k) {
      for (i64 j = g.lo[1]; j <= g.hi[1] + 1; ++j) {
        i64 id = M.vbase[static_cast<std::size_t>(g.row(j, k))];
        M.for_each_item(j, k, [&](int kind, i64 x) {
          std::array<double, 3> gr;
          if (kind == 0) {
            // snapped vertices too: their crossing is within snap·L of the grid vertex
            gr = grad(x, j, k);
          } else {
            const int a = kind - 1;
            const i64 o = g.idx(x, j, k);
            const double t = cross_t(static_cast<double>(V[o]),
                                     static_cast<double>(V[o + stride[static_cast<std::size_t>(a)]]));
            const auto g0 = grad(x, j, k);
            const auto g1 = grad(x + (a == 0), j + (a == 1), k + (a == 2));
            for (int d = 0; d < 3; ++d)
              gr[static_cast<std::size_t>(d)] = (1 - t) * g0[static_cast<std::size_t>(d)] + t * g1[static_cast<std::size_t>(d)];
          }
          const double len = std::sqrt(gr[0] * gr[0] + gr[1] * gr[1] + gr[2] * gr[2]);
          const double s = len > 0 ? sign / len : 0.0;
          mesh.normals[static_cast<std::size_t>(id)] = {static_cast<float>(gr[0] * s), static_cast<float>(gr[1] * s),
                                                        static_cast<float>(gr[2] * s)};
          ++id;
        });
      }
    });
    st.normals_s = seconds_since(t0);
  }
  report(1.0);
  return mesh;
}

}  // namespace

SurfaceMesh mesh_grid(const Volume& volume, const GridMeshOptions& options, GridMeshStats* stats) {
  const auto t_start = Clock::now();
  if (!options.table) throw std::invalid_argument("mesh_grid: a cube table is required (GridMeshOptions::table)");
  if (!std::isfinite(options.isovalue)) throw std::invalid_argument("mesh_grid: the isovalue must be finite");
  if (!(options.snap >= 0.0 && options.snap <= 0.5))
    throw std::invalid_argument("mesh_grid: snap parameter must be in [0, 0.5], got " + std::to_string(options.snap));
  const auto ft_ptr = detail::cached_flat_table(*options.table);
  const CubeFlatTable& ft = *ft_ptr;
  if (options.snap > 0 && !ft.ternary)
    throw std::invalid_argument("mesh_grid: snapping (snap > 0) needs a ternary (extended) table");
  if (volume.num_points() < 0 || std::visit([](const auto& v) { return static_cast<i64>(v.size()); }, volume.values) != volume.num_points())
    throw std::invalid_argument("mesh_grid: the volume has " +
                                std::to_string(std::visit([](const auto& v) { return v.size(); }, volume.values)) +
                                " values for dims " + std::to_string(volume.dims[0]) + "x" + std::to_string(volume.dims[1]) +
                                "x" + std::to_string(volume.dims[2]));
  for (int a = 0; a < 3; ++a)
    if (!(volume.spacing[static_cast<std::size_t>(a)] > 0) || !std::isfinite(volume.spacing[static_cast<std::size_t>(a)]))
      throw std::invalid_argument("mesh_grid: spacing must be positive and finite");

  Grid g;
  g.nx = volume.dims[0];
  g.ny = volume.dims[1];
  g.nz = volume.dims[2];
  g.sxy = g.nx * g.ny;
  g.org = volume.origin;
  g.sp = volume.spacing;
  g.off = options.block.offset;
  g.gd = options.block.global_dims;
  const bool whole = g.gd == std::array<i64, 3>{0, 0, 0};
  if (whole) {
    if (g.off != std::array<i64, 3>{0, 0, 0})
      throw std::invalid_argument("mesh_grid: a block offset needs block.global_dims");
    g.gd = volume.dims;
  }
  if (options.block.ghost < 0) throw std::invalid_argument("mesh_grid: block.ghost must be >= 0");
  const std::array<i64, 3> dims = volume.dims;
  bool empty = false;
  for (int a = 0; a < 3; ++a) {
    const auto A = static_cast<std::size_t>(a);
    if (g.off[A] < 0 || g.off[A] + dims[A] > g.gd[A])
      throw std::invalid_argument("mesh_grid: block offset " + std::to_string(g.off[A]) + " + dims " +
                                  std::to_string(dims[A]) + " exceeds global dims " + std::to_string(g.gd[A]) +
                                  " along axis " + std::to_string(a));
    g.lo[A] = g.off[A] > 0 ? options.block.ghost : 0;
    g.hi[A] = dims[A] - 2 - (g.off[A] + dims[A] < g.gd[A] ? options.block.ghost : 0);
    if (dims[A] < 2 || g.hi[A] < g.lo[A]) empty = true;
  }
  g.words = (g.nx + 63) / 64;
  g.lw = (g.nx + 31) / 32;
  g.rb = 8 * g.lw;

  GridMeshStats st;
  SurfaceMesh mesh;
  if (options.vertex_keys) options.vertex_keys->clear();
  if (!empty) {
    const auto body = [&] {
      return std::visit([&](const auto& vals) { return run(vals, options, g, ft, st); }, volume.values);
    };
    if (options.threads > 0) {
      tbb::task_arena arena(options.threads);
      mesh = arena.execute(body);
    } else {
      mesh = body();
    }
  }
  st.triangles = mesh.triangles.size();
  st.vertices = mesh.points.size();
  st.mesh_s = seconds_since(t_start);
  if (stats) *stats = st;
  return mesh;
}

}  // namespace snapmc::mesher
