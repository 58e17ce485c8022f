#pragma once
// Shared helpers of the unstructured-mesher tests: mesh builders and surface checks.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <random>
#include <set>
#include <string>
#include <vector>

#include <snapmc/core/vtk_order.hpp>
#include <snapmc/core/surface_mesh.hpp>
#include <snapmc/core/unstructured_grid.hpp>

namespace ut {

using snapmc::Point3;
using snapmc::SurfaceMesh;
using snapmc::UnstructuredGrid;

inline void add_cell(UnstructuredGrid& g, std::uint8_t type, const std::vector<std::int64_t>& ids) {
  if (g.offsets.empty()) g.offsets.push_back(0);
  g.cell_types.push_back(type);
  g.connectivity.insert(g.connectivity.end(), ids.begin(), ids.end());
  g.offsets.push_back(static_cast<std::int64_t>(g.connectivity.size()));
  if (!g.face_offsets.empty()) g.face_offsets.push_back(-1);
}

/// A polyhedron cell: its points and faces (global ids).
inline void add_polyhedron(UnstructuredGrid& g, const std::vector<std::int64_t>& ids,
                           const std::vector<std::vector<std::int64_t>>& faces) {
  if (g.face_offsets.empty()) g.face_offsets.assign(g.num_cells(), -1);
  if (g.offsets.empty()) g.offsets.push_back(0);
  g.cell_types.push_back(snapmc::cells::kVtkPolyhedron);
  g.connectivity.insert(g.connectivity.end(), ids.begin(), ids.end());
  g.offsets.push_back(static_cast<std::int64_t>(g.connectivity.size()));
  g.face_offsets.push_back(static_cast<std::int64_t>(g.faces.size()));
  g.faces.push_back(static_cast<std::int64_t>(faces.size()));
  for (const auto& f : faces) {
    g.faces.push_back(static_cast<std::int64_t>(f.size()));
    g.faces.insert(g.faces.end(), f.begin(), f.end());
  }
}

inline void set_field(UnstructuredGrid& g, const std::string& name, const std::function<double(const Point3&, std::size_t)>& f) {
  snapmc::PointField pf;
  pf.name = name;
  for (std::size_t i = 0; i < g.points.size(); ++i) pf.values.push_back(f(g.points[i], i));
  g.point_fields.push_back(std::move(pf));
}

/// Grid points, point id = i + nx*(j + ny*k), optional jitter (fraction of h).
inline void grid_points(UnstructuredGrid& g, int nx, int ny, int nz, double h, double jitter = 0, unsigned seed = 1) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-jitter * h, jitter * h);
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        Point3 p{i * h, j * h, k * h};
        const bool interior = i > 0 && j > 0 && k > 0 && i + 1 < nx && j + 1 < ny && k + 1 < nz;
        if (jitter > 0 && interior)
          for (auto& c : p) c += u(rng);
        g.points.push_back(p);
      }
}

inline std::int64_t gid(int nx, int ny, int i, int j, int k) { return i + static_cast<std::int64_t>(nx) * (j + static_cast<std::int64_t>(ny) * k); }

/// The grid as hexahedra in bit order (type 12, as the readers store them).
inline UnstructuredGrid hex_grid(int nx, int ny, int nz, double h = 1.0) {
  UnstructuredGrid g;
  grid_points(g, nx, ny, nz, h);
  for (int k = 0; k + 1 < nz; ++k)
    for (int j = 0; j + 1 < ny; ++j)
      for (int i = 0; i + 1 < nx; ++i) {
        std::vector<std::int64_t> ids;
        for (int c = 0; c < 8; ++c) ids.push_back(gid(nx, ny, i + (c & 1), j + (c >> 1 & 1), k + (c >> 2 & 1)));
        add_cell(g, snapmc::cells::kVtkHexahedron, ids);
      }
  return g;
}

/// Kuhn split: 6 tetrahedra per cube around the diagonal 0-7, conforming across cubes. Half of
/// them are negatively oriented in VTK's sense (the mesher flips them).
inline void add_kuhn_tets(UnstructuredGrid& g, int nx, int ny, int i, int j, int k) {
  static const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (const auto& p : perms) {
    std::array<int, 3> c{i, j, k};
    std::vector<std::int64_t> ids{gid(nx, ny, c[0], c[1], c[2])};
    for (int s = 0; s < 3; ++s) {
      c[static_cast<std::size_t>(p[s])] += 1;
      ids.push_back(gid(nx, ny, c[0], c[1], c[2]));
    }
    add_cell(g, snapmc::cells::kVtkTetra, ids);
  }
}

inline UnstructuredGrid tet_grid(int nx, int ny, int nz, double h = 1.0, double jitter = 0, unsigned seed = 1) {
  UnstructuredGrid g;
  grid_points(g, nx, ny, nz, h, jitter, seed);
  for (int k = 0; k + 1 < nz; ++k)
    for (int j = 0; j + 1 < ny; ++j)
      for (int i = 0; i + 1 < nx; ++i) add_kuhn_tets(g, nx, ny, i, j, k);
  return g;
}

/// Directed-edge census of a triangle mesh.
struct EdgeCensus {
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> directed;
  explicit EdgeCensus(const SurfaceMesh& m) {
    for (const auto& t : m.triangles)
      for (int i = 0; i < 3; ++i) ++directed[{t[static_cast<std::size_t>(i)], t[static_cast<std::size_t>((i + 1) % 3)]}];
  }
  /// Undirected edges used an odd number of times, or used not in opposite pairs.
  [[nodiscard]] std::size_t boundary_edges() const {
    std::size_t n = 0;
    for (const auto& [e, c] : directed) {
      const auto it = directed.find({e.second, e.first});
      const int r = it == directed.end() ? 0 : it->second;
      if (c != r) ++n;
    }
    return n;
  }
  /// Closed, consistently oriented: every directed edge exactly once and its reverse exactly once.
  [[nodiscard]] bool closed_oriented_manifold_edges() const {
    for (const auto& [e, c] : directed) {
      if (c != 1) return false;
      const auto it = directed.find({e.second, e.first});
      if (it == directed.end() || it->second != 1) return false;
    }
    return true;
  }
};

/// Every vertex's link is one cycle (with the edge condition: a closed 2-manifold).
inline bool manifold_vertices(const SurfaceMesh& m) {
  std::vector<std::vector<std::pair<std::uint32_t, std::uint32_t>>> link(m.points.size());
  for (const auto& t : m.triangles)
    for (int i = 0; i < 3; ++i)
      link[t[static_cast<std::size_t>(i)]].push_back({t[static_cast<std::size_t>((i + 1) % 3)], t[static_cast<std::size_t>((i + 2) % 3)]});
  for (const auto& L : link) {
    if (L.empty()) continue;
    std::map<std::uint32_t, std::uint32_t> next;
    for (auto [a, b] : L)
      if (!next.emplace(a, b).second) return false;
    std::size_t len = 0;
    std::uint32_t s = L[0].first, x = s;
    do {
      auto it = next.find(x);
      if (it == next.end()) return false;
      x = it->second;
      ++len;
    } while (x != s && len <= L.size());
    if (len != L.size()) return false;
  }
  return true;
}

/// Triangles whose corners are exactly collinear (exact predicate) or repeat an index.
inline std::size_t degenerate_triangles(const SurfaceMesh& m) {
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  std::size_t n = 0;
  for (const auto& t : m.triangles) {
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
      ++n;
      continue;
    }
    const auto P = [&](std::uint32_t i) { return K::Point_3(m.points[i][0], m.points[i][1], m.points[i][2]); };
    if (CGAL::collinear(P(t[0]), P(t[1]), P(t[2]))) {
      ++n;
      if (std::getenv("UT_DEBUG"))
        for (auto i : t) std::fprintf(stderr, "  v%u (%.17g %.17g %.17g)\n", i, m.points[i][0], m.points[i][1], m.points[i][2]);
    }
  }
  return n;
}

/// Triangles as sorted sets of quantised oriented corner positions (rotation-normalised), for
/// comparing meshes with different vertex numberings.
using QP = std::array<long long, 3>;
using QT = std::array<QP, 3>;
inline std::multiset<QT> triangle_set(const SurfaceMesh& m, double q = 1e-9) {
  std::multiset<QT> s;
  for (const auto& t : m.triangles) {
    QT x;
    for (int i = 0; i < 3; ++i)
      for (int d = 0; d < 3; ++d)
        x[static_cast<std::size_t>(i)][static_cast<std::size_t>(d)] =
            std::llround(m.points[t[static_cast<std::size_t>(i)]][static_cast<std::size_t>(d)] / q);
    const auto r = static_cast<int>(std::min_element(x.begin(), x.end()) - x.begin());
    std::rotate(x.begin(), x.begin() + r, x.end());
    s.insert(x);
  }
  return s;
}

}  // namespace ut

#include <snapmc/cells/catalogue.hpp>
#include <snapmc/mesher/builtin_tables.hpp>

namespace ut {

/// Facets (local vertex cycles) of a fixed VTK cell type in the readers' storage order.
inline const std::vector<std::vector<int>>* facets_of(std::uint8_t type) {
  using namespace snapmc;
  const char* name = type == 10 ? "tetrahedron" : (type == 11 || type == 12) ? "cube" : type == 13 ? "wedge"
                   : type == 14 ? "pyramid" : type == 15 ? "pentagonal-prism" : type == 16 ? "hexagonal-prism" : nullptr;
  if (!name) return nullptr;
  return &cells::reference_cell(cells::parse_cell_kind(name)).facets;
}

/// Boundary faces of the 3-D cells (faces used by exactly one cell), as point lists.
inline std::vector<std::vector<Point3>> boundary_faces(const UnstructuredGrid& g) {
  std::map<std::vector<std::int64_t>, std::pair<int, std::vector<std::int64_t>>> faces;
  const auto add = [&](std::vector<std::int64_t> f) {
    auto key = f;
    std::sort(key.begin(), key.end());
    auto& e = faces[key];
    ++e.first;
    e.second = f;
  };
  for (std::size_t c = 0; c < g.num_cells(); ++c) {
    const auto* ids = g.connectivity.data() + g.offsets[c];
    if (g.cell_types[c] == snapmc::cells::kVtkPolyhedron) {
      auto p = static_cast<std::size_t>(g.face_offsets[c]);
      const auto nf = g.faces[p++];
      for (std::int64_t f = 0; f < nf; ++f) {
        const auto m = g.faces[p++];
        std::vector<std::int64_t> F(g.faces.begin() + static_cast<std::ptrdiff_t>(p), g.faces.begin() + static_cast<std::ptrdiff_t>(p + static_cast<std::size_t>(m)));
        p += static_cast<std::size_t>(m);
        add(F);
      }
      continue;
    }
    const auto* fs = facets_of(g.cell_types[c]);
    if (!fs) continue;
    for (const auto& F : *fs) {
      std::vector<std::int64_t> f;
      for (int v : F) f.push_back(ids[v]);
      add(f);
    }
  }
  std::vector<std::vector<Point3>> out;
  for (const auto& [k, e] : faces)
    if (e.first == 1) {
      std::vector<Point3> poly;
      for (auto id : e.second) poly.push_back(g.points[static_cast<std::size_t>(id)]);
      out.push_back(poly);
    }
  return out;
}

inline bool on_polygon(const std::vector<Point3>& poly, const Point3& p, double tol) {
  // Newell normal; planar distance and inside test against each edge (convex polygon)
  Point3 n{0, 0, 0};
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const auto& a = poly[i];
    const auto& b = poly[(i + 1) % poly.size()];
    n[0] += (a[1] - b[1]) * (a[2] + b[2]);
    n[1] += (a[2] - b[2]) * (a[0] + b[0]);
    n[2] += (a[0] - b[0]) * (a[1] + b[1]);
  }
  const double L = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  for (auto& x : n) x /= L;
  const auto dot = [](const Point3& u, const Point3& v) { return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]; };
  const Point3 d{p[0] - poly[0][0], p[1] - poly[0][1], p[2] - poly[0][2]};
  if (std::abs(dot(d, n)) > tol) return false;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const auto& a = poly[i];
    const auto& b = poly[(i + 1) % poly.size()];
    const Point3 e{b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const Point3 q{p[0] - a[0], p[1] - a[1], p[2] - a[2]};
    const Point3 c{e[1] * q[2] - e[2] * q[1], e[2] * q[0] - e[0] * q[2], e[0] * q[1] - e[1] * q[0]};
    if (dot(c, n) < -tol) return false;
  }
  return true;
}

/// Boundary faces as sorted point-id sets.
inline std::vector<std::vector<std::int64_t>> boundary_face_ids(const UnstructuredGrid& g) {
  std::map<std::vector<std::int64_t>, int> faces;
  const auto add = [&](std::vector<std::int64_t> f) {
    std::sort(f.begin(), f.end());
    ++faces[f];
  };
  for (std::size_t c = 0; c < g.num_cells(); ++c) {
    const auto* ids = g.connectivity.data() + g.offsets[c];
    if (g.cell_types[c] == snapmc::cells::kVtkPolyhedron) {
      auto p = static_cast<std::size_t>(g.face_offsets[c]);
      const auto nf = g.faces[p++];
      for (std::int64_t f = 0; f < nf; ++f) {
        const auto m = static_cast<std::size_t>(g.faces[p++]);
        add(std::vector<std::int64_t>(g.faces.begin() + static_cast<std::ptrdiff_t>(p), g.faces.begin() + static_cast<std::ptrdiff_t>(p + m)));
        p += m;
      }
      continue;
    }
    const auto* fs = facets_of(g.cell_types[c]);
    if (!fs) continue;
    for (const auto& F : *fs) {
      std::vector<std::int64_t> f;
      for (int v : F) f.push_back(ids[v]);
      add(f);
    }
  }
  std::vector<std::vector<std::int64_t>> out;
  for (const auto& [k, n] : faces)
    if (n == 1) out.push_back(k);
  return out;
}

/// Combinatorial crack count: surface boundary edges (unbalanced) whose two iso-vertices (by
/// their sources, see UnstructuredMeshOptions::vertex_sources) do not lie on one boundary face.
inline std::size_t cracks_by_source(const SurfaceMesh& m, const UnstructuredGrid& g,
                                    const std::vector<std::array<std::int64_t, 2>>& src) {
  const auto bf = boundary_face_ids(g);
  std::map<std::int64_t, std::vector<std::size_t>> faces_of_point;
  for (std::size_t f = 0; f < bf.size(); ++f)
    for (auto p : bf[f]) faces_of_point[p].push_back(f);
  const auto on = [&](std::uint32_t v, std::size_t f) {
    const auto& F = bf[f];
    return std::binary_search(F.begin(), F.end(), src[v][0]) && std::binary_search(F.begin(), F.end(), src[v][1]);
  };
  EdgeCensus ec(m);
  std::size_t n = 0;
  for (const auto& [e, c] : ec.directed) {
    const auto it = ec.directed.find({e.second, e.first});
    if (c == (it == ec.directed.end() ? 0 : it->second)) continue;
    bool ok = false;
    const auto fp = faces_of_point.find(src[e.first][0]);
    if (fp != faces_of_point.end())
      for (auto f : fp->second)
        if (on(e.first, f) && on(e.second, f)) ok = true;
    if (!ok) ++n;
  }
  return n;
}

/// Surface boundary edges (unbalanced) that do not lie on one boundary face of the mesh: cracks.
inline std::size_t cracks(const SurfaceMesh& m, const UnstructuredGrid& g, double tol = 1e-9) {
  const auto bf = boundary_faces(g);
  EdgeCensus ec(m);
  std::size_t n = 0;
  for (const auto& [e, c] : ec.directed) {
    const auto it = ec.directed.find({e.second, e.first});
    if (c == (it == ec.directed.end() ? 0 : it->second)) continue;
    bool ok = false;
    for (const auto& f : bf)
      if (on_polygon(f, m.points[e.first], tol) && on_polygon(f, m.points[e.second], tol)) {
        ok = true;
        break;
      }
    if (!ok) ++n;
  }
  return n;
}

}  // namespace ut
