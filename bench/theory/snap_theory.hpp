#pragma once
/// \file snap_theory.hpp
/// Exhaustive search for the worst SnapMC triangles on a unit grid (Raman & Wenger 2008, §6-§7,
/// Table 1), shared by bench_theory and tests/theory.
///
/// Model (unit cube, isovalue 0, snap parameter γ in (0, 0.5]). A cube's table entry is chosen by
/// the SNAPPED labels. Each iso-vertex of a triangle of that entry is one of these "primitives":
///  - Edge(a,b): a bipolar edge of the entry. Both endpoints are strict, hence unsnapped, hence
///    their original labels are the entry's and the original crossing is at distance >= γ from
///    both: t in [γ, 1-γ] measured from a.
///  - Fixed(v): a '=' vertex whose ORIGINAL value is the isovalue; it stays on its grid vertex.
///  - Snap(v,d): a '=' vertex that was snapped (original sign σ_v = ±): it moves back to its
///    nearest original crossing, on the grid edge from v in axis direction d (3 directions into
///    the cube, 3 out of it), at distance s in (0, γ) from v. The search samples s in
///    [ε, γ-ε], so the reported extremes are infima/suprema (approached as s -> γ or s -> 0).
///
/// Discrete feasibility rules (which combinations of options some original field can produce):
///  R1 A crossing exists only on an ORIGINALLY strictly bipolar edge (the mesher snaps only on
///     strict '+' to strict '-' edges). So Snap(v,d) into the cube towards w needs σ_w = -σ_v:
///     w strict in the entry with the opposite label (strict entry labels are original labels),
///     or w '=' in the entry and itself snapped with the opposite sign. w '=' in the entry is NOT
///     excluded by itself: a snapped w keeps its original sign, so the edge v-w is bipolar.
///  R2 Snap(v,d) towards w is impossible when w is Fixed (w's original value is the isovalue, so
///     the edge v-w is not bipolar) — the only case where "the other end is '='" forbids it.
///  R3 Snap(v -> w) and Snap(w -> v) together are impossible: an edge has one crossing, and it
///     cannot be closer than γ <= 0.5 to both ends.
///  R4 Signs must be consistent: all snapped vertices that point at the same '=' vertex w have the
///     same sign (-σ_w).
///  R5 Snap(v,d) out of the cube is always possible (the neighbour outside is free).
/// '=' vertices of the entry outside the triangle are given original value = isovalue (which
/// creates no bipolar edge, so it constrains nothing) unless a snap points at them; then they get
/// the sign needed and are snapped through a crossing outside the cube at a vanishing distance
/// (which constrains nothing on their side either). Both choices are the most permissive ones.
///
/// Continuous feasibility (rule R6). The crossings not used by the triangle still exist and must
/// obey: an unsnapped strict vertex has every crossing at distance >= γ; a snapped vertex's chosen
/// crossing is its nearest (ties excluded: distance of the others > s). With m_v = log|f_v| a
/// crossing on edge (a,b) lies at distance sigmoid(m_a - m_b) from a, so all conditions are
/// difference constraints on m; used edges fix m_a - m_b = logit(t or s). The system is feasible
/// iff its constraint graph has no negative cycle (Bellman-Ford). This matters only around cycles
/// of bipolar edges (faces with alternating signs), and it does eliminate systems: e.g. the
/// paper's §7 b) (v0, v1, v3 of face z=0 snapped, v1 -> v0 and v3 -> v1, so σ0 = σ3 = -σ1) is
/// infeasible for every s < γ when v2 has the sign -σ0 (the face alternates), feasible when v2
/// has the sign σ0. The snap range is [ε, γ-ε] (ε=1e-9): the true range is open, and a system
/// feasible only at s = γ must not count. (In the event no extreme of Table 1 changes: the box
/// relaxation with R1-R5 only gives the same values, which also makes the bounds robust to the
/// details of R6.)
///
/// An original field is built explicitly from a feasible system by `realize`, and the bench meshes
/// it with the real grid mesher to confirm every reported extreme.

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include <snapmc/core/surface_mesh.hpp>
#include <snapmc/core/volume.hpp>
#include <snapmc/core/iso_table.hpp>

namespace snapmc::theory {

/// One iso-vertex's set of possible positions. Cube vertex v is at (v&1, v>>1&1, v>>2&1).
struct Prim {
  enum Kind : int { Fixed = 0, Edge = 1, Snap = 2 };
  Kind kind = Fixed;
  int v = 0;  ///< Fixed/Snap: the cube vertex; Edge: the lower endpoint
  int w = 0;  ///< Edge: the upper endpoint; Snap: direction axis*2 + (1 if +axis else 0)
  friend bool operator==(const Prim&, const Prim&) = default;
};

/// Position of `p` at parameter `u` (Edge: t from v towards w; Snap: s along its direction).
[[nodiscard]] Point3 prim_point(const Prim& p, double u);
/// Parameter range of `p` for snap parameter `gamma` (closure). Fixed: [0,0].
[[nodiscard]] std::array<double, 2> prim_range(const Prim& p, double gamma);
/// True when the primitive has a free parameter.
[[nodiscard]] inline bool prim_has_param(const Prim& p) { return p.kind != Prim::Fixed; }
[[nodiscard]] std::string prim_name(const Prim& p);

/// A triangle configuration with its constraint system, in a canonical frame of the cube
/// symmetry group: three primitives, the ORIGINAL sign of every cube vertex (-1, 0 = isovalue,
/// +1), which vertices are snapped, and the (snapped) table entry it comes from.
struct Witness {
  std::array<Prim, 3> prims;  ///< in the table's own frame (the table is not symmetric)
  std::size_t entry = 0;
  int triangle = 0;           ///< index in the entry
  std::array<int, 8> orig{};
  int snapped = 0;
  int sym = 0;                ///< symmetry mapping this frame to the canonical one
};

struct Config {
  std::array<Prim, 3> prims;
  std::size_t entry = 0;      ///< snapped labels (in this frame)
  std::array<int, 8> orig{};  ///< original sign per cube vertex
  int snapped = 0;            ///< bit v: vertex v snapped (triangle Snap prims and targets of snaps)
  int geometry = 0;           ///< index of the geometric class (prims up to symmetry)
  int multiplicity = 1;       ///< number of (entry, triangle, options) tuples in this class
  Witness witness;            ///< the first tuple found, untransformed
};

/// Parameters of `c.witness.prims` giving the same triangle as `params` do for `c.prims`.
[[nodiscard]] std::array<double, 3> witness_params(const Config& c, const std::array<double, 3>& params);

/// Labels of an entry as a string of '-', '=', '+' (vertex 0 first).
[[nodiscard]] std::string entry_string(std::size_t entry);

struct EnumerationStats {
  std::size_t triangles = 0;     ///< table triangles visited
  std::size_t combinations = 0;  ///< option combinations tried
  std::size_t feasible = 0;      ///< feasible combinations
  std::size_t rejected[4] = {};  ///< by rule R1, R2, R3, R4
  std::size_t geometries = 0;    ///< distinct triangle geometries (prims up to symmetry)
};

/// All discretely feasible (R1-R5) triangle configurations of the ternary cube table, one per
/// class of (prims, original signs, snapped set) under the cube's 48 symmetries.
[[nodiscard]] std::vector<Config> enumerate_configs(const tablegen::IsoTable& table, EnumerationStats* stats = nullptr);

struct Figures {
  double min_edge = 0, area = 0, min_angle = 0, max_angle = 0;  ///< angles in degrees
};
[[nodiscard]] Figures triangle_figures(const Point3& a, const Point3& b, const Point3& c);

enum class Metric : int { MinEdge = 0, MinArea = 1, MinAngle = 2, MaxAngle = 3 };
[[nodiscard]] const char* metric_name(Metric m);

struct Extreme {
  double value = 0;
  std::size_t config = 0;  ///< index into the config list
  std::array<double, 3> params{};
  std::array<Point3, 3> points{};
};

struct SearchOptions {
  int samples = 17;     ///< samples per parameter (endpoints and midpoint included when odd)
  bool continuous = true;  ///< apply rule R6 (false: the box relaxation, rules R1-R5 only)
};

/// Extremes of the four metrics over all configs at `gamma` (min of the first three, max of the
/// last): infima/suprema over the feasible parameters. Branch and bound: geometric classes are
/// visited in the order of their box-relaxed optimum (a bound for all their systems), each system
/// is sampled on its feasible grid points and refined by a feasible compass search.
struct SearchStats {
  std::array<std::size_t, 4> classes_visited{};     ///< geometric classes not cut by the bound
  std::array<std::size_t, 4> systems_visited{};     ///< their systems sampled with rule R6
  std::array<std::size_t, 4> systems_infeasible{};  ///< of which no sample was feasible
};
[[nodiscard]] std::array<Extreme, 4> search_bounds(const std::vector<Config>& configs, double gamma,
                                                   const SearchOptions& opt = {}, SearchStats* stats = nullptr);

/// Rule R6: does an original field exist for `c` with these parameters?
[[nodiscard]] bool feasible(const Config& c, const std::array<double, 3>& params, double gamma);

/// Metric value of a config at given parameters.
[[nodiscard]] double metric_value(const Config& c, const std::array<double, 3>& params, Metric m);

/// A concrete scalar field on a 4x4x4 grid (unit spacing, the cube is (1..2)^3, isovalue 0)
/// whose SnapMC mesh at `gamma` contains the triangle of `c` at `params` — built in the
/// witness's frame, where the table really has that triangle (Snap parameters must
/// lie in (0, gamma), Edge parameters in [gamma, 1-gamma]; pass them slightly inside).
/// `expected` receives the triangle's world positions. Returns false if the difference
/// constraints (with small safety margins) have no solution.
[[nodiscard]] bool realize(const Config& c, const std::array<double, 3>& params, double gamma, Volume& out,
                           std::array<Point3, 3>& expected);

}  // namespace snapmc::theory
