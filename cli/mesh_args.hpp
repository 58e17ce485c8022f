#pragma once
// `snapmc mesh`: its arguments and its report, shared by the in-memory path (mesh_cmd.cpp) and the
// streamed and MPI paths (mesh_big.cpp).
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include <snapmc/core/surface_mesh.hpp>
#include <snapmc/formats/volume_io.hpp>
#include <snapmc/mesher/grid_mesher.hpp>
#include <snapmc/mesher/improve.hpp>
#include <snapmc/mesher/unstructured_mesher.hpp>
#include <snapmc/quality/analyze.hpp>

#include "outputs.hpp"

namespace snapmc::cli {

struct MeshArgs {
  std::string input, output, table_file, duplicates = "keep-both", type, endian = "little";
  double iso = 0, snap = 0;
  bool classic = false, no_boundary = false, normals = false, ascii = false, progress = false, stats = false;
  int threads = 0;
  std::string stats_json, field, table_cache;
  bool manifold = false, drop_pillows = false, keep_pillows = false, keep_components = false, distances = false,
       improve = false;
  double separate = 0, target_angle = 20;
  std::optional<double> surface_distance;  ///< unset: the pass's default for the field
  std::vector<std::int64_t> dims;
  std::vector<double> spacing, origin;
  std::string memory_limit;  ///< --memory-limit SIZE (empty: the default)
  std::int64_t slab = 0;     ///< --slab N cell planes (0: streamed only when over the memory limit)
};

/// What a run reports: counts and phase times, printed as text (--stats) or JSON (--stats-json).
struct Report {
  std::vector<std::pair<std::string, std::uint64_t>> counts;
  std::vector<std::pair<std::string, double>> phases;  ///< seconds
  double mesh_s = 0;                                    ///< loaded input -> finished mesh in memory
  double grid_unit = 1;                                 ///< length unit of the quality figures
  std::vector<std::pair<std::string, std::string>> figures;  ///< extra (key, JSON value) pairs
  std::optional<SurfaceMesh> unsnapped;                 ///< --distances: the unsnapped extended-MC surface
};

struct Progress {
  std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
  bool printed = false;
  std::function<void(double)> callback(bool enabled) {
    if (!enabled) return {};
    return [this](double f) {
      if (std::chrono::steady_clock::now() - start < std::chrono::seconds(1)) return;
      fmt::print(stderr, "\rsnapmc mesh: {:3.0f}%", 100.0 * f);
      std::fflush(stderr);
      printed = true;
    };
  }
};

/// The warning for an isovalue outside the data's finite range (or data without a finite value):
/// the mesh is then empty. `what` names the data ("volume").
void warn_if_outside(double iso, std::optional<std::pair<double, double>> range, const char* what);
/// The cube table of a run: --table's file (kept in `storage`), else the compiled-in one.
const tablegen::IsoTable* mesh_table(const MeshArgs& a, tablegen::IsoTable& storage);
/// The raw-input options of a run (--dims, --type, --endian, --spacing, --origin).
formats::RawOptions raw_options(const MeshArgs& a);
/// The grid mesher's options of a run (no progress callback, no block).
mesher::GridMeshOptions grid_mesh_options(const MeshArgs& a, const tablegen::IsoTable* table);
/// The counts and phase times of a grid run.
void report_grid_stats(const MeshArgs& a, const mesher::GridMeshStats& st, Report& r);
/// The unstructured mesher's options from the flags (no progress callback).
mesher::UnstructuredMeshOptions unstructured_mesh_options(const MeshArgs& a, const mesher::TableProvider* tables);
/// The unstructured mesher's counts and phases into the report (world length units).
void report_unstructured_stats(const mesher::UnstructuredMeshStats& st, Report& r);
/// --stats-json's text; `q` is null where the surface was never whole in memory (streamed, MPI).
std::string report_json(const MeshArgs& a, const Report& r, const quality::MeshQuality* q);
/// --stats's lines on stdout; `q` as for report_json.
void print_report(const MeshArgs& a, const Report& r, const quality::MeshQuality* q);

/// "512M", "2G", "1.5G", "100K", "4096": bytes; std::invalid_argument naming `flag` otherwise.
std::int64_t parse_size(const std::string& text, const char* flag);
/// The processes of this run: 0 when not started by mpirun (or built without MPI), else the
/// communicator's size (mpi_session.hpp).
int mpi_processes();

/// Streamed (--slab, or a volume over --memory-limit) and MPI meshing of a regular volume;
/// true when it ran, false when the volume goes the in-memory way (mesh_big.cpp).
bool run_mesh_big(const MeshArgs& a, RunFiles& files);
/// An unstructured mesh under mpirun: a partitioned one (.pvtu) meshed by every process, else an
/// error saying how to partition it (mesh_big.cpp).
void run_mesh_partitioned(const MeshArgs& a, RunFiles& files);

}  // namespace snapmc::cli
