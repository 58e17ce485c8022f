#include <snapmc/tablegen/generate.hpp>

#include <snapmc/hull/convex_hull.hpp>

#include "patch_geometry.hpp"

#include <tbb/parallel_for.h>
#include <snapmc/core/threads.hpp>

#include <algorithm>
#include <memory>
#include <optional>
#include <stdexcept>

namespace snapmc::tablegen {

namespace {

// Fan from the corner that is smallest in (z, y, x): a rule that depends only on positions, so
// translated cells sharing a flat piece triangulate it identically.
void fan(const std::vector<int>& loop, const std::vector<hull::IPoint>& pts, const std::vector<int>& ids,
         std::vector<Triangle>& out) {
  const auto key = [&](int i) {
    return std::array{pts[static_cast<std::size_t>(i)][2], pts[static_cast<std::size_t>(i)][1],
                      pts[static_cast<std::size_t>(i)][0]};
  };
  const auto m = loop.size();
  std::size_t s = 0;
  for (std::size_t i = 1; i < m; ++i)
    if (key(loop[i]) < key(loop[s])) s = i;
  for (std::size_t i = 1; i + 1 < m; ++i) {
    const auto id = [&](std::size_t k) { return static_cast<std::uint8_t>(ids[static_cast<std::size_t>(loop[(s + k) % m])]); };
    out.push_back({id(0), id(i), id(i + 1)});
  }
}

}  // namespace

std::vector<Triangle> isosurface_patch(const cells::Cell& cell, std::span<const Label> labels, Orientation orientation) {
  const detail::CellGeometry geo(cell);
  return detail::patch(geo, labels, orientation);
}

namespace detail {

CellGeometry::CellGeometry(const cells::Cell& c) : cell(c) {
  const int n = c.num_vertices();
  if (c.num_facets() > 64) throw std::invalid_argument("tablegen: cells with more than 64 facets are not supported");
  if (n + c.num_edges() > 255) throw std::invalid_argument("tablegen: too many iso-vertices for 8-bit ids");
  vertex_facets.assign(static_cast<std::size_t>(n), 0);
  for (int f = 0; f < c.num_facets(); ++f)
    for (int v : c.facets[static_cast<std::size_t>(f)]) vertex_facets[static_cast<std::size_t>(v)] |= std::uint64_t{1} << f;
  iso_position.resize(static_cast<std::size_t>(n + c.num_edges()));
  iso_facets.resize(iso_position.size());
  for (int v = 0; v < n; ++v) {
    const auto& p = c.vertices[static_cast<std::size_t>(v)];
    iso_position[static_cast<std::size_t>(v)] = {2 * p[0], 2 * p[1], 2 * p[2]};
    iso_facets[static_cast<std::size_t>(v)] = vertex_facets[static_cast<std::size_t>(v)];
  }
  for (int f = 0; f < c.num_facets(); ++f) {
    const auto& loop = c.facets[static_cast<std::size_t>(f)];
    const auto at = [&](std::size_t k) { return iso_position[static_cast<std::size_t>(loop[k])]; };
    facet_points.push_back({at(0), at(1), at(2)});  // same (doubled) scale as iso positions
  }
  for (int e = 0; e < c.num_edges(); ++e) {
    const auto [a, b] = c.edges[static_cast<std::size_t>(e)];
    const auto& p = c.vertices[static_cast<std::size_t>(a)];
    const auto& q = c.vertices[static_cast<std::size_t>(b)];
    iso_position[static_cast<std::size_t>(n + e)] = {p[0] + q[0], p[1] + q[1], p[2] + q[2]};
    iso_facets[static_cast<std::size_t>(n + e)] =
        vertex_facets[static_cast<std::size_t>(a)] & vertex_facets[static_cast<std::size_t>(b)];
  }
}

std::vector<int> w_set(const CellGeometry& g, std::span<const Label> labels) {
  const int n = g.cell.num_vertices();
  std::vector<int> ids;
  for (int v = 0; v < n; ++v)
    if (labels[static_cast<std::size_t>(v)] != Label::Neg) ids.push_back(v);
  for (int e = 0; e < g.cell.num_edges(); ++e) {
    const auto [a, b] = g.cell.edges[static_cast<std::size_t>(e)];
    const auto la = labels[static_cast<std::size_t>(a)], lb = labels[static_cast<std::size_t>(b)];
    if (bipolar(la, lb)) ids.push_back(n + e);
  }
  return ids;
}

std::vector<Triangle> patch(const CellGeometry& g, std::span<const Label> labels, Orientation orientation) {
  if (static_cast<int>(labels.size()) != g.cell.num_vertices())
    throw std::invalid_argument("isosurface_patch: one label per cell vertex expected");
  std::vector<Triangle> out;
  const std::vector<int> ids = w_set(g, labels);
  if (ids.empty()) return out;
  std::vector<hull::IPoint> pts;
  pts.reserve(ids.size());
  for (int id : ids) pts.push_back(g.iso_position[static_cast<std::size_t>(id)]);
  const hull::Hull h = hull::convex_hull(pts);
  const auto facets_of = [&](const std::vector<int>& loop) {
    std::uint64_t m = ~std::uint64_t{0};
    for (int i : loop) m &= g.iso_facets[static_cast<std::size_t>(ids[static_cast<std::size_t>(i)])];
    return m;
  };
  if (h.dimension == 3) {
    for (const auto& loop : h.facets)
      if (facets_of(loop) == 0) fan(loop, pts, ids, out);
  } else if (h.dimension == 2) {
    const std::uint64_t m = facets_of(h.facets[0]);
    if (m != 0) {
      // conv(W) is a polygon in cell facet f: its triangles face into the cell, i.e. toward '-'.
      int f = 0;
      while (!((m >> f) & 1)) ++f;
      const auto& fp = g.facet_points[static_cast<std::size_t>(f)];
      hull::IPoint tip = pts[static_cast<std::size_t>(h.facets[0][0])];
      for (int a = 0; a < 3; ++a) tip[static_cast<std::size_t>(a)] += h.normal[static_cast<std::size_t>(a)];
      // facet loops are counter-clockwise from outside: outward normal side = orientation +1.
      const bool normal_outward = hull::orientation(fp[0], fp[1], fp[2], tip) > 0;
      std::vector<int> loop = h.facets[0];
      if (normal_outward) std::reverse(loop.begin(), loop.end());
      fan(loop, pts, ids, out);
    }
  }
  if (orientation == Orientation::TowardPositive)
    for (auto& t : out) std::swap(t[1], t[2]);
  return out;
}

}  // namespace detail

IsoTable generate_table(const cells::Cell& cell, const GenerateOptions& options) {
  const detail::CellGeometry geo(cell);
  const int n = cell.num_vertices();
  if (n > 12) throw std::invalid_argument("generate_table: at most 12 cell vertices (3^12 entries)");
  IsoTable t;
  t.cell = cell;
  t.labels = options.labels;
  t.orientation = options.orientation;
  if (options.labels == Labels::Ternary)
    for (int v = 0; v < n; ++v) t.iso_vertices.push_back({IsoVertex::Kind::Vertex, v});
  for (int e = 0; e < cell.num_edges(); ++e) t.iso_vertices.push_back({IsoVertex::Kind::Edge, e});

  const std::size_t entries = num_entries(options.labels, n);
  std::vector<std::vector<Triangle>> per(entries);
  const auto run = [&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, entries, 64), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t e = r.begin(); e != r.end(); ++e) {
        const auto labels = entry_labels(options.labels, e, n);
        per[e] = detail::patch(geo, labels, options.orientation);
        if (options.labels == Labels::Binary)
          for (auto& tri : per[e])
            for (auto& id : tri) id = static_cast<std::uint8_t>(id - n);  // binary: edge iso-vertices only
      }
    });
  };
  with_threads(options.threads, run);  // an arena of its own (core/threads.hpp)
  t.offsets.resize(entries + 1, 0);
  for (std::size_t e = 0; e < entries; ++e) t.offsets[e + 1] = t.offsets[e] + static_cast<std::uint32_t>(per[e].size());
  t.triangles.reserve(t.offsets.back());
  for (auto& p : per) t.triangles.insert(t.triangles.end(), p.begin(), p.end());
  return t;
}

}  // namespace snapmc::tablegen
