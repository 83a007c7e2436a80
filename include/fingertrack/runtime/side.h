// Which hand a take shows, from the fingertips alone. The tracker runs through the take twice,
// as a right hand and as a left one (mirrored z -> -z into the right hand the model knows), and
// two tests compare the passes over stretches of about a second (poses change on that scale,
// frames within one do not):
// - the labeller's doubt: per frame, how unsure the labeller is of the least sure finger the
//   tracker labelled (-log p, capped as in label_filter.h). A hand taken for the wrong side
//   still fits on the whole, but its labeller keeps doubting some finger the tracks say it is.
// - the bones: bones keep their lengths, so over a stretch the hand the pose network makes of
//   the right side keeps its 15 bone lengths (the last of each finger to its measured tip)
//   steadier than the wrong side's. The labeller alone can be sure of both sides when a pose
//   lies outside what it was trained on (the real Qualisys capture in the frame `adapt` fitted:
//   a thumb curled under the palm, mirrored, reads as a little finger curled there too); the
//   pose it implies cannot keep its bones (docs/real-hands.md).
// The stretches that tell go into an exact Wilcoxon signed-rank test per cue. The labeller's,
// when decisive, decides (on the real capture in the rigid body's own frame, 27 degrees off the
// hand frame, the bones of both sides are loose and their test points to the wrong side); the
// bones decide only when the labeller cannot, their side's hand holds together (median spread
// at most max_bone_spread) and the labeller does not lean the other way. Never a guess.
#pragma once
#include <array>
#include <functional>
#include <limits>
#include <vector>
#include <string>

#include "fingertrack/io/bundle.h"
#include "fingertrack/runtime/tracker.h"

namespace ft {

struct SideDecision {
  std::optional<Side> side;  ///< nullopt when not decided
  int for_right = 0;       ///< stretches whose labeller doubt fits a right hand better
  int for_left = 0;        ///< and a left hand
  double p = 1;            ///< two-sided signed-rank test over those stretches
  int bones_for_right = 0; ///< stretches whose bone lengths are steadier as a right hand
  int bones_for_left = 0;  ///< and as a left hand
  double bones_p = 1;      ///< the same test over those
  double bones_spread = 0; ///< when the bone test is decisive: the median spread of its side's bones (sd of log length)
  bool bones_disagree = false;  ///< decided by the labeller with the bone test decisive for the other side
  double mean_nats = 0;    ///< mean difference per frame (left's doubt minus right's)
  size_t frames = 0;       ///< frames the tracker labelled
  bool decided() const { return side.has_value(); }
  /// "right (the labeller: 21 of 22 stretches ... p = 4e-06; the bones ...; 7200 frames)" or why not decided.
  std::string describe() const;
};

/// A hand whose bones vary by more than this (BoneSpread::median) does not hold together: on
/// simulated takes 1.1-2.4 %, on the real Qualisys capture 2.1 % in the hand frame adapt fitted
/// and 5.4 % in its rigid body's own frame, 27 degrees off (docs/real-hands.md).
inline constexpr double kBonesHoldTogether = 0.035;
/// What to do when the bones say the hand frame is off: the advice of solve's bones line and of
/// the side test (one wording for both).
inline constexpr const char* kFrameOffAdvice = "fingertrack calibrate on a flat hand, or calibrate --from-motion on any motion";
/// Whether a hand whose bones vary by spread over that many stretches of a second holds
/// together: fewer than 10 say little (the first is the tracker starting), so they do.
inline bool bones_hold_together(double spread, size_t stretches) { return !(stretches >= 10 && spread > kBonesHoldTogether); }

/// One stretch's sums for the spread of the 15 bone lengths (three per finger, the last to the
/// measured tip) of the hands a tracker makes: fixed size, nothing allocated.
struct BoneStretch {
  std::array<double, 15> s{}, ss{};
  std::array<int, 15> n{};
  size_t frames = 0;
  /// The next frame's output. Frames the network did not make (out of range, not initialised)
  /// and fingers without a measured tip add nothing but the frame count.
  void add(const FrameOutput& out) noexcept;
  /// The sd of the log of each bone's length; NaN for a bone seen in fewer than half the frames.
  std::array<double, 15> spreads() const noexcept;
  /// The mean of the finite spreads when there are 6 or more; NaN otherwise.
  static double mean(const std::array<double, 15>& spreads) noexcept;
};

/// The spread of the bone lengths over stretches of frames: bones keep their lengths, so a
/// hand the pose network cannot hold together (the wrong side, a hand frame far off) shows as
/// spread. For a take (solve, the side test): every stretch kept.
class BoneSpread {
 public:
  explicit BoneSpread(size_t stretch_frames);
  /// The next frame's output, frames in order.
  void add(const FrameOutput& out);
  /// Completed stretches.
  size_t stretches() const { return done_.size(); }
  /// Bone j's (0..14, finger-major) spread over stretch k (BoneStretch::spreads).
  double spread(size_t k, int j) const { return done_[k][static_cast<size_t>(j)]; }
  /// The median over the completed stretches that saw 6 bones or more of their mean spread
  /// (0.021: lengths vary by 2.1 %); NaN when there is none. n, if given: how many there were.
  double median(size_t* n = nullptr) const;

 private:
  size_t len_;
  BoneStretch cur_;
  std::vector<std::array<double, 15>> done_;  // one per stretch (120 B a second of take)
};

/// The same for a live stream (serve's frame thread): stretches of a second of the stream's
/// own time, the last kKeep kept, nothing allocated.
class LiveBoneSpread {
 public:
  static constexpr int kKeep = 30;
  /// The frame's output at the stream's time (s); true when it completed a stretch.
  bool add(const FrameOutput& out, double time) noexcept;
  /// The median over the kept stretches' mean spread; NaN when there is none. n: how many.
  double median(int* n = nullptr) const noexcept;

 private:
  BoneStretch cur_;
  double start_ = std::numeric_limits<double>::quiet_NaN(), last_ = std::numeric_limits<double>::quiet_NaN();
  std::array<double, kKeep> ring_{};
  int count_ = 0, next_ = 0;
};

/// Decides from n frames (frame(i) gives frame i, in order, each exactly once per pass; it is
/// called twice per frame). cfg: the tracker's configuration but for the side; stretch_frames:
/// frames per stretch (about a second's worth); a stretch tells the labeller test when its mean
/// doubt differs by min_nats or more, the bone test when the mean spread of log bone length
/// differs by min_bone_spread (0.005: half a per cent) or more; a test decides when p < max_p.
SideDecision decide_side(const ModelBundle& bundle, const TrackerConfig& cfg, size_t n, const std::function<FrameInput(size_t)>& frame,
                         size_t stretch_frames, double max_p = 0.005, double min_nats = 0.05, double min_bone_spread = 0.005,
                         double max_bone_spread = kBonesHoldTogether);

/// Two-sided p of the exact Wilcoxon signed-rank test of values (zeros left out), ties by mid-ranks.
double signed_rank_p(const std::vector<double>& values);

}  // namespace ft
