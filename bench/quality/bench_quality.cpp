// bench_quality: one CGAL Polygon Mesh Processing operation on a surface file, timed, for the
// quality comparison of bench/quality/run.py.
//
//   bench_quality OP IN OUT [--edge-length L] [--iterations N] [--repeat R] [--json FILE]
//                 [--no-self-intersection-check]
//     OP: remesh   isotropic_remeshing, target edge length L, N iterations, protect_constraints off
//         smooth   angle_and_area_smoothing, N iterations, use_safety_constraints, do_project
//                  (area smoothing only with Ceres, which Debian's CGAL is built without)
//         relax    tangential_relaxation, N iterations (CGAL >= 5.5; no projection in 5.5.1)
//     The input is read with snapmc's readers and converted to a CGAL::Surface_mesh (a soup that is
//     not a valid polygon mesh is first oriented by orient_polygon_soup, which splits non-manifold
//     vertices; the JSON says so). Each of the R repeats runs on a fresh copy; the best time of
//     the operation alone (no I/O, no conversion) is reported. OUT gets the last result.
//   bench_quality cell-size MESH.vtu|.vtk
//     Prints the mean edge length of the tetrahedra of an unstructured mesh (the "cell size" the
//     comparison uses as length unit and remeshing target there).
//
// The JSON (stdout, or --json FILE) always says "status": "ok" or "failed" (+ "error"); a CGAL
// exception is a failed run with exit status 3. A crash is left to the caller, which runs every
// case in its own process.
#include <snapmc/formats/surface_io.hpp>
#include <snapmc/formats/unstructured_io.hpp>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/version.h>
#include <CGAL/Polygon_mesh_processing/angle_and_area_smoothing.h>
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/remesh.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Polygon_mesh_processing/tangential_relaxation.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <iostream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Mesh = CGAL::Surface_mesh<K::Point_3>;
namespace PMP = CGAL::Polygon_mesh_processing;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::string json_escape(const std::string& s) {
  std::string o = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') {
      o += '\\';
      o += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(static_cast<unsigned char>(c)));
      o += buf;
    } else {
      o += c;
    }
  }
  return o + "\"";
}

std::string num(double x) {
  if (!std::isfinite(x)) return "null";
  std::ostringstream s;
  s.precision(9);
  s << x;
  return s.str();
}

struct Args {
  std::string op, in, out, json;
  double edge_length = 1.0;
  int iterations = 3;
  int repeat = 1;
  bool self_intersection_check = true;
};

[[noreturn]] void usage(const std::string& why) {
  std::cerr << "bench_quality: " << why
            << "\nusage: bench_quality remesh|smooth|relax IN OUT [--edge-length L] [--iterations N] [--repeat R] "
               "[--json FILE] [--no-self-intersection-check]\n       bench_quality cell-size MESH\n";
  std::exit(2);
}

Args parse(int argc, char** argv) {
  Args a;
  std::vector<std::string> pos;
  for (int i = 1; i < argc; ++i) {
    const std::string s = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage(s + " needs a value");
      return argv[++i];
    };
    try {
      if (s == "--edge-length")
        a.edge_length = std::stod(value());
      else if (s == "--iterations")
        a.iterations = std::stoi(value());
      else if (s == "--repeat")
        a.repeat = std::stoi(value());
      else if (s == "--json")
        a.json = value();
      else if (s == "--no-self-intersection-check")
        a.self_intersection_check = false;
      else if (s.starts_with("--"))
        usage("unknown option " + s);
      else
        pos.push_back(s);
    } catch (const std::logic_error&) {
      usage("bad value for " + s);
    }
  }
  if (pos.empty()) usage("no operation");
  a.op = pos[0];
  if (a.op == "cell-size") {
    if (pos.size() != 2) usage("cell-size takes one mesh");
    a.in = pos[1];
    return a;
  }
  if (a.op != "remesh" && a.op != "smooth" && a.op != "relax") usage("unknown operation " + a.op);
  if (pos.size() != 3) usage("expected IN and OUT");
  a.in = pos[1];
  a.out = pos[2];
  if (!(a.edge_length > 0) || !std::isfinite(a.edge_length)) usage("--edge-length must be positive");
  if (a.iterations < 1 || a.repeat < 1) usage("--iterations and --repeat must be >= 1");
  return a;
}

int cell_size(const std::string& file) {
  const snapmc::UnstructuredGrid g = snapmc::formats::read_unstructured(file);
  double sum = 0;
  std::uint64_t n = 0;
  for (std::size_t c = 0; c < g.num_cells(); ++c) {
    if (g.cell_types[c] != 10) continue;  // VTK_TETRA
    const auto* v = &g.connectivity[static_cast<std::size_t>(g.offsets[c])];
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j) {
        const auto& p = g.points[static_cast<std::size_t>(v[i])];
        const auto& q = g.points[static_cast<std::size_t>(v[j])];
        sum += std::sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2]));
        ++n;
      }
  }
  if (n == 0) {
    std::cerr << "bench_quality: " << file << " has no tetrahedra\n";
    return 2;
  }
  std::cout.precision(9);
  std::cout << sum / static_cast<double>(n) << "\n";
  return 0;
}

/// snapmc mesh -> CGAL::Surface_mesh; `oriented` says whether the soup had to be repaired first.
Mesh to_cgal(const snapmc::SurfaceMesh& in, bool& oriented) {
  std::vector<K::Point_3> pts;
  pts.reserve(in.points.size());
  for (const auto& p : in.points) pts.emplace_back(p[0], p[1], p[2]);
  std::vector<std::vector<std::size_t>> polys;
  polys.reserve(in.triangles.size());
  for (const auto& t : in.triangles) polys.push_back({t[0], t[1], t[2]});
  oriented = false;
  if (!PMP::is_polygon_soup_a_polygon_mesh(polys)) {
    PMP::orient_polygon_soup(pts, polys);
    oriented = true;
  }
  Mesh m;
  PMP::polygon_soup_to_polygon_mesh(pts, polys, m);
  return m;
}

snapmc::SurfaceMesh from_cgal(const Mesh& m) {
  snapmc::SurfaceMesh out;
  std::vector<std::uint32_t> index(m.number_of_vertices() + m.number_of_removed_vertices(),
                                   std::numeric_limits<std::uint32_t>::max());
  for (const auto v : m.vertices()) {
    index[v.idx()] = static_cast<std::uint32_t>(out.points.size());
    const auto& p = m.point(v);
    out.points.push_back({p.x(), p.y(), p.z()});
  }
  for (const auto f : m.faces()) {
    std::array<std::uint32_t, 3> t{};
    int k = 0;
    for (const auto v : CGAL::vertices_around_face(m.halfedge(f), m)) {
      if (k < 3) t[static_cast<std::size_t>(k)] = index[v.idx()];
      ++k;
    }
    if (k != 3) throw std::runtime_error("result has a face that is not a triangle");
    out.triangles.push_back(t);
  }
  return out;
}

void run_op(const Args& a, Mesh& m) {
  const auto its = static_cast<unsigned>(a.iterations);
  if (a.op == "remesh") {
    PMP::isotropic_remeshing(faces(m), a.edge_length, m,
                             CGAL::parameters::number_of_iterations(its).protect_constraints(false));
  } else if (a.op == "smooth") {
    PMP::angle_and_area_smoothing(m, CGAL::parameters::number_of_iterations(its)
                                         .use_safety_constraints(true)
                                         .use_angle_smoothing(true)
                                         .use_area_smoothing(false)  // needs Ceres; CGAL would skip it anyway
                                         .do_project(true));
  } else {
    PMP::tangential_relaxation(m, CGAL::parameters::number_of_iterations(its));
  }
}

}  // namespace

int main(int argc, char** argv) {
  const Args a = parse(argc, argv);
  if (a.op == "cell-size") {
    try {
      return cell_size(a.in);
    } catch (const std::exception& e) {
      std::cerr << "bench_quality: " << e.what() << "\n";
      return 2;
    }
  }
  std::ostringstream js;
  js << "{\"op\": " << json_escape(a.op) << ", \"cgal\": " << json_escape(CGAL_VERSION_STR)
     << ", \"input\": " << json_escape(a.in) << ", \"iterations\": " << a.iterations;
  if (a.op == "remesh") js << ", \"edge_length\": " << num(a.edge_length);
  if (a.op == "smooth") js << ", \"area_smoothing\": false, \"do_project\": true, \"use_safety_constraints\": true";
  int status = 0;
  try {
    const snapmc::SurfaceMesh in = snapmc::formats::read_surface(a.in);
    auto t0 = Clock::now();
    bool oriented = false;
    const Mesh base = to_cgal(in, oriented);
    js << ", \"convert_s\": " << num(seconds_since(t0)) << ", \"soup_oriented\": " << (oriented ? "true" : "false")
       << ", \"input_triangles\": " << in.triangles.size() << ", \"cgal_vertices\": " << base.number_of_vertices();
    Mesh result;
    double best = std::numeric_limits<double>::infinity();
    js << ", \"times\": [";
    for (int r = 0; r < a.repeat; ++r) {
      Mesh m = base;  // copy outside the timing
      t0 = Clock::now();
      run_op(a, m);
      const double s = seconds_since(t0);
      js << (r ? ", " : "") << num(s);
      best = std::min(best, s);
      result = std::move(m);
    }
    js << "], \"seconds\": " << num(best);
    if (a.op == "smooth" && a.self_intersection_check) {
      // CGAL re-projects after an iteration only when the mesh then does not self-intersect and
      // stops otherwise: a self-intersecting result means (at least) the last projection was skipped.
      t0 = Clock::now();
      const bool si_in = PMP::does_self_intersect(base);
      const bool si_out = PMP::does_self_intersect(result);
      js << ", \"input_self_intersects\": " << (si_in ? "true" : "false")
         << ", \"result_self_intersects\": " << (si_out ? "true" : "false")
         << ", \"projection_skipped\": " << (si_out ? "true" : "false")
         << ", \"self_intersection_check_s\": " << num(seconds_since(t0));
    }
    const snapmc::SurfaceMesh out = from_cgal(result);
    snapmc::formats::write_surface(a.out, out);
    js << ", \"output\": " << json_escape(a.out) << ", \"output_triangles\": " << out.triangles.size()
       << ", \"status\": \"ok\"}";
  } catch (const std::exception& e) {
    js << ", \"status\": \"failed\", \"error\": " << json_escape(e.what()) << "}";
    status = 3;
  }
  const std::string text = js.str() + "\n";
  if (a.json.empty()) {
    std::cout << text;
  } else {
    std::ofstream f(a.json);
    f << text;
    if (!f) {
      std::cerr << "bench_quality: cannot write " << a.json << "\n";
      return 2;
    }
  }
  return status;
}
