// Pass 2: SnapMC. Phase A reads the original labels and values only and records its decisions in
// a bitset (one bit per vertex, rows word-aligned), so decisions do not cascade; phase B applies
// them to the labels and re-summarises the rows that changed.

#include <atomic>
#include <type_traits>

#include <snapmc/mesher/snap_rule.hpp>

#include "grid/passes.hpp"
#include "grid/points.hpp"

namespace snapmc::mesher::grid {
namespace {

/// The rows around row (j,k) a vertex of it can share an edge with (itself, ±y, ±z); returns
/// how many of the 5 exist.
int neighbour_rows(const State& s, i64 j, i64 k, const RowInfo* nb[5]) {
  const Grid& g = s.g;
  const i64 r = g.row(j, k);
  int n = 0;
  nb[n++] = &s.rows[r];
  if (j > 0) nb[n++] = &s.rows[r - 1];
  if (j + 1 < g.ny) nb[n++] = &s.rows[r + 1];
  if (k > 0) nb[n++] = &s.rows[r - g.ny];
  if (k + 1 < g.nz) nb[n++] = &s.rows[r + g.ny];
  return n;
}

/// Phase A for row (j,k): sets the bit of every vertex that snaps in `sb` (the row's words of
/// the bitset) and returns how many did. Candidates are found a word (32 x) at a time: strict
/// vertices with a bipolar incident edge in the original labels.
template <class T>
u64 decide_row(const State& s, const Field<T>& f, i64 j, i64 k, u64* sb) {
  const Grid& g = s.g;
  const RowInfo* nb[5];
  const int n = neighbour_rows(s, j, k, nb);
  const Span sp = strict_span(nb, n, g.nx);
  if (sp.s > sp.e) return 0;
  const double gamma = s.opt.snap;
  const i64 o = g.idx(0, j, k);
  const std::uint8_t* R = s.prow(g.row(j, k)).p;
  const std::uint8_t* Rn[4] = {j > 0 ? R - g.rb : nullptr, j + 1 < g.ny ? R + g.rb : nullptr,
                               k > 0 ? R - g.rb * g.ny : nullptr, k + 1 < g.nz ? R + g.rb * g.ny : nullptr};
  u64 snapped = 0;
  for (i64 w = sp.s >> 5; w <= (sp.e >> 5); ++w) {
    const u64 a = load_word(R, w);
    // which incident edges are bipolar, per direction (-x, +x, -y, +y, -z, +z)
    u64 dm[6] = {bip_mask(a, prev_lanes(R, w)), bip_mask(a, next_lanes(R, w, g.lw)), 0, 0, 0, 0};
    for (int q = 0; q < 4; ++q)
      if (Rn[q]) dm[2 + q] = bip_mask(a, load_word(Rn[q], w));
    const u64 cand = dm[0] | dm[1] | dm[2] | dm[3] | dm[4] | dm[5];
    for_lanes(cand & lane_range(w, sp.s, sp.e), w, [&](i64 x) {
      const u64 bit = u64{1} << (2 * (x & 31));
      const double fu = f[o + x];
      // the bipolar incident edge to the neighbour at linear offset d: u is its lower end iff up
      const auto test = [&](i64 d, bool up, double L) {
        return snap::qualifies(f.iso, fu, f[o + x + d], up, L, gamma);
      };
      const bool snaps = (x > 0 && (dm[0] & bit) && test(-1, false, g.sp[0])) ||
                         (x + 1 < g.nx && (dm[1] & bit) && test(1, true, g.sp[0])) ||
                         ((dm[2] & bit) && test(-g.nx, false, g.sp[1])) ||
                         ((dm[3] & bit) && test(g.nx, true, g.sp[1])) ||
                         ((dm[4] & bit) && test(-g.sxy, false, g.sp[2])) ||
                         ((dm[5] & bit) && test(g.sxy, true, g.sp[2]));
      if (snaps) {
        sb[x >> 6] |= u64{1} << (x & 63);
        ++snapped;
      }
    });
  }
  return snapped;
}

/// How many bits of `bits` (one per vertex, rows of g.words words) lie on vertices the grid owns
/// (Grid::owned_vertices): a block's ghost layers are counted by the block that owns them.
u64 count_owned(const Grid& g, const std::vector<u64>& bits) {
  const auto [x0, x1] = g.owned_vertices(0);
  const auto [y0, y1] = g.owned_vertices(1);
  const auto [z0, z1] = g.owned_vertices(2);
  std::atomic<u64> n{0};
  for_slabs(z0, z1, [&](i64 k) {
    u64 local = 0;
    for (i64 j = y0; j < y1; ++j)
      for (i64 w = x0 >> 6; w < g.words && 64 * w < x1; ++w) {
        u64 m = bits[static_cast<std::size_t>(g.row(j, k) * g.words + w)];
        if (64 * w < x0) m &= ~u64{0} << (x0 - 64 * w);
        if (64 * w + 64 > x1) m &= (u64{1} << (x1 - 64 * w)) - 1;
        local += static_cast<u64>(std::popcount(m));
      }
    n += local;
  });
  return n.load();
}

/// keep_components: s.snap_back for the vertices of `snapbits`.
template <class T>
void snap_back_points(State& s, const Field<T>& f, const std::vector<u64>& snapbits) {
  const Grid& g = s.g;
  SnapBackPoints& sb = s.snap_back;
  sb.bits = snapbits;
  sb.base.assign(static_cast<std::size_t>(g.num_rows()) + 1, 0);
  for_slabs(0, g.nz, [&](i64 k) {
    for (i64 j = 0; j < g.ny; ++j) {
      const i64 r = g.row(j, k);
      std::uint32_t n = 0;
      for (i64 w = 0; w < g.words; ++w) n += static_cast<std::uint32_t>(std::popcount(snapbits[r * g.words + w]));
      sb.base[r + 1] = n;
    }
  });
  for (i64 r = 0; r < g.num_rows(); ++r) sb.base[r + 1] += sb.base[r];
  sb.point.resize(sb.base[g.num_rows()]);
  for_slabs(0, g.nz, [&](i64 k) {
    for (i64 j = 0; j < g.ny; ++j) {
      const i64 r = g.row(j, k);
      std::uint32_t at = sb.base[r];
      for (i64 w = 0; w < g.words; ++w)
        for (u64 m = snapbits[r * g.words + w]; m; m &= m - 1)
          sb.point[at++] = snapped_point(g, f, s.opt.snap, 64 * w + std::countr_zero(m), j, k);
    }
  });
}

}  // namespace

template <class T>
u64 snap_pass(State& s, const Field<T>& f) {
  const Grid& g = s.g;
  assert(s.opt.snap > 0 && s.ft.ternary);
  std::vector<u64> snapbits;
  big_resize(snapbits, g.num_rows() * g.words);
  for_slabs(0, g.nz, [&](i64 k) {
    for (i64 j = 0; j < g.ny; ++j) decide_row(s, f, j, k, snapbits.data() + g.row(j, k) * g.words);
  });
  const u64 snapped = count_owned(g, snapbits);
  if (s.opt.keep_components) {
    protect_components(s, f, snapbits);
    snap_back_points(s, f, snapbits);
  }
  for_slabs(0, g.nz, [&](i64 k) {
    for (i64 j = 0; j < g.ny; ++j) {
      const i64 r = g.row(j, k);
      const u64* sb = snapbits.data() + r * g.words;
      std::uint8_t* R = s.label_row(r);
      bool changed = false;
      for (i64 w = 0; w < g.words; ++w)
        for (u64 m = sb[w]; m; m &= m - 1) {
          assert(s.prow(r)[64 * w + std::countr_zero(m)] != kZeroCode);  // only strict vertices snap
          set_label(R, 64 * w + std::countr_zero(m), kZeroCode);
          changed = true;
        }
      if (changed) s.rows[r] = summarize_row(R, g.nx, g.lw, std::is_floating_point_v<T>);
    }
  });
  return snapped;
}

#define SNAPMC_INSTANTIATE(T) template u64 snap_pass<T>(State&, const Field<T>&);
SNAPMC_GRID_VALUE_TYPES(SNAPMC_INSTANTIATE)
#undef SNAPMC_INSTANTIATE

}  // namespace snapmc::mesher::grid
