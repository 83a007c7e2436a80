#include <gtest/gtest.h>

#include <cstdio>
#include <limits>
#include <random>

#include "fingertrack/sim/capture.h"
#include "fingertrack/sim/kinematic_fit.h"
#include "fingertrack/sim/motion.h"

namespace ft::sim {
namespace {

// The hand's skin markers (with the mean flexion slide) and centres in pose q, all fingers.
void points_of(const HandParams& h, const Dof& q, std::array<Vec3, kJoints>& m, std::array<Vec3, kJoints>& c) {
  for (int f = 0; f < kFingers; ++f) {
    std::array<Vec3, kLevels> cf, mf;
    finger_points(h, q, f, cf, mf);
    for (int k = 0; k < kLevels; ++k) m[joint_index(f, k)] = mf[k], c[joint_index(f, k)] = cf[k];
  }
}

Motion motion_of(const HandParams& h, uint64_t seed) {
  MotionOptions mo;
  mo.seconds = 5;
  mo.rate = 60;
  mo.seed = seed;
  mo.grasp_share = 0.3;
  return generate_motion(h, mo);
}

TEST(KinematicFit, FingerPointsAreTheHandsForwardKinematicsAndSkinMarkers) {
  for (const Side side : {Side::Right, Side::Left}) {
    std::mt19937_64 rng(31);
    PopulationOptions po;
    po.side = side;
    const HandParams h = sample_hand(rng, po);
    const Motion m = motion_of(h, 5);
    for (size_t i = 0; i < m.q.size(); i += 37) {
      HandState s;
      forward_kinematics(h, m.q[i], s);
      std::array<double, kJoints> slide{};
      for (int j = 0; j < kJoints; ++j)
        if (const int d = flexion_dof(j); d >= 0) slide[j] = flexion_slide(m.q[i][d]);
      std::array<Vec3, kJoints> skin, fm, fc;
      skin_markers(h, s, slide, skin);
      points_of(h, m.q[i], fm, fc);
      for (int j = 0; j < kJoints; ++j) {
        EXPECT_LT((fm[j] - skin[j]).norm(), 1e-12) << joint_name(j);
        EXPECT_LT((fc[j] - s.joint[j]).norm(), 1e-12) << joint_name(j);
      }
    }
  }
}

// Given the hand's own points, the fit finds them again; given the tips and joints off by
// several millimetres, it brings the joints back onto the hand (closer to the truth than what
// it was given), both sides.
TEST(KinematicFit, BringsNoisyJointsBackOntoTheHand) {
  for (const Side side : {Side::Right, Side::Left}) {
    std::mt19937_64 rng(side == Side::Right ? 41 : 42);
    PopulationOptions po;
    po.side = side;
    const HandParams h = sample_hand(rng, po);
    const Motion m = motion_of(h, 9);
    std::normal_distribution<double> n(0, 0.003 / std::sqrt(3.0));  // 3 mm rms per joint
    KinematicFitOptions loose;
    loose.coupling_weight = 0.01;  // the solver alone: the coupling hardly pulls
    KinematicFit exact(h), exact_loose(h, loose), noisy(h);
    double loose_err = 0;
    double given = 0, fitted = 0, exact_err = 0, exact_mean = 0, centre_err = 0;
    size_t count = 0;
    for (const auto& q : m.q) {
      std::array<Vec3, kJoints> truth, centres, in, out_m, out_c;
      points_of(h, q, truth, centres);
      exact_loose.fit(truth, out_m, out_c);
      for (int j = 0; j < kJoints; ++j) loose_err = std::max(loose_err, (out_m[j] - truth[j]).norm());
      exact.fit(truth, out_m, out_c);
      for (int j = 0; j < kJoints; ++j) exact_err = std::max(exact_err, (out_m[j] - truth[j]).norm()), exact_mean += (out_m[j] - truth[j]).norm() / kJoints;
      for (int j = 0; j < kJoints; ++j) in[j] = truth[j] + (joint_level(j) == kTipLevel ? Vec3::Zero() : Vec3(n(rng), n(rng), n(rng)));
      noisy.fit(in, out_m, out_c);
      for (int j = 0; j < kJoints; ++j) {
        EXPECT_EQ(joint_level(j) == kTipLevel, (out_m[j] - in[j]).norm() == 0) << "the tips stay as measured: " << joint_name(j);
        if (joint_level(j) == kTipLevel) continue;
        given += (in[j] - truth[j]).norm();
        fitted += (out_m[j] - truth[j]).norm();
        centre_err += (out_c[j] - centres[j]).norm();
        ++count;
      }
    }
    exact_mean /= m.q.size();
    std::printf("%s hand: exact joints refitted %.3f mm off on average, at most %.2f mm (the coupling's pull; %.3f mm with it loose); noisy joints %.2f mm -> %.2f mm, centres %.2f mm\n",
                std::string(side_name(side)).c_str(), exact_mean * 1e3, exact_err * 1e3, loose_err * 1e3, given / count * 1e3, fitted / count * 1e3, centre_err / count * 1e3);
    EXPECT_LT(exact_mean, 0.0003);
    EXPECT_LT(exact_err, 0.006);
    EXPECT_LT(loose_err, 0.0002);
    EXPECT_LT(fitted, 0.5 * given);
    EXPECT_LT(centre_err / count, 0.0015);
  }
}

TEST(KinematicFit, ResetStartsAFreshFrameAndTheAnglesStayWithinTheLimits) {
  std::mt19937_64 rng(43);
  const HandParams h = sample_hand(rng);
  const Motion m = motion_of(h, 3);
  KinematicFit a(h), b(h);
  std::array<Vec3, kJoints> truth, centres, om, oc, om2, oc2;
  points_of(h, m.q.back(), truth, centres);
  for (const auto& q : m.q) {
    std::array<Vec3, kJoints> t, c;
    points_of(h, q, t, c);
    a.fit(t, om, oc);
  }
  a.reset();
  a.fit(truth, om, oc);
  b.fit(truth, om2, oc2);
  for (int j = 0; j < kJoints; ++j) EXPECT_EQ(om[j], om2[j]) << "after reset() a fit is that of a fresh one";
  // Joints far out of reach: the angles stay within the hand's limits.
  for (auto& p : truth) p *= 3;
  a.fit(truth, om, oc);
  const auto& lim = joint_limits();
  for (int i = 0; i < kDof; ++i) {
    EXPECT_GE(a.angles()[i], lim.lo[i] - 1e-12) << dof_name(i);
    EXPECT_LE(a.angles()[i], lim.hi[i] + 1e-12) << dof_name(i);
  }
}

// A joint the networks could not give (NaN) leaves its finger where the last frame had it, and
// the other fingers are fitted as ever.
TEST(KinematicFit, AMissingJointKeepsItsFingerAndNothingElse) {
  std::mt19937_64 rng(44);
  const HandParams h = sample_hand(rng);
  const Motion m = motion_of(h, 4);
  KinematicFit fit(h);
  std::array<Vec3, kJoints> t, c, om, oc;
  points_of(h, m.q[0], t, c);
  fit.fit(t, om, oc);
  const Dof before = fit.angles();
  points_of(h, m.q[30], t, c);
  t[joint_index(2, 1)] = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  fit.fit(t, om, oc);
  for (int k = 0; k < kDofPerFinger; ++k) EXPECT_EQ(fit.angles()[dof_index(2, k)], before[dof_index(2, k)]) << dof_name(dof_index(2, k));
  for (int j = 0; j < kJoints; ++j) {
    if (joint_finger(j) == 2 && joint_level(j) == kTipLevel) continue;  // the tip stays as given
    EXPECT_TRUE(finite(om[j]) && finite(oc[j])) << joint_name(j);
  }
  for (int j = 0; j < kJoints; ++j)
    if (joint_finger(j) != 2) {
      EXPECT_LT((om[j] - t[j]).norm(), 0.006) << joint_name(j);
    }
}

}  // namespace
}  // namespace ft::sim
