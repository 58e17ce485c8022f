// The output of make_manifold: triangles renumbered at the split vertices (step 3's numbering),
// points copied for the appended fans, and the optional `separate` displacement.
#include "manifold/internal.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace snapmc::repair::detail {

void init_triangles(State& st) {
  SurfaceMesh& out = st.out;
  out.triangles.reserve(st.nt);
  memory::advise_huge(out.triangles.data(), st.nt * sizeof(out.triangles[0]));
  out.triangles.assign(st.T.begin(), st.T.end());
}

void number_split(State& st) {
  auto& appended = st.appended;
  appended.clear();
  for (const SplitRec& r : st.split) {
    const std::uint32_t* L = st.vc.data() + st.voff[r.v];
    const std::uint32_t d = st.degree(r.v);
    const std::uint32_t* R = st.roots.data() + r.off;
    assert(R[0] == 0);
    for (std::uint32_t i = 1; i < d; ++i)
      if (R[i] == i) appended.push_back({L[i], r.v, r.off + i});
  }
  std::sort(appended.begin(), appended.end());
  st.fan_index.resize(st.roots.size());
  for (std::size_t k = 0; k < appended.size(); ++k) st.fan_index[appended[k].slot] = static_cast<std::uint32_t>(st.np + k);
  for (const SplitRec& r : st.split) {
    const std::uint32_t* L = st.vc.data() + st.voff[r.v];
    const std::uint32_t d = st.degree(r.v);
    const std::uint32_t* R = st.roots.data() + r.off;
    for (std::uint32_t i = 0; i < d; ++i) {
      assert(R[i] <= i && R[R[i]] == R[i]);
      st.set_out(L[i], R[i] == 0 ? r.v : st.fan_index[r.off + R[i]]);
    }
  }
}

namespace {

// Moves each copy of a split vertex by `separate` along the mean (area weighted) normal of its fan.
void separate_copies(State& st, const std::vector<std::uint32_t>& source, double separate) {
  const auto& P = st.P;
  const auto& T = st.T;
  SurfaceMesh& out = st.out;
  std::vector<std::uint32_t> copies(st.np, 0);
  for (auto s : source) ++copies[s];
  std::vector<std::array<double, 3>> nsum(source.size(), {0.0, 0.0, 0.0});
  for (std::size_t t = 0; t < st.nt; ++t) {
    const Point3& a = P[T[t][0]];
    const Point3& b = P[T[t][1]];
    const Point3& c = P[T[t][2]];
    const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const double w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
    for (std::size_t j = 0; j < 3; ++j)
      for (int d = 0; d < 3; ++d) nsum[out.triangles[t][j]][d] += n[d];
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

void output_points(State& st, double separate) {
  const auto& P = st.P;
  const auto& appended = st.appended;
  const std::size_t np = st.np, nout = np + appended.size();
  SurfaceMesh& out = st.out;
  std::vector<std::uint32_t> source;
  source.reserve(nout);
  memory::advise_huge(source.data(), nout * sizeof(std::uint32_t));
  source.resize(np);
  std::iota(source.begin(), source.end(), std::uint32_t{0});
  for (const auto& a : appended) source.push_back(a.v);
  out.points.reserve(nout);
  memory::advise_huge(out.points.data(), nout * sizeof(Point3));
  out.points.assign(P.begin(), P.end());
  for (const auto& a : appended) out.points.push_back(P[a.v]);
  if (st.normals_in->size() == np) {
    out.normals.reserve(nout);
    memory::advise_huge(out.normals.data(), nout * sizeof(out.normals[0]));
    out.normals.assign(st.normals_in->begin(), st.normals_in->end());
    for (const auto& a : appended) out.normals.push_back((*st.normals_in)[a.v]);
  }
  st.res.vertices_split = st.split.size();
  st.res.vertices_added = nout - np;
  if (separate > 0) separate_copies(st, source, separate);
  st.res.source_point = std::move(source);
}

}  // namespace snapmc::repair::detail
