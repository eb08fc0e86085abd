// OpenMP helpers. Parallel loops in this code write only to per-item slots; reductions are done in
// a fixed order, so results are bitwise identical for any thread count.
#pragma once
#ifdef _OPENMP
#include <omp.h>
#endif

namespace yade_ext {

/// Threads OpenMP would use by default: OMP_NUM_THREADS, else the cores this process may run on.
inline int available_threads() {
#ifdef _OPENMP
  return omp_get_max_threads();
#else
  return 1;
#endif
}

/// Sets the team size of the following parallel regions (no effect without OpenMP).
inline void set_team_size(int threads) {
#ifdef _OPENMP
  omp_set_num_threads(threads);
#else
  (void)threads;
#endif
}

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
