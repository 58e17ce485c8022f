// Pass 3: triangle counts per cell row with the '=' corners they use, iso-vertex counts per vertex
// row; then the prefix sums that give every row its first ids.

#include <atomic>
#include <limits>
#include <stdexcept>
#include <string>

#include "grid/cells.hpp"
#include "grid/items.hpp"
#include "grid/passes.hpp"

namespace snapmc::mesher::grid {
namespace {

/// Sets the bits of `corners` (corner q = dx | dy<<1 | dz<<2 of cell c) in `acc`: 4 rows of
/// `words` words, vertex rows q>>1 = dy | dz<<1. Bits 2r, 2r+1 of `corners` are row r's corners at
/// x = c, c+1. No loop over the set bits (its exit mispredicts); `acc` has a spare word after its
/// last row for the carry of c+1 past a word.
inline void mark_corners(u64* acc, i64 words, i64 c, unsigned corners) {
  const auto sh = static_cast<unsigned>(c & 63);
  const u64 carry = sh == 63 ? 1u : 0u;
  u64* a = acc + (c >> 6);
  for (int r = 0; r < 4; ++r, a += words) {
    const u64 m2 = (corners >> (2 * r)) & 3u;
    a[0] |= m2 << sh;
    a[1] |= (m2 >> 1) & carry;
  }
}

/// Triangles of cell row (j,k) (and its stats). Marks the '=' corners its triangles use in
/// `acc`: 4 rows of g.words words (and one spare), vertex rows (j,k), (j+1,k), (j,k+1),
/// (j+1,k+1), which the caller ORs into `used` and clears.
i64 count_cell_row(const State& s, i64 j, i64 k, CellExtra& ex, u64& skipped, u64* acc) {
  const CellRow cr = cell_row(s, j, k);
  if (cr.cs >= cr.ce) return 0;
  const CubeFlatTable& ft = s.ft;
  const i64 words = s.g.words;  // a local: the u64 stores into `acc` may alias an i64 member
  i64 n = 0;
  SlotTri out[kMaxCellTris];
  CodeCursor code_of{cr};
  for_each_nontrivial_cell(s, cr, [&](i64 c) {
    const int code = code_of(c);
    if (!s.cell_kept(c, j, k)) return;
    if (is_fast_cell(s, cr, code, c)) {
      n += ft.info[code];
      mark_corners(acc, words, c, ft.corner_used[code]);
      return;
    }
    std::uint8_t L[8];
    int cd = 0;
    if (!gather_code(s, c, j, k, L, cd)) {
      ++skipped;
      return;
    }
    const int nt = emit_special(s, {c, j, k}, L, cd, out, ex);
    unsigned corners = 0;
    for (int t = 0; t < nt; ++t)
      for (auto sl : out[t])
        if (sl < 8) corners |= 1u << sl;
    mark_corners(acc, words, c, corners);
    n += nt;
  });
  return n;
}

/// ORs the 4 rows of marks in `acc` into s.used for the vertex rows of cell row (j,k), and clears
/// them. Vertex rows on a slab's z planes are shared with the next slab, so the marks go in with
/// an atomic OR per non-zero word (OR commutes: deterministic).
void flush_marks(State& s, i64 j, i64 k, u64* acc) {
  const Grid& g = s.g;
  for (int q = 0; q < 4; ++q) {
    u64* dst = s.used.data() + g.row(j + (q & 1), k + (q >> 1)) * g.words;
    u64* src = acc + q * g.words;
    for (i64 w = 0; w < g.words; ++w)
      if (src[w]) {
        std::atomic_ref<u64>(dst[w]).fetch_or(src[w], std::memory_order_relaxed);
        src[w] = 0;
      }
  }
}

}  // namespace

void count_pass(State& s, GridMeshStats& st) {
  const Grid& g = s.g;
  big_resize(s.used, g.num_rows() * g.words);
  big_resize(s.vcount, g.num_rows());
  big_resize(s.tcount, g.num_rows());
  std::atomic<u64> a_skipped{0}, a_dup{0}, a_bnd{0};
  // keep_components: the flat duplicate faces, per cell slab, joined in slab order afterwards
  const bool list_flats = !s.protect.empty();
  std::vector<std::vector<FlatFace>> flats(list_flats ? static_cast<std::size_t>(g.nz) : 0);
  // 3a: cell rows. A '=' vertex is an iso-vertex when a triangle of an owned cell uses it: each
  // cell marks the corners its triangles use (one pass over the cells instead of a search over
  // the 8 cells of every '=' vertex).
  for_slabs(g.lo[2], g.hi[2] + 1, [&](i64 k) {
    CellExtra ex;
    if (list_flats) ex.flats = &flats[static_cast<std::size_t>(k)];
    u64 skipped = 0;
    std::vector<u64> acc(4 * g.words + 1, 0);
    for (i64 j = g.lo[1]; j <= g.hi[1]; ++j) {
      s.tcount[g.row(j, k)] = count_cell_row(s, j, k, ex, skipped, acc.data());
      flush_marks(s, j, k, acc.data());
    }
    a_skipped += skipped;
    a_dup += ex.dup_pairs;
    a_bnd += ex.bnd_tris;
  });
  s.flat_faces.clear();
  for (const auto& v : flats) s.flat_faces.insert(s.flat_faces.end(), v.begin(), v.end());
  // 3b: iso-vertex counts per vertex row (needs every mark of 3a)
  for_slabs(g.lo[2], g.hi[2] + 2, [&](i64 k) {
    for (i64 j = g.lo[1]; j <= g.hi[1] + 1; ++j) {
      auto& cnt = s.vcount[g.row(j, k)];
      for_each_item(s, j, k, [&](int kind, i64) { ++cnt[kind]; });
    }
  });
  st.skipped_nonfinite_cells = a_skipped.load();
  st.duplicate_pairs = a_dup.load();
  st.boundary_triangles = a_bnd.load();
}

Totals prefix_sums(State& s) {
  const Grid& g = s.g;
  big_resize(s.vbase, g.num_rows());
  big_resize(s.tbase, g.num_rows());
  Totals t;
  for (i64 k = g.lo[2]; k <= g.hi[2] + 1; ++k)
    for (i64 j = g.lo[1]; j <= g.hi[1] + 1; ++j) {
      const i64 r = g.row(j, k);
      s.vbase[r] = t.vertices;
      const auto& c = s.vcount[r];
      t.vertices += c[0] + c[1] + c[2] + c[3];
      s.tbase[r] = t.triangles;
      t.triangles += s.tcount[r];
    }
  if (t.vertices > static_cast<i64>(std::numeric_limits<std::uint32_t>::max()))
    throw std::length_error("mesh_grid: more than 2^32-1 vertices (" + std::to_string(t.vertices) + ")");
  return t;
}

}  // namespace snapmc::mesher::grid
