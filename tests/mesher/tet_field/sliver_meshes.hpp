#pragma once
/// \file sliver_meshes.hpp
/// Sliver-rich random tetrahedral meshes for tests (header-only, no dependency beyond core):
/// the kind of input on which SnapMC surfaces get needle and cap triangles.
///
/// Construction (sliver_mesh):
///  1. a lattice of n³ cubes of side h in a domain: the box, an L (the quarter i, j ≥ n/2 of
///     every layer removed: non-convex) or a hollow box (a central cavity [n/4, 3n/4)³ removed:
///     an inner boundary);
///     With `curved`, every lattice point is then moved along its ray from the box centre c to
///     c + (p − c)·|p − c|∞ / |p − c|₂, which takes the box onto the ball of the same half-side:
///     the outer boundary becomes a faceted sphere (convex, but no two of its faces in one
///     plane, as in a tetgen mesh of a curved part), the hollow box's cavity a faceted ball
///     (a concave boundary), and the L's two inner faces stay planar (a non-convex domain with
///     curved and flat boundary);
///  2. each cube split into the 6 Kuhn (Freudenthal) tetrahedra along its 0→7 diagonal, the same
///     for every cube, so the split is conforming; corners ordered for positive VTK volume
///     ((p1−p0)×(p2−p0)·(p3−p0) > 0);
///  3. interior points (all 8 cubes around them in the domain; boundary points stay on the
///     lattice so the domain is exact) jittered by up to `jitter`·h per coordinate, a jitter
///     undone wherever it would leave a tet with less than a fifth of its volume;
///  4. slivers: a random `sliver_points` share of the interior points, in random order, each
///     pushed toward the opposite face of a random incident tet, as far as its whole star allows
///     with every tet keeping 6V ≥ keep·h³ (a lattice tet has h³; keep log-uniform in
///     [min_keep, max_keep]): the first tet to reach that floor becomes a sliver or cap, whose
///     smallest dihedral angle goes down to ~30°·keep (keep = 3e-3 → ~0.08°); a point whose star
///     already has a tet at the floor is left. All tets stay positive, so the mesh stays a valid
///     triangulation of the same domain.
/// Point fields: "radius" (distance to the box centre; isosurfaces are spheres), "gyroid"
/// (sin x cos y + sin y cos z + sin z cos x at two periods over the box) and "linear"
/// (x + 2y + 3z, reproduced exactly by a linear interpolant). Deterministic for a seed.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <vector>

#include <snapmc/core/surface_mesh.hpp>
#include <snapmc/core/unstructured_grid.hpp>
#include <snapmc/core/vtk_order.hpp>

namespace snapmc::test_meshes {

enum class Domain { Box, LShape, Hollow };

struct SliverOptions {
  int n = 8;        ///< cubes per side (≥ 4)
  double h = 1.0;   ///< cube side
  Domain domain = Domain::Box;
  double jitter = 0.15;        ///< of h, per coordinate
  double sliver_points = 0.3;  ///< share of interior points pushed
  double min_keep = 3e-3, max_keep = 3e-2;  ///< floor of 6V/h³ for the tets a push flattens
  Point3 origin{0, 0, 0};
  bool curved = false;  ///< the box mapped onto a ball (step 1)
  unsigned seed = 1;
};

namespace detail {

inline double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

/// 6 × the signed volume of tet (a, b, c, d).
inline double vol6(const Point3& a, const Point3& b, const Point3& c, const Point3& d) {
  const Point3 u{b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v{c[0] - a[0], c[1] - a[1], c[2] - a[2]},
      w{d[0] - a[0], d[1] - a[1], d[2] - a[2]};
  return u[0] * (v[1] * w[2] - v[2] * w[1]) + u[1] * (v[2] * w[0] - v[0] * w[2]) + u[2] * (v[0] * w[1] - v[1] * w[0]);
}

inline bool cube_in_domain(const SliverOptions& o, int i, int j, int k) {
  const int n = o.n;
  if (i < 0 || j < 0 || k < 0 || i >= n || j >= n || k >= n) return false;
  if (o.domain == Domain::LShape) return !(2 * i >= n && 2 * j >= n);
  if (o.domain == Domain::Hollow) {
    const auto mid = [n](int x) { return 4 * x >= n && 4 * x < 3 * n; };
    return !(mid(i) && mid(j) && mid(k));
  }
  return true;
}

/// Step 1's map of the box onto the ball of the same half-side (identity at the centre).
inline Point3 onto_ball(const SliverOptions& o, const Point3& p) {
  const double half = o.n * o.h / 2;
  const Point3 c{o.origin[0] + half, o.origin[1] + half, o.origin[2] + half};
  const Point3 q{p[0] - c[0], p[1] - c[1], p[2] - c[2]};
  const double inf = std::max({std::abs(q[0]), std::abs(q[1]), std::abs(q[2])});
  const double two = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
  if (!(two > 0)) return p;
  const double s = inf / two;
  return {c[0] + s * q[0], c[1] + s * q[1], c[2] + s * q[2]};
}

struct Tets {
  std::vector<std::array<std::int64_t, 4>> tets;
  std::vector<std::vector<std::int64_t>> of_point;  // point → incident tets
  double v6(const std::vector<Point3>& P, std::int64_t t) const {
    const auto& q = tets[t];
    return vol6(P[q[0]], P[q[1]], P[q[2]], P[q[3]]);
  }
};

/// Lattice points (only those of domain cubes, renumbered), Kuhn tets, and the movable points.
inline Tets lattice(const SliverOptions& o, std::vector<Point3>& P, std::vector<char>& movable) {
  const int n = o.n, m = n + 1;
  std::vector<std::int64_t> id(static_cast<std::size_t>(m) * m * m, -1);
  const auto at = [m](int i, int j, int k) { return i + static_cast<std::size_t>(m) * (j + static_cast<std::size_t>(m) * k); };
  for (int k = 0; k < m; ++k)
    for (int j = 0; j < m; ++j)
      for (int i = 0; i < m; ++i) {
        int cubes = 0;
        for (int c = 0; c < 8; ++c) cubes += cube_in_domain(o, i - 1 + (c & 1), j - 1 + ((c >> 1) & 1), k - 1 + (c >> 2)) ? 1 : 0;
        if (cubes == 0) continue;
        id[at(i, j, k)] = static_cast<std::int64_t>(P.size());
        P.push_back({o.origin[0] + i * o.h, o.origin[1] + j * o.h, o.origin[2] + k * o.h});
        if (o.curved) P.back() = onto_ball(o, P.back());
        movable.push_back(cubes == 8 ? 1 : 0);
      }
  static constexpr std::array<std::array<int, 3>, 6> kPerms = {
      {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}}};
  Tets T;
  T.of_point.resize(P.size());
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        if (!cube_in_domain(o, i, j, k)) continue;
        const auto corner = [&](int bits) { return id[at(i + (bits & 1), j + ((bits >> 1) & 1), k + (bits >> 2))]; };
        for (const auto& p : kPerms) {
          const int b1 = 1 << p[0], b2 = b1 | (1 << p[1]);
          std::array<std::int64_t, 4> t = {corner(0), corner(b1), corner(b2), corner(7)};
          if (vol6(P[t[0]], P[t[1]], P[t[2]], P[t[3]]) < 0) std::swap(t[1], t[2]);
          for (auto v : t) T.of_point[v].push_back(static_cast<std::int64_t>(T.tets.size()));
          T.tets.push_back(t);
        }
      }
  return T;
}

/// Step 3: jitter the movable points, undoing it around tets that lose too much volume.
inline void jitter(const SliverOptions& o, const Tets& T, std::vector<Point3>& P, const std::vector<char>& movable,
                   std::mt19937_64& rng) {
  const std::vector<Point3> L = P;
  for (std::size_t p = 0; p < P.size(); ++p)
    if (movable[p])
      for (auto& c : P[p]) c += (2 * uniform01(rng) - 1) * o.jitter * o.h;
  const double min6 = 0.2 * o.h * o.h * o.h;  // a Kuhn tet has 6V = h³
  for (bool changed = true; changed;) {
    changed = false;
    for (std::size_t t = 0; t < T.tets.size(); ++t)
      if (T.v6(P, static_cast<std::int64_t>(t)) < min6)
        for (auto v : T.tets[t])
          if (P[v] != L[v]) {
            P[v] = L[v];
            changed = true;
          }
  }
}

/// Step 4: push point p toward the face opposite it in tet t0 (see the file comment).
inline void push(const Tets& T, std::vector<Point3>& P, std::int64_t p, std::int64_t t0, double floor6) {
  const auto grad6 = [&](std::int64_t t) {  // ∇ of 6V(t) with respect to p (6V is linear in p)
    const Point3 saved = P[p];
    const double base = T.v6(P, t);
    Point3 g{};
    for (int d = 0; d < 3; ++d) {
      P[p][d] += 1.0;
      g[d] = T.v6(P, t) - base;
      P[p] = saved;
    }
    return g;
  };
  Point3 dir = grad6(t0);
  const double len = std::sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
  for (auto& c : dir) c /= -len;
  double s = 1e300;  // as far as every tet of the star keeps 6V ≥ floor6
  for (auto t : T.of_point[p]) {
    const Point3 g = grad6(t);
    const double rate = g[0] * dir[0] + g[1] * dir[1] + g[2] * dir[2];
    if (rate < 0) s = std::min(s, (T.v6(P, t) - floor6) / -rate);
  }
  if (s <= 0) return;  // a tet of the star is at the floor already (an earlier push)
  for (int d = 0; d < 3; ++d) P[p][d] += s * dir[d];
}

}  // namespace detail

/// The sliver mesh of `o` (see the file comment), tetrahedra only.
inline UnstructuredGrid sliver_mesh(const SliverOptions& o) {
  std::mt19937_64 rng(o.seed);
  UnstructuredGrid g;
  std::vector<char> movable;
  const detail::Tets T = detail::lattice(o, g.points, movable);
  detail::jitter(o, T, g.points, movable, rng);
  std::vector<std::int64_t> order;
  for (std::size_t p = 0; p < movable.size(); ++p)
    if (movable[p]) order.push_back(static_cast<std::int64_t>(p));
  std::shuffle(order.begin(), order.end(), rng);
  order.resize(static_cast<std::size_t>(o.sliver_points * static_cast<double>(order.size())));
  const double lk0 = std::log(o.min_keep), lk1 = std::log(o.max_keep);
  for (auto p : order) {
    const auto& star = T.of_point[p];
    const auto t0 = star[static_cast<std::size_t>(detail::uniform01(rng) * static_cast<double>(star.size()))];
    const double keep = std::exp(lk0 + (lk1 - lk0) * detail::uniform01(rng));
    detail::push(T, g.points, p, t0, keep * o.h * o.h * o.h);
  }
  g.offsets.push_back(0);
  for (const auto& t : T.tets) {
    g.cell_types.push_back(cells::kVtkTetra);
    g.connectivity.insert(g.connectivity.end(), t.begin(), t.end());
    g.offsets.push_back(static_cast<std::int64_t>(g.connectivity.size()));
  }
  const double side = o.n * o.h, w = 2 * 2 * std::numbers::pi / side;
  const Point3 c{o.origin[0] + side / 2, o.origin[1] + side / 2, o.origin[2] + side / 2};
  PointField radius{"radius", 1, {}}, gyroid{"gyroid", 1, {}}, linear{"linear", 1, {}};
  for (const auto& p : g.points) {
    const double x = p[0] - c[0], y = p[1] - c[1], z = p[2] - c[2];
    radius.values.push_back(std::sqrt(x * x + y * y + z * z));
    gyroid.values.push_back(std::sin(w * x) * std::cos(w * y) + std::sin(w * y) * std::cos(w * z) +
                            std::sin(w * z) * std::cos(w * x));
    linear.values.push_back(p[0] + 2 * p[1] + 3 * p[2]);
  }
  g.point_fields = {std::move(radius), std::move(gyroid), std::move(linear)};
  return g;
}

/// Shape figures of a grid's tetrahedra (other cells ignored).
struct TetShape {
  std::size_t tets = 0;
  std::size_t nonpositive = 0;    ///< 6V ≤ 0
  std::size_t slivers = 0;        ///< some dihedral angle < 5°
  double min_dihedral_deg = 180;  ///< over all tets
  double max_dihedral_deg = 0;
  double min_vol6_ratio = 1e300;  ///< min 6V / L³, L the mean edge length (regular: 0.71)
};

inline TetShape tet_shape(const UnstructuredGrid& g) {
  TetShape s;
  for (std::size_t c = 0; c < g.num_cells(); ++c) {
    if (g.cell_types[c] != cells::kVtkTetra) continue;
    std::array<Point3, 4> q;
    for (int k = 0; k < 4; ++k) q[k] = g.points[static_cast<std::size_t>(g.connectivity[g.offsets[c] + k])];
    ++s.tets;
    const double v6 = detail::vol6(q[0], q[1], q[2], q[3]);
    if (!(v6 > 0)) ++s.nonpositive;
    double L = 0;
    for (int a = 0; a < 4; ++a)
      for (int b = a + 1; b < 4; ++b) L += std::hypot(q[a][0] - q[b][0], q[a][1] - q[b][1], q[a][2] - q[b][2]) / 6;
    s.min_vol6_ratio = std::min(s.min_vol6_ratio, v6 / (L * L * L));
    // Inward normal of the face opposite corner k (any scale): the gradient of 6V in q[k].
    std::array<Point3, 4> nrm{};
    for (int k = 0; k < 4; ++k) {
      const auto& a = q[(k + 1) % 4];
      const auto& b = q[(k + 2) % 4];
      const auto& d = q[(k + 3) % 4];
      const Point3 u{b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v{d[0] - a[0], d[1] - a[1], d[2] - a[2]};
      Point3 n{u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
      const Point3 toward{q[k][0] - a[0], q[k][1] - a[1], q[k][2] - a[2]};
      if (n[0] * toward[0] + n[1] * toward[1] + n[2] * toward[2] < 0) n = {-n[0], -n[1], -n[2]};
      nrm[k] = n;
    }
    double tmin = 180;
    for (int k = 0; k < 4; ++k)
      for (int l = k + 1; l < 4; ++l) {
        const auto& a = nrm[k];
        const auto& b = nrm[l];
        const double cs = -(a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) /
                          (std::hypot(a[0], a[1], a[2]) * std::hypot(b[0], b[1], b[2]));
        const double ang = std::acos(std::clamp(cs, -1.0, 1.0)) * 180 / std::numbers::pi;
        tmin = std::min(tmin, ang);
        s.max_dihedral_deg = std::max(s.max_dihedral_deg, ang);
      }
    s.min_dihedral_deg = std::min(s.min_dihedral_deg, tmin);
    if (tmin < 5) ++s.slivers;
  }
  return s;
}

/// Angle figures of a triangle mesh: the smallest angle over triangles of positive area, and how
/// many have zero area (repeated or coincident corners, or collinear).
struct TriangleAngles {
  double min_angle_deg = 180, max_angle_deg = 0;
  std::size_t degenerate = 0, below_10deg = 0;
};

inline TriangleAngles triangle_angles(const SurfaceMesh& m) {
  TriangleAngles r;
  for (const auto& t : m.triangles) {
    const std::array<Point3, 3> q = {m.points[t[0]], m.points[t[1]], m.points[t[2]]};
    std::array<double, 3> len{};
    for (int k = 0; k < 3; ++k) {
      const auto& a = q[(k + 1) % 3];
      const auto& b = q[(k + 2) % 3];
      len[k] = std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);  // opposite corner k
    }
    const Point3 u{q[1][0] - q[0][0], q[1][1] - q[0][1], q[1][2] - q[0][2]},
        v{q[2][0] - q[0][0], q[2][1] - q[0][1], q[2][2] - q[0][2]};
    const double area2 = std::hypot(u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]);
    if (!(area2 > 0)) {
      ++r.degenerate;
      continue;
    }
    double tmin = 180;
    for (int k = 0; k < 3; ++k) {
      const double a = len[k], b = len[(k + 1) % 3], c = len[(k + 2) % 3];
      // angle at corner k from its sine and cosine (stable for needles)
      const double ang = std::atan2(area2, (b * b + c * c - a * a) / 2) * 180 / std::numbers::pi;
      tmin = std::min(tmin, ang);
      r.max_angle_deg = std::max(r.max_angle_deg, ang);
    }
    r.min_angle_deg = std::min(r.min_angle_deg, tmin);
    if (tmin < 10) ++r.below_10deg;
  }
  return r;
}

}  // namespace snapmc::test_meshes
