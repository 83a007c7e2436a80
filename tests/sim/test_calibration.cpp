#include <gtest/gtest.h>

#include <cstdio>

#include "fingertrack/sim/calibration.h"
#include "fingertrack/sim/capture.h"

using namespace ft;

namespace {
// A few seconds of a flat, open hand as live5 records it, and the tips per frame in the body frame.
struct FlatTake {
  sim::Synth s;
  std::vector<std::array<Vec3, 5>> tips_body;
};
FlatTake flat_take(uint64_t seed, double mount_m, double mount_rad, Side side, double marker_diameter = 0.004) {
  sim::SynthOptions o;
  o.motion.seconds = 3;
  o.motion.seed = seed;
  o.motion.hold_pose = "flat";
  o.capture.layout = Layout::Live5;
  o.capture.ghosts = 0;
  o.capture.occlusion = 0;
  o.capture.seed = seed;
  o.population.mount_offset = mount_m;
  o.population.mount_rotation = mount_rad;
  o.population.side = side;
  o.population.marker_diameter = marker_diameter;
  FlatTake f{sim::synthesize(o), {}};
  const auto& t = f.s.capture.take;
  const auto& b = t.rigid_bodies.at(0);
  for (size_t fr = 0; fr < t.frames; ++fr) {
    if (!b.valid[fr]) continue;
    std::vector<Vec3> p;
    for (const auto& m : t.markers)
      if (!m.labelled && finite(m.p[fr])) p.push_back(b.world_T_body[fr].inverse() * m.p[fr]);
    if (p.size() == 5) f.tips_body.push_back({p[0], p[1], p[2], p[3], p[4]});
  }
  return f;
}
double angle_deg(const Quat& a, const Quat& b) { return Eigen::AngleAxisd(a.inverse() * b).angle() * 180 / M_PI; }
}  // namespace

TEST(Calibration, FlatHandGivesTheMountingAndTheSide) {
  // Hands of the whole population, both sides, the rigid body placed 10 mm / 6 degrees (sd) off.
  double worst_t = 0, worst_r = 0, sum_t = 0, sum_before = 0;
  int n = 0;
  for (uint64_t seed = 1; seed <= 12; ++seed) {
    const Side side = seed % 2 ? Side::Left : Side::Right;
    const FlatTake f = flat_take(seed, 0.010, 0.10, side);
    ASSERT_GT(f.tips_body.size(), 100u);
    const auto c = sim::calibrate_flat_hand(f.tips_body);
    const Pose& truth = f.s.hand.hand_T_body;
    const double et = (c.hand_T_body.t - truth.t).norm(), er = angle_deg(c.hand_T_body.q, truth.q);
    EXPECT_EQ(c.side, side) << seed;
    EXPECT_LT(c.fit_rms, sim::kFlatHandMaxFitRms) << seed << ": calibrate would refuse this flat hand";
    const Vec3 d = (c.hand_T_body.t - truth.t) * 1000;
    std::printf("seed %2d %s %.1f cm (fit %.1f): mount %.1f mm off, estimate %.1f mm (%.1f %.1f %.1f) / %.1f deg from it (mount %.1f deg); fit rms %.1f mm\n", int(seed),
                side == Side::Left ? "left " : "right", f.s.hand.hand_length * 100, c.hand_length * 100, truth.t.norm() * 1000, et * 1000, d.x(), d.y(), d.z(), er, angle_deg(truth.q, Quat::Identity()), c.fit_rms * 1000);
    worst_t = std::max(worst_t, et), worst_r = std::max(worst_r, er);
    sum_t += et, sum_before += truth.t.norm(), ++n;
  }
  std::printf("mean translation error %.1f mm (uncalibrated: %.1f mm), worst %.1f mm, worst rotation %.1f deg\n", sum_t / n * 1000,
              sum_before / n * 1000, worst_t * 1000, worst_r);
  // Measured: 9.1 mm mean against 15.6 mm left uncorrected, worst 14.4 mm; rotation within 5.5
  // degrees (a fit of the tips' plane and mean direction alone was 11-18 degrees off).
  EXPECT_LT(sum_t / n, 0.7 * sum_before / n);
  EXPECT_LT(worst_r, 8.0);
}

// A lab's 12 mm markers (a glove's): the markers sit 4 mm farther off the nails than the 4 mm ones
// the nominal hand has, and a frame fitted for those sits off by about that; told their size,
// calibrate fits the hand they are on. Eight hands of the population, both sides, the rigid body
// 6 mm / 8 degrees (sd) off.
TEST(Calibration, TheMarkersDiameterGivenPutsTheFrameWhereTheHandIs) {
  double told = 0, not_told = 0;
  for (uint64_t seed = 1; seed <= 8; ++seed) {
    const FlatTake f = flat_take(seed, 0.006, 0.14, seed % 2 ? Side::Left : Side::Right, 0.012);
    const Pose& truth = f.s.hand.hand_T_body;
    const auto a = sim::calibrate_flat_hand(f.tips_body, std::nullopt, 0.006);
    const auto b = sim::calibrate_flat_hand(f.tips_body);
    told += (a.hand_T_body.t - truth.t).norm(), not_told += (b.hand_T_body.t - truth.t).norm();
    std::printf("seed %d: told 12 mm %.1f mm off, not told (4 mm) %.1f mm off\n", int(seed), (a.hand_T_body.t - truth.t).norm() * 1000,
                (b.hand_T_body.t - truth.t).norm() * 1000);
  }
  std::printf("mean: told %.1f mm, not told %.1f mm\n", told / 8 * 1000, not_told / 8 * 1000);
  // Measured: 9.6 mm told against 10.9 mm not told (7 of the 8 hands nearer), within the
  // calibration's own error on the population (9.1 mm with 4 mm markers, above).
  EXPECT_LT(told, not_told);
  EXPECT_THROW(sim::calibrate_flat_hand(flat_take(1, 0, 0, Side::Right).tips_body, std::nullopt, 0.0), std::invalid_argument);
}

TEST(Calibration, AHandThatIsNotFlatFitsNoFlatHand) {
  // What calibrate refuses: takes of ordinary motion and of grasps, whose "calibration" would
  // turn the hand frame by tens of degrees.
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    sim::SynthOptions o;
    o.motion.seconds = 10;
    o.motion.rate = 60;
    o.motion.seed = seed;
    o.motion.grasp_share = seed > 2 ? 1.0 : 0.0;
    o.capture.layout = Layout::Live5;
    o.capture.ghosts = 0;  // five markers are the five tips
    const auto s = sim::synthesize(o);
    const auto& b = s.capture.take.rigid_bodies.at(0);
    std::vector<std::array<Vec3, 5>> tips;
    for (size_t fr = 0; fr < s.capture.take.frames; ++fr) {
      if (!b.valid[fr]) continue;
      std::vector<Vec3> p;
      for (const auto& m : s.capture.take.markers)
        if (!m.labelled && finite(m.p[fr])) p.push_back(b.world_T_body[fr].inverse() * m.p[fr]);
      if (p.size() == 5) tips.push_back({p[0], p[1], p[2], p[3], p[4]});
    }
    ASSERT_GT(tips.size(), 100u);
    const auto c = sim::calibrate_flat_hand(tips);
    EXPECT_GT(c.fit_rms, sim::kFlatHandMaxFitRms) << seed << (seed > 2 ? " (grasps)" : " (ordinary motion)");
  }
}
