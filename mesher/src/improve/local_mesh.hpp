#pragma once
// The quality pass's working state: the stars of the active vertices copied out of the input
// (local ids), the proposal an operation makes (Change), and the passes' declarations. Every
// floating-point decision has one owner: shape() the triangle measures, project_to_surface() the
// Newton projection, accept_move() the acceptance of a proposal.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <span>
#include <vector>

#include <snapmc/core/surface_mesh.hpp>
#include <snapmc/mesher/improve.hpp>
#include <snapmc/mesher/iso_field.hpp>

#include "cell_index.hpp"
#include "measure.hpp"
#include "vec.hpp"

namespace snapmc::mesher::improve_detail {

inline constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
using Tri = std::array<std::uint32_t, 3>;

/// kBoundary: a boundary or non-manifold edge, or more than one fan, around it: never removed, and
/// moved only by sliding (kSlides: one open fan, and no other boundary vertex among its copies; it
/// moves in the plane of its two boundary edges, see LocalMesh::slide_normal, and its copies with
/// it). kFixed: never moves (kBoundary without kSlides; or a copy whose group cannot move as a
/// whole, see LocalMesh::twin); a fixed copy may still be removed by a collapse.
enum VertexFlag : std::uint8_t { kActive = 1, kFixed = 2, kMoved = 4, kRemoved = 8, kBoundary = 16, kSlides = 32 };

/// The triangles around each local vertex: one flat buffer, each list with room to grow; a list
/// that outgrows its room moves to a vector of its own (so lists of different vertices can grow
/// from different threads, and runs repeat exactly).
class Stars {
 public:
  /// Lists of the given initial sizes, each with `slack` spare entries.
  void reset(const std::vector<std::uint32_t>& sizes, std::uint32_t slack) {
    begin_.resize(sizes.size());
    size_.assign(sizes.size(), 0);
    cap_.resize(sizes.size());
    own_.assign(sizes.size(), {});
    std::size_t at = 0;
    for (std::size_t v = 0; v < sizes.size(); ++v) {
      begin_[v] = at;
      cap_[v] = sizes[v] + slack;
      at += cap_[v];
    }
    data_.resize(at);
  }
  [[nodiscard]] std::span<const std::uint32_t> operator[](std::uint32_t v) const { return {list(v), size_[v]}; }
  void push(std::uint32_t v, std::uint32_t t) {
    if (size_[v] == cap_[v]) {
      std::vector<std::uint32_t> grown(2 * cap_[v] + 4);
      std::copy_n(list(v), size_[v], grown.begin());
      own_[v] = std::move(grown);
      cap_[v] = static_cast<std::uint32_t>(own_[v].size());
    }
    list(v)[size_[v]++] = t;
  }
  void erase(std::uint32_t v, std::uint32_t t) {  // keeps the order of the others
    std::uint32_t* d = list(v);
    std::uint32_t* e = std::remove(d, d + size_[v], t);
    size_[v] = static_cast<std::uint32_t>(e - d);
  }
  void clear(std::uint32_t v) { size_[v] = 0; }

 private:
  [[nodiscard]] std::uint32_t* list(std::uint32_t v) { return own_[v].empty() ? data_.data() + begin_[v] : own_[v].data(); }
  [[nodiscard]] const std::uint32_t* list(std::uint32_t v) const {
    return own_[v].empty() ? data_.data() + begin_[v] : own_[v].data();
  }
  std::vector<std::uint32_t> data_;
  std::vector<std::size_t> begin_;
  std::vector<std::uint32_t> size_, cap_;
  std::vector<std::vector<std::uint32_t>> own_;  ///< lists that outgrew their room
};

struct LocalMesh {
  // vertices (local ids)
  std::vector<std::uint32_t> global;   ///< local -> input point
  std::vector<Point3> pos;
  std::vector<Point3> pos0;            ///< positions when the region was built
  std::vector<std::uint8_t> flags;
  Stars star;                          ///< local triangles around it (complete and kept up to date iff active)
  std::vector<std::int64_t> cell;      ///< the cell it lies in: its next move stays in it or a neighbour (-1: not movable)
  /// The next local vertex at the same position (a cycle through the copies `repair::make_manifold`
  /// made of one point; itself when alone). Copies move together, to one position, or not at all.
  std::vector<std::uint32_t> twin;
  /// For boundary vertices with one open fan the unit normal of the plane of their two boundary
  /// edges (zero if they are straight): kSlides ones move in it, and any may be removed by a
  /// boundary collapse along it. When the three points share a coordinate (the surface leaving a
  /// box domain through a face) it is that axis, and a slide keeps the coordinate bit for bit.
  std::vector<Point3> slide_normal;
  /// Whether v has a slide plane (see slide_normal).
  [[nodiscard]] bool has_plane(std::uint32_t v) const {
    return slide_normal[v][0] != 0 || slide_normal[v][1] != 0 || slide_normal[v][2] != 0;
  }
  // triangles (local ids)
  std::vector<Tri> tri;
  std::vector<std::uint32_t> slot;     ///< local -> input triangle slot
  std::vector<Point3> ref_normal;      ///< the fold-over reference: the slot's input normal, or a collapse's patch normal
  std::vector<std::uint8_t> alive;
  // Change stamps: apply_change counts its cluster's clock up and stamps every corner of what it
  // rewrote, so a relocation that failed is not searched again until something around the vertex
  // changed.
  std::vector<std::uint32_t> changed_at, failed_at;
};

/// What a proposal is for: kAngle raises the smallest angle of what it changes (the pass's
/// sweeps); kFidelity brings the surface between the vertices nearer the isosurface (its farthest
/// sample, see surface_gap) without taking any angle below min(target, what it replaces had).
enum class Goal : std::uint8_t { kAngle, kFidelity };

/// A proposal: triangles rewritten (same slot), triangles removed, at most one group of
/// coincident vertices moved (to one position) and one vertex removed.
struct Change {
  Goal goal = Goal::kAngle;
  std::vector<std::uint32_t> slots;  ///< local triangles whose corners change (they stay alive)
  std::vector<Tri> tris;             ///< their new corners
  std::vector<std::uint32_t> removed_tris;
  std::vector<std::uint32_t> moved;  ///< local vertices moved to new_pos (a vertex and its twins)
  Point3 new_pos{};
  std::uint32_t removed_vertex = kNone;
  /// Set by a collapse: the first `reference_slots` rewritten triangles' fold-over bound refers to
  /// `reference` (the normal of the patch they replace) instead of their slots' reference
  /// normals, now and from then on.
  std::size_t reference_slots = 0;
  Point3 reference{};
  /// accept_move's cache of the worst cosine before the change (NaN: not computed yet); the
  /// proposals that only move new_pos (relocation candidates) keep it.
  double old_worst = std::numeric_limits<double>::quiet_NaN();
  /// accept_move's cache of the largest surface_gap of the replaced triangles' samples (NaN: not
  /// computed yet), kept like old_worst.
  double old_gap = std::numeric_limits<double>::quiet_NaN();
  [[nodiscard]] bool moves(std::uint32_t v) const { return std::find(moved.begin(), moved.end(), v) != moved.end(); }
  void clear() {
    slots.clear();
    tris.clear();
    removed_tris.clear();
    moved.clear();
    removed_vertex = kNone;
    reference_slots = 0;
    goal = Goal::kAngle;
    old_worst = old_gap = std::numeric_limits<double>::quiet_NaN();
  }
};

inline double cos_deg(double deg) { return std::cos(deg * 3.14159265358979323846 / 180.0); }
inline double deg_of_cos(double c) { return std::acos(std::max(-1.0, std::min(1.0, c))) * 180.0 / 3.14159265358979323846; }

/// The fidelity guard (ImproveOptions::reference; reference.cpp): the reference surface's
/// triangles bucketed by the cell of their centroid, sampled when a proposal is checked; and,
/// per round, the output's triangles the round cannot change (the surround), which may hold a
/// sample whatever the change does.
class ReferenceGuard {
 public:
  using Triangle = std::array<Point3, 3>;
  /// A sample no unchanged triangle around the change holds within max(bound, was): its squared
  /// distance to the replaced triangles (`was`).
  struct Sample {
    Point3 p;
    double was;
  };
  /// A reference triangle near a change that no unchanged triangle around it holds whole, with
  /// its critical samples samples[first, last).
  struct CriticalTriangle {
    std::uint32_t t, first, last;
  };
  /// Scratch of one caller (one cluster). What is critical depends only on what a change
  /// replaces, not on where it moves a vertex: it is kept for the next proposal with the same
  /// triangles, vertices and change clock (a relocation tries many positions).
  struct Scratch {
    std::vector<Triangle> before, after, around;  ///< around: unchanged triangles near the change, local and surround
    std::vector<std::array<Point3, 2>> after_box, around_box;  ///< each triangle's (lo, hi)
    std::array<Point3, 2> before_box{};                        ///< of all of `before`
    std::vector<std::uint32_t> ids;
    std::vector<CriticalTriangle> critical;
    std::vector<Sample> samples;
    std::vector<std::uint32_t> key_slots, key_removed, key_moved;
    std::uint32_t key_clock = 0;
    bool valid = false;
  };
  ReferenceGuard(const SurfaceMesh& reference, double distance);
  /// The surround of a round: the live triangles of `out` (the output as the round starts; read
  /// while the round runs) except the region's slots `region` (ascending). No vertex of these
  /// moves during the round: an active vertex has its whole star in the region. `changed`: the
  /// slots earlier rounds rewrote (re-indexed where they are now); both must outlive the round.
  void set_surround(const SurfaceMesh& out, const std::vector<std::uint32_t>& region,
                    const std::vector<std::uint8_t>& changed);
  /// Whether change `c` keeps the reference as close as ImproveOptions::reference says; `clock`:
  /// the cluster's change clock (Context::clock).
  [[nodiscard]] bool allows(const LocalMesh& m, const Change& c, std::uint32_t clock, Scratch& s) const;

 private:
  const SurfaceMesh& ref_;
  double distance_, bound2_, spacing_;
  CellIndex index_;                       ///< the reference's triangles
  const SurfaceMesh* out_ = nullptr;      ///< the surround's mesh (set_surround)
  CellIndex surround_;                    ///< its triangles as the first round found them
  const std::vector<std::uint8_t>* changed_ = nullptr;  ///< slots earlier rounds rewrote
  std::vector<std::uint32_t> rewritten_;  ///< those outside the region, ...
  CellIndex moved_;                       ///< ... indexed where they are now
  std::vector<std::uint32_t> region_;     ///< the round's region slots
  std::vector<std::uint8_t> in_region_;   ///< per slot
  void find_critical(const LocalMesh& m, const Change& c, Scratch& s) const;
  void add_samples(std::uint32_t t, Scratch& s) const;
  /// Appends to s.around the surround's triangles that may lie within D of a point within D of
  /// the replaced triangles.
  void add_surround(Scratch& s) const;
};

/// Everything the operations on one cluster of the region share (clusters are independent:
/// see improve.cpp).
struct Context {
  const IsoField& field;
  const ImproveOptions& opt;
  LocalMesh& m;
  double cos_target, cos_dihedral, cos_normal;
  double surface_bound;                 ///< ImproveOptions::surface_distance as resolved for the field (0: none)
  Change change;                        ///< scratch, reused
  std::vector<std::int64_t> cells;      ///< scratch for neighbours()
  ImproveStats counts;                  ///< flips / relocations / collapses
  std::uint32_t clock = 1;              ///< the cluster's change clock (LocalMesh::changed_at)
  std::vector<std::uint32_t> touched;   ///< triangles apply_change rewrote (the next sweep's candidates)
  const ReferenceGuard* guard = nullptr;  ///< ImproveOptions::reference, if given
  ReferenceGuard::Scratch guard_scratch;
  /// Refusals by the guard the current search may still take before it gives up (a relocation's
  /// compass search would otherwise try every step size against a piece the guard holds); < 0:
  /// no limit.
  int guard_budget = -1;
};

// geometry.cpp
/// Squared distance from p to the triangle abc (closest point by region, exact for any shape).
[[nodiscard]] double point_triangle_distance2(const Point3& p, const Point3& a, const Point3& b, const Point3& c);
[[nodiscard]] double ring_max_cos(const LocalMesh& m, std::span<const std::uint32_t> tris);
[[nodiscard]] Point3 vertex_normal(const LocalMesh& m, std::uint32_t v);
// project.cpp
/// Newton steps along the gradient until p is on the isosurface; with a plane normal the steps
/// stay in the plane through p (exactly so for a coordinate axis: a vertex sliding in a face).
[[nodiscard]] bool project_to_surface(const IsoField& field, double tolerance, Point3& p, const Point3* plane = nullptr);
/// Whether p lies in the slide plane of kSlides vertex v (bit for bit for an axis plane).
[[nodiscard]] bool in_slide_plane(const LocalMesh& m, std::uint32_t v, const Point3& p);
[[nodiscard]] bool on_surface(const IsoField& field, double tolerance, const Point3& p);
/// How far p is from the isosurface, in IsoField::local_size at p, up to `cap` (farther is
/// `cap`): IsoField::distance_within where the field has it (exact), else the distance to where
/// project_to_surface takes p (an upper bound); 0 (not known to be far) outside the domain or
/// where the projection fails. `hint`: a cell near p, or -1.
[[nodiscard]] double surface_gap(const IsoField& field, double tolerance, const Point3& p, double cap, std::int64_t hint);
/// The farthest from the isosurface of triangle abc's samples, the points the distance of the
/// surface between vertices is judged at: its centroid and its edge middles (its corners lie on
/// the isosurface or are the input's). surface_gap of each, up to `cap`.
[[nodiscard]] double triangle_gap(const IsoField& field, double tolerance, double cap, const Point3& a, const Point3& b,
                                  const Point3& c, std::int64_t hint);
/// Sample distances are told apart up to kGapCap times the bound (ImproveOptions::surface_distance):
/// a sample farther counts as that far (where SnapMC's own surface is already that far off, a
/// change may move it anywhere beyond).
inline constexpr double kGapCap = 2.0;
// accept.cpp
/// Checks every invariant of `c` and returns its figure (lower is better): for Goal::kAngle the
/// cosine of the smallest angle of its new triangles, for Goal::kFidelity their farthest sample
/// from the isosurface; NaN when it must be refused (including: not strictly better than before)
/// or when it does not beat `must_beat` (a caller's best proposal so far: a shortcut only).
[[nodiscard]] double accept_move(Context& ctx, Change& c,
                                 double must_beat = std::numeric_limits<double>::infinity());
void apply_change(Context& ctx, const Change& c);
// topology.cpp: combinatorial questions about the local mesh (exact, no tolerance)
/// The triangles of edge {a,b} (from a's star, which must be complete); true iff exactly two,
/// `first` using it as a->b, `second` as b->a, with their third corners.
[[nodiscard]] bool edge_pair(const LocalMesh& m, std::uint32_t a, std::uint32_t b, std::uint32_t& first,
                             std::uint32_t& second, std::uint32_t& c, std::uint32_t& d);
[[nodiscard]] bool adjacent(const LocalMesh& m, std::uint32_t a, std::uint32_t b);  ///< a's star complete
void neighbours_of(const LocalMesh& m, std::uint32_t v, std::vector<std::uint32_t>& out);  ///< sorted
/// Rotation of triangle t's corners that puts v first.
[[nodiscard]] Tri rotate_to(const Tri& t, std::uint32_t v);
/// The star of v as fans: kClosed one closed consistently oriented fan, kOpen one open fan (then
/// `ends` are its first and last link vertices: the boundary edges are (v, ends[0]) and
/// (ends[1], v)), kOther anything else (several fans, a repeated edge, a degenerate triangle).
enum class Fan { kClosed, kOpen, kOther };
[[nodiscard]] Fan fan_of(const LocalMesh& m, std::uint32_t v, std::uint32_t (&ends)[2]);
// operations
[[nodiscard]] bool try_flip(Context& ctx, std::uint32_t t);
/// The flip of one of t's edges that brings the two triangles' farthest sample from the
/// isosurface nearest (Goal::kFidelity; any dihedral: the flip may follow a fold of the surface
/// the present diagonal cuts across); false if none is accepted.
[[nodiscard]] bool try_fidelity_flip(Context& ctx, std::uint32_t t);

[[nodiscard]] bool try_relocate(Context& ctx, std::uint32_t t);
[[nodiscard]] bool try_collapse(Context& ctx, std::uint32_t t);
// region.cpp: the local mesh around the bad triangles of `in`: their vertices and `rings` rings
// of neighbours are active (stars complete), fixed vertices marked. Dead slots (kNone) are skipped.
[[nodiscard]] LocalMesh build_region(const SurfaceMesh& in, const std::vector<std::uint32_t>& bad, int rings);
/// kSlides (and no longer kFixed) for each active boundary vertex with one open fan whose two
/// boundary edges span a plane in the input (`input(v)`: v's input position), which becomes its
/// slide plane (LocalMesh::slide_normal), unless an earlier round gave it one (`earlier(v)`); a
/// group of copies slides if all its boundary vertices slide in one plane.
void allow_slides(LocalMesh& m, const std::function<const Point3&(std::uint32_t)>& input,
                  const std::function<const Point3*(std::uint32_t)>& earlier);
// clusters.cpp
/// The region's bad triangles `work` (slot order) split by cluster: the classes of active vertices
/// joined by a triangle or by being copies of one point. An operation on one cluster reads and
/// writes nothing another one writes (every triangle it changes has an active corner, and all of
/// a triangle's active corners are in one cluster; inactive vertices never move and their stars
/// are not kept), so clusters can run in parallel with the same result as in any order. Lists in
/// the order of their first triangle.
[[nodiscard]] std::vector<std::vector<std::uint32_t>> split_by_cluster(const LocalMesh& m,
                                                                      const std::vector<std::uint32_t>& work);
// figures.cpp: angle figures of a whole mesh (parallel)
struct AngleFigures {
  double max_cos_min = -1, min_cos_max = 1;  ///< smallest angle's cosine (max), largest's (min)
  std::uint64_t below20 = 0, below30 = 0, below_target = 0;
};
/// The figures of each block of kFigureBlock consecutive slots, so the output's can be had by
/// measuring again only the blocks the pass changed.
inline constexpr std::size_t kFigureBlock = 32;
using BlockFigures = std::vector<AngleFigures>;
/// The input's figures; appends the triangles below the target to `bad` (in slot order) and keeps
/// each block's figures for output_figures. Throws std::invalid_argument for an index out of
/// range.
AngleFigures input_figures(const SurfaceMesh& mesh, double cos_target, std::vector<std::uint32_t>& bad,
                           BlockFigures& blocks);
/// The figures after the pass, before dead slots (kNone corners) are dropped: the blocks holding
/// a slot marked `changed` measured again, the others read from `blocks`.
AngleFigures output_figures(const SurfaceMesh& mesh, double cos_target, const BlockFigures& blocks,
                            const std::vector<std::uint8_t>& changed);

}  // namespace snapmc::mesher::improve_detail
