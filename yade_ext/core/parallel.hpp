// OpenMP helpers. Parallel loops in this code write only to per-item slots; reductions are done in
// a fixed order, so results are bitwise identical for any thread count.
#pragma once
#ifdef _OPENMP
#include <omp.h>
#endif

namespace yade_ext {


/// Sets the OpenMP thread count for the lifetime of the object (0 = leave unchanged).
class ThreadScope {
public:
  explicit ThreadScope(int threads) {
#ifdef _OPENMP
    previous_ = omp_get_max_threads();
    if (threads > 0) omp_set_num_threads(threads);
#else
    (void)threads;
#endif
  }
  ~ThreadScope() {
#ifdef _OPENMP
    omp_set_num_threads(previous_);
#endif
  }
  ThreadScope(const ThreadScope&) = delete;
  ThreadScope& operator=(const ThreadScope&) = delete;

private:
  int previous_ = 1;
};

}  // namespace yade_ext
