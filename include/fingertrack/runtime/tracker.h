// The real-time tracker: rigid-body pose and an unlabelled marker cloud in, 20 joints
// of the hand in world coordinates out. Eigen only; every buffer is allocated at
// construction and process() neither allocates nor throws.
#pragma once
#include <array>
#include <cstdint>
#include <memory>
#include <string>

#include "fingertrack/io/bundle.h"
#include "fingertrack/core/geometry.h"
#include "fingertrack/core/label_filter.h"
#include "fingertrack/core/labelling.h"
#include "fingertrack/core/topology.h"

namespace ft {

/// Status flags of a frame (FrameOutput::flags) and of a finger (finger_flags).
enum TrackerFlag : uint32_t {
  kFlagOk = 0,
  kFlagBodyLost = 1u << 0,         ///< rigid body not tracked: the last pose is held
  kFlagBodyJump = 1u << 1,         ///< rigid body moved implausibly far in one frame
  kFlagTipOccluded = 1u << 2,      ///< a fingertip is missing: its last state is held
  kFlagExtraCandidates = 1u << 3,  ///< more than five candidates (ghosts, the other hand)
  kFlagLowConfidence = 1u << 4,    ///< the labeller is unsure
  kFlagOutOfRange = 1u << 5,       ///< inputs unlike the training data; the output is held or clamped
  kFlagNotInitialised = 1u << 6,   ///< no hand seen yet: joints are at the hand's origin
  kFlagFromHistory = 1u << 7,      ///< labels kept from the history over the labeller's
  kFlagAmbiguous = 1u << 8,        ///< offline: the whole take fits another labelling of this frame almost as well
};
inline constexpr int kTrackerFlags = 9;
/// Name of flag bit b (0 to kTrackerFlags - 1): "body_lost", ..., "ambiguous"; "?" beyond.
const char* tracker_flag_name(int bit) noexcept;

struct TrackerConfig {
  double scale = 0;             ///< hand scale (m); 0: the bundle's default
  Pose hand_T_body;             ///< rigid-body mounting on the hand (calibration)
  Side side = Side::Right;      ///< the hand (a left one is mirrored into the right hand the model knows)
  double continuity_gate = 0.03;   ///< a candidate this close to a finger's last tip is that finger (m)
  /// How long an occluded tip's track follows it by continuity, or a lost body is held (s; the
  /// same at any frame rate: 240 frames at 240 Hz, 100 at 100 Hz; 240 frames at every rate
  /// before 2026-12-22). Beyond it the tip's track is dead (the labeller may give it any marker
  /// anew) and its last place in the hand still feeds the pose, flagged kFlagTipOccluded; the
  /// hand goes only with the body. Where the caller gives no times, frames count at 240 Hz.
  double hold_s = 1.0;
  /// A track held this long (s) may take up a marker nobody claimed, as a dead one does (the
  /// labeller chooses; the ghost test vets it). 0: only when the hold has ended.
  double retake_s = 0.1;
  double body_jump = 0.15;      ///< a rigid-body step larger than this (m) is flagged
  float min_confidence = 0.5f;  ///< below this the labeller is "unsure"
  /// A marker a track takes again (after being unseen) that makes the labeller change its mind
  /// about the tracks seen all along (where the change involves it: it labelled anew, or a track
  /// given its finger) is left out, the track held, for up to this long (s): the ghost test; a
  /// marker doubted, gone at most 0.1 s and back where it was doubted goes on with its doubt. 0: never. Live a doubted tip is a held tip the user sees, so the doubt is
  /// short (0.25 s; 0.5 s before 2026-12-22: docs/real-hands.md).
  double doubt_newcomer_s = 0.25;
  /// The same for solve's whole-take labels (both passes): a real tip doubted there is given
  /// back from its track's life (solve.h, tips_from_track_life), so the doubt may last longer.
  double whole_take_doubt_newcomer_s = 0.5;
  /// A tip hidden at most this long (s) that comes back within 12 mm of where its track lost it,
  /// by the track's own step, is the tip the track had: no newcomer, so the ghost test does not
  /// doubt it (not in a frame where two tracks' markers are within 8 mm). (Simulated 60-s take:
  /// a thumb back 0.03 s after it was hidden in a pinch, the labeller unsure of thumb and index,
  /// was doubted and held out 0.25 s live, 0.29 s over the whole take; 0.1 s until the simulated
  /// ghost-heavy take 4, whose middle tip came back in place after 0.125 s.) 0: every tip that
  /// comes back is vetted.
  double back_in_place_s = 0.15;
  /// Markers no track took are followed from frame to frame, and none is taken by a track that
  /// had a marker of its own beside it (a tip is in one place): ghosts stay out. A tip back in
  /// place after a flicker (hidden at most 0.03 s) keeps the spell it had before it; a marker
  /// held less than 0.25 s and lost no longer speaks against those that came beside it.
  bool ghost_memory = true;
  /// A hidden track that comes back by a long step took the first marker in its widened gate;
  /// for this long after (s) a marker that appears where it lost its tip (within 20 mm, and
  /// within half the step) is taken instead: a ghost that came just before the tip is given up
  /// for it. 0: never.
  double second_look_s = 0.05;
  /// A hidden track back by a long step after being unseen retake_s or longer may hold another
  /// track's tip, as one taken up anew may: for this long (s) its labels trade cheaply
  /// (LabelModel::settle_swap) with a track whose marker came after the first last held a tip it
  /// was sure of (two tips hidden together and back one by one), where otherwise only continuity
  /// says whether two tracks traded. 0 (or retake_s 0: no held track is taken up before the hold
  /// ends): never.
  double reopen_s = 0.2;
  /// The same for solve's whole-take labels: 0, for there the labeller's evidence after the step
  /// reaches back through the tracks' continuity, and a cheap trade would let the labeller's view
  /// before it stand (the real capture's second half, ten times synth's ghosts, seed 20: 0.12 ->
  /// 0.70 s with 0.2).
  double whole_take_reopen_s = 0;
  /// In a frame with one tip hidden for at most this long (s), the labeller's evidence of the
  /// other four tracks (the hidden tip at its last place) still reaches the label filter, not of
  /// the hidden track: tips hidden in turn (a fist, a grasp) otherwise leave the labels without
  /// evidence while they last. 0: evidence only from frames with all five.
  double partial_evidence_s = 0.1;
  LabelModel labels;            ///< how the labeller's evidence and the track history decide the labels (label_filter.h)
  /// How far a tip may stray from its track between frames before two tracks trading markers
  /// becomes implausible (m): the sd of the association's motion model, to which 0.15 m/s of
  /// the time unseen is added (label_filter.h, LabelStep::swap). 1 mm: tips 2 cm apart do not
  /// trade markers, so a labeller misled for a second in a grasp (label_filter.h) does not
  /// carry the labels with it (docs/real-hands.md; 3 mm before).
  double swap_sd = 0.001;
  /// Offline (solve's whole-take labels): the same, and the label model, stricter than live:
  /// with the whole take in view a track keeps the finger its whole life supports, so other
  /// changes than swaps and refills are made dear (docs/real-hands.md).
  double whole_take_swap_sd = 0.001;
  LabelModel whole_take_labels = whole_take_label_model();
  /// How many orders of the five markers the labeller sees in each frame: 1, the network once
  /// in the tracks' order; 5 (an assignment labeller), the five cyclic shifts of the markers
  /// sorted by azimuth, their log-probabilities averaged, so that the labels do not depend on
  /// the order the markers come in (the real capture: single-frame labels 98.29 -> 100 %), at
  /// 2.4 times the per-frame time; the tracker's labels gain less (docs/real-hands.md, "The
  /// labeller in five orders"), so 1 stays the default.
  int labeller_orders = 1;
  bool smoothing = false;       ///< One Euro filter on the predicted joints, in the hand frame (no lag behind the hand)
  /// One Euro parameters (Hz, s/m, Hz), for joints relative to the hand: a 5 Hz floor and a
  /// cutoff that rises 50 Hz per m/s (simulated 20 s take: jitter / 8.5, error + 2 %).
  double oe_min_cutoff = 5.0, oe_beta = 50.0, oe_d_cutoff = 1.0;
};

struct FrameInput {
  double time = 0;           ///< seconds
  bool body_valid = false;
  Pose world_T_body;
  const float* markers = nullptr;  ///< x y z per marker, metres, world frame, any order
  int marker_count = 0;
};

struct FrameOutput {
  std::array<Eigen::Vector3f, 20> joints;  ///< skin markers: world, metres, joint_index order (15 predicted + the 5 measured tips)
  /// Joint centres (world, joint_index order, the tips' ends of bone included) when the model
  /// predicts them (has_centres); what a skeleton is driven with.
  std::array<Eigen::Vector3f, 20> centres;
  bool has_centres = false;
  std::array<float, 5> confidence{};       ///< per finger, 0..1
  std::array<uint32_t, 5> finger_flags{};
  std::array<int, 5> marker_of_finger{};   ///< index into the input markers, -1 when held
  uint32_t flags = 0;
};

/// The networks of a bundle, checked and laid out for the per-frame path once, then never
/// written: one model serves any number of Trackers (one per hand), from any threads.
class TrackerModel {
 public:
  /// Throws std::invalid_argument when the bundle's networks are not 15-64-64-64-{25|5},
  /// 15-64-64-64-45 and (optional) 15-64-64-64-60.
  explicit TrackerModel(const ModelBundle& bundle);
  ~TrackerModel();
  TrackerModel(const TrackerModel&) = delete;
  TrackerModel& operator=(const TrackerModel&) = delete;
  /// A model to share.
  static std::shared_ptr<const TrackerModel> load(const ModelBundle& bundle);
  /// Whether the real-time tracker runs the bundle's network shapes (what the constructor checks).
  static bool runs(const ModelBundle& bundle) noexcept;
  bool has_centres() const noexcept;
  double default_scale() const noexcept;  ///< metres
  struct Nets;  ///< internal (tracker.cpp)
  const Nets& nets() const noexcept { return *nets_; }

 private:
  std::unique_ptr<Nets> nets_;
};

/// One hand's tracker: its state (tracks, label belief, filters, scale) on a shared model.
class Tracker {
 public:
  /// A tracker with a model of its own. Throws std::invalid_argument as TrackerModel does.
  Tracker(const ModelBundle& bundle, const TrackerConfig& cfg);
  /// A tracker on a shared model (the model stays alive while any tracker holds it).
  Tracker(std::shared_ptr<const TrackerModel> model, const TrackerConfig& cfg);
  const std::shared_ptr<const TrackerModel>& model() const noexcept;
  ~Tracker();
  Tracker(Tracker&&) noexcept;
  Tracker& operator=(Tracker&&) noexcept;

  /// One frame. Never allocates, never throws, never writes NaN.
  void process(const FrameInput& in, FrameOutput& out) noexcept;
  /// One frame with its labels decided elsewhere (offline, by label_viterbi over the steps a
  /// first pass recorded): track k is finger permutations()[perm][k]. The tracks, the history
  /// and everything else are as process() would make them.
  void process_labelled(const FrameInput& in, int perm, FrameOutput& out) noexcept;
  /// The same, with tips found elsewhere (offline, from the life of the take's tracks):
  /// tip_of_finger[f] >= 0 is the input marker (index into in.markers) that finger f takes
  /// as its tip if no track gives it one this frame; it feeds the pose and the output only,
  /// never the tracks, so later frames are as process_labelled(in, perm, out) makes them.
  /// A marker another finger holds, or one that is no candidate, is ignored.
  void process_labelled(const FrameInput& in, int perm, const std::array<int, 5>& tip_of_finger, FrameOutput& out) noexcept;
  /// One frame up to its labels and fingertips, without the pose networks: the tracks, the
  /// label belief and last_label_step() go on exactly as with process(), and out's labels,
  /// confidences and flags are process()'s but for those of the pose (kFlagOutOfRange, the
  /// low-confidence finger flags); out's joints and centres are not written. For the passes
  /// that need only the labels: the first pass of whole-take labels, the lead of a label lag,
  /// the side test. Never allocates, never throws.
  void process_labels(const FrameInput& in, FrameOutput& out) noexcept;
  /// What the last frame told the label filter (its evidence, swaps and refills).
  const LabelStep& last_label_step() const noexcept;
  /// The input marker (index into the last frame's in.markers) each of the five tracks held
  /// in the last frame, -1 for none: with the permutation of that frame, which finger took which.
  const std::array<int, 5>& last_marker_of_track() const noexcept;
  /// Runs the networks on the last frame's fingertips and discards the result: no state
  /// changes. A busy-polling service calls it between frames (on the thread that calls
  /// process()) so that the weights and the code stay in the caches; never allocates.
  void warm() const noexcept;
  /// Forgets the history (next frame starts afresh).
  void reset() noexcept;
  const TrackerConfig& config() const noexcept;

  /// The networks alone on tips already in the hand frame (right-handed), in finger order:
  /// the pose estimator's 15 joints. For benchmarks and golden tests.
  void pose_only(const std::array<Eigen::Vector3f, 5>& tips_hand, float scale, std::array<Eigen::Vector3f, 15>& joints) const noexcept;
  /// The same for the joint-centre network: the 20 centres (hand frame, right-handed); false
  /// (centres untouched) when the model has none.
  bool centres_only(const std::array<Eigen::Vector3f, 5>& tips_hand, float scale, std::array<Eigen::Vector3f, 20>& centres) const noexcept;
  /// Labeller, one-to-one assignment and pose estimator on five candidates (hand frame,
  /// right-handed, any order): the per-frame core of process(), without history.
  void networks(const std::array<Eigen::Vector3f, 5>& cand_hand, float scale, Labels& labels,
                std::array<Eigen::Vector3f, 15>& joints) const noexcept;
  /// Batch solving: networks() for n sets of five candidates at once, as matrix products
  /// (several times the throughput of one frame at a time). Uses scratch the tracker owns, so
  /// one tracker per thread; never allocates, never throws.
  void networks_batch(const std::array<Eigen::Vector3f, 5>* cand, int n, float scale, Labels* labels,
                      std::array<Eigen::Vector3f, 15>* joints) const noexcept;
  /// Instruction set networks_batch() uses on this CPU: "avx512" (chosen at run time, also in
  /// the default build), "avx2" or "generic".
  static const char* batch_instruction_set() noexcept;
  /// The labeller alone: raw outputs for five candidates in the given order (the network once).
  void labeller_only(const std::array<Eigen::Vector3f, 5>& cand_hand, float scale, float* out) const noexcept;
  /// The labeller's logits as this tracker weighs them (TrackerConfig::labeller_orders; with
  /// 5 the same, to rounding, in any order of the candidates): what networks() decodes.
  void labeller_logits(const std::array<Eigen::Vector3f, 5>& cand_hand, float scale, float* out) const noexcept;

 private:
  void run(const FrameInput& in, int forced_perm, bool pose, const std::array<int, 5>* tip_of_finger, FrameOutput& out) noexcept;
  struct Impl;
  std::unique_ptr<Impl> impl_;
  friend struct TrackerInternals;  // the tests of each stage (tests/runtime/test_tracker_stages.cpp)
};

/// Estimates the mounting and the hand scale from frames of a flat, open hand (labelled
/// train20 or live5 tips with the rigid body): x towards the middle fingertip, y the normal
/// of the fingertips' plane on the rigid body's side, scale from the tip radii.
struct Calibration {
  Pose hand_T_body;
  double scale = 0;
  double residual = 0;  ///< rms distance of the tips from their plane (m)
  size_t frames = 0;
};

}  // namespace ft
