#pragma once
/// \file context.hpp
/// The unstructured mesher's passes (unstructured_mesher.hpp, steps 1–7) and the one state they
/// share. The driver (unstructured_mesher.cpp) runs them in order over one `Ctx`:
///
///   load_fixed_tables → classify_cells            classify.cpp   (steps 1, 4: types, tables)
///   build_edges                                   edges.cpp      (step 2)
///   label_points → snap_points                    snap.cpp       (step 3)
///   find_candidate_faces → extract_triangles      extract.cpp    (steps 4–6)
///   number_vertices → place_vertices              positions.cpp  (step 7)
///
/// What a pass leaves for later passes lives in `Ctx`; scratch that only the next pass reads is
/// returned by value, so it is freed where the monolithic version freed it (the CLI reuses freed
/// pages, fresh ones are expensive).

#include <snapmc/core/iso_table.hpp>
#include <snapmc/core/label.hpp>
#include <snapmc/core/surface_mesh.hpp>
#include <snapmc/core/unstructured_grid.hpp>
#include <snapmc/core/vtk_order.hpp>
#include <snapmc/mesher/unstructured_mesher.hpp>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cassert>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace snapmc::mesher::unstructured {

using u64 = std::uint64_t;
using i64 = std::int64_t;
using Clock = std::chrono::steady_clock;
using Dup = UnstructuredMeshOptions::Duplicates;
using P3 = std::array<double, 3>;
using TriKeys = std::array<u64, 3>;  ///< a triangle by iso-vertex keys: 2·point or 2·edge + 1

constexpr int kMaxVertices = 12;  // 3^12 table entries; also fits the 32-bit vertex masks
constexpr int kMaxFacets = 64;    // polyhedra with more faces are skipped (degenerate); a u64 mask per cell
constexpr std::size_t kMaxFacetCorners = 64;  // scratch per facet (real facets have <= kMaxVertices)
/// Per-cell flags: a Skip reason in the low bits, kMirrored on top.
constexpr std::uint8_t kMirrored = 0x80;
constexpr std::uint8_t kSkipMask = 0x7f;
enum Skip : std::uint8_t { kOk = 0, kLowerDim, kDegenerate, kInverted, kNonconvex, kUnsupported };

inline double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

inline P3 sub(const P3& a, const P3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline double norm(const P3& a) { return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }

/// fn(begin, end) over [0, n) in parallel chunks of at least `grain`.
template <class F>
void par(i64 n, F&& fn, i64 grain = 1024) {
  tbb::parallel_for(tbb::blocked_range<i64>(0, n, grain), [&](const tbb::blocked_range<i64>& r) { fn(r.begin(), r.end()); });
}

/// A cell type as the hot loops see it: its table re-indexed to cell-local slots.
struct TypeInfo {
  std::string name;
  const tablegen::IsoTable* table = nullptr;
  int n = 0;
  std::vector<std::array<int, 2>> edges;
  std::vector<std::vector<int>> facets;  ///< reference order, outward
  std::vector<int> slot;                 ///< iso-vertex id -> local vertex v (< n) or n + edge
  std::vector<std::int8_t> flat;         ///< per entry: the facet all its triangles lie in, or -1
  std::vector<std::int8_t> flat_dir;     ///< +1: the flat triangles follow the facet's cycle
  bool reverse = false;                  ///< table faces '+': flip to face '-'
  std::vector<std::uint32_t> pow3;
};

struct Ctx {
  Ctx(const UnstructuredGrid& grid, const UnstructuredMeshOptions& options, const double* values)
      : g(grid), opt(options), f(values) {}
  const UnstructuredGrid& g;
  const UnstructuredMeshOptions& opt;  // opt.tables is set
  const double* f;                     // field values, one per point

  // classify.cpp
  std::vector<TypeInfo> types;
  std::map<std::string, int> type_index;  // signature name -> index into `types`
  std::array<int, 256> fixed_type{};      // VTK type id -> index into `types`, or -1
  std::vector<std::int16_t> ctype;        // per cell: type index, -1 = not meshed
  std::vector<std::uint8_t> cflags;       // per cell: Skip | kMirrored
  std::vector<i64> poly_ref;              // polyhedra: ids in reference order, at the positions of `offsets`
  // edges.cpp
  std::vector<u64> edges;  // lo<<32 | hi, sorted unique
  std::vector<i64> erow;   // first edge with lo >= p
  // snap.cpp
  std::vector<std::uint8_t> lab0, lab;  // labels before / after snapping
  std::vector<i64> win;                 // snapped points: winning edge (empty without snapping)
  // extract.cpp
  /// Only faces with no '+' and at least three '=' corners can carry flat or boundary triangles;
  /// their neighbours, sorted by owner (cell<<6 | facet): neighbour owner, -1 boundary, -2
  /// non-manifold (three or more cells).
  std::vector<std::pair<u64, i64>> facet_nbr;

  [[nodiscard]] std::size_t num_points() const { return g.num_points(); }
  [[nodiscard]] std::size_t num_cells() const { return g.num_cells(); }
  /// Cells [0, emitted_cells()) give triangles and count; the rest are ghost cells.
  [[nodiscard]] std::size_t emitted_cells() const { return std::min(g.num_cells(), opt.emit_cells); }
  [[nodiscard]] bool emits(i64 c) const { return static_cast<std::size_t>(c) < opt.emit_cells; }
  [[nodiscard]] const TypeInfo& type_of(i64 c) const {
    assert(ctype[c] >= 0 && ctype[c] < static_cast<int>(types.size()));
    return types[ctype[c]];
  }
  /// The cell's point ids in its type's reference order.
  [[nodiscard]] const i64* ref(i64 c) const {
    return (g.cell_types[c] == cells::kVtkPolyhedron ? poly_ref.data() : g.connectivity.data()) + g.offsets[c];
  }
  [[nodiscard]] std::size_t elo(i64 e) const { return edges[e] >> 32; }
  [[nodiscard]] std::size_t ehi(i64 e) const { return edges[e] & 0xffffffffu; }
  /// Index of mesh edge a-b (which must exist).
  [[nodiscard]] i64 edge_id(i64 a, i64 b) const {
    if (a > b) std::swap(a, b);
    const u64 key = (static_cast<u64>(a) << 32) | static_cast<u64>(b);
    const u64* lo = edges.data() + erow[a];
    const u64* hi = edges.data() + erow[a + 1];
    const u64* it = std::lower_bound(lo, hi, key);
    assert(it != hi && *it == key);
    return it - edges.data();
  }
  /// Table entry of cell c's (snapped) labels; *bad set when a corner is not finite.
  [[nodiscard]] std::uint32_t code_of(i64 c, bool* bad) const {
    const auto& T = type_of(c);
    const i64* ids = ref(c);
    std::uint32_t code = 0;
    for (int j = 0; j < T.n; ++j) {
      const auto l = lab[ids[j]];
      if (l == kInvalidCode) *bad = true;
      code += l * T.pow3[j];
    }
    return code;
  }
  /// The neighbour record of candidate face fi of cell c (see facet_nbr).
  [[nodiscard]] i64 neighbour(i64 c, int fi) const {
    const u64 key = (static_cast<u64>(c) << 6) | static_cast<u64>(fi);
    const auto it =
        std::lower_bound(facet_nbr.begin(), facet_nbr.end(), std::pair<u64, i64>{key, std::numeric_limits<i64>::min()});
    const bool found = it != facet_nbr.end() && it->first == key;
    assert(found);  // callers only ask about candidate faces
    return found ? it->second : -3;
  }
};

// ---- the passes, in order

/// Tables of the fixed (non-polyhedron) VTK types present in the grid → X.fixed_type.
void load_fixed_tables(Ctx& X);
/// Cell types, skip reasons and mirror flags; polyhedron types and their tables; the stats counts.
void classify_cells(Ctx& X, UnstructuredMeshStats& st);

/// The unique mesh edges (X.edges, X.erow).
void build_edges(Ctx& X);
/// Per point, its incident edges (CSR).
struct Incidence {
  std::vector<i64> off;   // P + 1
  std::vector<i64> edge;  // edge ids, each edge twice (at lo and at hi)
};
[[nodiscard]] Incidence edge_incidence(const Ctx& X);

/// X.lab0 = X.lab = the exact labels against the isovalue.
void label_points(Ctx& X);
/// SnapMC (opt.snap > 0): snapped points become '=' in X.lab, their winning edge in X.win.
/// Returns the number of snapped points.
[[nodiscard]] u64 snap_points(Ctx& X);

/// Candidate faces and their neighbours (X.facet_nbr); counts st.boundary_faces.
void find_candidate_faces(Ctx& X, UnstructuredMeshStats& st);
/// All triangles as iso-vertex keys, cells in order; counts the non-finite cells, duplicate pairs
/// and boundary triangles into st.
[[nodiscard]] std::vector<TriKeys> extract_triangles(const Ctx& X, UnstructuredMeshStats& st);

/// Output vertex ids: the used points by id, then the used edges by edge order.
struct Numbering {
  std::vector<std::uint8_t> used_p, used_e;
  std::vector<std::uint32_t> vid_p, vid_e;
  u64 nv = 0;
};
/// Numbers the vertices the keys use and writes out.triangles; frees `keys`.
[[nodiscard]] Numbering number_vertices(const Ctx& X, std::vector<TriKeys>& keys, SurfaceMesh& out);
/// out.points (crossings, '=' points, snapped points at their winning crossing) and
/// opt.vertex_sources.
void place_vertices(const Ctx& X, const Numbering& N, SurfaceMesh& out);

}  // namespace snapmc::mesher::unstructured
