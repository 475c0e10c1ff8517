#include "format/core/progress.h"

#include <unistd.h>

#include <cmath>
#include <cstdlib>

namespace slf {

Progress::Progress(std::string label, uint64_t total, std::string unit, Mode mode, std::FILE* out)
    : label_(std::move(label)), total_(total), unit_(std::move(unit)), mode_(mode), out_(out) {
  if (mode_ == Mode::kAuto) {
    const char* term = std::getenv("TERM");
    bool tty = out_ && isatty(fileno(out_)) && !(term && std::string(term) == "dumb");
    mode_ = tty ? Mode::kBar : Mode::kLines;
  }
  start_ = last_render_ = std::chrono::steady_clock::now();
}

Progress::~Progress() { finish(); }

double Progress::elapsed_seconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void Progress::advance(uint64_t n) {
  done_.fetch_add(n);
  if (mode_ == Mode::kQuiet) return;
  std::unique_lock<std::mutex> lock(mutex_, std::try_to_lock);
  if (lock.owns_lock()) render(false);
}

void Progress::finish() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_) return;
  finished_ = true;
  if (mode_ != Mode::kQuiet) render(true);
}

static std::string format_seconds(double s) {
  if (!std::isfinite(s) || s < 0) return "--:--";
  long t = long(s + 0.5);
  char buf[32];
  if (t >= 3600) std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  else std::snprintf(buf, sizeof buf, "%02ld:%02ld", t / 60, t % 60);
  return buf;
}

void Progress::render(bool final) {
  auto now = std::chrono::steady_clock::now();
  uint64_t done = done_.load();
  double frac = total_ ? std::min(1.0, double(done) / double(total_)) : 1.0;
  double elapsed = std::chrono::duration<double>(now - start_).count();
  double rate = elapsed > 0 ? double(done) / elapsed : 0.0;
  double eta = rate > 0 ? double(total_ - std::min(done, total_)) / rate : NAN;

  if (mode_ == Mode::kBar) {
    if (!final && now - last_render_ < std::chrono::milliseconds(100)) return;
    last_render_ = now;
    constexpr int kWidth = 30;
    int filled = int(frac * kWidth);
    std::string bar(filled, '#');
    bar.resize(kWidth, '.');
    std::fprintf(out_, "\r%s [%s] %5.1f%% %llu/%llu %s  %.1f %s/s  ETA %s ", label_.c_str(),
                 bar.c_str(), frac * 100.0, (unsigned long long)done, (unsigned long long)total_,
                 unit_.c_str(), rate, unit_.c_str(), format_seconds(eta).c_str());
    if (final) std::fprintf(out_, "\n");
    std::fflush(out_);
    return;
  }
  int decile = int(frac * 10);
  bool due = now - last_render_ >= std::chrono::seconds(5);
  if (!final && decile == last_decile_ && !due) return;
  if (final && decile == last_decile_ && done == total_ && decile == 10) return;
  last_decile_ = decile;
  last_render_ = now;
  std::fprintf(out_, "%s: %llu/%llu %s (%.0f%%), %.1f %s/s, elapsed %s, ETA %s\n", label_.c_str(),
               (unsigned long long)done, (unsigned long long)total_, unit_.c_str(), frac * 100.0,
               rate, unit_.c_str(), format_seconds(elapsed).c_str(),
               format_seconds(final ? 0.0 : eta).c_str());
  std::fflush(out_);
}

}  // namespace slf
