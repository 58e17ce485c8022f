// The reference for remove_pillows (tests/repair/pillows_test.cpp compares the two): the first,
// straightforward implementation — a full vertex -> triangle table, twins by scanning a vertex's
// triangles, union-find over the twins' edges, a fresh output mesh.
#include "reference_pillows.hpp"

#include <algorithm>
#include <array>
#include <cassert>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>


namespace snapmc::repair::reference {
namespace {

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();

std::uint32_t find_root(std::vector<std::uint32_t>& parent, std::uint32_t x) {
  while (parent[x] != x) {
    parent[x] = parent[parent[x]];
    x = parent[x];
  }
  return x;
}

using snapmc::repair::PillowRemoval;
using Tris = std::vector<std::array<std::uint32_t, 3>>;

// The triangles around each vertex (counts, prefix sums, fill): every question below is local to
// a vertex's few triangles, so nothing is sorted or hashed. Triangles of v: around[first[v], first[v + 1]).
struct Around {
  const Tris& T;
  std::vector<std::uint32_t> first, around;

  Around(const Tris& tris, std::size_t np) : T(tris), first(np + 1, 0), around(3 * tris.size()) {
    for (const auto& t : T)
      for (auto v : t) ++first[v + 1];
    for (std::size_t v = 0; v < np; ++v) first[v + 1] += first[v];
    std::vector<std::uint32_t> fill(first.begin(), first.end() - 1);
    for (std::uint32_t t = 0; t < T.size(); ++t)
      for (auto v : T[t]) around[fill[v]++] = t;
  }
  bool has(std::uint32_t t, std::uint32_t v) const { return T[t][0] == v || T[t][1] == v || T[t][2] == v; }
  // does t use the edge a->b (in this direction)?
  bool uses(std::uint32_t t, std::uint32_t a, std::uint32_t b) const {
    for (int k = 0; k < 3; ++k)
      if (T[t][k] == a && T[t][(k + 1) % 3] == b) return true;
    return false;
  }
  bool proper(std::uint32_t t) const { return T[t][0] != T[t][1] && T[t][1] != T[t][2] && T[t][0] != T[t][2]; }
};

void validate(const SurfaceMesh& mesh) {
  const auto& T = mesh.triangles;
  const std::size_t nt = T.size(), np = mesh.points.size();
  if (nt > std::numeric_limits<std::uint32_t>::max() / 3 || np > std::numeric_limits<std::uint32_t>::max())
    throw std::invalid_argument("remove_pillows: mesh too large (32-bit indices)");
  for (std::size_t t = 0; t < nt; ++t)
    for (auto v : T[t])
      if (v >= np)
        throw std::invalid_argument("remove_pillows: triangle " + std::to_string(t) + " uses vertex " + std::to_string(v) +
                                    " but the mesh has " + std::to_string(np) + " points");
}

// Reverse twins: the only other triangle on the same three vertices, used the other way (kNone: none).
std::vector<std::uint32_t> reverse_twins(const Around& A) {
  const auto& T = A.T;
  std::vector<std::uint32_t> twin(T.size(), kNone);
  {
    {
                      for (std::uint32_t t = 0; t != static_cast<std::uint32_t>(T.size()); ++t) {
                        if (!A.proper(t)) continue;
                        const auto [a, b, c] = T[t];
                        std::uint32_t found = kNone, same = 0;
                        for (std::uint32_t i = A.first[a]; i < A.first[a + 1]; ++i) {
                          const std::uint32_t u = A.around[i];
                          if (u == t || !A.has(u, b) || !A.has(u, c)) continue;
                          ++same;
                          if (A.uses(u, b, a)) found = u;
                        }
                        if (same == 1 && found != kNone) twin[t] = found;
                      }
    }
  }
  return twin;
}

// Marks the triangles of the pillows (drop[t] = 1) and counts the pillows. D: the triangles with
// a reverse twin, ascending. Components of twin triangles through edges with exactly two
// triangles, both twins. An edge with one triangle or three or more, or shared with a triangle
// that is no twin, attaches its component to something else: kept.
std::uint64_t mark_pillows(const Around& A, const std::vector<std::uint32_t>& twin, const std::vector<std::uint32_t>& D,
                           std::vector<std::uint8_t>& drop) {
  const auto& T = A.T;
  const std::size_t nt = T.size();
  std::vector<std::uint32_t> parent(nt, kNone);
  for (auto t : D) parent[t] = t;
  std::vector<std::uint8_t> attached(nt, 0);
  for (auto t : D)
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = T[t][k], b = T[t][(k + 1) % 3];
      std::uint32_t n = 0, other = kNone;
      for (std::uint32_t i = A.first[a]; i < A.first[a + 1]; ++i) {
        const std::uint32_t u = A.around[i];
        if (u != t && A.has(u, b)) {
          ++n;
          other = u;
        }
      }
      if (n != 1 || twin[other] == kNone) {
        attached[t] = 1;
      } else {
        const std::uint32_t x = find_root(parent, t), y = find_root(parent, other);
        if (x != y) parent[std::max(x, y)] = std::min(x, y);
      }
    }
  std::vector<std::uint8_t> keep_root(nt, 0);
  for (auto t : D)
    if (attached[t]) keep_root[find_root(parent, t)] = 1;
  std::uint64_t pillows = 0;
  for (auto t : D) {
    const std::uint32_t r = find_root(parent, t);
    if (!keep_root[r]) {
      drop[t] = 1;
      if (r == t) ++pillows;
    }
  }
  return pillows;
}

// The output without the dropped triangles, order kept. Points no triangle used in the input stay
// (they are the caller's business); points only the removed pillows used go.
void write_kept(const SurfaceMesh& mesh, const Around& A, const std::vector<std::uint32_t>& twin,
                const std::vector<std::uint8_t>& drop, PillowRemoval& res) {
  const auto& T = mesh.triangles;
  const std::size_t nt = T.size(), np = mesh.points.size();
  std::vector<std::uint32_t> new_index(np, kNone);
  std::vector<std::uint8_t> used(np, 0);
  for (std::uint32_t t = 0; t < nt; ++t)
    if (!drop[t]) {
      res.kept_triangles.push_back(t);
      for (auto v : T[t]) used[v] = 1;
    } else {
      ++res.triangles_removed;
    }
  for (std::uint32_t v = 0; v < np; ++v)
    if (used[v] || A.first[v] == A.first[v + 1]) {
      new_index[v] = static_cast<std::uint32_t>(res.kept_points.size());
      res.kept_points.push_back(v);
    }
  res.points_removed = np - res.kept_points.size();
  SurfaceMesh& out = res.mesh;
  out.points.reserve(res.kept_points.size());
  for (auto v : res.kept_points) out.points.push_back(mesh.points[v]);
  if (mesh.normals.size() == np) {
    out.normals.reserve(res.kept_points.size());
    for (auto v : res.kept_points) out.normals.push_back(mesh.normals[v]);
  }
  out.triangles.reserve(res.kept_triangles.size());
  for (auto t : res.kept_triangles) {
    const auto& x = T[t];
    assert(new_index[x[0]] != kNone && new_index[x[1]] != kNone && new_index[x[2]] != kNone);
    out.triangles.push_back({new_index[x[0]], new_index[x[1]], new_index[x[2]]});
    if (twin[t] != kNone) ++res.duplicate_triangles_left;
  }
}

}  // namespace

PillowRemoval remove_pillows(const SurfaceMesh& mesh) {
  validate(mesh);
  const auto& T = mesh.triangles;
  const std::size_t nt = T.size(), np = mesh.points.size();
  const Around A(T, np);
  const std::vector<std::uint32_t> twin = reverse_twins(A);

  PillowRemoval res;
  std::vector<std::uint8_t> drop(nt, 0);
  std::vector<std::uint32_t> D;  // triangles with a reverse twin
  for (std::uint32_t t = 0; t < nt; ++t)
    if (twin[t] != kNone) {
      assert(twin[twin[t]] == t);
      D.push_back(t);
    }
  if (!D.empty()) res.pillows = mark_pillows(A, twin, D, drop);

  if (std::find(drop.begin(), drop.end(), std::uint8_t{1}) == drop.end()) {  // nothing to remove
    res.mesh = mesh;
    res.kept_triangles.resize(nt);
    std::iota(res.kept_triangles.begin(), res.kept_triangles.end(), std::uint32_t{0});
    res.kept_points.resize(np);
    std::iota(res.kept_points.begin(), res.kept_points.end(), std::uint32_t{0});
    res.duplicate_triangles_left = D.size();
    return res;
  }
  write_kept(mesh, A, twin, drop, res);
  return res;
}

}  // namespace snapmc::repair::reference
