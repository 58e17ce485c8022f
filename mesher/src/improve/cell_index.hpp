#pragma once
// Boxes and a bucket index of triangles by cell, for the fidelity guard (reference.cpp): which
// triangles may lie near a point or a box.
#include "vec.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <vector>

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
/// sorted 63-bit keys (21 bits per axis, clamped: any world origin). `reach` bounds how far an
/// item's points lie from its centre, so the items that may meet a box are those whose cells the
/// box grown by `reach` meets. The cell grows to the largest reach, or, if that is more than
/// twice the cell asked for, to the reach of all but 1 in 10^4 items, whose farther-reaching rest
/// is kept in a list every query visits: one long item does not widen every query. Items of one
/// cell come in id order.
class CellIndex {
 public:
  /// centre(i, c, r): item i's centre c and reach r; false leaves it out. `all`: a box holding
  /// every centre; cells grow past `cell` if more than 2^21 are needed along an axis.
  using Centre = std::function<bool(std::size_t, Point3&, double&)>;
  void build(std::size_t n, const Box& all, double cell, const Centre& centre);

  /// fn(id) for every item whose cell the box grown by `grow` (and the reach) meets, and for the
  /// far-reaching ones.
  template <class Fn>
  void for_each_near(const Box& b, double grow, Fn&& fn) const {
    for (const auto id : wide_) fn(id);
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
  Point3 origin_{};
  double cell_ = 1, reach_ = 0;
  std::vector<std::uint64_t> keys_;  ///< ascending
  std::vector<std::uint32_t> ids_;   ///< the item of each key
  std::vector<std::uint32_t> wide_;  ///< items reaching farther than reach_, ascending

  [[nodiscard]] static std::uint64_t key(std::int64_t x, std::int64_t y, std::int64_t z) {
    return (static_cast<std::uint64_t>(z) << 42) | (static_cast<std::uint64_t>(y) << 21) | static_cast<std::uint64_t>(x);
  }
  /// Clamped as a double (a cast of a huge one is undefined); NaN (an empty box grown by an
  /// infinite reach) is cell 0.
  [[nodiscard]] std::int64_t cell_of(double x, int k) const {
    const double f = std::floor((x - origin_[k]) / cell_);
    return f >= 0 ? static_cast<std::int64_t>(std::min(f, static_cast<double>(kMaxCell))) : 0;
  }
};

}  // namespace snapmc::mesher::improve_detail
