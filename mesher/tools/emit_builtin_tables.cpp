// Build-time tool of the mesher: generates the catalogue cells' tables with the table generator and
// writes them as C++ arrays in the layout of mesher/src/builtin_tables_data.hpp, so the mesher has
// them compiled in and never runs a hull at run time. The generator knows nothing of this layout.
// Each entry's triangles stand on a line of their own behind a comment with the entry's index and
// labels (vertex 0 first), so the generated file can be read entry by entry.
// Usage: snapmc_emit_builtin_tables OUT.cpp
#include <snapmc/cells/catalogue.hpp>
#include <snapmc/tablegen/generate.hpp>
#include <snapmc/tablegen/verify.hpp>

#include <fmt/format.h>
#include <fmt/os.h>

#include <cstdio>
#include <string>

using namespace snapmc;

namespace {

constexpr cells::CellKind kBuiltin[] = {cells::CellKind::Cube,  cells::CellKind::Tetrahedron, cells::CellKind::Pyramid,
                                        cells::CellKind::Bipyramid, cells::CellKind::Wedge, cells::CellKind::Octahedron,
                                        cells::CellKind::PentagonalPrism};

/// One line per entry: `/* 42 ==+----- */ 8,9,10,` (binary tables: `0` / `1` per vertex).
std::string entry_lines(const tablegen::IsoTable& t) {
  std::string s;
  const int n = t.cell.num_vertices();
  for (std::size_t e = 0; e < t.num_entries(); ++e) {
    std::string labels = tablegen::entry_label_string(t.labels, e, n);
    if (t.labels == tablegen::Labels::Binary)
      for (char& c : labels) c = c == '+' ? '1' : '0';
    s += fmt::format("/* {} {} */", e, labels);
    for (const auto& tri : t.entry(e)) s += fmt::format(" {},{},{},", tri[0], tri[1], tri[2]);
    s += '\n';
  }
  return s;
}

template <class Range, class F>
std::string join(const Range& r, F f) {
  std::string s;
  int col = 0;
  for (const auto& x : r) {
    s += f(x);
    s += ',';
    if (++col % 24 == 0) s += '\n';
  }
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT.cpp\n", argv[0]);
    return 2;
  }
  std::string src =
      "// Generated at build time by snapmc_emit_builtin_tables from the table generator. Do not edit.\n"
      "#include \"builtin_tables_data.hpp\"\n\nnamespace snapmc::mesher::detail {\n\n";
  std::string index = "const BuiltinTableData kBuiltinTables[] = {\n";
  int k = 0;
  for (auto kind : kBuiltin) {
    const auto& cell = cells::reference_cell(kind);
    for (auto labels : {tablegen::Labels::Ternary, tablegen::Labels::Binary}) {
      const auto t = tablegen::generate_table(cell, {labels});
      const auto r = tablegen::verify_table(t);
      if (!r.ok()) {
        std::fprintf(stderr, "emit: the generated %s table fails verification\n", cell.name.c_str());
        return 1;
      }
      const std::string p = fmt::format("t{}", k++);
      src += fmt::format("static const std::uint32_t {}_offsets[] = {{\n{}}};\n", p,
                         join(t.offsets, [](auto v) { return std::to_string(v); }));
      src += fmt::format("// {} table of the {}: triangles over iso-vertex ids, entry by entry\n",
                         labels == tablegen::Labels::Ternary ? "ternary ('-','=','+')" : "binary", cell.name);
      src += fmt::format("static const std::uint8_t {}_tris[] = {{\n{}0}};\n", p, entry_lines(t));
      index += fmt::format("  {{&c{}_cell, {}, {}_offsets, {}, {}_tris, {}}},\n", static_cast<int>(kind),
                           labels == tablegen::Labels::Ternary ? 0 : 1, p, t.offsets.size(), p, t.triangles.size());
    }
    // The cell itself (vertices, edges, facets) so the mesher need not link the hull.
    const std::string c = fmt::format("c{}", static_cast<int>(kind));
    src += fmt::format("static const std::int64_t {}_v[] = {{{}}};\n", c,
                       join(cell.vertices, [](const auto& v) { return fmt::format("{},{},{}", v[0], v[1], v[2]); }));
    src += fmt::format("static const int {}_e[] = {{{}}};\n", c,
                       join(cell.edges, [](const auto& e) { return fmt::format("{},{}", e[0], e[1]); }));
    std::string facets;
    for (const auto& f : cell.facets) {
      facets += std::to_string(f.size()) + ",";
      for (int v : f) facets += std::to_string(v) + ",";
    }
    src += fmt::format("static const int {}_f[] = {{{}}};\n", c, facets);
    src += fmt::format("const BuiltinCellData {}_cell = {{\"{}\", {}_v, {}, {}_e, {}, {}_f, {}}};\n\n", c, cell.name, c,
                       cell.vertices.size(), c, cell.edges.size(), c, cell.facets.size());
  }
  index += "};\nconst std::size_t kNumBuiltinTables = sizeof(kBuiltinTables) / sizeof(kBuiltinTables[0]);\n";
  index += "const BuiltinCellData* const kBuiltinCells[] = {";
  for (auto kind : kBuiltin) index += fmt::format("&c{}_cell, ", static_cast<int>(kind));
  index += "};\nconst std::size_t kNumBuiltinCells = sizeof(kBuiltinCells) / sizeof(kBuiltinCells[0]);\n";
  src += index + "\n}  // namespace snapmc::mesher::detail\n";
  const std::string tmp = std::string(argv[1]) + ".tmp";
  {
    auto out = fmt::output_file(tmp);
    out.print("{}", src);
  }
  if (std::rename(tmp.c_str(), argv[1]) != 0) {
    std::perror("emit: rename");
    return 1;
  }
  return 0;
}
