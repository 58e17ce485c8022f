// `snapmc mesh INPUT --iso V -o OUT`: isosurface of a regular volume with the extended table
// (default), the classic binary table (--classic) or a table file (--table), optionally SnapMC.
#include "commands.hpp"
#include "mesh_args.hpp"
#include "mpi_session.hpp"
#include "json.hpp"
#include "input_kind.hpp"
#include "outputs.hpp"
#include "improve_report.hpp"
#include "unstructured_input.hpp"

#include <snapmc/formats/surface_io.hpp>
#include <snapmc/formats/volume_io.hpp>
#include <snapmc/formats/xit.hpp>
#include <snapmc/mesher/builtin_tables.hpp>
#include <snapmc/formats/unstructured_io.hpp>
#include <snapmc/mesher/grid_mesher.hpp>
#include <snapmc/mesher/improve.hpp>
#include <snapmc/mesher/iso_field.hpp>
#include <snapmc/repair/manifold.hpp>
#include <snapmc/repair/pillows.hpp>
#include <snapmc/mesher/unstructured_mesher.hpp>
#include <snapmc/mesher/value_range.hpp>
#include <snapmc/tablecache/generating_provider.hpp>
#include <snapmc/quality/analyze.hpp>
#include <snapmc/quality/distance.hpp>

#include <fmt/format.h>
#include <tbb/global_control.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <type_traits>
#include <variant>

namespace snapmc::cli {

namespace {

mesher::GridMeshOptions::Duplicates parse_duplicates(const std::string& d) {
  return d == "keep-one"    ? mesher::GridMeshOptions::Duplicates::KeepOne
         : d == "drop-both" ? mesher::GridMeshOptions::Duplicates::DropBoth
                            : mesher::GridMeshOptions::Duplicates::KeepBoth;
}


/// `vol` keeps the volume for the quality pass.
SurfaceMesh mesh_volume(const MeshArgs& a, Report& r, Progress& progress, Volume& vol) {
  // The table (small) before the volume (large), so a table that cannot serve fails at once.
  tablegen::IsoTable file_table;
  const tablegen::IsoTable* table = mesh_table(a, file_table);
  vol = formats::read_volume(a.input, raw_options(a), a.field);
  mesher::GridMeshOptions o = grid_mesh_options(a, table);
  o.progress = progress.callback(a.progress || isatty(STDERR_FILENO));
  warn_if_outside(a.iso, mesher::finite_value_range(view(vol), a.threads), "volume");
  mesher::GridMeshStats st;
  SurfaceMesh mesh = mesher::mesh_grid(vol, o, &st);
  // The unsnapped surface: what --distances measures against, and what --keep-components --improve
  // keeps within one grid unit of the output.
  double unsnapped_s = 0;
  if (a.distances || (a.keep_components && a.improve)) {  // the same extraction with the extended table, unsnapped
    mesher::GridMeshOptions ref = o;
    ref.snap = 0;
    ref.keep_components = false;
    ref.normals = false;
    ref.progress = {};
    if (ref.table->labels != tablegen::Labels::Ternary) ref.table = &mesher::cube_table(tablegen::Labels::Ternary);
    const auto t0 = std::chrono::steady_clock::now();
    r.unsnapped = mesher::mesh_grid(vol, ref);
    unsnapped_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  report_grid_stats(a, st, r);
  if (a.keep_components && a.improve) {  // part of the work then, not only of the measurement
    r.phases.emplace_back("unsnapped", unsnapped_s);
    r.mesh_s += unsnapped_s;
  }
  // Lengths in grid-spacing units (the paper's Table 1): the smallest spacing is the unit.
  r.grid_unit = std::min({vol.spacing[0], vol.spacing[1], vol.spacing[2]});
  return mesh;
}

}  // namespace

mesher::UnstructuredMeshOptions unstructured_mesh_options(const MeshArgs& a, const mesher::TableProvider* tables) {
  mesher::UnstructuredMeshOptions o;
  o.isovalue = a.iso;
  o.field = a.field;
  o.snap = a.snap;
  o.tables = tables;
  o.duplicates = parse_duplicates(a.duplicates);
  o.boundary_triangles = !a.no_boundary;
  o.threads = a.threads;
  return o;
}

void report_unstructured_stats(const mesher::UnstructuredMeshStats& st, Report& r) {
  r.counts = {{"triangles", st.triangles},
              {"vertices", st.vertices},
              {"snapped_vertices", st.snapped_vertices},
              {"cells_meshed", st.cells_meshed},
              {"mirrored_cells", st.mirrored_cells},
              {"skipped_lower_dimensional_cells", st.skipped_lower_dimensional},
              {"skipped_degenerate_cells", st.skipped_degenerate},
              {"skipped_inverted_cells", st.skipped_inverted},
              {"skipped_nonconvex_cells", st.skipped_nonconvex},
              {"skipped_unsupported_cells", st.skipped_unsupported},
              {"skipped_nonfinite_cells", st.skipped_nonfinite},
              {"polyhedron_types", st.polyhedron_types},
              {"boundary_triangles", st.boundary_triangles},
              {"duplicate_pairs", st.duplicate_pairs}};
  r.phases = {{"classify", st.classify_s}, {"tables", st.tables_s},   {"edges", st.edges_s},
              {"faces", st.faces_s},       {"snap", st.snap_s},       {"extract", st.extract_s},
              {"position", st.position_s}};
  r.mesh_s = st.mesh_s;
  r.grid_unit = 1;  // unstructured: world units
}

namespace {

/// Meshes unstructured input; `grid` keeps what was read (the quality pass needs its field).
SurfaceMesh mesh_cells(const MeshArgs& a, Report& r, Progress& progress, UnstructuredGrid& grid) {
  grid = read_unstructured_input(a.input);
  if (!a.field.empty() && std::none_of(grid.point_fields.begin(), grid.point_fields.end(),
                                       [&](const PointField& f) { return f.name == a.field; })) {
    std::string have;
    for (const auto& f : grid.point_fields) have += fmt::format("{}'{}'", have.empty() ? "" : ", ", f.name);
    throw std::invalid_argument(fmt::format("{}: --field: no point field named '{}' (point fields: {})", a.input, a.field,
                                            have.empty() ? "none" : have));
  }
  tablecache::GeneratingTableProvider tables(a.table_cache, a.threads);
  mesher::UnstructuredMeshOptions o = unstructured_mesh_options(a, &tables);
  o.progress = progress.callback(a.progress || isatty(STDERR_FILENO));
  mesher::UnstructuredMeshStats st;
  SurfaceMesh mesh = mesher::mesh_unstructured(grid, o, &st);
  if (a.distances) {  // the reference: the same extraction unsnapped
    mesher::UnstructuredMeshOptions ref = o;
    ref.snap = 0;
    ref.progress = {};
    r.unsnapped = mesher::mesh_unstructured(grid, ref);
  }
  if (st.triangles == 0) fmt::print(stderr, "snapmc: warning: the isovalue {} gives an empty mesh\n", a.iso);
  report_unstructured_stats(st, r);
  r.counts.emplace_back("tables_generated", tables.generated());
  r.counts.emplace_back("tables_loaded_from_cache", tables.loaded());
  return mesh;
}

/// --distances: the directed Hausdorff distances between the output and the unsnapped extended-MC
/// surface, both ways (METRO-style sampling, quality/distance.hpp), in the report's length unit.
void add_distances(const SurfaceMesh& mesh, const SurfaceMesh& unsnapped, Report& r) {
  quality::DistanceOptions d;
  d.length_unit = r.grid_unit;
  if (mesh.triangles.empty() || unsnapped.triangles.empty()) return;  // nothing to measure against
  r.figures.emplace_back("hausdorff_to_unsnapped", json_number(quality::directed_distance(mesh, unsnapped, d).hausdorff));
  r.figures.emplace_back("hausdorff_from_unsnapped", json_number(quality::directed_distance(unsnapped, mesh, d).hausdorff));
}

/// Every check that needs no file: run before anything is read, so a bad argument fails at once
/// (and never after a warning about the data it would have been applied to).
void check_mesh_args(const MeshArgs& a) {
  if (!std::isfinite(a.iso)) throw std::invalid_argument(fmt::format("--iso must be a finite number, got {}", a.iso));
  if (!(a.snap >= 0 && a.snap <= 0.5)) throw std::invalid_argument(fmt::format("--snap must be in [0, 0.5], got {}", a.snap));
  if (a.snap > 0 && a.classic)
    throw std::invalid_argument("--snap needs the extended table ('=' labels); it cannot be combined with --classic");
  if (!(a.separate >= 0) || !std::isfinite(a.separate))
    throw std::invalid_argument(fmt::format("--separate must be a distance >= 0, got {}", a.separate));
  if (a.separate > 0 && !a.manifold) throw std::invalid_argument("--separate applies with --manifold only");
  if (a.keep_pillows && !a.manifold) throw std::invalid_argument("--keep-pillows applies with --manifold only");
  if (a.keep_pillows && a.drop_pillows) throw std::invalid_argument("--keep-pillows and --drop-pillows contradict each other");
  if (a.keep_components && !(a.snap > 0)) throw std::invalid_argument("--keep-components applies with --snap only");
  if (a.distances && !a.stats && a.stats_json.empty())
    throw std::invalid_argument("--distances is a figure of --stats / --stats-json: give one of them");
  if (a.improve && a.separate > 0)
    throw std::invalid_argument("--improve keeps vertices on the isosurface; it cannot follow --separate");
  if (!(a.target_angle > 0 && a.target_angle < 60))
    throw std::invalid_argument(fmt::format("--target-angle must be in (0, 60) degrees, got {}", a.target_angle));
  check_surface_distance(a.surface_distance);
  if (!a.type.empty() && !formats::parse_scalar_type(a.type))
    throw std::invalid_argument("--type: unknown scalar type '" + a.type + "'");
  for (const auto d : a.dims)
    if (d <= 0) throw std::invalid_argument(fmt::format("--dims must be positive, got {}", d));
  for (const double x : a.spacing)
    if (!(x > 0) || !std::isfinite(x)) throw std::invalid_argument(fmt::format("--spacing must be positive, got {}", x));
  for (const double x : a.origin)
    if (!std::isfinite(x)) throw std::invalid_argument(fmt::format("--origin must be finite, got {}", x));
  const bool raw_options = !a.dims.empty() || !a.type.empty() || !a.spacing.empty() || !a.origin.empty();
  if (raw_options && lower_extension(a.input) != ".raw")
    throw std::invalid_argument(fmt::format("{}: --dims, --type, --spacing and --origin apply to .raw input only",
                                            a.input));
  if (lower_extension(a.output) != ".pvtp") (void)formats::surface_format_from_path(a.output);  // an unknown extension
  if (lower_extension(a.output) == ".pvtp" && mpi_processes() == 0)
    throw std::invalid_argument(fmt::format("{}: .pvtp (one piece per process) is an output of `mpirun ... snapmc mesh`; "
                                            "one process writes .vtp", a.output));
  if (a.slab < 0) throw std::invalid_argument(fmt::format("--slab must be a number of cell planes >= 1, got {}", a.slab));
  if (!a.memory_limit.empty()) (void)parse_size(a.memory_limit, "--memory-limit");
}

/// The quality pass on the finished (snapped, repaired) mesh, against the volume's interpolant.
void improve_surface(const MeshArgs& a, const mesher::IsoField& field, SurfaceMesh& mesh, Report& r) {
  mesher::ImproveOptions io;
  io.target_angle_deg = a.target_angle;
  io.surface_distance = a.surface_distance;
  io.threads = a.threads;
  if (a.keep_components && r.unsnapped) {  // what --keep-components promises, the pass keeps
    io.reference = &*r.unsnapped;
    io.reference_distance = r.grid_unit;
  }
  mesher::ImproveStats is;
  mesh = mesher::improve_mesh(std::move(mesh), field, io, &is);
  r.phases.emplace_back("improve", is.improve_s);
  r.mesh_s += is.improve_s;
  for (auto& [k, v] : r.counts) {
    if (k == "vertices") v = mesh.points.size();
    if (k == "triangles") v = mesh.triangles.size();
  }
  for (auto& kv : improve_figures(is))
    if (kv.first != "improve_s") r.figures.push_back(std::move(kv));  // the pass's time is a phase here
  warn_remaining(is, a.target_angle, "than one grid unit from the unsnapped one (--keep-components)");
}

void run_mesh(const MeshArgs& a) {
  // Inputs are checked before any work; errors are thrown and become one line; nothing is written.
  RunFiles files;
  bool unstructured = false;
  run_on_every_process([&] {  // under mpirun: the same verdict on every process
    check_mesh_args(a);
    files.input("input", a.input);
    files.input("--table", a.table_file);
    files.output("-o", a.output);
    files.output("--stats-json", a.stats_json);
    files.validate();
    unstructured = is_unstructured_input(a.input);  // from the name (.vtk: its first lines)
  });
  run_on_every_process([&] {  // the same verdict everywhere, agreed (no process is left waiting)
    if (unstructured && (a.classic || !a.table_file.empty() || a.normals || a.keep_components))
      throw std::invalid_argument("--classic, --table, --normals and --keep-components apply to regular volumes only");
    if (unstructured && a.slab > 0) throw std::invalid_argument("--slab applies to regular volumes only");
  });
  std::optional<tbb::global_control> limit;
  if (a.threads > 0) limit.emplace(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(a.threads));
  if (!unstructured && run_mesh_big(a, files)) return;  // streamed or MPI: the volume never whole in memory
  // under mpirun: every process its pieces of a partitioned mesh; one process meshes any mesh
  if (unstructured && (mpi_processes() > 1 || (mpi_processes() == 1 && lower_extension(a.input) == ".pvtu"))) {
    run_mesh_partitioned(a, files);
    return;
  }

  Report r;
  Progress progress;
  Volume vol;
  UnstructuredGrid cells;
  SurfaceMesh mesh = unstructured ? mesh_cells(a, r, progress, cells) : mesh_volume(a, r, progress, vol);
  if (progress.printed) fmt::print(stderr, "\n");
  if (a.manifold) {
    const auto t0 = std::chrono::steady_clock::now();
    repair::ManifoldOptions mo;
    mo.separate = a.separate;
    auto m = repair::make_manifold(std::move(mesh), mo);  // copies keep the normal of the vertex they copy
    mesh = std::move(m.mesh);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    r.phases.emplace_back("manifold", s);
    r.mesh_s += s;
    r.counts.emplace_back("manifold_vertices_split", m.vertices_split);
    r.counts.emplace_back("manifold_edges_unglued", m.edges_unglued);
    r.counts.emplace_back("manifold_unpaired_triangles", m.unpaired_triangles);
    for (auto& [k, v] : r.counts)
      if (k == "vertices") v = mesh.points.size();
  }
  // A manifold for a solver has no zero-volume components: under --manifold the pillows (the only
  // duplicates ungluing leaves) go unless --keep-pillows; --drop-pillows alone drops them anyway.
  if (a.drop_pillows || (a.manifold && !a.keep_pillows)) {
    const auto t0 = std::chrono::steady_clock::now();
    auto p = repair::remove_pillows(std::move(mesh));
    mesh = std::move(p.mesh);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    r.phases.emplace_back("pillows", s);
    r.mesh_s += s;
    r.counts.emplace_back("pillow_triangles_removed", p.triangles_removed);
    for (auto& [k, v] : r.counts) {
      if (k == "vertices") v = mesh.points.size();
      if (k == "triangles") v = mesh.triangles.size();
    }
  }

  if (a.improve)  // against the input's own interpolant: trilinear per voxel, linear per tetrahedron
    improve_surface(a, *(unstructured ? mesher::unstructured_iso_field(cells, a.field, a.iso) : mesher::grid_iso_field(vol, a.iso)),
                    mesh, r);

  // Every output goes to its temporary first; the targets change only once all are written.
  formats::WriteOptions wo;
  wo.ascii = a.ascii;
  files.write("-o", [&](const std::filesystem::path& tmp) { formats::write_surface(tmp, mesh, wo); });

  if (!a.stats && a.stats_json.empty()) {
    files.commit();
    return;
  }
  quality::AnalyzeOptions qo;
  qo.length_unit = r.grid_unit;
  const quality::MeshQuality q = quality::analyze(mesh, qo);
  if (a.distances && r.unsnapped) add_distances(mesh, *r.unsnapped, r);
  if (!a.stats_json.empty()) files.write_text("--stats-json", report_json(a, r, &q));
  files.commit();
  if (a.stats) print_report(a, r, &q);
}

}  // namespace

void warn_if_outside(double iso, std::optional<std::pair<double, double>> range, const char* what) {
  if (!range)
    fmt::print(stderr, "snapmc: warning: the {} has no finite value; the mesh is empty\n", what);
  else if (iso < range->first || iso > range->second)
    fmt::print(stderr, "snapmc: warning: isovalue {} is outside the data range [{}, {}]; the mesh is empty\n", iso,
               range->first, range->second);
}

const tablegen::IsoTable* mesh_table(const MeshArgs& a, tablegen::IsoTable& storage) {
  if (a.table_file.empty()) return &mesher::cube_table(a.classic ? tablegen::Labels::Binary : tablegen::Labels::Ternary);
  storage = formats::read_xit(std::filesystem::path(a.table_file));
  if (a.snap > 0 && storage.labels != tablegen::Labels::Ternary)
    throw std::invalid_argument(fmt::format("{}: --snap needs a ternary ('-','=','+') table; this one is binary",
                                            a.table_file));
  return &storage;
}

formats::RawOptions raw_options(const MeshArgs& a) {
  formats::RawOptions raw;
  if (!a.dims.empty()) raw.dims = std::array<std::int64_t, 3>{a.dims[0], a.dims[1], a.dims[2]};
  if (!a.type.empty()) raw.type = formats::parse_scalar_type(a.type);  // checked in check_mesh_args
  raw.endian = a.endian == "big" ? formats::Endian::Big : formats::Endian::Little;
  if (!a.spacing.empty()) raw.spacing = {a.spacing[0], a.spacing[1], a.spacing[2]};
  if (!a.origin.empty()) raw.origin = {a.origin[0], a.origin[1], a.origin[2]};
  return raw;
}

mesher::GridMeshOptions grid_mesh_options(const MeshArgs& a, const tablegen::IsoTable* table) {
  mesher::GridMeshOptions o;
  o.isovalue = a.iso;
  o.snap = a.snap;
  o.table = table;
  o.duplicates = parse_duplicates(a.duplicates);
  o.boundary_triangles = !a.no_boundary;
  o.normals = a.normals;
  o.threads = a.threads;
  o.keep_components = a.keep_components;
  return o;
}

void report_grid_stats(const MeshArgs& a, const mesher::GridMeshStats& st, Report& r) {
  r.counts = {{"triangles", st.triangles},
              {"vertices", st.vertices},
              {"snapped_vertices", st.snapped_vertices},
              {"boundary_triangles", st.boundary_triangles},
              {"duplicate_pairs", st.duplicate_pairs},
              {"skipped_nonfinite_cells", st.skipped_nonfinite_cells}};
  if (a.keep_components) {
    r.counts.emplace_back("protected_components", st.protected_components);
    r.counts.emplace_back("reconnected_components", st.reconnected_components);
    r.counts.emplace_back("protected_vertices", st.protected_vertices);
    r.counts.emplace_back("lifted_vertices", st.lifted_vertices);
  }
  r.phases = {{"label", st.label_s},  {"snap", st.snap_s},         {"count", st.count_s},   {"prefix", st.prefix_s},
              {"write", st.write_s},  {"position", st.position_s}, {"normals", st.normals_s}};
  r.mesh_s = st.mesh_s;
}

std::string report_json(const MeshArgs& a, const Report& r, const quality::MeshQuality* q) {
  std::string j = "{\n";
  j += fmt::format("  \"input\": {},\n  \"isovalue\": {},\n  \"snap\": {},\n  \"classic\": {},\n  \"manifold\": {},\n",
                   json_string(a.input), json_number(a.iso), json_number(a.snap), a.classic ? "true" : "false",
                   a.manifold ? "true" : "false");
  for (const auto& [k, v] : r.counts) j += fmt::format("  \"{}\": {},\n", k, v);
  for (const auto& [k, v] : r.figures) j += fmt::format("  \"{}\": {},\n", k, v);
  if (q) {
    j += fmt::format("  \"min_angle_deg\": {},\n  \"max_angle_deg\": {},\n  \"min_edge_length\": {},\n  \"min_area\": {},\n",
                     json_number(q->min_angle_deg), json_number(q->max_angle_deg), json_number(q->min_edge_length),
                     json_number(q->min_area));
    j += fmt::format("  \"min_radius_ratio\": {},\n  \"degenerate_triangles\": {},\n  \"duplicate_triangles\": {},\n"
                     "  \"non_manifold_edges\": {},\n",
                     json_number(q->min_radius_ratio), q->degenerate_triangles, q->duplicate_triangles, q->non_manifold_edges);
  }
  for (const auto& [k, v] : r.phases) j += fmt::format("  \"{}_s\": {},\n", k, json_number(v));
  if (!q) return j + fmt::format("  \"mesh_s\": {}\n}}\n", json_number(r.mesh_s));
  j += fmt::format("  \"mesh_s\": {},\n", json_number(r.mesh_s));
  return j + "  \"quality\": " + quality::to_json(*q) + "\n}\n";
}

void print_report(const MeshArgs& a, const Report& r, const quality::MeshQuality* q) {
  for (const auto& [k, v] : r.counts) fmt::print("{:<32} {}\n", k, v);
  for (const auto& [k, v] : r.figures) fmt::print("{:<32} {}\n", k, v);
  if (q) {
    fmt::print("{:<32} {:.4f} deg\n", "min_angle", q->min_angle_deg);
    fmt::print("{:<32} {:.4f} deg\n", "max_angle", q->max_angle_deg);
    fmt::print("{:<32} {:.6g}{}\n", "min_edge_length", q->min_edge_length,
               r.grid_unit != 1 || !is_unstructured_input(a.input) ? " (grid units)" : "");
    fmt::print("{:<32} {:.6g}\n", "min_area", q->min_area);
    fmt::print("{:<32} {:.6g} (1 = equilateral)\n", "min_radius_ratio", q->min_radius_ratio);
    fmt::print("{:<32} {}\n", "degenerate_triangles", q->degenerate_triangles);
    fmt::print("{:<32} {}\n", "duplicate_triangles", q->duplicate_triangles);
    fmt::print("{:<32} {}\n", "non_manifold_edges", q->non_manifold_edges);
    fmt::print("{:<32} {}\n", "non_manifold_vertices", q->non_manifold_vertices);
  } else {
    fmt::print("quality figures need the whole surface in memory: run `snapmc quality {}`\n", a.output);
  }
  std::string times;
  for (const auto& [k, v] : r.phases) times += fmt::format("{} {:.3f} s, ", k, v);
  fmt::print("time: {}mesh total {:.3f} s\n", times, r.mesh_s);
}

void add_mesh_command(CLI::App& app) {
  auto a = std::make_shared<MeshArgs>();
  auto* cmd = app.add_subcommand("mesh", "Isosurface of a regular volume or an unstructured mesh: extended Marching Cubes "
                                         "(default), classic Marching Cubes (--classic) or SnapMC (--snap)");
  cmd->add_option("input", a->input,
                  "Volume (.raw .nrrd .nhdr .vtk .vti) or unstructured mesh (.vtu .msh, .vtk UNSTRUCTURED_GRID)")
      ->required();
  cmd->add_option("--iso", a->iso, "Isovalue")->required();
  cmd->add_option("--snap", a->snap, "SnapMC snap parameter gamma in [0, 0.5] (0 = no snapping)");
  auto* classic = cmd->add_flag("--classic", a->classic, "Classic Marching Cubes: binary table, '=' counted as '+'");
  cmd->add_option("--table", a->table_file, "Cube table (.xit) to use instead of the compiled-in one")->excludes(classic);
  cmd->add_option("--duplicates", a->duplicates, "Duplicate flat triangle pairs (paper Fig. 5): keep-both, keep-one, drop-both")
      ->check(CLI::IsMember({"keep-both", "keep-one", "drop-both"}));
  cmd->add_flag("--no-boundary", a->no_boundary, "No triangles on the grid / mesh boundary (paper section 5 rule)");
  cmd->add_option("--field", a->field, "Point scalar array to contour (default: the first scalar one)");
  cmd->add_flag("--manifold", a->manifold, "Unglue what snapping glued: output a combinatorial 2-manifold, same triangles");
  cmd->add_flag("--drop-pillows", a->drop_pillows,
                "Remove pillows: closed zero-volume pieces made only of reverse-twin triangle pairs (the only "
                "duplicate triangles ungluing leaves); the default under --manifold, this flag also applies without it");
  cmd->add_flag("--keep-components", a->keep_components,
                "With --snap (regular volumes): snapping never makes a component of the '+' or '-' region vanish "
                "or split, keeps the unsnapped surface within one grid unit and leaves no collapsed sheet; the "
                "vertices it keeps hold their crossings at the edge middle instead (at most half a grid unit away, "
                "at least snap·L: paper's bounds kept); with --improve the pass keeps the unsnapped surface within "
                "that unit too");
  cmd->add_flag("--distances", a->distances,
                "With --stats/--stats-json: directed Hausdorff distances both ways to the unsnapped extended-MC "
                "surface (hausdorff_to_unsnapped, hausdorff_from_unsnapped)");
  cmd->add_flag("--keep-pillows", a->keep_pillows,
                "With --manifold: keep the pillows (the output then has the same triangles as without --manifold)");
  cmd->add_option("--separate", a->separate, "With --manifold: move vertex copies apart by this distance along their sheet normals");
  auto* improve = cmd->add_flag("--improve", a->improve,
                "Quality pass after snapping (and --manifold): flips, relocations on the isosurface and "
                "collapses until every triangle's smallest angle reaches --target-angle (volumes; tetrahedra of unstructured input)");
  cmd->add_option("--target-angle", a->target_angle, "With --improve: the smallest angle to reach, degrees (default 20)")
      ->needs(improve);
  cmd->add_option("--surface-distance", a->surface_distance, surface_distance_help)->needs(improve);
  cmd->add_option("--table-cache", a->table_cache, "Unstructured input: directory caching generated tables as .xit");
  cmd->add_flag("--normals", a->normals, "Per-vertex normals (gradient), pointing to the '-' side");
  cmd->add_flag("--ascii", a->ascii, "ASCII output (PLY, STL, VTP)");
  cmd->add_option("--threads", a->threads, "Worker threads (0 = all)")->check(CLI::Range(0, 1 << 20));
  cmd->add_flag("--progress", a->progress, "Show progress on stderr even when it is not a terminal");
  cmd->add_flag("--stats", a->stats, "Print counts, quality figures and phase times");
  cmd->add_option("--stats-json", a->stats_json, "Write the statistics as JSON to FILE");
  cmd->add_option("--dims", a->dims, "Raw input: dimensions X Y Z")->expected(3);
  cmd->add_option("--type", a->type, "Raw input: scalar type (uint8, int16, float32, ...)");
  cmd->add_option("--endian", a->endian, "Raw input: byte order")->check(CLI::IsMember({"little", "big"}));
  cmd->add_option("--spacing", a->spacing, "Raw input: spacing sx sy sz")->expected(3);
  cmd->add_option("--origin", a->origin, "Raw input: origin ox oy oz")->expected(3);
  cmd->add_option("--memory-limit", a->memory_limit,
                  "Regular volumes: stream the volume in z-slabs when meshing it whole would take more than SIZE "
                  "(K/M/G suffixes, e.g. 512M; default half the machine's RAM); output is byte-identical")
      ->type_name("SIZE");
  cmd->add_option("--slab", a->slab, "Regular volumes: stream in z-slabs of N cell planes (byte-identical output, "
                                     "binary or ASCII .ply .stl .off .obj)")
      ->type_name("N");
  cmd->add_option("-o,--output", a->output, "Output surface: .ply .off .obj .stl .vtp (.pvtp under mpirun)")->required();
  cmd->callback([a] { run_mesh(*a); });
}

}  // namespace snapmc::cli
