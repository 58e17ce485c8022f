// After the passes, with a cell mask: the vertices no triangle uses go. Every bipolar edge gets
// its id in the count pass whatever the cells around it are, so an edge only masked-out cells
// touch is a crossing without a triangle; this pass removes those, keeping the vertex order.

#include <atomic>

#include "grid/passes.hpp"

namespace snapmc::mesher::grid {

void drop_unused_vertices(SurfaceMesh& mesh, std::vector<u64>* keys) {
  const i64 nv = static_cast<i64>(mesh.points.size()), nt = static_cast<i64>(mesh.triangles.size());
  std::vector<std::uint32_t> id(static_cast<std::size_t>(nv), 0);  // 1 = used, then the new id + 1
  tbb::parallel_for(tbb::blocked_range<i64>(0, nt, 1 << 14), [&](const tbb::blocked_range<i64>& r) {
    for (i64 t = r.begin(); t != r.end(); ++t)
      for (const std::uint32_t v : mesh.triangles[static_cast<std::size_t>(t)])
        std::atomic_ref<std::uint32_t>(id[v]).store(1, std::memory_order_relaxed);
  });
  std::uint32_t next = 0;
  for (auto& x : id) x = x ? ++next : 0;
  if (static_cast<i64>(next) == nv) return;
  tbb::parallel_for(tbb::blocked_range<i64>(0, nt, 1 << 14), [&](const tbb::blocked_range<i64>& r) {
    for (i64 t = r.begin(); t != r.end(); ++t)
      for (auto& v : mesh.triangles[static_cast<std::size_t>(t)]) v = id[v] - 1;
  });
  const auto compact = [&](auto& a) {
    if (a.empty()) return;
    for (i64 v = 0; v < nv; ++v)
      if (id[static_cast<std::size_t>(v)]) a[id[static_cast<std::size_t>(v)] - 1] = a[static_cast<std::size_t>(v)];
    a.resize(next);
  };
  compact(mesh.points);
  compact(mesh.normals);
  if (keys) compact(*keys);
}

}  // namespace snapmc::mesher::grid
