// Which NatNet frames to hand on, from their frame numbers and the server's clock. Motive's
// numbers are not a simple counter: a take played in a loop, scrubbed back or restarted numbers
// its frames anew, the same frame can arrive twice (multicast and unicast), and anyone on the
// network can send a frame with any number. The rules:
//   - a frame equal in number and stamps to one of the last 16 handed on is a duplicate;
//   - a frame up to kMaxGap numbers after the last one, neither older nor more than
//     kMaxStepSeconds newer by the server's clock, is in sequence (the numbers skipped are
//     counted as missing once the stream goes on after them);
//   - any other frame is out of sequence: it starts a new sequence at once when the server's
//     clock says it is newer (within kMaxStepSeconds), as when a take loops; otherwise only
//     once kConfirm frames numbered one after the other (and later by the clock) have come,
//     so stale or forged frames cannot take over and a stream that really restarted is
//     followed within a few frames. Such runs are kept in a table by number, so that frames
//     of other numbers arriving in between (a flood) do not break the run of the real stream.
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>

namespace ft::live::natnet {

enum class FrameVerdict { Deliver, Duplicate, Stale };

struct SequencerStats {
  uint64_t missing = 0;     ///< numbers skipped in sequence (frames lost on the network), counted once the stream went on
  uint64_t duplicates = 0;  ///< the same frame again
  uint64_t stale = 0;       ///< out of sequence and not (yet) confirmed: not handed on
  uint64_t resyncs = 0;     ///< new sequences taken up (take looped or scrubbed, server restarted)
};

class FrameSequencer {
 public:
  static constexpr int64_t kMaxGap = 2000;
  static constexpr int kConfirm = 3;
  static constexpr double kMaxStepSeconds = 5;

  /// ticks_per_second: the rate of the server's high-resolution stamps (ServerInfo).
  explicit FrameSequencer(double ticks_per_second = 1e9) noexcept { set_clock(ticks_per_second); }
  void set_clock(double ticks_per_second) noexcept;
  /// The verdict on the next frame received: its number, its transmit stamp (0 when the
  /// server sends none, before NatNet 3.0) and its timestamp (seconds).
  FrameVerdict next(int32_t frame_number, uint64_t stamp, double timestamp) noexcept;
  const SequencerStats& stats() const noexcept { return st_; }

 private:
  struct Seen {
    int32_t number = 0;
    uint64_t stamp = 0;
    double timestamp = 0;
  };
  // +1: newer within kMaxStepSeconds; 0: same time or no clock to compare; -1: older or far ahead.
  int newer(uint64_t stamp, double timestamp) const noexcept;
  void take(int32_t frame_number, uint64_t stamp, double timestamp) noexcept;

  // A run of out-of-sequence frames, filed under the number its next frame must have.
  struct Run {
    Seen last;
    int length = 0;
  };
  static constexpr size_t kRuns = 256;
  void resync(int32_t frame_number, uint64_t stamp, double timestamp) noexcept;

  SequencerStats st_;
  double max_step_ticks_ = 5e9;
  bool have_ = false;
  Seen last_;
  int64_t pending_gap_ = 0;
  std::array<Run, kRuns> runs_{};
  std::array<Seen, 16> recent_{};
  size_t recent_n_ = 0, recent_at_ = 0;
};

}  // namespace ft::live::natnet
