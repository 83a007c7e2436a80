// Solving a recorded live5 take offline: what `fingertrack solve` does, as a library function.
// The tracker runs through the take's unlabelled cloud frame by frame; by default a first pass
// records what each frame told the label filter and the labels the whole take supports best
// (label_viterbi) drive a second pass; `online` gives exactly what `serve` gives live. The
// caller gets every solved frame, in order, and writes or scores it as it likes: nothing of
// the take is copied.
#pragma once
#include <limits>
#include <array>
#include <functional>
#include <span>
#include <vector>

#include "fingertrack/io/bundle.h"
#include "fingertrack/runtime/side.h"
#include "fingertrack/core/alive_tracks.h"
#include "fingertrack/core/take.h"
#include "fingertrack/runtime/tracker.h"

namespace ft {

/// A take's frames as the tracker's input: the visible unlabelled markers and the hand's rigid
/// body. The take and the body must outlive it; frames are asked for in increasing order.
class TakeCloud {
 public:
  TakeCloud(const Take& take, const RigidBodyTrack& body);
  /// Frame f (its marker buffer stays valid until the next call).
  FrameInput at(size_t f);
  /// The take's track (index into Take::markers) of each marker of the last frame given.
  std::span<const size_t> tracks() const noexcept { return track_; }

 private:
  const Take& take_;
  const RigidBodyTrack& body_;
  AliveTracks alive_;
  std::vector<float> xyz_;
  std::vector<size_t> track_;
};

/// The fingertips (hand frame, as measured) of every frame with exactly five candidates and the
/// body in view; body_T_hand is the inverse of the calibration's hand_T_body.
std::vector<std::array<Vec3, 5>> five_tip_frames(const Take& take, const RigidBodyTrack& body, const Pose& body_T_hand);

/// The take's hand scale (m) from those frames (features.h's rule); NaN when there are none.
double take_scale(const std::vector<std::array<Vec3, 5>>& five_tip_frames);

/// Which hand the take shows, from its fingertips alone (side.h); cfg's side is ignored.
SideDecision detect_take_side(const Take& take, const RigidBodyTrack& body, const ModelBundle& bundle, const TrackerConfig& cfg);

struct SolveOptions {
  TrackerConfig tracker;          ///< side, scale, mounting, smoothing: as the live tracker takes them
  bool online = false;            ///< labels from what came before, exactly as serve gives them
  double label_lag_s = 0;         ///< with online: the fixed lag of serve --label-lag (s)
  float ambiguous_margin = 2.0f;  ///< whole-take labels with a margin below this (label_filter.h's units) are flagged ambiguous
  /// Whole take: a finger the tracks leave without a marker takes the take's track it takes
  /// next, or held before, where its life with the finger supports it (tips_from_track_life).
  bool fill_from_track_life = true;
};

/// A tip found from a track's life: in frame `frame`, finger `finger` takes the take's track `track`.
struct GivenTip {
  size_t frame = 0;
  int finger = 0;
  int32_t track = -1;
};

/// Offline, from the whole take: each unbroken track of the take keeps the finger its life
/// gives it. Where the tracker's tracks leave a finger without a marker (a newcomer doubted, a
/// tip held while a ghost had its place) but the take's track that the finger takes just
/// after, or held just before, is in view and held by no track, the finger takes that track
/// there, if it holds it, beyond that stretch, for at least as long as the stretch lasts (a
/// ghost taken for a moment is not filled in). perms: the labels per frame
/// (permutations()); track_ids: the take's track each of the tracker's five tracks held per
/// frame (-1: none). A track two fingers would take in one frame goes to neither. What one
/// round gives supports the next, until a round gives nothing more. Sorted by frame, then finger.
/// next: the take's track that continues each track after a gap (continued_tracks; empty:
/// none), so that a marker the mocap system lost for a moment and took up again under another
/// track is one life, filled one track at a time.
std::vector<GivenTip> tips_from_track_life(const Take& take, const std::vector<uint8_t>& perms, const std::vector<std::array<int32_t, 5>>& track_ids,
                                           const std::vector<int32_t>& next = {});

/// The take's tracks that continue one another: next[i] is the track that starts at most
/// max_gap_s after track i ended, within max_apart_m of where it ended in the rigid body's
/// frame, where neither has another such partner (-1: none). A tip held still while it flickers
/// in and out of view (a fist) is one marker to the system's tracks only between its gaps.
std::vector<int32_t> continued_tracks(const Take& take, const RigidBodyTrack& body, double max_gap_s = 0.1, double max_apart_m = 0.005);

/// One solved frame, as the sink gets it.
struct SolvedFrame {
  size_t frame = 0;
  const FrameInput& input;                  ///< what the tracker was given
  const FrameOutput& output;                ///< what it gave (kFlagAmbiguous added offline)
  std::span<const size_t> track_of_marker;  ///< the take's track of each input marker (output.marker_of_finger indexes it)
};

struct SolveSummary {
  size_t frames = 0;
  double tracker_s = 0;  ///< time in the tracker, both passes (s)
  std::array<size_t, kTrackerFlags> flag_count{};  ///< frames with each flag bit
  /// How much the solved hand's bone lengths vary (side.h's BoneSpread over stretches of a
  /// second: the median, 0.021 = 2.1 %) and over how many stretches; NaN when none.
  double bone_spread = std::numeric_limits<double>::quiet_NaN();
  size_t bone_stretches = 0;
};

/// Solves every frame of the take in order on the model (shared by both passes' trackers),
/// calling sink(frame) for each and progress(pass, frame) every 1,024 frames. Throws
/// std::invalid_argument for a label lag without online.
SolveSummary solve_take(const Take& take, const RigidBodyTrack& body, std::shared_ptr<const TrackerModel> model, const SolveOptions& opt,
                        const std::function<void(const SolvedFrame&)>& sink,
                        const std::function<void(const char* pass, size_t frame)>& progress = {});

}  // namespace ft
