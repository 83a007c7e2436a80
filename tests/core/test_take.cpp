#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "fingertrack/core/alive_tracks.h"
#include "fingertrack/core/stream_time.h"
#include "fingertrack/core/take.h"

using namespace ft;

TEST(MarkerTrack, CountsVisibleFramesAndGaps) {
  MarkerTrack m{"Index_Tip", true, std::vector<Vec3>{nan_vec(), Vec3(0, 0, 0), nan_vec(), nan_vec(), Vec3(1, 0, 0), nan_vec(), Vec3(2, 0, 0), nan_vec()}};
  EXPECT_EQ(m.visible_frames(), 3u);
  EXPECT_EQ(m.gap_count(), 2u);  // leading and trailing occlusion are not gaps
}

TEST(Take, FindsMarkersByLabelAndChecksLengths) {
  Take t;
  t.frames = 2;
  t.markers.push_back({"Hand:Index_PIP", true, std::vector<Vec3>{Vec3::Zero(), Vec3::Zero()}});
  EXPECT_EQ(t.find_marker("index_pip"), 0u);
  EXPECT_EQ(t.find_marker("Other:Index_PIP"), 0u);
  EXPECT_FALSE(t.find_marker("Index_DIP"));
  EXPECT_NO_THROW(t.check_consistent());
  t.markers[0].p.resize(1);
  EXPECT_THROW(t.check_consistent(), std::logic_error);
}

// What an output made from a take starts as: its timing and meta, none of its contents.
TEST(Take, EmptyLikeKeepsTheTimingAndMetaOnly) {
  Take t;
  t.rate = 120;
  t.frames = 2;
  t.start_time = 3.5;
  t.meta["units"] = "mm";
  t.source = "in.c3d";
  t.format = "c3d";
  t.markers.push_back({"Index_Tip", true, std::vector<Vec3>{Vec3::Zero(), Vec3::Zero()}});
  t.rigid_bodies.resize(1);
  const Take e = t.empty_like();
  EXPECT_EQ(e.rate, 120);
  EXPECT_EQ(e.frames, 2u);
  EXPECT_EQ(e.start_time, 3.5);
  EXPECT_EQ(e.meta, t.meta);
  EXPECT_TRUE(e.markers.empty());
  EXPECT_TRUE(e.rigid_bodies.empty());
  EXPECT_TRUE(e.source.empty());
  EXPECT_TRUE(e.format.empty());
}

TEST(TrackPoints, StoresOnlyFromTheFirstToTheLastVisibleFrame) {
  TrackPoints p(1000);
  EXPECT_EQ(p.size(), 1000u);
  EXPECT_EQ(p.stored(), 0u);
  EXPECT_FALSE(finite(p[0]));
  EXPECT_FALSE(finite(p[999]));
  EXPECT_FALSE(finite(p[5000]));  // past the end reads as not seen, never out of bounds
  p.set(500, nan_vec());           // not seen outside the span: nothing stored
  EXPECT_EQ(p.stored(), 0u);
  p.set(400, Vec3(1, 2, 3));
  p.set(410, Vec3(4, 5, 6));
  EXPECT_EQ(p.stored(), 11u);
  EXPECT_EQ(p.first_stored(), 400u);
  EXPECT_EQ(p.end_stored(), 411u);
  EXPECT_EQ(p[400], Vec3(1, 2, 3));
  EXPECT_FALSE(finite(p[405]));  // the gap inside the span
  EXPECT_EQ(p[410], Vec3(4, 5, 6));
  p.set(398, Vec3(7, 8, 9));  // before the span: it grows to the front
  EXPECT_EQ(p.first_stored(), 398u);
  EXPECT_EQ(p[398], Vec3(7, 8, 9));
  EXPECT_FALSE(finite(p[399]));
  EXPECT_EQ(p[400], Vec3(1, 2, 3));
  EXPECT_THROW(p.set(1000, Vec3::Zero()), std::out_of_range);
  // Truncating keeps what lies before the new end.
  p.resize(405);
  EXPECT_EQ(p.size(), 405u);
  EXPECT_EQ(p.end_stored(), 405u);
  EXPECT_EQ(p[400], Vec3(1, 2, 3));
  p.resize(300);
  EXPECT_EQ(p.stored(), 0u);
  EXPECT_EQ(p.first_stored(), 300u);
}

TEST(TrackPoints, DenseVectorsRoundTripAndIterateOverEveryFrame) {
  const std::vector<Vec3> d{nan_vec(), nan_vec(), Vec3(1, 0, 0), nan_vec(), Vec3(2, 0, 0), nan_vec()};
  const TrackPoints p(d);
  EXPECT_EQ(p.size(), 6u);
  EXPECT_EQ(p.stored(), 3u);  // frames 2..4
  const auto back = p.dense();
  ASSERT_EQ(back.size(), d.size());
  size_t f = 0, n = 0;
  for (const Vec3& v : p) {
    EXPECT_EQ(finite(v), finite(d[f]));
    if (finite(v)) {
      EXPECT_EQ(v, d[f]);
      ++n;
    }
    EXPECT_EQ(finite(back[f]), finite(d[f]));
    ++f;
  }
  EXPECT_EQ(f, 6u);
  EXPECT_EQ(n, 2u);
  TrackPoints q;
  for (const auto& v : d) q.push_back(v);
  EXPECT_EQ(q.size(), 6u);
  EXPECT_EQ(q.stored(), 3u);
  EXPECT_EQ(q[4], Vec3(2, 0, 0));
}

// The tracks alive around a frame: those whose stored span holds it, in the file's order,
// the labelled ones left out unless listed, and a track never seen never alive.
TEST(AliveTracks, TheTracksWhoseSpanHoldsTheFrame) {
  Take t;
  t.frames = 10;
  auto track = [&](const char* name, bool labelled, size_t from, size_t to) {
    MarkerTrack m{name, labelled, TrackPoints(t.frames)};
    for (size_t f = from; f < to; ++f) m.p.set(f, Vec3(1, 0, 0));
    t.markers.push_back(std::move(m));
  };
  track("late", false, 5, 9);       // 0
  track("Index_Tip", true, 0, 10);  // 1: labelled
  track("early", false, 0, 3);      // 2
  track("never", false, 0, 0);      // 3: never seen
  track("middle", false, 2, 7);     // 4
  AliveTracks a(t);
  EXPECT_EQ(a.at(0), (std::vector<size_t>{2}));
  EXPECT_EQ(a.at(2), (std::vector<size_t>{2, 4}));
  EXPECT_EQ(a.at(3), (std::vector<size_t>{4}));
  EXPECT_EQ(a.at(6), (std::vector<size_t>{0, 4}));
  EXPECT_EQ(a.at(8), (std::vector<size_t>{0}));
  EXPECT_TRUE(a.at(9).empty());
  AliveTracks listed(t, {1, 4});
  EXPECT_EQ(listed.at(2), (std::vector<size_t>{1, 4}));
  EXPECT_EQ(listed.at(8), (std::vector<size_t>{1}));
}

// A capture system's trajectory jumps: two tracks that exchange their markers where the markers
// pass 12 mm apart, and a track taken over by a marker beside it (its own going on as a new
// track), are found at the frame they jumped, in the rigid body's frame (the body itself moving
// fast); a fast finger that only changes its speed, a track that reappears after a gap, and
// frames without the body are not.
namespace {
// A rigid body moving at 1 m/s and turning, over `frames` frames, tracked where `tracked` says.
template <class Tracked>
RigidBodyTrack moving_body(size_t frames, Tracked tracked) {
  RigidBodyTrack body;
  for (size_t f = 0; f < frames; ++f) {
    body.world_T_body.push_back({Quat(Eigen::AngleAxisd(0.05 * f, Vec3::UnitZ())), Vec3(0.01 * f, 0, 1)});
    body.valid.push_back(tracked(f));
  }
  return body;
}
}  // namespace

TEST(TrajectoryJumps, FoundWhereATrackTakesAnotherMarker) {
  Take t;
  t.frames = 100;
  t.rate = 100;
  const RigidBodyTrack body = moving_body(t.frames, [](size_t f) { return f < 80 || f > 85; });
  auto track = [&](const char* name, size_t from, size_t to, auto p_body) {
    MarkerTrack m{name, false, TrackPoints(t.frames)};
    for (size_t f = from; f < to; ++f) m.p.set(f, body.world_T_body[f] * p_body(f));
    t.markers.push_back(std::move(m));
  };
  // Markers a and b move side by side 12 mm apart, 3 mm a frame; their tracks exchange them
  // at frame 30.
  auto a_at = [](size_t f) { return Vec3(0.1 + 0.003 * double(f), 0.006, 0); };
  auto b_at = [](size_t f) { return Vec3(0.1 + 0.003 * double(f), -0.006, 0); };
  track("ab", 0, 60, [&](size_t f) { return f < 30 ? a_at(f) : b_at(f); });  // 0
  track("ba", 0, 60, [&](size_t f) { return f < 30 ? b_at(f) : a_at(f); });  // 1
  // A marker whose track is taken over at frame 50 by a marker appearing 10 mm from it; its
  // own marker goes on as a new track.
  auto c_at = [](size_t) { return Vec3(0, 0.1, 0); };
  track("c then d", 40, 70, [&](size_t f) { return f < 50 ? c_at(f) : Vec3(0.01, 0.1, 0); });  // 2
  track("c again", 50, 70, c_at);                                                               // 3
  // A fast finger (10 mm a frame) that stops at frame 20, another marker 30 mm beside it.
  track("fast", 0, 40, [](size_t f) { return Vec3(-0.1, 0.01 * std::min<double>(f, 20), 0.05); });         // 4
  track("beside", 0, 40, [](size_t f) { return Vec3(-0.1, 0.01 * std::min<double>(f, 20) + 0.03, 0.05); });  // 5
  // A track seen again 8 mm away after a one-frame gap, where another marker sits: no step to judge.
  track("gap", 0, 100, [](size_t f) { return Vec3(0, -0.1, f < 60 ? 0.0 : 0.008); });  // 6
  t.markers[6].p.set(59, nan_vec());
  track("gap's neighbour", 0, 100, [](size_t) { return Vec3(0, -0.1, 0.0); });  // 7
  // Two tracks exchanging their markers while the body is not tracked (frame 82).
  track("x", 70, 100, [](size_t f) { return Vec3(0.05, 0.05, f < 82 ? 0.0 : 0.02); });  // 8
  track("y", 70, 100, [](size_t f) { return Vec3(0.05, 0.05, f < 82 ? 0.02 : 0.0); });  // 9
  std::vector<size_t> all(t.markers.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = i;
  const auto j = trajectory_jumps(t, all, body);
  ASSERT_EQ(j.size(), all.size());
  const std::vector<size_t> none;
  EXPECT_EQ(j[0], (std::vector<size_t>{30}));
  EXPECT_EQ(j[1], (std::vector<size_t>{30}));
  EXPECT_EQ(j[2], (std::vector<size_t>{50}));
  for (size_t k = 3; k < all.size(); ++k) EXPECT_EQ(j[k], none) << t.markers[k].name;
  // Asked about the two exchanging tracks alone, the same; asked about one, no marker to jump to.
  EXPECT_EQ(trajectory_jumps(t, {1, 0}, body)[1], (std::vector<size_t>{30}));
  EXPECT_EQ(trajectory_jumps(t, {0}, body)[0], none);
}

// Across a gap (max_gap): two markers hidden together and carried on the other way round are a
// jump when they come back, at most max_gap frames later; a marker back far from where it was
// beside one that stayed put is not (the finger moved while unseen), nor an exchange after a
// longer gap, nor anything without max_gap.
namespace {
// A 100-Hz take of labelled tracks in a moving body's frame, each unseen in frames [from, to).
struct GapTake {
  Take t;
  RigidBodyTrack body;
  explicit GapTake(size_t frames) {
    t.frames = frames;
    t.rate = 100;
    body = moving_body(frames, [](size_t) { return true; });
  }
  template <class P>
  void track(const char* name, P p_body, size_t hide_from, size_t hide_to) {
    MarkerTrack m{name, true, TrackPoints(t.frames)};
    for (size_t f = 0; f < t.frames; ++f)
      if (f < hide_from || f >= hide_to) m.p.set(f, body.world_T_body[f] * p_body(f));
    t.markers.push_back(std::move(m));
  }
};
// p and q 12 mm apart, 1 mm a frame.
Vec3 p_at(size_t f) { return Vec3(0.1 + 0.001 * double(f), 0.006, 0); }
Vec3 q_at(size_t f) { return Vec3(0.1 + 0.001 * double(f), -0.006, 0); }
}  // namespace

TEST(TrajectoryJumps, AcrossAGapOnlyTwoMarkersGivenBackTheOtherWayRound) {
  GapTake g(100);
  const Take& t = g.t;
  const RigidBodyTrack& body = g.body;
  auto track = [&](const char* name, auto p_body, size_t hide_from, size_t hide_to) { g.track(name, p_body, hide_from, hide_to); };
  // p and q both unseen in frames 30-34, exchanged from 35 on.
  track("p", [&](size_t f) { return f < 35 ? p_at(f) : q_at(f); }, 30, 35);  // 0
  track("q", [&](size_t f) { return f < 35 ? q_at(f) : p_at(f); }, 30, 35);  // 1
  // r and s the same, but unseen for 20 frames (60-79).
  auto r_at = [](size_t) { return Vec3(0, 0.1, 0); };
  auto s_at = [](size_t) { return Vec3(0, 0.112, 0); };
  track("r", [&](size_t f) { return f < 80 ? r_at(f) : s_at(f); }, 60, 80);  // 2
  track("s", [&](size_t f) { return f < 80 ? s_at(f) : r_at(f); }, 60, 80);  // 3
  // u back 15 mm from where it was after 4 frames unseen; v stayed there, seen throughout.
  track("u", [](size_t f) { return Vec3(-0.1, 0, f < 50 ? 0.0 : 0.015); }, 46, 50);  // 4
  track("v", [](size_t) { return Vec3(-0.1, 0.002, 0.0); }, 0, 0);                   // 5
  const std::vector<size_t> all{0, 1, 2, 3, 4, 5}, none;
  const auto j = trajectory_jumps(t, all, body, 0.005, 10);
  EXPECT_EQ(j[0], (std::vector<size_t>{35}));
  EXPECT_EQ(j[1], (std::vector<size_t>{35}));
  for (size_t k = 2; k < all.size(); ++k) EXPECT_EQ(j[k], none) << t.markers[k].name;
  for (const auto& k : trajectory_jumps(t, all, body)) EXPECT_EQ(k, none);  // no max_gap: nothing across gaps
  EXPECT_EQ(trajectory_jumps(t, all, body, 0.005, 20)[2], (std::vector<size_t>{80}));  // a gap of 20 frames allowed
}

// Two markers hidden together and given back the other way round one after the other: the first
// onto the heading of the other, still hidden, then the other onto the first's: both are jumps,
// at the frames each came back (the same pair back together, as above, too). A marker back onto
// a hidden one's heading while that one comes back where it was heading is not; nor an exchange
// whose second comes back after max_gap.
TEST(TrajectoryJumps, AcrossAGapAlsoWhereTheTwoComeBackOneAfterTheOther) {
  GapTake g(120);
  const Take& t = g.t;
  const RigidBodyTrack& body = g.body;
  auto track = [&](const char* name, auto p_body, size_t hide_from, size_t hide_to) { g.track(name, p_body, hide_from, hide_to); };
  // p and q both unseen from frame 30; p's track back at 35 with q's marker, q's at 40 with p's.
  track("p", [&](size_t f) { return f < 35 ? p_at(f) : q_at(f); }, 30, 35);  // 0
  track("q", [&](size_t f) { return f < 40 ? q_at(f) : p_at(f); }, 30, 40);  // 1
  // r back at 65 onto s's heading (s hidden since 60), but s back at 68 where it was: no exchange.
  track("r", [](size_t f) { return Vec3(0, 0.1, f < 65 ? 0.0 : 0.012); }, 60, 65);  // 2
  track("s", [](size_t) { return Vec3(0, 0.1, 0.012); }, 60, 68);                   // 3
  // u and v exchanged, u back at 85, v only at 110 (after more than max_gap).
  track("u", [](size_t f) { return Vec3(-0.1, 0, f < 85 ? 0.0 : 0.012); }, 80, 85);   // 4
  track("v", [](size_t f) { return Vec3(-0.1, 0, f < 110 ? 0.012 : 0.0); }, 80, 110);  // 5
  const std::vector<size_t> all{0, 1, 2, 3, 4, 5}, none;
  const auto j = trajectory_jumps(t, all, body, 0.005, 15);
  EXPECT_EQ(j[0], (std::vector<size_t>{35}));
  EXPECT_EQ(j[1], (std::vector<size_t>{40}));
  for (size_t k = 2; k < all.size(); ++k) EXPECT_EQ(j[k], none) << t.markers[k].name;
  // With max_gap 40, u and v's exchange is within it.
  const auto longer = trajectory_jumps(t, all, body, 0.005, 40);
  EXPECT_EQ(longer[4], (std::vector<size_t>{85}));
  EXPECT_EQ(longer[5], (std::vector<size_t>{110}));
  for (const auto& k : trajectory_jumps(t, all, body)) EXPECT_EQ(k, none);
}

// A label carried on with a reflection beside its marker while the marker goes on as a new
// unlabelled track (an auto-labeller's takeover): found from the frame the label leaves its
// marker to the frame it comes back, or to where either is lost; a reflection that appears
// beside a marker whose label stays on it is not one, nor a label's step elsewhere while no new
// track continues it, nor anything where the body is not tracked.
TEST(LabelTakeovers, FoundWhereALabelLeavesItsMarkerForAMarkerBeside) {
  Take t;
  t.frames = 120;
  t.rate = 100;
  const RigidBodyTrack body = moving_body(t.frames, [](size_t f) { return f < 100 || f > 105; });
  auto track = [&](const char* name, bool labelled, auto seen, auto p_body) {
    MarkerTrack m{name, labelled, TrackPoints(t.frames)};
    for (size_t f = 0; f < t.frames; ++f)
      if (seen(f)) m.p.set(f, body.world_T_body[f] * p_body(f));
    t.markers.push_back(std::move(m));
  };
  auto always = [](size_t) { return true; };
  // a moves 2 mm a frame; a reflection 12 mm beside it in frames 30-39 takes its label, a going
  // on unlabelled meanwhile; the label comes back to a at frame 40.
  auto a_at = [](size_t f) { return Vec3(0.1 + 0.002 * double(f), 0, 0); };
  auto a_ghost = [&](size_t f) { return Vec3(a_at(f) + Vec3(0, 0.012, 0)); };
  auto in = [](size_t from, size_t to) { return [=](size_t f) { return f >= from && f < to; }; };
  track("a", true, always, [&](size_t f) { return f >= 30 && f < 40 ? a_ghost(f) : a_at(f); });  // 0
  track("a's marker meanwhile", false, in(30, 40), a_at);                                        // 1
  // b stays; a reflection 8 mm beside it takes its label in frames 50-59 and keeps its track
  // after the label comes back (the two exchanging back while both are seen).
  auto b_at = [](size_t) { return Vec3(0, 0.1, 0); };
  auto b_ghost = [](size_t) { return Vec3(0.008, 0.1, 0); };
  track("b", true, always, [&](size_t f) { return f >= 50 && f < 60 ? b_ghost(f) : b_at(f); });        // 2
  track("b's marker, then its reflection", false, in(50, 70), [&](size_t f) { return f < 60 ? b_at(f) : b_ghost(f); });  // 3
  // c's label taken at frame 20; c is hidden at frame 45: the takeover ends there.
  auto c_at = [](size_t) { return Vec3(0, -0.1, 0); };
  track("c", true, in(0, 80), [&](size_t f) { return f >= 20 && f < 45 ? Vec3(c_at(f) + Vec3(0, 0, 0.01)) : c_at(f); });  // 4
  track("c's marker meanwhile", false, in(20, 45), c_at);                                                               // 5
  // d keeps its label while a reflection appears 10 mm beside it: no takeover.
  auto d_at = [](size_t f) { return Vec3(-0.1, 0.001 * double(f), 0); };
  track("d", true, always, d_at);                                                                  // 6
  track("d's reflection", false, in(60, 70), [&](size_t f) { return Vec3(d_at(f) + Vec3(0.01, 0, 0)); });  // 7
  // e steps 10 mm at frame 70, no new track where it was heading (a stray 40 mm off appears).
  track("e", true, always, [](size_t f) { return Vec3(-0.1, -0.1, f < 70 ? 0.0 : 0.01); });   // 8
  track("stray", false, in(70, 80), [](size_t) { return Vec3(-0.1, -0.06, 0.0); });          // 9
  // g's label taken while the body is not tracked (frame 102): nothing is judged there.
  auto g_at = [](size_t) { return Vec3(0.05, 0.05, 0); };
  track("g", true, always, [&](size_t f) { return f >= 102 && f < 110 ? Vec3(g_at(f) + Vec3(0, 0, 0.02)) : g_at(f); });  // 10
  track("g's marker meanwhile", false, in(102, 110), g_at);                                                              // 11
  const std::vector<size_t> labelled{0, 2, 4, 6, 8, 10}, unlabelled{1, 3, 5, 7, 9, 11};
  const auto k = label_takeovers(t, labelled, unlabelled, body);
  ASSERT_EQ(k.size(), 3u);
  auto is = [](const TrackTakeover& x, size_t track, size_t other, size_t from, size_t to) {
    return x.track == track && x.other == other && x.from == from && x.to == to;
  };
  EXPECT_TRUE(is(k[0], 4, 5, 20, 45)) << k[0].track << " " << k[0].from << "-" << k[0].to;
  EXPECT_TRUE(is(k[1], 0, 1, 30, 40)) << k[1].track << " " << k[1].from << "-" << k[1].to;
  EXPECT_TRUE(is(k[2], 2, 3, 50, 60)) << k[2].track << " " << k[2].from << "-" << k[2].to;
  // Only the unlabelled tracks named may be what took over; none named, none found.
  EXPECT_TRUE(label_takeovers(t, labelled, {}, body).empty());
  EXPECT_EQ(label_takeovers(t, labelled, {3}, body).size(), 1u);
}

TEST(StreamTime, StepsAlongTheStreamAndNothingOverAJump) {
  EXPECT_NEAR(stream_step(10.0, 10.0 + 1.0 / 240), 1.0 / 240, 1e-12);
  EXPECT_NEAR(stream_step(10.0, 10.4), 0.4, 1e-12);  // a stall of 0.4 s still counts
  EXPECT_EQ(stream_step(10.0, 10.0 + kMaxStreamStep), 0.0);  // a pause
  EXPECT_EQ(stream_step(10.0, 3.0), 0.0);                    // a replay looping back
  EXPECT_EQ(stream_step(10.0, 10.0), 0.0);                   // the same frame again
  EXPECT_EQ(stream_step(std::numeric_limits<double>::quiet_NaN(), 1.0), 0.0);  // no frame before
  EXPECT_EQ(stream_step(1.0, std::numeric_limits<double>::infinity()), 0.0);
}
