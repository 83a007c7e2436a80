// solve_take: the offline pipeline behind `fingertrack solve`, as a library function.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <tuple>

#include "fingertrack/io/bundle.h"
#include "fingertrack/io/formats.h"
#include "fingertrack/runtime/side.h"
#include "live_takes.h"
#include "test_util.h"
#include "fingertrack/sim/capture.h"
#include "fingertrack/runtime/solve.h"
#include "fingertrack/core/topology.h"

using namespace ft;

namespace {
const ModelBundle& model() {
  static const ModelBundle b = read_bundle(std::string(FT_SOURCE_DIR) + "/models/default");
  return b;
}
const std::shared_ptr<const TrackerModel>& shared_model() {
  static const auto m = TrackerModel::load(model());
  return m;
}

enum class Hand { Right, Left };
const sim::Synth& take(Hand hand) {
  // 24 s: enough for the side test to decide (p < 0.005 needs 8 stretches that agree).
  auto make = [](Hand hand) { return test::live_take(31, 24, hand == Hand::Left ? Side::Left : Side::Right, 0.2, 0.3, 240, 0.5); };
  static const sim::Synth right = make(Hand::Right), left = make(Hand::Left);
  return hand == Hand::Left ? left : right;
}

// The finger each take track truly is (-1: a ghost or the rigid body's markers).
std::vector<int> true_fingers(const sim::Synth& s) {
  std::vector<int> f(s.capture.take.markers.size(), -1);
  for (size_t i = 0; i < f.size(); ++i)
    if (const auto t = s.capture.truth.labels.find(s.capture.take.markers[i].name); t != s.capture.truth.labels.end())
      if (const auto j = joint_from_label(t->second); j && joint_level(*j) == kTipLevel) f[i] = joint_finger(*j);
  return f;
}

struct Scored {
  size_t frames = 0, observations = 0, right = 0;
  size_t longest_wrong = 0;  // the longest run of frames in which a finger took a wrong marker (or none while its own was in view)
  size_t stray = 0;          // frames in which a finger took a marker while its own was hidden (a ghost or another's)
  size_t longest_missing = 0;  // the longest run in which a finger took no marker while its own was in view
  std::vector<FrameOutput> out;
};

Scored solve(const sim::Synth& s, const SolveOptions& opt) {
  const auto truth = true_fingers(s);
  Scored r;
  size_t expected = 0;
  std::array<size_t, kFingers> run{}, missing{};
  solve_take(s.capture.take, s.capture.take.rigid_bodies[0], shared_model(), opt, [&](const SolvedFrame& f) {
    EXPECT_EQ(f.frame, expected++);  // every frame, in order
    ASSERT_EQ(f.track_of_marker.size(), static_cast<size_t>(f.input.marker_count));
    ++r.frames;
    r.out.push_back(f.output);
    if (f.output.flags & kFlagNotInitialised) return;
    for (int fi = 0; fi < kFingers; ++fi) {
      bool visible = false;
      for (size_t t : f.track_of_marker) visible |= truth[t] == fi;
      const int mk = f.output.marker_of_finger[fi];
      if (!visible) {
        r.stray += mk >= 0;
        continue;
      }
      ++r.observations;
      const bool ok = mk >= 0 && truth[f.track_of_marker[static_cast<size_t>(mk)]] == fi;
      r.right += ok;
      run[fi] = ok ? 0 : run[fi] + 1;
      r.longest_wrong = std::max(r.longest_wrong, run[fi]);
      missing[fi] = mk < 0 ? missing[fi] + 1 : 0;
      r.longest_missing = std::max(r.longest_missing, missing[fi]);
    }
  });
  return r;
}
}  // namespace

TEST(SolveTake, WholeTakeLabelsAGraspTakeAndHandsOverEveryFrame) {
  for (Hand hand : {Hand::Right, Hand::Left}) {
    const auto& s = take(hand);
    ASSERT_EQ(s.hand.side == Side::Left, hand == Hand::Left);
    SolveOptions opt;
    opt.tracker.side = hand == Hand::Left ? Side::Left : Side::Right;
    const auto r = solve(s, opt);
    EXPECT_EQ(r.frames, s.capture.take.frames);
    ASSERT_GT(r.observations, 4 * s.capture.take.frames);
    EXPECT_GT(double(r.right) / r.observations, 0.99) << (hand == Hand::Left ? "left" : "right");
  }
}

// The hard case of the grasp set (scripts/hard-cases, take 10: a left hand, 17.2 cm): in a grasp
// the labeller takes the thumb for the index for over a second while the two tips are 15-30 mm
// apart and tracked without a break. The label filter of before (swap sd 3 mm, no misled state)
// followed it, live and over the whole take; now the tracks keep their fingers both ways: over
// the whole take by the offline model (swaps of tips that are not close and other changes made
// dear), live by the misled state and the 1 mm swap sd (label_filter.h).
TEST(SolveTake, LabelsOutlastALabellerWrongForASecond) {
  const auto s = test::live_take(1010, 30, Side::Left, 0.2, 0.3, 240, 1);
  SolveOptions opt;
  opt.tracker.side = Side::Left;
  const size_t quarter_second = 60;  // frames at 240 Hz
  SolveOptions old = opt;  // the live filter of before, also over the whole take
  old.tracker.labels.misled_cost = 0;
  old.tracker.swap_sd = 0.003;
  old.tracker.whole_take_labels = old.tracker.labels;
  old.tracker.whole_take_swap_sd = old.tracker.swap_sd;
  ASSERT_GT(solve(s, old).longest_wrong, 4 * quarter_second) << "the take no longer has its hard case";
  old.online = true;
  EXPECT_GT(solve(s, old).longest_wrong, 4 * quarter_second);
  for (const bool online : {false, true}) {
    SolveOptions now = opt;
    now.online = online;
    const auto r = solve(s, now);
    EXPECT_LE(r.longest_wrong, quarter_second) << (online ? "live" : "whole take");
    EXPECT_GT(double(r.right) / r.observations, 0.999) << (online ? "live" : "whole take");
  }
}

// Online, the library gives what a live tracker fed frame by frame gives: what serve sends.
TEST(SolveTake, OnlineIsTheLiveTrackerFrameByFrame) {
  const auto& s = take(Hand::Right);
  SolveOptions opt;
  opt.online = true;
  const auto r = solve(s, opt);
  const auto& t = s.capture.take;
  Tracker live(model(), opt.tracker);
  TakeCloud cloud(t, t.rigid_bodies[0]);
  FrameOutput fo;
  ASSERT_EQ(r.out.size(), t.frames);
  for (size_t f = 0; f < t.frames; ++f) {
    live.process(cloud.at(f), fo);
    ASSERT_EQ(fo.flags, r.out[f].flags) << "frame " << f;
    for (int j = 0; j < kJoints; ++j) ASSERT_EQ(fo.joints[j], r.out[f].joints[j]) << "frame " << f << " joint " << j;
    ASSERT_EQ(fo.marker_of_finger, r.out[f].marker_of_finger) << "frame " << f;
  }
}

// A take whose own side is unknown: its fingertips tell, and the wrong side labels worse.
TEST(SolveTake, SideFromTheFingertipsAndWhatTheWrongSideCosts) {
  const auto& s = take(Hand::Left);
  const auto d = detect_take_side(s.capture.take, s.capture.take.rigid_bodies[0], model(), TrackerConfig{});
  EXPECT_EQ(d.side, Side::Left) << d.describe();
  SolveOptions wrong;
  wrong.tracker.side = Side::Right;
  SolveOptions good;
  good.tracker.side = Side::Left;
  const auto w = solve(s, wrong), g = solve(s, good);
  EXPECT_LT(double(w.right) / w.observations, double(g.right) / g.observations - 0.02);
}

// The solved hands of simulated takes hold together (the summary's bone spread); the same take
// solved as the other side does not hold together as well.
TEST(SolveTake, ASimulatedHandHoldsTogether) {
  for (const Hand hand : {Hand::Left, Hand::Right}) {
    const auto& t = take(hand).capture.take;
    SolveOptions opt;
    opt.tracker.side = hand == Hand::Left ? Side::Left : Side::Right;
    const auto good = solve_take(t, t.rigid_bodies[0], shared_model(), opt, [](const SolvedFrame&) {});
    EXPECT_EQ(good.bone_stretches, 24u);
    EXPECT_LT(good.bone_spread, kBonesHoldTogether);
    opt.tracker.side = hand == Hand::Left ? Side::Right : Side::Left;
    const auto wrong = solve_take(t, t.rigid_bodies[0], shared_model(), opt, [](const SolvedFrame&) {});
    EXPECT_GT(wrong.bone_spread, good.bone_spread);
  }
}

// The live figure (serve's status): stretches of a second of the stream's time, the last 30
// kept, no allocation; on a steady stream it agrees with the take's.
TEST(SolveTake, LiveBoneSpreadFollowsTheTakes) {
  const auto& t = take(Hand::Right).capture.take;
  TrackerConfig cfg;
  cfg.side = Side::Right;
  Tracker tr(model(), cfg);
  TakeCloud cloud(t, t.rigid_bodies[0]);
  LiveBoneSpread live;
  BoneSpread whole(static_cast<size_t>(t.rate));
  EXPECT_TRUE(std::isnan(live.median()));
  FrameOutput o;
  int completed = 0;
  for (size_t f = 0; f < t.frames; ++f) {
    const FrameInput in = cloud.at(f);
    tr.process(in, o);
    whole.add(o);
    completed += live.add(o, in.time);
  }
  int n = 0;
  const double m = live.median(&n);
  EXPECT_EQ(completed, 23);  // 24 s: the last second not complete (each stretch ends on the frame a second after its first)
  EXPECT_EQ(n, 23);
  EXPECT_NEAR(m, whole.median(), 0.1 * whole.median());
  // More than 30 s: the last 30 stretches; a jump of the clock starts a stretch afresh.
  for (int s = 0; s < 40; ++s)
    for (int f = 0; f <= 240; ++f) live.add(o, 1000.0 + s * 10 + f / 240.0);  // each second 10 s after the last
  live.median(&n);
  EXPECT_EQ(n, LiveBoneSpread::kKeep);
  EXPECT_NEAR(live.median(), 0.0, 1e-6);  // the same frame again and again: bones that never vary (to rounding)
}

// The bones alone (the labeller's test made unable to tell) find the side of either hand.
TEST(SolveTake, SideFromTheBonesAloneWhenTheLabellerCannotTell) {
  for (const Hand hand : {Hand::Left, Hand::Right}) {
    const auto& t = take(hand).capture.take;
    std::optional<TakeCloud> cloud;
    const auto d = decide_side(
        model(), TrackerConfig{}, t.frames,
        [&](size_t f) {
          if (f == 0) cloud.emplace(t, t.rigid_bodies[0]);
          return cloud->at(f);
        },
        static_cast<size_t>(t.rate), 0.005, /*min_nats=*/1e9);
    EXPECT_EQ(d.for_right + d.for_left, 0);
    EXPECT_EQ(d.side, hand == Hand::Left ? Side::Left : Side::Right) << d.describe();
    EXPECT_GT(d.bones_for_right + d.bones_for_left, 8) << d.describe();
    EXPECT_LT(d.bones_spread, kBonesHoldTogether);
  }
}

// The real Qualisys capture, labels stripped. In its rigid body's own frame (27 degrees off the
// hand frame) the labeller decides, right, and the bones, loose either way, point the other way:
// the decision says the frame may be off. In the frame `adapt` fitted to it (stored beside the
// tests) the labeller is sure of both sides, and the bones decide, right.
TEST(SolveTake, SideOfTheRealCaptureByTheLabellerOrByTheBones) {
  FT_REQUIRE_FIXTURE("qualisys-tsv/hand_recording.tsv");
  ReadOptions ro;
  ro.rigid_body_name = "Hand";
  Take t = read_take(test::fixture("qualisys-tsv/hand_recording.tsv"), ro);
  for (auto& m : t.markers)
    if (const auto j = joint_from_label(m.name); j && joint_level(*j) == kTipLevel) m.labelled = false;
  const auto& body = t.rigid_bodies[t.rigid_body_index("Hand")];
  TrackerConfig cfg;
  cfg.scale = take_scale(five_tip_frames(t, body, cfg.hand_T_body.inverse()));
  const auto own = detect_take_side(t, body, model(), cfg);
  EXPECT_EQ(own.side, Side::Right) << own.describe();
  EXPECT_GT(own.for_right, 50);
  EXPECT_TRUE(own.bones_disagree) << own.describe();
  EXPECT_GT(own.bones_spread, kBonesHoldTogether);
  EXPECT_NE(own.describe().find("the hand frame may be off"), std::string::npos);
  // Solved in that frame, the hand does not hold together.
  SolveOptions so;
  so.tracker = cfg;
  so.tracker.side = Side::Right;
  const auto solved_own = solve_take(t, body, shared_model(), so, [](const SolvedFrame&) {});
  EXPECT_EQ(solved_own.bone_stretches, 60u);
  EXPECT_GT(solved_own.bone_spread, kBonesHoldTogether);

  const auto cal = read_calibration(std::string(FT_SOURCE_DIR) + "/tests/data/qualisys_adapted_calibration.json");
  cfg.hand_T_body = cal.hand_T_body;
  cfg.scale = cal.scale;
  const auto fitted = detect_take_side(t, body, model(), cfg);
  EXPECT_EQ(fitted.for_right + fitted.for_left, 0) << fitted.describe();
  EXPECT_EQ(fitted.side, Side::Right) << fitted.describe();
  EXPECT_FALSE(fitted.bones_disagree);
  EXPECT_GT(fitted.bones_for_right, 30) << fitted.describe();
  EXPECT_EQ(fitted.bones_for_left, 0) << fitted.describe();
  EXPECT_LT(fitted.bones_spread, kBonesHoldTogether);
  so.tracker = cfg;
  so.tracker.side = Side::Right;
  const auto solved_fitted = solve_take(t, body, shared_model(), so, [](const SolvedFrame&) {});
  EXPECT_LT(solved_fitted.bone_spread, kBonesHoldTogether);
  EXPECT_LT(solved_fitted.bone_spread, solved_own.bone_spread / 2);
}

TEST(SolveTake, ScaleFromTheTakesFiveCandidateFrames) {
  const auto& s = take(Hand::Right);
  const auto& t = s.capture.take;
  const auto five = five_tip_frames(t, t.rigid_bodies[0], Pose{});
  ASSERT_GT(five.size(), t.frames / 4);
  for (const auto& tips : five)
    for (const auto& p : tips) ASSERT_LT(p.norm(), 0.3);  // in the hand frame, metres
  const double scale = take_scale(five);
  EXPECT_GT(scale, 0.5 * s.hand.hand_length);
  EXPECT_LT(scale, 1.0 * s.hand.hand_length);
  EXPECT_TRUE(std::isnan(take_scale({})));
}

TEST(SolveTake, ALabelLagNeedsOnlineLabels) {
  SolveOptions opt;
  opt.label_lag_s = 0.1;
  const auto& s = take(Hand::Right);
  EXPECT_THROW(solve_take(s.capture.take, s.capture.take.rigid_bodies[0], shared_model(), opt, [](const SolvedFrame&) {}), std::invalid_argument);
}

// The fill from the tracks' lives on a take made by hand: ten frames, take tracks 0-2.
TEST(SolveTake, AFingerWithoutAMarkerTakesTheTrackItsLifeGives) {
  Take t;
  t.frames = 10;
  t.markers.resize(3);
  auto seen = [&](size_t m, size_t from, size_t to) {  // track m in view in [from, to)
    t.markers[m].p = TrackPoints(t.frames);
    for (size_t f = from; f < to; ++f) t.markers[m].p.set(f, Vec3(0.1 * m, 0, 0));
  };
  seen(0, 0, 10);  // finger 0's marker throughout; the tracker drops it in frames 2-4
  seen(1, 3, 10);  // finger 1's next marker, in view from frame 3, taken at frame 6
  seen(2, 0, 2);   // finger 1's marker before: gone at frame 2
  const std::vector<uint8_t> perms(t.frames, 0);  // identity: track k is finger k
  std::vector<std::array<int32_t, 5>> ids(t.frames, {-1, -1, -1, -1, -1});
  for (size_t f = 0; f < 10; ++f) {
    if (f < 2 || f > 4) ids[f][0] = 0;
    if (f < 2) ids[f][1] = 2;
    if (f >= 6) ids[f][1] = 1;
  }
  ids[4][3] = 1;  // in frame 4 finger 3's track holds take track 1: so finger 1 cannot have it there
  const auto g = tips_from_track_life(t, perms, ids);
  std::vector<std::tuple<size_t, int, int32_t>> got;
  for (const auto& x : g) got.emplace_back(x.frame, x.finger, x.track);
  std::sort(got.begin(), got.end(), [](const auto& a, const auto& b) { return std::get<1>(a) != std::get<1>(b) ? std::get<1>(a) < std::get<1>(b) : a < b; });
  const std::vector<std::tuple<size_t, int, int32_t>> want = {
      {2, 0, 0}, {3, 0, 0}, {4, 0, 0},  // finger 0: its own track, forwards and backwards alike
      {3, 3, 1},                          // finger 3: track 1 back from frame 4, where it held it
      // frame 5: finger 1 (back from 6) and finger 3 (on from 4) both claim track 1: neither
  };
  EXPECT_EQ(got, want);
  // Where the track it takes next reaches back, it goes before the one it had (a ghost held
  // until it went, the tip beside it since): here finger 0 before its gap is take track 2.
  for (size_t f = 0; f < 2; ++f) ids[f] = {2, -1, -1, -1, -1};  // (finger 0 holds take track 0 in frames 5-9)
  seen(2, 0, 4);
  for (size_t f = 2; f < 5; ++f) ids[f][0] = -1;
  for (auto& i : ids) i[1] = i[3] = -1;
  const auto h = tips_from_track_life(t, perms, ids);
  ASSERT_EQ(h.size(), 3u);
  for (const auto& x : h) EXPECT_EQ(x.track, 0) << "frame " << x.frame;
  // A track the finger holds for less time than the fill would last (a ghost taken for a
  // moment after being doubted) is not filled in: finger 2 takes track 1 at frame 8 only.
  for (auto& i : ids) i[2] = -1;
  ids[8][2] = 1;
  std::vector<size_t> of_2;
  for (const auto& x : tips_from_track_life(t, perms, ids))
    if (x.finger == 2) of_2.push_back(x.frame);
  EXPECT_EQ(of_2, std::vector<size_t>{9});  // on for the one frame after it, which the frame held supports; not back over 3-7
  ids[9][2] = 1;
  ids[7][2] = -1;  // two frames held, two unheld before (5, 6; track 1 is in view from 3, frame 4 held by none now)
  size_t given = 0;
  for (const auto& x : tips_from_track_life(t, perms, ids)) given += x.finger == 2;
  EXPECT_EQ(given, 0u);  // frames 3-7 would be five: more than the two it holds
}

// The take's tracks that continue one another: a marker lost for a moment and taken up again
// where it was, in the rigid body's frame, under another track.
TEST(SolveTake, ATrackTakenUpAgainWhereItEndedContinuesIt) {
  Take t;
  t.rate = 100;
  t.frames = 30;
  t.markers.resize(9);
  auto seen = [&](size_t m, size_t from, size_t to, double x) {  // track m in view in [from, to) at (x, 0, 0) in the body's frame
    t.markers[m].labelled = false;
    t.markers[m].p = TrackPoints(t.frames);
    for (size_t f = from; f < to; ++f) t.markers[m].p.set(f, Vec3(0.5 + x, 0.2 * f / 30.0, 0));
  };
  RigidBodyTrack body;  // moving along y: the tracks are compared in its frame, not the world's
  for (size_t f = 0; f < t.frames; ++f) {
    Pose p;
    p.t = Vec3(0, 0.2 * f / 30.0, 0);
    body.world_T_body.push_back(p);
    body.valid.push_back(1);
  }
  seen(0, 0, 10, 0.0);
  seen(1, 12, 30, 0.001);  // 2 frames later, 1 mm off: continues track 0
  seen(2, 0, 15, 0.1);
  seen(3, 16, 30, 0.2);    // 100 mm off: another marker
  seen(4, 0, 5, 0.05);
  seen(5, 20, 30, 0.05);   // the same place, 15 frames later (more than 0.1 s)
  seen(6, 0, 10, 0.3);
  seen(7, 11, 30, 0.301);  // two tracks start where track 6 ended: neither continues it
  seen(8, 12, 30, 0.302);
  const auto next = continued_tracks(t, body);
  EXPECT_EQ(next, (std::vector<int32_t>{1, -1, -1, -1, -1, -1, -1, -1, -1}));
  // In the world frame track 1 starts 20 mm from where track 0 ended: without the body's motion
  // taken out, nothing continues.
  RigidBodyTrack still = body;
  for (auto& p : still.world_T_body) p = Pose::identity();
  EXPECT_EQ(continued_tracks(t, still)[0], -1);
}

// A finger's life across two of the take's tracks: the second track's fill supports the first's.
TEST(SolveTake, AFingerTakesBothTracksOfALifeTheSystemBroke) {
  Take t;
  t.rate = 100;
  t.frames = 20;
  t.markers.resize(2);
  for (size_t m = 0; m < 2; ++m) t.markers[m].p = TrackPoints(t.frames);
  for (size_t f = 0; f < 6; ++f) t.markers[0].p.set(f, Vec3(0.1, 0, 0));   // finger 1's marker, lost at frame 6
  for (size_t f = 8; f < 20; ++f) t.markers[1].p.set(f, Vec3(0.1, 0, 0));  // and back where it was at frame 8
  const std::vector<uint8_t> perms(t.frames, 0);  // identity: track k is finger k
  std::vector<std::array<int32_t, 5>> ids(t.frames, {-1, -1, -1, -1, -1});
  for (size_t f = 0; f < 2; ++f) ids[f][1] = 0;    // the tracker held it two frames, then doubted it
  for (size_t f = 14; f < 20; ++f) ids[f][1] = 1;  // and took it again six frames after it was back
  auto frames_of_1 = [&](const std::vector<int32_t>& next) {
    std::vector<std::pair<size_t, int32_t>> g;
    for (const auto& x : tips_from_track_life(t, perms, ids, next))
      if (x.finger == 1) g.emplace_back(x.frame, x.track);
    return g;
  };
  std::vector<std::pair<size_t, int32_t>> second, both;
  for (size_t f = 8; f < 14; ++f) second.emplace_back(f, 1);
  for (size_t f = 2; f < 6; ++f) both.emplace_back(f, 0);
  both.insert(both.end(), second.begin(), second.end());
  // Alone, track 0 is held two frames, too few for the four after them: only track 1 is filled.
  EXPECT_EQ(frames_of_1({}), second);
  // One life: track 1's frames, once given, support track 0's (frames 6 and 7 are out of view).
  EXPECT_EQ(frames_of_1({1, -1}), both);
}

// A simulated take (120 s, seed 24: a tip kept out while its marker was in view, for 0.5 s: a
// newcomer doubted, a tip back while a ghost held its place): over the whole take a
// finger takes the take's track its life supports, and no more ghosts; live is unchanged
// (nothing to look ahead to).
TEST(SolveTake, WholeTakeLabelsLeaveNoFingerWithoutItsMarkerInView) {
  const auto s = test::live_take(24, 120, Side::Right);
  SolveOptions opt;
  opt.tracker.side = Side::Right;
  const size_t quarter_second = 60;
  SolveOptions without = opt;
  without.fill_from_track_life = false;
  const auto before = solve(s, without);
  ASSERT_GT(before.longest_missing, 2 * quarter_second) << "the take no longer has its case";
  const auto now = solve(s, opt);
  // Measured: the longest such run 126 -> 0 frames, the longest wrong run 201 -> 75, labels right
  // 141,207 -> 141,346 (seed 5 was the case before the fingertips' contacts of 2026-12-22; seed 24
  // until the brief-hold rule of the ghost memory, 2026-12-23, after which the tracks alone kept
  // that tip out for 126 frames instead of 240; seed 34 until the anchor of a young marker, the
  // same day, after which 23 frames; seed 48 until the anchor's look, 2026-12-23, after which 30
  // frames and seed 24 again: a search of seeds 1-100 printed each).
  EXPECT_LE(now.longest_missing, quarter_second / 4);
  EXPECT_LT(now.longest_wrong, before.longest_wrong);
  EXPECT_GT(now.right, before.right + 100);
  EXPECT_EQ(now.observations, before.observations);
  EXPECT_LE(now.stray, before.stray);
  // Every marker a finger is given is one no other finger holds.
  for (const auto& f : now.out)
    for (int a = 0; a < 5; ++a)
      for (int b = a + 1; b < 5; ++b)
        if (f.marker_of_finger[a] >= 0) {
          ASSERT_NE(f.marker_of_finger[a], f.marker_of_finger[b]);
        }
  SolveOptions live = opt, live_without = without;
  live.online = live_without.online = true;
  const auto l = solve(s, live), lw = solve(s, live_without);
  EXPECT_EQ(l.right, lw.right);
}
