// The naive reference grid mesher (see reference_mesher.hpp). Every rule below is the one stated
// in grid_mesher.hpp; comments quote the part of it each step implements.

#include "reference_mesher.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>
#include <variant>

#include <snapmc/core/label.hpp>
#include <snapmc/mesher/snap_rule.hpp>

namespace reftest {

using namespace snapmc;
using Idx = std::array<std::int64_t, 3>;
using Dup = mesher::GridMeshOptions::Duplicates;

ReferenceMesh reference_mesh_grid(const Volume& vol, const mesher::GridMeshOptions& o) {
  if (o.table == nullptr) throw std::invalid_argument("reference mesher: no table");
  const tablegen::IsoTable& table = *o.table;
  const bool ternary = table.labels == tablegen::Labels::Ternary;
  const Idx n = vol.dims;
  const Idx stride{1, n[0], n[0] * n[1]};
  const double iso = o.isovalue;
  auto id = [&](const Idx& c) { return c[0] + n[0] * (c[1] + n[1] * c[2]); };
  auto coords = [&](std::int64_t g) { return Idx{g % n[0], (g / n[0]) % n[1], g / (n[0] * n[1])}; };
  auto inside = [&](const Idx& c) { return c[0] >= 0 && c[1] >= 0 && c[2] >= 0 && c[0] < n[0] && c[1] < n[1] && c[2] < n[2]; };
  ReferenceMesh out;
  auto& st = out.stats;

  // 1. labels: exact comparison with the isovalue, a fourth label for NaN/Inf. Classic MC ('=' counted as '+').
  std::vector<double> f(static_cast<std::size_t>(vol.num_points()));
  std::visit([&](const auto& a) { for (std::size_t i = 0; i < f.size(); ++i) f[i] = static_cast<double>(a[i]); },
             vol.values);
  std::vector<unsigned> orig(f.size());
  for (std::size_t i = 0; i < f.size(); ++i)
    orig[i] = !std::isfinite(f[i]) ? kInvalidCode : f[i] < iso ? kNegCode : f[i] > iso || !ternary ? kPosCode : kZeroCode;

  // An edge crossing: origin + (g + t)·spacing along the axis, t from the lower endpoint.
  auto grid_point = [&](const Idx& c) {
    Point3 p;
    for (int b = 0; b < 3; ++b) p[b] = vol.origin[b] + static_cast<double>(c[b]) * vol.spacing[b];
    return p;
  };
  auto crossing = [&](std::int64_t lo, int axis) {
    const Idx c = coords(lo);
    Point3 p = grid_point(c);
    const double t = mesher::snap::crossing_fraction(iso, f[lo], f[lo + stride[axis]]);
    p[axis] = vol.origin[axis] + (static_cast<double>(c[axis]) + t) * vol.spacing[axis];
    return p;
  };

  // 2. SnapMC from the original labels and values: decisions by `qualifies` over the incident
  // bipolar edges, the winner among the qualifying crossings by `beats`.
  std::vector<unsigned> label = orig;
  std::map<std::int64_t, Point3> snapped;  // grid vertex -> its winning crossing
  if (o.snap > 0)
    for (std::int64_t u = 0; u < static_cast<std::int64_t>(f.size()); ++u) {
      if (orig[u] != kNegCode && orig[u] != kPosCode) continue;
      double best = std::numeric_limits<double>::infinity();
      std::uint64_t best_other = std::numeric_limits<std::uint64_t>::max();
      Point3 best_pos{};
      for (int a = 0; a < 3; ++a)
        for (int dir : {-1, 1}) {
          Idx cw = coords(u);
          cw[a] += dir;
          if (!inside(cw)) continue;
          const std::int64_t w = id(cw);
          if (!bipolar(orig[u], orig[w])) continue;
          const double L = vol.spacing[a];
          if (!mesher::snap::qualifies(iso, f[u], f[w], dir > 0, L, o.snap)) continue;
          const double d = mesher::snap::crossing_distance(iso, f[u], f[w], dir > 0, L);
          if (mesher::snap::beats(d, static_cast<std::uint64_t>(w), best, best_other))
            best = d, best_other = static_cast<std::uint64_t>(w), best_pos = crossing(dir > 0 ? u : w, a);
        }
      if (best_other != std::numeric_limits<std::uint64_t>::max()) label[u] = kZeroCode, snapped[u] = best_pos, ++st.snapped_vertices;
    }

  // Cube corner j = base + (j&1, (j>>1)&1, (j>>2)&1); face 2a+s holds the corners with bit a == s.
  auto corner = [&](const Idx& base, int j) { return id({base[0] + (j & 1), base[1] + ((j >> 1) & 1), base[2] + ((j >> 2) & 1)}); };
  auto iso_in_face = [&](int iv, int face) {
    const auto& v = table.iso_vertices[iv];
    const int a = face / 2, s = face % 2;
    if (v.kind == tablegen::IsoVertex::Kind::Vertex) return ((v.index >> a) & 1) == s;
    const auto& e = table.cell.edges[v.index];
    return ((e[0] >> a) & 1) == s && ((e[1] >> a) & 1) == s;
  };
  auto flat_face = [&](std::size_t entry) {  // the face holding the whole patch, or -1
    if (table.entry(entry).empty()) return -1;
    for (int face = 0; face < 6; ++face)
      if (std::ranges::all_of(table.entry(entry), [&](const auto& t) { return std::ranges::all_of(t, [&](int iv) { return iso_in_face(iv, face); }); }))
        return face;
    return -1;
  };
  // Iso-vertex keys: a grid vertex ('=' or snapped), or a grid edge (lower endpoint, axis).
  std::map<std::uint64_t, std::uint32_t> ids;
  auto add = [&](std::uint64_t key) {
    const auto [it, fresh] = ids.emplace(key, static_cast<std::uint32_t>(out.keys.size()));
    const auto g = static_cast<std::int64_t>(mesher::key_vertex(key));
    const int kind = mesher::key_kind(key);
    if (fresh) out.keys.push_back(key), out.mesh.points.push_back(kind ? crossing(g, kind - 1) : snapped.count(g) ? snapped[g] : grid_point(coords(g)));
    return it->second;
  };
  auto vertex = [&](const Idx& base, int iv) {
    const auto& v = table.iso_vertices[iv];
    if (v.kind == tablegen::IsoVertex::Kind::Vertex) return add(mesher::grid_vertex_key(static_cast<std::uint64_t>(corner(base, v.index)), 0));
    const auto [p, q] = table.cell.edges[v.index];  // p < q: p is the lower endpoint
    return add(mesher::grid_vertex_key(static_cast<std::uint64_t>(corner(base, p)), 1 + std::countr_zero(unsigned(p ^ q))));
  };

  // 3. one cube at a time: entry Σ label·3^j (binary Σ ['+']·2^j); cells touching a NaN/Inf skipped.
  const Idx nc{n[0] - 1, n[1] - 1, n[2] - 1};  // cells per axis
  std::map<std::int64_t, std::pair<std::size_t, int>> cell_entry;  // cell base id -> (entry, flat face)
  for (std::int64_t k = 0; k < nc[2]; ++k)
    for (std::int64_t j = 0; j < nc[1]; ++j)
      for (std::int64_t i = 0; i < nc[0]; ++i) {
        std::size_t entry = 0, w = 1;
        bool finite = true;
        for (int c = 0; c < 8; ++c, w *= ternary ? 3 : 2) {
          const unsigned l = label[corner({i, j, k}, c)];
          finite = finite && l != kInvalidCode;
          entry += w * (ternary ? l : (l == kPosCode ? 1 : 0));
        }
        if (!finite) ++st.skipped_nonfinite_cells;
        else cell_entry[id({i, j, k})] = {entry, ternary ? flat_face(entry) : -1};
      }
  auto on_boundary = [&](const Idx& base, int face) { return face % 2 ? base[face / 2] == nc[face / 2] - 1 : base[face / 2] == 0; };
  for (const auto& [cid, ef] : cell_entry) {
    const Idx base = coords(cid);
    const auto [entry, flat] = ef;
    // Duplicates: a flat cell pairs with the cell across its flat face if that one is flat on it
    // too (KeepOne keeps the lower cell's) or, on the global boundary, with the square's boundary
    // triangles (KeepOne keeps the cell's).
    bool drop = false;
    if (flat >= 0 && !on_boundary(base, flat)) {
      Idx other = base;
      other[flat / 2] += flat % 2 ? 1 : -1;
      const auto it = cell_entry.find(id(other));
      const bool paired = it != cell_entry.end() && it->second.second == (flat ^ 1);
      if (paired && flat % 2) st.duplicate_pairs += table.entry(entry).size();
      drop = paired && (o.duplicates == Dup::DropBoth || (o.duplicates == Dup::KeepOne && flat % 2 == 0));
    } else if (flat >= 0) {
      drop = o.boundary_triangles && o.duplicates == Dup::DropBoth;
    }
    if (!drop)
      for (const auto& t : table.entry(entry)) out.mesh.triangles.push_back({vertex(base, t[0]), vertex(base, t[1]), vertex(base, t[2])});
    // §5: a square of the global boundary with four '=' or three '=' and one '-' gets the in-face
    // triangles of the entry (square's labels, the other four corners '-'), reversed. Not in
    // grid_mesher.hpp, settled from the code: a square whose cell is skipped (a NaN/Inf corner on
    // the far face) gets none, like the cell.
    for (int face = 0; face < 6 && o.boundary_triangles && ternary; ++face) {
      if (!on_boundary(base, face)) continue;
      std::size_t bentry = 0, w = 1;
      int zeros = 0, negs = 0;
      for (int j = 0; j < 8; ++j, w *= 3) {
        if (((j >> (face / 2)) & 1) != face % 2) continue;
        const unsigned l = label[corner(base, j)];
        zeros += l == kZeroCode, negs += l == kNegCode, bentry += w * l;
      }
      if (!(zeros == 4 || (zeros == 3 && negs == 1))) continue;
      if (face == flat) st.duplicate_pairs += table.entry(entry).size();
      if (face == flat && o.duplicates != Dup::KeepBoth) continue;
      for (const auto& t : table.entry(bentry))
        if (iso_in_face(t[0], face) && iso_in_face(t[1], face) && iso_in_face(t[2], face))
          out.mesh.triangles.push_back({vertex(base, t[0]), vertex(base, t[2]), vertex(base, t[1])}), ++st.boundary_triangles;
    }
  }
  // Every bipolar grid edge is an iso-vertex ("used '=' vertices, bipolar x/y/z edges"), even one
  // whose cells are all skipped for a NaN/Inf corner: such crossings are unreferenced vertices.
  for (std::int64_t g = 0; g < static_cast<std::int64_t>(f.size()); ++g)
    for (int a = 0; a < 3; ++a) {
      Idx c = coords(g);
      ++c[a];
      if (inside(c) && bipolar(label[g], label[id(c)])) add(mesher::grid_vertex_key(static_cast<std::uint64_t>(g), 1 + a));
    }
  st.triangles = out.mesh.triangles.size();
  st.vertices = out.mesh.points.size();
  return out;
}

}  // namespace reftest
