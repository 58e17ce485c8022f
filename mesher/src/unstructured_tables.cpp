// Table providers and the combinatorial identification of polyhedra (table_provider.hpp).
#include <snapmc/mesher/builtin_tables.hpp>
#include <snapmc/mesher/table_provider.hpp>

#include <algorithm>
#include <stdexcept>

namespace snapmc::mesher {

const tablegen::IsoTable& BuiltinTableProvider::table_for(const CellSignature& signature) const {
  if (!signature.is_polyhedron_type())
    if (const auto* t = builtin_table(signature.name, tablegen::Labels::Ternary)) return *t;
  throw std::invalid_argument("no compiled-in isosurface table for cell type '" + signature.name + "' (" +
                              std::to_string(signature.num_vertices) +
                              " vertices); use a generating table provider (snapmc mesh --table-cache DIR)");
}

namespace {

// Canonical BFS code from the start dart a->b, turning around each vertex with `rot`
// (rot[v*n+u] = the neighbour after u around v). The code lists, vertex after vertex in label
// order, the labels of its neighbours in rotation order starting at its reference neighbour,
// then the separator n. Weinberg's idea for planar 3-connected graphs: the code determines the
// graph and its rotation system, so equal codes mean equal combinatorial types.
void bfs_code(int n, const std::vector<int>& rot, int a, int b, std::vector<int>& code, std::vector<int>& order,
              std::vector<int>& label, std::vector<int>& ref) {
  code.clear();
  order.clear();
  std::fill(label.begin(), label.end(), -1);
  label[static_cast<std::size_t>(a)] = 0;
  ref[static_cast<std::size_t>(a)] = b;
  order.push_back(a);
  for (std::size_t i = 0; i < order.size(); ++i) {
    const int v = order[i];
    const int start = ref[static_cast<std::size_t>(v)];
    int u = start;
    do {
      if (label[static_cast<std::size_t>(u)] < 0) {
        label[static_cast<std::size_t>(u)] = static_cast<int>(order.size());
        ref[static_cast<std::size_t>(u)] = v;
        order.push_back(u);
      }
      code.push_back(label[static_cast<std::size_t>(u)]);
      u = rot[static_cast<std::size_t>(v * n + u)];
    } while (u != start);
    code.push_back(n);
  }
}

}  // namespace

std::vector<int> polyhedron_canonical_code(const std::vector<std::vector<int>>& faces, int n,
                                           std::vector<int>* order_out) {
  if (n < 4 || faces.size() < 4) return {};
  const auto N = static_cast<std::size_t>(n);
  std::vector<int> succ(N * N, -1), pred(N * N, -1);
  std::size_t darts = 0;
  for (const auto& f : faces) {
    const std::size_t m = f.size();
    if (m < 3) return {};
    for (std::size_t i = 0; i < m; ++i) {
      const int u = f[i], v = f[(i + 1) % m], w = f[(i + 2) % m];
      if (u < 0 || u >= n || v < 0 || v >= n || w < 0 || w >= n || u == v || v == w || u == w) return {};
      auto& s = succ[static_cast<std::size_t>(v * n + u)];
      if (s != -1) return {};  // dart u->v twice: faces not consistently oriented
      s = w;
      ++darts;
    }
  }
  for (int v = 0; v < n; ++v)
    for (int u = 0; u < n; ++u) {
      const int w = succ[static_cast<std::size_t>(v * n + u)];
      if (w < 0) continue;
      if (succ[static_cast<std::size_t>(u * n + v)] < 0) return {};  // edge in one face only
      pred[static_cast<std::size_t>(v * n + w)] = u;
    }
  // each vertex: degree >= 3 and its neighbours form one rotation cycle (manifold vertex)
  for (int v = 0; v < n; ++v) {
    int deg = 0, first = -1;
    for (int u = 0; u < n; ++u)
      if (succ[static_cast<std::size_t>(v * n + u)] >= 0) {
        ++deg;
        if (first < 0) first = u;
      }
    if (deg < 3) return {};
    int len = 0, u = first;
    do {
      u = succ[static_cast<std::size_t>(v * n + u)];
      if (u < 0 || ++len > deg) return {};
    } while (u != first);
    if (len != deg) return {};
  }
  const auto E = static_cast<long>(darts / 2);
  if (static_cast<long>(n) - E + static_cast<long>(faces.size()) != 2) return {};  // not a sphere

  std::vector<int> best, best_order, code, order, label(N), ref(N);
  for (int pass = 0; pass < 2; ++pass) {
    const auto& rot = pass == 0 ? succ : pred;  // pred = the mirror image's rotation
    for (int a = 0; a < n; ++a)
      for (int b = 0; b < n; ++b) {
        if (succ[static_cast<std::size_t>(a * n + b)] < 0) continue;
        bfs_code(n, rot, a, b, code, order, label, ref);
        if (order.size() != N) return {};  // disconnected
        if (best.empty() || code < best) {
          best = code;
          best_order = order;
        }
      }
  }
  best.insert(best.begin(), {n, static_cast<int>(faces.size())});
  if (order_out) *order_out = best_order;
  return best;
}

namespace {
std::vector<std::vector<int>> normalised(const std::vector<std::vector<int>>& faces, bool reverse) {
  std::vector<std::vector<int>> out;
  out.reserve(faces.size());
  for (auto f : faces) {
    if (reverse) std::reverse(f.begin(), f.end());
    if (!f.empty()) std::rotate(f.begin(), std::min_element(f.begin(), f.end()), f.end());
    out.push_back(std::move(f));
  }
  std::sort(out.begin(), out.end());
  return out;
}
}  // namespace

bool same_faces_up_to_orientation(const std::vector<std::vector<int>>& a, const std::vector<std::vector<int>>& b) {
  if (a.size() != b.size()) return false;
  const auto na = normalised(a, false);
  return na == normalised(b, false) || na == normalised(b, true);
}

}  // namespace snapmc::mesher
