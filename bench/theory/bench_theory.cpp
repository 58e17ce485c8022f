// Reproduces Table 1 of Raman & Wenger 2008 (SnapMC quality bounds) by exhaustive search over
// every triangle of the extended cube table and every position snapping allows for its
// iso-vertices (model and feasibility rules: snap_theory.hpp). Prints the bounds beside the
// paper's figures, the configurations that attain them, the paper's §7 configurations evaluated
// directly, and, for each extreme, a concrete 4x4x4 field meshed with the real grid mesher.
// Usage: bench_theory [--samples N] [--fields] [--random N]
//   --fields    print the 4x4x4 grids that realise the extremes
//   --random N  also mesh N random 4x4x4 fields per γ and print the worst triangles seen
//   --real DIR  also mesh small real volumes of DIR (e.g. ../shared/data) and print the worst
#include "snap_theory.hpp"

#include <snapmc/mesher/builtin_tables.hpp>
#include <snapmc/mesher/grid_mesher.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <random>
#include <string>
#include <vector>

using namespace snapmc;
using namespace snapmc::theory;

namespace {

constexpr double kGammas[] = {0.1, 0.2, 0.3, 0.4, 0.5};
// Table 1 of the paper (gamma = 0.1 .. 0.4); NaN: not given.
constexpr double kPaper[4][4] = {{0.14, 0.28, 0.42, 0.6},
                                 {0.01, 0.04, 0.08, 0.1},
                                 {4.7, 8.9, 12.7, 6.4},
                                 {164.1, 149.6, 144.2, 162.4}};

struct PaperConfig {
  const char* name;
  const char* claim;
  std::array<Point3, 3> (*pts)(double);
};

// §7, exactly as printed.
const PaperConfig kPaperConfigs[] = {
    {"a", "min edge all gamma; min area 0.1-0.3",
     [](double g) { return std::array<Point3, 3>{{{g, 0, 0}, {0, g, 0}, {0, 0, g}}}; }},
    {"b", "min area 0.4", [](double g) { return std::array<Point3, 3>{{{0, -g, 0}, {1 - g, 0, 0}, {1, 1 - g, 0}}}; }},
    {"c", "min angle 0.1, 0.2", [](double g) { return std::array<Point3, 3>{{{1 - g, 1, 1}, {0, -g, 0}, {1, 1, 1 - g}}}; }},
    {"d", "min angle 0.3", [](double g) { return std::array<Point3, 3>{{{1 - g, 1, 0}, {0, -g, 0}, {1, 1, g}}}; }},
    {"e", "min angle 0.4", [](double g) { return std::array<Point3, 3>{{{1, g, 0}, {0, -g, 0}, {1, 1 + g, 0}}}; }},
    {"f", "max angle 0.1, 0.2", [](double g) { return std::array<Point3, 3>{{{0, 0, g}, {0, 0.5, 0}, {1, g, 0}}}; }},
    {"g", "max angle 0.3, 0.4", [](double g) { return std::array<Point3, 3>{{{-g, 0, 1}, {g, 0, 0}, {1, 0, -g}}}; }},
};

double fig(const Figures& f, int m) {
  switch (m) {
    case 0: return f.min_edge;
    case 1: return f.area;
    case 2: return f.min_angle;
    default: return f.max_angle;
  }
}

std::string pt(const Point3& p) { return fmt::format("({:.4g}, {:.4g}, {:.4g})", p[0], p[1], p[2]); }

std::string fmt_val(double v, int m) { return m >= 2 ? fmt::format("{:.3f}°", v) : fmt::format("{:.5f}", v); }

/// Parameters pulled strictly inside the open snap range so that a real field exists.
std::array<double, 3> inside(const Config& c, std::array<double, 3> p, double gamma) {
  for (int k = 0; k < 3; ++k) {
    const auto kk = static_cast<std::size_t>(k);
    if (c.prims[kk].kind == Prim::Snap) p[kk] = std::clamp(p[kk], 1e-6, gamma - 1e-6);
    // t = gamma exactly is allowed (snapping needs strictly closer) but rounding could snap it
    if (c.prims[kk].kind == Prim::Edge && gamma < 0.5) p[kk] = std::clamp(p[kk], gamma + 1e-7, 1.0 - gamma - 1e-7);
  }
  return p;
}

void print_field(const Volume& v);

struct MeshCheck {
  bool realized = false, found = false;
  Figures tri;          // the mesher's triangle matching the configuration
  Figures worst;        // worst figures over the whole mesh
  std::size_t triangles = 0;
};

MeshCheck mesh_check(const Config& c, const std::array<double, 3>& params, double gamma, Volume* keep) {
  MeshCheck r;
  Volume vol;
  std::array<Point3, 3> exp{};
  if (!realize(c, params, gamma, vol, exp)) return r;
  r.realized = true;
  mesher::GridMeshOptions o;
  o.isovalue = 0.0;
  o.snap = gamma;
  o.table = &mesher::cube_table();
  o.threads = 1;
  const SurfaceMesh mesh = mesher::mesh_grid(vol, o);
  r.triangles = mesh.num_triangles();
  r.worst = {1e300, 1e300, 1e300, -1e300};
  for (const auto& t : mesh.triangles) {
    const auto& a = mesh.points[t[0]];
    const auto& b = mesh.points[t[1]];
    const auto& cc = mesh.points[t[2]];
    const Figures f = triangle_figures(a, b, cc);
    r.worst.min_edge = std::min(r.worst.min_edge, f.min_edge);
    r.worst.area = std::min(r.worst.area, f.area);
    r.worst.min_angle = std::min(r.worst.min_angle, f.min_angle);
    r.worst.max_angle = std::max(r.worst.max_angle, f.max_angle);
    int hit = 0;
    for (const auto& e : exp)
      for (const Point3* q : {&a, &b, &cc})
        if (std::abs((*q)[0] - e[0]) + std::abs((*q)[1] - e[1]) + std::abs((*q)[2] - e[2]) < 1e-7) {
          ++hit;
          break;
        }
    if (hit == 3) {
      r.found = true;
      r.tri = f;
    }
  }
  if (!r.found && std::getenv("SNAPMC_THEORY_DEBUG")) {
    fmt::print("expected {} {} {}\n", pt(exp[0]), pt(exp[1]), pt(exp[2]));
    for (const auto& t : mesh.triangles)
      fmt::print("  tri {} {} {}\n", pt(mesh.points[t[0]]), pt(mesh.points[t[1]]), pt(mesh.points[t[2]]));
    print_field(vol);
  }
  if (keep) *keep = std::move(vol);
  return r;
}

void print_field(const Volume& v) {
  const auto& f = std::get<std::vector<double>>(v.values);
  fmt::print("    4x4x4 field, unit spacing, origin 0, isovalue 0, x fastest; value at (i,j,k):\n");
  for (int k = 0; k < 4; ++k) {
    fmt::print("    k={}:", k);
    for (int j = 0; j < 4; ++j) {
      fmt::print(" [");
      for (int i = 0; i < 4; ++i) fmt::print("{}{:.9g}", i ? " " : "", f[static_cast<std::size_t>(i + 4 * (j + 4 * k))]);
      fmt::print("]");
    }
    fmt::print("\n");
  }
}

}  // namespace

int main(int argc, char** argv) {
  SearchOptions opt;
  bool print_fields = false;
  int random_fields = 0;
  const char* real_data = nullptr;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--samples") && i + 1 < argc) opt.samples = std::stoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--fields")) print_fields = true;
    else if (!std::strcmp(argv[i], "--random") && i + 1 < argc) random_fields = std::stoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--real") && i + 1 < argc) real_data = argv[++i];
    else {
      fmt::print(stderr, "usage: bench_theory [--samples N] [--fields] [--random N] [--real DATA_DIR]\n");
      return 2;
    }
  }
  const auto t0 = std::chrono::steady_clock::now();
  const auto& table = mesher::cube_table();
  EnumerationStats st;
  const auto configs = enumerate_configs(table, &st);
  const double t_enum = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  fmt::print("# SnapMC quality bounds (Raman & Wenger 2008, Table 1) by exhaustive search\n\n");
  fmt::print("Ternary cube table: {} entries, {} triangles. Option combinations: {}, feasible by R1-R5 {}, "
             "rejected R1 {} / R2 {} / R3 {} / R4 {}; {} constraint systems in {} triangle geometries up to the 48 "
             "cube symmetries ({:.2f} s).\n",
             table.num_entries(), st.triangles, st.combinations, st.feasible, st.rejected[0], st.rejected[1],
             st.rejected[2], st.rejected[3], configs.size(), st.geometries, t_enum);
  fmt::print("Sampling {} points per parameter (box corners and midpoints included), then compass search; "
             "rule R6 (difference constraints on log|f|) checked at every point.\n\n",
             opt.samples);

  std::vector<std::array<Extreme, 4>> res, relaxed;
  for (double g : kGammas) {
    SearchStats ss;
    res.push_back(search_bounds(configs, g, opt, &ss));
    fmt::print("γ={}: classes visited {}/{}/{}/{}, systems {}/{}/{}/{}, of which infeasible {}/{}/{}/{}\n", g,
               ss.classes_visited[0], ss.classes_visited[1], ss.classes_visited[2], ss.classes_visited[3],
               ss.systems_visited[0], ss.systems_visited[1], ss.systems_visited[2], ss.systems_visited[3],
               ss.systems_infeasible[0], ss.systems_infeasible[1], ss.systems_infeasible[2], ss.systems_infeasible[3]);
    SearchOptions ro = opt;
    ro.continuous = false;
    relaxed.push_back(search_bounds(configs, g, ro));
  }
  const double t_all = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  fmt::print("## Bounds: search / paper (Table 1)\n\n| | γ=0.1 | γ=0.2 | γ=0.3 | γ=0.4 | γ=0.5 |\n|---|---|---|---|---|---|\n");
  for (int m = 0; m < 4; ++m) {
    fmt::print("| {} |", metric_name(static_cast<Metric>(m)));
    for (std::size_t gi = 0; gi < 5; ++gi) {
      const double v = res[gi][static_cast<std::size_t>(m)].value;
      if (gi < 4) {
        const double p = kPaper[m][gi];
        const bool beats = m == 3 ? v > p + 0.05 : (m == 2 ? v < p - 0.05 : v < p - 0.005);
        fmt::print(" {} / {}{} |", fmt_val(v, m), m >= 2 ? fmt::format("{}°", p) : fmt::format("{}", p),
                   beats ? (m == 3 ? " **above paper**" : " **below paper**") : "");
      } else {
        fmt::print(" {} |", fmt_val(v, m));
      }
    }
    fmt::print("\n");
  }
  fmt::print("\nRules R1-R5 only (box relaxation, no magnitude constraints):\n\n| | γ=0.1 | γ=0.2 | γ=0.3 | γ=0.4 | γ=0.5 |\n|---|---|---|---|---|---|\n");
  for (int m = 0; m < 4; ++m) {
    fmt::print("| {} |", metric_name(static_cast<Metric>(m)));
    for (std::size_t gi = 0; gi < 5; ++gi) fmt::print(" {} |", fmt_val(relaxed[gi][static_cast<std::size_t>(m)].value, m));
    fmt::print("\n");
  }
  fmt::print("\nValues are infima (suprema for max angle) over the feasible parameters: a snapped vertex's "
             "distance s is < γ, so extremes at s = γ are approached, not attained.\n");

  fmt::print("\n## Extremal configurations found\n\n");
  for (std::size_t gi = 0; gi < 5; ++gi) {
    const double g = kGammas[gi];
    for (int m = 0; m < 4; ++m) {
      const Extreme& ex = res[gi][static_cast<std::size_t>(m)];
      const Config& c = configs[ex.config];
      // printed in the witness's frame: the table (not symmetric) really has this triangle there
      const Witness& w = c.witness;
      const auto wp = witness_params(c, ex.params);
      fmt::print("- γ={} {} = {}: entry {} '{}' triangle {}, original signs [", g, metric_name(static_cast<Metric>(m)),
                 fmt_val(ex.value, m), w.entry, entry_string(w.entry), w.triangle);
      for (int j = 0; j < 8; ++j)
        fmt::print("{}{}{}", j ? " " : "", "-0+"[w.orig[static_cast<std::size_t>(j)] + 1], (w.snapped >> j) & 1 ? "s" : "");
      fmt::print("] (s = snapped); {} tuples in this class\n", c.multiplicity);
      for (int k = 0; k < 3; ++k) {
        const auto kk = static_cast<std::size_t>(k);
        fmt::print("    {}  {}{}\n", pt(prim_point(w.prims[kk], wp[kk])), prim_name(w.prims[kk]),
                   prim_has_param(w.prims[kk]) ? fmt::format(" = {:.6g}", wp[kk]) : std::string());
      }
    }
  }

  fmt::print("\n## Paper §7 configurations evaluated as printed\n\n| config | claimed for | γ | min edge | area | min angle | max angle |\n|---|---|---|---|---|---|---|\n");
  for (const auto& pc : kPaperConfigs)
    for (double g : kGammas) {
      const auto p = pc.pts(g);
      const Figures f = triangle_figures(p[0], p[1], p[2]);
      fmt::print("| {} | {} | {} | {:.4f} | {:.4f} | {:.2f}° | {:.2f}° |\n", pc.name, pc.claim, g, f.min_edge, f.area,
                 f.min_angle, f.max_angle);
    }

  fmt::print("\n## Realisation with the grid mesher (mesh_grid, snap = γ)\n\n");
  fmt::print("Each extreme is built as a 4x4x4 field (cube (1..2)^3, snapped distances s pulled to γ - 1e-6) and "
             "meshed; 'found' = the mesh contains the triangle at the predicted points.\n\n");
  fmt::print("| γ | metric | predicted | mesher triangle | whole mesh worst | triangles |\n|---|---|---|---|---|---|\n");
  int failures = 0;
  for (std::size_t gi = 0; gi < 5; ++gi) {
    const double g = kGammas[gi];
    for (int m = 0; m < 4; ++m) {
      const Extreme& ex = res[gi][static_cast<std::size_t>(m)];
      const Config& c = configs[ex.config];
      const auto p = inside(c, ex.params, g);
      Volume vol;
      MeshCheck mc;
      try {
        mc = mesh_check(c, p, g, &vol);
      } catch (const std::exception& e) {
        fmt::print("| {} | {} | mesher threw: {} |\n", g, metric_name(static_cast<Metric>(m)), e.what());
        ++failures;
        continue;
      }
      const double pred = metric_value(c, p, static_cast<Metric>(m));
      if (!mc.realized || !mc.found) ++failures;
      fmt::print("| {} | {} | {} | {} | {} | {} |\n", g, metric_name(static_cast<Metric>(m)), fmt_val(pred, m),
                 !mc.realized ? "NOT REALIZABLE" : (mc.found ? fmt_val(fig(mc.tri, m), m) : "NOT FOUND"),
                 mc.realized ? fmt_val(fig(mc.worst, m), m) : "-", mc.triangles);
      if (print_fields && mc.realized) print_field(vol);
    }
  }
  if (random_fields > 0) {
    // Monte Carlo cross-check of the search from the other side: random 4x4x4 fields (random
    // signs, log-uniform magnitudes, some exact ties) meshed by mesh_grid; the worst triangles seen.
    fmt::print("\n## Random 4x4x4 fields meshed by mesh_grid ({} per γ): worst triangles seen\n\n", random_fields);
    fmt::print("| γ | min edge | min area | min angle | max angle | triangles |\n|---|---|---|---|---|---|\n");
    std::mt19937_64 rng(2008);
    std::uniform_real_distribution<double> U(0.0, 1.0);
    for (std::size_t gi = 0; gi < 5; ++gi) {
      Figures w{1e300, 1e300, 1e300, -1e300};
      std::uint64_t ntri = 0;
      mesher::GridMeshOptions o;
      o.snap = kGammas[gi];
      o.table = &mesher::cube_table();
      o.threads = 1;
      for (int r = 0; r < random_fields; ++r) {
        Volume vol;
        vol.dims = {4, 4, 4};
        std::vector<double> f(64);
        for (double& x : f) {
          const double u = U(rng);
          x = u < 0.1 ? 0.0 : (U(rng) < 0.5 ? -1.0 : 1.0) * std::exp(6.0 * (U(rng) - 0.5));
        }
        vol.values = std::move(f);
        const SurfaceMesh mesh = mesher::mesh_grid(vol, o);
        ntri += mesh.num_triangles();
        for (const auto& t : mesh.triangles) {
          const Figures fg = triangle_figures(mesh.points[t[0]], mesh.points[t[1]], mesh.points[t[2]]);
          w.min_edge = std::min(w.min_edge, fg.min_edge);
          w.area = std::min(w.area, fg.area);
          w.min_angle = std::min(w.min_angle, fg.min_angle);
          w.max_angle = std::max(w.max_angle, fg.max_angle);
        }
      }
      fmt::print("| {} | {} | {} | {} | {} | {} |\n", kGammas[gi], fmt_val(w.min_edge, 0), fmt_val(w.area, 1),
                 fmt_val(w.min_angle, 2), fmt_val(w.max_angle, 3), ntri);
    }
  }
  if (real_data) {
    // Worst triangles on small real volumes (spacing 1 1 1), for comparison with the bounds.
    struct Case {
      const char* file;
      std::int64_t nx, ny, nz;
      std::vector<double> isovalues;
    };
    const Case cases[] = {
        {"volumes/fuel/fuel_64x64x64_uint8.raw", 64, 64, 64, {80.0, 80.5}},
        {"volumes/silicium/silicium_98x34x34_uint8.raw", 98, 34, 34, {60.5, 130.5}},
        {"volumes/nucleon/nucleon_41x41x41_uint8.raw", 41, 41, 41, {50.0, 100.5}},
        {"volumes/neghip/neghip_cropped_64x64x64_uint8.raw", 64, 64, 64, {40.0, 100.5}},
        {"volumes/engine/engine_256x256x128_uint8.raw", 256, 256, 128, {100.0, 100.5}},
    };
    fmt::print("\n## Real volumes meshed by mesh_grid: worst triangles seen\n\n");
    fmt::print("| volume | iso | γ | min edge | min area | min angle | max angle | triangles |\n|---|---|---|---|---|---|---|---|\n");
    for (const auto& cs : cases) {
      const std::string path = std::string(real_data) + "/" + cs.file;
      std::ifstream in(path, std::ios::binary);
      std::vector<std::uint8_t> data(static_cast<std::size_t>(cs.nx * cs.ny * cs.nz));
      if (!in || !in.read(reinterpret_cast<char*>(data.data()), static_cast<std::streamsize>(data.size()))) {
        fmt::print("| {} | missing or short file {} |\n", cs.file, path);
        continue;
      }
      Volume vol;
      vol.dims = {cs.nx, cs.ny, cs.nz};
      vol.values = std::move(data);
      for (double iso : cs.isovalues)
        for (double g : {0.1, 0.2, 0.3, 0.4}) {
          mesher::GridMeshOptions o;
          o.isovalue = iso;
          o.snap = g;
          o.table = &mesher::cube_table();
          const SurfaceMesh mesh = mesher::mesh_grid(vol, o);
          Figures w{1e300, 1e300, 1e300, -1e300};
          for (const auto& t : mesh.triangles) {
            const Figures fg = triangle_figures(mesh.points[t[0]], mesh.points[t[1]], mesh.points[t[2]]);
            w.min_edge = std::min(w.min_edge, fg.min_edge);
            w.area = std::min(w.area, fg.area);
            w.min_angle = std::min(w.min_angle, fg.min_angle);
            w.max_angle = std::max(w.max_angle, fg.max_angle);
          }
          fmt::print("| {} | {} | {} | {} | {} | {} | {} | {} |\n", cs.file, iso, g, fmt_val(w.min_edge, 0),
                     fmt_val(w.area, 1), fmt_val(w.min_angle, 2), fmt_val(w.max_angle, 3), mesh.num_triangles());
        }
    }
  }
  fmt::print("\n{} realisation failures. Total time {:.2f} s.\n", failures, t_all);
  return failures ? 1 : 0;
}
