// Combinatorial questions about the local mesh: exact, on indices only.
#include "local_mesh.hpp"

#include <algorithm>

namespace snapmc::mesher::improve_detail {

Tri rotate_to(const Tri& t, std::uint32_t v) {
  if (t[1] == v) return {t[1], t[2], t[0]};
  if (t[2] == v) return {t[2], t[0], t[1]};
  return t;
}

bool edge_pair(const LocalMesh& m, std::uint32_t a, std::uint32_t b, std::uint32_t& first, std::uint32_t& second,
               std::uint32_t& c, std::uint32_t& d) {
  int n_first = 0, n_second = 0;
  for (const auto t : m.star[a]) {
    const Tri r = rotate_to(m.tri[t], a);  // (a, x, y)
    if (r[1] == b) {
      first = t, c = r[2];
      ++n_first;
    } else if (r[2] == b) {
      second = t, d = r[1];
      ++n_second;
    }
  }
  return n_first == 1 && n_second == 1;
}

bool adjacent(const LocalMesh& m, std::uint32_t a, std::uint32_t b) {
  for (const auto t : m.star[a]) {
    const Tri& q = m.tri[t];
    if (q[0] == b || q[1] == b || q[2] == b) return true;
  }
  return false;
}

Fan fan_of(const LocalMesh& m, std::uint32_t v, std::uint32_t (&ends)[2]) {
  thread_local std::vector<std::pair<std::uint32_t, std::uint32_t>> next;  // (x, y) per triangle (v, x, y)
  next.clear();
  for (const auto t : m.star[v]) {
    const Tri r = rotate_to(m.tri[t], v);
    if (r[0] != v || r[1] == v || r[2] == v || r[1] == r[2]) return Fan::kOther;
    next.emplace_back(r[1], r[2]);
  }
  std::sort(next.begin(), next.end());
  for (std::size_t i = 1; i < next.size(); ++i)
    if (next[i].first == next[i - 1].first) return Fan::kOther;  // an edge used twice in one direction
  if (next.empty()) return Fan::kOther;
  const auto find = [&](std::uint32_t x) {
    const auto it = std::lower_bound(next.begin(), next.end(), std::pair{x, std::uint32_t{0}});
    return it != next.end() && it->first == x ? it : next.end();
  };
  // The start of an open fan: an x that is no triangle's y (at most one for a single fan).
  std::uint32_t start = next[0].first;
  int starts = 0;
  for (const auto& [x, y] : next) {
    (void)y;
    if (std::none_of(next.begin(), next.end(), [&](const auto& e) { return e.second == x; })) start = x, ++starts;
  }
  if (starts > 1) return Fan::kOther;
  // Walk x -> y around v from the start: one path (or cycle) through every triangle.
  std::uint32_t x = start;
  for (std::size_t steps = 0; steps < next.size(); ++steps) {
    const auto it = find(x);
    if (it == next.end()) return Fan::kOther;
    x = it->second;
    if (x == start) return steps + 1 == next.size() && starts == 0 && next.size() >= 3 ? Fan::kClosed : Fan::kOther;
  }
  if (starts != 1 || find(x) != next.end()) return Fan::kOther;
  ends[0] = start, ends[1] = x;
  return Fan::kOpen;
}

void neighbours_of(const LocalMesh& m, std::uint32_t v, std::vector<std::uint32_t>& out) {
  out.clear();
  for (const auto t : m.star[v])
    for (const auto w : m.tri[t])
      if (w != v) out.push_back(w);
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
}

}  // namespace snapmc::mesher::improve_detail
