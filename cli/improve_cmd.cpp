// `snapmc improve IN -o OUT --volume VOL|--mesh GRID --iso V`: the quality pass on a surface file,
// against the interpolant of the input it was meshed from (trilinear per voxel of a volume,
// linear per tetrahedron of an unstructured mesh).
#include "commands.hpp"
#include "improve_report.hpp"
#include "input_kind.hpp"
#include "json.hpp"
#include "outputs.hpp"
#include "unstructured_input.hpp"

#include <snapmc/formats/surface_io.hpp>
#include <snapmc/formats/unstructured_io.hpp>
#include <snapmc/formats/volume_io.hpp>
#include <snapmc/mesher/improve.hpp>
#include <snapmc/mesher/iso_field.hpp>

#include <fmt/format.h>
#include <tbb/global_control.h>

#include <cmath>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

namespace snapmc::cli {

namespace {

struct ImproveArgs {
  std::string in, out, volume, mesh, field, stats_json, reference;
  double iso = 0, target_angle = 20, reference_distance = 0;
  std::optional<double> surface_distance;  ///< unset: the pass's default for the field
  bool reference_distance_given = false;
  int threads = 0;
  bool stats = false, ascii = false;
};

void run_improve(const ImproveArgs& a) {
  if (!std::isfinite(a.iso)) throw std::invalid_argument(fmt::format("--iso must be a finite number, got {}", a.iso));
  if (!(a.target_angle > 0 && a.target_angle < 60))
    throw std::invalid_argument(fmt::format("--target-angle must be in (0, 60) degrees, got {}", a.target_angle));
  check_surface_distance(a.surface_distance);
  if (a.volume.empty() == a.mesh.empty())
    throw std::invalid_argument("give the field's source: --volume VOL or --mesh GRID (one of them)");
  if (a.reference.empty() && a.reference_distance_given)
    throw std::invalid_argument("--reference-distance needs --reference SURFACE");
  if (!a.reference.empty() && !a.reference_distance_given)
    throw std::invalid_argument("--reference needs --reference-distance L (e.g. one grid spacing)");
  if (!a.reference.empty() && !(a.reference_distance > 0 && std::isfinite(a.reference_distance)))
    throw std::invalid_argument(
        fmt::format("--reference-distance must be a finite distance > 0 with --reference, got {}", a.reference_distance));
  if (lower_extension(a.volume) == ".raw")  // its dims, type, byte order, spacing and origin are not known here
    throw std::invalid_argument(fmt::format("{}: --volume needs a volume with a header (.nhdr, .nrrd, .vtk, .vti); "
                                            "describe a raw file with a detached NRRD header", a.volume));
  (void)formats::surface_format_from_path(a.out);
  RunFiles files;
  files.input("input", a.in);
  files.input("--volume", a.volume);
  files.input("--mesh", a.mesh);
  files.input("--reference", a.reference);
  files.output("-o", a.out);
  files.output("--stats-json", a.stats_json);
  files.validate();
  std::optional<tbb::global_control> limit;
  if (a.threads > 0) limit.emplace(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(a.threads));

  SurfaceMesh in = formats::read_surface(a.in);
  Volume vol;
  UnstructuredGrid grid;
  std::unique_ptr<mesher::IsoField> field;
  if (!a.volume.empty()) {
    vol = formats::read_volume(a.volume, {}, a.field);
    field = mesher::grid_iso_field(vol, a.iso);
  } else {
    grid = read_unstructured_input(a.mesh);
    field = mesher::unstructured_iso_field(grid, a.field, a.iso);
  }
  SurfaceMesh reference;
  mesher::ImproveOptions o;
  if (!a.reference.empty()) {
    reference = formats::read_surface(a.reference);
    o.reference = &reference;
    o.reference_distance = a.reference_distance;
  }
  o.target_angle_deg = a.target_angle;
  o.surface_distance = a.surface_distance;
  o.threads = a.threads;
  mesher::ImproveStats st;
  const SurfaceMesh out = mesher::improve_mesh(std::move(in), *field, o, &st);

  formats::WriteOptions wo;
  wo.ascii = a.ascii;
  files.write("-o", [&](const std::filesystem::path& tmp) { formats::write_surface(tmp, out, wo); });
  const auto figures = improve_figures(st);
  if (!a.stats_json.empty()) {
    std::string j = fmt::format("{{\n  \"input\": {},\n  \"volume\": {},\n  \"isovalue\": {},\n  \"triangles\": {},\n"
                                "  \"vertices\": {}",
                                json_string(a.in), json_string(a.volume.empty() ? a.mesh : a.volume), json_number(a.iso), out.triangles.size(),
                                out.points.size());
    for (const auto& [k, v] : figures) j += fmt::format(",\n  \"{}\": {}", k, v);
    files.write_text("--stats-json", j + "\n}\n");
  }
  files.commit();
  if (a.stats) {
    fmt::print("{:<32} {}\n{:<32} {}\n", "triangles", out.triangles.size(), "vertices", out.points.size());
    for (const auto& [k, v] : figures) fmt::print("{:<32} {}\n", k, v);
  }
  warn_remaining(st, a.target_angle, "than --reference-distance from --reference");
}

}  // namespace

void add_improve_command(CLI::App& app) {
  auto a = std::make_shared<ImproveArgs>();
  auto* cmd = app.add_subcommand("improve", "Quality pass on a surface meshed from a volume or a tetrahedral mesh: edge "
                                            "flips, vertex relocations kept on the input's isosurface, edge collapses");
  cmd->add_option("input", a->in, "Surface mesh (.ply .off .obj .stl .vtp), e.g. `snapmc mesh --manifold` output")
      ->required();
  cmd->add_option("-o,--output", a->out, "Output surface: .ply .off .obj .stl .vtp")->required();
  cmd->add_option("--volume", a->volume, "The volume the surface was meshed from (.nrrd .nhdr .vtk .vti)");
  cmd->add_option("--mesh", a->mesh,
                  "Or the unstructured mesh it was meshed from (.vtu .msh .vtk): its tetrahedra carry the field");
  cmd->add_option("--iso", a->iso, "The isovalue it was meshed at")->required();
  cmd->add_option("--field", a->field, "Point scalar array of the volume or mesh (default: the first scalar one)");
  cmd->add_option("--reference", a->reference,
                  "Surface to keep close (e.g. `snapmc mesh --snap 0` output): no change may take a point of it "
                  "farther than --reference-distance from the output, or one already farther, farther still");
  auto* distance = cmd->add_option("--reference-distance", a->reference_distance,
                  "With --reference: the distance to keep it within, in world units (e.g. one grid spacing)");
  cmd->add_option("--target-angle", a->target_angle, "Smallest angle to reach, degrees (default 20)");
  cmd->add_option("--surface-distance", a->surface_distance, surface_distance_help);
  cmd->add_option("--threads", a->threads, "Worker threads (0 = all)")->check(CLI::Range(0, 1 << 20));
  cmd->add_flag("--stats", a->stats, "Print the pass's figures");
  cmd->add_option("--stats-json", a->stats_json, "Write the figures as JSON to FILE");
  cmd->add_flag("--ascii", a->ascii, "ASCII output (PLY, STL, VTP)");
  cmd->callback([a, distance] {
    a->reference_distance_given = distance->count() > 0;
    run_improve(*a);
  });
}

}  // namespace snapmc::cli
