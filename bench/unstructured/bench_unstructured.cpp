// Unstructured-mesher benchmark: SnapMC (γ = 0.3) and the extended table without snapping on an
// N³-cube grid split into 6 tetrahedra per cube (N = 60: 1,296,000 tets), against VTK's
// vtkContourFilter and vtkContour3DLinearGrid on the same mesh in the same run (through
// /usr/bin/python3 with Debian's python3-vtk9; the mesh goes over as a binary legacy .vtk file).
// Usage: bench_unstructured [--n N] [--runs R] [--threads T] [--python PATH] [--keep FILE]
#include <snapmc/mesher/unstructured_mesher.hpp>

#include <fmt/format.h>

#include <sys/resource.h>

#include <algorithm>
#include <array>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

using namespace snapmc;

namespace {

double peak_rss_mb() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return static_cast<double>(ru.ru_maxrss) / 1024.0;
}

double field(const Point3& p) {  // a smooth "tangle"-like field on [0,1]^3
  const double x = 4 * p[0] - 2, y = 4 * p[1] - 2, z = 4 * p[2] - 2;
  return x * x * x * x - 5 * x * x + y * y * y * y - 5 * y * y + z * z * z * z - 5 * z * z + 11.8;
}

UnstructuredGrid kuhn_grid(int n) {
  UnstructuredGrid g;
  const int m = n + 1;
  const double h = 1.0 / n;
  g.points.reserve(static_cast<std::size_t>(m) * m * m);
  for (int k = 0; k < m; ++k)
    for (int j = 0; j < m; ++j)
      for (int i = 0; i < m; ++i) g.points.push_back({i * h, j * h, k * h});
  const auto id = [&](int i, int j, int k) { return static_cast<std::int64_t>(i) + m * (static_cast<std::int64_t>(j) + static_cast<std::int64_t>(m) * k); };
  const std::size_t nt = 6ull * n * n * n;
  g.cell_types.assign(nt, 10);
  g.connectivity.reserve(4 * nt);
  g.offsets.reserve(nt + 1);
  g.offsets.push_back(0);
  static const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        for (const auto& p : perms) {
          std::array<int, 3> c{i, j, k};
          g.connectivity.push_back(id(c[0], c[1], c[2]));
          for (int s = 0; s < 3; ++s) {
            ++c[static_cast<std::size_t>(p[s])];
            g.connectivity.push_back(id(c[0], c[1], c[2]));
          }
          g.offsets.push_back(static_cast<std::int64_t>(g.connectivity.size()));
        }
  PointField f;
  f.name = "f";
  for (const auto& p : g.points) f.values.push_back(field(p));
  g.point_fields.push_back(std::move(f));
  return g;
}

template <class T>
void put_be(std::ofstream& out, T v) {
  if constexpr (std::endian::native == std::endian::little) {
    unsigned char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    std::reverse(b, b + sizeof(T));
    out.write(reinterpret_cast<const char*>(b), sizeof(T));
  } else {
    out.write(reinterpret_cast<const char*>(&v), sizeof(T));
  }
}

void write_legacy_vtk(const UnstructuredGrid& g, const std::filesystem::path& path) {
  std::ofstream out(path, std::ios::binary);
  out << "# vtk DataFile Version 3.0\nsnapmc bench\nBINARY\nDATASET UNSTRUCTURED_GRID\n";
  out << "POINTS " << g.num_points() << " double\n";
  for (const auto& p : g.points)
    for (double c : p) put_be(out, c);
  out << "\nCELLS " << g.num_cells() << " " << g.num_cells() * 5 << "\n";
  for (std::size_t c = 0; c < g.num_cells(); ++c) {
    put_be(out, static_cast<std::int32_t>(4));
    for (auto i = g.offsets[c]; i < g.offsets[c + 1]; ++i) put_be(out, static_cast<std::int32_t>(g.connectivity[static_cast<std::size_t>(i)]));
  }
  out << "\nCELL_TYPES " << g.num_cells() << "\n";
  for (std::size_t c = 0; c < g.num_cells(); ++c) put_be(out, static_cast<std::int32_t>(10));
  out << "\nPOINT_DATA " << g.num_points() << "\nSCALARS f double 1\nLOOKUP_TABLE default\n";
  for (double v : g.point_fields[0].values) put_be(out, v);
  out << "\n";
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

const char* kPython = R"PY(
import sys, time, resource, vtk
path, iso, runs = sys.argv[1], float(sys.argv[2]), int(sys.argv[3])
r = vtk.vtkUnstructuredGridReader(); r.SetFileName(path); r.ReadAllScalarsOn(); r.Update()
g = r.GetOutput(); g.GetPointData().SetActiveScalars('f')
def best(make):
    t = 1e300; n = 0
    for _ in range(runs):
        f = make(); f.SetInputData(g); f.SetValue(0, iso)
        t0 = time.perf_counter(); f.Update(); t = min(t, time.perf_counter() - t0)
        n = f.GetOutput().GetNumberOfCells()
    return t, n
def cf():
    f = vtk.vtkContourFilter(); f.SetInputArrayToProcess(0, 0, 0, 0, 'f'); return f
def c3():
    f = vtk.vtkContour3DLinearGrid(); f.SetInputArrayToProcess(0, 0, 0, 0, 'f'); f.MergePointsOn(); return f
t1, n1 = best(cf)
t2, n2 = best(c3)
print(f"vtkContourFilter {t1:.4f} {n1}")
print(f"vtkContour3DLinearGrid {t2:.4f} {n2}")
print(f"python_peak_rss_mb {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.1f}")
)PY";

}  // namespace

int main(int argc, char** argv) {
  int n = 60, runs = 3, threads = 0;
  std::string python = "/usr/bin/python3", keep;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        fmt::print(stderr, "{} needs a value\n", a);
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--n") n = std::stoi(next());
    else if (a == "--runs") runs = std::stoi(next());
    else if (a == "--threads") threads = std::stoi(next());
    else if (a == "--python") python = next();
    else if (a == "--keep") keep = next();
    else {
      fmt::print(stderr, "usage: bench_unstructured [--n N] [--runs R] [--threads T] [--python PATH] [--keep FILE]\n");
      return 2;
    }
  }
  const double iso = 0.0;
  const auto t0 = std::chrono::steady_clock::now();
  const UnstructuredGrid g = kuhn_grid(n);
  const double build_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  fmt::print("mesh: {}^3 cubes x 6 = {} tetrahedra, {} points (built in {:.2f} s), isovalue {}\n", n, g.num_cells(),
             g.num_points(), build_s, iso);
  double rss_before = peak_rss_mb();
  struct Row {
    std::string name;
    double s;
    std::size_t tris;
  };
  std::vector<Row> rows;
  for (double snap : {0.0, 0.3}) {
    mesher::UnstructuredMeshOptions o;
    o.isovalue = iso;
    o.snap = snap;
    o.threads = threads;
    double best = 1e300;
    std::size_t tris = 0;
    mesher::UnstructuredMeshStats st;
    for (int r = 0; r < runs; ++r) {
      const auto m = mesher::mesh_unstructured(g, o, &st);
      best = std::min(best, st.mesh_s);
      tris = m.num_triangles();
    }
    rows.push_back({snap > 0 ? "snapmc SnapMC gamma=0.3" : "snapmc extended table", best, tris});
    fmt::print("  phases ({}): classify {:.3f} edges {:.3f} faces {:.3f} snap {:.3f} extract {:.3f} position {:.3f}\n",
               rows.back().name, st.classify_s, st.edges_s, st.faces_s, st.snap_s, st.extract_s, st.position_s);
  }
  const double rss_after = peak_rss_mb();
  const std::filesystem::path file = keep.empty() ? std::filesystem::temp_directory_path() / fmt::format("snapmc_bench_{}.vtk", n) : std::filesystem::path(keep);
  write_legacy_vtk(g, file);
  const auto script = std::filesystem::temp_directory_path() / "snapmc_bench_unstructured.py";
  std::ofstream(script) << kPython;
  const std::string cmd = fmt::format("'{}' '{}' '{}' {} {}", python, script.string(), file.string(), iso, runs);
  std::FILE* pipe = popen(cmd.c_str(), "r");
  bool vtk_ok = false;
  double py_rss = 0;
  if (pipe) {
    char line[512];
    while (std::fgets(line, sizeof line, pipe)) {
      char name[128];
      double s = 0;
      std::size_t c = 0;
      if (std::sscanf(line, "%127s %lf %zu", name, &s, &c) == 3) {
        rows.push_back({name, s, c});
        vtk_ok = true;
      } else if (std::sscanf(line, "python_peak_rss_mb %lf", &s) == 1) {
        py_rss = s;
      }
    }
    pclose(pipe);
  }
  if (keep.empty()) std::filesystem::remove(file);
  std::filesystem::remove(script);
  if (!vtk_ok) fmt::print("VTK comparison unavailable (needs {} with `import vtk`)\n", python);
  fmt::print("\n| method | best of {} (s) | triangles | time / snapmc SnapMC |\n|---|---:|---:|---:|\n", runs);
  const double ref = rows[1].s;
  for (const auto& r : rows) fmt::print("| {} | {:.4f} | {} | {:.2f} |\n", r.name, r.s, r.tris, r.s / ref);
  fmt::print("\nmemory: snapmc peak RSS {:.1f} MB (mesh in memory {:.1f} MB, meshing added {:.1f} MB); python+VTK peak RSS {:.1f} MB\n",
             rss_after, rss_before, rss_after - rss_before, py_rss);
  return 0;
}
