// Pass 1: labels, 2 bits per vertex, and the row summaries that let later passes skip uniform
// rows and runs a word at a time.

#include <type_traits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "grid/passes.hpp"

namespace snapmc::mesher::grid {
namespace {

/// Packs `bytes` labels of one byte each (each <= 3, `bytes` a multiple of 32) into `out`, 4 to
/// a byte, lowest x in the lowest bits.
void pack_label_row(const std::uint8_t* L, i64 bytes, std::uint8_t* out) {
  i64 c0 = 0;  // 8-label groups done
#if defined(__SSE2__)
  // 64 labels -> 16 bytes: in each 32-bit lane b0 | b1<<8 | b2<<16 | b3<<24 (each <= 3)
  // becomes b0 | b1<<2 | b2<<4 | b3<<6 in its low byte, then two packs gather the bytes.
  for (; 8 * (c0 + 8) <= bytes; c0 += 8) {
    __m128i t[4];
    for (int h = 0; h < 4; ++h) {
      const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(L + 8 * c0 + 16 * h));
      __m128i x = _mm_or_si128(v, _mm_srli_epi32(v, 6));
      x = _mm_or_si128(x, _mm_srli_epi32(x, 12));
      t[h] = _mm_and_si128(x, _mm_set1_epi32(0xFF));
    }
    const __m128i p = _mm_packus_epi16(_mm_packs_epi32(t[0], t[1]), _mm_packs_epi32(t[2], t[3]));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + 2 * c0), p);
  }
#endif
  // the same on 8 labels in a 64-bit word: fold pairs of bytes, then pairs of 16-bit halves
  for (i64 c = c0; c < bytes / 8; ++c) {
    u64 w8;
    std::memcpy(&w8, L + 8 * c, 8);
    w8 = (w8 | (w8 >> 6)) & 0x000F000F000F000Full;
    w8 = (w8 | (w8 >> 12)) & 0x000000FF000000FFull;
    w8 = (w8 | (w8 >> 24)) & 0xFFFFull;
    const auto v16 = static_cast<std::uint16_t>(w8);
    std::memcpy(out + 2 * c, &v16, 2);
  }
}

}  // namespace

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
    for (i64 w = 0; w < lw; ++w)
      if (invalid_mask(load_word(p, w)) & lane_range(w, 0, nx - 1)) {
        ri.nonfinite = 1;
        break;
      }
  return ri;
}

template <class T>
void label_pass(State& s, const Field<T>& f) {
  const Grid& g = s.g;
  big_resize(s.F, g.rb * g.num_rows());
  big_resize(s.rows, g.num_rows());
  for_slabs(0, g.nz, [&](i64 k) {
    // labels one byte each first (a loop the compiler vectorises), then packed 8 at a time
    std::vector<std::uint8_t> lb(32 * g.lw, 0);
    const Labeler<T> lab = f.lab;  // local copies: the byte stores below cannot alias them (g.nx
    const i64 nx = g.nx;           // reloaded after every store would leave the loop unvectorised)
    for (i64 j = 0; j < g.ny; ++j) {
      std::uint8_t* R = s.label_row(g.row(j, k));
      const T* src = f.v + g.idx(0, j, k);
      std::uint8_t* L = lb.data();
      for (i64 x = 0; x < nx; ++x) L[x] = lab(src[x]);
      pack_label_row(L, 32 * g.lw, R);
      s.rows[g.row(j, k)] = summarize_row(R, g.nx, g.lw, std::is_floating_point_v<T>);
    }
  });
}

#define SNAPMC_INSTANTIATE(T) template void label_pass<T>(State&, const Field<T>&);
SNAPMC_GRID_VALUE_TYPES(SNAPMC_INSTANTIATE)
#undef SNAPMC_INSTANTIATE

}  // namespace snapmc::mesher::grid
