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

/// The target surface: its non-degenerate triangles in an AABB tree for closest-point queries.
struct Target {
  std::vector<KTriangle> tris;
  Tree tree;
  explicit Target(const SurfaceMesh& to) {
    tris.reserve(to.triangles.size());
    for (const auto& t : to.triangles) {
      const Point3& a = to.points[t[0]];
      const Point3& b = to.points[t[1]];
      const Point3& c = to.points[t[2]];
      KTriangle kt(KPoint(a[0], a[1], a[2]), KPoint(b[0], b[1], b[2]), KPoint(c[0], c[1], c[2]));
      if (!kt.is_degenerate()) tris.push_back(kt);  // a zero-area triangle is covered by its neighbours' edges
    }
    if (tris.empty()) throw std::invalid_argument("directed_distance: the target mesh has no non-degenerate triangle");
    tree.insert(tris.begin(), tris.end());
    tree.build();
    tree.accelerate_distance_queries();
  }
};

/// Where the samples on the source surface go: face samples by cumulative rounding of each
/// triangle's area fraction of the budget; each vertex once (by the first corner that uses it);
/// each undirected edge once (by a triangle using it upwards, lower to higher index, or downwards
/// when none does), at the face samples' spacing.
class SamplePlan {
 public:
  SamplePlan(const SurfaceMesh& from, const DistanceOptions& options) : from_(from) {
    const std::size_t nt = from.triangles.size();
    cum_.assign(nt + 1, 0.0);
    for (std::size_t t = 0; t < nt; ++t) {
      const auto& tri = from.triangles[t];
      cum_[t + 1] = cum_[t] + area_of(from.points[tri[0]], from.points[tri[1]], from.points[tri[2]]);
    }
    total_area_ = cum_[nt];
    budget_ = options.samples > 0
                  ? options.samples
                  : static_cast<std::uint64_t>(std::llround(options.samples_per_triangle * static_cast<double>(nt)));
    spacing_ = budget_ > 0 && total_area_ > 0 ? std::sqrt(2.0 * total_area_ / static_cast<double>(budget_))
                                              : std::numeric_limits<double>::infinity();
    owner_.assign(from.points.size(), std::numeric_limits<std::uint32_t>::max());
    for (std::size_t t = nt; t-- > 0;)
      for (int j = 2; j >= 0; --j) owner_[from.triangles[t][j]] = static_cast<std::uint32_t>(3 * t + j);
    up_.reserve(3 * nt / 2 + 1);
    for (const auto& tri : from.triangles)
      for (int j = 0; j < 3; ++j) {
        const std::uint32_t a = tri[j], b = tri[(j + 1) % 3];
        if (a < b) up_.push_back((std::uint64_t{a} << 32) | b);
      }
    std::sort(up_.begin(), up_.end());
  }

  [[nodiscard]] std::uint64_t first_sample(std::size_t t) const {
    if (total_area_ <= 0) return 0;
    return static_cast<std::uint64_t>(std::floor(static_cast<double>(budget_) * (cum_[t] / total_area_) + 0.5));
  }
  [[nodiscard]] bool owns_corner(std::size_t t, int j) const { return owner_[from_.triangles[t][j]] == 3 * t + j; }
  [[nodiscard]] bool samples_edge(std::uint32_t a, std::uint32_t b) const {
    if (a < b) return true;
    if (a == b) return false;
    return !std::binary_search(up_.begin(), up_.end(), (std::uint64_t{b} << 32) | a);
  }
  [[nodiscard]] int edge_count(const Point3& p, const Point3& q) const {
    if (!std::isfinite(spacing_)) return 0;
    const double len = std::sqrt((q[0] - p[0]) * (q[0] - p[0]) + (q[1] - p[1]) * (q[1] - p[1]) +
                                 (q[2] - p[2]) * (q[2] - p[2]));
    return static_cast<int>(std::min(std::floor(len / spacing_), 1000.0));
  }
  /// Vertex and edge samples of the whole source (points used by no triangle are not sampled).
  [[nodiscard]] std::uint64_t vertex_and_edge_samples() const {
    std::uint64_t n = 0;
    for (std::size_t t = 0; t < from_.triangles.size(); ++t) {
      const auto& tri = from_.triangles[t];
      for (int j = 0; j < 3; ++j) {
        if (owns_corner(t, j)) ++n;
        if (samples_edge(tri[j], tri[(j + 1) % 3]))
          n += static_cast<std::uint64_t>(edge_count(from_.points[tri[j]], from_.points[tri[(j + 1) % 3]]));
      }
    }
    return n;
  }

 private:
  const SurfaceMesh& from_;
  std::vector<double> cum_;
  double total_area_ = 0, spacing_ = 0;
  std::uint64_t budget_ = 0;
  std::vector<std::uint32_t> owner_;
  std::vector<std::uint64_t> up_;
};

/// The samples of source triangle t (its owned corners, its owned edges, its face samples on the
/// R2 low-discrepancy sequence folded into the triangle), each measured against the target.
void sample_triangle(const SurfaceMesh& from, const SamplePlan& plan, const Tree& tree, std::size_t t, Acc& acc) {
  const auto& tri = from.triangles[t];
  const Point3* corners[3] = {&from.points[tri[0]], &from.points[tri[1]], &from.points[tri[2]]};
  std::optional<Tree::Point_and_primitive_id> hint;
  const auto query = [&](const Point3& p) {
    const KPoint kp(p[0], p[1], p[2]);
    // Consecutive samples are close together: the last closest point is a good hint.
    auto best = hint ? tree.closest_point_and_primitive(kp, *hint) : tree.closest_point_and_primitive(kp);
    hint = best;
    return CGAL::squared_distance(kp, best.first);
  };
  const auto record_max = [&](const Point3& p, double d2) {
    if (d2 > acc.max_d2) {
      acc.max_d2 = d2;
      acc.where = p;
    }
  };
  for (int j = 0; j < 3; ++j)
    if (plan.owns_corner(t, j)) record_max(*corners[j], query(*corners[j]));
  for (int e = 0; e < 3; ++e) {
    if (!plan.samples_edge(tri[e], tri[(e + 1) % 3])) continue;
    const Point3& p = *corners[e];
    const Point3& q = *corners[(e + 1) % 3];
    const int n = plan.edge_count(p, q);
    for (int i = 1; i <= n; ++i) {
      const double s = static_cast<double>(i) / (n + 1);
      const Point3 x{p[0] + s * (q[0] - p[0]), p[1] + s * (q[1] - p[1]), p[2] + s * (q[2] - p[2])};
      record_max(x, query(x));
    }
  }
  constexpr double g = 1.32471795724474602596;  // the plastic number
  constexpr double a1 = 1.0 / g, a2 = 1.0 / (g * g);
  const Point3 &A = *corners[0], &B = *corners[1], &C = *corners[2];
  const std::uint64_t s0 = plan.first_sample(t), s1 = plan.first_sample(t + 1);
  for (std::uint64_t s = s0; s < s1; ++s) {
    const double k = static_cast<double>(s - s0 + 1);
    double u = std::fmod(0.5 + k * a1, 1.0), v = std::fmod(0.5 + k * a2, 1.0);
    if (u + v > 1.0) {
      u = 1.0 - u;
      v = 1.0 - v;
    }
    const double w = 1.0 - u - v;
    const Point3 x{w * A[0] + u * B[0] + v * C[0], w * A[1] + u * B[1] + v * C[1], w * A[2] + u * B[2] + v * C[2]};
    const double d2 = query(x);
    record_max(x, d2);
    acc.sum += std::sqrt(d2);
    acc.sum2 += d2;
    ++acc.n;
  }
}

}  // namespace

DistanceStats directed_distance(const SurfaceMesh& from, const SurfaceMesh& to, const DistanceOptions& options) {
  if (!(options.length_unit > 0) || !std::isfinite(options.length_unit))
    throw std::invalid_argument("directed_distance: length_unit must be a positive number");
  if (!(options.samples_per_triangle >= 0) || !std::isfinite(options.samples_per_triangle))
    throw std::invalid_argument("directed_distance: samples_per_triangle must be >= 0");
  check_indices(from, "from");
  check_indices(to, "to");
  const Target target(to);
  const SamplePlan plan(from, options);
  const Acc acc = tbb::parallel_deterministic_reduce(
      tbb::blocked_range<std::size_t>(0, from.triangles.size(), 256), Acc{},
      [&](const tbb::blocked_range<std::size_t>& r, Acc local) {
        for (std::size_t t = r.begin(); t != r.end(); ++t) sample_triangle(from, plan, target.tree, t, local);
        return local;
      },
      [](Acc x, const Acc& y) {
        x.join(y);
        return x;
      });

  DistanceStats st;
  const double L = options.length_unit;
  st.face_samples = acc.n;
  st.total_samples = acc.n + plan.vertex_and_edge_samples();
  st.hausdorff = acc.max_d2 >= 0 ? std::sqrt(acc.max_d2) / L : 0.0;
  st.farthest_point = acc.where;
  if (acc.n > 0) {
    st.mean = acc.sum / static_cast<double>(acc.n) / L;
    st.rms = std::sqrt(acc.sum2 / static_cast<double>(acc.n)) / L;
  }
  return st;
}

}  // namespace snapmc::quality
