// `snapmc quality MESH [MESH2] [--ref REFERENCE] [--json] [--svg FILE] [--unit L]` and
// `snapmc repair IN -o OUT [--separate EPS] [--keep-pillows]`.
#include "commands.hpp"
#include "json.hpp"
#include "outputs.hpp"

#include <snapmc/formats/surface_io.hpp>
#include <snapmc/repair/manifold.hpp>
#include <snapmc/repair/pillows.hpp>
#include <snapmc/quality/analyze.hpp>
#include <snapmc/quality/distance.hpp>
#include <snapmc/quality/histogram_svg.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace snapmc::cli {

namespace {

struct QualityArgs {
  std::vector<std::string> meshes;
  std::string ref;
  std::string svg;
  bool json = false;
  double unit = 1.0;
  double samples_per_triangle = 10.0;
};

struct RepairArgs {
  std::string in;
  std::string out;
  double separate = 0.0;
  bool ascii = false, drop_pillows = false, keep_pillows = false;
};


std::string distance_json(const quality::DistanceStats& d) {
  return fmt::format("{{\"hausdorff\": {}, \"mean\": {}, \"rms\": {}, \"samples\": {}}}", json_number(d.hausdorff),
                     json_number(d.mean), json_number(d.rms), d.total_samples);
}

/// Distances between surfaces with NaN or infinite points would be meaningless numbers (the
/// quality figures instead leave those triangles out and say so): refuse them.
void reject_nonfinite_for_distance(const SurfaceMesh& m, const std::string& file) {
  const auto bad = std::count_if(m.points.begin(), m.points.end(), [](const Point3& p) {
    return !(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]));
  });
  if (bad > 0)
    throw std::invalid_argument(fmt::format(
        "{}: {} point{} with NaN or infinite coordinates; --ref distances need finite points", file, bad,
        bad == 1 ? "" : "s"));
}

void run_quality(const QualityArgs& a) {
  if (!(a.unit > 0) || !std::isfinite(a.unit))
    throw std::invalid_argument(fmt::format("--unit must be a positive length, got {}", a.unit));
  if (!(a.samples_per_triangle >= 0) || !std::isfinite(a.samples_per_triangle))
    throw std::invalid_argument(fmt::format("--samples-per-triangle must be >= 0, got {}", a.samples_per_triangle));
  quality::AnalyzeOptions aopt;
  aopt.length_unit = a.unit;
  quality::DistanceOptions dopt;
  dopt.length_unit = a.unit;
  dopt.samples_per_triangle = a.samples_per_triangle;
  RunFiles files;
  for (const auto& m : a.meshes) files.input("input", m);
  files.input("--ref", a.ref);
  files.output("--svg", a.svg);
  files.validate();

  SurfaceMesh ref;
  if (!a.ref.empty()) {
    ref = formats::read_surface(a.ref);
    reject_nonfinite_for_distance(ref, a.ref);
  }

  std::vector<quality::NamedHistograms> hists;
  std::string json = "{\"meshes\": [\n", text;  // printed once every mesh is done
  for (std::size_t i = 0; i < a.meshes.size(); ++i) {
    const std::string& file = a.meshes[i];
    const SurfaceMesh mesh = formats::read_surface(file);
    const quality::MeshQuality q = quality::analyze(mesh, aopt);
    hists.push_back(quality::named_histograms(std::filesystem::path(file).filename().string(), q));
    std::string dist_json;
    std::string dist_text;
    if (!a.ref.empty()) {
      reject_nonfinite_for_distance(mesh, file);
      const auto to_ref = quality::directed_distance(mesh, ref, dopt);
      const auto from_ref = quality::directed_distance(ref, mesh, dopt);
      dist_json = fmt::format(",\n \"reference\": {{\"file\": {}, \"to_reference\": {}, \"from_reference\": {}, "
                              "\"hausdorff\": {}}}",
                              json_string(a.ref), distance_json(to_ref), distance_json(from_ref),
                              json_number(std::max(to_ref.hausdorff, from_ref.hausdorff)));
      dist_text = fmt::format(
          "  distance to {}: Hausdorff {:.6g} (mesh->ref {:.6g}, ref->mesh {:.6g}), mean {:.6g} / {:.6g}, "
          "RMS {:.6g} / {:.6g}\n",
          a.ref, std::max(to_ref.hausdorff, from_ref.hausdorff), to_ref.hausdorff, from_ref.hausdorff, to_ref.mean,
          from_ref.mean, to_ref.rms, from_ref.rms);
    }
    if (a.json) {
      if (i) json += ",\n";
      json += fmt::format("{{\"file\": {},\n \"quality\": {}{}}}", json_string(file), quality::to_json(q), dist_json);
    } else {
      text += quality::to_text(q, file) + dist_text;
    }
  }
  json += "\n]}\n";
  if (!a.svg.empty())
    files.write("--svg", [&](const std::filesystem::path& tmp) { quality::write_angle_histogram_svg(tmp, hists); });
  files.commit();
  fmt::print("{}", a.json ? json : text);
  if (!a.svg.empty() && !a.json) fmt::print("angle histograms written to {}\n", a.svg);
}

void run_repair(const RepairArgs& a) {
  if (a.keep_pillows && a.drop_pillows) throw std::invalid_argument("--keep-pillows and --drop-pillows contradict each other");
  if (!(a.separate >= 0) || !std::isfinite(a.separate))
    throw std::invalid_argument(fmt::format("--separate must be a distance >= 0, got {}", a.separate));
  (void)formats::surface_format_from_path(a.out);  // fail on a bad output name before the work
  RunFiles files;
  files.input("input", a.in);
  files.output("-o", a.out);
  files.validate();
  const SurfaceMesh in = formats::read_surface(a.in);
  repair::ManifoldOptions opt;
  opt.separate = a.separate;
  repair::ManifoldResult r = repair::make_manifold(in, opt);
  std::uint64_t pillow_triangles = 0;
  const bool drop = !a.keep_pillows;  // a manifold for a solver has no zero-volume components
  if (drop) {
    auto p = repair::remove_pillows(std::move(r.mesh));
    pillow_triangles = p.triangles_removed;
    r.mesh = std::move(p.mesh);
  }
  formats::WriteOptions wopt;
  wopt.ascii = a.ascii;
  files.write("-o", [&](const std::filesystem::path& tmp) { formats::write_surface(tmp, r.mesh, wopt); });
  files.commit();
  const quality::MeshQuality q = quality::analyze(r.mesh);
  fmt::print("{}: {} triangles; {} edges unglued, {} vertices split ({} copies added); wrote {} ({} points)\n", a.in,
             in.triangles.size(), r.edges_unglued, r.vertices_split, r.vertices_added, a.out, r.mesh.points.size());
  if (drop) fmt::print("pillows: {} triangles removed\n", pillow_triangles);
  fmt::print("result: boundary edges {}, non-manifold edges {}, non-manifold vertices {}, components {}, Euler {}\n",
             q.boundary_edges, q.non_manifold_edges, q.non_manifold_vertices, q.components, q.euler_characteristic);
}

}  // namespace

void add_quality_commands(CLI::App& app) {
  auto qa = std::make_shared<QualityArgs>();
  CLI::App* quality = app.add_subcommand(
      "quality",
      "Mesh quality of one or two surface meshes: angles, lengths, areas, radius ratio (2r/R, equilateral = 1), "
      "degenerate and duplicate triangles, boundary / non-manifold / inconsistently oriented edges, non-manifold "
      "vertices, components, Euler characteristic; with --ref, the METRO-style distance to a reference surface.");
  quality->add_option("MESH", qa->meshes, "Surface mesh(es): .ply .off .obj .stl .vtp (one or two)")
      ->required()
      ->expected(1, 2)
      ->check(CLI::ExistingFile);
  quality->add_option("--ref", qa->ref, "Reference surface: report Hausdorff, mean and RMS distance both ways")
      ->check(CLI::ExistingFile);
  quality->add_flag("--json", qa->json,
                    "Print JSON: {\"meshes\": [{\"file\", \"quality\": {...}, \"reference\": {...}}]}");
  quality->add_option("--svg", qa->svg, "Write min/max angle histograms of the mesh(es) to this SVG file");
  quality->add_option("--unit", qa->unit, "Length unit (e.g. the grid spacing): lengths / L, areas / L^2")
      ->capture_default_str();
  quality->add_option("--samples-per-triangle", qa->samples_per_triangle, "Distance face samples per triangle")
      ->capture_default_str();
  quality->callback([qa] { run_quality(*qa); });

  auto ra = std::make_shared<RepairArgs>();
  CLI::App* repair = app.add_subcommand(
      "repair",
      "Unglue a non-manifold (SnapMC) surface into a consistently oriented 2-manifold: same triangles, vertices "
      "shared by several sheets split into one copy per sheet.");
  repair->add_option("IN", ra->in, "Input surface mesh")->required()->check(CLI::ExistingFile);
  repair->add_option("-o,--output", ra->out, "Output surface mesh (.ply .off .obj .stl .vtp)")->required();
  repair->add_option("--separate", ra->separate,
                     "Move each copy of a split vertex this far along its own sheet's normal (for tools that weld "
                     "coincident vertices)")
      ->capture_default_str();
  repair->add_flag("--ascii", ra->ascii, "ASCII PLY / STL / VTP output");
  repair->add_flag("--drop-pillows", ra->drop_pillows,
                   "Remove pillows (the default): closed zero-volume pieces made only of reverse-twin triangle pairs");
  repair->add_flag("--keep-pillows", ra->keep_pillows,
                   "Keep the pillows: the output then has exactly the input's triangles");
  repair->callback([ra] { run_repair(*ra); });
}

}  // namespace snapmc::cli
