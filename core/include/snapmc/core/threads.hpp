#pragma once
/// \file threads.hpp
/// The one rule for a thread count (every algorithm's `threads` option): it runs the work in a
/// TBB arena of its own, never through a process-wide limit (tbb::global_control) that would
/// change every other TBB user of the process; 0 means TBB's default. And the one parallel
/// filter the modules share (parallel_select). Header-only and the one file of core that needs
/// TBB: include it only from sources of modules that link TBB.

#include <algorithm>
#include <cstdint>
#include <vector>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

namespace snapmc {

/// fn() with at most `threads` worker threads (0 = TBB's default); returns what fn returns.
template <class Fn>
decltype(auto) with_threads(int threads, Fn&& fn) {
  if (threads > 0) {
    tbb::task_arena arena(threads);
    return arena.execute(fn);
  }
  return fn();
}

/// The indices i in [0, n) with keep(i), ascending: counts per block, prefix sums, then writes,
/// all but the sums in parallel, so the list is the same for any thread count. keep(i) is asked
/// twice per index (count, then write): it must be cheap and give the same answer both times.
template <class Keep>
std::vector<std::uint32_t> parallel_select(std::size_t n, Keep&& keep) {
  constexpr std::size_t kBlock = 1 << 15;
  const std::size_t blocks = (n + kBlock - 1) / kBlock;
  std::vector<std::size_t> first(blocks + 1, 0);
  tbb::parallel_for(std::size_t{0}, blocks, [&](std::size_t b) {
    for (std::size_t i = b * kBlock, e = std::min(n, i + kBlock); i < e; ++i) first[b + 1] += keep(i) ? 1 : 0;
  });
  for (std::size_t b = 0; b < blocks; ++b) first[b + 1] += first[b];
  std::vector<std::uint32_t> out(first[blocks]);
  tbb::parallel_for(std::size_t{0}, blocks, [&](std::size_t b) {
    std::size_t k = first[b];
    for (std::size_t i = b * kBlock, e = std::min(n, i + kBlock); i < e; ++i)
      if (keep(i)) out[k++] = static_cast<std::uint32_t>(i);
  });
  return out;
}

}  // namespace snapmc
