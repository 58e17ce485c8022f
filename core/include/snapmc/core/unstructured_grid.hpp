#pragma once
/// \file unstructured_grid.hpp
/// An unstructured mesh with point scalar fields: plain data, in snapmc's reference vertex orders.
///
/// Cells are typed by their VTK cell type id (cells/vtk_order.hpp). Readers convert at the format
/// boundary: every hexahedron (VTK 12, VTK_VOXEL 11, Gmsh hexahedron) is stored with type
/// kVtkHexahedron and its corners in the reference *bit order* (VTK 12 and Gmsh are converted with
/// cells::kHexFromVtk; a voxel is in bit order already); quadratic 3-D cells keep
/// their corner nodes and take the linear type; tetra, wedge, pyramid, pentagonal and hexagonal
/// prisms keep the VTK order; lower-dimensional cells are kept as they are (the mesher skips and
/// counts them). Polyhedra (42) keep their point list in `connectivity` and their faces in
/// `faces` (per polyhedron cell: face count, then for each face its point count and point ids,
/// global point ids as in VTK's face stream), `face_offsets` indexing the start of each cell's
/// stream (-1 for non-polyhedra; empty when there are no polyhedra).

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace snapmc {

struct PointField {
  std::string name;
  int components = 1;
  std::vector<double> values;  ///< num_points * components
};

struct UnstructuredGrid {
  std::vector<std::array<double, 3>> points;
  std::vector<std::uint8_t> cell_types;  ///< VTK type id per cell
  std::vector<std::int64_t> offsets;     ///< num_cells()+1 prefix sums into connectivity
  std::vector<std::int64_t> connectivity;
  std::vector<std::int64_t> face_offsets;  ///< per cell, into `faces`, or -1; empty if no polyhedra
  std::vector<std::int64_t> faces;
  std::vector<PointField> point_fields;
  std::vector<std::string> other_arrays;  ///< names of cell data / non-scalar arrays, for messages

  [[nodiscard]] std::size_t num_points() const { return points.size(); }
  [[nodiscard]] std::size_t num_cells() const { return cell_types.size(); }
};

/// VTK's vtkGhostType cell bit for a cell that is a copy of another piece's cell (DUPLICATECELL).
constexpr std::uint8_t kGhostDuplicateCell = 1;

/// One piece of a partitioned mesh, as ParaView writes them (a `.pvtu` index and `.vtu` pieces):
/// the piece's points and cells, and what ties it to the other pieces. A point shared by several
/// pieces has the same global id (and coordinates and values) in each; a ghost cell is a copy of
/// a cell another piece owns, there to give the piece's own cells their neighbours. Global point
/// ids need not be distinct within a piece: ParaView 5.11's GhostCellsGenerator brings a ghost
/// point (one no own cell uses) once from each neighbour whose ghost cells use it. The points of
/// own cells have distinct ids. Merge points by id, not by index.
struct GridPiece {
  UnstructuredGrid grid;                 ///< its point fields exclude the id and vtkGhostType arrays
  std::vector<std::int64_t> point_ids;   ///< global id of each point (>= 0; see above: may repeat)
  std::vector<std::int64_t> cell_ids;    ///< global id of each cell, or empty when the piece has none
  std::vector<std::uint8_t> cell_ghost;  ///< vtkGhostType of each cell, or empty (every cell its own)
  std::string source;                    ///< names the piece in messages (its file)

  [[nodiscard]] bool is_ghost(std::size_t c) const {
    return !cell_ghost.empty() && (cell_ghost[c] & kGhostDuplicateCell) != 0;
  }
};

}  // namespace snapmc
