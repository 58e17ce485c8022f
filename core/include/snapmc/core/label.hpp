#pragma once
/// \file label.hpp
/// The one label vocabulary: a scalar value against the isovalue is '-', '=' or '+'.
///
/// The numeric values are the BASE3 digits of a table entry index (Σ label(vⱼ)·3ʲ, the `.xit`
/// encoding). Packed label arrays (2 bits per vertex in the grid mesher) use the same codes plus
/// kInvalidCode for a non-finite value, which is never bipolar and never part of a cell's entry.

#include <cstdint>

namespace snapmc {

enum class Label : std::uint8_t { Neg = 0, Zero = 1, Pos = 2 };

/// The raw 2-bit codes of packed label arrays.
inline constexpr std::uint8_t kNegCode = 0;
inline constexpr std::uint8_t kZeroCode = 1;
inline constexpr std::uint8_t kPosCode = 2;
inline constexpr std::uint8_t kInvalidCode = 3;  ///< value is NaN or infinite

[[nodiscard]] constexpr unsigned code(Label l) { return static_cast<unsigned>(l); }

/// An edge is bipolar when one end is strictly '+' and the other strictly '-': it carries a
/// crossing. On codes: a ^ b == 2 and a even, so '=' and kInvalidCode are never bipolar.
[[nodiscard]] constexpr bool bipolar(unsigned a, unsigned b) { return (a ^ b) == 2u && (a & 1u) == 0u; }
[[nodiscard]] constexpr bool bipolar(Label a, Label b) { return bipolar(code(a), code(b)); }

}  // namespace snapmc
