// Progress of a long command on the terminal: where it is, how fast it goes, how long it has
// still to go. Quiet when stderr is not a terminal (logs and pipes stay clean), unless
// FINGERTRACK_PROGRESS=1 asks for it anyway (a log that should show it); FINGERTRACK_PROGRESS=0
// keeps it quiet on a terminal too.
#pragma once
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "fingertrack/io/formats.h"

namespace ft::cli {

class Progress {
 public:
  /// cmd names the command ("solve"), total the count of units (frames) a pass goes through.
  Progress(std::string cmd, size_t total, std::string unit = "frames")
      : cmd_(std::move(cmd)), unit_(std::move(unit)), total_(total), on_(wanted()) {}
  ~Progress() { finish(); }
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  /// Whether progress is shown: on a terminal, or as FINGERTRACK_PROGRESS says.
  static bool wanted() {
    const char* e = std::getenv("FINGERTRACK_PROGRESS");
    if (e && *e) return std::string(e) != "0";
    return isatty(fileno(stderr)) != 0;
  }

  /// done of total units (named unit) of the pass `what`, for passes that count other units
  /// than the command's (the bytes of a file read).
  void step(const char* what, size_t done, size_t total, const char* unit) {
    if (!on_) return;
    total_ = total;
    unit_ = unit;
    step(what, done);
  }
  /// done units of the pass `what`; prints at most twice a second, nothing in a pass's first
  /// half second.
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
    std::fprintf(stderr, "\r%s: %s %3.0f %% (%zu of %zu %s, %.0f %s/s%s)   ", cmd_.c_str(), what, pct, done, total_, unit_.c_str(), rate, unit_.c_str(), left);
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

/// read_take, its progress shown as cmd's pass "reading" (MB of the file).
inline Take read_take_shown(const std::string& cmd, const std::string& path, ReadOptions o = {}) {
  Progress p(cmd, 0, "MB");
  o.progress = [&p](uint64_t done, uint64_t total) {
    p.step("reading", static_cast<size_t>(done >> 20), static_cast<size_t>(total >> 20), "MB");
  };
  return read_take(path, o);
}

}  // namespace ft::cli
