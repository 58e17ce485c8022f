// The output of make_manifold: triangles renumbered at the split vertices (step 3's numbering),
// points copied for the appended fans, and the optional `separate` displacement.
#include "manifold/internal.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <numeric>

namespace snapmc::repair::detail {

namespace {

// The output vertex of the i-th corner of split vertex r.v: the vertex itself for the fan of its
// smallest corner, else that fan's appended copy.
std::uint32_t fan_vertex(const State& st, const SplitRec& r, std::uint32_t i) {
  const std::uint32_t root = st.roots[r.off + i];
  return root == 0 ? r.v : st.fan_index[r.off + root];
}

}  // namespace

void number_split(State& st) {
  auto& appended = st.appended;
  appended.clear();
  st.split_bits.assign((st.np + 63) / 64, 0);
  for (const SplitRec& r : st.split) {
    const std::uint32_t* L = st.vc.data() + st.voff[r.v];
    const std::uint32_t d = st.degree(r.v);
    const std::uint32_t* R = st.roots.data() + r.off;
    assert(R[0] == 0);
    for (std::uint32_t i = 1; i < d; ++i) {
      assert(R[i] <= i && R[R[i]] == R[i]);
      if (R[i] == i) appended.push_back({L[i], r.v, r.off + i});
    }
    st.split_bits[r.v >> 6] |= std::uint64_t{1} << (r.v & 63);
  }
  st.split_rank.resize(st.split_bits.size());
  std::uint32_t below = 0;
  for (std::size_t w = 0; w < st.split_bits.size(); ++w) {
    st.split_rank[w] = below;
    below += static_cast<std::uint32_t>(std::popcount(st.split_bits[w]));
  }
  std::sort(appended.begin(), appended.end());
  st.fan_index.resize(st.roots.size());
  for (std::size_t k = 0; k < appended.size(); ++k) st.fan_index[appended[k].slot] = static_cast<std::uint32_t>(st.np + k);
}

std::uint32_t State::split_corner_out(std::uint32_t c, std::uint32_t v) const {
  // v's place in `split` (ascending): the split vertices before it, counted in the bit set
  const std::uint64_t below = split_bits[v >> 6] & ((std::uint64_t{1} << (v & 63)) - 1);
  const SplitRec* r = split.data() + split_rank[v >> 6] + std::popcount(below);
  assert(r->v == v);
  const std::uint32_t* L = vc.data() + voff[v];
  const auto i = static_cast<std::uint32_t>(std::lower_bound(L, L + degree(v), c) - L);
  assert(i < degree(v) && L[i] == c);
  return fan_vertex(*this, *r, i);
}

namespace {

// Moves each copy of a split vertex by `separate` along the mean (area weighted) normal of its fan
// (the output's copies still sit where the vertex they copy is).
void separate_copies(SurfaceMesh& out, const std::vector<std::uint32_t>& source, std::size_t np, double separate) {
  std::vector<std::uint32_t> copies(np, 0);
  for (auto s : source) ++copies[s];
  std::vector<std::array<double, 3>> nsum(source.size(), {0.0, 0.0, 0.0});
  for (const auto& q : out.triangles) {
    const Point3& a = out.points[q[0]];
    const Point3& b = out.points[q[1]];
    const Point3& c = out.points[q[2]];
    const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const double w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
    for (std::size_t j = 0; j < 3; ++j)
      for (int d = 0; d < 3; ++d) nsum[q[j]][d] += n[d];
  }
  for (std::size_t i = 0; i < source.size(); ++i) {
    if (copies[source[i]] < 2) continue;
    const auto& n = nsum[i];
    const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (!(len > 0)) continue;
    for (int d = 0; d < 3; ++d) out.points[i][d] += separate * n[d] / len;
  }
}

}  // namespace

void output_mesh(State& st, double separate) {
  const auto& appended = st.appended;
  const std::size_t np = st.np, nout = np + appended.size();
  SurfaceMesh& mesh = st.mesh;
  // triangles: the input's, rewritten at the corners of the split vertices
  for (const SplitRec& r : st.split) {
    const std::uint32_t* L = st.vc.data() + st.voff[r.v];
    for (std::uint32_t i = 0, d = st.degree(r.v); i < d; ++i) mesh.triangles[L[i] / 3][L[i] % 3] = fan_vertex(st, r, i);
  }
  // points (and normals): the input's, then a copy per appended fan (in place when the array has
  // the room: the grid mesher leaves some)
  mesh.points.reserve(nout);
  for (const auto& a : appended) mesh.points.push_back(mesh.points[a.v]);
  if (mesh.normals.size() == np) {
    mesh.normals.reserve(nout);
    for (const auto& a : appended) mesh.normals.push_back(mesh.normals[a.v]);
  } else {
    mesh.normals.clear();
  }
  std::vector<std::uint32_t> source;
  source.reserve(nout);
  memory::advise_huge(source.data(), nout * sizeof(std::uint32_t));
  source.resize(np);
  std::iota(source.begin(), source.end(), std::uint32_t{0});
  for (const auto& a : appended) source.push_back(a.v);
  st.res.vertices_split = st.split.size();
  st.res.vertices_added = nout - np;
  st.res.mesh = std::move(mesh);
  if (separate > 0) separate_copies(st.res.mesh, source, np, separate);
  st.res.source_point = std::move(source);
}

}  // namespace snapmc::repair::detail
