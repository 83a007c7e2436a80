#include "fingertrack/runtime/lagged_tracker.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ft {

LaggedTracker::LaggedTracker(const ModelBundle& bundle, const TrackerConfig& cfg, double lag_s, int max_frames, int max_markers)
    : LaggedTracker(TrackerModel::load(bundle), cfg, lag_s, max_frames, max_markers) {}

LaggedTracker::LaggedTracker(std::shared_ptr<const TrackerModel> model, const TrackerConfig& cfg, double lag_s, int max_frames, int max_markers)
    : lead_(model, cfg), lag_tracker_(model, cfg), model_(cfg.labels), lag_s_(lag_s), cap_(max_frames), max_markers_(max_markers) {
  if (!(lag_s > 0) || !std::isfinite(lag_s)) throw std::invalid_argument("label lag: expected a positive number of seconds");
  if (max_frames < 1 || max_markers < 5) throw std::invalid_argument("label lag: buffer of at least 1 frame and 5 markers expected");
  slots_.resize(static_cast<size_t>(cap_) + 1);
  markers_.resize(slots_.size() * static_cast<size_t>(max_markers_) * 3);
  from_.resize(slots_.size());
  reset();
}

int LaggedTracker::frames_for(double lag_s, double rate, int max_frames) noexcept {
  return std::clamp(static_cast<int>(std::lround(lag_s * rate)), 1, std::max(1, max_frames));
}

void LaggedTracker::reset() noexcept {
  lead_.reset();
  lag_tracker_.reset();
  scores_ = LabelScores::start(model_);
  lag_ = 0;
  seen_ = 0;
  out_markers_ = nullptr;
  out_count_ = 0;
}

bool LaggedTracker::process(const FrameInput& in, int64_t tag, FrameOutput& out) noexcept {
  const size_t n = slots_.size();
  const size_t at = static_cast<size_t>(seen_ % static_cast<int64_t>(n));
  // Keep the frame: the lag tracker replays it later.
  Slot& s = slots_[at];
  s.time = in.time;
  s.body_valid = in.body_valid;
  s.world_T_body = in.world_T_body;
  s.tag = tag;
  s.count = std::clamp(in.marker_count, 0, max_markers_);
  float* m = markers_.data() + at * static_cast<size_t>(max_markers_) * 3;
  if (s.count > 0) std::copy(in.markers, in.markers + 3 * s.count, m);
  const FrameInput kept{s.time, s.body_valid, s.world_T_body, m, s.count};

  lead_.process_labels(kept, scratch_);  // only its label steps are used
  label_step(model_, scores_, lead_.last_label_step(), next_, &from_[at]);
  scores_ = next_;
  if (seen_ == 0) first_time_ = in.time, first_tag_ = tag;
  if (seen_ == 1) {
    // The frame interval from the first two frames: their time apart over their numbers apart
    // (a frame lost in between does not halve the lag).
    const double dt = in.time - first_time_;
    const double frames_apart = tag > first_tag_ ? static_cast<double>(tag - first_tag_) : 1.0;
    const double rate = dt > 0 && std::isfinite(dt) ? frames_apart / dt : 240.0;
    lag_ = frames_for(lag_s_, rate, cap_);
  }
  ++seen_;
  if (lag_ == 0 || seen_ <= lag_) return false;

  // The best labelling of the newest frame, traced back lag frames.
  int p = scores_.best_state();  // its trace starts in the state, trusted or misled
  for (int k = 0; k < lag_; ++k) p = from_[(at + n - static_cast<size_t>(k)) % n][static_cast<size_t>(p)];
  p %= kPerms;
  const size_t old = (at + n - static_cast<size_t>(lag_)) % n;
  const Slot& o = slots_[old];
  const float* om = markers_.data() + old * static_cast<size_t>(max_markers_) * 3;
  lag_tracker_.process_labelled(FrameInput{o.time, o.body_valid, o.world_T_body, om, o.count}, p, out);
  out_tag_ = o.tag;
  out_time_ = o.time;
  out_markers_ = om;
  out_count_ = o.count;
  out_body_valid_ = o.body_valid;
  out_body_ = o.world_T_body;
  return true;
}

}  // namespace ft
