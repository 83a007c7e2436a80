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
      if (finite(r.take.markers[g].p[f])) ASSERT_TRUE(finite(in.markers[0].p[f])) << "a ghost at frame " << f << " with its marker unseen";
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
