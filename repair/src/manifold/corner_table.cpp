// The vertex → corner table of make_manifold (CSR; every list in corner order). It replaces a
// global half-edge sort: the edges at a vertex are found in its own list.
#include "manifold/internal.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

namespace snapmc::repair::detail {
namespace {

// Exclusive prefix sum of a[0, n) in place, in parallel (two passes over blocks); returns the total.
std::uint32_t exclusive_scan(std::uint32_t* a, std::size_t n) {
  const std::size_t block = 1 << 16;
  const std::size_t nb = (n + block - 1) / block;
  std::vector<std::uint32_t> sums(nb + 1, 0);
  tbb::parallel_for(std::size_t{0}, nb, [&](std::size_t b) {
    std::uint32_t s = 0;
    for (std::size_t i = b * block, e = std::min(n, i + block); i < e; ++i) s += a[i];
    sums[b + 1] = s;
  });
  for (std::size_t b = 0; b < nb; ++b) sums[b + 1] += sums[b];
  tbb::parallel_for(std::size_t{0}, nb, [&](std::size_t b) {
    std::uint32_t s = sums[b];
    for (std::size_t i = b * block, e = std::min(n, i + block); i < e; ++i) {
      const std::uint32_t x = a[i];
      a[i] = s;
      s += x;
    }
  });
  return sums[nb];
}

// Triangles are cut into chunks, each counting its own corners per vertex into cursor[ch * np + v]
// (so the fill needs no atomics). Also validates the indices and counts degenerate triangles.
void count_corners(State& st, memory::Buffer<std::uint32_t>& cursor, std::size_t nchunks, std::size_t chunk_len) {
  const auto& T = st.T;
  const std::size_t np = st.np, nt = st.nt;
  std::vector<std::uint8_t> chunk_bad(nchunks, 0);
  std::vector<std::uint64_t> chunk_degenerate(nchunks, 0);
  tbb::parallel_for(std::size_t{0}, nchunks, [&](std::size_t ch) {
    std::uint32_t* cnt = cursor.data() + ch * np;
    std::fill(cnt, cnt + np, 0u);
    bool bad = false;
    std::uint64_t deg = 0;
    for (std::size_t t = ch * chunk_len, e = std::min(nt, t + chunk_len); t < e; ++t) {
      const auto& x = T[t];
      if (x[0] >= np || x[1] >= np || x[2] >= np) {
        bad = true;
        break;
      }
      deg += x[0] == x[1] || x[1] == x[2] || x[0] == x[2];
      ++cnt[x[0]];
      ++cnt[x[1]];
      ++cnt[x[2]];
    }
    chunk_bad[ch] = bad;
    chunk_degenerate[ch] = deg;
  });
  if (std::find(chunk_bad.begin(), chunk_bad.end(), 1) != chunk_bad.end())
    for (std::size_t t = 0; t < nt; ++t)
      for (auto v : T[t])
        if (v >= np)
          throw std::invalid_argument("make_manifold: triangle " + std::to_string(t) + " uses vertex " +
                                      std::to_string(v) + " but the mesh has " + std::to_string(np) + " points");
  for (auto d : chunk_degenerate) st.res.degenerate_triangles += d;
}

}  // namespace

void build_corner_table(State& st) {
  const auto& T = st.T;
  const std::size_t np = st.np, nt = st.nt;
  const std::size_t grain = 4096;
  const std::size_t nchunks = nt < 65536 ? 1 : std::clamp<std::size_t>(tbb::this_task_arena::max_concurrency(), 1, 8);
  const std::size_t chunk_len = (nt + nchunks - 1) / nchunks;
  memory::Buffer<std::uint32_t> cursor(nchunks * np);  // [chunk][vertex]
  count_corners(st, cursor, nchunks, chunk_len);

  // degrees, their prefix sums, then each chunk's start per vertex
  auto& voff = st.voff;
  voff.reset(np + 1);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, np, grain), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t v = r.begin(); v != r.end(); ++v) {
      std::uint32_t s = 0;
      for (std::size_t ch = 0; ch < nchunks; ++ch) s += cursor[ch * np + v];
      voff[v] = s;
    }
  });
  voff[np] = 0;
  [[maybe_unused]] const std::uint32_t total = exclusive_scan(voff.data(), np + 1);
  assert(total == st.nc && voff[np] == st.nc);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, np, grain), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t v = r.begin(); v != r.end(); ++v) {
      std::uint32_t s = voff[v];
      for (std::size_t ch = 0; ch < nchunks; ++ch) {
        const std::uint32_t c = cursor[ch * np + v];
        cursor[ch * np + v] = s;
        s += c;
      }
    }
  });

  // fill, chunk by chunk in triangle order: every list comes out ascending
  auto& vc = st.vc;
  vc.reset(st.nc);
  tbb::parallel_for(std::size_t{0}, nchunks, [&](std::size_t ch) {
    std::uint32_t* cur = cursor.data() + ch * np;
    for (std::size_t t = ch * chunk_len, e = std::min(nt, t + chunk_len); t < e; ++t) {
      const auto c = static_cast<std::uint32_t>(3 * t);
      vc[cur[T[t][0]]++] = c;
      vc[cur[T[t][1]]++] = c + 1;
      vc[cur[T[t][2]]++] = c + 2;
    }
  });
  // each chunk's cursor now stands where the next chunk's starts
  assert(np == 0 || cursor[(nchunks - 1) * np + np - 1] == voff[np]);
}

}  // namespace snapmc::repair::detail
