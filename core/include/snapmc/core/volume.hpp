#pragma once
/// \file volume.hpp
/// A regular scalar grid ("volume"): plain data. Values stay in their own type (a uint8 volume is
/// never copied to float). Layout: x fastest, then y, then z; vertex (i,j,k) has linear id
/// i + nx*(j + ny*k) and world position origin + (i*sx, j*sy, k*sz).
///
/// `VolumeView` is the same grid over values someone else owns (a NumPy array's buffer, a memory
/// map): the meshers read a volume through a view, so a caller holding the values need not copy
/// them into a `Volume`.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace snapmc {

enum class ScalarType : std::uint8_t { Int8, UInt8, Int16, UInt16, Int32, UInt32, Int64, UInt64, Float32, Float64 };

using ScalarArray = std::variant<std::vector<std::int8_t>, std::vector<std::uint8_t>, std::vector<std::int16_t>,
                                 std::vector<std::uint16_t>, std::vector<std::int32_t>, std::vector<std::uint32_t>,
                                 std::vector<std::int64_t>, std::vector<std::uint64_t>, std::vector<float>,
                                 std::vector<double>>;

/// Name used on the command line and in file names: "uint8", "float32", ...
[[nodiscard]] std::string_view scalar_type_name(ScalarType t);
/// Size in bytes of one value.
[[nodiscard]] int scalar_type_size(ScalarType t);

struct Volume {
  std::array<std::int64_t, 3> dims{0, 0, 0};
  std::array<double, 3> spacing{1.0, 1.0, 1.0};
  std::array<double, 3> origin{0.0, 0.0, 0.0};
  ScalarArray values;  ///< dims[0]*dims[1]*dims[2] values
  std::string field_name;  ///< name of the scalar field in the file, if any

  [[nodiscard]] ScalarType type() const { return static_cast<ScalarType>(values.index()); }
  [[nodiscard]] std::int64_t num_points() const { return dims[0] * dims[1] * dims[2]; }
};

/// Read-only values held elsewhere: the alternatives of ScalarArray, in the same order.
using ScalarSpan = std::variant<std::span<const std::int8_t>, std::span<const std::uint8_t>,
                                std::span<const std::int16_t>, std::span<const std::uint16_t>,
                                std::span<const std::int32_t>, std::span<const std::uint32_t>,
                                std::span<const std::int64_t>, std::span<const std::uint64_t>,
                                std::span<const float>, std::span<const double>>;

/// A volume whose values the caller owns: the geometry and layout of Volume (x fastest), the
/// values borrowed. Non-owning: the memory must stay alive and unchanged while the view is used.
struct VolumeView {
  std::array<std::int64_t, 3> dims{0, 0, 0};
  std::array<double, 3> spacing{1.0, 1.0, 1.0};
  std::array<double, 3> origin{0.0, 0.0, 0.0};
  ScalarSpan values;  ///< dims[0]*dims[1]*dims[2] values

  [[nodiscard]] ScalarType type() const { return static_cast<ScalarType>(values.index()); }
  [[nodiscard]] std::int64_t num_points() const { return dims[0] * dims[1] * dims[2]; }
};

/// A view of `v` (valid while `v` lives and its values are not reassigned).
[[nodiscard]] inline VolumeView view(const Volume& v) {
  VolumeView w{v.dims, v.spacing, v.origin, {}};
  std::visit([&](const auto& a) { w.values = std::span(a.data(), a.size()); }, v.values);
  return w;
}

/// Bytes holding values of type `t` (host byte order, suitably aligned) seen as the typed span.
[[nodiscard]] inline ScalarSpan scalar_span(ScalarType t, std::span<const std::byte> bytes) {
  ScalarSpan out;
  const auto make = [&]<class T>(T*) {
    out = std::span<const T>(reinterpret_cast<const T*>(bytes.data()), bytes.size() / sizeof(T));
  };
  switch (t) {
    case ScalarType::Int8: make(static_cast<std::int8_t*>(nullptr)); break;
    case ScalarType::UInt8: make(static_cast<std::uint8_t*>(nullptr)); break;
    case ScalarType::Int16: make(static_cast<std::int16_t*>(nullptr)); break;
    case ScalarType::UInt16: make(static_cast<std::uint16_t*>(nullptr)); break;
    case ScalarType::Int32: make(static_cast<std::int32_t*>(nullptr)); break;
    case ScalarType::UInt32: make(static_cast<std::uint32_t*>(nullptr)); break;
    case ScalarType::Int64: make(static_cast<std::int64_t*>(nullptr)); break;
    case ScalarType::UInt64: make(static_cast<std::uint64_t*>(nullptr)); break;
    case ScalarType::Float32: make(static_cast<float*>(nullptr)); break;
    case ScalarType::Float64: make(static_cast<double*>(nullptr)); break;
  }
  return out;
}

inline std::string_view scalar_type_name(ScalarType t) {
  constexpr std::string_view names[] = {"int8",  "uint8",  "int16", "uint16",  "int32",
                                        "uint32", "int64", "uint64", "float32", "float64"};
  return names[static_cast<int>(t)];
}
inline int scalar_type_size(ScalarType t) {
  constexpr int sizes[] = {1, 1, 2, 2, 4, 4, 8, 8, 4, 8};
  return sizes[static_cast<int>(t)];
}

}  // namespace snapmc
