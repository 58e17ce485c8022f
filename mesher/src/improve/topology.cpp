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

void neighbours_of(const LocalMesh& m, std::uint32_t v, std::vector<std::uint32_t>& out) {
  out.clear();
  for (const auto t : m.star[v])
    for (const auto w : m.tri[t])
      if (w != v) out.push_back(w);
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
}

}  // namespace snapmc::mesher::improve_detail
