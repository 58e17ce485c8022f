#pragma once
/// \file table_provider.hpp
/// Where the unstructured mesher gets its lookup tables: one table per cell TYPE (never per cell).
///
/// The mesher describes each cell type it meets by a `CellSignature` and asks its provider once,
/// from the calling thread, before meshing. Providers must be thread-safe anyway (a provider may
/// be shared by several meshing calls) and the returned table must stay alive as long as the
/// provider.
///
/// Requirements on a returned table: a TERNARY table whose cell has `num_vertices` vertices in
/// the signature's reference order (catalogue order for catalogue cells, see
/// cells/catalogue.hpp; the signature's canonical order for other polyhedra), with outward
/// facets. Its orientation may be either (the mesher normalises to triangles facing '-').
///
/// `BuiltinTableProvider` (here, in the mesher library) serves the compiled-in catalogue tables
/// and never runs a convex hull. Cells without a compiled-in table (hexagonal prism, polyhedra
/// of a non-catalogue type) need `tablecache::GeneratingTableProvider` (tablecache/ library),
/// which generates the table on first use and caches it in memory and optionally on disk.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <snapmc/core/iso_table.hpp>

namespace snapmc::mesher {

struct CellSignature {
  /// Catalogue name ("cube", "tetrahedron", "pyramid", "bipyramid", "wedge", "octahedron",
  /// "pentagonal-prism", "hexagonal-prism") or, for a polyhedron (VTK 42) of a type that is not
  /// in the catalogue, "polyhedron-" + 16 hex digits (a hash of `code`).
  std::string name;
  int num_vertices = 0;
  /// Non-catalogue polyhedra only: the canonical combinatorial code (see unstructured_mesher.hpp),
  /// the faces as vertex cycles over the canonical vertex order (all oriented alike, either
  /// way), and the coordinates of one valid (convex, non-degenerate) cell of this type in that
  /// order, from which a provider can build a reference cell.
  std::vector<int> code;
  std::vector<std::vector<int>> faces;
  std::vector<std::array<double, 3>> sample_points;

  [[nodiscard]] bool is_polyhedron_type() const { return !code.empty(); }
};

class TableProvider {
 public:
  virtual ~TableProvider() = default;
  /// The table for this cell type. Throws std::invalid_argument (message naming the cell type)
  /// when the provider has none.
  [[nodiscard]] virtual const tablegen::IsoTable& table_for(const CellSignature& signature) const = 0;
};

/// The compiled-in ternary tables (mesher/builtin_tables.hpp): cube, tetrahedron, pyramid,
/// bipyramid, wedge, octahedron, pentagonal-prism. Throws std::invalid_argument for any other
/// signature, suggesting `--table-cache` / tablecache::GeneratingTableProvider.
class BuiltinTableProvider final : public TableProvider {
 public:
  [[nodiscard]] const tablegen::IsoTable& table_for(const CellSignature& signature) const override;
};

/// Canonical code of the combinatorial type of a polyhedron given by its faces (vertex cycles over
/// vertices 0..n-1, consistently oriented, either way). Two polyhedra have equal codes iff they
/// are combinatorially equivalent (mirror images included). `order_out`, if given, receives the
/// canonical vertex order: canonical vertex i = input vertex order_out[i]. Returns an empty code
/// for input that is not a closed, connected, oriented polyhedral surface.
[[nodiscard]] std::vector<int> polyhedron_canonical_code(const std::vector<std::vector<int>>& faces, int n,
                                                         std::vector<int>* order_out = nullptr);

/// Faces equal as sets of vertex cycles up to rotation, with one common orientation (either)?
[[nodiscard]] bool same_faces_up_to_orientation(const std::vector<std::vector<int>>& a,
                                                const std::vector<std::vector<int>>& b);

}  // namespace snapmc::mesher
