#include <snapmc/mesher/builtin_tables.hpp>

#include "builtin_tables_data.hpp"

#include <map>
#include <memory>
#include <mutex>
#include <string>

namespace snapmc::mesher {

namespace {

cells::Cell make_cell(const detail::BuiltinCellData& d) {
  cells::Cell c;
  c.name = d.name;
  for (std::size_t i = 0; i < d.num_vertices; ++i) c.vertices.push_back({d.vertices[3 * i], d.vertices[3 * i + 1], d.vertices[3 * i + 2]});
  for (std::size_t i = 0; i < d.num_edges; ++i) c.edges.push_back({d.edges[2 * i], d.edges[2 * i + 1]});
  const int* f = d.facets;
  for (std::size_t i = 0; i < d.num_facets; ++i) {
    const int m = *f++;
    c.facets.emplace_back(f, f + m);
    f += m;
  }
  return c;
}

struct Registry {
  std::map<std::pair<std::string, int>, tablegen::IsoTable> tables;
  Registry() {
    for (std::size_t t = 0; t < detail::kNumBuiltinTables; ++t) {
      const auto& d = detail::kBuiltinTables[t];
      tablegen::IsoTable table;
      table.cell = make_cell(*d.cell);
      table.labels = d.labels == 0 ? tablegen::Labels::Ternary : tablegen::Labels::Binary;
      table.orientation = tablegen::Orientation::TowardNegative;
      const int n = table.cell.num_vertices();
      if (table.labels == tablegen::Labels::Ternary)
        for (int v = 0; v < n; ++v) table.iso_vertices.push_back({tablegen::IsoVertex::Kind::Vertex, v});
      for (int e = 0; e < table.cell.num_edges(); ++e) table.iso_vertices.push_back({tablegen::IsoVertex::Kind::Edge, e});
      table.offsets.assign(d.offsets, d.offsets + d.num_offsets);
      table.triangles.resize(d.num_triangles);
      for (std::size_t i = 0; i < d.num_triangles; ++i)
        table.triangles[i] = {d.triangles[3 * i], d.triangles[3 * i + 1], d.triangles[3 * i + 2]};
      tables.emplace(std::pair(table.cell.name, d.labels), std::move(table));
    }
  }
};

const Registry& registry() {
  static const Registry r;
  return r;
}

}  // namespace

const tablegen::IsoTable* builtin_table(std::string_view cell_name, tablegen::Labels labels) {
  const auto& r = registry();
  auto it = r.tables.find({std::string(cell_name), labels == tablegen::Labels::Ternary ? 0 : 1});
  return it == r.tables.end() ? nullptr : &it->second;
}

const tablegen::IsoTable& cube_table(tablegen::Labels labels) { return *builtin_table("cube", labels); }

std::vector<std::string_view> builtin_table_cells() {
  std::vector<std::string_view> out;
  for (std::size_t c = 0; c < detail::kNumBuiltinCells; ++c) out.push_back(detail::kBuiltinCells[c]->name);
  return out;
}

}  // namespace snapmc::mesher
