#pragma once
// Hand-built meshes with known answers, shared by the quality and manifold tests.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <vector>

#include <snapmc/core/surface_mesh.hpp>

namespace snapmc::testmesh {

using Tri = std::array<std::uint32_t, 3>;

// Orients every triangle of a convex closed surface outward (normal away from `centre`).
inline void orient_outward(SurfaceMesh& m, const Point3& centre) {
  for (auto& t : m.triangles) {
    const Point3& a = m.points[t[0]];
    const Point3& b = m.points[t[1]];
    const Point3& c = m.points[t[2]];
    const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
    const double d = n[0] * (a[0] - centre[0]) + n[1] * (a[1] - centre[1]) + n[2] * (a[2] - centre[2]);
    if (d < 0) std::swap(t[1], t[2]);
  }
}

// Appends `part` to `m`, merging points with exactly equal coordinates (this is how snapping
// glues sheets: the same grid vertex).
class Builder {
 public:
  std::uint32_t point(const Point3& p) {
    auto [it, inserted] = index_.emplace(p, static_cast<std::uint32_t>(mesh.points.size()));
    if (inserted) mesh.points.push_back(p);
    return it->second;
  }
  void add(const SurfaceMesh& part) {
    for (const auto& t : part.triangles)
      mesh.triangles.push_back({point(part.points[t[0]]), point(part.points[t[1]]), point(part.points[t[2]])});
  }
  SurfaceMesh mesh;

 private:
  std::map<Point3, std::uint32_t> index_;
};

// Axis-aligned box [lo, lo+size]^3, 12 triangles, outward. Every face is split along the
// diagonal through its lexicographically smallest corner, so two boxes sharing a face produce the
// same two triangles (opposite orientations), as snapping does.
inline SurfaceMesh cube(const Point3& lo = {0, 0, 0}, double size = 1.0) {
  SurfaceMesh m;
  for (int i = 0; i < 8; ++i)
    m.points.push_back({lo[0] + size * (i & 1), lo[1] + size * ((i >> 1) & 1), lo[2] + size * ((i >> 2) & 1)});
  // faces as cyclic quads (corner 0 is the smallest of the quad)
  const int quads[6][4] = {{0, 2, 6, 4}, {1, 3, 7, 5}, {0, 1, 5, 4}, {2, 3, 7, 6}, {0, 1, 3, 2}, {4, 5, 7, 6}};
  for (const auto& q : quads) {
    m.triangles.push_back({std::uint32_t(q[0]), std::uint32_t(q[1]), std::uint32_t(q[2])});
    m.triangles.push_back({std::uint32_t(q[0]), std::uint32_t(q[2]), std::uint32_t(q[3])});
  }
  orient_outward(m, {lo[0] + size / 2, lo[1] + size / 2, lo[2] + size / 2});
  return m;
}

inline SurfaceMesh tetrahedron(const Point3& a, const Point3& b, const Point3& c, const Point3& d) {
  SurfaceMesh m;
  m.points = {a, b, c, d};
  m.triangles = {{0, 1, 2}, {0, 1, 3}, {0, 2, 3}, {1, 2, 3}};
  orient_outward(m, {(a[0] + b[0] + c[0] + d[0]) / 4, (a[1] + b[1] + c[1] + d[1]) / 4, (a[2] + b[2] + c[2] + d[2]) / 4});
  return m;
}

// Open unit square in z=0, two triangles, normal +z.
inline SurfaceMesh square() {
  SurfaceMesh m;
  m.points = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

// Regular grid of the rectangle [0,w]x[0,h] at height z, n x n cells, normal +z.
inline SurfaceMesh plane(double w, double h, double z, int n) {
  SurfaceMesh m;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) m.points.push_back({w * i / n, h * j / n, z});
  auto id = [n](int i, int j) { return std::uint32_t(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      m.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return m;
}

// Icosphere of radius r: an icosahedron subdivided `levels` times, vertices on the sphere.
inline SurfaceMesh sphere(double r, int levels) {
  const double g = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Point3> p = {{-1, g, 0}, {1, g, 0}, {-1, -g, 0}, {1, -g, 0}, {0, -1, g}, {0, 1, g},
                           {0, -1, -g}, {0, 1, -g}, {g, 0, -1}, {g, 0, 1}, {-g, 0, -1}, {-g, 0, 1}};
  std::vector<Tri> t = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                        {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                        {3, 8, 9},  {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  auto unit = [](Point3 a) {
    const double l = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    return Point3{a[0] / l, a[1] / l, a[2] / l};
  };
  for (auto& q : p) q = unit(q);
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> mid;
    auto midpoint = [&](std::uint32_t a, std::uint32_t b) {
      auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      p.push_back(unit({(p[a][0] + p[b][0]) / 2, (p[a][1] + p[b][1]) / 2, (p[a][2] + p[b][2]) / 2}));
      const auto id = std::uint32_t(p.size() - 1);
      mid.emplace(key, id);
      return id;
    };
    std::vector<Tri> nt;
    for (const auto& f : t) {
      const auto a = midpoint(f[0], f[1]), b = midpoint(f[1], f[2]), c = midpoint(f[2], f[0]);
      nt.push_back({f[0], a, c});
      nt.push_back({f[1], b, a});
      nt.push_back({f[2], c, b});
      nt.push_back({a, b, c});
    }
    t.swap(nt);
  }
  SurfaceMesh m;
  for (auto& q : p) m.points.push_back({r * q[0], r * q[1], r * q[2]});
  m.triangles = t;
  orient_outward(m, {0, 0, 0});
  return m;
}

}  // namespace snapmc::testmesh
