// Table generation benchmark: time to generate (and separately to verify) each catalogue cell's
// ternary and binary table, best of N runs, with the targets beside the numbers.
// Usage: bench_tablegen [--runs N] [--threads T]
#include <snapmc/cells/catalogue.hpp>
#include <snapmc/tablegen/generate.hpp>
#include <snapmc/tablegen/verify.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <string>
#include <thread>

using namespace snapmc;

template <class F>
double best_of(int runs, F&& f) {
  double best = 1e300;
  for (int r = 0; r < runs; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  return best;
}

int main(int argc, char** argv) {
  int runs = 5, threads = 0;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--runs")) runs = std::stoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--threads")) threads = std::stoi(argv[i + 1]);
  }
  fmt::print("snapmc table generation, best of {} runs, threads = {} (hardware: {})\n\n", runs,
             threads ? std::to_string(threads) : "all", std::thread::hardware_concurrency());
  fmt::print("| cell | labels | entries | triangles | generate (s) | verify (s) |\n|---|---|---:|---:|---:|---:|\n");
  double six = 0, cube = 0;
  for (auto kind : cells::all_cell_kinds()) {
    const auto& cell = cells::reference_cell(kind);
    for (auto labels : {tablegen::Labels::Ternary, tablegen::Labels::Binary}) {
      tablegen::IsoTable t;
      const int r = cell.num_vertices() > 10 ? 1 : runs;
      const double g = best_of(r, [&] { t = tablegen::generate_table(cell, {labels, tablegen::Orientation::TowardNegative, threads}); });
      bool ok = true;
      const double v = best_of(1, [&] { ok = tablegen::verify_table(t, {.threads = threads}).ok(); });
      fmt::print("| {} | {} | {} | {} | {:.4f} | {:.4f}{} |\n", cell.name, labels == tablegen::Labels::Ternary ? "ternary" : "binary",
                 t.num_entries(), t.triangles.size(), g, v, ok ? "" : " FAILED");
      if (labels == tablegen::Labels::Ternary && static_cast<int>(kind) <= static_cast<int>(cells::CellKind::Octahedron)) six += g;
      if (labels == tablegen::Labels::Ternary && kind == cells::CellKind::Cube) cube = g;
    }
  }
  fmt::print("\ncube ternary table: {:.3f} s (target < 1 s; the paper authors' generator: about 0.4 s here)\n", cube);
  fmt::print("six catalogue cells (cube, tet, pyramid, bipyramid, wedge, octahedron), ternary: {:.3f} s (target < 3 s)\n", six);
  return 0;
}
