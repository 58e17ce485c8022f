// A grid meshed slab by slab: the plan, one slab's mesh, and the seam join that makes the slabs'
// outputs the whole grid's (see slabs.hpp for why it is exact).

#include <snapmc/mesher/slabs.hpp>

#include <algorithm>
#include <stdexcept>
#include <string>
#include <tuple>

namespace snapmc::mesher {
namespace {

using i64 = std::int64_t;

SlabRange with_planes(i64 nz, i64 c0, i64 c1) {
  return {c0, c1, std::max<i64>(0, c0 - kSlabGhost), std::min<i64>(nz, c1 + 1 + kSlabGhost)};
}

/// The order of two keys of one z-plane in mesh_grid's output: row j, then kind, then x.
auto seam_order(std::uint64_t key, const std::array<i64, 3>& gd) {
  const auto v = static_cast<i64>(key_vertex(key));
  return std::tuple{(v / gd[0]) % gd[1], key_kind(key), v % gd[0]};
}

}  // namespace

std::vector<SlabRange> plan_slabs(i64 nz, i64 cells) { return plan_slabs(nz, cells, 0, std::max<i64>(nz - 1, 0)); }

std::vector<SlabRange> plan_slabs(i64 nz, i64 cells, i64 first, i64 end) {
  if (cells < 1) throw std::invalid_argument("plan_slabs: a slab needs at least one cell plane, got " + std::to_string(cells));
  std::vector<SlabRange> out;
  for (i64 c0 = first; c0 < end || out.empty(); c0 += cells) out.push_back(with_planes(nz, c0, std::min(end, c0 + cells)));
  return out;
}

std::vector<SlabRange> split_slabs(i64 nz, int parts) {
  if (parts < 1) throw std::invalid_argument("split_slabs: needs at least one part");
  std::vector<SlabRange> out;
  const i64 n = std::max<i64>(nz - 1, 0);
  i64 c0 = 0;
  for (int p = 0; p < parts; ++p) {
    const i64 c1 = c0 + n / parts + (p < n % parts ? 1 : 0);
    out.push_back(with_planes(nz, c0, c1));
    c0 = c1;
  }
  return out;
}

SlabMesh mesh_slab(const VolumeInfo& info, const SlabRange& r, std::span<const std::byte> planes,
                   const GridMeshOptions& options) {
  SlabMesh out;
  if (r.c1 <= r.c0) return out;  // an empty slab (more processes than cell planes): `planes` unread
  const i64 nplanes = r.p1 - r.p0;
  if (static_cast<i64>(planes.size()) != nplanes * info.plane_bytes())
    throw std::invalid_argument("mesh_slab: " + std::to_string(planes.size()) + " bytes for " +
                                std::to_string(nplanes) + " planes");
  const VolumeView view{{info.dims[0], info.dims[1], nplanes}, info.spacing, info.origin, scalar_span(info.type, planes)};
  GridMeshOptions o = options;
  o.block.offset = {0, 0, r.p0};
  o.block.global_dims = info.dims;
  o.block.ghost = kSlabGhost;
  o.block.ghost_below = {-1, -1, static_cast<int>(r.c0 - r.p0)};
  o.block.ghost_above = {-1, -1, static_cast<int>(r.p1 - 1 - r.c1)};
  o.vertex_keys = &out.keys;
  out.mesh = mesh_grid(view, o, &out.stats);
  // rows are in z order: the first plane's rows first, the last plane's last
  const auto z_is = [&](i64 z) { return [&, z](std::uint64_t k) { return key_plane(k, info.dims) == z; }; };
  const bool below = r.c0 > 0, above = r.c1 < info.dims[2] - 1;
  out.seam_below = below ? static_cast<std::size_t>(std::find_if_not(out.keys.begin(), out.keys.end(), z_is(r.c0)) - out.keys.begin()) : 0;
  out.seam_above = above ? static_cast<std::size_t>(std::find_if(out.keys.begin() + static_cast<std::ptrdiff_t>(out.seam_below), out.keys.end(), z_is(r.c1)) - out.keys.begin())
                         : out.keys.size();
  return out;
}

SeamVertices seam_above(const SlabMesh& slab) {
  const auto b = static_cast<std::ptrdiff_t>(slab.seam_above);
  SeamVertices s;
  s.keys.assign(slab.keys.begin() + b, slab.keys.end());
  s.points.assign(slab.mesh.points.begin() + b, slab.mesh.points.end());
  if (!slab.mesh.normals.empty()) s.normals.assign(slab.mesh.normals.begin() + b, slab.mesh.normals.end());
  return s;
}

std::vector<std::uint32_t> join_seam(const SeamVertices& below, SlabMesh& slab, const std::array<i64, 3>& gd,
                                     std::vector<std::uint32_t>* slab_seam_moved_to) {
  const std::size_t nb = slab.seam_below, n = slab.keys.size();
  const bool normals = !slab.mesh.normals.empty() || (n == 0 && !below.normals.empty());
  std::vector<std::uint64_t> keys;
  std::vector<Point3> points;
  std::vector<std::array<float, 3>> nrm;
  std::vector<std::uint32_t> from_below(below.keys.size()), from_slab(nb);  // new index of each seam vertex
  keys.reserve(nb + below.keys.size());
  std::size_t a = 0, b = 0;
  while (a < below.keys.size() || b < nb) {
    const bool take_a = b == nb || (a < below.keys.size() && seam_order(below.keys[a], gd) <= seam_order(slab.keys[b], gd));
    const bool same = take_a && b < nb && below.keys[a] == slab.keys[b];
    if (same && (below.points[a] != slab.mesh.points[b] || (normals && below.normals[a] != slab.mesh.normals[b])))
      throw std::logic_error("join_seam: the two slabs disagree on a seam vertex");
    const auto id = static_cast<std::uint32_t>(keys.size());
    if (take_a) {
      keys.push_back(below.keys[a]);
      points.push_back(below.points[a]);
      if (normals) nrm.push_back(below.normals[a]);
      from_below[a++] = id;
      if (same) from_slab[b++] = id;
    } else {
      keys.push_back(slab.keys[b]);
      points.push_back(slab.mesh.points[b]);
      if (normals) nrm.push_back(slab.mesh.normals[b]);
      from_slab[b++] = id;
    }
  }
  const auto shift = static_cast<std::uint32_t>(keys.size() - nb);
  for (auto& t : slab.mesh.triangles)
    for (auto& v : t) v = v < nb ? from_slab[v] : v + shift;
  keys.insert(keys.end(), slab.keys.begin() + static_cast<std::ptrdiff_t>(nb), slab.keys.end());
  points.insert(points.end(), slab.mesh.points.begin() + static_cast<std::ptrdiff_t>(nb), slab.mesh.points.end());
  if (normals && !slab.mesh.normals.empty())
    nrm.insert(nrm.end(), slab.mesh.normals.begin() + static_cast<std::ptrdiff_t>(nb), slab.mesh.normals.end());
  slab.seam_above += shift;
  slab.seam_below = keys.size() - (n - nb);
  slab.keys = std::move(keys);
  slab.mesh.points = std::move(points);
  slab.mesh.normals = std::move(nrm);
  if (slab_seam_moved_to) *slab_seam_moved_to = std::move(from_slab);
  return from_below;
}

void add_stats(GridMeshStats& t, const GridMeshStats& p) {
  t.triangles += p.triangles;
  t.vertices += p.vertices;
  t.snapped_vertices += p.snapped_vertices;
  t.skipped_nonfinite_cells += p.skipped_nonfinite_cells;
  t.duplicate_pairs += p.duplicate_pairs;
  t.boundary_triangles += p.boundary_triangles;
  t.protected_components += p.protected_components;
  t.reconnected_components += p.reconnected_components;
  t.protected_vertices += p.protected_vertices;
  t.lifted_vertices += p.lifted_vertices;
  t.label_s += p.label_s;
  t.snap_s += p.snap_s;
  t.count_s += p.count_s;
  t.prefix_s += p.prefix_s;
  t.write_s += p.write_s;
  t.position_s += p.position_s;
  t.normals_s += p.normals_s;
  t.mesh_s += p.mesh_s;
}

}  // namespace snapmc::mesher
