// `snapmc table gen|info|verify`: generate, describe and verify lookup tables.
#include "commands.hpp"
#include "outputs.hpp"

#include <snapmc/cells/catalogue.hpp>
#include <snapmc/formats/xit.hpp>
#include <snapmc/tablegen/generate.hpp>
#include <snapmc/tablegen/verify.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <stdexcept>

namespace snapmc::cli {

namespace {

struct GenArgs {
  std::string cell = "cube";
  std::string cell_file;
  std::string labels = "ternary";
  std::string orient = "neg";
  std::string out;
  int threads = 0;
  bool verify = false;
};

void print_info(const tablegen::IsoTable& t, const std::string& source) {
  std::size_t largest = 0, nonempty = 0;
  for (std::size_t e = 0; e < t.num_entries(); ++e) {
    largest = std::max(largest, t.entry(e).size());
    nonempty += t.entry(e).empty() ? 0 : 1;
  }
  std::size_t on_vertex = 0;
  for (const auto& iv : t.iso_vertices) on_vertex += iv.kind == tablegen::IsoVertex::Kind::Vertex;
  fmt::print("table:          {}\n", source);
  fmt::print("cell:           {} ({} vertices, {} edges, {} facets)\n", t.cell.name, t.cell.num_vertices(),
             t.cell.num_edges(), t.cell.num_facets());
  fmt::print("labels:         {}\n", t.labels == tablegen::Labels::Ternary ? "ternary ('-','=','+'; BASE3)" : "binary ('-','+')");
  fmt::print("orientation:    normals toward {}\n", t.orientation == tablegen::Orientation::TowardNegative ? "'-'" : "'+'");
  fmt::print("iso-vertices:   {} ({} on cell vertices, {} on cell edges)\n", t.iso_vertices.size(), on_vertex,
             t.iso_vertices.size() - on_vertex);
  fmt::print("entries:        {} ({} with triangles)\n", t.num_entries(), nonempty);
  fmt::print("triangles:      {} in all, at most {} in one entry\n", t.triangles.size(), largest);
}

int report_verify(const tablegen::IsoTable& t, const tablegen::VerifyReport& r) {
  if (r.ok()) {
    fmt::print("verified:       {} entries, {} triangles: no degenerate triangle, closed, separating, facet-consistent, "
               "oriented\n", r.entries_checked, r.triangles_checked);
    return 0;
  }
  fmt::print(stderr, "verification FAILED: {} of {} entries\n", r.failing_entries, r.entries_checked);
  for (const auto& i : r.issues)
    fmt::print(stderr, "  entry {} {} [{}] {}\n", i.entry,
               tablegen::entry_label_string(t.labels, i.entry, t.cell.num_vertices()), i.check, i.message);
  if (r.issues.size() < r.failing_entries) fmt::print(stderr, "  ... (first {} issues shown)\n", r.issues.size());
  return 3;
}

}  // namespace

void add_table_commands(CLI::App& app) {
  auto* table = app.add_subcommand("table", "Generate, describe and verify isosurface lookup tables (.xit)");
  table->require_subcommand(1);

  auto args = std::make_shared<GenArgs>();
  auto* gen = table->add_subcommand("gen", "Generate the table of a convex cell by the exact convex-hull construction");
  gen->add_option("--cell", args->cell,
                  "Catalogue cell: cube, tet, pyramid, bipyramid, wedge, octahedron, pentagonal-prism, hexagonal-prism")
      ->capture_default_str();
  gen->add_option("--cell-file", args->cell_file,
                  "A user cell: text file with one 'x y z' vertex per line ('#' comments; decimals exact)")
      ->check(CLI::ExistingFile);
  gen->add_option("--labels", args->labels, "ternary ('-','=','+', 3^n entries) or binary ('-','+', 2^n entries)")
      ->check(CLI::IsMember({"ternary", "binary"}))
      ->capture_default_str();
  gen->add_option("--orient", args->orient, "Triangle normals toward the 'neg' or 'pos' side")
      ->check(CLI::IsMember({"neg", "pos"}))
      ->capture_default_str();
  gen->add_option("-o,--output", args->out, "Output .xit file")->required();
  gen->add_option("--threads", args->threads, "Threads (0 = all cores)")->capture_default_str()->check(CLI::Range(0, 1 << 20));
  gen->add_flag("--verify", args->verify, "Verify the table before writing it (nothing is written if it fails)");
  gen->callback([args] {
    RunFiles files;
    files.input("--cell-file", args->cell_file);
    files.output("-o", args->out);
    files.validate();
    const cells::Cell cell = args->cell_file.empty() ? cells::reference_cell(cells::parse_cell_kind(args->cell))
                                                     : cells::read_cell_file(args->cell_file);
    tablegen::GenerateOptions o;
    o.labels = args->labels == "binary" ? tablegen::Labels::Binary : tablegen::Labels::Ternary;
    o.orientation = args->orient == "pos" ? tablegen::Orientation::TowardPositive : tablegen::Orientation::TowardNegative;
    o.threads = args->threads;
    if (cell.num_vertices() > 12)
      throw std::invalid_argument(fmt::format("cell '{}' has {} vertices; tables are limited to 12 (3^12 entries)",
                                              cell.name, cell.num_vertices()));
    const auto t0 = std::chrono::steady_clock::now();
    const auto t = tablegen::generate_table(cell, o);
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (args->verify) {
      const auto r = tablegen::verify_table(t, {.threads = args->threads});
      if (const int rc = report_verify(t, r); rc != 0) throw std::runtime_error("table not written: verification failed");
    }
    files.write("-o", [&](const std::filesystem::path& tmp) { formats::write_xit(tmp, t); });
    files.commit();
    fmt::print("wrote {}: {} table of {}, {} entries, {} triangles ({:.3f} s)\n", args->out, args->labels, cell.name,
               t.num_entries(), t.triangles.size(), secs);
  });

  auto info_file = std::make_shared<std::string>();
  auto* info = table->add_subcommand("info", "Describe a .xit table: cell, entries, triangle counts, properties");
  info->add_option("FILE", *info_file, "Table file (.xit)")->required()->check(CLI::ExistingFile);
  info->callback([info_file] { print_info(formats::read_xit(std::filesystem::path(*info_file)), *info_file); });

  auto verify_file = std::make_shared<std::string>();
  auto* verify = table->add_subcommand("verify", "Verify every entry of a .xit table (exit status 3 if any fails)");
  verify->add_option("FILE", *verify_file, "Table file (.xit)")->required()->check(CLI::ExistingFile);
  verify->callback([verify_file] {
    const auto t = formats::read_xit(std::filesystem::path(*verify_file));
    print_info(t, *verify_file);
    const int rc = report_verify(t, tablegen::verify_table(t));
    if (rc != 0) throw ExitStatus{rc};
  });
}

}  // namespace snapmc::cli
