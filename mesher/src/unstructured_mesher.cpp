// SnapMC over unstructured meshes (unstructured_mesher.hpp): input checks, the field, and the
// passes of unstructured/context.hpp in order.
#include "unstructured/context.hpp"

#include <snapmc/mesher/builtin_tables.hpp>
#include <snapmc/mesher/unstructured_mesher.hpp>

#include <snapmc/core/threads.hpp>

#include <algorithm>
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
      if (pf.name == opt.field && !field) field = &pf;  // the first of that name, as the quality pass's field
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

void check_options(const UnstructuredGrid& grid, const UnstructuredMeshOptions& options) {
  if (!std::isfinite(options.isovalue))
    throw std::invalid_argument("mesh_unstructured: the isovalue must be finite, got " + std::to_string(options.isovalue));
  if (!(options.snap >= 0.0 && options.snap <= 0.5))
    throw std::invalid_argument("mesh_unstructured: snap parameter must be in [0, 0.5], got " + std::to_string(options.snap));
  if (grid.cell_types.size() + 1 != grid.offsets.size())
    throw std::invalid_argument("mesh_unstructured: offsets must have num_cells()+1 entries");
}

UnstructuredMeshOptions with_tables(UnstructuredMeshOptions opt) {
  static const BuiltinTableProvider builtin;
  if (!opt.tables) opt.tables = &builtin;
  return opt;
}

}  // namespace

struct UnstructuredMesher::Impl {
  Impl(const UnstructuredGrid& g, const UnstructuredMeshOptions& o)
      : opt((check_options(g, o), check_grid(g), with_tables(o))), X(g, opt, select_field(g, opt).values.data()) {}

  void progress(double x) const {
    if (opt.progress) opt.progress(x);
  }

  void label() {
    namespace u = unstructured;
    auto t0 = Clock::now();
    u::load_fixed_tables(X);
    st.tables_s += seconds_since(t0);

    t0 = Clock::now();
    u::classify_cells(X, st);
    st.classify_s += seconds_since(t0);
    progress(0.15);

    t0 = Clock::now();
    u::build_edges(X);
    st.edges_s += seconds_since(t0);
    progress(0.3);

    t0 = Clock::now();
    u::label_points(X);
    (void)u::snap_points(X);
    st.snap_s += seconds_since(t0);
    progress(0.5);
  }

  /// The point counts: snapped points and edges (by their lower endpoint) of the counted points.
  void count_point_stats() {
    const auto counts = [&](std::size_t p) { return counted.empty() || counted[p] != 0; };
    st.snapped_vertices = 0;
    for (std::size_t p = 0; p < X.win.size(); ++p) st.snapped_vertices += counts(p) && X.win[p] >= 0;
    st.edges = 0;
    for (std::size_t e = 0; e < X.edges.size(); ++e) st.edges += counts(X.elo(static_cast<i64>(e)));
  }

  SurfaceMesh extract() {
    namespace u = unstructured;
    count_point_stats();
    auto t0 = Clock::now();
    u::find_candidate_faces(X, st);
    st.faces_s += seconds_since(t0);

    t0 = Clock::now();
    SurfaceMesh out;
    std::vector<u::TriKeys> keys = u::extract_triangles(X, st);
    const u::Numbering N = u::number_vertices(X, keys, out);
    st.extract_s += seconds_since(t0);
    progress(0.85);

    t0 = Clock::now();
    u::place_vertices(X, N, out);
    st.position_s += seconds_since(t0);
    st.triangles = out.triangles.size();
    st.vertices = out.points.size();
    progress(1.0);
    return out;
  }

  const UnstructuredMeshOptions opt;  // opt.tables set
  unstructured::Ctx X;
  UnstructuredMeshStats st;
  std::vector<std::uint8_t> counted;  // empty: every point
  double seconds = 0;                 // both phases
  int phase = 0;                      // 0 new, 1 labelled, 2 extracted
};

UnstructuredMesher::UnstructuredMesher(const UnstructuredGrid& grid, const UnstructuredMeshOptions& options)
    : impl_(std::make_unique<Impl>(grid, options)) {}

UnstructuredMesher::~UnstructuredMesher() = default;

void UnstructuredMesher::label() {
  if (impl_->phase != 0) throw std::logic_error("UnstructuredMesher::label: called twice");
  const auto t0 = Clock::now();
  with_threads(impl_->opt.threads, [&] { impl_->label(); });
  impl_->seconds += seconds_since(t0);
  impl_->phase = 1;
}

std::span<std::uint8_t> UnstructuredMesher::labels() {
  if (impl_->phase != 1) throw std::logic_error("UnstructuredMesher::labels: only between label() and extract()");
  return impl_->X.lab;
}

void UnstructuredMesher::count_points(std::vector<std::uint8_t> counted) {
  if (counted.size() != impl_->X.num_points())
    throw std::invalid_argument("UnstructuredMesher::count_points: " + std::to_string(counted.size()) + " flags for " +
                                std::to_string(impl_->X.num_points()) + " points");
  impl_->counted = std::move(counted);
}

std::vector<std::string> UnstructuredMesher::polyhedron_types() const {
  if (impl_->phase < 1) throw std::logic_error("UnstructuredMesher::polyhedron_types: before label()");
  const auto& X = impl_->X;
  std::vector<std::uint8_t> used(X.types.size(), 0);
  const std::size_t emitted = std::min(X.num_cells(), impl_->opt.emit_cells);
  for (std::size_t c = 0; c < emitted; ++c)
    if (X.ctype[c] >= 0 && X.g.cell_types[c] == cells::kVtkPolyhedron) used[static_cast<std::size_t>(X.ctype[c])] = 1;
  std::vector<std::string> names;
  for (std::size_t t = 0; t < used.size(); ++t)
    if (used[t]) names.push_back(X.types[t].name);
  std::sort(names.begin(), names.end());
  return names;
}

SurfaceMesh UnstructuredMesher::extract(UnstructuredMeshStats* stats) {
  if (impl_->phase != 1) throw std::logic_error("UnstructuredMesher::extract: only once, after label()");
  const auto t0 = Clock::now();
  SurfaceMesh out;
  with_threads(impl_->opt.threads, [&] { out = impl_->extract(); });
  impl_->seconds += seconds_since(t0);
  impl_->phase = 2;
  impl_->st.polyhedron_types = polyhedron_types().size();
  impl_->st.mesh_s = impl_->seconds;
  if (stats) *stats = impl_->st;
  return out;
}

SurfaceMesh mesh_unstructured(const UnstructuredGrid& grid, const UnstructuredMeshOptions& options,
                              UnstructuredMeshStats* stats) {
  UnstructuredMesher m(grid, options);
  m.label();
  return m.extract(stats);
}

}  // namespace snapmc::mesher
