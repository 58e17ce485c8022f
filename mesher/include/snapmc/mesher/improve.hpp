#pragma once
/// \file improve.hpp
/// A quality pass for isosurfaces: raises the minimum angle of a (SnapMC, manifold-repaired)
/// surface by local operations that keep every vertex on the input's own isosurface.
///
/// Where it works. Only around bad triangles: those whose smallest angle is below
/// `ImproveOptions::target_angle_deg`. Their vertices and `rings` rings of neighbours are
/// *active*: their stars (the triangles around them) are copied into a small local mesh, and
/// operations only ever touch active vertices, so the rest of the surface is read once (angles,
/// ring marking, coincident positions) and, by the `&&` overload, not even copied. The local work
/// is sequential, in the order of the input's triangle slots, so the output does not depend on the
/// thread count (threads only speed up the linear passes). An operation may leave a triangle
/// below the target at the edge of its region, or one only its neighbours' moves can fix; up to
/// `rounds` regions are built, each around the triangles still bad and one ring wider than the
/// last, with the invariants still referring to the input.
///
/// Operations, in this order per bad triangle and repeated in sweeps until nothing changes:
///  - *edge flip* of one of its edges: the edge has exactly two triangles, their normals differ by
///    at most `flip_max_dihedral_deg`, the new edge does not exist yet;
///  - *relocation* of one of its vertices: a few deterministic candidates in the tangent plane (the
///    centroid of the vertex's link, the apex of an equilateral triangle over the worst
///    triangle's opposite edge, and halfway moves toward each), then, while the vertex's star is
///    still below the target, a compass search in the tangent plane (six directions, the step
///    halved when none gains); every target is projected onto the interpolant's isosurface by
///    Newton steps along the gradient (`IsoField::evaluate`). The copies `repair::make_manifold`
///    made of one point (a pinch, or the two sides of a flattened sheet) move together, to one
///    position, so what was coincident stays coincident. A vertex on the surface's boundary with
///    one open fan whose two boundary edges lie in a coordinate plane with it (the surface leaving
///    a box domain) *slides*: it keeps that coordinate exactly, and the projection moves it in
///    that plane only, so it stays on the trace of the isosurface on the domain face;
///  - *collapse* of one of its edges, shortest first, when nothing else fixed it: both ends
///    interior and without copies, the link condition holds (the ends' common neighbours are
///    exactly the two opposite vertices, and they do not span a triangle with both ends: no
///    tetrahedron folds into two coincident triangles), the kept vertex stays, moves to the
///    removed one's position, or to the projected midpoint. A *boundary collapse* removes a
///    boundary vertex b with one open fan and a slide plane into its boundary neighbour e (which
///    stays, or, when it slides and the edge lies in its slide plane, moves to the edge's midpoint
///    projected in that plane); b's other boundary neighbour must be active (so the slide plane it
///    keeps is that of its input boundary edges);
///  - *ear removal*, last: a boundary vertex with one triangle whose third edge has another
///    triangle, both ends active, goes with its triangle when the ear is flat: both its angles at
///    the third edge at most 30° (the boundary curve of a surface a curved, faceted domain
///    boundary cuts bends at such ears; no slide or boundary collapse fixes one). It gives up the
///    ear's area, at most tan 30° / 2 of the third edge from the surface left.
/// Each proposal is checked by one function (accept_move in src/improve) against every invariant
/// below, and taken only if it strictly raises the smallest angle of the triangles it changes.
///
/// Then, with a surface bound (`surface_distance`, by default on tetrahedra) and
/// `fidelity_flips`, one more round: *fidelity flips* of the edges of triangles with a sample
/// (centroid, edge middle) half the bound or more from the isosurface, taken if the pair's
/// farthest sample gets strictly nearer and its smallest angle stays at least min(target, what
/// the pair had). On a coarse tet mesh of a curved surface the diagonal SnapMC's cell gave can
/// cut across a fold the other diagonal follows; such a flip may cross any dihedral, so the new
/// pair's fold-over reference is the normal of the pair it replaces (as a collapse's is).
///
/// Invariants (each tested):
///  - no degenerate triangle is created and no index repeats; orientation is kept (flips and
///    collapses rewrite triangles with their input's orientation);
///  - a manifold input stays manifold: no new non-manifold edge or vertex, no more boundary edges
///    (a boundary collapse or an ear removal replaces two boundary edges by one, in the corner
///    they cut);
///  - no fold-over: every output triangle's normal is within `max_normal_change_deg` of its
///    reference normal (`reference_normal`): the normal its triangle slot had in the input
///    (`source_triangle`), or, for a triangle a collapse or a fidelity flip rewrote, the
///    area-weighted normal of the patch it replaced (the two stars of the collapsed edge, the
///    two triangles of the flipped one);
///  - every moved vertex lies on the isosurface, |f − iso| ≤ iso_tolerance·|∇f|·cell_size (a
///    distance of iso_tolerance cells: rounding level), evaluated with the interpolant of the cell
///    it lies in; each move keeps it in the cell it is moved in (the one it lay in before the
///    move) or a neighbour of that cell, so no move jumps across the field. (Over many moves a
///    vertex may travel along the surface; the measured distances to the unsnapped surface are
///    in the README.) A sliding vertex stays in the plane of its two input boundary edges, bit for
///    bit in the coordinate they share when they share one;
///  - the overall minimum angle never decreases below min(target, the input's) (each angle
///    operation raises its own local minimum; a fidelity flip keeps min(target, its pair's));
///  - with `surface_distance` (by default on tetrahedra): no triangle an operation writes has its
///    centroid or an edge middle farther from the isosurface than that many local sizes
///    (IsoField::local_size) unless the triangles it replaced had one as far; so the surface's
///    farthest such point from the isosurface ends no farther than max(bound, where SnapMC's
///    own was), up to 2·bound (tested against the unsnapped surface on sliver-rich meshes);
///  - with `reference` (the fidelity guard): no sample of the reference surface within
///    reference_distance of a change that lay within 0.85·reference_distance of the surface ends
///    farther, and none beyond that gets farther (tested: the unsnapped surface of
///    `keep_components` output stays within one grid unit).
/// Fixed vertices: a vertex with a non-manifold edge, or whose triangles form more than one fan, a
/// boundary vertex that cannot slide, and every copy of a point one of whose copies is fixed, never
/// moves (its edges may still be flipped when the flip keeps every invariant). A group of copies
/// with one boundary vertex slides with it, in its plane. A collapse may remove an interior copy
/// into a neighbour that stays where it is (its sheet lets go of the point the copies share; the
/// others stay), and may keep a boundary vertex or a copy where it is; a boundary vertex goes only
/// by a boundary collapse or an ear removal.
///
/// The pass never gives up silently: `ImproveStats::remaining_below_target` counts the triangles
/// still below the target.
///
/// Normals. If the surface has per-point normals, those of the vertices the pass moves become the
/// field's gradient where they end, unit length, on the side of the surface the normals point to
/// (along or against the gradient: a vote of the moved vertices' old normals against the
/// gradient where they were); the others are kept.

#include <cstdint>
#include <optional>
#include <vector>

#include <snapmc/core/surface_mesh.hpp>
#include <snapmc/mesher/iso_field.hpp>

namespace snapmc::mesher {

/// The default ImproveOptions::surface_distance on tetrahedra: 0.4 of the local mean edge length,
/// under the 0.5 tetrahedral meshes are judged by (README), for the difference between one tet's
/// mean edge and that of the tets around a point.
inline constexpr double kTetSurfaceDistance = 0.4;

struct ImproveOptions {
  double target_angle_deg = 20.0;       ///< triangles below this smallest angle are worked on
  double flip_max_dihedral_deg = 20.0;  ///< a flip needs its two triangles this close to coplanar
  double max_normal_change_deg = 60.0;  ///< bound on each triangle's normal change (vs its input slot)
  int rings = 0;                        ///< neighbour rings around bad triangles that may move (first round; each later one has one more)
  int max_sweeps = 10;                  ///< sweeps per round (a round stops early when idle)
  int rounds = 3;                       ///< regions rebuilt around what is left (each stops early when idle)
  bool flips = true, relocations = true, collapses = true;
  /// With a surface bound (surface_distance): after the angle rounds, flips that bring the surface
  /// nearer the isosurface where a triangle has a sample half the bound or more from it (any
  /// dihedral; the new pair's min angle at least min(target, what the old pair had), its
  /// fold-over reference the patch it replaces, as a collapse's).
  bool fidelity_flips = true;
  double iso_tolerance = 1e-9;          ///< on-surface tolerance, in cells (see the file comment)
  /// How far from the isosurface the surface between the vertices may get, in local sizes
  /// (IsoField::local_size: for tetrahedra each mesh point's mean tet-edge length, interpolated;
  /// a grid's largest spacing); 0: no bound, and no fidelity flips. A
  /// change is refused if a sample of a triangle it writes (its centroid, its edge middles) is
  /// farther from the isosurface than this and than every sample of the triangles it replaces,
  /// so no change moves the surface's farthest point from the isosurface beyond max(bound, where
  /// it was; samples outside the domain are not counted, and distances are told apart up to twice
  /// the bound). On a grid the distance is where the Newton projection lands, an upper bound
  /// that can be several times the true one, so a bound there refuses more than it must.
  /// Unset: kTetSurfaceDistance on a field of tetrahedra, where vertices the pass moves
  /// across a few coarse tets of a curved surface would otherwise span chords that cut across
  /// it; none on a grid, whose cells are small next to the surface's curvature: there the
  /// measured distances do not change with it, and it costs time and, on anisotropic volumes,
  /// angle (README).
  std::optional<double> surface_distance;
  int threads = 0;                      ///< for the linear passes; 0 = TBB's default
  /// Optional outputs: for each output triangle the input slot it occupies, for each output point
  /// the input point it is (collapses remove points; the rest keep their order).
  std::vector<std::uint32_t>* source_triangle = nullptr;
  std::vector<std::uint32_t>* source_point = nullptr;
  /// Optional output: for each output triangle the unit normal its fold-over bound refers to.
  std::vector<Point3>* reference_normal = nullptr;
  /// Optional fidelity guard: a reference surface (the unsnapped extended-MC surface of the same
  /// volume, in the same world coordinates) and a distance D > 0. The reference is sampled on a
  /// barycentric grid of spacing D/4 per triangle (its vertices included); a proposal is refused
  /// if a sample within D of the triangles it replaces that was within 0.85·D of the surface
  /// before it would end up farther than 0.85·D after it, or one already farther would get
  /// farther still. "The surface" is the triangles the proposal replaces or writes and those
  /// that stay near them: the stars around the change and every triangle outside the round's
  /// region within 2·D (no change of the round touches those). Every point of the reference lies
  /// within D/(4√3) < 0.15·D of a sample, so where the reference is within 0.85·D of the input
  /// surface at the samples, it stays within D everywhere; where it was already farther
  /// (`GridMeshOptions::keep_components` guarantees D = one grid unit, and can come close), the
  /// samples get no farther. A thin piece the input keeps is not collapsed away, and its
  /// triangles may stay below the target (counted in reference_refusals).
  const SurfaceMesh* reference = nullptr;
  double reference_distance = 0;
};

struct ImproveStats {
  double min_angle_before_deg = 0, max_angle_before_deg = 0;
  double min_angle_after_deg = 0, max_angle_after_deg = 0;
  std::uint64_t below20_before = 0, below30_before = 0;  ///< triangles with smallest angle < 20°, < 30°
  std::uint64_t below20_after = 0, below30_after = 0;
  std::uint64_t flips = 0, relocations = 0, collapses = 0;
  std::uint64_t fidelity_flips = 0;       ///< flips that brought the surface nearer the isosurface (surface_distance)
  std::uint64_t active_vertices = 0;      ///< vertices the pass was allowed to touch
  std::uint64_t fixed_vertices = 0;       ///< of those, fixed (copies, boundary, non-manifold)
  std::uint64_t rounds = 0, sweeps = 0;
  std::uint64_t remaining_below_target = 0;  ///< triangles still below target_angle_deg
  std::uint64_t reference_refusals = 0;   ///< proposals refused by the fidelity guard (ImproveOptions::reference)
  std::uint64_t surface_refusals = 0;     ///< proposals refused by ImproveOptions::surface_distance
  double improve_s = 0;                   ///< wall time of the whole pass, of which:
  double figures_s = 0, region_s = 0, work_s = 0, write_s = 0;  ///< angle passes, region, sweeps, write-back
};

/// The improved surface (see the file comment). `in` must be consistently oriented where it is to
/// be improved; its vertices must lie on `field`'s isosurface (true of the mesher's output for
/// the field of the same volume and isovalue). Throws std::invalid_argument for an index out of
/// range or a bad option.
[[nodiscard]] SurfaceMesh improve_mesh(const SurfaceMesh& in, const IsoField& field, const ImproveOptions& options = {},
                                       ImproveStats* stats = nullptr);
/// The same, reusing `in`'s arrays (no copy of the untouched part of the surface).
[[nodiscard]] SurfaceMesh improve_mesh(SurfaceMesh&& in, const IsoField& field, const ImproveOptions& options = {},
                                       ImproveStats* stats = nullptr);

}  // namespace snapmc::mesher
