// Deterministic data parallelism: work items are indexed, each writes only its own
// result slot, so output never depends on the thread count or on scheduling.
#pragma once

#include <cstdint>
#include <functional>

namespace slf {

// Number of worker threads to use: `requested` if > 0, else the SLF_THREADS environment
// variable if set, else std::thread::hardware_concurrency() (at least 1).
int resolve_thread_count(int requested = 0);

// Calls fn(i) for every i in [begin, end) using `threads` threads (see resolve_thread_count).
// Items are handed out dynamically in index order. fn must be safe to call concurrently for
// distinct i. Called from inside another parallel_for, it runs serially on the calling
// thread (nesting never multiplies threads). If any call throws, the first exception is rethrown after all threads stop.
void parallel_for(int64_t begin, int64_t end, const std::function<void(int64_t)>& fn,
                  int threads = 0);

}  // namespace slf
