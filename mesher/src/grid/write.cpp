// Pass 4: every cell row writes its triangles at its prefix-sum offset, turning the table's
// cube-local slots into vertex ids with running counters (no search, no hash).

#include <tbb/task_group.h>

#include "grid/cells.hpp"
#include "grid/passes.hpp"

namespace snapmc::mesher::grid {
namespace {

/// Bit 4a+q (slot 8+4a+q minus 8) for every bipolar cube edge of corner labels L.
unsigned bipolar_edges(const std::uint8_t L[8]) {
  unsigned emask = 0;
  for (int a = 0; a < 3; ++a)
    for (int q = 0; q < 4; ++q) {
      const int l0 = detail::edge_slot_lower_corner(a, q);
      if (bipolar(L[l0], L[l0 | (1 << a)])) emask |= 1u << (4 * a + q);
    }
  return emask;
}

/// Writes the triangles of cell row (j,k) from `out`; returns how many it wrote.
i64 write_cell_row(const State& s, i64 j, i64 k, std::array<std::uint32_t, 3>* out) {
  const CellRow cr = cell_row(s, j, k);
  if (cr.cs >= cr.ce) return 0;
  const CubeFlatTable& ft = s.ft;
  // The next vertex id of every iso-vertex kind a cell of the row can use: '=' vertices and
  // x-edges of its 4 vertex rows, y-edges of its rows at dy = 0, z-edges of its rows at dz = 0.
  // Advanced cell by cell, they are the ids of the cell's left column. Plain local arrays (not a
  // struct with methods): GCC then keeps them in registers.
  i64 eqc[4], xc[4], yc[2], zc[2];
  for (int q = 0; q < 4; ++q) {
    const auto& cnt = s.vcount[cr.r[q]];
    const i64 b = s.vbase[cr.r[q]];
    eqc[q] = b;
    xc[q] = b + cnt[kEqVertex];
    if (q == 0 || q == 2) yc[q >> 1] = b + cnt[kEqVertex] + cnt[kXEdge];
    if (q == 0 || q == 1) zc[q] = b + cnt[kEqVertex] + cnt[kXEdge] + cnt[kYEdge];
  }
  std::array<std::uint32_t, 3>* const first = out;
  SlotTri buf[kMaxCellTris];
  CellExtra ex;  // counted in pass 3 already
  CodeCursor code_of{cr};
  for_each_nontrivial_cell(s, cr, [&](i64 c) {
    const int code = code_of(c);
    const SlotTri* st = nullptr;
    int nt = 0;
    unsigned emask = 0;
    const bool kept = s.cell_kept(c, j, k);
    if (is_fast_cell(s, cr, code, c)) {
      emask = ft.edge_mask[code];
      if (kept) {
        nt = ft.info[code];
        st = ft.tris.data() + ft.offset[code];
      }
    } else {
      std::uint8_t L[8];
      int cd = 0;
      const bool finite = gather_code(s, c, j, k, L, cd);
      emask = bipolar_edges(L);  // a skipped cell's edges still carry their crossings' ids
      if (finite && kept) {
        nt = emit_special(s, {c, j, k}, L, cd, buf, ex);
        st = buf;
      }
    }
    if (nt > 0) {
      const std::uint32_t u1[4] = {s.is_used(cr.r[0], c), s.is_used(cr.r[1], c), s.is_used(cr.r[2], c),
                                   s.is_used(cr.r[3], c)};
      // the id of every slot (grid_table.hpp), straight-line (a branch per triangle corner on the
      // slot's kind mispredicts), then the triangles are plain lookups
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
    // past cell c: its left column's iso-vertices (used '=' corners, bipolar edges)
    for (int q = 0; q < 4; ++q) {
      eqc[q] += s.is_used(cr.r[q], c);
      xc[q] += (emask >> q) & 1u;
    }
    yc[0] += (emask >> 4) & 1u;
    yc[1] += (emask >> 6) & 1u;
    zc[0] += (emask >> 8) & 1u;
    zc[1] += (emask >> 10) & 1u;
  });
  return out - first;
}

}  // namespace

void write_pass(const State& s, const Totals& totals, SurfaceMesh& mesh) {
  const Grid& g = s.g;
  const GridMeshOptions& opt = s.opt;
  big_resize(mesh.triangles, totals.triangles);
  // Sizing (zero-filling) the vertex arrays is serial: let one task do it while the others write
  // the triangles. The points and normals get room for the copies repair::make_manifold appends
  // in place (a few % of the vertices on noisy volumes).
  tbb::task_group sizing;
  sizing.run([&] {
    const i64 room = totals.vertices / 8;
    big_resize(mesh.points, totals.vertices, room);
    if (opt.vertex_keys) big_resize(*opt.vertex_keys, totals.vertices);
    if (opt.normals) big_resize(mesh.normals, totals.vertices, room);
  });
  for_slabs(g.lo[2], g.hi[2] + 1, [&](i64 k) {
    for (i64 j = g.lo[1]; j <= g.hi[1]; ++j) {
      const i64 r = g.row(j, k);
      if (s.tcount[r] == 0) continue;
      [[maybe_unused]] const i64 written = write_cell_row(s, j, k, mesh.triangles.data() + s.tbase[r]);
      assert(written == s.tcount[r]);  // the count pass and this one agree cell for cell
    }
  });
  sizing.wait();
}

}  // namespace snapmc::mesher::grid
