#pragma once
/// \file threads.hpp
/// The one rule for a thread count (every algorithm's `threads` option): it runs the work in a
/// TBB arena of its own, never through a process-wide limit (tbb::global_control) that would
/// change every other TBB user of the process; 0 means TBB's default. Header-only and the one
/// file of core that needs TBB: include it only from sources of modules that link TBB.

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

}  // namespace snapmc
