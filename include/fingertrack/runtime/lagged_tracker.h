// Live labels with a fixed lag: each frame is given out lag seconds after it arrived, labelled
// with what the frames after it said too (fixed-lag Viterbi over the 120 labellings of
// label_filter.h). A wrong labelling that the next frames undo never reaches the output.
//
// Two trackers see the same frames: the lead one, at the newest frame, records what each frame
// tells the label filter; the lag one replays the frame lag behind with the labels of the best
// sequence through the newest frame (the tracks depend on the markers only, so both trackers
// hold the same tracks). Every buffer is allocated at construction; process() never
// allocates, never throws. The lag in frames comes from the first two frames' times and tags
// (frame numbers: the interval is their time apart over their numbers apart; 240 Hz when the
// times give none).
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "fingertrack/runtime/tracker.h"

namespace ft {

class LaggedTracker {
 public:
  /// lag_s > 0; max_frames: the most frames the lag may span (the buffer), e.g. lag_s x the
  /// highest frame rate expected; max_markers: markers kept per frame (the rest are dropped,
  /// for the lead tracker too, so both see the same frames). Throws std::invalid_argument on
  /// bad sizes and as Tracker does.
  LaggedTracker(const ModelBundle& bundle, const TrackerConfig& cfg, double lag_s, int max_frames = 2048, int max_markers = 256);
  /// The same on a shared model (both of its trackers use it).
  LaggedTracker(std::shared_ptr<const TrackerModel> model, const TrackerConfig& cfg, double lag_s, int max_frames = 2048, int max_markers = 256);

  /// Takes frame `in` (with a caller's tag, e.g. its frame number); when a frame lag behind is
  /// due, writes it to out with its tag and time and returns true. The markers of out refer to
  /// that frame's markers (marker_of_finger indexes them; lagged_markers() gives them).
  bool process(const FrameInput& in, int64_t tag, FrameOutput& out) noexcept;
  /// Tag, time and markers (x y z each) of the frame process() last gave out.
  int64_t lagged_tag() const noexcept { return out_tag_; }
  double lagged_time() const noexcept { return out_time_; }
  const float* lagged_markers() const noexcept { return out_markers_; }
  int lagged_marker_count() const noexcept { return out_count_; }
  bool lagged_body_valid() const noexcept { return out_body_valid_; }
  const Pose& lagged_world_T_body() const noexcept { return out_body_; }
  /// Keeps the lead tracker's weights in the caches between frames (Tracker::warm).
  void warm() const noexcept { lead_.warm(); }
  /// Frames a lag of lag_s spans at rate frames per second (at least 1, at most max_frames):
  /// what process() takes, and what solve --online --label-lag uses for a take's rate.
  static int frames_for(double lag_s, double rate, int max_frames) noexcept;
  /// The lag in frames (0 until the first two frames have set it).
  int lag_frames() const noexcept { return lag_; }
  /// Forgets everything (the frames still held are dropped).
  void reset() noexcept;

 private:
  struct Slot {
    double time = 0;
    bool body_valid = false;
    Pose world_T_body;
    int64_t tag = 0;
    int count = 0;
  };
  Tracker lead_, lag_tracker_;
  LabelModel model_;
  double lag_s_;
  int cap_, max_markers_;
  int lag_ = 0;          // frames
  int64_t seen_ = 0;     // frames taken
  double first_time_ = 0;
  int64_t first_tag_ = 0;
  std::vector<Slot> slots_;                          // cap_ + 1 frames, ring
  std::vector<float> markers_;                       // (cap_ + 1) x max_markers x 3
  std::vector<LabelFrom> from_;    // cap_ + 1 backpointers, ring
  LabelScores scores_{}, next_{};
  int64_t out_tag_ = 0;
  double out_time_ = 0;
  const float* out_markers_ = nullptr;
  int out_count_ = 0;
  bool out_body_valid_ = false;
  Pose out_body_;
  FrameOutput scratch_;
};

}  // namespace ft
