// METRO-style directed distance: samples on `from`, closest points on `to` with CGAL's AABB tree.
#include <snapmc/quality/distance.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

namespace snapmc::quality {
namespace {

using K = CGAL::Simple_cartesian<double>;
using KPoint = K::Point_3;
using KTriangle = K::Triangle_3;
using TriIt = std::vector<KTriangle>::const_iterator;
using Primitive = CGAL::AABB_triangle_primitive<K, TriIt>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, Primitive>>;

struct Acc {
  double max_d2 = -1;
  Point3 where{};
  double sum = 0, sum2 = 0;
  std::uint64_t n = 0;
  void join(const Acc& o) {
    if (o.max_d2 > max_d2) {
      max_d2 = o.max_d2;
      where = o.where;
    }
    sum += o.sum;
    sum2 += o.sum2;
    n += o.n;
  }
};

double area_of(const Point3& a, const Point3& b, const Point3& c) {
  const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  const double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  const double x = u[1] * v[2] - u[2] * v[1], y = u[2] * v[0] - u[0] * v[2], z = u[0] * v[1] - u[1] * v[0];
  return 0.5 * std::sqrt(x * x + y * y + z * z);
}

void check_indices(const SurfaceMesh& m, const char* which) {
  for (std::size_t t = 0; t < m.triangles.size(); ++t)
    for (auto v : m.triangles[t])
      if (v >= m.points.size())
        throw std::invalid_argument(std::string("directed_distance: ") + which + " mesh triangle " +
                                    std::to_string(t) + " uses vertex " + std::to_string(v) + " of " +
                                    std::to_string(m.points.size()));
}

}  // namespace

DistanceStats directed_distance(const SurfaceMesh& from, const SurfaceMesh& to, const DistanceOptions& options) {
  if (!(options.length_unit > 0) || !std::isfinite(options.length_unit))
    throw std::invalid_argument("directed_distance: length_unit must be a positive number");
  if (!(options.samples_per_triangle >= 0) || !std::isfinite(options.samples_per_triangle))
    throw std::invalid_argument("directed_distance: samples_per_triangle must be >= 0");
  check_indices(from, "from");
  check_indices(to, "to");

  std::vector<KTriangle> tris;
  tris.reserve(to.triangles.size());
  for (const auto& t : to.triangles) {
    const Point3& a = to.points[t[0]];
    const Point3& b = to.points[t[1]];
    const Point3& c = to.points[t[2]];
    KTriangle kt(KPoint(a[0], a[1], a[2]), KPoint(b[0], b[1], b[2]), KPoint(c[0], c[1], c[2]));
    if (!kt.is_degenerate()) tris.push_back(kt);  // a zero-area triangle is covered by its neighbours' edges
  }
  if (tris.empty()) throw std::invalid_argument("directed_distance: the target mesh has no non-degenerate triangle");
  Tree tree(tris.begin(), tris.end());
  tree.build();
  tree.accelerate_distance_queries();

  // Face-sample budget per triangle by cumulative rounding of the area fraction.
  const std::size_t nt = from.triangles.size();
  std::vector<double> cum(nt + 1, 0.0);
  for (std::size_t t = 0; t < nt; ++t) {
    const auto& tri = from.triangles[t];
    cum[t + 1] = cum[t] + area_of(from.points[tri[0]], from.points[tri[1]], from.points[tri[2]]);
  }
  const double total_area = cum[nt];
  const std::uint64_t budget =
      options.samples > 0 ? options.samples
                          : static_cast<std::uint64_t>(std::llround(options.samples_per_triangle * static_cast<double>(nt)));
  auto first_sample = [&](std::size_t t) -> std::uint64_t {
    if (total_area <= 0) return 0;
    return static_cast<std::uint64_t>(std::floor(static_cast<double>(budget) * (cum[t] / total_area) + 0.5));
  };
  // Spacing of the face samples, used for the edge samples too.
  const double spacing = budget > 0 && total_area > 0 ? std::sqrt(2.0 * total_area / static_cast<double>(budget))
                                                      : std::numeric_limits<double>::infinity();

  // Each vertex and each undirected edge is sampled once: a vertex by the first corner that uses
  // it, an edge by a triangle using it upwards (lower to higher index), or downwards when no
  // triangle uses it upwards.
  std::vector<std::uint32_t> owner(from.points.size(), std::numeric_limits<std::uint32_t>::max());
  for (std::size_t t = nt; t-- > 0;)
    for (int j = 2; j >= 0; --j) owner[from.triangles[t][j]] = static_cast<std::uint32_t>(3 * t + j);
  std::vector<std::uint64_t> up;
  up.reserve(3 * nt / 2 + 1);
  for (const auto& tri : from.triangles)
    for (int j = 0; j < 3; ++j) {
      const std::uint32_t a = tri[j], b = tri[(j + 1) % 3];
      if (a < b) up.push_back((std::uint64_t{a} << 32) | b);
    }
  std::sort(up.begin(), up.end());
  auto samples_edge = [&](std::uint32_t a, std::uint32_t b) {
    if (a < b) return true;
    if (a == b) return false;
    return !std::binary_search(up.begin(), up.end(), (std::uint64_t{b} << 32) | a);
  };
  auto edge_count = [&](const Point3& p, const Point3& q) -> int {
    if (!std::isfinite(spacing)) return 0;
    const double len = std::sqrt((q[0] - p[0]) * (q[0] - p[0]) + (q[1] - p[1]) * (q[1] - p[1]) +
                                 (q[2] - p[2]) * (q[2] - p[2]));
    return static_cast<int>(std::min(std::floor(len / spacing), 1000.0));
  };

  // R2 low-discrepancy sequence (plastic number), folded into the triangle.
  constexpr double g = 1.32471795724474602596;
  constexpr double a1 = 1.0 / g, a2 = 1.0 / (g * g);

  Acc acc = tbb::parallel_deterministic_reduce(
      tbb::blocked_range<std::size_t>(0, nt, 256), Acc{},
      [&](const tbb::blocked_range<std::size_t>& r, Acc local) {
        for (std::size_t t = r.begin(); t != r.end(); ++t) {
          const auto& tri = from.triangles[t];
          const Point3& A = from.points[tri[0]];
          const Point3& B = from.points[tri[1]];
          const Point3& C = from.points[tri[2]];
          std::optional<Tree::Point_and_primitive_id> hint;
          auto query = [&](const Point3& p) {
            const KPoint kp(p[0], p[1], p[2]);
            // Consecutive samples are close together: the last closest point is a good hint.
            auto best = hint ? tree.closest_point_and_primitive(kp, *hint) : tree.closest_point_and_primitive(kp);
            hint = best;
            return CGAL::squared_distance(kp, best.first);
          };
          auto record_max = [&](const Point3& p, double d2) {
            if (d2 > local.max_d2) {
              local.max_d2 = d2;
              local.where = p;
            }
          };
          const Point3* corners[3] = {&A, &B, &C};
          for (int j = 0; j < 3; ++j)
            if (owner[tri[j]] == 3 * t + j) record_max(*corners[j], query(*corners[j]));
          for (int e = 0; e < 3; ++e) {
            if (!samples_edge(tri[e], tri[(e + 1) % 3])) continue;
            const Point3& p = *corners[e];
            const Point3& q = *corners[(e + 1) % 3];
            const int n = edge_count(p, q);
            for (int i = 1; i <= n; ++i) {
              const double s = static_cast<double>(i) / (n + 1);
              const Point3 x{p[0] + s * (q[0] - p[0]), p[1] + s * (q[1] - p[1]), p[2] + s * (q[2] - p[2])};
              record_max(x, query(x));
            }
          }
          // face samples
          const std::uint64_t s0 = first_sample(t), s1 = first_sample(t + 1);
          for (std::uint64_t s = s0; s < s1; ++s) {
            const double k = static_cast<double>(s - s0 + 1);
            double u = std::fmod(0.5 + k * a1, 1.0), v = std::fmod(0.5 + k * a2, 1.0);
            if (u + v > 1.0) {
              u = 1.0 - u;
              v = 1.0 - v;
            }
            const double w = 1.0 - u - v;
            const Point3 x{w * A[0] + u * B[0] + v * C[0], w * A[1] + u * B[1] + v * C[1],
                           w * A[2] + u * B[2] + v * C[2]};
            const double d2 = query(x);
            record_max(x, d2);
            const double d = std::sqrt(d2);
            local.sum += d;
            local.sum2 += d2;
            ++local.n;
          }
        }
        return local;
      },
      [](Acc x, const Acc& y) {
        x.join(y);
        return x;
      });

  // Points not used by any triangle are not on the surface: they are not sampled.
  std::uint64_t edge_and_vertex = 0;
  for (std::size_t t = 0; t < nt; ++t) {
    const auto& tri = from.triangles[t];
    for (int j = 0; j < 3; ++j) {
      if (owner[tri[j]] == 3 * t + j) ++edge_and_vertex;
      if (samples_edge(tri[j], tri[(j + 1) % 3]))
        edge_and_vertex += static_cast<std::uint64_t>(edge_count(from.points[tri[j]], from.points[tri[(j + 1) % 3]]));
    }
  }

  DistanceStats st;
  const double L = options.length_unit;
  st.face_samples = acc.n;
  st.total_samples = acc.n + edge_and_vertex;
  st.hausdorff = acc.max_d2 >= 0 ? std::sqrt(acc.max_d2) / L : 0.0;
  st.farthest_point = acc.where;
  if (acc.n > 0) {
    st.mean = acc.sum / static_cast<double>(acc.n) / L;
    st.rms = std::sqrt(acc.sum2 / static_cast<double>(acc.n)) / L;
  }
  return st;
}

}  // namespace snapmc::quality
