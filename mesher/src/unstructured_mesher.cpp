// SnapMC over unstructured meshes (unstructured_mesher.hpp): input checks, the field, and the
// passes of unstructured/context.hpp in order.
#include "unstructured/context.hpp"

#include <snapmc/mesher/builtin_tables.hpp>
#include <snapmc/mesher/unstructured_mesher.hpp>

#include <snapmc/core/threads.hpp>

#include <stdexcept>
#include <string>

namespace snapmc::mesher {
namespace {

using unstructured::Clock;
using unstructured::i64;
using unstructured::u64;
using unstructured::seconds_since;

void check_grid(const UnstructuredGrid& g) {
  const std::size_t P = g.num_points(), C = g.num_cells();
  if (P >= (u64{1} << 32)) throw std::invalid_argument("unstructured mesh: more than 2^32 points are not supported");
  if (g.offsets.size() != C + 1 || g.offsets.front() != 0 ||
      g.offsets.back() != static_cast<i64>(g.connectivity.size()))
    throw std::invalid_argument("unstructured mesh: offsets must have num_cells()+1 entries from 0 to the connectivity size");
  for (std::size_t c = 0; c < C; ++c)
    if (g.offsets[c + 1] < g.offsets[c])
      throw std::invalid_argument("unstructured mesh: offsets decrease at cell " + std::to_string(c));
  for (std::size_t i = 0; i < g.connectivity.size(); ++i)
    if (g.connectivity[i] < 0 || static_cast<u64>(g.connectivity[i]) >= P)
      throw std::invalid_argument("unstructured mesh: point id " + std::to_string(g.connectivity[i]) +
                                  " out of range at connectivity[" + std::to_string(i) + "] (" + std::to_string(P) +
                                  " points)");
}

/// The scalar point field to contour (see UnstructuredMeshOptions::field).
const PointField& select_field(const UnstructuredGrid& g, const UnstructuredMeshOptions& opt) {
  const std::size_t P = g.num_points();
  const PointField* field = nullptr;
  if (!opt.field.empty()) {
    std::string names;
    for (const auto& pf : g.point_fields) {
      if (pf.name == opt.field) field = &pf;
      names += (names.empty() ? "" : ", ") + pf.name;
    }
    if (!field)
      throw std::invalid_argument("unstructured mesh: no point field '" + opt.field + "' (fields: " +
                                  (names.empty() ? "none" : names) + ")");
  } else if (opt.field_index >= 0) {
    if (static_cast<std::size_t>(opt.field_index) >= g.point_fields.size())
      throw std::invalid_argument("unstructured mesh: field index " + std::to_string(opt.field_index) +
                                  " out of range (" + std::to_string(g.point_fields.size()) + " point fields)");
    field = &g.point_fields[opt.field_index];
  } else {
    for (const auto& pf : g.point_fields)
      if (pf.components == 1) {
        field = &pf;
        break;
      }
    if (!field) throw std::invalid_argument("unstructured mesh: no scalar point field to contour");
  }
  if (field->components != 1)
    throw std::invalid_argument("unstructured mesh: point field '" + field->name + "' has " +
                                std::to_string(field->components) + " components, expected a scalar field");
  if (field->values.size() != P)
    throw std::invalid_argument("unstructured mesh: point field '" + field->name + "' has " +
                                std::to_string(field->values.size()) + " values for " + std::to_string(P) + " points");
  return *field;
}

SurfaceMesh run(const UnstructuredGrid& g, const UnstructuredMeshOptions& opt, UnstructuredMeshStats& st) {
  namespace u = unstructured;
  const auto t_all = Clock::now();
  const auto report = [&](double x) {
    if (opt.progress) opt.progress(x);
  };
  check_grid(g);
  u::Ctx X(g, opt, select_field(g, opt).values.data());
  auto t0 = Clock::now();
  u::load_fixed_tables(X);
  st.tables_s += seconds_since(t0);

  t0 = Clock::now();
  u::classify_cells(X, st);
  st.classify_s += seconds_since(t0);
  report(0.15);

  t0 = Clock::now();
  u::build_edges(X);
  st.edges = X.edges.size();
  st.edges_s += seconds_since(t0);
  report(0.3);

  t0 = Clock::now();
  u::label_points(X);
  st.snapped_vertices = u::snap_points(X);
  st.snap_s += seconds_since(t0);
  report(0.5);

  t0 = Clock::now();
  u::find_candidate_faces(X, st);
  st.faces_s += seconds_since(t0);

  t0 = Clock::now();
  SurfaceMesh out;
  std::vector<u::TriKeys> keys = u::extract_triangles(X, st);
  const u::Numbering N = u::number_vertices(X, keys, out);
  st.extract_s += seconds_since(t0);
  report(0.85);

  t0 = Clock::now();
  u::place_vertices(X, N, out);
  st.position_s += seconds_since(t0);
  st.triangles = out.triangles.size();
  st.vertices = out.points.size();
  st.mesh_s = seconds_since(t_all);
  report(1.0);
  return out;
}

}  // namespace

SurfaceMesh mesh_unstructured(const UnstructuredGrid& grid, const UnstructuredMeshOptions& options,
                              UnstructuredMeshStats* stats) {
  if (!std::isfinite(options.isovalue))
    throw std::invalid_argument("mesh_unstructured: the isovalue must be finite, got " + std::to_string(options.isovalue));
  if (!(options.snap >= 0.0 && options.snap <= 0.5))
    throw std::invalid_argument("mesh_unstructured: snap parameter must be in [0, 0.5], got " + std::to_string(options.snap));
  if (grid.cell_types.size() + 1 != grid.offsets.size())
    throw std::invalid_argument("mesh_unstructured: offsets must have num_cells()+1 entries");
  static const BuiltinTableProvider builtin;
  UnstructuredMeshOptions opt = options;
  if (!opt.tables) opt.tables = &builtin;
  UnstructuredMeshStats st;
  SurfaceMesh out;
  with_threads(opt.threads, [&] { out = run(grid, opt, st); });
  if (stats) *stats = st;
  return out;
}

}  // namespace snapmc::mesher
