#include "fingertrack/live/sequencer.h"

#include <cmath>

namespace ft::live::natnet {

void FrameSequencer::set_clock(double ticks_per_second) noexcept {
  max_step_ticks_ = (std::isfinite(ticks_per_second) && ticks_per_second > 0 ? ticks_per_second : 1e9) * kMaxStepSeconds;
}

int FrameSequencer::newer(uint64_t stamp, double timestamp) const noexcept {
  if (stamp && last_.stamp) {
    if (stamp == last_.stamp) return 0;
    return stamp > last_.stamp && static_cast<double>(stamp - last_.stamp) <= max_step_ticks_ ? 1 : -1;
  }
  if (std::isfinite(timestamp) && std::isfinite(last_.timestamp)) {
    if (timestamp == last_.timestamp) return 0;
    return timestamp > last_.timestamp && timestamp - last_.timestamp <= kMaxStepSeconds ? 1 : -1;
  }
  return 0;
}

void FrameSequencer::take(int32_t frame_number, uint64_t stamp, double timestamp) noexcept {
  last_ = {frame_number, stamp, timestamp};
  have_ = true;
  recent_[recent_at_] = last_;
  recent_at_ = (recent_at_ + 1) % recent_.size();
  if (recent_n_ < recent_.size()) ++recent_n_;
}

FrameVerdict FrameSequencer::next(int32_t frame_number, uint64_t stamp, double timestamp) noexcept {
  for (size_t i = 0; i < recent_n_; ++i) {
    const Seen& s = recent_[i];
    // Bitwise-equal timestamps: NaN never equals itself, yet the same datagram twice is a duplicate.
    if (s.number == frame_number && s.stamp == stamp && (s.timestamp == timestamp || (std::isnan(s.timestamp) && std::isnan(timestamp)))) {
      ++st_.duplicates;
      return FrameVerdict::Duplicate;
    }
  }
  if (!have_) {
    take(frame_number, stamp, timestamp);
    return FrameVerdict::Deliver;
  }
  const int64_t d = static_cast<int64_t>(frame_number) - last_.number;
  const int when = newer(stamp, timestamp);
  if (d > 0 && d <= kMaxGap && when >= 0) {
    // The gap before the previous frame is confirmed now that the stream went on after it.
    st_.missing += static_cast<uint64_t>(pending_gap_);
    pending_gap_ = d - 1;
    take(frame_number, stamp, timestamp);
    return FrameVerdict::Deliver;
  }
  // Out of sequence.
  if (when > 0) {
    resync(frame_number, stamp, timestamp);
    return FrameVerdict::Deliver;
  }
  // Does it continue a run of frames numbered one after the other, later by the clock?
  Run& r = runs_[static_cast<uint32_t>(frame_number) % kRuns];
  const bool continues = r.length > 0 && r.last.number + 1 == frame_number &&
                         (stamp && r.last.stamp ? stamp > r.last.stamp : !(timestamp < r.last.timestamp));
  const int length = continues ? r.length + 1 : 1;
  r.length = 0;
  if (length >= kConfirm) {
    resync(frame_number, stamp, timestamp);
    return FrameVerdict::Deliver;
  }
  runs_[(static_cast<uint32_t>(frame_number) + 1) % kRuns] = {{frame_number, stamp, timestamp}, length};
  ++st_.stale;
  return FrameVerdict::Stale;
}

void FrameSequencer::resync(int32_t frame_number, uint64_t stamp, double timestamp) noexcept {
  ++st_.resyncs;
  pending_gap_ = 0;
  for (auto& r : runs_) r.length = 0;
  take(frame_number, stamp, timestamp);
}

}  // namespace ft::live::natnet
