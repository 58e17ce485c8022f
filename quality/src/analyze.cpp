// Mesh quality figures: one parallel pass over triangles for shape figures, sorted half-edge
// records for edge topology, sorted vertex triples for duplicates, union-find for fans and
// components.
#include <snapmc/quality/analyze.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <string>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/parallel_sort.h>

namespace snapmc::quality {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;

class UnionFind {
 public:
  explicit UnionFind(std::size_t n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), std::uint32_t{0}); }
  std::uint32_t find(std::uint32_t x) {
    while (parent_[x] != x) {
      parent_[x] = parent_[parent_[x]];  // path halving
      x = parent_[x];
    }
    return x;
  }
  void unite(std::uint32_t a, std::uint32_t b) {
    a = find(a);
    b = find(b);
    if (a == b) return;
    if (a < b) std::swap(a, b);
    parent_[a] = b;  // smaller id is the root: deterministic
  }

 private:
  std::vector<std::uint32_t> parent_;
};

// One triangle side: undirected key {min,max} and the corner (3·t + j) it starts at.
struct HalfEdge {
  std::uint64_t key;
  std::uint32_t corner;
  bool operator<(const HalfEdge& o) const { return key != o.key ? key < o.key : corner < o.corner; }
};

struct ShapeAcc {
  std::uint64_t measured = 0, repeated = 0, collinear = 0, nonfinite = 0;
  double min_angle = std::numeric_limits<double>::infinity();
  double max_angle = -std::numeric_limits<double>::infinity();
  double min_len2 = std::numeric_limits<double>::infinity();
  double max_len2 = -std::numeric_limits<double>::infinity();
  double min_area = std::numeric_limits<double>::infinity();
  double area_sum = 0;
  double min_rr = std::numeric_limits<double>::infinity();
  double rr_sum = 0;
  std::vector<std::uint64_t> hmin, hmax;

  explicit ShapeAcc(std::size_t bins) : hmin(bins, 0), hmax(bins, 0) {}
  void join(const ShapeAcc& o) {
    measured += o.measured;
    repeated += o.repeated;
    collinear += o.collinear;
    nonfinite += o.nonfinite;
    min_angle = std::min(min_angle, o.min_angle);
    max_angle = std::max(max_angle, o.max_angle);
    min_len2 = std::min(min_len2, o.min_len2);
    max_len2 = std::max(max_len2, o.max_len2);
    min_area = std::min(min_area, o.min_area);
    area_sum += o.area_sum;
    min_rr = std::min(min_rr, o.min_rr);
    rr_sum += o.rr_sum;
    for (std::size_t i = 0; i < hmin.size(); ++i) {
      hmin[i] += o.hmin[i];
      hmax[i] += o.hmax[i];
    }
  }
};

inline std::size_t bin_of(double deg, double bin, std::size_t bins) {
  if (!(deg > 0)) return 0;
  auto i = static_cast<std::size_t>(deg / bin);
  return std::min(i, bins - 1);
}

}  // namespace

namespace {

/// Throws for options or indices the figures cannot be computed with; returns the bin count.
std::size_t check_input(const SurfaceMesh& mesh, const AnalyzeOptions& options) {
  if (!(options.length_unit > 0) || !std::isfinite(options.length_unit))
    throw std::invalid_argument("analyze: length_unit must be a positive number");
  const double binw = options.histogram_bin_degrees;
  if (!(binw > 0) || binw > 180 || std::abs(std::round(180.0 / binw) * binw - 180.0) > 1e-9)
    throw std::invalid_argument("analyze: histogram_bin_degrees must divide 180");
  const std::size_t np = mesh.points.size();
  const std::size_t nt = mesh.triangles.size();
  if (np > std::numeric_limits<std::uint32_t>::max() || 3 * nt > std::numeric_limits<std::uint32_t>::max())
    throw std::invalid_argument("analyze: mesh too large (32-bit indices)");
  for (std::size_t t = 0; t < nt; ++t)
    for (auto v : mesh.triangles[t])
      if (v >= np)
        throw std::invalid_argument("analyze: triangle " + std::to_string(t) + " uses vertex " + std::to_string(v) +
                                    " but the mesh has " + std::to_string(np) + " points");
  return static_cast<std::size_t>(std::llround(180.0 / binw));
}

/// Per point, whether a coordinate is NaN or infinite: such triangles have no shape (and must not
/// reach the exact predicates).
std::vector<std::uint8_t> nonfinite_points(const SurfaceMesh& mesh, MeshQuality& q) {
  std::vector<std::uint8_t> nonfinite(mesh.points.size(), 0);
  for (std::size_t i = 0; i < mesh.points.size(); ++i) {
    const auto& p = mesh.points[i];
    nonfinite[i] = !(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]));
    q.nonfinite_points += nonfinite[i];
  }
  return nonfinite;
}

/// Angles, lengths, areas, radius ratios and histograms, parallel over triangles (deterministic).
void shape_figures(const SurfaceMesh& mesh, const AnalyzeOptions& options, std::size_t bins,
                   const std::vector<std::uint8_t>& nonfinite, MeshQuality& q) {
  const auto& P = mesh.points;
  const auto& T = mesh.triangles;
  const double binw = options.histogram_bin_degrees;
  const double rad2deg = 180.0 / std::numbers::pi;
  ShapeAcc shape = tbb::parallel_deterministic_reduce(
      tbb::blocked_range<std::size_t>(0, T.size(), 4096), ShapeAcc(bins),
      [&](const tbb::blocked_range<std::size_t>& r, ShapeAcc acc) {
        for (std::size_t t = r.begin(); t != r.end(); ++t) {
          const auto& tri = T[t];
          if (tri[0] == tri[1] || tri[1] == tri[2] || tri[2] == tri[0]) {
            ++acc.repeated;
            continue;
          }
          if (q.nonfinite_points > 0 && (nonfinite[tri[0]] || nonfinite[tri[1]] || nonfinite[tri[2]])) {
            ++acc.nonfinite;
            continue;
          }
          const Point3& a = P[tri[0]];
          const Point3& b = P[tri[1]];
          const Point3& c = P[tri[2]];
          const bool flat = CGAL::collinear(Kernel::Point_3(a[0], a[1], a[2]), Kernel::Point_3(b[0], b[1], b[2]),
                                            Kernel::Point_3(c[0], c[1], c[2]));
          if (flat) ++acc.collinear;
          if (flat && options.skip_degenerate) continue;
          const double ab[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
          const double bc[3] = {c[0] - b[0], c[1] - b[1], c[2] - b[2]};
          const double ca[3] = {a[0] - c[0], a[1] - c[1], a[2] - c[2]};
          const double cr[3] = {ab[1] * ca[2] - ab[2] * ca[1], ab[2] * ca[0] - ab[0] * ca[2],
                                ab[0] * ca[1] - ab[1] * ca[0]};
          const double twice_area = flat ? 0.0 : std::sqrt(cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]);
          const double lab2 = ab[0] * ab[0] + ab[1] * ab[1] + ab[2] * ab[2];
          const double lbc2 = bc[0] * bc[0] + bc[1] * bc[1] + bc[2] * bc[2];
          const double lca2 = ca[0] * ca[0] + ca[1] * ca[1] + ca[2] * ca[2];
          // angle at a vertex = atan2(|u×v|, u·v); |u×v| is twice the area at every corner.
          const double da = -(ab[0] * ca[0] + ab[1] * ca[1] + ab[2] * ca[2]);
          const double db = -(ab[0] * bc[0] + ab[1] * bc[1] + ab[2] * bc[2]);
          const double dc = -(bc[0] * ca[0] + bc[1] * ca[1] + bc[2] * ca[2]);
          // Exactly collinear: twice_area is 0, so atan2 gives 0 or 180 from the dot's sign.
          const double ang[3] = {std::atan2(twice_area, da) * rad2deg, std::atan2(twice_area, db) * rad2deg,
                                 std::atan2(twice_area, dc) * rad2deg};
          const double mn = std::min({ang[0], ang[1], ang[2]});
          const double mx = std::max({ang[0], ang[1], ang[2]});
          const double la = std::sqrt(lab2), lb = std::sqrt(lbc2), lc = std::sqrt(lca2);
          const double area = 0.5 * twice_area;
          const double denom = (la + lb + lc) * la * lb * lc;
          const double rr = denom > 0 ? 16.0 * area * area / denom : 0.0;
          ++acc.measured;
          acc.min_angle = std::min(acc.min_angle, mn);
          acc.max_angle = std::max(acc.max_angle, mx);
          acc.min_len2 = std::min({acc.min_len2, lab2, lbc2, lca2});
          acc.max_len2 = std::max({acc.max_len2, lab2, lbc2, lca2});
          acc.min_area = std::min(acc.min_area, area);
          acc.area_sum += area;
          acc.min_rr = std::min(acc.min_rr, rr);
          acc.rr_sum += rr;
          ++acc.hmin[bin_of(mn, binw, bins)];
          ++acc.hmax[bin_of(mx, binw, bins)];
        }
        return acc;
      },
      [](ShapeAcc x, const ShapeAcc& y) {
        x.join(y);
        return x;
      });
  const double L = options.length_unit;
  q.measured_triangles = shape.measured;
  q.repeated_index_triangles = shape.repeated;
  q.collinear_triangles = shape.collinear;
  q.nonfinite_triangles = shape.nonfinite;
  q.degenerate_triangles = shape.repeated + shape.collinear;
  q.min_angle_histogram = {binw, std::move(shape.hmin)};
  q.max_angle_histogram = {binw, std::move(shape.hmax)};
  if (shape.measured > 0) {
    q.min_angle_deg = shape.min_angle;
    q.max_angle_deg = shape.max_angle;
    q.min_edge_length = std::sqrt(shape.min_len2) / L;
    q.max_edge_length = std::sqrt(shape.max_len2) / L;
    q.min_area = shape.min_area / (L * L);
    q.total_area = shape.area_sum / (L * L);
    q.min_radius_ratio = shape.min_rr;
    q.mean_radius_ratio = shape.rr_sum / static_cast<double>(shape.measured);
  }

}

/// Unreferenced points and components (union-find on vertices through triangles); returns the
/// number of referenced points.
std::uint64_t components(const SurfaceMesh& mesh, MeshQuality& q) {
  const std::size_t np = mesh.points.size();
  const auto& T = mesh.triangles;
  std::vector<std::uint8_t> referenced(np, 0);
  for (const auto& tri : T)
    for (auto v : tri) referenced[v] = 1;
  std::uint64_t nref = 0;
  for (auto r : referenced) nref += r;
  q.unreferenced_points = np - nref;
  UnionFind uf(np);
  for (const auto& tri : T) {
    uf.unite(tri[0], tri[1]);
    uf.unite(tri[1], tri[2]);
  }
  for (std::uint32_t v = 0; v < np; ++v)
    if (referenced[v] && uf.find(v) == v) ++q.components;
  return nref;

}

/// Edges (sorted half-edge records): boundary, non-manifold and inconsistently oriented edges,
/// then the fans around each vertex for non-manifold vertices.
void edge_topology(const SurfaceMesh& mesh, MeshQuality& q) {
  const std::size_t np = mesh.points.size();
  const std::size_t nt = mesh.triangles.size();
  const auto& T = mesh.triangles;
  std::vector<HalfEdge> he;
  he.reserve(3 * nt);
  for (std::uint32_t t = 0; t < nt; ++t)
    for (std::uint32_t j = 0; j < 3; ++j) {
      const std::uint32_t a = T[t][j], b = T[t][(j + 1) % 3];
      if (a == b) continue;
      const std::uint64_t key = (std::uint64_t{std::min(a, b)} << 32) | std::max(a, b);
      he.push_back({key, 3 * t + j});
    }
  tbb::parallel_sort(he.begin(), he.end());

  auto repeated_tri = [&](std::uint32_t t) {
    const auto& tri = T[t];
    return tri[0] == tri[1] || tri[1] == tri[2] || tri[2] == tri[0];
  };
  auto corner_of = [&](std::uint32_t t, std::uint32_t v) {
    for (std::uint32_t j = 0; j < 3; ++j)
      if (T[t][j] == v) return 3 * t + j;
    return 3 * t;  // unreachable for a triangle using v
  };

  UnionFind fans(3 * nt);
  for (std::size_t i = 0; i < he.size();) {
    std::size_t j = i + 1;
    while (j < he.size() && he[j].key == he[i].key) ++j;
    const std::size_t k = j - i;
    ++q.edges;
    if (k == 1) {
      ++q.boundary_edges;
    } else if (k > 2) {
      ++q.non_manifold_edges;
    } else {
      const std::uint32_t c1 = he[i].corner, c2 = he[i + 1].corner;
      const std::uint32_t t1 = c1 / 3, t2 = c2 / 3;
      const std::uint32_t from1 = T[t1][c1 % 3], from2 = T[t2][c2 % 3];
      if (from1 == from2) ++q.inconsistent_edges;
      if (t1 != t2 && !repeated_tri(t1) && !repeated_tri(t2)) {
        const auto a = static_cast<std::uint32_t>(he[i].key >> 32);
        const auto b = static_cast<std::uint32_t>(he[i].key & 0xffffffffu);
        fans.unite(corner_of(t1, a), corner_of(t2, a));
        fans.unite(corner_of(t1, b), corner_of(t2, b));
      }
    }
    i = j;
  }
  {
    std::vector<std::uint8_t> fan_count(np, 0);
    for (std::uint32_t c = 0; c < 3 * nt; ++c) {
      if (repeated_tri(c / 3)) continue;
      if (fans.find(c) == c) {
        auto& fc = fan_count[T[c / 3][c % 3]];
        if (fc < 2) ++fc;
      }
    }
    for (auto fc : fan_count)
      if (fc > 1) ++q.non_manifold_vertices;
  }
}

/// Duplicates: triangles by sorted vertex triple, orientation = parity of the rotation.
void duplicates(const SurfaceMesh& mesh, MeshQuality& q) {
  const std::size_t nt = mesh.triangles.size();
  const auto& T = mesh.triangles;
  struct Tri3 {
    std::uint32_t a, b, c;
    std::uint32_t odd;  // 1 when the triangle is an odd permutation of (a,b,c)
    bool operator<(const Tri3& o) const {
      if (a != o.a) return a < o.a;
      if (b != o.b) return b < o.b;
      if (c != o.c) return c < o.c;
      return odd < o.odd;
    }
    bool same_set(const Tri3& o) const { return a == o.a && b == o.b && c == o.c; }
  };
  std::vector<Tri3> sets(nt);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nt, 8192), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t t = r.begin(); t != r.end(); ++t) {
      auto v = T[t];
      // rotate so the smallest index comes first (rotations keep orientation)
      int m = 0;
      if (v[1] < v[m]) m = 1;
      if (v[2] < v[m]) m = 2;
      const std::uint32_t x = v[m], y = v[(m + 1) % 3], z = v[(m + 2) % 3];
      sets[t] = y <= z ? Tri3{x, y, z, 0} : Tri3{x, z, y, 1};
    }
  });
  tbb::parallel_sort(sets.begin(), sets.end());
  for (std::size_t i = 0; i < sets.size();) {
    std::size_t j = i + 1;
    while (j < sets.size() && sets[j].same_set(sets[i])) ++j;
    if (j - i > 1) {
      std::uint64_t odd = 0;
      for (std::size_t k = i; k < j; ++k) odd += sets[k].odd;
      const std::uint64_t even = (j - i) - odd;
      ++q.duplicate_groups;
      q.duplicate_triangles += j - i;
      q.opposite_duplicate_pairs += std::min(odd, even);
      q.same_orientation_duplicates += (odd > 0 ? odd - 1 : 0) + (even > 0 ? even - 1 : 0);
    }
    i = j;
  }
}

}  // namespace

MeshQuality analyze(const SurfaceMesh& mesh, const AnalyzeOptions& options) {
  const std::size_t bins = check_input(mesh, options);
  MeshQuality q;
  q.points = mesh.points.size();
  q.triangles = mesh.triangles.size();
  const std::vector<std::uint8_t> nonfinite = nonfinite_points(mesh, q);
  shape_figures(mesh, options, bins, nonfinite, q);
  const std::uint64_t nref = components(mesh, q);
  edge_topology(mesh, q);
  q.euler_characteristic = static_cast<std::int64_t>(nref) - static_cast<std::int64_t>(q.edges) +
                           static_cast<std::int64_t>(q.triangles);
  duplicates(mesh, q);
  return q;
}

// ------------------------------------------------------------------------------------------ JSON
namespace {

void put_number(std::string& s, double x) {
  if (!std::isfinite(x)) {
    s += "null";
    return;
  }
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof buf, x);
  s.append(buf, res.ptr);
}

void put_histogram(std::string& s, const AngleHistogram& h) {
  s += "{\"bin_degrees\": ";
  put_number(s, h.bin_degrees);
  s += ", \"counts\": [";
  for (std::size_t i = 0; i < h.counts.size(); ++i) {
    if (i) s += ", ";
    s += std::to_string(h.counts[i]);
  }
  s += "]}";
}

}  // namespace

std::string to_json(const MeshQuality& q) {
  std::string s = "{\n";
  bool first = true;
  auto key = [&](const char* k) {
    if (!first) s += ",\n";
    first = false;
    s += "  \"";
    s += k;
    s += "\": ";
  };
  auto u = [&](const char* k, std::uint64_t v) {
    key(k);
    s += std::to_string(v);
  };
  auto d = [&](const char* k, double v) {
    key(k);
    put_number(s, v);
  };
  u("points", q.points);
  u("triangles", q.triangles);
  u("unreferenced_points", q.unreferenced_points);
  u("edges", q.edges);
  u("nonfinite_points", q.nonfinite_points);
  u("nonfinite_triangles", q.nonfinite_triangles);
  u("measured_triangles", q.measured_triangles);
  d("min_angle_deg", q.min_angle_deg);
  d("max_angle_deg", q.max_angle_deg);
  d("min_edge_length", q.min_edge_length);
  d("max_edge_length", q.max_edge_length);
  d("min_area", q.min_area);
  d("total_area", q.total_area);
  d("min_radius_ratio", q.min_radius_ratio);
  d("mean_radius_ratio", q.mean_radius_ratio);
  key("min_angle_histogram");
  put_histogram(s, q.min_angle_histogram);
  key("max_angle_histogram");
  put_histogram(s, q.max_angle_histogram);
  u("degenerate_triangles", q.degenerate_triangles);
  u("repeated_index_triangles", q.repeated_index_triangles);
  u("collinear_triangles", q.collinear_triangles);
  u("duplicate_groups", q.duplicate_groups);
  u("duplicate_triangles", q.duplicate_triangles);
  u("opposite_duplicate_pairs", q.opposite_duplicate_pairs);
  u("same_orientation_duplicates", q.same_orientation_duplicates);
  u("boundary_edges", q.boundary_edges);
  u("non_manifold_edges", q.non_manifold_edges);
  u("inconsistent_edges", q.inconsistent_edges);
  u("non_manifold_vertices", q.non_manifold_vertices);
  u("components", q.components);
  key("euler_characteristic");
  s += std::to_string(q.euler_characteristic);
  s += "\n}\n";
  return s;
}

std::string to_text(const MeshQuality& q, const std::string& name) {
  std::ostringstream o;
  char buf[256];
  auto line = [&](const char* fmt, auto... args) {
    std::snprintf(buf, sizeof buf, fmt, args...);
    o << buf << '\n';
  };
  using ull = unsigned long long;
  if (!name.empty()) o << name << '\n';
  line("  points %llu (unreferenced %llu), triangles %llu, edges %llu", ull(q.points), ull(q.unreferenced_points),
       ull(q.triangles), ull(q.edges));
  if (q.nonfinite_points > 0)
    line("  NON-FINITE POINTS %llu (NaN or infinite coordinates): their %llu triangles are left out of the shape "
         "figures below (%llu triangles measured)",
         ull(q.nonfinite_points), ull(q.nonfinite_triangles), ull(q.measured_triangles));
  line("  angles      min %.3f deg   max %.3f deg", q.min_angle_deg, q.max_angle_deg);
  line("  edge length min %.6g   max %.6g", q.min_edge_length, q.max_edge_length);
  line("  area        min %.6g   total %.6g", q.min_area, q.total_area);
  line("  radius ratio (2r/R, equilateral = 1)  min %.4f   mean %.4f", q.min_radius_ratio, q.mean_radius_ratio);
  line("  degenerate triangles %llu (repeated index %llu, collinear %llu)", ull(q.degenerate_triangles),
       ull(q.repeated_index_triangles), ull(q.collinear_triangles));
  line("  duplicate triangles %llu in %llu sets (opposite pairs %llu, same-orientation extra %llu)",
       ull(q.duplicate_triangles), ull(q.duplicate_groups), ull(q.opposite_duplicate_pairs),
       ull(q.same_orientation_duplicates));
  line("  edges: boundary %llu, non-manifold %llu, inconsistently oriented %llu", ull(q.boundary_edges),
       ull(q.non_manifold_edges), ull(q.inconsistent_edges));
  line("  non-manifold vertices %llu, components %llu, Euler characteristic %lld", ull(q.non_manifold_vertices),
       ull(q.components), static_cast<long long>(q.euler_characteristic));
  line("  closed oriented 2-manifold: %s", q.is_closed_oriented_manifold() ? "yes" : "no");
  return o.str();
}

}  // namespace snapmc::quality
