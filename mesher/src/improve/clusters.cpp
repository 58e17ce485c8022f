// The region split into independent clusters, so the sweeps can run on them in parallel.
#include "local_mesh.hpp"

#include <numeric>

namespace snapmc::mesher::improve_detail {

namespace {

std::uint32_t find(std::vector<std::uint32_t>& parent, std::uint32_t x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

void unite(std::vector<std::uint32_t>& parent, std::uint32_t a, std::uint32_t b) {
  a = find(parent, a), b = find(parent, b);
  if (a != b) parent[std::max(a, b)] = std::min(a, b);  // the smaller id is the root: a fixed rule
}

}  // namespace

std::vector<std::vector<std::uint32_t>> split_by_cluster(const LocalMesh& m, const std::vector<std::uint32_t>& work) {
  const auto nv = static_cast<std::uint32_t>(m.pos.size());
  std::vector<std::uint32_t> parent(nv);
  std::iota(parent.begin(), parent.end(), 0u);
  const auto active = [&](std::uint32_t v) { return (m.flags[v] & kActive) != 0; };
  for (const Tri& q : m.tri) {
    std::uint32_t first = kNone;
    for (const auto v : q)
      if (active(v)) {
        if (first == kNone) first = v;
        else unite(parent, first, v);
      }
  }
  for (std::uint32_t v = 0; v < nv; ++v)
    if (active(v) && m.twin[v] != v) unite(parent, v, m.twin[v]);
  // One list per cluster, in the order of their first bad triangle; each list in slot order.
  std::vector<std::uint32_t> list_of(nv, kNone);
  std::vector<std::vector<std::uint32_t>> lists;
  for (const auto t : work) {
    std::uint32_t root = kNone;
    for (const auto v : m.tri[t])
      if (active(v)) {
        root = find(parent, v);
        break;
      }
    if (root == kNone) continue;  // not a triangle any operation may change
    if (list_of[root] == kNone) list_of[root] = static_cast<std::uint32_t>(lists.size()), lists.emplace_back();
    lists[list_of[root]].push_back(t);
  }
  return lists;
}

}  // namespace snapmc::mesher::improve_detail
