#include "format/core/parallel.h"

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace slf {

int resolve_thread_count(int requested) {
  if (requested > 0) return requested;
  if (const char* env = std::getenv("SLF_THREADS")) {
    int v = std::atoi(env);
    if (v > 0) return v;
  }
  return std::max(1u, std::thread::hardware_concurrency());
}

namespace {
// Set inside worker threads: a parallel_for nested in another runs serially, so nesting
// never multiplies the thread count (the outer loop already uses every core).
thread_local bool t_inside_parallel_for = false;
}  // namespace

void parallel_for(int64_t begin, int64_t end, const std::function<void(int64_t)>& fn,
                  int threads) {
  if (end <= begin) return;
  int n = std::min<int64_t>(resolve_thread_count(threads), end - begin);
  if (t_inside_parallel_for) n = 1;
  if (n <= 1) {
    for (int64_t i = begin; i < end; ++i) fn(i);
    return;
  }
  std::atomic<int64_t> next{begin};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto worker = [&] {
    const bool was_inside = t_inside_parallel_for;
    t_inside_parallel_for = true;
    struct Restore {
      bool v;
      ~Restore() { t_inside_parallel_for = v; }
    } restore{was_inside};
    for (;;) {
      int64_t i = next.fetch_add(1);
      if (i >= end) return;
      try {
        fn(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        next.store(end);
        return;
      }
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(n - 1);
  for (int t = 1; t < n; ++t) pool.emplace_back(worker);
  worker();
  for (auto& th : pool) th.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace slf
