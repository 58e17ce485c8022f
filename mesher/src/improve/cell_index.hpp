#pragma once
// Boxes and a bucket index of triangles by cell, for the fidelity guard (reference.cpp): which
// triangles may lie near a point or a box.
#include "vec.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

namespace snapmc::mesher::improve_detail {

/// An axis-aligned box; empty (lo > hi) until a point is added.
struct Box {
  Point3 lo{HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi{-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
  void add(const Point3& p) {
    for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], p[k]), hi[k] = std::max(hi[k], p[k]);
  }
  [[nodiscard]] static Box of(const Point3& a, const Point3& b, const Point3& c) {
    Box x;
    x.add(a), x.add(b), x.add(c);
    return x;
  }
  [[nodiscard]] double gap2(const Box& o) const {  ///< squared distance between the two boxes
    double d = 0;
    for (int k = 0; k < 3; ++k) {
      const double e = std::max({o.lo[k] - hi[k], 0.0, lo[k] - o.hi[k]});
      d += e * e;
    }
    return d;
  }
  [[nodiscard]] double distance2(const Point3& p) const {
    double d = 0;
    for (int k = 0; k < 3; ++k) {
      const double e = std::max({lo[k] - p[k], 0.0, p[k] - hi[k]});
      d += e * e;
    }
    return d;
  }
};

/// Items bucketed by the cell (side `cell`, from a fixed origin) of a centre point of theirs, as
/// sorted 63-bit keys (21 bits per axis, clamped: any world origin); `reach` is the farthest any
/// item's points lie from its centre, so the items that may meet a box are those whose cells the
/// box grown by `reach` meets. The order of the items of one cell is their id order.
class CellIndex {
 public:
  /// `centre(i, c, r)`: item i's centre c and reach r, false to leave it out. `all`: a box
  /// holding every centre; cells grow past `cell` if more than 2^21 are needed along an axis.
  template <class Centre>
  void build(std::size_t n, const Box& all, double cell, Centre&& centre) {
    origin_ = all.lo[0] <= all.hi[0] ? all.lo : Point3{0, 0, 0};
    cell_ = cell;
    for (int k = 0; k < 3; ++k)
      if (all.hi[k] >= all.lo[k]) cell_ = std::max(cell_, (all.hi[k] - all.lo[k]) / static_cast<double>(kMaxCell - 1));
    std::vector<std::pair<std::uint64_t, std::uint32_t>> e(n);
    std::vector<double> reach(n, 0);
    tbb::parallel_for(std::size_t{0}, n, [&](std::size_t i) {
      Point3 c;
      e[i] = {kOut, static_cast<std::uint32_t>(i)};
      if (centre(i, c, reach[i])) e[i].first = key(cell_of(c[0], 0), cell_of(c[1], 1), cell_of(c[2], 2));
    });
    tbb::parallel_sort(e.begin(), e.end());
    while (!e.empty() && e.back().first == kOut) e.pop_back();
    keys_.resize(e.size());
    ids_.resize(e.size());
    for (std::size_t i = 0; i < e.size(); ++i) keys_[i] = e[i].first, ids_[i] = e[i].second;
    reach_ = 0;
    for (const double r : reach) reach_ = std::max(reach_, r);
  }

  /// fn(id) for every item whose cell the box grown by `grow` (and the reach) meets.
  template <class Fn>
  void for_each_near(const Box& b, double grow, Fn&& fn) const {
    if (keys_.empty()) return;
    const double g = grow + reach_;
    std::int64_t lo[3], hi[3];
    for (int k = 0; k < 3; ++k) lo[k] = cell_of(b.lo[k] - g, k), hi[k] = cell_of(b.hi[k] + g, k);
    for (std::int64_t z = lo[2]; z <= hi[2]; ++z)
      for (std::int64_t y = lo[1]; y <= hi[1]; ++y) {
        auto it = std::lower_bound(keys_.begin(), keys_.end(), key(lo[0], y, z));
        const std::uint64_t last = key(hi[0], y, z);
        for (; it != keys_.end() && *it <= last; ++it) fn(ids_[static_cast<std::size_t>(it - keys_.begin())]);
      }
  }

 private:
  static constexpr std::int64_t kMaxCell = (std::int64_t{1} << 21) - 1;
  static constexpr std::uint64_t kOut = ~std::uint64_t{0};
  Point3 origin_{};
  double cell_ = 1, reach_ = 0;
  std::vector<std::uint64_t> keys_;  ///< ascending
  std::vector<std::uint32_t> ids_;   ///< the item of each key

  [[nodiscard]] static std::uint64_t key(std::int64_t x, std::int64_t y, std::int64_t z) {
    return (static_cast<std::uint64_t>(z) << 42) | (static_cast<std::uint64_t>(y) << 21) | static_cast<std::uint64_t>(x);
  }
  [[nodiscard]] std::int64_t cell_of(double x, int k) const {
    const double f = std::floor((x - origin_[k]) / cell_);  // clamped as a double: a cast of a huge one is undefined
    return static_cast<std::int64_t>(std::clamp(f, 0.0, static_cast<double>(kMaxCell)));
  }
};

}  // namespace snapmc::mesher::improve_detail
