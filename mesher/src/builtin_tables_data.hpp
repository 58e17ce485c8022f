#pragma once
// Internal: the layout of the arrays that emit_builtin_tables writes.
#include <cstddef>
#include <cstdint>

namespace snapmc::mesher::detail {

struct BuiltinCellData;
struct BuiltinTableData {
  const BuiltinCellData* cell;
  int labels;     // 0 ternary, 1 binary
  const std::uint32_t* offsets;
  std::size_t num_offsets;
  const std::uint8_t* triangles;  // 3 per triangle
  std::size_t num_triangles;
};

struct BuiltinCellData {
  const char* name;
  const std::int64_t* vertices;  // 3 per vertex, doubled coordinates
  std::size_t num_vertices;
  const int* edges;  // 2 per edge
  std::size_t num_edges;
  const int* facets;  // per facet: corner count, then corners
  std::size_t num_facets;
};

extern const BuiltinTableData kBuiltinTables[];
extern const std::size_t kNumBuiltinTables;
extern const BuiltinCellData* const kBuiltinCells[];
extern const std::size_t kNumBuiltinCells;

}  // namespace snapmc::mesher::detail
