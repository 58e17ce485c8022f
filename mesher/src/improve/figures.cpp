// Angle figures of a whole mesh: of the input (keeping each block's figures, and listing the bad
// triangles) and of the output (measuring again only the blocks the pass changed).
#include "local_mesh.hpp"

#include <algorithm>
#include <stdexcept>

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

namespace snapmc::mesher::improve_detail {

namespace {

constexpr std::size_t kBlock = 1 << 14;
static_assert(kBlock % kFigureBlock == 0);

void add(AngleFigures& f, const Cosines& k, double cos_target, double c20, double c30) {
  f.max_cos_min = std::max(f.max_cos_min, k.max_cos);
  f.min_cos_max = std::min(f.min_cos_max, k.min_cos);
  f.below20 += k.max_cos > c20, f.below30 += k.max_cos > c30, f.below_target += k.max_cos > cos_target;
}

AngleFigures join(AngleFigures a, const AngleFigures& b) {
  a.max_cos_min = std::max(a.max_cos_min, b.max_cos_min);
  a.min_cos_max = std::min(a.min_cos_max, b.min_cos_max);
  a.below20 += b.below20, a.below30 += b.below30, a.below_target += b.below_target;
  return a;
}

/// fn(block, figures) over blocks of kBlock triangles in parallel, figures joined.
template <class Fn>
AngleFigures over_blocks(std::size_t n, Fn&& fn) {
  const std::size_t blocks = (n + kBlock - 1) / kBlock;
  return tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, blocks, 1), AngleFigures{},
      [&](const tbb::blocked_range<std::size_t>& r, AngleFigures f) {
        for (std::size_t b = r.begin(); b != r.end(); ++b) fn(b, f);
        return f;
      },
      join);
}

}  // namespace

AngleFigures input_figures(const SurfaceMesh& mesh, double cos_target, std::vector<std::uint32_t>& bad,
                           BlockFigures& blocks) {
  const double c20 = cos_deg(20), c30 = cos_deg(30);
  const std::size_t n = mesh.triangles.size(), np = mesh.points.size();
  blocks.assign((n + kFigureBlock - 1) / kFigureBlock, AngleFigures{});
  std::vector<std::vector<std::uint32_t>> lists((n + kBlock - 1) / kBlock);
  std::vector<std::uint8_t> bad_index(lists.size(), 0);
  const AngleFigures f = over_blocks(n, [&](std::size_t b, AngleFigures& a) {
    for (std::size_t t = b * kBlock; t < std::min(n, (b + 1) * kBlock); ++t) {
      const auto& q = mesh.triangles[t];
      if (q[0] >= np || q[1] >= np || q[2] >= np) {
        bad_index[b] = 1;
        continue;
      }
      // Repeated indices: not a triangle the pass can shape; it is reported, never touched.
      const Cosines k = angle_cosines(mesh.points[q[0]], mesh.points[q[1]], mesh.points[q[2]]);
      add(blocks[t / kFigureBlock], k, cos_target, c20, c30);  // (kBlock is a multiple of kFigureBlock)
      if (k.max_cos > cos_target) lists[b].push_back(static_cast<std::uint32_t>(t));
    }
    for (std::size_t s = b * kBlock / kFigureBlock; s < std::min(blocks.size(), (b + 1) * kBlock / kFigureBlock); ++s)
      a = join(a, blocks[s]);
  });
  if (std::find(bad_index.begin(), bad_index.end(), 1) != bad_index.end())
    throw std::invalid_argument("improve_mesh: a triangle index is out of range");
  for (const auto& l : lists) bad.insert(bad.end(), l.begin(), l.end());
  return f;
}

AngleFigures output_figures(const SurfaceMesh& mesh, double cos_target, const BlockFigures& blocks,
                            const std::vector<std::uint8_t>& changed) {
  const double c20 = cos_deg(20), c30 = cos_deg(30);
  const std::size_t n = mesh.triangles.size();
  return over_blocks(n, [&](std::size_t b, AngleFigures& a) {
    for (std::size_t s = b * kBlock / kFigureBlock; s < std::min(blocks.size(), (b + 1) * kBlock / kFigureBlock); ++s) {
      const std::size_t lo = s * kFigureBlock, hi = std::min(n, lo + kFigureBlock);
      if (std::find(changed.begin() + lo, changed.begin() + hi, 1) == changed.begin() + hi) {
        a = join(a, blocks[s]);
        continue;
      }
      for (std::size_t t = lo; t < hi; ++t) {
        const auto& q = mesh.triangles[t];
        if (q[0] == kNone) continue;  // removed by a collapse
        add(a, angle_cosines(mesh.points[q[0]], mesh.points[q[1]], mesh.points[q[2]]), cos_target, c20, c30);
      }
    }
  });
}

}  // namespace snapmc::mesher::improve_detail
