#pragma once
/// \file value_range.hpp
/// The range of a volume's finite values: what an isovalue is checked against before meshing.

#include <optional>
#include <utility>

#include <snapmc/core/volume.hpp>

namespace snapmc::mesher {

/// The smallest and largest finite value (NaN and +-Inf left out), in one parallel pass over the
/// values in their own type; nullopt when there is none. Integers are exact in the result unless
/// beyond 2^53 (int64/uint64), where the double is the nearest.
[[nodiscard]] std::optional<std::pair<double, double>> finite_value_range(const VolumeView& volume, int threads = 0);

}  // namespace snapmc::mesher
