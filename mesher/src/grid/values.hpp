#pragma once
// What depends on the scalar type T: the exact labeller, and the list of value types every
// T-templated pass is instantiated for (the alternatives of ScalarArray).

#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>

#include <snapmc/core/label.hpp>

namespace snapmc::mesher::grid {

/// X(T) for every value type of ScalarArray: the explicit instantiations of the passes.
#define SNAPMC_GRID_VALUE_TYPES(X) \
  X(std::int8_t) X(std::uint8_t) X(std::int16_t) X(std::uint16_t) X(std::int32_t) X(std::uint32_t) \
  X(std::int64_t) X(std::uint64_t) X(float) X(double)

/// label(v) = (v >= ge) + (v > gt), exact in the value's own type; NaN/Inf -> kInvalidCode. For
/// floating-point T the thresholds are T values equivalent to the double ones (make_labeler), so
/// the comparisons stay in T and the label loop vectorises without a branch.
template <class T>
struct Labeler {
  T ge{}, gt{};
  [[nodiscard]] std::uint8_t operator()(T v) const {
    const int code = static_cast<int>(v >= ge) + static_cast<int>(v > gt);
    if constexpr (std::is_floating_point_v<T>) {
      // NaN and +-Inf fail the comparison: all bits set (kInvalidCode), with no branch
      const int bad = !(std::fabs(v) <= std::numeric_limits<T>::max());
      static_assert((kInvalidCode & 3) == 3 && kInvalidCode == 3);
      return static_cast<std::uint8_t>(code | (bad * kInvalidCode));
    } else {
      return static_cast<std::uint8_t>(code);
    }
  }
};

/// The T nearest to the finite double t on one side: `up`, the smallest T >= t (so for every T
/// value v, v >= it <=> double(v) >= t); else the largest T <= t (v > it <=> double(v) > t).
template <class T>
T nearest_toward(double t, bool up) {
  constexpr double big = static_cast<double>(std::numeric_limits<T>::max());
  constexpr T inf = std::numeric_limits<T>::infinity();
  if (t > big) return up ? inf : std::numeric_limits<T>::max();
  if (t < -big) return up ? -std::numeric_limits<T>::max() : -inf;
  const T f = static_cast<T>(t);
  const double back = static_cast<double>(f);
  if (up ? back < t : back > t) return std::nextafter(f, up ? inf : -inf);
  return f;
}

/// False when every value has the same strict label (isovalue outside the type's range), so the
/// mesh is empty.
template <class T>
bool make_labeler(double iso, bool classic, Labeler<T>& lab) {
  if constexpr (std::is_floating_point_v<T>) {
    lab.ge = nearest_toward<T>(iso, true);
    // classic: '=' counts as '+', i.e. 2·(v >= iso): v > gt <=> v >= ge, gt the T just below ge
    lab.gt = classic ? std::nextafter(lab.ge, -std::numeric_limits<T>::infinity()) : nearest_toward<T>(iso, false);
    return true;
  } else {
    const double lim = std::ldexp(1.0, std::numeric_limits<T>::digits);  // exclusive upper bound
    const double lo = std::is_signed_v<T> ? -lim : 0.0;
    if (iso >= lim || iso < lo) return false;
    const double fl = std::floor(iso);
    const T f = static_cast<T>(fl);
    if (fl == iso) {
      lab.ge = f;
      if (!classic) {
        lab.gt = f;
      } else {
        if (f == std::numeric_limits<T>::min()) return false;  // all '+'
        lab.gt = static_cast<T>(f - 1);
      }
    } else {
      if (f == std::numeric_limits<T>::max()) return false;  // all '-'
      lab.ge = static_cast<T>(f + 1);
      lab.gt = f;
    }
    return true;
  }
}

/// The scalar field of one run: the values (local vertex order), the isovalue and its labeller.
template <class T>
struct Field {
  const T* v;
  double iso;
  Labeler<T> lab;
  [[nodiscard]] double operator[](std::int64_t i) const { return static_cast<double>(v[i]); }
  [[nodiscard]] std::uint8_t label(std::int64_t i) const { return lab(v[i]); }
};

}  // namespace snapmc::mesher::grid
