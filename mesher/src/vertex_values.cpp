// vertex_cell_ranges: the field's contrast in the cells around each iso-vertex (vertex_values.hpp).

#include <snapmc/mesher/vertex_values.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <snapmc/core/threads.hpp>
#include <snapmc/mesher/grid_mesher.hpp>

namespace snapmc::mesher {
namespace {

using i64 = std::int64_t;

template <class T>
void ranges(const VolumeView& vol, std::span<const T> f, std::span<const std::uint64_t> keys, double iso,
            const std::uint8_t* mask, std::vector<float>& out) {
  const std::array<i64, 3> d = vol.dims;
  const i64 sy = d[0], sz = d[0] * d[1];
  // max(0, max f - iso) - min(0, min f - iso) of the cell with lowest corner c; -1 if not counted
  const auto cell_range = [&](const std::array<i64, 3>& c) -> double {
    for (int a = 0; a < 3; ++a)
      if (c[a] < 0 || c[a] > d[a] - 2) return -1;
    const i64 o = c[0] + sy * c[1] + sz * c[2];
    if (mask && !mask[o]) return -1;
    double hi = 0, lo = 0;
    for (int q = 0; q < 8; ++q) {
      const double v = static_cast<double>(f[static_cast<std::size_t>(o + (q & 1) + sy * ((q >> 1) & 1) + sz * (q >> 2))]);
      if (!std::isfinite(v)) return -1;
      hi = std::max(hi, v - iso);
      lo = std::min(lo, v - iso);
    }
    return hi - lo;
  };
  const i64 n = static_cast<i64>(keys.size());
  tbb::parallel_for(tbb::blocked_range<i64>(0, n, 4096), [&](const tbb::blocked_range<i64>& r) {
    for (i64 i = r.begin(); i != r.end(); ++i) {
      const std::uint64_t key = keys[static_cast<std::size_t>(i)];
      const i64 v = static_cast<i64>(key_vertex(key));
      const int kind = key_kind(key);
      const std::array<i64, 3> p{v % sy, (v / sy) % d[1], v / sz};
      double best = -1;
      for (int q = 0; q < 8; ++q) {
        std::array<i64, 3> c = p;
        bool used = true;
        for (int a = 0; a < 3; ++a) {
          const int bit = (q >> a) & 1;
          if (kind == a + 1) used &= bit == 0;  // along the edge's own axis: only its lower end
          c[a] -= bit;
        }
        if (used) best = std::max(best, cell_range(c));
      }
      out[static_cast<std::size_t>(i)] = static_cast<float>(std::max(best, 0.0));
    }
  });
}

}  // namespace

std::vector<float> vertex_cell_ranges(const VolumeView& volume, std::span<const std::uint64_t> keys, double isovalue,
                                      const std::uint8_t* cell_mask, int threads) {
  const std::uint64_t np = static_cast<std::uint64_t>(std::max<i64>(volume.num_points(), 0));
  for (const std::uint64_t k : keys)
    if (key_vertex(k) >= np)
      throw std::invalid_argument("vertex_cell_ranges: key " + std::to_string(k) + " lies outside the volume (" +
                                  std::to_string(np) + " vertices)");
  std::vector<float> out(keys.size(), 0.0f);
  with_threads(threads, [&] {
    std::visit([&](const auto& f) { ranges(volume, f, keys, isovalue, cell_mask, out); }, volume.values);
  });
  return out;
}

}  // namespace snapmc::mesher
