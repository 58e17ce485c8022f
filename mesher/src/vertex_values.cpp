// vertex_cell_ranges: the field's contrast in the cells around each iso-vertex (vertex_values.hpp).

#include <snapmc/mesher/vertex_values.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>
#include <type_traits>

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
  const i64 corner[8] = {0, 1, sy, sy + 1, sz, sz + 1, sz + sy, sz + sy + 1};
  // The cells around a vertex of each key kind, as lowest-corner steps (0 or -1 per axis) from
  // the vertex: 8 around a grid vertex, the 4 sharing an edge (never a step along its own axis).
  struct Around {
    int n = 0;
    std::array<std::array<int, 3>, 8> step{};
  };
  std::array<Around, 4> around;
  for (int kind = 0; kind < 4; ++kind)
    for (int q = 0; q < 8; ++q) {
      const std::array<int, 3> st{-(q & 1), -((q >> 1) & 1), -(q >> 2)};
      if (kind > 0 && st[static_cast<std::size_t>(kind - 1)] != 0) continue;
      around[static_cast<std::size_t>(kind)].step[static_cast<std::size_t>(around[static_cast<std::size_t>(kind)].n++)] = st;
    }
  // max(0, max f - iso) - min(0, min f - iso) of the cell with lowest corner at offset o
  // (max(f_i - iso) = max(f_i) - iso exactly: rounding is monotone); -1 for a non-finite corner
  const auto cell_range = [&](i64 o) -> double {
    const T* p = f.data() + o;
    T lo = p[0], hi = p[0];
    for (int q = 1; q < 8; ++q) {
      const T v = p[corner[q]];
      lo = v < lo ? v : lo;
      hi = v > hi ? v : hi;
    }
    if constexpr (std::is_floating_point_v<T>) {
      for (int q = 0; q < 8; ++q)
        if (!std::isfinite(p[corner[q]])) return -1;
    }
    return std::max(0.0, static_cast<double>(hi) - iso) - std::min(0.0, static_cast<double>(lo) - iso);
  };
  // The 4 cells around the edge from vertex v along stride sa (sb, sc the other two strides):
  // the min and max of the 9 value pairs along the edge's direction, then of 4 pairs per cell.
  const i64 stride[3] = {1, sy, sz};
  const auto edge_range = [&](i64 v, i64 sa, i64 sb, i64 sc) -> double {
    T pmin[3][3], pmax[3][3];
    bool finite = true;
    for (int u = 0; u < 3; ++u)
      for (int w = 0; w < 3; ++w) {
        const T* q = f.data() + v + (u - 1) * sb + (w - 1) * sc;
        const T x0 = q[0], x1 = q[sa];
        if constexpr (std::is_floating_point_v<T>) finite &= std::isfinite(x0) && std::isfinite(x1);
        pmin[u][w] = x0 < x1 ? x0 : x1;
        pmax[u][w] = x0 < x1 ? x1 : x0;
      }
    double best = -1;
    for (int u = 0; u < 2; ++u)
      for (int w = 0; w < 2; ++w) {
        const T lo = std::min(std::min(pmin[u][w], pmin[u + 1][w]), std::min(pmin[u][w + 1], pmin[u + 1][w + 1]));
        const T hi = std::max(std::max(pmax[u][w], pmax[u + 1][w]), std::max(pmax[u][w + 1], pmax[u + 1][w + 1]));
        if constexpr (std::is_floating_point_v<T>) {
          if (!finite) {  // some cell has a non-finite corner: the careful path, cell by cell
            const i64 o = v - (1 - u) * sb - (1 - w) * sc;
            best = std::max(best, cell_range(o));
            continue;
          }
        }
        best = std::max(best, std::max(0.0, static_cast<double>(hi) - iso) - std::min(0.0, static_cast<double>(lo) - iso));
      }
    return std::max(best, 0.0);
  };
  const i64 n = static_cast<i64>(keys.size());
  tbb::parallel_for(tbb::blocked_range<i64>(0, n, 4096), [&](const tbb::blocked_range<i64>& r) {
    i64 row = -1, row_start = 0, y = 0, z = 0;  // keys come row by row: divide once per row
    for (i64 i = r.begin(); i != r.end(); ++i) {
      const std::uint64_t key = keys[static_cast<std::size_t>(i)];
      const i64 v = static_cast<i64>(key_vertex(key));
      if (v < row_start || v >= row_start + sy || row < 0) {
        row = v / sy;
        row_start = row * sy;
        y = row % d[1];
        z = row / d[1];
      }
      const std::array<i64, 3> p{v - row_start, y, z};
      const int kind = key_kind(key);
      if (kind > 0 && !mask) {  // a crossing away from the grid's sides: the 4 cells from 9 pairs
        const int ax = kind - 1, b = (ax + 1) % 3, c = (ax + 2) % 3;
        if (p[static_cast<std::size_t>(b)] > 0 && p[static_cast<std::size_t>(b)] < d[static_cast<std::size_t>(b)] - 1 &&
            p[static_cast<std::size_t>(c)] > 0 && p[static_cast<std::size_t>(c)] < d[static_cast<std::size_t>(c)] - 1) {
          out[static_cast<std::size_t>(i)] = static_cast<float>(edge_range(v, stride[ax], stride[b], stride[c]));
          continue;
        }
      }
      const Around& a = around[static_cast<std::size_t>(kind)];
      double best = -1;
      for (int c = 0; c < a.n; ++c) {
        const auto& st = a.step[static_cast<std::size_t>(c)];
        bool inside = true;
        for (int ax = 0; ax < 3; ++ax) {
          const i64 cc = p[static_cast<std::size_t>(ax)] + st[static_cast<std::size_t>(ax)];
          inside &= cc >= 0 && cc <= d[static_cast<std::size_t>(ax)] - 2;
        }
        if (!inside) continue;
        const i64 o = v + st[0] + sy * st[1] + sz * st[2];
        if (mask && !mask[o]) continue;
        best = std::max(best, cell_range(o));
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
