// Ghosts and occlusions added to a recorded take (sim::perturb_take): as the simulator makes
// them, nothing else of the take changed.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "fingertrack/core/topology.h"
#include "fingertrack/sim/perturb.h"

using namespace ft;

namespace {
// 60 s at 240 Hz of five fingertips circling slowly and one rigid-body marker; the last `hidden`
// seconds of the thumb unseen.
Take tips_take(double hidden = 0) {
  Take t;
  t.rate = 240;
  t.frames = 240 * 60;
  t.source = "test.c3d";
  const char* names[] = {"Hand:Thumb_Tip", "Index_Tip", "middle_tip", "Ring_Tip", "little_tip"};
  for (int k = 0; k < 5; ++k) {
    MarkerTrack m{names[k], true, TrackPoints(t.frames)};
    for (size_t f = 0; f < t.frames; ++f) {
      if (k == 0 && f >= t.frames - static_cast<size_t>(hidden * t.rate)) continue;
      const double a = 0.5 * f / t.rate + k;
      m.p.set(f, Vec3(0.1 * k + 0.02 * std::cos(a), 0.02 * std::sin(a), 1.0));
    }
    t.markers.push_back(std::move(m));
  }
  MarkerTrack body{"Hand:Marker1", true, TrackPoints(t.frames)};
  for (size_t f = 0; f < t.frames; ++f) body.p.set(f, Vec3(0, 0, 0.9));
  t.markers.push_back(std::move(body));
  MarkerTrack stray{"Unlabeled:950", false, TrackPoints(t.frames)};
  stray.p.set(10, Vec3(1, 1, 1));
  t.markers.push_back(std::move(stray));
  return t;
}
bool same_track(const TrackPoints& a, const TrackPoints& b) {
  if (a.size() != b.size()) return false;
  for (size_t f = 0; f < a.size(); ++f) {
    const bool fa = finite(a[f]), fb = finite(b[f]);
    if (fa != fb || (fa && a[f] != b[f])) return false;
  }
  return true;
}
// The five tips perturbed with 3 ghosts a second and `seed`, without and with what `also` sets.
template <class Also>
std::pair<sim::PerturbResult, sim::PerturbResult> with_and_without(const Take& t, uint64_t seed, Also also) {
  sim::PerturbOptions o;
  o.ghosts = 3;
  o.seed = seed;
  auto plain = sim::perturb_take(t, {0, 1, 2, 3, 4}, o);
  also(o);
  return {std::move(plain), sim::perturb_take(t, {0, 1, 2, 3, 4}, o)};
}
}  // namespace

TEST(Perturb, FingertipMarkersAreFoundByName) {
  const Take t = tips_take();
  EXPECT_EQ(sim::fingertip_markers(t), (std::vector<size_t>{0, 1, 2, 3, 4}));
}

TEST(Perturb, GhostsNearTheMarkersAtTheRateAskedAndNothingElseChanged) {
  const Take in = tips_take();
  const Take copy = in;
  sim::PerturbOptions o;
  o.ghosts = 3;
  o.seed = 7;
  const auto r = sim::perturb_take(in, sim::fingertip_markers(in), o);
  for (size_t i = 0; i < in.markers.size(); ++i) EXPECT_TRUE(same_track(in.markers[i].p, copy.markers[i].p)) << "the input is not altered";
  ASSERT_EQ(r.take.markers.size(), in.markers.size() + r.ghosts);
  EXPECT_NEAR(static_cast<double>(r.ghosts), 180.0, 45.0) << "3 per second over 60 s";
  EXPECT_EQ(r.bursts, 0u);
  EXPECT_EQ(r.hidden_frames, 0u);
  for (size_t i = 0; i < in.markers.size(); ++i) {
    EXPECT_EQ(r.take.markers[i].name, in.markers[i].name);
    EXPECT_TRUE(same_track(r.take.markers[i].p, in.markers[i].p)) << in.markers[i].name << " unchanged without occlusion";
  }
  std::set<std::string> names;
  size_t frames = 0;
  double life = 0;
  for (size_t g = in.markers.size(); g < r.take.markers.size(); ++g) {
    const auto& m = r.take.markers[g];
    EXPECT_FALSE(m.labelled);
    EXPECT_TRUE(names.insert(m.name).second) << "one name per ghost";
    const int id = std::stoi(m.name.substr(m.name.rfind(':') + 1));
    EXPECT_GT(id, 950) << "after the take's own unlabelled IDs: " << m.name;
    const size_t seen = m.visible_frames();
    ASSERT_GE(seen, 1u);
    ASSERT_LE(seen, 480u) << "at most 2 s";
    frames += seen;
    life += seen / 240.0;
    for (size_t f = 0; f < r.take.frames; ++f) {
      if (!finite(m.p[f])) continue;
      double best = 1e9;
      for (int k = 0; k < 5; ++k) best = std::min(best, (m.p[f] - in.markers[static_cast<size_t>(k)].p[f]).norm());
      EXPECT_LE(best, 0.040 + 1e-9) << m.name << " frame " << f << ": near a fingertip";
    }
  }
  EXPECT_EQ(frames, r.ghost_frames);
  EXPECT_NEAR(life / static_cast<double>(r.ghosts), 0.06 * std::exp(0.9 * 0.9 / 2), 0.03) << "lognormal lives of median 0.06 s";
  const auto again = sim::perturb_take(in, sim::fingertip_markers(in), o);
  ASSERT_EQ(again.take.markers.size(), r.take.markers.size()) << "the same seed, the same ghosts";
  for (size_t i = 0; i < r.take.markers.size(); ++i) EXPECT_TRUE(same_track(again.take.markers[i].p, r.take.markers[i].p));
  o.seed = 8;
  const auto other = sim::perturb_take(in, sim::fingertip_markers(in), o);
  EXPECT_FALSE(other.take.markers.size() == r.take.markers.size() && same_track(other.take.markers.back().p, r.take.markers.back().p));
}

TEST(Perturb, AGhostReflectsOnlyAMarkerThatIsSeen) {
  const Take in = tips_take(30);  // the thumb unseen in the last 30 s
  sim::PerturbOptions o;
  o.ghosts = 20;
  const auto r = sim::perturb_take(in, {0}, o);  // near the thumb only
  ASSERT_GT(r.ghosts, 300u);
  for (size_t g = in.markers.size(); g < r.take.markers.size(); ++g)
    for (size_t f = 0; f < r.take.frames; ++f)
      if (finite(r.take.markers[g].p[f])) {
        ASSERT_TRUE(finite(in.markers[0].p[f])) << "a ghost at frame " << f << " with its marker unseen";
      }
}

TEST(Perturb, OcclusionBurstsHideOnlyTheMarkersPerturbed) {
  const Take in = tips_take(10);
  sim::PerturbOptions o;
  o.occlusion = 1;
  const auto r = sim::perturb_take(in, {1, 2, 3}, o);
  EXPECT_EQ(r.ghosts, 0u);
  EXPECT_NEAR(static_cast<double>(r.bursts), 180.0, 45.0) << "1 per marker per second";
  size_t hidden = 0;
  for (size_t i = 0; i < in.markers.size(); ++i) {
    const auto& a = in.markers[i].p;
    const auto& b = r.take.markers[i].p;
    for (size_t f = 0; f < in.frames; ++f) {
      if (finite(b[f])) {
        ASSERT_TRUE(a[f] == b[f]) << in.markers[i].name << " frame " << f << ": a seen position is never moved";
      } else if (finite(a[f])) {
        ++hidden;
        ASSERT_TRUE(i >= 1 && i <= 3) << in.markers[i].name << " hidden but not perturbed";
      }
    }
  }
  EXPECT_EQ(hidden, r.hidden_frames);
  // Bursts of median 0.04 s (mean 0.055 s): about 5 % of each marker's frames.
  const double share = static_cast<double>(hidden) / (3.0 * static_cast<double>(in.frames));
  EXPECT_GT(share, 0.02);
  EXPECT_LT(share, 0.10);
}

TEST(Perturb, BadInputIsRefusedWithTheTake) {
  const Take in = tips_take();
  try {
    sim::perturb_take(in, {42}, sim::PerturbOptions{});
    FAIL() << "an index out of range";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("test.c3d"), std::string::npos) << e.what();
  }
  sim::PerturbOptions o;
  o.ghosts = -1;
  EXPECT_THROW(sim::perturb_take(in, {0}, o), std::invalid_argument);
}

// A capture system's swaps (sim::swap_at_close_approaches): where two markers pass closer than
// asked (a local minimum of their distance), their tracks exchange what follows, at most once a
// second per pair; nothing is lost or moved, markers not asked about stay as they are.
TEST(Perturb, TracksSwapWhereTheirMarkersPassClose) {
  Take t;
  t.rate = 100;
  t.frames = 600;
  t.source = "swaps.c3d";
  // a and b 10 mm apart at frames 100, 150 and 400 (their distance a sum of dips), 40 mm
  // otherwise; c passes a at 10 mm at frame 300 but is not asked about; b hidden at 500.
  auto gap = [](double f) {
    double g = 0.04;
    for (double at : {100.0, 150.0, 400.0}) g -= 0.03 * std::exp(-0.5 * (f - at) * (f - at) / 25.0);
    return g;
  };
  MarkerTrack a{"a", true, TrackPoints(t.frames)}, b{"b", true, TrackPoints(t.frames)}, c{"c", true, TrackPoints(t.frames)};
  for (size_t f = 0; f < t.frames; ++f) {
    a.p.set(f, Vec3(0.001 * f, 0, 0));
    if (f != 500) b.p.set(f, Vec3(0.001 * f, gap(f), 0));
    c.p.set(f, Vec3(0.001 * f, 0.05 - 0.04 * std::exp(-0.5 * (f - 300.0) * (f - 300.0) / 25.0), 0));
  }
  t.markers = {a, b, c};
  const Take recorded = t;
  const auto ev = sim::swap_at_close_approaches(t, {1, 0}, 0.015);
  ASSERT_EQ(ev.size(), 2u);  // frame 150 is within a second of 100
  EXPECT_EQ(ev[0].frame, 100u);
  EXPECT_EQ(ev[1].frame, 400u);
  EXPECT_NEAR(ev[0].distance, 0.01, 1e-6);
  EXPECT_EQ(std::min(ev[0].a, ev[0].b), 0u);
  EXPECT_EQ(std::max(ev[0].a, ev[0].b), 1u);
  for (size_t f = 0; f < t.frames; ++f) {
    const bool swapped = f >= 100 && f < 400;
    const TrackPoints& ra = recorded.markers[swapped ? 1 : 0].p;
    const TrackPoints& rb = recorded.markers[swapped ? 0 : 1].p;
    EXPECT_TRUE(t.markers[0].p[f] == ra[f] || (!finite(t.markers[0].p[f]) && !finite(ra[f]))) << f;
    EXPECT_TRUE(t.markers[1].p[f] == rb[f] || (!finite(t.markers[1].p[f]) && !finite(rb[f]))) << f;
    EXPECT_TRUE(t.markers[2].p[f] == recorded.markers[2].p[f]) << f;
  }
  EXPECT_EQ(t.markers[0].visible_frames() + t.markers[1].visible_frames(), 2 * t.frames - 1);
  // hidden: both unseen for that many frames around each swap, the rest as without.
  Take h = recorded;
  ASSERT_EQ(sim::swap_at_close_approaches(h, {0, 1}, 0.015, 6).size(), 2u);
  for (size_t f = 0; f < t.frames; ++f) {
    const bool around = (f >= 97 && f < 103) || (f >= 397 && f < 403);
    for (size_t k : {0, 1}) {
      if (around) EXPECT_FALSE(finite(h.markers[k].p[f])) << f;
      else EXPECT_TRUE(h.markers[k].p[f] == t.markers[k].p[f] || (!finite(h.markers[k].p[f]) && !finite(t.markers[k].p[f]))) << f;
    }
  }
  // stagger: the second marker of each swap (here b, marker 1) unseen that much longer, the
  // first back as before; the rest as with hidden alone.
  Take st = recorded;
  ASSERT_EQ(sim::swap_at_close_approaches(st, {0, 1}, 0.015, 6, 4).size(), 2u);
  for (size_t f = 0; f < t.frames; ++f) {
    const bool later = (f >= 103 && f < 107) || (f >= 403 && f < 407);
    if (!later) {
      for (size_t k : {0, 1}) EXPECT_TRUE(st.markers[k].p[f] == h.markers[k].p[f] || (!finite(st.markers[k].p[f]) && !finite(h.markers[k].p[f]))) << f;
      continue;
    }
    EXPECT_EQ(int(finite(st.markers[0].p[f])) + int(finite(st.markers[1].p[f])), 1) << f;
    for (size_t k : {0, 1})
      if (finite(st.markers[k].p[f])) {
        EXPECT_TRUE(st.markers[k].p[f] == recorded.markers[0].p[f]) << f;
      }
  }
  // Nothing closer than asked: no swap; a marker out of range is refused naming the take.
  Take again = recorded;
  EXPECT_TRUE(sim::swap_at_close_approaches(again, {0, 1}, 0.009).empty());
  try {
    sim::swap_at_close_approaches(again, {0, 7}, 0.015);
    FAIL() << "an index out of range";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("swaps.c3d"), std::string::npos) << e.what();
  }
}

// perturb's swaps come last: the same as swapping the markers of the take perturbed without
// them (the ghosts follow their markers, not the tracks that carry them), labels included.
TEST(Perturb, SwapsComeAfterTheGhostsAndCarryTheLabels) {
  Take t = tips_take();
  // The index tip dips to 8 mm from the thumb's at frame 1,000.
  for (size_t f = 900; f < 1100; ++f) {
    const double d = 0.1 - 0.092 * std::exp(-0.5 * (f - 1000.0) * (f - 1000.0) / 400.0);
    t.markers[1].p.set(f, t.markers[0].p[f] + Vec3(d, 0, 0));
  }
  const auto [plain, r] = with_and_without(t, 4, [](sim::PerturbOptions& o) { o.swap_within = 0.01; });
  ASSERT_EQ(r.swaps.size(), 1u);
  EXPECT_EQ(r.swaps[0].frame, 1000u);
  Take expected = plain.take;
  const auto ev = sim::swap_at_close_approaches(expected, {0, 1, 2, 3, 4}, 0.01);
  ASSERT_EQ(ev.size(), 1u);
  ASSERT_EQ(r.take.markers.size(), expected.markers.size());
  for (size_t i = 0; i < expected.markers.size(); ++i) {
    EXPECT_EQ(r.take.markers[i].name, expected.markers[i].name);
    EXPECT_TRUE(same_track(r.take.markers[i].p, expected.markers[i].p)) << i;
  }
  // From the swap on, the thumb's label is on the index's marker.
  EXPECT_TRUE(r.take.markers[0].p[1500] == plain.take.markers[1].p[1500]);
  EXPECT_TRUE(r.take.markers[0].p[500] == plain.take.markers[0].p[500]);
  EXPECT_TRUE(plain.swaps.empty());
}

// Takeovers: with takeover 1 every ghost of a labelled marker carries that marker's label while
// it is seen, the marker going on on the ghost's track; everything else as without them.
TEST(Perturb, AGhostTakesItsMarkersLabelWhenAsked) {
  const Take t = tips_take();
  const auto [plain, r] = with_and_without(t, 9, [](sim::PerturbOptions& o) { o.takeover = 1; });
  ASSERT_GT(plain.ghosts, 10u);
  EXPECT_EQ(r.ghosts, plain.ghosts);
  // Every perturbed marker here is labelled; a ghost beside one that already took its label does not.
  EXPECT_GT(r.takeovers, plain.ghosts * 8 / 10);
  EXPECT_LE(r.takeovers, plain.ghosts);
  EXPECT_EQ(plain.takeovers, 0u);
  ASSERT_EQ(r.take.markers.size(), plain.take.markers.size());
  size_t taken = 0, ghosts_taking = 0;
  for (size_t g = t.markers.size(); g < r.take.markers.size(); ++g) {
    bool took = false;
    for (size_t f = 0; f < t.frames; ++f) {
      if (!finite(plain.take.markers[g].p[f])) continue;
      if (r.take.markers[g].p[f] == plain.take.markers[g].p[f]) continue;  // a ghost that took no label
      // The ghost's track now holds some marker's recorded point, and that marker's label the ghost.
      size_t owner = 0;
      while (owner < 5 && !(r.take.markers[g].p[f] == plain.take.markers[owner].p[f])) ++owner;
      ASSERT_LT(owner, 5u) << g << " " << f;
      EXPECT_TRUE(r.take.markers[owner].p[f] == plain.take.markers[g].p[f]) << g << " " << f;
      ++taken, took = true;
    }
    ghosts_taking += took;
  }
  EXPECT_EQ(ghosts_taking, r.takeovers);
  EXPECT_GT(taken, 0u);
  // Nothing else changed: the markers' points where no ghost took them.
  for (size_t i = 0; i < 5; ++i)
    for (size_t f = 0; f < t.frames; f += 7)
      if (finite(r.take.markers[i].p[f]) && !(r.take.markers[i].p[f] == plain.take.markers[i].p[f])) {
        bool ghost_there = false;
        for (size_t g = t.markers.size(); g < r.take.markers.size(); ++g) ghost_there |= r.take.markers[i].p[f] == plain.take.markers[g].p[f];
        EXPECT_TRUE(ghost_there) << i << " " << f;
      }
  sim::PerturbOptions o;
  o.takeover = 1.5;
  try {
    sim::perturb_take(t, {0}, o);
    FAIL() << "a takeover share above 1";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("takeover share within 0-1"), std::string::npos) << e.what();
  }
}

// Two markers closer than merge_within are one blob to the cameras: the midpoint, a track of
// its own per stretch, both markers unseen while they are that close; markers not perturbed are
// never merged; the bursts are those of the same seed without merges.
TEST(Perturb, MarkersThatPassCloseAreSeenAsOne) {
  Take t;
  t.rate = 100;
  t.frames = 300;
  t.source = "merge.c3d";
  // Index and middle 30 mm apart but 10 mm in frames 100-139 and 200-219; ring always 12 mm
  // from the little finger, which is not perturbed.
  const char* names[] = {"Index_Tip", "Middle_Tip", "Ring_Tip", "Pinky_Tip"};
  for (int k = 0; k < 4; ++k) t.markers.push_back({names[k], true, TrackPoints(t.frames)});
  auto close = [](size_t f) { return (f >= 100 && f < 140) || (f >= 200 && f < 220); };
  for (size_t f = 0; f < t.frames; ++f) {
    const double x = 0.001 * f;
    t.markers[0].p.set(f, Vec3(x, 0, 0));
    t.markers[1].p.set(f, Vec3(x, close(f) ? 0.01 : 0.03, 0));
    t.markers[2].p.set(f, Vec3(x, 0.1, 0));
    t.markers[3].p.set(f, Vec3(x, 0.112, 0));
  }
  sim::PerturbOptions o;
  o.merge_within = 0.015;
  o.occlusion = 0.5;
  o.seed = 3;
  const std::vector<size_t> near{0, 1, 2};
  const auto r = sim::perturb_take(t, near, o);
  sim::PerturbOptions plain = o;
  plain.merge_within = 0;
  const auto p = sim::perturb_take(t, near, plain);
  EXPECT_EQ(r.bursts, p.bursts);
  ASSERT_EQ(r.take.markers.size(), 4 + r.merges);  // one track per merged stretch
  EXPECT_GE(r.merges, 2u);                         // a burst may split a stretch in two
  size_t merged = 0;
  for (size_t f = 0; f < t.frames; ++f) {
    const bool both_seen = finite(p.take.markers[0].p[f]) && finite(p.take.markers[1].p[f]);
    size_t blobs = 0;
    for (size_t i = 4; i < r.take.markers.size(); ++i)
      if (const Vec3& q = r.take.markers[i].p[f]; finite(q)) {
        ++blobs;
        EXPECT_NEAR((q - Vec3(0.001 * f, 0.005, 0)).norm(), 0, 1e-12) << f;  // the midpoint
        EXPECT_FALSE(r.take.markers[i].labelled);
      }
    if (close(f) && both_seen) {
      ++merged;
      EXPECT_EQ(blobs, 1u) << f;
      EXPECT_FALSE(finite(r.take.markers[0].p[f]) || finite(r.take.markers[1].p[f])) << f;  // neither seen
    } else {
      // Elsewhere as without merges.
      EXPECT_EQ(blobs, 0u) << f;
      for (int k = 0; k < 2; ++k)
        EXPECT_TRUE(r.take.markers[k].p[f] == p.take.markers[k].p[f] || (!finite(r.take.markers[k].p[f]) && !finite(p.take.markers[k].p[f]))) << f;
    }
    EXPECT_TRUE(r.take.markers[3].p[f] == t.markers[3].p[f]) << f;  // not perturbed: never merged
  }
  EXPECT_EQ(r.merged_frames, merged);
  EXPECT_GT(merged, 40u);
  o.merge_within = -1;
  EXPECT_THROW(sim::perturb_take(t, near, o), std::invalid_argument);
}
