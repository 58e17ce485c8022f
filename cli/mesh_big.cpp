// `snapmc mesh` on inputs that are never whole in one process's memory: volumes streamed in
// z-slabs on one machine (--slab, or automatically over --memory-limit) or split over the
// processes of mpirun, and partitioned unstructured meshes (.pvtu) under mpirun, each process its
// pieces. All give the one-process output byte for byte; they only wire the libraries
// (mesher/streaming.hpp, mpi/mesh_mpi.hpp, mpi/mesh_partitioned.hpp, formats/volume_stream.hpp,
// formats/surface_stream.hpp).
#include "json.hpp"
#include "input_kind.hpp"
#include "mesh_args.hpp"
#include "mpi_session.hpp"

#include <snapmc/formats/surface_stream.hpp>
#include <snapmc/formats/volume_stream.hpp>
#include <snapmc/mesher/slabs.hpp>
#include <snapmc/mesher/streaming.hpp>

#include <unistd.h>

#include <cctype>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <thread>

#include <snapmc/formats/unstructured_io.hpp>
#include <snapmc/tablecache/generating_provider.hpp>

#ifdef SNAPMC_HAVE_MPI
#include <snapmc/mpi/mesh_mpi.hpp>
#include <snapmc/mpi/mesh_partitioned.hpp>
#endif

namespace snapmc::cli {
namespace {

/// Half the machine's RAM: the default --memory-limit.
std::int64_t default_memory_limit() {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  if (pages <= 0 || page <= 0) return std::int64_t{4} << 30;
  return static_cast<std::int64_t>(pages) * page / 2;
}

/// What meshing the whole volume in memory takes: its values and the mesher's state (the surface
/// comes on top), by the streamed mesher's own model.
std::int64_t whole_volume_bytes(const VolumeInfo& info) {
  return mesher::slab_bytes(info, std::max<std::int64_t>(1, info.dims[2] - 1));
}

/// The flags that need the whole surface or the whole grid in memory, named for an error.
std::string whole_mesh_flags(const MeshArgs& a) {
  std::string f;
  const auto add = [&](bool on, const char* name) {
    if (on) f += (f.empty() ? "" : ", ") + std::string(name);
  };
  add(a.manifold, "--manifold");
  add(a.drop_pillows, "--drop-pillows");
  add(a.improve, "--improve");
  add(a.keep_components, "--keep-components");
  add(a.distances, "--distances");
  return f;
}

/// "3.2 GiB", "512 MiB", "100 KiB": sizes in messages.
std::string human_size(std::int64_t bytes) {
  const char* units[] = {"bytes", "KiB", "MiB", "GiB", "TiB"};
  double v = static_cast<double>(bytes);
  int u = 0;
  while (v >= 1024 && u < 4) {
    v /= 1024;
    ++u;
  }
  return u == 0 ? fmt::format("{} bytes", bytes) : fmt::format("{:.3g} {}", v, units[u]);
}

/// Why this run is streamed (for an error message that says how to avoid it).
std::string stream_reason(const MeshArgs& a, const VolumeInfo& info, std::int64_t limit) {
  if (a.slab > 0) return "--slab streams the volume";
  return fmt::format("meshing {} in memory takes about {}, over --memory-limit {}, so it is streamed", a.input,
                     human_size(whole_volume_bytes(info)), human_size(limit));
}

void check_streamable(const MeshArgs& a, const std::string& reason, const char* raise) {
  const std::string flags = whole_mesh_flags(a);
  if (!flags.empty())
    throw std::invalid_argument(fmt::format("{}; {} need{} the whole surface in memory ({})", reason, flags,
                                            flags.find(',') == std::string::npos ? "s" : "", raise));
  if (lower_extension(a.output) == ".vtp")
    throw std::invalid_argument(fmt::format("{}; {}: VTP cannot be written in pieces: write .ply, .stl, .off or .obj{}",
                                            reason, a.output, mpi_processes() > 0 ? ", or .pvtp (one piece per process)" : ""));
}

/// The report's tail for both big paths: JSON, commit, text.
void finish_report(const MeshArgs& a, Report& r, RunFiles& files) {
  if (!a.stats_json.empty()) files.write_text("--stats-json", report_json(a, r, nullptr));
  files.commit();
  if (a.stats) print_report(a, r, nullptr);
}

void run_streamed(const MeshArgs& a, RunFiles& files, PlaneSource& source, std::int64_t limit) {
  tablegen::IsoTable storage;
  const mesher::GridMeshOptions o = grid_mesh_options(a, mesh_table(a, storage));
  mesher::StreamOptions so;
  so.slab_cells = a.slab;
  so.memory_limit = limit / 2;  // the other half: two slabs' surface and the writer's buffers
  Progress progress;
  so.progress = progress.callback(a.progress || isatty(STDERR_FILENO));
  formats::WriteOptions wo;
  wo.ascii = a.ascii;
  mesher::GridMeshStats st;
  mesher::StreamStats ss;
  files.write("-o", [&](const std::filesystem::path& tmp) {
    formats::StreamedSurfaceWriter out(tmp, wo, a.normals);
    st = mesher::mesh_grid_streamed(source, o, so, out, &ss);
    out.finish();
  });
  if (progress.printed) fmt::print(stderr, "\n");
  warn_if_outside(a.iso, ss.value_range, "volume");
  Report r;
  report_grid_stats(a, st, r);
  r.counts.emplace_back("slabs", ss.slabs);
  r.counts.emplace_back("slab_cell_planes", ss.slab_cells);
  r.counts.emplace_back("slab_bytes", ss.slab_bytes);
  r.phases.emplace_back("read", ss.read_s);
  r.phases.emplace_back("output", ss.write_s);
  finish_report(a, r, files);
}

#ifdef SNAPMC_HAVE_MPI
/// The flags that need the whole surface, refused under mpirun as one agreed step; `share` says
/// what each process meshes ("slab", "pieces").
void refuse_whole_mesh_flags_under_mpi(const MeshArgs& a, const char* share) {
  run_on_every_process([&] {
    check_streamable(a, fmt::format("under mpirun every process meshes its own {}", share),
                     "run it on one process, or mesh and then run `snapmc repair`/`snapmc improve` on the output");
  });
}

/// mesh(out) on every process; rank 0 runs it inside files.write, so out.path is the temporary
/// that the commit renames onto -o (the others write through rank 0's path). Returns its stats.
template <class Mesh>
auto mesh_into_output(RunFiles& files, mpi::MpiOutput& out, Mesh&& mesh) {
  decltype(mesh(out)) st;
  if (mpi_rank() != 0) return mesh(out);
  files.write("-o", [&](const std::filesystem::path& tmp) {
    out.path = tmp;
    st = mesh(out);
  });
  return st;
}

void run_mpi(const MeshArgs& a, RunFiles& files, std::int64_t limit) {
  MPI_Comm comm = MPI_COMM_WORLD;
  const bool root = mpi_rank() == 0;
  refuse_whole_mesh_flags_under_mpi(a, "slab");
  tablegen::IsoTable storage;
  const tablegen::IsoTable* table = nullptr;
  std::unique_ptr<PlaneSource> source;
  mpi::agree(comm, [&] {
    table = mesh_table(a, storage);
    source = formats::open_volume_stream(a.input, raw_options(a), a.field);
  });
  mesher::GridMeshOptions o = grid_mesh_options(a, table);
  if (o.threads == 0) o.threads = mpi_threads_per_process();
  mesher::StreamOptions so;  // each process streams its share within its part of the budget
  so.slab_cells = a.slab;
  so.memory_limit = limit / 2 / mpi_local_processes();
  Progress progress;
  so.progress = progress.callback(root && (a.progress || isatty(STDERR_FILENO)));
  mpi::MpiOutput out;
  out.target = a.output;
  out.options.ascii = a.ascii;
  const mpi::MpiMeshStats st =
      mesh_into_output(files, out, [&](const mpi::MpiOutput& to) { return mpi::mesh_grid_mpi(comm, *source, o, so, to); });
  if (progress.printed) fmt::print(stderr, "\n");
  mpi::agree(comm, [&] {
    if (!root) return;
    warn_if_outside(a.iso, st.value_range, "volume");
    Report r;
    report_grid_stats(a, st.mesh, r);
    r.counts.emplace_back("processes", static_cast<std::uint64_t>(st.processes));
    r.counts.emplace_back("slab_cell_planes", static_cast<std::uint64_t>(st.slab_cells));
    r.phases.emplace_back("read", st.read_s);
    r.phases.emplace_back("exchange", st.exchange_s);
    r.phases.emplace_back("output", st.write_s);
    finish_report(a, r, files);
  });
}

/// A partitioned mesh (.pvtu) under mpirun: every process meshes its pieces, one output.
void run_partitioned_mpi(const MeshArgs& a, RunFiles& files) {
  MPI_Comm comm = MPI_COMM_WORLD;
  const bool root = mpi_rank() == 0;
  refuse_whole_mesh_flags_under_mpi(a, "pieces");
  formats::PvtuIndex index;
  mpi::agree(comm, [&] { index = formats::read_pvtu_index(a.input); });
  mesher::UnstructuredMeshOptions o = unstructured_mesh_options(a, nullptr);
  if (o.threads == 0) o.threads = mpi_threads_per_process();
  tablecache::GeneratingTableProvider tables(a.table_cache, o.threads);
  o.tables = &tables;
  Progress progress;
  o.progress = progress.callback(root && (a.progress || isatty(STDERR_FILENO)));
  mpi::MpiOutput out;
  out.target = a.output;
  out.options.ascii = a.ascii;
  const auto read = [&](std::size_t i) { return formats::read_pvtu_piece(index, i); };
  const mpi::MpiUnstructuredStats st = mesh_into_output(
      files, out, [&](const mpi::MpiOutput& to) { return mpi::mesh_partitioned_mpi(comm, index.pieces.size(), read, o, to); });
  if (progress.printed) fmt::print(stderr, "\n");
  mpi::agree(comm, [&] {
    if (!root) return;
    if (st.mesh.triangles == 0) fmt::print(stderr, "snapmc: warning: the isovalue {} gives an empty mesh\n", a.iso);
    Report r;
    report_unstructured_stats(st.mesh, r);
    r.counts.emplace_back("processes", static_cast<std::uint64_t>(st.processes));
    r.counts.emplace_back("pieces", static_cast<std::uint64_t>(st.pieces));
    r.counts.emplace_back("ghost_cells", st.ghost_cells);
    r.phases.emplace_back("read", st.read_s);
    r.phases.emplace_back("exchange", st.exchange_s);
    r.phases.emplace_back("output", st.write_s);
    finish_report(a, r, files);
  });
}
#endif

}  // namespace

void run_mesh_partitioned(const MeshArgs& a, RunFiles& files) {
  run_on_every_process([&] {
    if (lower_extension(a.input) != ".pvtu")
      throw std::invalid_argument(fmt::format(
          "{}: under mpirun an unstructured mesh must come partitioned: a .pvtu whose pieces carry global point ids and "
          "a layer of ghost cells (ParaView: Redistribute DataSet, Generate Global Ids, Ghost Cells Generator, then save "
          "as .pvtu); or mesh it on one process", a.input));
  });
#ifdef SNAPMC_HAVE_MPI
  run_partitioned_mpi(a, files);
#else
  (void)files;
#endif
}

std::int64_t parse_size(const std::string& text, const char* flag) {
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  std::string unit = text.substr(used);
  for (char& c : unit) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  if (!unit.empty() && unit.back() == 'B') unit.pop_back();  // "512MB", "2GiB" read as 512M, 2G
  if (unit.size() == 2 && unit[1] == 'I') unit.pop_back();
  const double scale = unit.empty() ? 1 : unit == "K" ? 1024.0 : unit == "M" ? 1024.0 * 1024 : unit == "G" ? 1024.0 * 1024 * 1024
                       : unit == "T" ? 1024.0 * 1024 * 1024 * 1024 : 0;
  if (used == 0 || scale == 0 || !(v > 0) || !std::isfinite(v * scale) || v * scale > 9e18)
    throw std::invalid_argument(fmt::format("{}: expected a size such as 512M, 2G or 1048576, got '{}'", flag, text));
  return static_cast<std::int64_t>(v * scale);
}

bool run_mesh_big(const MeshArgs& a, RunFiles& files) {
  const std::int64_t limit = a.memory_limit.empty() ? default_memory_limit() : parse_size(a.memory_limit, "--memory-limit");
#ifdef SNAPMC_HAVE_MPI
  if (mpi_processes() > 0) {  // even one process under mpirun: P = 1 is one of the identities
    run_mpi(a, files, limit);
    return true;
  }
#endif
  std::unique_ptr<PlaneSource> source;
  try {
    source = formats::open_volume_stream(a.input, raw_options(a), a.field);
  } catch (const std::exception&) {
    if (a.slab > 0) throw;  // forced: say why it cannot stream
    return false;           // the in-memory reader reports what is wrong, or reads what cannot stream
  }
  const VolumeInfo& info = source->info();
  if (a.slab == 0 && whole_volume_bytes(info) <= limit) return false;
  check_streamable(a, stream_reason(a, info, limit),
                   a.slab > 0 ? "drop --slab to mesh in memory" : "raise --memory-limit to mesh in memory");
  run_streamed(a, files, *source, limit);
  return true;
}

}  // namespace snapmc::cli
