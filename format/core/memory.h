// How much memory this process may still take, so that a command can refuse a job whose
// buffers would not fit -- with the number -- instead of dying of std::bad_alloc halfway
// through (and leaving half its output behind).
#pragma once

#include <cstdint>
#include <string>

#include "format/core/status.h"

namespace slf {

struct MemoryBudget {
  uint64_t bytes = 0;  // what may still be allocated
  std::string limit;   // what sets it: "physical memory" or "the address-space limit (ulimit -v)"
};

// The smaller of physical memory and what the address-space and data limits (setrlimit,
// `ulimit -v`) leave beside what the process has mapped already.
MemoryBudget memory_budget();

// "16.0 GiB", "512.0 MiB", "12 bytes".
std::string format_bytes(uint64_t bytes);

// OK when `bytes` fits the budget, else kLimitExceeded: "<job> needs about N GiB, more
// than the M GiB <limit> leaves". Callers compute `bytes` with checked_mul (checked.h),
// an overflow becoming UINT64_MAX.
Status check_memory(const std::string& job, uint64_t bytes);

}  // namespace slf
