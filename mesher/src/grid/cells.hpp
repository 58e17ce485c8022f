#pragma once
// Reading a cell row (the cells between vertex rows (j,k), (j+1,k), (j,k+1), (j+1,k+1)): entry
// codes, the skip over uniform cells, the one fast-path test the count and write passes share, and
// the cells off the fast path (§5 boundary triangles and flat duplicates, rules in cell_rules.hpp).

#include "detail/cell_rules.hpp"
#include "grid/state.hpp"

namespace snapmc::mesher::grid {

/// Upper bound on the triangles of one cell, its §5 boundary triangles included (buffer size).
inline constexpr int kMaxCellTris = 64;

/// The 4 vertex rows of a cell row (q = dy | dz<<1) and its cells [cs, ce) that may be non-trivial.
struct CellRow {
  PRow R[4];
  i64 r[4];
  i64 cs, ce;
  i64 xb0, xb1;  ///< local x of the cells on the global -x / +x boundary (possibly outside the volume)
  bool special;  ///< a corner row has a non-finite value, or the row lies on the global y/z boundary
};

[[nodiscard]] inline CellRow cell_row(const State& s, i64 j, i64 k) {
  const Grid& g = s.g;
  CellRow cr{};
  const RowInfo* ri[4];
  cr.special = false;
  for (int q = 0; q < 4; ++q) {
    cr.r[q] = g.row(j + (q & 1), k + (q >> 1));
    cr.R[q] = s.prow(cr.r[q]);
    ri[q] = &s.rows[cr.r[q]];
    cr.special |= ri[q]->nonfinite != 0;
  }
  const Span sp = strict_span(ri, 4, g.nx);
  cr.cs = std::max(sp.s, g.lo[0]);
  cr.ce = std::min(sp.e, g.hi[0] + 1);
  cr.xb0 = -g.off[0];
  cr.xb1 = g.gd[0] - 2 - g.off[0];
  const i64 gj = j + g.off[1], gk = k + g.off[2];
  cr.special |= gj == 0 || gj == g.gd[1] - 2 || gk == 0 || gk == g.gd[2] - 2;
  return cr;
}

/// Entry index of the 4 labels of column x of a cell row (x = c is a cell's left column, c+1 its
/// right one): the ternary digits of corners dy | dz<<1 at weights 1, 9, 81, 729.
[[nodiscard]] inline int column_code(const CellRow& cr, i64 x) {
  return cr.R[0][x] + 9 * cr.R[1][x] + 81 * cr.R[2][x] + 729 * cr.R[3][x];
}

/// Entry index of the cells of a row visited in increasing x: a cell's right column is the next
/// one's left, so consecutive cells read 4 labels instead of 8.
struct CodeCursor {
  const CellRow& cr;
  i64 next = -2;  ///< the cell whose left column is `col_next`
  int col_next = 0;
  int operator()(i64 c) {
    const int left = c == next ? col_next : column_code(cr, c);
    col_next = column_code(cr, c + 1);
    next = c + 1;
    return left + 3 * col_next;
  }
};

/// Whether cell c with entry `code` takes the fast path: its triangles are the table entry's, as
/// they are, with no boundary triangles and no duplicate check (no non-finite corner row, not on
/// the global boundary, not a flat entry). The count and write passes must agree on this cell for
/// cell, or the write pass writes past its row's prefix-sum slot: both call this.
[[nodiscard]] inline bool is_fast_cell(const State& s, const CellRow& cr, int code, i64 c) {
  return !cr.special && !(s.ft.info[code] & 0x80) && c != cr.xb0 && c != cr.xb1;
}

/// Calls fn(c) for every cell of the row in [cs, ce) that is not uniformly '-' or '+' (such a
/// cell has no triangle, no crossing and no '=' corner, so skipping it changes nothing).
template <class Fn>
void for_each_nontrivial_cell(const State& s, const CellRow& cr, Fn&& fn) {
  if (cr.cs >= cr.ce) return;
  const i64 lw = s.g.lw;
  // u(w): lanes whose 4 labels (one per row) are equal and strict
  const auto u = [&](i64 w) {
    if (w >= lw) return u64{0};
    const u64 a = load_word(cr.R[0].p, w);
    return strict_mask(a) & same_mask(a, load_word(cr.R[1].p, w)) & same_mask(a, load_word(cr.R[2].p, w)) &
           same_mask(a, load_word(cr.R[3].p, w));
  };
  const i64 w0 = cr.cs >> 5, w1 = (cr.ce - 1) >> 5;
  u64 uw = u(w0);
  for (i64 w = w0; w <= w1; ++w) {
    const u64 un = u(w + 1);
    const u64 a = load_word(cr.R[0].p, w);
    // trivial: this column and the next (lane x+1) uniformly strict, with the same label
    const u64 trivial = uw & ((uw >> 2) | (un << 62)) & same_mask(a, next_lanes(cr.R[0].p, w, lw));
    for_lanes(~trivial & lane_range(w, cr.cs, cr.ce - 1), w, fn);
    uw = un;
  }
}

/// The 8 corner labels of cell (cx,cy,cz) and their ternary entry index `cd`; false if a corner is
/// non-finite (the cell is skipped).
inline bool gather_code(const State& s, i64 cx, i64 cy, i64 cz, std::uint8_t L[8], int& cd) {
  bool bad = false;
  cd = 0;
  for (int q = 0; q < 8; ++q) {
    L[q] = s.prow(s.g.row(cy + ((q >> 1) & 1), cz + (q >> 2)))[cx + (q & 1)];
    bad |= L[q] == kInvalidCode;
    cd += L[q] * kPow3[q];
  }
  return !bad;
}

/// Whether the neighbour of cell c across its flat face `flat` exists in this volume and is flat
/// on the same face (seen from its side): the two cells emit the same triangles, reversed.
inline bool neighbour_flat_on_same_face(const State& s, const std::array<i64, 3>& c, int flat) {
  const int a = flat >> 1, side = flat & 1;
  std::array<i64, 3> n = c;
  n[a] += side ? 1 : -1;
  if (n[a] < 0 || n[a] + 1 >= s.g.dims()[a] || !s.cell_kept(n[0], n[1], n[2])) return false;
  std::uint8_t NL[8];
  int ncode = 0;
  return gather_code(s, n[0], n[1], n[2], NL, ncode) && s.ft.flat_face[ncode] == (flat ^ 1);
}

/// Triangles (slots) of a cell off the fast path: on the global boundary and/or with a flat
/// entry. `code` has no kInvalidCode digit. Writes at most kMaxCellTris to `out`, returns the
/// count. Inline: on small or thin grids many cells are boundary cells, and a call per cell costs
/// there.
inline int emit_special(const State& s, const std::array<i64, 3>& c, const std::uint8_t L[8], int code,
                        SlotTri* out, CellExtra& ex) {
  const CubeFlatTable& ft = s.ft;
  const detail::Duplicates policy = s.opt.duplicates;
  const int flat = ft.flat_face[code];
  const int ntri = ft.ntri(code);
  bool keep_cell = true;
  SlotTri bt[16];
  int nb = 0;
  bool flat_on_boundary = false;
  for (int f = 0; f < 6; ++f) {
    if (!s.g.bnd_face(c, f)) continue;
    if (f == flat) flat_on_boundary = true;
    if (!s.opt.boundary_triangles) continue;
    const int a = f >> 1, side = f & 1;
    int bcode = 0;  // the face's labels, the other corners '-'
    bool any_plus = false;
    for (int q = 0; q < 8; ++q)
      if (((q >> a) & 1) == side) {
        bcode += L[q] * kPow3[q];
        any_plus |= L[q] == kPosCode;
      }
    const int bc = ft.bnd_count[f][bcode];
    if (!detail::boundary_facet_has_triangles(any_plus, bc > 0)) continue;
    if (f == flat) {  // the cell's flat patch and the boundary square coincide
      ex.dup_pairs += ntri;
      if (ex.flats) ex.flats->push_back({s.g.idx(c[0], c[1], c[2]), f});
      keep_cell = keep_cell && detail::keep_flat_copy(policy, /*lower=*/true);
      if (!detail::keep_flat_copy(policy, /*lower=*/false)) continue;
    }
    assert(nb + bc <= 16);
    const auto o = ft.bnd_offset[f][bcode];
    for (int t = 0; t < bc; ++t) bt[nb++] = ft.bnd_tris[o + t];
  }
  if (flat >= 0 && !flat_on_boundary && neighbour_flat_on_same_face(s, c, flat)) {
    const bool lower = (flat & 1) == 1;  // the flat face is this cell's upper one: it is the lower cell
    if (lower) {                         // counted once, at the lower cell
      ex.dup_pairs += ntri;
      if (ex.flats) ex.flats->push_back({s.g.idx(c[0], c[1], c[2]), flat});
    }
    keep_cell = detail::keep_flat_copy(policy, lower);
  }
  assert(ntri + nb <= kMaxCellTris);
  int k = 0;
  if (keep_cell)
    for (auto t = ft.offset[code]; t < ft.offset[code + 1]; ++t) out[k++] = ft.tris[t];
  for (int t = 0; t < nb; ++t) out[k++] = bt[t];
  ex.bnd_tris += nb;
  return k;
}

}  // namespace snapmc::mesher::grid
