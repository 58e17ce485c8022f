#include <snapmc/hull/convex_hull.hpp>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/convex_hull_3.h>

#include <algorithm>
#include <map>
#include <numeric>
#include <stdexcept>

namespace snapmc::hull {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using P3 = K::Point_3;
using Mesh = CGAL::Surface_mesh<P3>;

constexpr std::int64_t kMaxCoordinate = std::int64_t{1} << 50;

P3 to_cgal(const IPoint& p) {
  return {static_cast<double>(p[0]), static_cast<double>(p[1]), static_cast<double>(p[2])};
}

__extension__ typedef __int128 I128;  // exact 2-D cross products of 50-bit coordinates

std::array<I128, 3> cross(const IPoint& a, const IPoint& b, const IPoint& c) {
  const I128 ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2];
  const I128 vx = c[0] - a[0], vy = c[1] - a[1], vz = c[2] - a[2];
  return {uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx};
}

// 2-D hull of coplanar points (Andrew's monotone chain) in the coordinate plane that drops axis
// `drop`; the cross products are exact in 128 bits. Returns input indices, counter-clockwise in the
// projected plane, collinear points dropped.
std::vector<int> hull_2d(std::span<const IPoint> pts, int drop) {
  const int ax = drop == 0 ? 1 : 0;
  const int ay = drop == 2 ? 1 : 2;
  std::vector<int> idx(pts.size());
  std::iota(idx.begin(), idx.end(), 0);
  std::sort(idx.begin(), idx.end(), [&](int a, int b) {
    return std::pair(pts[a][ax], pts[a][ay]) < std::pair(pts[b][ax], pts[b][ay]);
  });
  auto turn = [&](int o, int a, int b) {
    const I128 x1 = pts[a][ax] - pts[o][ax], y1 = pts[a][ay] - pts[o][ay];
    const I128 x2 = pts[b][ax] - pts[o][ax], y2 = pts[b][ay] - pts[o][ay];
    return x1 * y2 - y1 * x2;
  };
  std::vector<int> h(2 * idx.size());
  std::size_t k = 0;
  for (int i : idx) {
    while (k >= 2 && turn(h[k - 2], h[k - 1], i) <= 0) --k;
    h[k++] = i;
  }
  for (std::size_t t = idx.size() - 1, lo = k + 1; t-- > 0;) {
    const int i = idx[t];
    while (k >= lo && turn(h[k - 2], h[k - 1], i) <= 0) --k;
    h[k++] = i;
  }
  h.resize(k - 1);
  return h;
}

struct UnionFind {
  std::vector<int> parent;
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int find(int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void unite(int a, int b) { parent[find(a)] = find(b); }
};

}  // namespace

int orientation(const IPoint& a, const IPoint& b, const IPoint& c, const IPoint& d) {
  // CGAL::orientation is POSITIVE when det[b-a, c-a, d-a] > 0, i.e. d on the side of (b-a)x(c-a).
  const auto o = CGAL::orientation(to_cgal(a), to_cgal(b), to_cgal(c), to_cgal(d));
  return o == CGAL::POSITIVE ? 1 : (o == CGAL::NEGATIVE ? -1 : 0);
}

bool collinear(const IPoint& a, const IPoint& b, const IPoint& c) {
  const auto n = cross(a, b, c);
  return n[0] == 0 && n[1] == 0 && n[2] == 0;
}

Hull convex_hull(std::span<const IPoint> points) {
  Hull h;
  const int n = static_cast<int>(points.size());
  for (const auto& p : points)
    for (auto c : p)
      if (c >= kMaxCoordinate || c <= -kMaxCoordinate)
        throw std::invalid_argument("convex_hull: coordinate magnitude must be below 2^50");
  if (n == 0) return h;
  {
    std::vector<IPoint> sorted(points.begin(), points.end());
    std::sort(sorted.begin(), sorted.end());
    if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end())
      throw std::invalid_argument("convex_hull: duplicate points");
  }
  if (n == 1) {
    h.dimension = 0;
    h.vertices = {0};
    return h;
  }
  // Affine dimension, exactly: a second point, a third not collinear, a fourth not coplanar.
  int third = -1;
  std::array<I128, 3> nrm{};
  for (int i = 2; i < n && third < 0; ++i) {
    nrm = cross(points[0], points[1], points[i]);
    if (nrm[0] != 0 || nrm[1] != 0 || nrm[2] != 0) third = i;
  }
  if (third < 0) {
    // Collinear: the two extreme points along the line.
    h.dimension = 1;
    const auto cmp = [&](int a, int b) { return points[a] < points[b]; };
    std::vector<int> idx(static_cast<std::size_t>(n));
    std::iota(idx.begin(), idx.end(), 0);
    auto [lo, hi] = std::minmax_element(idx.begin(), idx.end(), cmp);
    h.vertices = {std::min(*lo, *hi), std::max(*lo, *hi)};
    return h;
  }
  int fourth = -1;
  for (int i = 2; i < n && fourth < 0; ++i)
    if (orientation(points[0], points[1], points[third], points[i]) != 0) fourth = i;
  if (fourth < 0) {
    h.dimension = 2;
    int drop = 0;
    for (int a = 1; a < 3; ++a)
      if ((nrm[a] < 0 ? -nrm[a] : nrm[a]) > (nrm[drop] < 0 ? -nrm[drop] : nrm[drop])) drop = a;
    auto poly = hull_2d(points, drop);
    // hull_2d is counter-clockwise in the (ax, ay) projection, i.e. seen from +drop when
    // (ax, ay, drop) is a right-handed frame: true for drop 0 (y,z,x) and 2 (x,y,z), false for
    // drop 1 (x,z,y). Report the normal that makes the polygon counter-clockwise.
    const bool ccw_from_plus = drop != 1;
    const bool normal_positive = nrm[drop] > 0;
    if (ccw_from_plus != normal_positive) std::reverse(poly.begin(), poly.end());
    const auto g = std::gcd(std::gcd(static_cast<std::int64_t>(nrm[0] < 0 ? -nrm[0] : nrm[0]),
                                     static_cast<std::int64_t>(nrm[1] < 0 ? -nrm[1] : nrm[1])),
                            static_cast<std::int64_t>(nrm[2] < 0 ? -nrm[2] : nrm[2]));
    for (int a = 0; a < 3; ++a) h.normal[a] = static_cast<std::int64_t>(nrm[a] / g);
    h.vertices = poly;
    std::sort(h.vertices.begin(), h.vertices.end());
    h.facets.push_back(std::move(poly));
    return h;
  }

  h.dimension = 3;
  std::vector<P3> cg(points.size());
  std::map<std::array<double, 3>, int> index_of;
  for (int i = 0; i < n; ++i) {
    cg[i] = to_cgal(points[i]);
    index_of[{cg[i].x(), cg[i].y(), cg[i].z()}] = i;
  }
  Mesh mesh;
  CGAL::convex_hull_3(cg.begin(), cg.end(), mesh);

  std::vector<int> vid(mesh.number_of_vertices());
  for (auto v : mesh.vertices()) {
    const auto& p = mesh.point(v);
    vid[v.idx()] = index_of.at({p.x(), p.y(), p.z()});
  }
  // Merge adjacent coplanar hull triangles into facets.
  UnionFind uf(mesh.number_of_faces());
  for (auto e : mesh.edges()) {
    const auto h0 = mesh.halfedge(e);
    const auto h1 = mesh.opposite(h0);
    const auto f0 = mesh.face(h0), f1 = mesh.face(h1);
    const auto apex = mesh.target(mesh.next(h1));
    const auto a = mesh.source(h0), b = mesh.target(h0), c = mesh.target(mesh.next(h0));
    if (CGAL::coplanar(mesh.point(a), mesh.point(b), mesh.point(c), mesh.point(apex)))
      uf.unite(static_cast<int>(f0.idx()), static_cast<int>(f1.idx()));
  }
  // Boundary loop of each group: halfedges whose opposite face is in another group. Each group is
  // a convex polygon, so every corner has exactly one outgoing boundary halfedge.
  std::map<int, std::map<int, int>> next_of;  // group -> (source vertex -> target vertex)
  for (auto he : mesh.halfedges()) {
    const auto f = mesh.face(he);
    const auto g = mesh.face(mesh.opposite(he));
    const int gf = uf.find(static_cast<int>(f.idx()));
    if (gf != uf.find(static_cast<int>(g.idx())))
      next_of[gf][vid[mesh.source(he).idx()]] = vid[mesh.target(he).idx()];
  }
  std::vector<char> is_vertex(static_cast<std::size_t>(n), 0);
  for (auto& [group, nxt] : next_of) {
    std::vector<int> loop;
    const int start = nxt.begin()->first;
    int cur = start;
    do {
      loop.push_back(cur);
      cur = nxt.at(cur);
    } while (cur != start && loop.size() <= nxt.size());
    // Drop corners collinear with their neighbours (non-extreme points on a facet edge).
    std::vector<int> clean;
    const std::size_t m = loop.size();
    for (std::size_t i = 0; i < m; ++i) {
      const int p = loop[(i + m - 1) % m], q = loop[i], r = loop[(i + 1) % m];
      if (!collinear(points[p], points[q], points[r])) clean.push_back(q);
    }
    for (int v : clean) is_vertex[v] = 1;
    h.facets.push_back(std::move(clean));
  }
  for (int i = 0; i < n; ++i)
    if (is_vertex[i]) h.vertices.push_back(i);
  // Canonical form: each facet starts at its smallest index; facets sorted.
  for (auto& f : h.facets) std::rotate(f.begin(), std::min_element(f.begin(), f.end()), f.end());
  std::sort(h.facets.begin(), h.facets.end());
  return h;
}

}  // namespace snapmc::hull
