// The cells off the fast path: §5 boundary triangles and flat duplicates (rules in cell_rules.hpp).

#include "grid/cells.hpp"

#include "detail/cell_rules.hpp"

namespace snapmc::mesher::grid {
namespace {

/// Whether the neighbour of cell c across its flat face `flat` exists in this volume and is flat
/// on the same face (seen from its side): the two cells emit the same triangles, reversed.
bool neighbour_flat_on_same_face(const State& s, const std::array<i64, 3>& c, int flat) {
  const int a = flat >> 1, side = flat & 1;
  std::array<i64, 3> n = c;
  n[a] += side ? 1 : -1;
  if (n[a] < 0 || n[a] + 1 >= s.g.dims()[a]) return false;
  std::uint8_t NL[8];
  int ncode = 0;
  return gather_code(s, n[0], n[1], n[2], NL, ncode) && s.ft.flat_face[ncode] == (flat ^ 1);
}

}  // namespace

int emit_special(const State& s, const std::array<i64, 3>& c, const std::uint8_t L[8], int code, SlotTri* out,
                 CellExtra& ex) {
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
      keep_cell = keep_cell && detail::keep_flat_copy(policy, /*lower=*/true);
      if (!detail::keep_flat_copy(policy, /*lower=*/false)) continue;
    }
    assert(nb + bc <= 16);
    const auto o = ft.bnd_offset[f][bcode];
    for (int t = 0; t < bc; ++t) bt[nb++] = ft.bnd_tris[o + t];
  }
  if (flat >= 0 && !flat_on_boundary && neighbour_flat_on_same_face(s, c, flat)) {
    const bool lower = (flat & 1) == 1;  // the flat face is this cell's upper one: it is the lower cell
    if (lower) ex.dup_pairs += ntri;     // counted once, at the lower cell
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
