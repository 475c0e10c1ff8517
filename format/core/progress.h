// Progress for long work: a bar with rate and ETA on a terminal, plain lines otherwise
// (at most one line per 10 % or per 5 s), nothing when quiet.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <mutex>
#include <string>

namespace slf {

class Progress {
 public:
  enum class Mode { kAuto, kBar, kLines, kQuiet };

  // `label` names the work ("converting"), `unit` the items counted ("units").
  Progress(std::string label, uint64_t total, std::string unit, Mode mode = Mode::kAuto,
           std::FILE* out = stderr);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  // Thread-safe. Adds n finished items.
  void advance(uint64_t n = 1);
  // Prints the final line (idempotent; the destructor calls it).
  void finish();

  uint64_t done() const { return done_.load(); }
  double elapsed_seconds() const;

 private:
  void render(bool final);

  std::string label_;
  uint64_t total_;
  std::string unit_;
  Mode mode_;
  std::FILE* out_;
  std::atomic<uint64_t> done_{0};
  std::mutex mutex_;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_render_;
  int last_decile_ = -1;
  bool finished_ = false;
};

}  // namespace slf
