// Times make_manifold (and remove_pillows after it) on surface files (PLY/OFF/... anything formats::read_surface reads), with
// 1 and 2 threads, best of N runs. Prints one line per file and thread count:
// `file threads seconds triangles vertices_added edges_unglued`.
//   bench_manifold [--repeat N] [--threads N] FILE...   (default: 1 and 2 threads)
// Make the inputs with e.g. `snapmc mesh bonsai_256x256x256_uint8.raw --iso 30.5 --snap 0.3 -o b.ply`.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <limits>
#include <string>
#include <vector>

#include <snapmc/formats/surface_io.hpp>
#include <snapmc/repair/manifold.hpp>
#include <snapmc/repair/pillows.hpp>

#include <tbb/global_control.h>

int main(int argc, char** argv) {
  int repeat = 10;
  std::vector<int> thread_counts = {1, 2};
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--repeat") == 0 && i + 1 < argc)
      repeat = std::max(1, std::atoi(argv[++i]));
    else if (std::strcmp(argv[i], "--threads") == 0 && i + 1 < argc)
      thread_counts = {std::max(1, std::atoi(argv[++i]))};
    else
      files.emplace_back(argv[i]);
  }
  if (files.empty()) {
    std::fprintf(stderr, "usage: bench_manifold [--repeat N] [--threads N] FILE...\n");
    return 2;
  }
  std::printf("%-40s %7s %10s %10s %10s %8s %8s %8s\n", "file", "threads", "seconds", "pillows s", "triangles", "added",
              "unglued", "pillows");
  for (const auto& f : files) {
    snapmc::SurfaceMesh mesh;
    try {
      mesh = snapmc::formats::read_surface(f);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s\n", e.what());
      return 1;
    }
    for (int threads : thread_counts) {
      tbb::global_control gc(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
      double best = std::numeric_limits<double>::infinity();
      snapmc::repair::ManifoldResult r;
      for (int k = 0; k < repeat; ++k) {
        r = {};  // free the previous result outside the timed part
        const auto t0 = std::chrono::steady_clock::now();
        r = snapmc::repair::make_manifold(mesh);
        const auto t1 = std::chrono::steady_clock::now();
        best = std::min(best, std::chrono::duration<double>(t1 - t0).count());
      }
      // remove_pillows on the unglued mesh, as --manifold runs it (moved in: a copy made outside the timing)
      double best_p = std::numeric_limits<double>::infinity();
      std::uint64_t pillows = 0;
      for (int k = 0; k < repeat; ++k) {
        snapmc::SurfaceMesh in = r.mesh;
        const auto t0 = std::chrono::steady_clock::now();
        const auto p = snapmc::repair::remove_pillows(std::move(in));
        const auto t1 = std::chrono::steady_clock::now();
        best_p = std::min(best_p, std::chrono::duration<double>(t1 - t0).count());
        pillows = p.pillows;
      }
      std::printf("%-40s %7d %10.4f %10.4f %10zu %8llu %8llu %8llu\n", f.c_str(), threads, best, best_p,
                  mesh.triangles.size(), static_cast<unsigned long long>(r.vertices_added),
                  static_cast<unsigned long long>(r.edges_unglued), static_cast<unsigned long long>(pillows));
    }
  }
  return 0;
}
