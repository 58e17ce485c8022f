// finite_value_range (value_range.hpp): one pass, in parallel over blocks, each block's loop a
// plain min/max the compiler vectorises (non-finite floats replaced by the neutral element).

#include <snapmc/mesher/value_range.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <snapmc/core/threads.hpp>

namespace snapmc::mesher {
namespace {

template <class T>
std::optional<std::pair<double, double>> range_of(std::span<const T> v, int threads) {
  if (v.empty()) return std::nullopt;
  using L = std::numeric_limits<T>;
  struct MinMax {
    T lo, hi;
  };
  const MinMax none{L::has_infinity ? L::infinity() : L::max(), L::has_infinity ? -L::infinity() : L::lowest()};
  const MinMax r = with_threads(threads, [&] {
    return tbb::parallel_reduce(
        tbb::blocked_range<std::size_t>(0, v.size(), 1 << 16), none,
        [&](const tbb::blocked_range<std::size_t>& b, MinMax m) {
          T lo = m.lo, hi = m.hi;
          for (std::size_t i = b.begin(); i != b.end(); ++i) {
            const T x = v[i];
            if constexpr (std::is_floating_point_v<T>) {
              const bool fin = std::fabs(x) <= L::max();  // false for NaN and +-Inf
              lo = std::min(lo, fin ? x : none.lo);
              hi = std::max(hi, fin ? x : none.hi);
            } else {
              lo = std::min(lo, x);
              hi = std::max(hi, x);
            }
          }
          return MinMax{lo, hi};
        },
        [](MinMax a, MinMax b) { return MinMax{std::min(a.lo, b.lo), std::max(a.hi, b.hi)}; });
  });
  if constexpr (std::is_floating_point_v<T>) {
    if (!(r.lo <= r.hi)) return std::nullopt;  // no finite value
  }
  return std::pair{static_cast<double>(r.lo), static_cast<double>(r.hi)};
}

}  // namespace

std::optional<std::pair<double, double>> finite_value_range(const VolumeView& volume, int threads) {
  return std::visit([&](const auto& v) { return range_of(v, threads); }, volume.values);
}

}  // namespace snapmc::mesher
