#pragma once
/// \file unstructured_mesher.hpp
/// Isosurfaces of unstructured meshes (tetrahedra, hexahedra, wedges, pyramids, pentagonal and
/// hexagonal prisms, convex polyhedra) with extended ('-','=','+') tables and SnapMC snapping
/// (Raman & Wenger 2008, §5–§6), the same semantics as the grid mesher (grid_mesher.hpp).
///
/// Pipeline (each pass parallel over cells, points or edges; every id comes from prefix sums or
/// sorting, so the output is identical for any thread count):
///  1. classify cells: supported 3-D types are checked geometrically with the cell's own
///     coordinates against its reference cell's facets: for every facet corner (a, b, c) and every
///     cell vertex d off that facet, orient(a, b, c, d) must be negative (all positive: a MIRROR
///     image, e.g. a Gmsh-ordered wedge, meshed with its triangles flipped). A zero orientation
///     (within a floating-point error bound) or repeated point ids: degenerate; mixed signs:
///     inverted (signed volume against the majority of the tests) or non-convex. Such cells and
///     lower-dimensional cells are skipped and counted, never an error.
///     Polyhedra (42): faces oriented combinatorially, the combinatorial type identified by a
///     canonical code (polyhedron_canonical_code, table_provider.hpp), vertices mapped to the
///     catalogue cell of that type if there is one, else to the canonical order; all cells of one
///     type share one table. At most 12 vertices (3^12 table entries), else skipped (unsupported).
///  2. unique edges: per-cell edges keyed by sorted endpoint ids, bucketed by the lower id, each
///     bucket sorted and made unique (= a global sort + unique, cheaper).
///  3. labels '-','=','+' by exact comparison with the isovalue (non-finite values: cells touching
///     them are skipped). SnapMC (snap γ > 0): a strictly signed vertex u snaps to '=' when some
///     incident bipolar edge has its crossing strictly closer to u than γ·(that edge's length);
///     decisions read the original values only. Its snap-back target is the nearest (world
///     distance) of those qualifying crossings; ties: the smaller point id of the edge's other
///     endpoint. (Only qualifying crossings compete: with edges of different lengths a nearer
///     crossing on a short edge need not qualify, and letting it win could move both endpoints
///     of that edge onto the same point. On a uniform grid this is the grid mesher's rule.)
///  4. per cell, the table entry of its labels in reference order (Σ label_j·3^j); iso-vertices
///     are keyed by mesh point ('=') or mesh edge (bipolar), so cells of different types that share
///     a face share vertices. A "flat" entry (all triangles in one facet, i.e. on the facet's '='
///     corners) is re-triangulated by GLOBAL point ids, a fan from the corner with the smallest
///     id, so two cells of different types sharing that facet give the same, opposite triangles.
///  5. boundary faces (faces of exactly one valid cell, §5): a face with no '+' corner and at
///     least three '=' corners gets the triangles the cell's table puts in that face when all other
///     corners are '-', reversed (fanned by global ids as above). For a triangle this is "3 '='",
///     for a quad "4 '=' or 3 '=' and one '-'", the paper's rule.
///  6. duplicates (§5, Fig. 5): two cells flat on their shared face, or a cell flat on a boundary
///     face and that face's boundary triangles: KeepBoth (default), KeepOne (the lower cell's,
///     resp. the cell's) or DropBoth. Of two cells sharing a face the lower is the one whose
///     smallest point id off that face is smaller (a tie, only for overlapping cells such as a
///     duplicated element: both are the lower, so KeepOne keeps both copies): a rule of the two
///     cells alone, so the pieces of a partitioned mesh decide it alike whatever their cell
///     order; on a grid it is the lower cell, as in the grid mesher.
///  7. vertices: the used mesh points (by id), then the used edges (by edge order). Positions:
///     an edge crossing p_lo + t·(p_hi − p_lo), t = (iso − f_lo)/(f_hi − f_lo), lo = the smaller
///     point id; a '=' point at the point; a snapped point at its winning original crossing.
/// Output triangles face the '-' side.

#include <array>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <snapmc/mesher/grid_mesher.hpp>
#include <snapmc/core/surface_mesh.hpp>
#include <snapmc/mesher/table_provider.hpp>
#include <snapmc/core/unstructured_grid.hpp>

namespace snapmc::mesher {

struct UnstructuredMeshOptions {
  double isovalue = 0.0;  ///< must be finite
  /// The scalar point field: by name, else by index into grid.point_fields, else (empty name and
  /// index -1) the first field with one component.
  std::string field;
  int field_index = -1;
  double snap = 0.0;  ///< SnapMC γ in [0, 0.5], a fraction of each edge's own length
  /// Tables per cell type; nullptr = a BuiltinTableProvider (no hexagonal prisms / non-catalogue
  /// polyhedra: those need tablecache::GeneratingTableProvider).
  const TableProvider* tables = nullptr;
  using Duplicates = GridMeshOptions::Duplicates;
  Duplicates duplicates = Duplicates::KeepBoth;
  bool boundary_triangles = true;  ///< add the §5 triangles on the mesh boundary faces
  int threads = 0;                 ///< 0 = TBB's default
  std::function<void(double)> progress;  ///< called from the calling thread with the fraction done
  /// Optional output: per output vertex, where it comes from: {p, p} for mesh point p (a '='
  /// point or a snapped one), {lo, hi} (lo < hi) for the crossing on mesh edge lo-hi. Lets
  /// callers stitch pieces or test crack-freeness combinatorially.
  std::vector<std::array<std::int64_t, 2>>* vertex_sources = nullptr;
  /// Only cells [0, emit_cells) give triangles and count in the statistics; the others are ghost
  /// cells (copies of cells that another process meshes, partitioned.hpp) that only give the
  /// emitted cells their neighbours: the faces they share and the edges a point snaps along.
  std::size_t emit_cells = std::numeric_limits<std::size_t>::max();
};

struct UnstructuredMeshStats {
  std::array<std::uint64_t, 256> cells_by_type{};  ///< meshed (valid 3-D) cells per VTK type id
  std::uint64_t cells_meshed = 0;
  std::uint64_t mirrored_cells = 0;             ///< meshed with flipped triangles
  std::uint64_t skipped_lower_dimensional = 0;  ///< 0-, 1-, 2-D cells
  std::uint64_t skipped_degenerate = 0;         ///< repeated ids, zero volume, flat corners, bad faces
  std::uint64_t skipped_inverted = 0;           ///< tangled: corner orientations of both signs
  std::uint64_t skipped_nonconvex = 0;
  std::uint64_t skipped_unsupported = 0;  ///< unknown/quadratic type ids, polyhedra > 12 vertices
  std::uint64_t skipped_nonfinite = 0;    ///< valid cells with a NaN/Inf corner value
  std::uint64_t polyhedron_types = 0;     ///< distinct combinatorial types among polyhedra
  std::uint64_t edges = 0;                ///< unique mesh edges
  std::uint64_t boundary_faces = 0;     ///< boundary faces with >= 3 '=' and no '+' corners (the only ones that matter)
  std::uint64_t snapped_vertices = 0;
  std::uint64_t triangles = 0;
  std::uint64_t vertices = 0;
  std::uint64_t boundary_triangles = 0;
  std::uint64_t duplicate_pairs = 0;  ///< flat triangle pairs found (whatever the policy)
  double classify_s = 0, tables_s = 0, edges_s = 0, faces_s = 0, snap_s = 0, extract_s = 0, position_s = 0;
  double mesh_s = 0;  ///< total
};

/// mesh_unstructured in two phases, for a caller that must change labels in between: a process
/// meshing one part of a partitioned mesh learns the labels of its ghost cells' outer points
/// (whose incident edges it does not all have, so it cannot snap them itself) from the processes
/// that own them. Phases run in TBB arenas of options.threads; the grid and the options must
/// outlive the mesher. mesh_unstructured(g, o, s) is label(); extract(s).
class UnstructuredMesher {
 public:
  /// Checks the options and the grid, and selects the field (std::invalid_argument as for
  /// mesh_unstructured).
  UnstructuredMesher(const UnstructuredGrid& grid, const UnstructuredMeshOptions& options);
  ~UnstructuredMesher();
  UnstructuredMesher(const UnstructuredMesher&) = delete;
  UnstructuredMesher& operator=(const UnstructuredMesher&) = delete;

  /// Steps 1-3: cells classified, mesh edges, labels and SnapMC.
  void label();
  /// After label(), until extract(): every point's label (kNegCode '-', kZeroCode '=' (snapped
  /// included), kPosCode '+', kInvalidCode for a non-finite value; core/label.hpp). A caller may
  /// change the labels of points that no emitted cell has; the others must stay.
  [[nodiscard]] std::span<std::uint8_t> labels();
  /// The points whose snaps and edges (each edge by its lower endpoint) the statistics count, one
  /// flag per point; by default every point. A process of a partitioned mesh counts the points it
  /// owns, so the sums over processes are the whole mesh's counts.
  void count_points(std::vector<std::uint8_t> counted);
  /// After label(): the table names (CellSignature::name) of the polyhedron types of the emitted
  /// cells, sorted; those starting "polyhedron-" have no catalogue table, and the generated
  /// table of such a type is built from the first cell of it (the geometry of its corners).
  [[nodiscard]] std::vector<std::string> polyhedron_types() const;
  /// Steps 4-7: the surface of the emitted cells, its statistics (counts and times of both phases)
  /// in *stats.
  [[nodiscard]] SurfaceMesh extract(UnstructuredMeshStats* stats = nullptr);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The isosurface of `grid`'s scalar field at `options.isovalue` (see the file comment). Throws
/// std::invalid_argument for a missing field or one with several components, a field of the
/// wrong size, a non-finite isovalue, a snap outside [0, 0.5], inconsistent offsets or point ids
/// out of range, and (from the provider) a cell type without a table.
[[nodiscard]] SurfaceMesh mesh_unstructured(const UnstructuredGrid& grid, const UnstructuredMeshOptions& options,
                                            UnstructuredMeshStats* stats = nullptr);

}  // namespace snapmc::mesher
