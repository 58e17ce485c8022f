#pragma once
// Exact orientation predicates for make_manifold (manifold/edge_pairing.cpp). Values are kept as a fixed-size
// list of doubles whose exact sum is the value (error-free transformations: two_diff, two_prod via
// fma); the sign is read from the largest component of the non-overlapping expansion grown from
// that list with two_sum. Fixed-size stack arrays: SnapMC output is full of coplanar
// configurations (snapped vertices on grid planes), so the exact path runs often and must not
// allocate.

#include <array>
#include <cmath>
#include <cstddef>

#include <snapmc/core/surface_mesh.hpp>

namespace snapmc::repair::detail {

template <std::size_t N>
struct Terms {
  std::array<double, N> x{};
  std::size_t n = 0;
  void push(double v) { x[n++] = v; }
};

inline void two_sum(double a, double b, double& x, double& y) {
  x = a + b;
  const double bv = x - a;
  const double av = x - bv;
  y = (a - av) + (b - bv);
}

inline Terms<2> diff(double a, double b) {
  const double x = a - b;
  const double bv = a - x;
  const double av = x + bv;
  const double y = (a - av) + (bv - b);
  Terms<2> r;
  r.push(x);
  r.push(y);
  return r;
}

template <std::size_t A, std::size_t B>
Terms<2 * A * B> mul(const Terms<A>& p, const Terms<B>& q) {
  Terms<2 * A * B> r;
  for (std::size_t i = 0; i < p.n; ++i)
    for (std::size_t j = 0; j < q.n; ++j) {
      const double a = p.x[i], b = q.x[j];
      const double x = a * b;
      r.push(x);
      r.push(std::fma(a, b, -x));
    }
  return r;
}

template <std::size_t A, std::size_t B>
Terms<A + B> sub(const Terms<A>& p, const Terms<B>& q) {
  Terms<A + B> r;
  for (std::size_t i = 0; i < p.n; ++i) r.push(p.x[i]);
  for (std::size_t j = 0; j < q.n; ++j) r.push(-q.x[j]);
  return r;
}

template <std::size_t A, std::size_t B>
Terms<A + B> add(const Terms<A>& p, const Terms<B>& q) {
  Terms<A + B> r;
  for (std::size_t i = 0; i < p.n; ++i) r.push(p.x[i]);
  for (std::size_t j = 0; j < q.n; ++j) r.push(q.x[j]);
  return r;
}

template <std::size_t N>
int sign_of(const Terms<N>& terms) {
  std::array<double, N + 1> h;  // non-overlapping, increasing magnitude
  std::size_t hn = 0;
  for (std::size_t i = 0; i < terms.n; ++i) {
    const double b = terms.x[i];
    if (b == 0) continue;
    double q = b;
    std::size_t n = 0;
    for (std::size_t k = 0; k < hn; ++k) {
      double x, y;
      two_sum(q, h[k], x, y);
      q = x;
      if (y != 0) h[n++] = y;
    }
    hn = n;
    if (q != 0) h[hn++] = q;
  }
  if (hn == 0) return 0;
  return h[hn - 1] > 0 ? 1 : -1;
}

// sign of (v-u) · ((a-u) × (b-u)): > 0 when b is counter-clockwise from a, seen around the axis
// u→v (right-hand rule), by less than half a turn.
inline int orient3d(const Point3& u, const Point3& v, const Point3& a, const Point3& b) {
  const double ex = v[0] - u[0], ey = v[1] - u[1], ez = v[2] - u[2];
  const double ax = a[0] - u[0], ay = a[1] - u[1], az = a[2] - u[2];
  const double bx = b[0] - u[0], by = b[1] - u[1], bz = b[2] - u[2];
  const double cx = ay * bz - az * by, cy = az * bx - ax * bz, cz = ax * by - ay * bx;
  const double det = ex * cx + ey * cy + ez * cz;
  const double perm = std::abs(ex) * (std::abs(ay * bz) + std::abs(az * by)) +
                      std::abs(ey) * (std::abs(az * bx) + std::abs(ax * bz)) +
                      std::abs(ez) * (std::abs(ax * by) + std::abs(ay * bx));
  // A generous bound (Shewchuk's is about 7.8e-16 · perm); beyond it the sign is certain.
  const double bound = 1e-14 * perm;
  if (det > bound) return 1;
  if (det < -bound) return -1;
  if (perm == 0) return 0;
  const auto EX = diff(v[0], u[0]), EY = diff(v[1], u[1]), EZ = diff(v[2], u[2]);
  const auto AX = diff(a[0], u[0]), AY = diff(a[1], u[1]), AZ = diff(a[2], u[2]);
  const auto BX = diff(b[0], u[0]), BY = diff(b[1], u[1]), BZ = diff(b[2], u[2]);
  const auto CX = sub(mul(AY, BZ), mul(AZ, BY));
  const auto CY = sub(mul(AZ, BX), mul(AX, BZ));
  const auto CZ = sub(mul(AX, BY), mul(AY, BX));
  return sign_of(add(add(mul(EX, CX), mul(EY, CY)), mul(EZ, CZ)));
}

// exact sign of the 2-D orientation of (u, v, w) projected on coordinates (i, j)
inline int orient2d(const Point3& u, const Point3& v, const Point3& w, int i, int j) {
  const auto A = diff(v[i], u[i]), B = diff(w[j], u[j]), C = diff(v[j], u[j]), D = diff(w[i], u[i]);
  return sign_of(sub(mul(A, B), mul(C, D)));
}

// a and b are coplanar with the axis u→v (orient3d == 0). Are they on the same side of the axis
// line (same half-plane)? The plane is projected on a coordinate plane where (u,v,a) stays a
// proper triangle: an affine bijection of the plane, so sides are kept.
inline bool same_half_plane(const Point3& u, const Point3& v, const Point3& a, const Point3& b) {
  for (int k = 0; k < 3; ++k) {
    const int i = (k + 1) % 3, j = (k + 2) % 3;
    const int sa = orient2d(u, v, a, i, j);
    if (sa != 0) return orient2d(u, v, b, i, j) * sa >= 0;  // b on the axis: count as same
  }
  return true;  // a on the axis line: degenerate triangle, any answer is as good
}

}  // namespace snapmc::repair::detail
