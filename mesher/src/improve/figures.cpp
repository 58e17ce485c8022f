// Angle figures of a whole mesh, and the list of its bad triangles: one parallel pass.
#include "local_mesh.hpp"

#include <algorithm>
#include <stdexcept>

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

namespace snapmc::mesher::improve_detail {

AngleFigures angle_figures(const SurfaceMesh& mesh, double cos_target, std::vector<std::uint32_t>* bad, bool skip_dead) {
  const double c20 = cos_deg(20), c30 = cos_deg(30);
  const std::size_t n = mesh.triangles.size(), np = mesh.points.size();
  constexpr std::size_t kBlock = 1 << 14;
  const std::size_t blocks = (n + kBlock - 1) / kBlock;
  std::vector<std::vector<std::uint32_t>> lists(bad ? blocks : 0);
  struct Acc {
    AngleFigures f;
    bool bad_index = false;
  };
  const auto join = [](Acc a, const Acc& b) {
    a.f.max_cos_min = std::max(a.f.max_cos_min, b.f.max_cos_min);
    a.f.min_cos_max = std::min(a.f.min_cos_max, b.f.min_cos_max);
    a.f.below20 += b.f.below20, a.f.below30 += b.f.below30, a.f.below_target += b.f.below_target;
    a.bad_index = a.bad_index || b.bad_index;
    return a;
  };
  const Acc acc = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, blocks, 1), Acc{},
      [&](const tbb::blocked_range<std::size_t>& r, Acc a) {
        for (std::size_t b = r.begin(); b != r.end(); ++b)
          for (std::size_t t = b * kBlock; t < std::min(n, (b + 1) * kBlock); ++t) {
            const auto& q = mesh.triangles[t];
            if (skip_dead && q[0] == kNone) continue;
            if (q[0] >= np || q[1] >= np || q[2] >= np) {
              a.bad_index = true;
              continue;
            }
            // Repeated indices: not a triangle the pass can shape; it is reported, never touched.
            const Shape s = shape(mesh.points[q[0]], mesh.points[q[1]], mesh.points[q[2]]);
            a.f.max_cos_min = std::max(a.f.max_cos_min, s.max_cos);
            a.f.min_cos_max = std::min(a.f.min_cos_max, s.min_cos);
            a.f.below20 += s.max_cos > c20, a.f.below30 += s.max_cos > c30;
            if (s.max_cos > cos_target) {
              ++a.f.below_target;
              if (bad) lists[b].push_back(static_cast<std::uint32_t>(t));
            }
          }
        return a;
      },
      join);
  if (acc.bad_index) throw std::invalid_argument("improve_mesh: a triangle index is out of range");
  if (bad)
    for (const auto& l : lists) bad->insert(bad->end(), l.begin(), l.end());
  return acc.f;
}

}  // namespace snapmc::mesher::improve_detail
