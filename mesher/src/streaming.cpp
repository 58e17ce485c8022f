// Out-of-core meshing: read a slab's planes (keeping the planes it shares with the previous slab),
// mesh it, join the previous slab's seam into it, hand its owned vertices and the previous slab's
// triangles to the sink. See streaming.hpp and slabs.hpp.

#include <snapmc/mesher/streaming.hpp>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <snapmc/mesher/slabs.hpp>
#include <snapmc/mesher/value_range.hpp>

namespace snapmc::mesher {
namespace {

using i64 = std::int64_t;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

/// The vertex planes of the current slab, read forward only: planes shared with the previous
/// slab are moved to the front, the others read from the source.
class PlaneWindow {
 public:
  PlaneWindow(PlaneSource& source, i64 max_planes)
      : source_(source), plane_(source.info().plane_bytes()),
        bytes_(static_cast<std::size_t>(max_planes * plane_)) {}

  /// Planes [p0, p1) (p0 and p1 never decrease from call to call).
  std::span<const std::byte> load(i64 p0, i64 p1, double& read_s) {
    const i64 keep0 = std::max(p0, first_), keep1 = std::min(p1, end_);
    if (keep1 > keep0 && keep0 > first_)
      std::memmove(bytes_.data(), bytes_.data() + (keep0 - first_) * plane_, static_cast<std::size_t>((keep1 - keep0) * plane_));
    const i64 have = keep1 > keep0 ? keep1 - keep0 : 0;
    const i64 from = p0 + have;
    if (p1 > from) {
      const auto t0 = Clock::now();
      source_.read_planes(from, p1, std::span(bytes_.data() + have * plane_, static_cast<std::size_t>((p1 - from) * plane_)));
      read_s += seconds_since(t0);
    }
    first_ = p0;
    end_ = p1;
    return {bytes_.data(), static_cast<std::size_t>((p1 - p0) * plane_)};
  }

 private:
  PlaneSource& source_;
  i64 plane_;
  std::vector<std::byte> bytes_;
  i64 first_ = 0, end_ = 0;  ///< planes [first_, end_) are at the front of bytes_
};

/// Output ids of a slab's vertices: its own from `base`, its top seam's from the slab above.
std::vector<std::uint32_t> output_ids(const SlabMesh& s, std::uint64_t base, std::uint64_t above_base,
                                      const std::vector<std::uint32_t>& in_above) {
  std::vector<std::uint32_t> ids(s.keys.size());
  for (std::size_t i = 0; i < s.seam_above; ++i) ids[i] = static_cast<std::uint32_t>(base + i);
  for (std::size_t i = s.seam_above; i < ids.size(); ++i)
    ids[i] = static_cast<std::uint32_t>(above_base + in_above[i - s.seam_above]);
  return ids;
}

/// The finite range of the planes slab `r` owns: [c0, c1), and c1 too where it is the grid's last.
std::optional<std::pair<double, double>> owned_planes_range(const VolumeInfo& info, const SlabRange& r,
                                                            std::span<const std::byte> planes, bool last, int threads) {
  const i64 k0 = r.c0, k1 = r.c1 + (last ? 1 : 0);
  const auto pb = static_cast<std::size_t>(info.plane_bytes());
  const VolumeView v{{info.dims[0], info.dims[1], k1 - k0}, info.spacing, info.origin,
                     scalar_span(info.type, planes.subspan(static_cast<std::size_t>(k0 - r.p0) * pb,
                                                           static_cast<std::size_t>(k1 - k0) * pb))};
  return finite_value_range(v, threads);
}

void widen(std::optional<std::pair<double, double>>& acc, const std::optional<std::pair<double, double>>& r) {
  if (!r) return;
  if (!acc) acc = r;
  else acc = std::pair{std::min(acc->first, r->first), std::max(acc->second, r->second)};
}

void check_options(const GridMeshOptions& o) {
  if (o.keep_components)
    throw std::invalid_argument("mesh_grid_streamed: keep_components needs the whole grid in memory");
  if (o.cell_mask) throw std::invalid_argument("mesh_grid_streamed: a cell mask needs the whole grid in memory");
}

}  // namespace

i64 slab_bytes(const VolumeInfo& info, i64 cells) {
  const i64 planes = cells + 1 + 2 * kSlabGhost;
  const double per_vertex = scalar_type_size(info.type) + 0.75;
  return static_cast<i64>(per_vertex * static_cast<double>(planes * info.plane_points()));
}

i64 slab_cells_for(const VolumeInfo& info, i64 budget) {
  i64 lo = 1, hi = std::max<i64>(1, info.dims[2] - 1);
  while (lo < hi) {  // the largest c with slab_bytes(c) <= budget
    const i64 mid = lo + (hi - lo + 1) / 2;
    if (slab_bytes(info, mid) <= budget) lo = mid;
    else hi = mid - 1;
  }
  return lo;
}

GridMeshStats mesh_grid_streamed(PlaneSource& source, const GridMeshOptions& options, const StreamOptions& stream,
                                 SurfaceSink& sink, StreamStats* stats) {
  const auto t_start = Clock::now();
  check_options(options);
  const VolumeInfo& info = source.info();
  const i64 last = std::max<i64>(0, info.dims[2] - 1);
  const i64 cells = std::min(std::max<i64>(1, last),  // a huge --slab is the whole grid, and cannot overflow
                             stream.slab_cells > 0 ? stream.slab_cells : slab_cells_for(info, stream.memory_limit));
  const i64 first = stream.first_cell_plane, end = stream.end_cell_plane < 0 ? last : stream.end_cell_plane;
  if (first < 0 || first > end || end > last)
    throw std::invalid_argument("mesh_grid_streamed: cell planes [" + std::to_string(first) + ", " + std::to_string(end) +
                                ") outside the grid's [0, " + std::to_string(last) + ")");
  const std::vector<SlabRange> slabs = plan_slabs(info.dims[2], cells, first, end);
  StreamStats ss;
  ss.slabs = static_cast<i64>(slabs.size());
  ss.slab_cells = cells;
  ss.slab_bytes = slab_bytes(info, cells);
  GridMeshOptions o = options;
  o.progress = {};
  GridMeshStats total;
  if (slabs.front().c1 <= slabs.front().c0) {  // an empty range (more processes than cell planes)
    if (stats) *stats = ss;
    return {};
  }
  PlaneWindow window(source, std::min(info.dims[2], cells + 1 + 2 * kSlabGhost));
  SlabMesh prev;
  SeamVertices seam;
  std::uint64_t prev_base = 0, base = 0;
  for (std::size_t s = 0; s < slabs.size(); ++s) {
    const SlabRange& r = slabs[s];
    const std::span<const std::byte> planes = window.load(r.p0, r.p1, ss.read_s);
    widen(ss.value_range, owned_planes_range(info, r, planes, r.c1 == last, o.threads));
    SlabMesh cur = mesh_slab(info, r, planes, o);
    const std::vector<std::uint32_t> in_cur = join_seam(seam, cur, info.dims);
    if (s + 1 == slabs.size()) cur.seam_above = cur.keys.size();  // the last slab owns its top plane
    if (base + cur.seam_above > std::numeric_limits<std::uint32_t>::max())
      throw std::length_error("mesh_grid_streamed: more than 2^32-1 vertices");
    const auto t_write = Clock::now();
    const auto owned = static_cast<std::ptrdiff_t>(cur.seam_above);
    if (stream.vertex_keys) stream.vertex_keys({cur.keys.data(), cur.seam_above});
    sink.vertices({cur.mesh.points.data(), cur.seam_above},
                  cur.mesh.normals.empty() ? std::span<const std::array<float, 3>>{}
                                           : std::span<const std::array<float, 3>>(cur.mesh.normals.data(), cur.seam_above));
    if (s > 0) sink.triangles(prev.mesh, output_ids(prev, prev_base, base, in_cur));
    ss.write_s += seconds_since(t_write);
    add_stats(total, cur.stats);
    seam = seam_above(cur);
    prev = std::move(cur);
    prev_base = base;
    base += static_cast<std::uint64_t>(owned);
    if (stream.progress) stream.progress(static_cast<double>(r.c1 - first) / static_cast<double>(std::max<i64>(1, end - first)));
  }
  const auto t_write = Clock::now();
  sink.triangles(prev.mesh, output_ids(prev, prev_base, base, {}));
  ss.write_s += seconds_since(t_write);
  total.vertices = base;
  total.mesh_s = seconds_since(t_start);
  if (stats) *stats = ss;
  return total;
}

}  // namespace snapmc::mesher
