// The stages of Tracker::run one by one (src/runtime/tracker_impl.h), each on a frame made for it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "fingertrack/io/bundle.h"
#include "fingertrack/core/labelling.h"
#include "fingertrack/sim/capture.h"
#include "fingertrack/core/topology.h"
#include "fingertrack/runtime/tracker.h"
#include "runtime/tracker_impl.h"

namespace ft {
struct TrackerInternals {
  static Tracker::Impl& of(Tracker& t) { return *t.impl_; }
  using Work = Tracker::Impl::Work;
  static constexpr double kFlicker = Tracker::Impl::kFlicker;
  static constexpr double kYoungSpell = Tracker::Impl::kYoungSpell;
  static constexpr double kSpareProof = Tracker::Impl::kSpareProof;
};
}  // namespace ft

using namespace ft;
using Work = TrackerInternals::Work;

namespace {
const ModelBundle& model() {
  static const ModelBundle b = read_bundle(std::string(FT_SOURCE_DIR) + "/models/default");
  return b;
}

// A flat right hand's fingertips in the hand frame, scaled to a tracker scale of 0.15 m
// (x forward along the fingers, thumb at +y: SPEC §4).
std::array<Eigen::Vector3f, 5> flat_tips() {
  return {Eigen::Vector3f(0.06f, 0.07f, 0.0f), Eigen::Vector3f(0.16f, 0.03f, 0.0f), Eigen::Vector3f(0.17f, 0.0f, 0.0f),
          Eigen::Vector3f(0.16f, -0.025f, 0.0f), Eigen::Vector3f(0.13f, -0.05f, 0.0f)};
}

// A simulated hand's five fingertips (finger order) in its hand frame, and its scale (the largest
// tip radius): what the labeller was trained on.
std::pair<std::array<Eigen::Vector3f, 5>, float> simulated_tips() {
  sim::SynthOptions o;
  o.motion.seconds = 1;
  o.motion.seed = 12;
  o.population.side = Side::Right;
  o.capture.layout = Layout::Live5;
  const auto s = sim::synthesize(o);
  const auto& truth = s.capture.truth.points;
  const Pose hand_T_world = s.motion.world_T_hand[0].inverse();
  std::array<Eigen::Vector3f, 5> tips;
  float r = 0;
  for (int f = 0; f < 5; ++f) {
    tips[f] = (hand_T_world * truth.markers[*truth.find_marker("TM_" + joint_name(joint_index(f, kTipLevel)))].p[0]).cast<float>();
    r = std::max(r, tips[f].norm());
  }
  return {tips, r};
}

// A frame with the body at the origin (hand frame = world frame when the mounting is the identity).
struct Frame {
  std::vector<float> xyz;
  FrameInput in;
  explicit Frame(const std::vector<Eigen::Vector3f>& markers, double time = 0, bool body = true) {
    for (const auto& p : markers) xyz.insert(xyz.end(), {p.x(), p.y(), p.z()});
    in = FrameInput{time, body, Pose{}, xyz.data(), static_cast<int>(markers.size())};
  }
};

TrackerConfig fixed_scale() {
  TrackerConfig c;
  c.scale = 0.15;
  return c;
}

// Stages 1, 2 and 3a on a frame: the frame's working state after continuity.
template <class Impl>
Work through_continuity(Impl& m, const Frame& f, FrameOutput& out) {
  Work w;
  EXPECT_TRUE(m.hand_frame(f.in, out));
  m.find_candidates(f.in, w);
  m.continue_tracks(f.in, w, out);
  return w;
}
// A fresh tracker of cfg (the default configuration unless given) at the given scale.
Tracker tracker_at(float scale, TrackerConfig cfg = {}) {
  cfg.scale = scale;
  return Tracker(model(), cfg);
}
// A tracker of cfg at the given scale whose every track had its tip (tips, finger order) a frame
// before `now`, labelled so by the labeller for 100 frames with all five: a settled tracker for
// a stage to start from.
Tracker settled_tracker(TrackerConfig cfg, float scale, const std::array<Eigen::Vector3f, 5>& tips, double now) {
  Tracker tr = tracker_at(scale, cfg);
  auto& m = TrackerInternals::of(tr);
  for (int k = 0; k < 5; ++k) m.tip[k] = tips[k], m.tip_age[k] = 0, m.seen_time[k] = now - 1 / 240.0, m.lab_ref[k] = static_cast<int8_t>(k), m.lab_ref_n[k] = 100;
  m.ever_seen = 0x1f;
  return tr;
}
// Track k of m last had its tip `seconds` before `now`: unseen since (frames at 240 Hz).
template <class Impl>
void unseen_for(Impl& m, int k, double now, double seconds) {
  m.seen_time[k] = now - seconds;
  m.tip_age[k] = static_cast<int>(std::lround(240 * seconds));
}
// The index of the pair of tracks a and b (a < b) in LabelStep::swap, -1 if none.
int pair_of(int a, int b) {
  for (int q = 0; q < kPairs; ++q)
    if (track_pair(q) == std::array<int, 2>{a, b}) return q;
  return -1;
}
// Frames of still markers at 240 Hz from time t on (t goes on with them); out: the last frame's.
void run_still(Tracker& tr, FrameOutput& out, double& t, int frames, const std::vector<Eigen::Vector3f>& markers) {
  for (int i = 0; i < frames; ++i, t += 1 / 240.0) tr.process(Frame(markers, t).in, out);
}
}  // namespace

TEST(TrackerStages, HandFrameFromTheBodyHeldForAWhileThenLost) {
  TrackerConfig cfg = fixed_scale();
  cfg.hold_s = 3 / 240.0;  // three frames (no times given: frames count at 240 Hz)
  Tracker tr(model(), cfg);
  auto& m = TrackerInternals::of(tr);
  FrameOutput out{};
  EXPECT_FALSE(m.hand_frame(Frame({}, 0, false).in, out));  // never seen a body
  EXPECT_TRUE(out.flags & kFlagNotInitialised);
  out.flags = 0;
  Frame f({});
  f.in.world_T_body.t = Vec3(0.1, 0.2, 0.3);
  ASSERT_TRUE(m.hand_frame(f.in, out));
  EXPECT_EQ(out.flags, 0u);
  EXPECT_LT((m.world_T_hand.t - Vec3(0.1, 0.2, 0.3)).norm(), 1e-12);
  f.in.world_T_body.t = Vec3(0.5, 0.2, 0.3);  // 0.4 m in one frame
  ASSERT_TRUE(m.hand_frame(f.in, out));
  EXPECT_TRUE(out.flags & kFlagBodyJump);
  for (int k = 0; k < 3; ++k) {
    out.flags = 0;
    EXPECT_TRUE(m.hand_frame(Frame({}, 0, false).in, out)) << k;  // held
    EXPECT_TRUE(out.flags & kFlagBodyLost);
  }
  EXPECT_FALSE(m.hand_frame(Frame({}, 0, false).in, out));  // held longer than hold_s
}

// Back after a loss: the hand moved on while its frame was held, so the tracks' tips (and the
// spares) go over into the new hand frame through the world, where the markers did not jump:
// every track keeps its marker. Before, each tip seemed to jump by the hand's motion during the
// loss and continuity paired them anew (simulated 60-s takes: a ring and a pinky track traded
// markers, 1.3 s wrong live). Both sides (the left hand's frame is mirrored).
TEST(TrackerStages, TracksKeepTheirMarkersWhenTheBodyComesBack) {
  const auto [tips, r] = simulated_tips();
  for (Side side : {Side::Right, Side::Left}) {
    TrackerConfig cfg;
    cfg.scale = r;
    cfg.side = side;
    Tracker tr(model(), cfg);
    std::vector<float> xyz(15);
    FrameOutput out;
    int lost_tip_after_return = 0, wrong = 0;
    for (int f = 0; f < 120; ++f) {
      // The hand moves 0.6 m/s along x and turns 4 rad/s about z; the body is lost in frames
      // 40-49 (the tracker holds the frame of frame 39 meanwhile): on its return each tip is
      // 4-5 cm from where it was in the held frame, beyond continuity's 3-cm gate.
      const double t = f / 240.0;
      Pose world_T_hand{Quat(Eigen::AngleAxisd(4.0 * t, Vec3::UnitZ())), Vec3(0.6 * t, 0, 1.0)};
      for (int k = 0; k < 5; ++k) {
        Vec3 p = tips[k].cast<double>();
        if (side == Side::Left) p.z() = -p.z();  // the mirror image of the right hand
        const Vec3 w = world_T_hand * p;
        for (int a = 0; a < 3; ++a) xyz[3 * k + a] = static_cast<float>(w[a]);
      }
      const bool body = f < 40 || f > 49;
      tr.process(FrameInput{t, body, world_T_hand, xyz.data(), 5}, out);
      if (f < 30) continue;  // settled
      for (int k = 0; k < 5; ++k) wrong += out.marker_of_finger[k] != k;
      if (f > 49 && f < 54) lost_tip_after_return += (out.flags & kFlagTipOccluded) != 0;
    }
    EXPECT_EQ(wrong, 0) << (side == Side::Left ? "left" : "right");  // before: 213 of 450, the fingers shifted by one
    EXPECT_EQ(lost_tip_after_return, 0) << (side == Side::Left ? "left" : "right");
  }
}

TEST(TrackerStages, CandidatesAreMarkersAtAFingertipsDistanceMirroredForALeftHand) {
  for (Side side : {Side::Right, Side::Left}) {
    TrackerConfig cfg = fixed_scale();
    cfg.side = side;
    Tracker tr(model(), cfg);
    auto& m = TrackerInternals::of(tr);
    // 0.1 x scale (a rigid-body marker), 0.5 and 1.0 x scale, 2 x scale (the other hand), NaN,
    // 0.28 x scale (inside the palm, nearer than a fingertip can be: the ghost of the 10-minute
    // take that a hidden pinky's track took), 1.45 x scale (beyond a fingertip's reach).
    Frame f({Eigen::Vector3f(0.015f, 0, 0), Eigen::Vector3f(0.075f, 0, 0.01f), Eigen::Vector3f(0.15f, 0.01f, -0.02f),
             Eigen::Vector3f(0.3f, 0, 0), Eigen::Vector3f(NAN, 0, 0), Eigen::Vector3f(0.042f, 0, 0), Eigen::Vector3f(0.2175f, 0, 0)});
    FrameOutput out{};
    ASSERT_TRUE(m.hand_frame(f.in, out));
    Work w;
    m.find_candidates(f.in, w);
    ASSERT_EQ(w.nc, 2);
    EXPECT_EQ(m.cand_index[0], 1);
    EXPECT_EQ(m.cand_index[1], 2);
    const float z = side == Side::Left ? 0.02f : -0.02f;  // a left hand is mirrored through z = 0
    EXPECT_LT((m.cand[1] - Eigen::Vector3f(0.15f, 0.01f, z)).norm(), 1e-6f);
  }
}

TEST(TrackerStages, ContinuityKeepsEachTracksNearestMarkerAndLeavesAFarOneUnused) {
  Tracker tr(model(), fixed_scale());
  auto& m = TrackerInternals::of(tr);
  const auto tips = flat_tips();
  for (int k = 0; k < 5; ++k) m.tip[k] = tips[k], m.tip_age[k] = 0, m.seen_time[k] = -1 / 240.0;  // seen the frame before
  m.ever_seen = 0x1f;
  // Tracks 0 and 3 have their tips 2 mm away (listed in another order), a stray marker sits 10 cm
  // from every track; the others are unseen this frame.
  Frame f({tips[3] + Eigen::Vector3f(0.002f, 0, 0), Eigen::Vector3f(0.1f, 0.0f, 0.1f), tips[0] + Eigen::Vector3f(0, 0.002f, 0)});
  FrameOutput out{};
  Work w = through_continuity(m, f, out);
  ASSERT_EQ(w.nc, 3);
  EXPECT_EQ(w.n_alive, 5);
  EXPECT_EQ(w.cand_of, (std::array<int, 5>{2, -1, -1, 0, -1}));
  EXPECT_FALSE(w.used_c[1]);
  EXPECT_GT(w.cont_conf[0], 0.9f);
}

// The hold is a time, the same at any rate: a tip unseen for 0.9 s keeps its track alive at
// 100 and at 240 Hz, one unseen for 1.1 s does not (before 2026-12-22 it was 240 frames: 2.4 s
// at 100 Hz). Without times (all 0) frames count at 240 Hz.
TEST(TrackerStages, TheHoldIsATimeAtAnyRate) {
  const auto tips = flat_tips();
  for (const double rate : {100.0, 240.0, 0.0}) {
    for (const double unseen_s : {0.9, 1.1}) {
      Tracker tr(model(), fixed_scale());
      auto& m = TrackerInternals::of(tr);
      const double now = rate > 0 ? 10.0 : 0.0;
      const int frames = static_cast<int>(std::lround(unseen_s * (rate > 0 ? rate : 240.0)));
      for (int k = 0; k < 5; ++k) m.tip[k] = tips[k], m.tip_age[k] = 0, m.seen_time[k] = rate > 0 ? now - 1 / rate : 0.0;
      m.ever_seen = 0x1f;
      m.tip_age[1] = frames - 1;  // frames unseen before this one
      m.seen_time[1] = rate > 0 ? now - unseen_s : 0.0;
      Frame f({tips[0], tips[2], tips[3], tips[4]}, now);
      FrameOutput out{};
      Work w = through_continuity(m, f, out);
      EXPECT_EQ(w.alive[1], unseen_s < 1.0) << rate << " Hz, unseen " << unseen_s << " s";
      EXPECT_TRUE(w.alive[0]);
    }
  }
}

// Continuity (3a) gives a marker to the track nearest it, whatever the tracks' gates: the real
// Qualisys capture, frame 3967: the ring's track, seen a frame before, 10 mm from a marker; the
// middle's, hidden 0.11 s (its gate widened), 17 mm from it; the middle's track took it, and the
// ring was wrong for 0.24 s live. Here the ring's last tip 12 mm from the marker, the middle's,
// hidden 0.15 s, 18 mm: nearer in the middle's widened gate (0.30 of it against the ring's
// 0.39), farther in the hand.
TEST(TrackerStages, ContinuityGivesAMarkerToTheNearestTrack) {
  const auto [tips, scale] = simulated_tips();
  TrackerConfig cfg;
  const double now = 10.0;
  Tracker tr = settled_tracker(cfg, scale, tips, now);
  auto& m = TrackerInternals::of(tr);
  const Eigen::Vector3f marker = tips[3] + Eigen::Vector3f(0, 0, 0.012f);
  m.tip[2] = marker + Eigen::Vector3f(0, 0.018f, 0);
  unseen_for(m, 2, now, 0.15);
  Frame f({tips[0], tips[1], marker, tips[4]}, now);
  FrameOutput out{};
  Work w = through_continuity(m, f, out);
  EXPECT_EQ(w.cand_of[3], 2) << "the ring's track, nearest";
  EXPECT_EQ(w.cand_of[2], -1);
  EXPECT_FALSE(w.jumped >> 3 & 1) << "a short step (0.39 of its gate)";
}

// A hidden track that lost a young marker is near where it was sure of its tip (3a): the simulated
// grasp take 7 (hand 8007), frame 4411: the ring's track had stepped to a ghost 39 mm from its
// anchor; the ghost went, and a frame later the ring's tip came back 1 mm from the anchor, 34 mm
// from where the index's track, hidden 0.18 s, had lost its own: the index's track took it, and
// the ring was wrong for 0.38 s live. Without the anchor (settled) the index's track takes it.
TEST(TrackerStages, AHiddenYoungTrackIsNearItsAnchor) {
  const auto [tips, scale] = simulated_tips();
  for (const bool young : {true, false}) {
    TrackerConfig cfg;
    const double now = 10.0;
    Tracker tr = settled_tracker(cfg, scale, tips, now);
    auto& m = TrackerInternals::of(tr);
    const Eigen::Vector3f back = tips[3] + Eigen::Vector3f(0.001f, 0, 0);
    m.tip[3] = tips[3] + Eigen::Vector3f(0, 0, 0.039f);  // the ghost, gone a frame ago
    m.seen_time[3] = now - 2 / 240.0;
    m.tip_age[3] = 1;
    if (young) {
      m.young = m.anchor_open = m.anchor_sure = 0x8;
      m.anchor[3] = tips[3];
      m.anchor_seen[3] = now - 0.06;
      m.young_since[3] = now - 0.05;
    }
    m.tip[1] = back + Eigen::Vector3f(0, 0.034f, 0);  // where the index's track lost its tip
    unseen_for(m, 1, now, 0.18);
    Frame f({tips[0], tips[2], tips[4], back}, now);
    FrameOutput out{};
    Work w = through_continuity(m, f, out);
    EXPECT_EQ(w.cand_of[3], young ? 3 : -1) << (young ? "young" : "settled") << " ring track";
    EXPECT_EQ(w.cand_of[1], young ? -1 : 3);
  }
}

// A tip hidden while it moved fast comes back beyond its track's gate: once the track has been
// held for retake_s it takes the marker nobody claimed, as a dead track does, not a second
// later when the hold ends; held for less, or with retake_s 0, it is held on.
TEST(TrackerStages, AHeldTrackTakesAFarMarkerNobodyClaimedAfterRetakeS) {
  const auto [tips, scale] = simulated_tips();
  for (const double unseen_s : {0.05, 0.15}) {
    for (const double retake_s : {0.0, TrackerConfig{}.retake_s}) {
      TrackerConfig cfg;
      cfg.retake_s = retake_s;
      const double now = 10.0;
      Tracker tr = settled_tracker(cfg, scale, tips, now);
      auto& m = TrackerInternals::of(tr);
      // The index track was last seen 9 cm from where its tip is now (beyond the widest gate).
      m.tip[1] = tips[1] + Eigen::Vector3f(0, 0.09f, 0);
      m.seen_time[1] = now - unseen_s;
      m.tip_age[1] = static_cast<int>(unseen_s * 240);
      Frame f({tips[0], tips[2], tips[3], tips[4], tips[1]}, now);
      FrameOutput out{};
      Work w = through_continuity(m, f, out);
      ASSERT_EQ(w.n_alive, 5);
      ASSERT_EQ(w.cand_of[1], -1) << "beyond the gate";
      m.take_up_dead_tracks(f.in, w);
      const bool expect_taken = retake_s > 0 && unseen_s >= retake_s;
      EXPECT_EQ(w.cand_of[1], expect_taken ? 4 : -1) << "unseen " << unseen_s << " s, retake_s " << retake_s;
      EXPECT_EQ(w.refilled_now, expect_taken ? 0x2 : 0);
      EXPECT_EQ(w.cand_of[0], 0);  // the others keep their markers
      EXPECT_EQ(w.cand_of[4], 3);
    }
  }
}

// The same retake beside another track's marker (3b): in a fist the tips come 12 mm apart (the
// simulated 120-s take of seed 71: the middle tip back 12 mm from the ring's after 0.15 s hidden,
// kept out 0.79 s while 15 mm were asked); a marker closer than kRetakeApart (10 mm) to another
// track's is not taken (a ghost or a split beside that tip).
TEST(TrackerStages, AHeldTrackRetakesATipBesideAnotherAsInAFist) {
  const auto [tips, scale] = simulated_tips();
  for (const float apart_mm : {12.0f, 8.0f}) {
    TrackerConfig cfg;
    const double now = 10.0;
    Tracker tr = settled_tracker(cfg, scale, tips, now);
    auto& m = TrackerInternals::of(tr);
    const Eigen::Vector3f back = tips[3] + (tips[2] - tips[3]).normalized() * (0.001f * apart_mm);
    m.tip[2] = back + Eigen::Vector3f(0, 0, 0.09f);  // lost 9 cm away (beyond the widest gate)
    unseen_for(m, 2, now, 0.15);
    Frame f({tips[0], tips[1], tips[3], tips[4], back}, now);
    FrameOutput out{};
    Work w = through_continuity(m, f, out);
    ASSERT_EQ(w.cand_of[2], -1) << "beyond the gate";
    m.take_up_dead_tracks(f.in, w);
    EXPECT_EQ(w.cand_of[2], apart_mm >= 10 ? 4 : -1) << "the middle's tip " << apart_mm << " mm from the ring's";
    EXPECT_EQ(w.cand_of[3], 2);  // the others keep their markers
  }
}

// The retake (3b) when two tips were hidden together and came back one by one: the ring's came
// first and the middle's track, hidden too, took it as its own; the middle's tip, back beside
// it, is nobody's. With it the labeller trades the two tracks' fingers. The middle's track may
// take it where the ring's track holds a marker it took anew that no frame with all five has
// vetted (the real capture with ghosts added at 3 per second, seed 5: left unclaimed 1.65 s, the
// label filter then trading the two); not where the ring's marker is vetted (the labeller is
// then turning on a settled track, and the newcomer is likely a ghost).
TEST(TrackerStages, AHeldTrackRetakesItsTipWhereAnUnvettedTrackTookAnother) {
  const auto [tips, scale] = simulated_tips();
  for (const bool unvetted : {true, false}) {
    TrackerConfig cfg;
    const double now = 10.0;
    Tracker tr = settled_tracker(cfg, scale, tips, now);
    auto& m = TrackerInternals::of(tr);
    m.tip[3] = tips[2];  // the ring's track holds the middle's tip
    m.unvetted = unvetted ? 0x8 : 0;
    m.tip[2] = tips[2] + Eigen::Vector3f(0, 0, 0.09f);  // the middle's track lost its tip 9 cm away
    unseen_for(m, 2, now, 0.15);
    Frame f({tips[0], tips[1], tips[2], tips[4], tips[3]}, now);
    FrameOutput out{};
    Work w = through_continuity(m, f, out);
    ASSERT_EQ(w.cand_of[3], 2) << "the ring's track keeps the marker it has";
    ASSERT_EQ(w.cand_of[2], -1) << "beyond the gate";
    m.take_up_dead_tracks(f.in, w);
    EXPECT_EQ(w.cand_of[2], unvetted ? 4 : -1) << (unvetted ? "unvetted" : "vetted") << " ring track";
    EXPECT_EQ(w.cand_of[3], 2);
  }
}

// The second look (3a): a middle tip hidden 0.2 s; a ghost 35 mm above it (or further) comes a
// frame before the tip does, and the middle track takes it by a long step. When the tip comes
// back near where it was lost (within 20 mm and within half the step) within second_look_s, the
// track takes it instead (a grasp take: a thumb back 17 mm from where it was lost, the ghost
// 45 mm; not taken with 12 mm); not after that, not with second_look_s 0, not a marker further
// from that place (the tip moved while hidden, and the step had taken it), and not a marker that
// was there, unclaimed, before the step.
TEST(TrackerStages, AHiddenTrackGivesUpAGhostItSteppedToForItsTipComingBack) {
  const auto [tips, scale] = simulated_tips();
  struct Case {
    double second_look_s, back_after_s;
    float back_mm;  // how far from where it was lost the tip comes back
    bool tip_a_spare_from_before;
    bool expect_tip;
    float ghost_mm = 35;  // how far from there the ghost is
  };
  const double look = TrackerConfig{}.second_look_s;
  for (const Case c : {Case{look, 1 / 240.0, 1, false, true}, Case{look, 0.04, 8, false, true}, Case{look, 0.08, 1, false, false},
                       Case{0.0, 1 / 240.0, 1, false, false}, Case{look, 1 / 240.0, 16, false, true}, Case{look, 1 / 240.0, 19, false, false},
                       Case{look, 1 / 240.0, 17, false, true, 45}, Case{look, 1 / 240.0, 22, false, false, 50},
                       Case{look, 1 / 240.0, 1, true, false}}) {
    const Eigen::Vector3f ghost = tips[2] + Eigen::Vector3f(0, 0.001f * c.ghost_mm, 0);
    const Eigen::Vector3f back = tips[2] + Eigen::Vector3f(0.001f * c.back_mm, 0, 0);
    TrackerConfig cfg;
    cfg.second_look_s = c.second_look_s;
    double now = 10.0;
    Tracker tr = settled_tracker(cfg, scale, tips, now);
    auto& m = TrackerInternals::of(tr);
    unseen_for(m, 2, now, 0.2);
    FrameOutput out{};
    // Candidates 0-3 the other tips, 4 the ghost, 5 the middle tip once it is back.
    auto frame_at = [&](double t, bool with_tip) {
      std::vector<Eigen::Vector3f> mk{tips[0], tips[1], tips[3], tips[4], ghost};
      if (with_tip) mk.push_back(back);
      return Frame(mk, t);
    };
    // What tips_in_finger_order keeps of a frame: each track's marker as its last tip.
    auto keep = [&](const Frame& f, const Work& w) {
      for (int k = 0; k < 5; ++k)
        if (w.cand_of[k] >= 0) m.tip[k] = m.cand[w.cand_of[k]], m.tip_age[k] = 0, m.seen_time[k] = f.in.time;
    };
    Frame f1 = frame_at(now, false);
    Work w1 = through_continuity(m, f1, out);
    ASSERT_EQ(w1.cand_of[2], 4) << "the hidden track steps to the ghost";
    ASSERT_TRUE(w1.jumped >> 2 & 1);
    keep(f1, w1);
    // Frames with the ghost alone until the tip comes back.
    for (now += 1 / 240.0; now < 10.0 + c.back_after_s - 1e-9; now += 1 / 240.0) {
      Frame f = frame_at(now, false);
      Work w = through_continuity(m, f, out);
      ASSERT_EQ(w.cand_of[2], 4);
      keep(f, w);
    }
    if (c.tip_a_spare_from_before) {  // the marker there, unclaimed, since before the step: not the tip that was lost
      m.n_spare = 1;
      m.spare_h[0] = m.spare_w[0] = back;
      m.spare_born[0] = 10.0 - 0.05;
      m.spare_frames[0] = 13;
      m.spare_not_of[0] = 0;
    }
    Frame f2 = frame_at(now, true);
    Work w2 = through_continuity(m, f2, out);
    EXPECT_EQ(w2.cand_of[2], c.expect_tip ? 5 : 4) << "second look " << c.second_look_s << " s, tip back after " << c.back_after_s << " s, "
                                                    << c.back_mm << " mm from where it was lost, the ghost " << c.ghost_mm << " mm";
    EXPECT_EQ(w2.used_c[4], !c.expect_tip);
    EXPECT_EQ((w2.jumped >> 2 & 1) != 0, c.expect_tip);  // the tip is a newcomer: the ghost test vets it
    for (int k : {0, 1, 3, 4}) EXPECT_EQ(w2.cand_of[k], k < 2 ? k : k - 1);  // the others keep their markers
  }
}

// A track whose marker another track took (3a) no longer speaks against the spare its marker
// kept from it (the real capture with simulated merges at 22 mm, frame 1830). The ring's track,
// hidden 0.06 s; the middle's track, seen a frame before; a spare 25 mm from the middle's tip,
// kept from the middle's track by the ghost memory (a marker of its own beside it). The marker
// beside the middle's tip is nearer where the ring lost its tip than the middle's last place:
// the ring's track takes it, and the middle's track takes the spare as a newcomer (the ghost test
// vets it). Without a track that took its marker, the middle's track is held and the spare
// stays unused, as before.
TEST(TrackerStages, ATrackWhoseMarkerAnotherTookTakesTheSpareItsMarkerKeptFromIt) {
  const auto [tips, scale] = simulated_tips();
  // ring_takes: the marker beside the middle's tip, nearer where the ring lost its tip, is there
  // (and the middle's track should take the spare); else the middle's tip is hidden.
  for (const bool ring_takes : {true, false}) {
    const double now = 10.0;
    Tracker tr = settled_tracker(TrackerConfig{}, scale, tips, now);
    auto& m = TrackerInternals::of(tr);
    const Eigen::Vector3f marker = tips[2] + Eigen::Vector3f(0, 0, 0.0036f);  // 3.6 mm from the middle's last place
    m.tip[3] = marker + Eigen::Vector3f(ring_takes ? 0.0028f : 0.02f, 0, 0);  // where the ring lost its tip
    unseen_for(m, 3, now, 0.06);
    const Eigen::Vector3f spare = tips[2] + Eigen::Vector3f(0, 0.025f, 0);
    m.n_spare = 1;
    m.spare_h[0] = m.spare_w[0] = spare;
    m.spare_born[0] = now - 0.06;
    m.spare_frames[0] = 14;
    m.spare_not_of[0] = 0x04;  // kept from the middle's track
    const std::string what = ring_takes ? "the ring's track takes the middle's marker" : "nobody takes the middle's marker";
    std::vector<Eigen::Vector3f> markers{tips[0], tips[1], marker, tips[4], spare};
    if (!ring_takes) markers = {tips[0], tips[1], tips[4], spare};  // the middle's tip hidden instead
    Frame f(markers, now);
    FrameOutput out{};
    Work w = through_continuity(m, f, out);
    const int spare_c = static_cast<int>(markers.size()) - 1;
    ASSERT_TRUE(w.kept_from[spare_c] >> 2 & 1) << what << ": the ghost memory keeps the spare from the middle's track";
    if (ring_takes) {
      ASSERT_EQ(w.cand_of[3], 2) << what;
    }
    EXPECT_EQ(w.cand_of[2], ring_takes ? spare_c : -1) << what;
    EXPECT_EQ((w.jumped >> 2 & 1) != 0, ring_takes) << what << ": a newcomer";
  }
}

// The second look looks where the finger the track now is lost its tip (3a). Two tips hidden
// together come back one after the other: the first, the ring's, nearer where the middle's
// tip was lost, goes to the middle's track; the middle's tip, back there, goes to the ring's
// track by a long step; the labeller then trades the two tracks' fingers; a ghost appears
// beside where the ring's tip was lost (the real capture, ten times synth's ghosts, seed 16: the
// ring's track gave the middle's tip up for it, 0.98 s wrong). The ring's track is the middle
// now, and the middle's tip was lost where it came back: the ghost is not taken. Not traded,
// or traded by a labeller unsure of it, the ghost is taken (the look as before); traded, but
// the middle's lost place is older than the ring's loss, no look at all.
TEST(TrackerStages, TheSecondLookLooksWhereTheTracksFingerNowLostItsTip) {
  const auto [tips, scale] = simulated_tips();
  const Eigen::Vector3f apart = (tips[2] - tips[3]).normalized();
  const float d = (tips[2] - tips[3]).norm();
  const Eigen::Vector3f ring_back = tips[2] - 0.3f * d * apart;                       // nearer the middle's lost place
  const Eigen::Vector3f middle_back = tips[2] + std::max(0.0f, 0.036f - d) * apart;  // 36 mm or more from the ring's
  const Eigen::Vector3f ghost = tips[3] + Eigen::Vector3f(0, 0, 0.012f);             // 12 mm from where the ring's tip was lost
  enum class Traded { No, Yes, Unsure, LostBefore };
  for (const Traded traded : {Traded::No, Traded::Yes, Traded::Unsure, Traded::LostBefore}) {
    double now = 10.0;
    Tracker tr = settled_tracker(TrackerConfig{}, scale, tips, now);
    auto& m = TrackerInternals::of(tr);
    unseen_for(m, 2, now, 0.2);
    unseen_for(m, 3, now, 0.2);
    FrameOutput out{};
    auto keep = [&](const Frame& f, const Work& w) {
      for (int k = 0; k < 5; ++k)
        if (w.cand_of[k] >= 0) m.tip[k] = m.cand[w.cand_of[k]], m.tip_age[k] = 0, m.seen_time[k] = f.in.time;
    };
    const Frame a({tips[0], tips[1], ring_back, tips[4]}, now);
    const Work wa = through_continuity(m, a, out);
    ASSERT_EQ(wa.cand_of[2], 2) << "the middle's track takes the ring's tip";
    ASSERT_EQ(wa.cand_of[3], -1);
    keep(a, wa);
    now += 1 / 240.0;
    const Frame b({tips[0], tips[1], ring_back, tips[4], middle_back}, now);
    const Work wb = through_continuity(m, b, out);
    ASSERT_EQ(wb.cand_of[3], 4) << "the ring's track takes the middle's tip";
    ASSERT_TRUE(wb.jumped >> 3 & 1) << "by a long step";
    keep(b, wb);
    if (traded != Traded::No) {
      // As doubt_newcomers keeps the labeller's word, and its costs (-log p): the trade better by
      // 8 nats, or by 1 (unsure: kTradeSure is 3).
      m.lab_ref[2] = 3, m.lab_ref[3] = 2;
      const float other = traded == Traded::Unsure ? 0.5f : 4.0f;
      m.lab_cost[2] = {20, 20, other, 0, 20};
      m.lab_cost[3] = {20, 20, 0, other, 20};
    }
    if (traded == Traded::LostBefore) m.finger_back_time[2] = 10.0 - 0.5;
    now += 1 / 240.0;
    const Frame c({tips[0], tips[1], ring_back, tips[4], middle_back, ghost}, now);
    const Work wc = through_continuity(m, c, out);
    EXPECT_EQ(wc.cand_of[3], traded == Traded::No || traded == Traded::Unsure ? 5 : 4) << "traded " << static_cast<int>(traded);
    EXPECT_EQ(wc.cand_of[2], 2);
  }
}

// Before the labeller has seen all five (a fresh tracker: lab_ref -1) a track that comes back
// names no finger: nothing is kept of where a finger's tip was lost, and nothing beside it is
// written (an index of -1 wrote over the state before finger_lost_at).
TEST(TrackerStages, ATrackBackBeforeTheLabellerSawAllFiveNamesNoFinger) {
  const auto [tips, scale] = simulated_tips();
  Tracker tr = tracker_at(scale);
  auto& m = TrackerInternals::of(tr);
  for (int k = 0; k < 5; ++k) m.tip[k] = tips[k], m.tip_age[k] = 0, m.seen_time[k] = 10.0 - 1 / 240.0;
  m.ever_seen = 0x1f;
  unseen_for(m, 4, 10.0, 0.05);
  ASSERT_EQ(m.lab_ref[4], -1);
  m.jump_finger.fill(3);
  m.jump_lost_time.fill(7.0);
  FrameOutput out{};
  const Work w = through_continuity(m, Frame({tips[0], tips[1], tips[2], tips[3], tips[4]}, 10.0), out);
  ASSERT_EQ(w.cand_of[4], 4);
  for (int f = 0; f < 5; ++f) {
    EXPECT_EQ(m.finger_back_time[f], -1e300) << f;
    EXPECT_EQ(m.jump_finger[f], 3) << f;
    EXPECT_EQ(m.jump_lost_time[f], 7.0) << f;
  }
}

// The labeller's evidence of four (3c): with the ring tip hidden for at most partial_evidence_s,
// the labeller speaks of the other four tracks (the hidden tip at its last place) and the label
// filter hears it, of the hidden track nothing; hidden longer, or with partial_evidence_s 0, the
// frame tells the filter nothing (as every frame without all five did before).
TEST(TrackerStages, OneTipJustHiddenTheLabellerSpeaksOfTheOtherFour) {
  const auto [tips, scale] = simulated_tips();
  for (const double hidden_s : {0.02, 0.2}) {
    for (const double partial_s : {TrackerConfig{}.partial_evidence_s, 0.0}) {
      TrackerConfig cfg;
      cfg.partial_evidence_s = partial_s;
      const double now = 10.0;
      Tracker tr = settled_tracker(cfg, scale, tips, now);
      auto& m = TrackerInternals::of(tr);
      m.intact = 0x1f;
      m.seen_time[3] = now - hidden_s;
      m.tip_age[3] = static_cast<int>(hidden_s * 240);
      Frame f({tips[0], tips[1], tips[2], tips[4]}, now);
      FrameOutput out{};
      Work w = through_continuity(m, f, out);
      m.take_up_dead_tracks(f.in, w);
      ASSERT_EQ(w.cand_of[3], -1) << "the ring track is held";
      ASSERT_EQ(w.matched, 4);
      m.observe(f.in, w);
      m.doubt_newcomers(f.in, w, out);
      EXPECT_FALSE(w.observed);  // not a frame with all five: nothing is vetted by it
      const bool expect = partial_s > 0 && hidden_s <= partial_s;
      EXPECT_EQ(w.step.observed, expect) << "hidden " << hidden_s << " s, partial_evidence_s " << partial_s;
      if (!expect) continue;
      for (int f2 = 0; f2 < 5; ++f2) EXPECT_EQ(w.step.cost[3][f2], 0.0f);  // nothing of the hidden track
      for (int k : {0, 1, 2, 4}) {  // each of the four cheapest as its own finger: the labeller knows them
        const auto& c = w.step.cost[k];
        EXPECT_EQ(std::min_element(c.begin(), c.end()) - c.begin(), k) << "track " << k;
      }
      EXPECT_EQ(w.step.refilled, 0);
    }
  }
}

// Four tracks' evidence (3c, 3d; the thumb tip just hidden) is not taken while one of the four
// holds a marker that came by a long step (young, or stepped to in this frame) that no frame with
// all five has vetted: the
// ghost test cannot speak without all five, and such a marker is as likely a ghost (the real
// capture in the fitted frame, ghosts at ten times synth's rate, seed 12: middle and ring hidden,
// the middle's track stepped 37 mm to a ghost 10 mm from the index tip, and the four tracks'
// evidence traded index and middle, 0.38 s wrong live). A marker unvetted but not of a long step
// (a tip back by a short one), or young but vetted, leaves the four their say.
TEST(TrackerStages, FourTracksDoNotSpeakWhileOneHoldsAnUnvettedMarkerOfALongStep) {
  const auto [tips, scale] = simulated_tips();
  enum Kind { kYoungUnvetted, kSteppedNow, kUnvettedOnly, kYoungOnly };
  for (const Kind kind : {kYoungUnvetted, kSteppedNow, kUnvettedOnly, kYoungOnly}) {
    const double now = 10.0;
    Tracker tr = settled_tracker(TrackerConfig{}, scale, tips, now);
    auto& m = TrackerInternals::of(tr);
    m.intact = 0x1f;
    unseen_for(m, 0, now, 0.02);  // the thumb tip just hidden
    if (kind == kYoungUnvetted || kind == kUnvettedOnly) m.unvetted |= 0x04;
    if (kind == kYoungUnvetted || kind == kYoungOnly) m.young |= 0x04;
    if (kind == kSteppedNow) {
      // The middle's track hidden 0.1 s (its gate 50 mm), its tip back 25 mm from where it was lost.
      m.tip[2] = tips[2] + Eigen::Vector3f(0, 0, 0.025f);
      unseen_for(m, 2, now, 0.1);
    }
    Frame f({tips[1], tips[2], tips[3], tips[4]}, now);
    FrameOutput out{};
    Work w = through_continuity(m, f, out);
    m.take_up_dead_tracks(f.in, w);
    ASSERT_EQ(w.matched, 4) << kind;
    ASSERT_EQ(w.cand_of[2], 1) << kind;
    ASSERT_EQ((w.jumped >> 2 & 1) != 0, kind == kSteppedNow) << kind << ": a long step";
    m.observe(f.in, w);
    ASSERT_TRUE(w.partial) << kind << ": the labeller spoke of the four";
    m.doubt_newcomers(f.in, w, out);
    const bool heard = kind == kUnvettedOnly || kind == kYoungOnly;
    EXPECT_EQ(w.step.observed, heard) << kind;
    EXPECT_EQ(w.partial, heard) << kind;
    EXPECT_FALSE(w.observed) << kind;
  }
}

// Which marker continues a spare is decided with the track beside it (3a): of the two markers
// nearest the spare's last place, the one that moves the spare and the track (ahead at its speed)
// less in all. A ghost 7.6 mm beside the middle tip; the tip steps 7 mm, to 3.3 mm from the
// ghost's last place, and the ghost 6.5 mm on, 14 mm from the tip's last place (the real capture
// with ghosts at ten times synth's rate, seed 17: the tip was kept from its track as the spare
// going on, the track took the ghost, 1.25 s wrong live): the track takes the tip and the ghost
// goes on as the spare, kept from it. With the ghost gone, the marker beside its place goes on
// as the spare, kept from the track as before.
TEST(TrackerStages, ASpareGoesOnAsTheMarkerThatMovesItAndTheTrackBesideItLess) {
  const auto [tips, scale] = simulated_tips();
  for (const bool ghost_seen : {true, false}) {
    const double now = 10.0;
    Tracker tr = settled_tracker(TrackerConfig{}, scale, tips, now);
    auto& m = TrackerInternals::of(tr);
    m.tip_before = tips;  // held still a frame before: ahead is where it was
    m.seen_twice = 0x1f;
    m.n_spare = 1;
    m.spare_h[0] = m.spare_w[0] = tips[2] + Eigen::Vector3f(0, 0, 0.0076f);
    m.spare_born[0] = now - 0.2;
    m.spare_frames[0] = 48;
    m.spare_not_of[0] = 0x04;  // kept from the middle's track
    const Eigen::Vector3f tip = tips[2] + Eigen::Vector3f(0, 0.003f, 0.0063f), ghost = tips[2] + Eigen::Vector3f(0, 0, 0.0141f);
    std::vector<Eigen::Vector3f> markers{tips[0], tips[1], tip, tips[3], tips[4]};
    if (ghost_seen) markers.push_back(ghost);
    Frame f(markers, now);
    FrameOutput out{};
    Work w = through_continuity(m, f, out);
    for (const int k : {0, 1, 3, 4}) ASSERT_EQ(w.cand_of[k], k) << "ghost seen " << ghost_seen;
    if (ghost_seen) {
      EXPECT_EQ(w.cand_of[2], 2) << "the middle's track takes its tip";
      EXPECT_EQ(w.spare_of[5], 0) << "the ghost goes on as the spare";
      EXPECT_TRUE(w.kept_from[5] >> 2 & 1) << "kept from the middle's track";
      EXPECT_EQ(w.spare_of[2], -1);
    } else {
      EXPECT_EQ(w.spare_of[2], 0) << "the marker beside the spare's place goes on as the spare";
      EXPECT_TRUE(w.kept_from[2] >> 2 & 1);
      EXPECT_EQ(w.cand_of[2], -1) << "the middle's track is held";
    }
  }
}

// The ghost test (3d): a tip that comes back and makes the labeller change its mind about the
// tracks seen all along is doubted, but only if that mind was settled (kSettledFrames frames
// with all five in a row), and not if it came back where its track lost it after a moment
// (back_in_place_s). Here the labeller had taken the index for the middle and back (the
// reference of tracks 1 and 2 swapped) and, with the middle tip back, says the truth. Back 15 mm
// from where it was lost: after 11 such frames that is the labeller undoing its mistake, and the
// middle tip is taken; after 100 it is the newcomer changing a settled mind, and the middle track
// stays held. Back where it was lost: taken after 0.05, 0.1 or 0.125 s (the simulated ghost-heavy
// take 4's middle tip; doubted with back_in_place_s 0.1 s before), doubted after back_in_place_s +
// 0.05 s, with back_in_place_s 0, or with another track's marker 5 mm from it (no fingertip comes
// so close).
// A mind changed only about tracks beside it (thumb and index swapped before) is no newcomer's
// doing: its tip is taken (the real capture, frame 4289: a thumb back, the labeller's mind about
// ring and little turned for a frame; doubted before 2026-12-23's fourth session).
TEST(TrackerStages, ANewcomerIsDoubtedOnlyForChangingASettledMind) {
  const auto [tips, scale] = simulated_tips();
  struct Case {
    int ref_frames;
    float lost_from_mm;
    double hidden_s, back_in_place_s;
    bool doubted;
    float ring_beside_mm = 0;  // > 0: the ring's marker this far from the middle's (fingertips never come so close)
    bool swapped_beside = false;  // the reference of thumb and index swapped instead
  };
  const double back_s = TrackerConfig{}.back_in_place_s;
  ASSERT_GE(back_s, 0.125);
  for (const Case& c : {Case{11, 15, 0.1, back_s, false}, Case{100, 15, 0.1, back_s, true}, Case{100, 0, 0.05, back_s, false},
                        Case{100, 0, 0.1, back_s, false}, Case{100, 0, 0.125, back_s, false}, Case{100, 0, back_s + 0.05, back_s, true}, Case{100, 0, 0.1, 0.0, true},
                        Case{100, 0, 0.1, back_s, true, 5}, Case{100, 15, 0.1, back_s, false, 0, true}}) {
    TrackerConfig cfg;
    cfg.back_in_place_s = c.back_in_place_s;
    const double now = 10.0;
    Tracker tr = settled_tracker(cfg, scale, tips, now);
    auto& m = TrackerInternals::of(tr);
    m.lab_ref_n.fill(c.ref_frames);
    if (c.swapped_beside) m.lab_ref[0] = 1, m.lab_ref[1] = 0;  // what it said of the thumb and index tracks
    else m.lab_ref[1] = 2, m.lab_ref[2] = 1;                      // of the index and middle tracks
    m.intact = 0x1f;
    m.tip[2] += Eigen::Vector3f(0, 0, 1e-3f * c.lost_from_mm);  // where the middle track lost its tip
    unseen_for(m, 2, now, c.hidden_s);  // the middle tip back after hidden_s
    auto ring = tips[3];
    if (c.ring_beside_mm > 0) m.tip[3] = ring = tips[2] + Eigen::Vector3f(1e-3f * c.ring_beside_mm, 0, 0);
    Frame f({tips[0], tips[1], tips[2], ring, tips[4]}, now);
    FrameOutput out{};
    Work w = through_continuity(m, f, out);
    const std::string what = std::to_string(c.ref_frames) + " frames, back " + std::to_string(c.lost_from_mm) + " mm from where lost after " +
                             std::to_string(c.hidden_s) + " s, back_in_place_s " + std::to_string(c.back_in_place_s) +
                             ", ring " + std::to_string(c.ring_beside_mm) + " mm beside" + (c.swapped_beside ? ", thumb and index swapped" : "");
    ASSERT_EQ(w.cand_of[2], 2) << what;
    m.take_up_dead_tracks(f.in, w);
    m.observe(f.in, w);
    ASSERT_TRUE(w.observed);
    for (int k = 0; k < 5; ++k) ASSERT_EQ(w.lab_finger_of_track[k], k) << "the labeller says the truth";
    m.doubt_newcomers(f.in, w, out);
    EXPECT_EQ(w.cand_of[2], c.doubted ? -1 : 2) << what;
    EXPECT_EQ(w.observed, !c.doubted) << what;
  }
}

// Only the newcomers a changed mind involves are doubted (3d): the index and middle tracks'
// settled labels traded, the middle tip back 15 mm from where it was lost (doubted, as above),
// and the thumb's marker in place but unvetted since a frame without all five (the real capture
// with merges at 22 mm: held with it for 0.25 s), labelled the thumb as before and its finger
// given to no other track: the thumb keeps its marker.
TEST(TrackerStages, ANewcomerTheChangedMindLeavesAsItWasIsNotDoubted) {
  const auto [tips, scale] = simulated_tips();
  const double now = 10.0;
  Tracker tr = settled_tracker(TrackerConfig{}, scale, tips, now);
  auto& m = TrackerInternals::of(tr);
  m.lab_ref[1] = 2, m.lab_ref[2] = 1;  // what it said of the index and middle tracks
  m.intact = 0x1f;
  m.tip[2] += Eigen::Vector3f(0, 0, 0.015f);  // where the middle track lost its tip
  unseen_for(m, 2, now, 0.1);
  m.unvetted = 0x01;  // the thumb's marker not vetted by a frame with all five since it took it
  Frame f({tips[0], tips[1], tips[2], tips[3], tips[4]}, now);
  FrameOutput out{};
  Work w = through_continuity(m, f, out);
  ASSERT_EQ(w.cand_of[0], 0);
  ASSERT_EQ(w.cand_of[2], 2);
  m.take_up_dead_tracks(f.in, w);
  m.observe(f.in, w);
  ASSERT_TRUE(w.observed);
  for (int k = 0; k < 5; ++k) ASSERT_EQ(w.lab_finger_of_track[k], k) << "the labeller says the truth";
  m.doubt_newcomers(f.in, w, out);
  EXPECT_EQ(w.cand_of[2], -1);  // the middle tip that changed its mind: doubted
  EXPECT_EQ(w.cand_of[0], 0);   // the thumb it left as it was: kept
  EXPECT_EQ(w.doubted, 0x04);
}

// The ghost test's doubt through a flicker (3d): a middle tip doubted 0.1 s (the labeller's
// settled mind about index and middle changed by it), hidden 0.05 s, back where it was doubted:
// its doubt goes on and ends doubt_newcomer_s after it began, as if it had never gone (simulated
// fresh take 66: a middle tip flickering in a fist, the labeller wrong about it, doubted afresh
// each time for 0.34 s). Back 10 mm from there, or after 0.15 s hidden, it is doubted afresh.
TEST(TrackerStages, ADoubtGoesOnThroughAFlicker) {
  const auto [tips, scale] = simulated_tips();
  const double doubt = TrackerConfig{}.doubt_newcomer_s;
  ASSERT_NEAR(doubt, 0.25, 1e-9);
  struct Case {
    double hidden_s;
    float back_mm;
    bool taken;  // at 0.27 s after the first doubt
  };
  for (const Case c : {Case{0.05, 0, true}, Case{0.05, 10, false}, Case{0.15, 0, false}}) {
    double t = 10.0;
    Tracker tr = settled_tracker(TrackerConfig{}, scale, tips, t);
    auto& m = TrackerInternals::of(tr);
    m.lab_ref[1] = 2, m.lab_ref[2] = 1;  // what it said of the index and middle tracks
    m.intact = 0x1f;
    m.tip[2] += Eigen::Vector3f(0, 0, 0.015f);  // where the middle track lost its tip: 15 mm off, no tip back in place
    unseen_for(m, 2, t, 0.1);
    const std::vector<Eigen::Vector3f> all{tips[0], tips[1], tips[2], tips[3], tips[4]};
    auto back = all;
    back[2] += Eigen::Vector3f(0.001f * c.back_mm, 0, 0);
    FrameOutput out{};
    const double first = t;
    run_still(tr, out, t, 24, all);  // 0.1 s doubted
    ASSERT_LT(out.marker_of_finger[2], 0) << "the middle tip is doubted";
    run_still(tr, out, t, static_cast<int>(std::lround(240 * c.hidden_s)), {tips[0], tips[1], tips[3], tips[4]});
    while (t < first + 0.27) run_still(tr, out, t, 1, back);
    const std::string what = "hidden " + std::to_string(c.hidden_s) + " s, back " + std::to_string(c.back_mm) + " mm from where doubted";
    EXPECT_EQ(out.marker_of_finger[2] >= 0, c.taken) << what;
  }
}

// The ghost test's witnesses (3d): a track whose tip went and came back in place (within
// back_in_place_s) since the last frame with all five is the tip it had, and speaks for the
// labeller's settled mind as a track seen all along does (simulated ghost-heavy take 4: the middle
// tip back in place in a frame without the thumb; the thumb's track then stepped to a ghost, the
// labeller's mind about the middle track changed with it, and the ghost was taken and held 1.4 s).
// Here the labeller had taken the thumb for the middle and back (the reference of tracks 0 and 2
// swapped) and says the truth with the thumb back 20 mm off: the middle back in place makes that
// the newcomer's doing, and the thumb is doubted; the middle back 15 mm off (a newcomer itself)
// speaks for nothing, and the thumb is taken.
TEST(TrackerStages, ATipBackInPlaceStillSpeaksForTheLabellersMind) {
  const auto [tips, scale] = simulated_tips();
  for (const float middle_off_mm : {0.0f, 15.0f}) {
    double t = 10.0;
    Tracker tr = settled_tracker(TrackerConfig{}, scale, tips, t);
    auto& m = TrackerInternals::of(tr);
    m.lab_ref[0] = 2, m.lab_ref[2] = 0;
    m.intact = 0x1f;
    FrameOutput out{};
    const Eigen::Vector3f middle = tips[2] + Eigen::Vector3f(0.001f * middle_off_mm, 0, 0);
    run_still(tr, out, t, 6, {tips[1], tips[3], tips[4]});  // thumb and middle hidden
    run_still(tr, out, t, 6, {tips[1], middle, tips[3], tips[4]});  // the middle back, the thumb still hidden
    const std::string what = "the middle back " + std::to_string(middle_off_mm) + " mm from where it was lost";
    ASSERT_EQ(out.marker_of_finger[2], 1) << what;
    Frame f({tips[0] + Eigen::Vector3f(0, 0, 0.02f), tips[1], middle, tips[3], tips[4]}, t);
    Work w = through_continuity(m, f, out);
    ASSERT_EQ(w.cand_of[0], 0) << what;
    m.take_up_dead_tracks(f.in, w);
    m.observe(f.in, w);
    ASSERT_TRUE(w.observed) << what;
    for (int k = 0; k < 5; ++k) ASSERT_EQ(w.lab_finger_of_track[k], k) << "the labeller says the truth; " << what;
    m.doubt_newcomers(f.in, w, out);
    EXPECT_EQ(w.cand_of[0], middle_off_mm == 0 ? -1 : 0) << what;
  }
}

// The ghost test's doubt through frames without all five (3d): a middle tip back 15 mm from where
// its track lost it, doubted (the labeller's settled mind about index and middle changed by it),
// stays doubted while the little finger is hidden for 12 frames, and its track is held where it
// lost its tip: a marker that then appears there is the one continuity gives it. Taken in those
// frames, the doubted marker would have become the track's tip and the track followed it
// (simulated ghost-heavy take 4: a ghost doubted for the hidden thumb, taken so, held 1.4 s while
// the thumb's tip was back 60 mm from it). The track's steady spell from before stays paused, as
// while hidden: its tip was held long, an anchor to take back (keep_anchors).
TEST(TrackerStages, ADoubtGoesOnThroughFramesWithoutAllFive) {
  const auto [tips, scale] = simulated_tips();
  double t = 10.0;
  Tracker tr = settled_tracker(TrackerConfig{}, scale, tips, t);
  auto& m = TrackerInternals::of(tr);
  m.lab_ref[1] = 2, m.lab_ref[2] = 1;  // what it said of the index and middle tracks
  m.intact = 0x1f;
  const Eigen::Vector3f lost = tips[2] + Eigen::Vector3f(0, 0, 0.015f);  // where the middle track lost its tip
  m.tip[2] = lost;
  unseen_for(m, 2, t, 0.1);
  m.steady_since[2] = m.seen_time[2] - 1.0, m.steady_frames[2] = 240, m.steady_paused = 0x04;  // held 1 s before
  FrameOutput out{};
  run_still(tr, out, t, 12, {tips[0], tips[1], tips[2], tips[3], tips[4]});
  ASSERT_LT(out.marker_of_finger[2], 0) << "the middle tip is doubted";
  for (int i = 0; i < 12; ++i) {
    run_still(tr, out, t, 1, {tips[0], tips[1], tips[2], tips[3]});
    EXPECT_LT(out.marker_of_finger[2], 0) << "still doubted without the little finger, frame " << i;
  }
  EXPECT_LT((m.tip[2] - lost).norm(), 1e-6f) << "held where it lost its tip";
  EXPECT_GT(m.steady_frames[2], 0);
  EXPECT_TRUE(m.steady_paused >> 2 & 1) << "the spell from before paused, not ended";
  Frame f({tips[0], tips[1], tips[2], tips[3], tips[4], lost + Eigen::Vector3f(0.001f, 0, 0)}, t);
  Work w = through_continuity(m, f, out);
  EXPECT_EQ(w.cand_of[2], 5) << "the marker where the tip was lost";
}

// A tip back in place (3d) but not right where its track lost it is young (3d', kAnchorLookNear):
// it may be a ghost that came as the tip went, and the tip may come back after it (simulated
// ghost-heavy take 9: a ring track back at a ghost 10 mm off two frames after its tip went, the tip
// back 1 mm from where it was lost 16 frames later, kept out 1 s). The anchor's look (3a) then takes
// the tip back; a marker back 4 mm off is the tip, and keeps its track.
TEST(TrackerStages, ATipBackInPlaceButNotRightThereIsYoung) {
  const auto [tips, scale] = simulated_tips();
  for (const float back_mm : {10.0f, 4.0f}) {
    Tracker tr = tracker_at(scale);
    auto& m = TrackerInternals::of(tr);
    FrameOutput out{};
    double t = 10.0;
    const Eigen::Vector3f back = tips[3] + Eigen::Vector3f(0, 0, 0.001f * back_mm);
    run_still(tr, out, t, 240, {tips[0], tips[1], tips[2], tips[4], tips[3]});
    ASSERT_EQ(out.marker_of_finger[3], 4) << "the ring track has its tip";
    run_still(tr, out, t, 2, {tips[0], tips[1], tips[2], tips[4]});
    run_still(tr, out, t, 16, {tips[0], tips[1], tips[2], tips[4], back});
    const std::string what = "back " + std::to_string(back_mm) + " mm from where it was lost";
    ASSERT_EQ(out.marker_of_finger[3], 4) << "taken back in place; " << what;
    const int ring = static_cast<int>(std::find(m.finger_of_track.begin(), m.finger_of_track.end(), 3) - m.finger_of_track.begin());
    ASSERT_LT(ring, 5);
    EXPECT_EQ((m.young >> ring & 1) != 0, back_mm > 5) << "the ring track's marker young; " << what;
    run_still(tr, out, t, 1, {tips[0], tips[1], tips[2], tips[4], back, tips[3] + Eigen::Vector3f(0.001f, 0, 0)});
    EXPECT_EQ(out.marker_of_finger[3], back_mm > 5 ? 5 : 4) << what;
  }
}

// A contested step (3d'): a ghost has stood 8.6 mm beside the ring tip for 9 frames; then the tip
// steps 6.9 mm from one frame to the next, the ghost with it, and the ghost comes nearer the ring's
// last place (5.1 mm) than the tip. The track takes the ghost, but its marker is young (the tip,
// new beside it, is about as near), so once the ghost goes the tip is the ring's again within a
// few frames, instead of being kept out by the ghost memory until the hold ends (the real capture
// with ghosts added, seed 4: 1.03 s). A step of the tip's own with a new marker farther off
// (beyond kContestShare of the step) leaves the marker as it was.
TEST(TrackerStages, AStepWithANewMarkerAboutAsNearIsYoung) {
  const auto [tips, scale] = simulated_tips();
  const Eigen::Vector3f off(-0.005f, 0, -0.007f), move(0.004f, 0.004f, 0.004f);
  for (const bool contested : {true, false}) {
    Tracker tr = tracker_at(scale);
    auto& m = TrackerInternals::of(tr);
    FrameOutput out{};
    double t = 10.0;
    run_still(tr, out, t, 240, {tips[0], tips[1], tips[2], tips[4], tips[3]});
    ASSERT_EQ(out.marker_of_finger[3], 4) << "the ring track has its tip";
    const int ring = static_cast<int>(std::find(m.finger_of_track.begin(), m.finger_of_track.end(), 3) - m.finger_of_track.begin());
    ASSERT_LT(ring, 5);
    if (!contested) {
      // The tip steps on its own; a marker comes 2.5 times the step from its last place.
      const Eigen::Vector3f step(0.003f, 0, 0);
      run_still(tr, out, t, 1, {tips[0], tips[1], tips[2], tips[4], tips[3] + step, tips[3] + Eigen::Vector3f(0, 0.0075f, 0)});
      EXPECT_EQ(out.marker_of_finger[3], 4) << "the tip that stepped";
      EXPECT_FALSE(m.young >> ring & 1) << "no marker came about as near: not young";
      continue;
    }
    run_still(tr, out, t, 9, {tips[0], tips[1], tips[2], tips[4], tips[3], tips[3] + off});
    ASSERT_EQ(out.marker_of_finger[3], 4) << "the ghost beside the ring tip is not it";
    ASSERT_FALSE(m.young >> ring & 1);
    const Eigen::Vector3f moved = tips[3] + move;
    run_still(tr, out, t, 1, {tips[0], tips[1], tips[2], tips[4], moved + off, moved});
    ASSERT_EQ(tr.last_marker_of_track()[ring], 4) << "the track took the ghost, nearer its last place";
    EXPECT_TRUE(m.young >> ring & 1) << "the tip came beside it about as near: the marker taken is young";
    run_still(tr, out, t, 2, {tips[0], tips[1], tips[2], tips[4], moved + off, moved});
    run_still(tr, out, t, 3, {tips[0], tips[1], tips[2], tips[4], moved});  // the ghost goes
    EXPECT_EQ(out.marker_of_finger[3], 4) << "the tip is the ring's again";
  }
}

// The same when the tip the track steps past is one the ghost memory kept from it (3a, 3d', 3f),
// at 100 Hz: a ghost has stood 7.9 mm beside the ring tip; the tip steps 7.3 mm, to 5 mm from
// where the ghost was, and goes on as the ghost as far as the ghost memory can tell; the ghost
// itself steps 12.3 mm, out of a spare's reach and beyond the two nearest markers that the joint
// look weighs (ASpareGoesOnAsTheMarkerThatMovesItAndTheTrackBesideItLess: a ghost 7 mm on would
// go on as the spare there, the tip given to its track), 19.8 mm from the ring's last place. The
// ring's track, kept from its tip, takes the ghost; its marker is young, and when the ghost goes two
// frames later the tip, no longer held against the track (a young marker it never held vetted,
// the thumb hidden meanwhile), is the ring's again (the real capture with ghosts and occlusions
// added, seed 9: 0.28 s wrong before).
TEST(TrackerStages, AStepPastATipTheGhostMemoryKeptOutIsYoung) {
  const auto [tips, scale] = simulated_tips();
  Tracker tr = tracker_at(scale);
  auto& m = TrackerInternals::of(tr);
  FrameOutput out{};
  double t = 10.0;
  auto run = [&](int frames, const std::vector<Eigen::Vector3f>& mk) {
    for (int i = 0; i < frames; ++i, t += 0.01) tr.process(Frame(mk, t).in, out);
  };
  auto mm = [](float x, float y, float z) { return Eigen::Vector3f(0.001f * x, 0.001f * y, 0.001f * z); };
  const Eigen::Vector3f last = tips[3], ghost = last + mm(5.3f, 5.8f, -1.7f), tip_on = last + mm(4.8f, 4.5f, 3.1f),
                        ghost_on = last + mm(14.0f, 14.0f, 1.3f);
  ASSERT_LT((tip_on - ghost).norm(), (ghost_on - ghost).norm()) << "the tip is the nearer to where the ghost was";
  run(100, {tips[0], tips[1], tips[2], tips[4], last});
  ASSERT_EQ(out.marker_of_finger[3], 4) << "the ring track has its tip";
  const int ring = static_cast<int>(std::find(m.finger_of_track.begin(), m.finger_of_track.end(), 3) - m.finger_of_track.begin());
  ASSERT_LT(ring, 5);
  run(9, {tips[0], tips[1], tips[2], tips[4], last, ghost});
  ASSERT_EQ(out.marker_of_finger[3], 4) << "the ghost beside the ring tip is not it";
  // The thumb hidden from here on, as in the capture: no frame with all five vets the ghost.
  run(1, {tips[1], tips[2], tips[4], ghost_on, tip_on});
  ASSERT_EQ(tr.last_marker_of_track()[ring], 3) << "kept from its tip, the ring's track took the ghost";
  EXPECT_TRUE(m.young >> ring & 1) << "a tip it was kept from was nearer: the marker taken is young";
  run(1, {tips[1], tips[2], tips[4], ghost_on, tip_on});
  run(3, {tips[1], tips[2], tips[4], tip_on});  // the ghost goes
  EXPECT_EQ(out.marker_of_finger[3], 3) << "the tip is the ring's again";
}

// The ghost memory's steady spell (3d, 3f) through a flicker: the ring tip hidden 5 frames comes
// back where it was lost, and a ghost 22 mm from it appears 9 frames later, three frames before
// the tip goes again (the simulated 10-minute take, frame 64396). The track's spell did not
// break in the flicker (kFlicker), so the ghost came while the track had held its tip far longer
// than kSpareProof: it is not the ring's tip, and the held ring track never takes it. Not when
// the other marker came a frame after the return (then either may be the tip: in the 60-s takes
// a ghost came back in place and the tip appeared beside it), nor when the tip was hidden 13
// frames (more than kFlicker: the spell starts again at the return, too late to speak against the
// ghost), nor with the ghost memory off: there the track takes the other marker.
TEST(TrackerStages, ATipBackAfterAFlickerKeepsItsSpellAgainstAGhost) {
  const auto [tips, scale] = simulated_tips();
  const Eigen::Vector3f ghost = tips[3] + Eigen::Vector3f(0, 0, 0.022f);
  struct Case {
    int hidden_frames, ghost_after;  // frames the ring tip is hidden; frames after its return the ghost appears
    bool ghost_memory, ghost_taken;
  };
  ASSERT_LT(5 / 240.0, TrackerInternals::kFlicker);
  ASSERT_GT(13 / 240.0, TrackerInternals::kFlicker);
  ASSERT_GT(9 / 240.0, TrackerInternals::kFlicker);
  for (const Case c : {Case{5, 9, true, false}, Case{5, 1, true, true}, Case{13, 9, true, true}, Case{5, 9, false, true}}) {
    TrackerConfig cfg = fixed_scale();
    cfg.scale = scale;
    cfg.ghost_memory = c.ghost_memory;
    Tracker tr(model(), cfg);
    FrameOutput out{};
    double t = 10.0;
    auto run = [&](int frames, bool ring, bool with_ghost) {
      std::vector<Eigen::Vector3f> mk{tips[0], tips[1], tips[2], tips[4]};
      if (ring) mk.push_back(tips[3]);
      if (with_ghost) mk.push_back(ghost);
      run_still(tr, out, t, frames, mk);
    };
    run(240, true, false);
    ASSERT_EQ(out.marker_of_finger[3], 4) << "the ring track has its tip";
    run(c.hidden_frames, false, false);
    run(c.ghost_after, true, false);
    run(3, true, true);
    ASSERT_EQ(out.marker_of_finger[3], 4) << "the ring track has its tip, the ghost beside it";
    bool taken = false;
    for (int i = 0; i < 30; ++i) {
      run(1, false, true);  // the ghost is marker 4 now
      taken = taken || out.marker_of_finger[3] == 4;
    }
    EXPECT_EQ(taken, c.ghost_taken) << "hidden " << c.hidden_frames << " frames, the ghost " << c.ghost_after << " frames after, ghost memory "
                                    << c.ghost_memory;
  }
}

// The ghost memory's exclusions end with a marker held briefly (3f, kYoungSpell): the index tip
// hidden, its track takes a ghost 14 mm off 4 frames later (not back in place, which would be taken
// for the tip after a flicker); the tip comes back 20 mm from the ghost 0.11 s after that (so the
// ghost, held longer than kSpareProof, speaks against it), and the ghost goes a frame later (the
// simulated 60-s take of seed 16, frame 7829). The track then takes its tip; had it held the ghost
// 0.3 s before the tip came (longer than kYoungSpell), what it held would have counted as its tip
// and the tip stays out. The tip back 6 mm from where the track lost it, beyond the anchor's look
// (3a); back 4 mm from there, the young marker's track takes it at once, the ghost still there.
TEST(TrackerStages, AMarkerHeldBrieflyAndLostNoLongerSpeaksAgainstTheTipBesideIt) {
  const auto [tips, scale] = simulated_tips();
  const Eigen::Vector3f ghost = tips[1] + Eigen::Vector3f(0, 0, 0.014f);
  ASSERT_LT(0.11 + 1 / 240.0, TrackerInternals::kYoungSpell);
  ASSERT_GT(0.3, TrackerInternals::kYoungSpell);
  struct Case {
    double held_s;
    float back_mm;
  };
  for (const Case c : {Case{0.11, 6}, Case{0.3, 6}, Case{0.11, 4}, Case{0.3, 4}}) {
    const Eigen::Vector3f back = tips[1] + Eigen::Vector3f(0, 0, -0.001f * c.back_mm);
    const std::string what = "the ghost held " + std::to_string(c.held_s) + " s, the tip back " + std::to_string(c.back_mm) + " mm from where it was lost";
    TrackerConfig cfg = fixed_scale();
    cfg.scale = scale;
    Tracker tr(model(), cfg);
    FrameOutput out{};
    double t = 10.0;
    // Markers 0-3: thumb, middle, ring, little; then what else is there, in the order given.
    auto run = [&](int frames, const std::vector<Eigen::Vector3f>& more) {
      std::vector<Eigen::Vector3f> mk{tips[0], tips[2], tips[3], tips[4]};
      mk.insert(mk.end(), more.begin(), more.end());
      run_still(tr, out, t, frames, mk);
    };
    run(240, {tips[1]});
    ASSERT_EQ(out.marker_of_finger[1], 4) << "the index track has its tip";
    run(4, {});
    run(static_cast<int>(std::lround(c.held_s * 240)), {ghost});
    ASSERT_EQ(out.marker_of_finger[1], 4) << "the index track holds the ghost";
    run(1, {ghost, back});
    const bool at_once = c.back_mm < 5 && c.held_s < TrackerInternals::kYoungSpell;
    EXPECT_EQ(out.marker_of_finger[1], at_once ? 5 : 4) << (at_once ? "taken back at the anchor: " : "kept out while the ghost is there: ") << what;
    int taken_after = -1;
    for (int i = 0; i < 100 && taken_after < 0; ++i) {
      run(1, {back});  // the ghost has gone: the tip is marker 4
      if (out.marker_of_finger[1] == 4) taken_after = i;
    }
    const bool taken = taken_after >= 0;
    EXPECT_EQ(taken, c.held_s < TrackerInternals::kYoungSpell) << what;
  }
}

// A track that loses its marker soon after a marker appeared nearer its heading than the one it
// took (3f) no longer speaks against that marker: the one that went was the ghost (the real
// capture with ten times synth's ghosts, seed 15, frame 5916: the ring tip stepped on as a ghost
// appeared just behind it, nearer the ring's last place, the track took the ghost, and when the
// ghost went 5 frames later the tip, kept from the track as a marker beside its own, stayed out
// 0.42 s, until the hold ended). Not a marker that appeared farther from the heading than the
// one taken (a ghost beside a tip the track rightly took, the tip then hidden: the ghost stays
// out). Fails without the rule.
TEST(TrackerStages, ATrackThatLosesTheMarkerItSteppedToTakesTheOneNearerItsHeading) {
  const auto [tips, scale] = simulated_tips();
  // At 100 Hz, as the capture: once settled, the index tip steps 4.5 mm a frame, then slows to
  // 1.5 mm a frame as a ghost appears 4.2 mm from it, behind (3.4 mm from the tip's last place,
  // nearer than its step; the tip 0 mm from where the track was heading) or ahead (8.1 mm).
  const double dt = 0.01;
  ASSERT_LT(6 * dt, TrackerInternals::kYoungSpell);
  for (const bool ghost_behind : {true, false}) {
    const std::string what = std::string("a ghost ") + (ghost_behind ? "behind" : "ahead of") + " the tip";
    const Eigen::Vector3f offset(-0.003f, 0, ghost_behind ? -0.003f : 0.003f);
    TrackerConfig cfg = fixed_scale();
    cfg.scale = scale;
    Tracker tr(model(), cfg);
    FrameOutput out{};
    double t = 10.0;
    Eigen::Vector3f tip = tips[1];
    auto frame = [&](float step_mm, bool tip_seen, bool ghost) {
      tip += Eigen::Vector3f(0, 0, 0.001f * step_mm);
      std::vector<Eigen::Vector3f> mk{tips[0], tips[2], tips[3], tips[4]};
      if (tip_seen) mk.push_back(tip);
      if (ghost) mk.push_back(tip + offset);
      tr.process(Frame(mk, t).in, out);
      t += dt;
    };
    for (int k = 0; k < 100; ++k) frame(0, true, false);
    for (int k = 0; k < 3; ++k) frame(4.5f, true, false);
    ASSERT_EQ(out.marker_of_finger[1], 4) << "the index track has its tip";
    frame(4.5f, true, true);
    for (int k = 0; k < 4; ++k) frame(1.5f, true, true);
    ASSERT_EQ(out.marker_of_finger[1], ghost_behind ? 5 : 4) << (ghost_behind ? "the track took the ghost: " : "the track kept its tip: ") << what;
    if (!ghost_behind) {
      // The tip hidden, the ghost still there: the track lost its marker, and the ghost stays out.
      for (int k = 0; k < 10; ++k) {
        frame(1.5f, false, true);
        EXPECT_NE(out.marker_of_finger[1], 4) << "the ghost (marker 4 now) taken " << k << " frames after the tip went: " << what;
      }
      continue;
    }
    int taken_after = -1;
    for (int k = 0; k < 40 && taken_after < 0; ++k) {
      frame(1.5f, true, false);  // the ghost has gone: the tip is marker 4
      if (out.marker_of_finger[1] == 4) taken_after = k;
    }
    // Taken once the doubt of a marker taken anew by a hidden track has passed (doubt_newcomers,
    // about 0.25 s); without the rule not before the hold ends (1 s).
    EXPECT_GE(taken_after, 0) << what;
    EXPECT_LE(taken_after, 30) << what;
  }
}

// Swap evidence (3e) when a track takes a marker anew while another has none: the marker may be
// the other's. The ring tip hidden 0.05 s; the middle track steps 16 mm to a marker 25 mm from
// where the ring was lost (the simulated 60-s seed 6, frame 13224: the middle track had held the
// ring's marker, which went as the middle's came back beside it). A long step (jumped) offers the
// middle/ring swap to the label filter; a short one does not, nor does the step of a track that
// keeps its marker while all have theirs.
TEST(TrackerStages, ATrackTakingAMarkerByALongStepMayHaveTakenAHiddenTracks) {
  const auto [tips, scale] = simulated_tips();
  const int pair = pair_of(2, 3);
  ASSERT_GE(pair, 0);
  for (const float step_mm : {16.0f, 3.0f}) {
    TrackerConfig cfg;
    const double now = 10.0;
    Tracker tr = settled_tracker(cfg, scale, tips, now);
    auto& m = TrackerInternals::of(tr);
    const Eigen::Vector3f to = tips[2] + Eigen::Vector3f(0, 0, 1e-3f * step_mm);
    m.tip[3] = to + Eigen::Vector3f(0.025f, 0, 0);  // where the ring track lost its tip
    unseen_for(m, 3, now, 0.05);
    Frame f({tips[0], tips[1], to, tips[4]}, now);
    FrameOutput out{};
    Work w = through_continuity(m, f, out);
    ASSERT_EQ(w.cand_of[2], 2) << "the middle track takes the marker";
    ASSERT_EQ(w.cand_of[3], -1);
    ASSERT_EQ((w.jumped >> 2 & 1) != 0, step_mm > 12);
    m.swap_evidence(f.in, w);
    if (step_mm > 12) {
      EXPECT_LT(w.step.swap[pair], 1.0f) << "offered, nearly free beyond swap_base";
    } else {
      EXPECT_TRUE(std::isinf(w.step.swap[pair])) << "a short step keeps the marker the track had";
    }
    for (int q = 0; q < kPairs; ++q) {
      if (q == pair) continue;
      EXPECT_TRUE(std::isinf(w.step.swap[q])) << "pair " << q << ": neither track took a marker anew";
    }
  }
}

// A track back by a long step within its widened gate after being unseen retake_s or longer
// may have taken another track's tip, as one taken up anew (take_up_dead_tracks) may: for
// reopen_s its labels trade cheaply with a track whose marker came after the first last had a
// tip it was sure of (two tips hidden together and back one by one: the real capture's second
// half, ghosts at ten times synth's rate, seed 1: the ring's tip back to the middle's track, then
// the ring's track stepped 76 mm to the middle tip after 0.22 s unseen, and the labels were held
// against the labeller 1.07 s). Not with a track that has held its marker since before (a
// labeller misled by a pose would rotate those labels through it), not back sooner than
// retake_s, not with reopen_s 0 (solve's whole take): then only continuity says (nothing is
// offered here: neither tip is near the other track's).
TEST(TrackerStages, ATrackBackByALongStepAfterRetakeSTradesCheaplyWithOneBackSince) {
  const auto [tips, scale] = simulated_tips();
  const int pair = pair_of(2, 3);
  ASSERT_GE(pair, 0);
  struct Case {
    double hidden_s;
    bool middle_back_since;  // the middle track's marker came after the ring's was lost
    double reopen_s;
    bool cheap;
  };
  const double reopen = TrackerConfig{}.reopen_s, retake = TrackerConfig{}.retake_s;
  ASSERT_GT(reopen, 0);
  ASSERT_GT(retake, 0);
  for (const Case c : {Case{2 * retake, true, reopen, true}, Case{2 * retake, false, reopen, false}, Case{retake / 2, true, reopen, false},
                       Case{2 * retake, true, 0.0, false}}) {
    TrackerConfig cfg;
    cfg.reopen_s = c.reopen_s;
    const double now = 10.0;
    Tracker tr = settled_tracker(cfg, scale, tips, now);
    auto& m = TrackerInternals::of(tr);
    unseen_for(m, 3, now, c.hidden_s);
    m.sure_seen[3] = now - c.hidden_s;  // sure of its tip until it lost it
    for (int k = 0; k < 5; ++k) m.steady_since[k] = now - 5, m.steady_frames[k] = 1200;  // each held 5 s (frames at 240 Hz)
    // Or the middle's marker came halfway through the ring's gap.
    if (c.middle_back_since) m.steady_since[2] = now - c.hidden_s / 2, m.steady_frames[2] = static_cast<int>(std::lround(240 * c.hidden_s / 2));
    const Eigen::Vector3f back = tips[3] + Eigen::Vector3f(0, 0, 0.03f);  // 30 mm out of the palm's plane
    Frame f({tips[0], tips[1], tips[2], back, tips[4]}, now);
    FrameOutput out{};
    Work w = through_continuity(m, f, out);
    const std::string what = "hidden " + std::to_string(c.hidden_s) + " s, middle back since: " + (c.middle_back_since ? "yes" : "no") +
                             ", reopen_s " + std::to_string(c.reopen_s);
    ASSERT_EQ(w.cand_of[3], 3) << "the ring track takes its tip back by continuity: " << what;
    ASSERT_TRUE(w.jumped >> 3 & 1) << "a long step: " << what;
    m.take_up_dead_tracks(f.in, w);
    ASSERT_EQ(w.refilled_now, 0) << "not taken up anew: " << what;
    m.observe(f.in, w);
    m.doubt_newcomers(f.in, w, out);
    ASSERT_EQ(w.cand_of[3], 3) << "not doubted: " << what;
    m.keep_anchors(f.in, w);
    m.swap_evidence(f.in, w);
    if (c.cheap) {
      EXPECT_LE(w.step.swap[pair], cfg.labels.settle_swap) << "its labels trade cheaply: " << what;
    } else {
      EXPECT_GT(w.step.swap[pair], 10.0f) << "only what continuity says: " << what;
    }
    for (const int other : {0, 1, 4}) {
      const int q = other < 3 ? pair_of(other, 3) : pair_of(3, other);
      EXPECT_GT(w.step.swap[q], 10.0f) << "track " << other << " has held its marker since before: " << what;
    }
  }
}

// Swap evidence (3e) when a track's newcomer is doubted: the trade is weighed with the doubted
// marker (the real capture with simulated merges at 22 mm, frame 2373). The middle and ring tips
// seen as one blob, held by the ring's track, the middle's track hidden 0.24 s; the blob splits
// into the two tips, the middle's 0.5 mm nearer the blob. The ring's track steps to the middle's
// tip, the middle's track to the ring's (a long step: a newcomer), which changes the labeller's
// settled mind about the ring's track and is doubted. Continuity can tell the two apart by half
// a millimetre only, so the middle/ring trade is offered to the label filter at about what that
// half millimetre costs; before, the doubted track counted as having no marker and nothing was
// offered (the two kept each other's labels 2.4 s live). A newcomer whose doubt began in an
// earlier frame (the frame's flag cleared) is weighed as before: nothing offered.
TEST(TrackerStages, ADoubtedNewcomerIsWeighedForATradeWithTheMarkerLeftOut) {
  const auto [tips, scale] = simulated_tips();
  const int pair = pair_of(2, 3);
  ASSERT_GE(pair, 0);
  float offered[2];
  const float nearer_mm[2] = {0.5f, 3.0f};
  for (int c = 0; c < 2; ++c) {
    const double now = 10.0;
    Tracker tr = settled_tracker(TrackerConfig{}, scale, tips, now);
    auto& m = TrackerInternals::of(tr);
    m.intact = 0x1f;
    const Eigen::Vector3f across = tips[3] - tips[2];
    const float apart = across.norm();
    ASSERT_GT(apart, 0.012f);
    m.tip[3] = tips[2] + (0.5f * apart - 1e-3f * nearer_mm[c]) * (across / apart);  // the blob, nearer the middle tip
    m.tip[2] = tips[3] + Eigen::Vector3f(0, 0, 0.04f);  // where the middle's track lost its tip
    unseen_for(m, 2, now, 0.24);
    Frame f({tips[0], tips[1], tips[2], tips[3], tips[4]}, now);
    FrameOutput out{};
    Work w = through_continuity(m, f, out);
    const std::string what = "the blob " + std::to_string(nearer_mm[c]) + " mm nearer the middle tip";
    ASSERT_EQ(w.cand_of[3], 2) << what << ": the ring's track takes the middle tip";
    ASSERT_EQ(w.cand_of[2], 3) << what << ": the middle's track takes the ring tip";
    ASSERT_TRUE(w.jumped >> 2 & 1) << what;
    m.take_up_dead_tracks(f.in, w);
    m.observe(f.in, w);
    ASSERT_TRUE(w.observed);
    ASSERT_EQ(w.lab_finger_of_track[2], 3) << "the labeller says the truth";
    ASSERT_EQ(w.lab_finger_of_track[3], 2);
    m.doubt_newcomers(f.in, w, out);
    ASSERT_EQ(w.doubted, 0x04) << what << ": the middle's track's newcomer is doubted";
    m.keep_anchors(f.in, w);
    Work later = w;
    m.swap_evidence(f.in, w);
    offered[c] = w.step.swap[pair];
    EXPECT_TRUE(std::isfinite(offered[c])) << what << ": the trade is offered";
    for (int q = 0; q < kPairs; ++q) {
      if (q == pair) continue;
      EXPECT_TRUE(std::isinf(w.step.swap[q])) << what << ", pair " << q;
    }
    // The same frame with the doubt begun a frame before: nothing offered, as before.
    later.doubted_cand.fill(-1);
    m.swap_evidence(f.in, later);
    EXPECT_TRUE(std::isinf(later.step.swap[pair])) << what;
  }
  EXPECT_LT(offered[0], 10.0f) << "half a millimetre between the two: cheap (the labeller gives ~40 nats a frame for it)";
  EXPECT_GT(offered[1], offered[0] + 10.0f) << "three millimetres: dearer";
}

// Swap evidence (3e) when a track takes a marker again while another holds one it stepped to a
// moment ago: the step may have taken a ghost, and the marker taken again be the tip it lost.
// The simulated take behind it (hand 6002, seed 6013, frame 2506): the ring tip hidden 0.06 s, its
// track stepped to a ghost 38 mm off; the index hidden 8 frames, its track took the ring's tip
// back 8 mm from where it was lost (36 mm from the index's); index and ring kept each other's
// labels for 10 s, live and over the whole take. Weighed from where the ring track lost its tip
// the trade is plausible and offered to the label filter; once the stepped-to marker is no longer
// young (kYoungSpell) it is not.
TEST(TrackerStages, ATrackTakingAMarkerAgainMayHaveTheTipAnotherLostBeforeStepping) {
  const auto [tips, scale] = simulated_tips();
  const int pair = pair_of(1, 3);
  ASSERT_GE(pair, 0);
  const Eigen::Vector3f ring = tips[3];                                         // where the ring tip was lost
  const Eigen::Vector3f index = ring + Eigen::Vector3f(0, 0.036f, 0);           // the index tip
  const Eigen::Vector3f ghost = ring + Eigen::Vector3f(0, 0.028f, 0.026f);      // 38 mm from the ring, 27 mm from the index
  const Eigen::Vector3f ring_back = ring + Eigen::Vector3f(0.008f, 0, 0);       // 8 mm from where it was lost
  for (const double held_s : {0.06, TrackerInternals::kYoungSpell + 0.05}) {
    TrackerConfig cfg;
    double now = 10.0;
    std::array<Eigen::Vector3f, 5> start = tips;
    start[1] = index;
    Tracker tr = settled_tracker(cfg, scale, start, now);
    auto& m = TrackerInternals::of(tr);
    m.seen_time[3] = now - 0.06;
    m.tip_age[3] = 15;
    FrameOutput out{};
    // What the stages after continuity keep of a frame: the anchors, each track's marker as its last tip.
    auto keep = [&](const Frame& f, Work& w) {
      m.keep_anchors(f.in, w);
      for (int k = 0; k < 5; ++k)
        if (w.cand_of[k] >= 0) m.tip[k] = m.cand[w.cand_of[k]], m.tip_age[k] = 0, m.seen_time[k] = f.in.time;
        else ++m.tip_age[k];
    };
    Frame f1({tips[0], index, tips[2], tips[4], ghost}, now);
    Work w1 = through_continuity(m, f1, out);
    ASSERT_EQ(w1.cand_of[3], 4) << "the hidden ring track steps to the ghost";
    ASSERT_TRUE(w1.jumped >> 3 & 1);
    keep(f1, w1);
    const double t_hide = now + held_s;
    for (now += 1 / 240.0; now < t_hide - 1e-9; now += 1 / 240.0) {  // the ghost held, the index seen
      Frame f({tips[0], index, tips[2], tips[4], ghost}, now);
      Work w = through_continuity(m, f, out);
      ASSERT_EQ(w.cand_of[3], 4);
      keep(f, w);
    }
    for (int i = 0; i < 8; ++i, now += 1 / 240.0) {  // the index hidden 8 frames
      Frame f({tips[0], tips[2], tips[4], ghost}, now);
      Work w = through_continuity(m, f, out);
      ASSERT_EQ(w.cand_of[1], -1);
      keep(f, w);
    }
    Frame f2({tips[0], tips[2], tips[4], ghost, ring_back}, now);
    Work w2 = through_continuity(m, f2, out);
    ASSERT_EQ(w2.cand_of[1], 4) << "the index track takes the ring's tip by a long step";
    ASSERT_EQ(w2.cand_of[3], 3) << "the ring track keeps the ghost";
    m.keep_anchors(f2.in, w2);
    m.swap_evidence(f2.in, w2);
    if (held_s < TrackerInternals::kYoungSpell) {
      EXPECT_LT(w2.step.swap[pair], 1.0f) << "offered, nearly free beyond swap_base";
    } else {
      EXPECT_TRUE(std::isinf(w2.step.swap[pair])) << "the ghost held " << held_s << " s is the ring track's marker";
    }
  }
}

// Which markers are young (3d'): one a hidden track takes by a long step; one a track seen the
// frame before steps to faster than a fingertip moves in the hand (kGhostStepSpeed: 28 mm in
// 1/240 s, the simulated pinky of hand 7071, seed 7171, frame 882, which stepped to a ghost as its
// tip went); and one whose step, however short, is unlike the step before it (kGhostAccel: a
// pinky at rest stepping 10 mm, hand 501, seed 513, frame 5231, a ghost taking over as the tip
// went). Not a long step a fingertip makes (14 mm in 1/240 s, a fist closing, after a step as
// long), nor a short one. A young marker's track keeps the tip it had as its anchor.
TEST(TrackerStages, AMarkerSteppedToUnlikeAFingertipIsYoung) {
  const auto [tips, scale] = simulated_tips();
  struct Case {
    float step_mm, step_before_mm;  // this frame's step and the one before, the same way
    bool hidden_before, expect_young;
  };
  for (const Case c : {Case{28, 28, false, true}, Case{14, 14, false, false}, Case{5, 5, false, false}, Case{20, 0, true, true},
                       Case{10, 0, false, true}, Case{10, 10, false, false}}) {
    TrackerConfig cfg;
    const double now = 10.0;
    Tracker tr = settled_tracker(cfg, scale, tips, now);
    auto& m = TrackerInternals::of(tr);
    const Eigen::Vector3f way(0, 0, -0.001f);
    m.tip_before = tips;
    m.tip_before[4] = tips[4] - way * c.step_before_mm;
    m.seen_twice = 0x1f;
    if (c.hidden_before) m.seen_time[4] = now - 0.05, m.tip_age[4] = 11, m.seen_twice = 0x0f;
    const Eigen::Vector3f to = tips[4] + way * c.step_mm;
    Frame f({tips[0], tips[1], tips[2], tips[3], to}, now);
    FrameOutput out{};
    Work w = through_continuity(m, f, out);
    ASSERT_EQ(w.cand_of[4], 4) << c.step_mm << " mm";
    ASSERT_EQ((w.jumped >> 4 & 1) != 0, c.step_mm > 12) << "a long step (more than 0.4 x the gate)";
    m.keep_anchors(f.in, w);
    EXPECT_EQ((m.young >> 4 & 1) != 0, c.expect_young) << c.step_mm << " mm after " << c.step_before_mm << " mm, hidden before " << c.hidden_before;
    EXPECT_EQ((m.anchor_open >> 4 & 1) != 0, c.expect_young);
    if (c.expect_young) {
      EXPECT_LT((m.anchor[4] - tips[4]).norm(), 1e-6f) << "the tip it had";
    }
    EXPECT_EQ(m.young & 0x0f, 0) << "the others kept their markers";
  }
}
// A young marker's track takes its tip back where it was last sure of it (3a, the anchor's
// look): the simulated 120-s take's pinky, hidden 0.03 s, stepped 35 mm to a ghost; its tip came
// back 1.4 mm from the anchor 0.12 s later, after the second look's window. Not a marker
// farther from the anchor than kAnchorLookNear, nor one back after the young spell, nor one
// that was there, unclaimed, before the step, nor where the track had held a marker less than
// kSpareProof before the step (the old generator's take 4: a middle track's newcomer of three
// frames, which came back a frame after the track stepped to its own tip).
TEST(TrackerStages, AYoungTrackTakesItsTipBackAtItsAnchor) {
  const auto [tips, scale] = simulated_tips();
  const Eigen::Vector3f ghost = tips[4] + Eigen::Vector3f(0.03f, 0.01f, 0.015f);  // 35 mm off
  struct Case {
    double back_after_s;
    float back_mm;
    bool tip_a_spare_from_before;
    double held_before_s;  // how long the track had its tip, vetted, before it was hidden
    bool expect_tip;
  };
  const double young = TrackerInternals::kYoungSpell;
  for (const Case c : {Case{0.12, 1.4f, false, 1.0, true}, Case{0.12, 4, false, 1.0, true}, Case{0.12, 8, false, 1.0, false},
                       Case{young + 0.02, 1.4f, false, 1.0, false}, Case{0.12, 1.4f, true, 1.0, false},
                       Case{0.12, 1.4f, false, TrackerInternals::kSpareProof - 0.05, false}}) {
    TrackerConfig cfg;
    double now = 10.0;
    Tracker tr = settled_tracker(cfg, scale, tips, now);
    auto& m = TrackerInternals::of(tr);
    for (int k = 0; k < 5; ++k) m.steady_since[k] = now - 1 / 240.0 - 1.0, m.steady_frames[k] = 240;
    unseen_for(m, 4, now, 0.03);
    m.steady_since[4] = m.seen_time[4] - c.held_before_s;
    m.steady_frames[4] = static_cast<int>(std::lround(c.held_before_s * 240));
    m.steady_paused = 0x10;  // hidden since
    FrameOutput out{};
    // The stages after continuity up to the anchors, then what tips_in_finger_order keeps.
    auto keep = [&](const Frame& f, Work& w) {
      m.take_up_dead_tracks(f.in, w);
      m.observe(f.in, w);
      m.doubt_newcomers(f.in, w, out);
      m.keep_anchors(f.in, w);
      m.remember_spares(f.in, w);
      for (int k = 0; k < 5; ++k)
        if (w.cand_of[k] >= 0) m.tip[k] = m.cand[w.cand_of[k]], m.tip_age[k] = 0, m.seen_time[k] = f.in.time;
        else ++m.tip_age[k];
    };
    const std::vector<Eigen::Vector3f> others{tips[0], tips[1], tips[2], tips[3], ghost};
    Frame f1(others, now);
    Work w1 = through_continuity(m, f1, out);
    ASSERT_EQ(w1.cand_of[4], 4) << "the hidden pinky track steps to the ghost";
    keep(f1, w1);
    ASSERT_EQ(w1.cand_of[4], 4) << "the ghost passes the newcomer's test";
    ASSERT_TRUE(m.young >> 4 & 1);
    ASSERT_LT((m.anchor[4] - tips[4]).norm(), 1e-6f);
    for (now += 1 / 240.0; now < 10.0 + c.back_after_s - 1e-9; now += 1 / 240.0) {  // the ghost alone
      Frame f(others, now);
      Work w = through_continuity(m, f, out);
      ASSERT_EQ(w.cand_of[4], 4);
      keep(f, w);
    }
    if (c.tip_a_spare_from_before) {  // the marker there, unclaimed, since before the step
      m.n_spare = 1;
      m.spare_h[0] = m.spare_w[0] = tips[4] + Eigen::Vector3f(0.001f * c.back_mm, 0, 0);
      m.spare_born[0] = 10.0 - 0.01;
      m.spare_frames[0] = 29;
      m.spare_not_of[0] = 0;
    }
    std::vector<Eigen::Vector3f> mk = others;
    mk.push_back(tips[4] + Eigen::Vector3f(0.001f * c.back_mm, 0, 0));
    Frame f2(mk, now);
    Work w2 = through_continuity(m, f2, out);
    const std::string what = "back " + std::to_string(c.back_mm) + " mm from the anchor after " + std::to_string(c.back_after_s) +
                             " s, the anchor held " + std::to_string(c.held_before_s) + " s";
    EXPECT_EQ(w2.cand_of[4], c.expect_tip ? 5 : 4) << what;
    EXPECT_EQ(w2.used_c[4], !c.expect_tip) << what;
    EXPECT_EQ((w2.jumped >> 4 & 1) != 0, c.expect_tip) << "the tip is a newcomer: the ghost test vets it; " << what;
    for (int k = 0; k < 4; ++k) EXPECT_EQ(w2.cand_of[k], k) << "the others keep their markers; " << what;
    m.keep_anchors(f2.in, w2);
    if (c.expect_tip) {
      EXPECT_FALSE(m.young >> 4 & 1) << "back on its tip, the track is sure of it again";
      EXPECT_FALSE(m.anchor_open >> 4 & 1);
    }
  }
}

// A held track takes up a marker (3b) only if the labeller then labels all five tracks as it last
// did, or trades only this track's finger with that of a track holding a young marker: that one
// may have stepped to this track's tip (the simulated take behind it, hand 7023, seed 7123, frame
// 6522: in a fist the thumb's track stepped to the ring's tip; the thumb came back, unclaimed,
// and was kept out until the ring's track died 0.8 s later). The ring track hidden 0.15 s, 8 cm
// from the thumb's tip; the thumb's track holds the ring's tip: with that marker young the ring
// track takes the thumb's tip and the trade is offered to the label filter; with it settled, not.
TEST(TrackerStages, AHeldTrackTakesATipTheLabellerTradesWithAYoungTrack) {
  const auto [tips, scale] = simulated_tips();
  const int pair = pair_of(0, 3);
  ASSERT_GE(pair, 0);
  for (const bool thumb_young : {true, false}) {
    TrackerConfig cfg;
    const double now = 10.0;
    Tracker tr = settled_tracker(cfg, scale, tips, now);
    auto& m = TrackerInternals::of(tr);
    m.tip[0] = tips[3];  // the thumb's track holds the ring's tip
    if (thumb_young) {
      m.young = m.anchor_open = 0x1;
      // 10 mm from where the thumb's tip comes back (it moved while hidden): farther than the
      // anchor's own look (3a) takes it back from.
      m.anchor[0] = tips[0] + Eigen::Vector3f(0.01f, 0, 0);
      m.anchor_seen[0] = now - 0.1;
      m.young_since[0] = now - 0.05;
    }
    m.tip[3] = tips[0] + Eigen::Vector3f(0, 0, 0.08f);  // where the ring's track lost its tip
    unseen_for(m, 3, now, 0.15);
    Frame f({tips[3], tips[1], tips[2], tips[4], tips[0]}, now);
    FrameOutput out{};
    Work w = through_continuity(m, f, out);
    ASSERT_EQ(w.cand_of[0], 0);
    ASSERT_EQ(w.cand_of[3], -1) << "beyond the ring track's gate";
    m.take_up_dead_tracks(f.in, w);
    EXPECT_EQ(w.cand_of[3], thumb_young ? 4 : -1) << (thumb_young ? "young" : "settled") << " thumb track";
    if (!thumb_young) continue;
    EXPECT_EQ(w.refilled_now, 0x8);
    m.swap_evidence(f.in, w);
    EXPECT_LT(w.step.swap[pair], 1.0f) << "the trade offered, nearly free beyond swap_base";
  }
}

TEST(TrackerStages, DeadTracksTakeUpTheCandidatesAndTheLabelsGivenAreKept) {
  const auto [tips, scale] = simulated_tips();
  Tracker tr = tracker_at(scale);
  auto& m = TrackerInternals::of(tr);
  // Nothing seen before: every track is dead; five tips in a shuffled order and a stray marker
  // under the palm. The tracks take the five the labeller is surest of (the sum of its
  // confidences), whichever those are: here the stray one among them, which later frames' evidence
  // and the ghost test have to undo.
  Frame f({tips[2], tips[4], Eigen::Vector3f(0.5f * scale, 0.0f, -0.04f), tips[0], tips[3], tips[1]});
  FrameOutput out{};
  Work w = through_continuity(m, f, out);
  ASSERT_EQ(w.nc, 6);
  EXPECT_EQ(w.n_alive, 0);
  m.take_up_dead_tracks(f.in, w);
  EXPECT_EQ(w.matched, 5);
  EXPECT_EQ(w.refilled_now, 0x1f);
  std::array<bool, 6> taken{};
  for (int k = 0; k < 5; ++k) {
    ASSERT_GE(w.cand_of[k], 0);
    EXPECT_FALSE(taken[w.cand_of[k]]) << "a candidate for two tracks";
    taken[w.cand_of[k]] = true;
  }
  auto confidence = [&](const std::array<int, 5>& subset) {
    std::array<Eigen::Vector3f, 5> c;
    for (int k = 0; k < 5; ++k) c[k] = m.cand[subset[k]];
    float raw[25];
    tr.labeller_only(c, m.scale, raw);
    float sum = 0;
    for (float v : decode_labels(model().labeller_kind, raw).confidence) sum += v;
    return sum;
  };
  const float chosen = confidence(w.cand_of);
  for (int out_c = 0; out_c < 6; ++out_c) {  // every other subset of five
    std::array<int, 5> other{};
    for (int c = 0, k = 0; c < 6; ++c)
      if (c != out_c) other[k++] = c;
    EXPECT_LE(confidence(other), chosen + 1e-6f) << "leaving out candidate " << out_c;
  }
  m.observe(f.in, w);
  EXPECT_TRUE(w.observed);
  // Labels given (solve's second pass): the tracks take exactly that permutation.
  m.doubt_newcomers(f.in, w, out);
  m.swap_evidence(f.in, w);
  m.remember_spares(f.in, w);
  const int perm = 37;
  m.decide_labels(perm, w, out);
  for (int k = 0; k < 5; ++k) {
    EXPECT_EQ(m.finger_of_track[k], permutations()[perm][k]);
    EXPECT_EQ(w.chosen[m.finger_of_track[k]], w.cand_of[k]);
  }
}

TEST(TrackerStages, TipsInFingerOrderThenTheJointsInTheWorld) {
  Tracker tr(model(), fixed_scale());
  auto& m = TrackerInternals::of(tr);
  const auto tips = flat_tips();
  Frame f({tips[0], tips[1], tips[2], tips[3], tips[4]});
  f.in.world_T_body.t = Vec3(1, 2, 3);
  std::vector<Eigen::Vector3f> world;
  for (const auto& p : tips) world.push_back(p + Eigen::Vector3f(1, 2, 3));
  Frame g(world);
  g.in.world_T_body.t = Vec3(1, 2, 3);
  FrameOutput out{};
  ASSERT_TRUE(m.hand_frame(g.in, out));
  Work w;
  m.find_candidates(g.in, w);
  ASSERT_EQ(w.nc, 5);
  // Finger f takes candidate f; finger 4's track has no marker and was never seen.
  for (int k = 0; k < 5; ++k) m.finger_of_track[k] = k, w.track_of_finger[k] = k, w.chosen[k] = k;
  w.chosen[4] = -1;
  EXPECT_FALSE(m.tips_in_finger_order(g.in, nullptr, w, out));
  EXPECT_TRUE(out.flags & kFlagNotInitialised);
  // Seen a frame ago: held where it was, flagged occluded.
  out = FrameOutput{};
  m.tip_age[4] = 1;
  m.tip[4] = tips[4];
  w.alive[4] = true;
  ASSERT_TRUE(m.tips_in_finger_order(g.in, nullptr, w, out));
  EXPECT_TRUE(out.finger_flags[4] & kFlagTipOccluded);
  EXPECT_EQ(out.marker_of_finger[2], 2);
  m.pose_and_world(g.in, w, out);
  // Measured tips go out as measured; the held one from the hand frame; joints near the hand.
  for (int f2 = 0; f2 < 4; ++f2) EXPECT_EQ(out.joints[joint_index(f2, kTipLevel)], world[f2]) << f2;
  EXPECT_LT((out.joints[joint_index(4, kTipLevel)] - world[4]).norm(), 1e-5f);
  for (const auto& j : out.joints) EXPECT_LT((j - Eigen::Vector3f(1, 2, 3)).norm(), 0.3f);
}
