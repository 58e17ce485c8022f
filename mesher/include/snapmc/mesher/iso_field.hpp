#pragma once
/// \file iso_field.hpp
/// The scalar field an isosurface came from, as the quality pass (improve.hpp) sees it: the
/// input's own interpolant — trilinear in a grid cell, linear in a tetrahedron — so a vertex the
/// pass moves can be put back exactly on the surface the mesher approximated.
///
/// A field is a set of cells, each with a closed region and an interpolant on it; neighbouring
/// cells' interpolants agree on their shared faces (C0), so "on the isosurface" does not depend
/// on which of the cells containing a point is asked. Cells are named by a 64-bit id of the
/// field's own (a grid cell by its lowest corner's linear index, a tetrahedron by its index in
/// the input).

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include <snapmc/core/surface_mesh.hpp>
#include <snapmc/core/unstructured_grid.hpp>
#include <snapmc/core/volume.hpp>

namespace snapmc::mesher {

/// A point on the isosurface and the cell it was found in.
struct IsoPoint {
  Point3 p{};
  std::int64_t cell = -1;
};

/// What a field's cells are (the quality pass picks some defaults by it: ImproveOptions).
enum class FieldCells { kGrid, kTetrahedra };

class IsoField {
 public:
  virtual ~IsoField() = default;

  [[nodiscard]] virtual FieldCells cells() const = 0;

  [[nodiscard]] virtual double isovalue() const = 0;

  /// A cell whose closed region contains p, searching from `hint` (a cell near p, or -1 for
  /// a global search); -1 if p is outside the domain.
  [[nodiscard]] virtual std::int64_t locate(const Point3& p, std::int64_t hint) const = 0;

  /// Value and gradient of cell c's interpolant at p (p need not lie in c: the interpolant's
  /// polynomial is evaluated as it is).
  virtual void evaluate(std::int64_t cell, const Point3& p, double& value, Point3& gradient) const = 0;

  /// Whether p lies in cell c's closed region.
  [[nodiscard]] virtual bool contains(std::int64_t cell, const Point3& p) const = 0;

  /// The cells sharing a face, edge or vertex with c (c excluded), for the pass's "moved in the
  /// cell or a neighbour" rule.
  virtual void neighbours(std::int64_t cell, std::vector<std::int64_t>& out) const = 0;

  /// A length that makes "near" meaningful: the local cell size around cell c (a grid's
  /// largest spacing, a tetrahedron's mean edge length).
  [[nodiscard]] virtual double cell_size(std::int64_t cell) const = 0;

  /// The local length at p in cell c (which contains p) that distances from the isosurface are
  /// measured in (ImproveOptions::surface_distance): for tetrahedra the mean length of the tet
  /// edges at each mesh point, interpolated linearly (so it does not depend on which of the
  /// cells holding p is asked); cell_size by default.
  [[nodiscard]] virtual double local_size(std::int64_t cell, const Point3& /*p*/) const { return cell_size(cell); }

  /// The distance from p to the isosurface where it is under `radius`, and `radius` where it is
  /// not — for fields whose isosurface is planar per cell (linear tetrahedra: a search from p's
  /// cell across faces over the cells nearer than the best piece so far; exact to rounding where
  /// the domain between p and the closest point is crossed through faces, an upper bound where
  /// that point lies across a notch or hole of the domain); `cell`: one containing p (locate).
  /// Empty where the field cannot say (an isosurface without a closed form: a grid's trilinear
  /// one).
  [[nodiscard]] virtual std::optional<double> distance_within(const Point3& /*p*/, std::int64_t /*cell*/,
                                                              double /*radius*/) const {
    return std::nullopt;
  }
};

/// The trilinear interpolant of a volume (any scalar type; NaN/Inf cells are not cells of the
/// field: locate() never returns them). Keeps a reference to `volume`'s values.
[[nodiscard]] std::unique_ptr<IsoField> grid_iso_field(const Volume& volume, double isovalue);
/// The same over values someone else owns (e.g. a NumPy array); keeps a reference to them.
[[nodiscard]] std::unique_ptr<IsoField> grid_iso_field(const VolumeView& volume, double isovalue);

/// The linear interpolant of point field `field` (by name; empty = the first scalar field) over
/// the tetrahedra of `grid`. Other cell types are not cells of this field (locate() never returns
/// them), so the quality pass leaves the vertices inside them where they are. Keeps a reference
/// to `grid`.
[[nodiscard]] std::unique_ptr<IsoField> unstructured_iso_field(const UnstructuredGrid& grid, const std::string& field,
                                                               double isovalue);

}  // namespace snapmc::mesher
