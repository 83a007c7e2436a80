// Progress of a long command on the terminal: where it is, how fast it goes, how long it has
// still to go. Quiet when stderr is not a terminal (logs and pipes stay clean).
#pragma once
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <string>

namespace ft::cli {

class Progress {
 public:
  /// cmd names the command ("solve"), total the count of units (frames) a pass goes through.
  Progress(std::string cmd, size_t total, std::string unit = "frames")
      : cmd_(std::move(cmd)), unit_(std::move(unit)), total_(total), on_(isatty(fileno(stderr)) != 0) {}
  ~Progress() { finish(); }
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  /// done units of the pass `what`; prints at most twice a second.
  void step(const char* what, size_t done) {
    if (!on_) return;
    const auto now = std::chrono::steady_clock::now();
    if (what_ != what) {
      finish();
      what_ = what;
      started_ = now;
      last_ = now;  // a pass that ends within half a second prints nothing
    }
    if (now - last_ < std::chrono::milliseconds(500)) return;
    last_ = now;
    const double s = std::chrono::duration<double>(now - started_).count();
    const double rate = s > 0 ? static_cast<double>(done) / s : 0;
    const double pct = total_ ? 100.0 * static_cast<double>(done) / static_cast<double>(total_) : 100.0;
    char left[32] = "";
    if (rate > 0 && done > 0) std::snprintf(left, sizeof left, ", %.0f s left", static_cast<double>(total_ - done) / rate);
    std::fprintf(stderr, "\r%s: %s %3.0f %% (%zu of %zu %s, %.0f/s%s)   ", cmd_.c_str(), what, pct, done, total_, unit_.c_str(), rate, left);
    std::fflush(stderr);
    printed_ = true;
  }
  /// Ends the line of the current pass (when anything was printed).
  void finish() {
    if (printed_) std::fputc('\n', stderr);
    printed_ = false;
  }

 private:
  std::string cmd_, unit_, what_;
  size_t total_;
  bool on_, printed_ = false;
  std::chrono::steady_clock::time_point started_{}, last_{};
};

}  // namespace ft::cli
