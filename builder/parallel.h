// Parallel loops of the builder and the metrics, on oneTBB (Debian libtbb-dev): one work-stealing pool per
// process, shared by nested loops and by builds running side by side. No result depends on the number of
// threads: a loop writes each index's (or each fixed chunk's) result to its own place, and reductions run over
// those in index order afterwards.
#pragma once

#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <cstddef>
#include <memory>

namespace mcgim {

// Caps the threads of every parallel loop of the process while it lives (of several caps in force the smallest
// wins, tbb::global_control's rule); threads >= 1. Without one, loops use every core the process may run on.
class ThreadLimit {
 public:
  explicit ThreadLimit(int threads);
  ThreadLimit(const ThreadLimit&) = delete;
  ThreadLimit& operator=(const ThreadLimit&) = delete;
  ~ThreadLimit();

 private:
  std::unique_ptr<tbb::global_control> control_;
};

// The threads a parallel loop may use now (the cap in force, else the cores available).
int activeThreads();

// f(i) for every i in [0, n), in no set order, on any thread.
template <class F>
void parallelFor(size_t n, F&& f) {
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i != r.end(); ++i) f(i);
  });
}

// fn(begin, end) over [0, n) in chunks of `chunk` (0: 1) starting at multiples of it: chunk boundaries depend only
// on n and chunk, so per-chunk results are the same whatever the thread count.
template <class Fn>
void parallelChunks(size_t n, size_t chunk, Fn&& fn) {
  if (chunk == 0) chunk = 1;
  const size_t chunks = (n + chunk - 1) / chunk;
  parallelFor(chunks, [&](size_t c) { fn(c * chunk, c * chunk + chunk < n ? c * chunk + chunk : n); });
}

}  // namespace mcgim
