// CellIndex::build: the reaches in parallel, then the keys, one parallel sort.
#include "cell_index.hpp"

#include <utility>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/parallel_sort.h>

namespace snapmc::mesher::improve_detail {

void CellIndex::build(std::size_t n, const Box& all, double cell, const Centre& centre) {
  constexpr std::uint64_t kOut = ~std::uint64_t{0};
  origin_ = all.lo[0] <= all.hi[0] ? all.lo : Point3{0, 0, 0};
  std::vector<double> reach(n, -1);  // -1: left out
  tbb::parallel_for(std::size_t{0}, n, [&](std::size_t i) {
    Point3 c;
    double r = 0;
    if (centre(i, c, r)) reach[i] = r;
  });
  const double top = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, n), 0.0,
      [&](const tbb::blocked_range<std::size_t>& b, double m) {
        for (std::size_t i = b.begin(); i != b.end(); ++i) m = std::max(m, reach[i]);
        return m;
      },
      [](double a, double b) { return std::max(a, b); });
  // The reach every query adds: the largest, unless that is far more than the cell; then the
  // reach of all but the farthest-reaching 1 in 10^4 items (those go to wide_).
  reach_ = top;
  if (top > 2 * cell) {
    std::vector<double> r;
    r.reserve(n);
    for (const double x : reach)
      if (x >= 0) r.push_back(x);
    const auto q = r.begin() + static_cast<std::ptrdiff_t>((r.size() - 1) - (r.size() - 1) / 10000);
    std::nth_element(r.begin(), q, r.end());
    reach_ = *q;
  }
  cell_ = std::max(cell, reach_);
  for (int k = 0; k < 3; ++k)
    if (all.hi[k] >= all.lo[k]) cell_ = std::max(cell_, (all.hi[k] - all.lo[k]) / static_cast<double>(kMaxCell - 1));
  wide_.clear();
  for (std::size_t i = 0; i < n; ++i)
    if (reach[i] > reach_) wide_.push_back(static_cast<std::uint32_t>(i));
  std::vector<std::pair<std::uint64_t, std::uint32_t>> e(n);
  tbb::parallel_for(std::size_t{0}, n, [&](std::size_t i) {
    e[i] = {kOut, static_cast<std::uint32_t>(i)};
    if (!(reach[i] >= 0 && reach[i] <= reach_)) return;
    Point3 c;
    double r = 0;
    (void)centre(i, c, r);
    e[i].first = key(cell_of(c[0], 0), cell_of(c[1], 1), cell_of(c[2], 2));
  });
  tbb::parallel_sort(e.begin(), e.end());
  while (!e.empty() && e.back().first == kOut) e.pop_back();
  keys_.resize(e.size());
  ids_.resize(e.size());
  for (std::size_t i = 0; i < e.size(); ++i) keys_[i] = e[i].first, ids_[i] = e[i].second;
}

}  // namespace snapmc::mesher::improve_detail
