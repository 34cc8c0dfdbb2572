#include "parallel.h"

#include <tbb/info.h>

#include <cassert>

namespace mcgim {

ThreadLimit::ThreadLimit(int threads) {
  assert(threads >= 1);
  control_ = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, size_t(threads));
}

ThreadLimit::~ThreadLimit() = default;

int activeThreads() { return int(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism)); }

}  // namespace mcgim
