#include "format/core/memory.h"

#include <sys/resource.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <limits>

#include "format/core/checked.h"

namespace slf {
namespace {

constexpr uint64_t kUnlimited = std::numeric_limits<uint64_t>::max();

// Bytes the process has mapped now (/proc/self/statm, first field, in pages); 0 if unknown.
uint64_t mapped_bytes() {
  std::ifstream statm("/proc/self/statm");
  uint64_t pages = 0;
  if (!(statm >> pages)) return 0;
  return pages * uint64_t(sysconf(_SC_PAGESIZE));
}

uint64_t left_under(int resource) {
  rlimit r{};
  if (getrlimit(resource, &r) != 0 || r.rlim_cur == RLIM_INFINITY) return kUnlimited;
  const uint64_t used = mapped_bytes();
  return uint64_t(r.rlim_cur) > used ? uint64_t(r.rlim_cur) - used : 0;
}

}  // namespace

MemoryBudget memory_budget() {
  MemoryBudget b;
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
  b.bytes = pages > 0 && page > 0 ? checked_mul(uint64_t(pages), uint64_t(page)).value_or(kUnlimited) : kUnlimited;
  b.limit = "physical memory";
  if (const uint64_t as = left_under(RLIMIT_AS); as < b.bytes) {
    b.bytes = as;
    b.limit = "the address-space limit (ulimit -v)";
  }
  if (const uint64_t data = left_under(RLIMIT_DATA); data < b.bytes) {
    b.bytes = data;
    b.limit = "the data-size limit (ulimit -d)";
  }
  return b;
}

std::string format_bytes(uint64_t bytes) {
  char text[64];
  if (bytes == kUnlimited) return "more than 16 EiB";
  if (bytes >= (uint64_t(1) << 30)) std::snprintf(text, sizeof text, "%.1f GiB", double(bytes) / double(1 << 30));
  else if (bytes >= (uint64_t(1) << 20)) std::snprintf(text, sizeof text, "%.1f MiB", double(bytes) / double(1 << 20));
  else std::snprintf(text, sizeof text, "%llu bytes", (unsigned long long)bytes);
  return text;
}

Status check_memory(const std::string& job, uint64_t bytes) {
  const MemoryBudget budget = memory_budget();
  if (bytes <= budget.bytes) return Status::Ok();
  const std::string need = bytes == kUnlimited ? format_bytes(bytes) : "about " + format_bytes(bytes);
  return LimitExceeded(job + " needs " + need + " of memory, more than the " +
                       format_bytes(budget.bytes) + " " + budget.limit + " leaves");
}

}  // namespace slf
