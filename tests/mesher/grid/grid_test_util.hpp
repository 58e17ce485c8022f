#pragma once
// Shared helpers of the grid mesher tests: tables, random volumes, mesh checks.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <random>
#include <set>
#include <vector>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <snapmc/cells/catalogue.hpp>
#include <snapmc/mesher/grid_mesher.hpp>
#include <snapmc/tablegen/generate.hpp>

namespace gridtest {

using namespace snapmc;

inline const tablegen::IsoTable& ternary_table() {
  static const tablegen::IsoTable t =
      tablegen::generate_table(cells::reference_cell(cells::CellKind::Cube), {tablegen::Labels::Ternary});
  return t;
}
inline const tablegen::IsoTable& binary_table() {
  static const tablegen::IsoTable t =
      tablegen::generate_table(cells::reference_cell(cells::CellKind::Cube), {tablegen::Labels::Binary});
  return t;
}

/// A volume of type T whose values are levels[i] (so ties with a level isovalue are frequent).
template <class T>
Volume random_level_volume(std::mt19937& rng, std::array<std::int64_t, 3> dims, const std::vector<double>& levels) {
  Volume v;
  v.dims = dims;
  std::vector<T> vals(static_cast<std::size_t>(dims[0] * dims[1] * dims[2]));
  std::uniform_int_distribution<std::size_t> d(0, levels.size() - 1);
  for (auto& x : vals) x = static_cast<T>(levels[d(rng)]);
  v.values = std::move(vals);
  return v;
}

/// A smooth random field (sum of a few Gaussians) sampled on a grid with unit spacing, as double.
inline Volume smooth_volume(std::mt19937& rng, std::array<std::int64_t, 3> dims, int blobs = 4) {
  Volume v;
  v.dims = dims;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  struct B { double cx, cy, cz, r, w; };
  std::vector<B> bs;
  for (int i = 0; i < blobs; ++i)
    bs.push_back({u(rng) * static_cast<double>(dims[0] - 1), u(rng) * static_cast<double>(dims[1] - 1),
                  u(rng) * static_cast<double>(dims[2] - 1), 2.0 + 3.0 * u(rng), u(rng) < 0.75 ? 1.0 : -0.6});
  std::vector<double> vals;
  vals.reserve(static_cast<std::size_t>(dims[0] * dims[1] * dims[2]));
  for (std::int64_t k = 0; k < dims[2]; ++k)
    for (std::int64_t j = 0; j < dims[1]; ++j)
      for (std::int64_t i = 0; i < dims[0]; ++i) {
        double f = 0;
        for (const auto& b : bs) {
          const double dx = static_cast<double>(i) - b.cx, dy = static_cast<double>(j) - b.cy, dz = static_cast<double>(k) - b.cz;
          f += b.w * std::exp(-(dx * dx + dy * dy + dz * dz) / (b.r * b.r));
        }
        vals.push_back(f);
      }
  v.values = std::move(vals);
  return v;
}

/// Value at linear index as double.
inline double value_at(const Volume& v, std::int64_t i) {
  return std::visit([&](const auto& a) { return static_cast<double>(a[static_cast<std::size_t>(i)]); }, v.values);
}

/// Exact collinearity of three points (CGAL exact predicates) or repeated ids.
inline std::size_t count_degenerate(const SurfaceMesh& m) {
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  std::size_t n = 0;
  for (const auto& t : m.triangles) {
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
      ++n;
      continue;
    }
    const auto& a = m.points[t[0]];
    const auto& b = m.points[t[1]];
    const auto& c = m.points[t[2]];
    if (CGAL::collinear(K::Point_3(a[0], a[1], a[2]), K::Point_3(b[0], b[1], b[2]), K::Point_3(c[0], c[1], c[2]))) ++n;
  }
  return n;
}

/// Every undirected edge used by exactly two triangles, traversed in opposite directions.
inline bool is_closed_oriented_manifold_edges(const SurfaceMesh& m, std::string* why = nullptr) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> dir;
  for (const auto& t : m.triangles)
    for (int e = 0; e < 3; ++e) ++dir[{t[static_cast<std::size_t>(e)], t[static_cast<std::size_t>((e + 1) % 3)]}];
  for (const auto& [e, c] : dir) {
    const auto it = dir.find({e.second, e.first});
    if (c != 1 || it == dir.end() || it->second != 1) {
      if (why) *why = "edge " + std::to_string(e.first) + "-" + std::to_string(e.second) + " used " + std::to_string(c) + " times";
      return false;
    }
  }
  return true;
}

struct Shape {
  double min_angle = 180, max_angle = 0, min_edge = 1e300;
};
inline Shape shape(const SurfaceMesh& m) {
  Shape s;
  for (const auto& t : m.triangles) {
    std::array<Point3, 3> p{m.points[t[0]], m.points[t[1]], m.points[t[2]]};
    double len[3];
    for (int e = 0; e < 3; ++e) {
      const auto& a = p[static_cast<std::size_t>(e)];
      const auto& b = p[static_cast<std::size_t>((e + 1) % 3)];
      len[e] = std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
      s.min_edge = std::min(s.min_edge, len[e]);
    }
    for (int c = 0; c < 3; ++c) {
      // angle at corner c, opposite edge (c+1)%3
      const double a = len[(c + 1) % 3], b = len[c], d = len[(c + 2) % 3];
      double cs = (b * b + d * d - a * a) / (2 * b * d);
      cs = std::clamp(cs, -1.0, 1.0);
      const double ang = std::acos(cs) * 180.0 / M_PI;
      s.min_angle = std::min(s.min_angle, ang);
      s.max_angle = std::max(s.max_angle, ang);
    }
  }
  return s;
}

inline mesher::GridMeshOptions opts(double iso, const tablegen::IsoTable& t = ternary_table()) {
  mesher::GridMeshOptions o;
  o.isovalue = iso;
  o.table = &t;
  return o;
}

/// A float volume: background `bg` with small noise, and thin structures of value `thin` (every
/// one of whose vertices snaps when |thin - iso| is small against |bg - iso|), planted at random:
/// bars and diagonal tubes one voxel across, plates and ribbons one voxel thick, and dumbbells
/// (two cubes whose centres stay strict) joined by one of them. `bg` < iso < `thin` plants '+'
/// structures; swapping the roles plants thin '-' gaps in a '+' background.
inline Volume planted_volume(std::mt19937& rng, std::array<std::int64_t, 3> dims, double bg, double thin) {
  Volume v;
  v.dims = dims;
  const auto [nx, ny, nz] = dims;
  std::vector<double> f(static_cast<std::size_t>(nx * ny * nz));
  std::uniform_real_distribution<double> u01(0, 1);
  for (auto& x : f) x = bg * (0.8 + 0.4 * u01(rng));
  const auto set = [&](std::int64_t x, std::int64_t y, std::int64_t z, double val) {
    if (x >= 0 && x < nx && y >= 0 && y < ny && z >= 0 && z < nz) f[static_cast<std::size_t>(x + nx * (y + ny * z))] = val;
  };
  const auto pick = [&](std::int64_t hi) { return std::uniform_int_distribution<std::int64_t>(0, std::max<std::int64_t>(hi - 1, 0))(rng); };
  // a segment of planted voxels from p, `len` steps of `step`, `w` wide along `side`
  const auto line = [&](std::array<std::int64_t, 3> p, std::array<std::int64_t, 3> step, std::int64_t len, std::array<std::int64_t, 3> side, std::int64_t w,
                        std::array<std::int64_t, 3> side2, std::int64_t h) {
    for (std::int64_t s = 0; s <= len; ++s)
      for (std::int64_t a = 0; a < w; ++a)
        for (std::int64_t b = 0; b < h; ++b)
          set(p[0] + s * step[0] + a * side[0] + b * side2[0], p[1] + s * step[1] + a * side[1] + b * side2[1],
              p[2] + s * step[2] + a * side[2] + b * side2[2], thin * (0.7 + 0.6 * u01(rng)));
  };
  const int n = 1 + static_cast<int>(pick(4));
  for (int i = 0; i < n; ++i) {
    const int kind = static_cast<int>(pick(6));
    const int ax = static_cast<int>(pick(3)), bx = (ax + 1 + static_cast<int>(pick(2))) % 3, cx = 3 - ax - bx;
    std::array<std::int64_t, 3> e{0, 0, 0}, s1{0, 0, 0}, s2{0, 0, 0};
    e[static_cast<std::size_t>(ax)] = 1;
    s1[static_cast<std::size_t>(bx)] = 1;
    s2[static_cast<std::size_t>(cx)] = 1;
    const std::array<std::int64_t, 3> p{pick(nx), pick(ny), pick(nz)};
    const std::int64_t len = 2 + pick(std::max<std::int64_t>(dims[static_cast<std::size_t>(ax)] - 2, 1));
    if (kind == 0) line(p, e, len, s1, 1, s2, 1);                       // bar
    if (kind == 1) line(p, e, len, s1, 2 + pick(5), s2, 1);             // plate (fin)
    if (kind == 2) line(p, e, len, s1, 2, s2, 1);                       // ribbon
    if (kind == 3) line(p, {1, 1, pick(2)}, len, s1, 1, s2, 1);         // diagonal tube, 26-connected
    if (kind >= 4) {                                                    // dumbbell
      const std::array<std::int64_t, 3> q{p[0] + len * e[0], p[1] + len * e[1], p[2] + len * e[2]};
      for (const auto& c : {p, q})
        for (std::int64_t dz = -1; dz <= 1; ++dz)
          for (std::int64_t dy = -1; dy <= 1; ++dy)
            for (std::int64_t dx = -1; dx <= 1; ++dx) set(c[0] + dx, c[1] + dy, c[2] + dz, dx || dy || dz ? thin : 6 * thin);
      line(p, e, len, s1, kind == 4 ? 1 : 2, s2, 1);
    }
  }
  v.values = std::move(f);
  return v;
}

}  // namespace gridtest
