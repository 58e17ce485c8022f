#pragma once
// The reference for repair::remove_pillows: the straightforward method, serial (see the .cpp).
#include <snapmc/repair/pillows.hpp>

namespace snapmc::repair::reference {

[[nodiscard]] PillowRemoval remove_pillows(const SurfaceMesh& mesh);

}  // namespace snapmc::repair::reference
