// Times mesh_grid (extended MC, classic MC, SnapMC 0.3; 1 and 2 threads; best of N) on the real
// volumes of ../shared/data/volumes. Mesh time only: the volume is in memory, the mesh stays in
// memory. Prints one line per run: `volume mode threads seconds triangles vertices`.
//   bench_grid [--repeat N] [--data DIR] [--only NAME]
//   bench_grid --memory NAME   mesh NAME once (extended) and print peak RSS vs input + output

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <snapmc/mesher/builtin_tables.hpp>
#include <snapmc/mesher/grid_mesher.hpp>

#include <tbb/global_control.h>

namespace {

struct Entry {
  const char* name;
  const char* file;
  std::array<std::int64_t, 3> dims;
  bool is_float;
  double iso;
};

const Entry kEntries[] = {
    {"aneurism", "aneurism/aneurism_256x256x256_uint8.raw", {256, 256, 256}, false, 100.5},
    {"bonsai", "bonsai/bonsai_256x256x256_uint8.raw", {256, 256, 256}, false, 30.5},
    {"engine", "engine/engine_256x256x128_uint8.raw", {256, 256, 128}, false, 100.5},
    {"fuel", "fuel/fuel_64x64x64_uint8.raw", {64, 64, 64}, false, 80.0},
    {"silicium", "silicium/silicium_98x34x34_uint8.raw", {98, 34, 34}, false, 60.5},
    {"marschner_lobb", "marschner_lobb/marschner_lobb_41x41x41_float32.raw", {41, 41, 41}, true, 0.5},
};

bool load(const std::filesystem::path& dir, const Entry& e, snapmc::Volume& v) {
  std::ifstream in(dir / e.file, std::ios::binary);
  if (!in) return false;
  const auto n = static_cast<std::size_t>(e.dims[0] * e.dims[1] * e.dims[2]);
  v.dims = e.dims;
  if (e.is_float) {
    std::vector<float> vals(n);
    in.read(reinterpret_cast<char*>(vals.data()), static_cast<std::streamsize>(n * 4));
    if (in.gcount() != static_cast<std::streamsize>(n * 4)) return false;
    v.values = std::move(vals);
  } else {
    std::vector<std::uint8_t> vals(n);
    in.read(reinterpret_cast<char*>(vals.data()), static_cast<std::streamsize>(n));
    if (in.gcount() != static_cast<std::streamsize>(n)) return false;
    v.values = std::move(vals);
  }
  return true;
}

double peak_rss_mb() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return static_cast<double>(ru.ru_maxrss) / 1024.0;
}

}  // namespace

int main(int argc, char** argv) {
  int repeat = 5;
  std::filesystem::path dir = std::filesystem::path(SNAPMC_SHARED_DATA) / "volumes";
  std::string only, memory;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--repeat" && i + 1 < argc) repeat = std::max(1, std::atoi(argv[++i]));
    else if (a == "--data" && i + 1 < argc) dir = argv[++i];
    else if (a == "--only" && i + 1 < argc) only = argv[++i];
    else if (a == "--memory" && i + 1 < argc) memory = argv[++i];
    else {
      std::fprintf(stderr, "usage: bench_grid [--repeat N] [--data DIR] [--only NAME] [--memory NAME]\n");
      return 2;
    }
  }
  const auto& ternary = snapmc::mesher::cube_table(snapmc::tablegen::Labels::Ternary);
  const auto& binary = snapmc::mesher::cube_table(snapmc::tablegen::Labels::Binary);

  if (!memory.empty()) {
    for (const auto& e : kEntries) {
      if (memory != e.name) continue;
      snapmc::Volume v;
      if (!load(dir, e, v)) {
        std::printf("%s MISSING %s\n", e.name, (dir / e.file).c_str());
        return 1;
      }
      const double before = peak_rss_mb();
      snapmc::mesher::GridMeshOptions o;
      o.isovalue = e.iso;
      o.table = &ternary;
      o.threads = 2;
      const auto m = snapmc::mesher::mesh_grid(v, o);
      const double input_mb = static_cast<double>(v.num_points() * (e.is_float ? 4 : 1)) / 1048576.0;
      const double output_mb = static_cast<double>(m.points.size() * sizeof(snapmc::Point3) + m.triangles.size() * 12) / 1048576.0;
      const double peak = peak_rss_mb();
      std::printf("memory %s peak_rss_mb %.1f rss_before_mesh_mb %.1f input_mb %.1f output_mb %.1f ratio %.2f\n", e.name, peak,
                  before, input_mb, output_mb, peak / (input_mb + output_mb));
      return 0;
    }
    std::fprintf(stderr, "unknown volume %s\n", memory.c_str());
    return 2;
  }

  for (const auto& e : kEntries) {
    if (!only.empty() && only != e.name) continue;
    snapmc::Volume v;
    if (!load(dir, e, v)) {
      std::printf("%s MISSING %s\n", e.name, (dir / e.file).c_str());
      continue;
    }
    struct Mode {
      const char* name;
      const snapmc::tablegen::IsoTable* table;
      double snap;
    };
    for (const Mode& mode : {Mode{"extended", &ternary, 0.0}, Mode{"classic", &binary, 0.0}, Mode{"snapmc0.3", &ternary, 0.3}}) {
      for (int threads : {1, 2}) {
        tbb::global_control gc(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
        snapmc::mesher::GridMeshOptions o;
        o.isovalue = e.iso;
        o.table = mode.table;
        o.snap = mode.snap;
        o.threads = threads;
        double best = 1e30;
        snapmc::mesher::GridMeshStats st;
        for (int r = 0; r < repeat; ++r) {
          const auto t0 = std::chrono::steady_clock::now();
          const auto m = snapmc::mesher::mesh_grid(v, o, &st);
          best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        }
        std::printf("%s %s %d %.6f %llu %llu  (label %.4f snap %.4f count %.4f write %.4f position %.4f)\n", e.name, mode.name,
                    threads, best, static_cast<unsigned long long>(st.triangles), static_cast<unsigned long long>(st.vertices),
                    st.label_s, st.snap_s, st.count_s, st.write_s, st.position_s);
        std::fflush(stdout);
      }
    }
  }
  return 0;
}
