// serve --adapt-after: records each hand's first seconds on the frame thread, has them adapted
// on a thread of its own (AdaptSetup::run: the CLI runs `fingertrack adapt` as a process), and
// moves the hand's tracker to the adapted model between two frames. The frame thread never
// allocates, waits or frees here: the recording is allocated up front, the adapted tracker is
// built by the worker and handed over through an atomic pointer, the old one goes back the same
// way to be freed by the worker.
#pragma once
#include <atomic>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "fingertrack/core/take.h"
#include "fingertrack/live/service.h"
#include "fingertrack/runtime/tracker.h"

namespace ft::live {

class AdaptSwitch {
 public:
  /// Switched: every hand whose adaptation succeeded is on its adapted model (a hand whose
  /// adaptation failed keeps its model, and status_json's error says why); Failed: none succeeded.
  enum class State : int { Recording, Adapting, Warming, Switched, Failed };

  /// sides: the hands in the service's order; tracker: their configuration but for the side
  /// (the adapted model's calibration.json replaces its mounting and scale). Allocates the
  /// recording: after_s seconds at up to 1,000 Hz per hand. Throws std::invalid_argument
  /// when after_s is not in (0, 600] or run is empty.
  AdaptSwitch(AdaptSetup setup, std::vector<Side> sides, TrackerConfig tracker);
  ~AdaptSwitch();
  AdaptSwitch(const AdaptSwitch&) = delete;
  AdaptSwitch& operator=(const AdaptSwitch&) = delete;

  /// Starts the worker thread.
  void start();
  /// Cancels a running adaptation (run's cancelled() turns true) and joins the worker.
  void stop();

  /// The frame thread, after hand k's tracker made out from in: records the frame, runs an
  /// adapted tracker beside it while it warms up, and swaps it in (out then is the adapted
  /// tracker's). Never allocates, never blocks.
  void on_frame(size_t k, const FrameInput& in, int32_t frame, Tracker& current, FrameOutput& out) noexcept;
  /// The same with the hand's refiner, which is swapped with the adapted model's (AdaptSetup::
  /// refiner; null when it has none) as the trackers are; the worker frees the old one.
  void on_frame(size_t k, const FrameInput& in, int32_t frame, Tracker& current, std::shared_ptr<JointRefiner>& refiner,
                FrameOutput& out) noexcept;

  State state() const noexcept { return static_cast<State>(state_.load(std::memory_order_acquire)); }
  /// The frame number at which hand k moved to the adapted model; -1 before.
  int64_t switched_at(size_t k) const noexcept;
  /// The recorded take of hand k as the worker gives it to run (for tests and the worker).
  Take recorded_take(size_t k) const;
  /// {"after_s", "state", "recorded_s": [...], "model": [...], "switched_at_frame": [...], "message", "error"}.
  std::string status_json() const;
  /// "adapt: recording 12.0 of 30 s" and the like, for the status line.
  std::string status_line() const;

 private:
  struct Hand;
  void worker();
  void set_message(const std::string& m, bool error = false);
  AdaptSetup setup_;
  std::vector<Side> sides_;
  TrackerConfig tracker_;
  std::vector<std::unique_ptr<Hand>> hands_;
  std::atomic<int> state_{static_cast<int>(State::Recording)};
  std::atomic<bool> stopping_{false};
  std::thread thread_;
  mutable std::mutex mu_;  // message_, error_, models_
  std::string message_, error_;
  std::vector<std::string> models_;
};

}  // namespace ft::live
