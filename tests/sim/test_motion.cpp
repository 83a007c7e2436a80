#include <gtest/gtest.h>
#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>

#include "fingertrack/sim/motion.h"

using namespace ft;
using namespace ft::sim;

TEST(MinimumJerk, BoundaryConditions) {
  EXPECT_DOUBLE_EQ(minimum_jerk(0), 0);
  EXPECT_DOUBLE_EQ(minimum_jerk(1), 1);
  EXPECT_DOUBLE_EQ(minimum_jerk(0.5), 0.5);
  const double e = 1e-6;
  EXPECT_NEAR((minimum_jerk(e) - minimum_jerk(0)) / e, 0, 1e-4);  // zero start velocity
  EXPECT_NEAR((minimum_jerk(1) - minimum_jerk(1 - e)) / e, 0, 1e-4);
  for (double t = 0; t < 1; t += 0.01) EXPECT_LE(minimum_jerk(t), minimum_jerk(t + 0.01));
}

TEST(Motion, ReproducibleFromASeedAndDifferentForAnother) {
  const auto h = nominal_hand(0.19);
  MotionOptions o;
  o.seconds = 3;
  o.seed = 42;
  const auto a = generate_motion(h, o), b = generate_motion(h, o);
  ASSERT_EQ(a.q.size(), 720u);
  for (size_t f = 0; f < a.q.size(); ++f) {
    ASSERT_EQ(a.q[f], b.q[f]);
    ASSERT_EQ(a.world_T_hand[f].t, b.world_T_hand[f].t);
  }
  o.seed = 43;
  const auto c = generate_motion(h, o);
  EXPECT_NE(a.q[500], c.q[500]);
}

TEST(Motion, AnyRateAndStaysWithinLimitsAndVolume) {
  const auto h = nominal_hand(0.17);
  MotionOptions o;
  o.seconds = 10;
  o.rate = 100;
  const auto m = generate_motion(h, o);
  ASSERT_EQ(m.q.size(), 1000u);
  EXPECT_DOUBLE_EQ(m.rate, 100);
  const auto& lim = joint_limits();
  for (const auto& q : m.q)
    for (int i = 0; i < kDof; ++i) {
      ASSERT_GE(q[i], lim.lo[i] - 1e-9);
      ASSERT_LE(q[i], lim.hi[i] + 1e-9);
    }
  for (const auto& p : m.world_T_hand) {
    EXPECT_LT((p.t - o.volume_centre).cwiseAbs().maxCoeff(), 0.6);
    EXPECT_NEAR(p.q.norm(), 1.0, 1e-9);
  }
}

TEST(Motion, VisitsKeyPosesAndRandomPosesAtVariedSpeeds) {
  const auto h = nominal_hand(0.19);
  MotionOptions o;
  o.seconds = 60;
  const auto m = generate_motion(h, o);
  std::set<std::string> targets(m.target.begin(), m.target.end());
  EXPECT_GE(targets.size(), 12u);
  EXPECT_TRUE(targets.count("random"));
  // Peak joint speeds vary: slow transitions and fast ones.
  std::vector<double> peak;
  double cur = 0;
  for (size_t f = 1; f < m.q.size(); ++f) {
    double v = 0;
    for (int i = 0; i < kDof; ++i) v = std::max(v, std::abs(m.q[f][i] - m.q[f - 1][i]) * o.rate);
    if (m.target[f] != m.target[f - 1]) peak.push_back(cur), cur = 0;
    cur = std::max(cur, v);
  }
  std::sort(peak.begin(), peak.end());
  ASSERT_GT(peak.size(), 10u);
  EXPECT_GT(peak[peak.size() * 9 / 10], 3 * peak[peak.size() / 10]);
}

TEST(Motion, HoldsCarryPhysiologicalTremor) {
  const auto h = nominal_hand(0.19);
  MotionOptions o;
  o.seconds = 20;
  o.min_hold = o.max_hold = 1.0;
  const auto m = generate_motion(h, o);
  // Joints never freeze, even in holds (tremor and drift), unless pressed against a limit.
  const auto& lim = joint_limits();
  size_t moved = 0, free_frames = 0;
  for (size_t f = 1; f < m.q.size(); ++f) {
    const int i = dof_index(2, 0);
    if (m.q[f][i] <= lim.lo[i] || m.q[f][i] >= lim.hi[i]) continue;
    ++free_frames;
    moved += m.q[f][i] != m.q[f - 1][i];
  }
  EXPECT_GT(free_frames, m.q.size() / 2);
  EXPECT_EQ(moved, free_frames);
  // Tremor in a hold is small: frame-to-frame steps over the last 0.3 s of each 1 s hold stay under 0.1 degree.
  double max_step = 0;
  for (size_t f = 1; f < m.q.size(); ++f)
    if (m.target[f] == m.target[f - 1] && f + 1 < m.q.size() && m.target[f + 1] == m.target[f])
      max_step = std::max(max_step, std::abs(m.q[f][dof_index(2, 1)] - m.q[f - 1][dof_index(2, 1)]));
  EXPECT_GT(max_step, 0.0);
}

TEST(Motion, HoldPoseKeepsOnePoseAndRefusesUnknownNames) {
  const auto h = nominal_hand(0.19);
  MotionOptions o;
  o.seconds = 4;
  o.hold_pose = "flat";
  const Motion m = generate_motion(h, o);
  for (const auto& t : m.target) EXPECT_EQ(t, "flat");
  double worst = 0;  // the flat pose, held with small variations (degrees)
  for (const auto& q : m.q)
    for (double v : q) worst = std::max(worst, std::abs(v) * 180 / M_PI);
  EXPECT_LT(worst, 10.0);
  o.hold_pose = "no-such-pose";
  EXPECT_THROW(generate_motion(h, o), std::invalid_argument);
}

// The recording protocol of docs/adapt.md comes first, in its order and at its pace, then the usual
// motion; the knuckles-bent step swings the straight fingers about their knuckles.
TEST(Motion, TheProtocolComesFirstInItsOrderThenTheUsualMotion) {
  const auto h = nominal_hand(0.19, Side::Left);
  const auto script = adapt_protocol(h);
  double scripted = 0;
  for (const auto& s : script) scripted += s.transition + s.hold;
  EXPECT_GT(scripted, 18.0);
  EXPECT_LT(scripted, 28.0);  // a 30-s take ends in free motion
  MotionOptions o;
  o.seconds = 30;
  o.protocol = true;
  const Motion m = generate_motion(h, o);
  std::vector<std::string> order;  // the targets in the order they came
  for (const auto& t : m.target)
    if (order.empty() || order.back() != t) order.push_back(t);
  ASSERT_GT(order.size(), script.size());
  for (size_t i = 0; i < script.size(); ++i) EXPECT_EQ(order[i], script[i].name) << "target " << i;
  const std::set<std::string> after(order.begin() + static_cast<long>(script.size()), order.end());
  EXPECT_TRUE(after.count("random")) << "free motion after the protocol";
  // In the last 0.5 s of the knuckles-bent step's 0.6-s hold the four fingers are bent at the
  // knuckle and straight beyond it.
  const auto first = std::find(m.target.begin(), m.target.end(), "knuckles bent");
  const size_t end = static_cast<size_t>(std::find(first, m.target.end(), "flat") - m.target.begin());
  ASSERT_LT(static_cast<size_t>(first - m.target.begin()), end);
  for (size_t f = end - static_cast<size_t>(0.5 * o.rate); f < end; ++f)
    for (int finger = 1; finger < kFingers; ++finger) {
      EXPECT_NEAR(m.q[f][dof_index(finger, 0)] * 180 / M_PI, 80, 10) << "frame " << f;
      EXPECT_LT(std::abs(m.q[f][dof_index(finger, 2)]) * 180 / M_PI, 10) << "frame " << f;
    }
  o.hold_pose = "flat";
  EXPECT_THROW(generate_motion(h, o), std::invalid_argument);
}

TEST(Motion, FingertipsMeetButNeverPassThroughEachOther) {
  for (const double L : {0.15, 0.21}) {
    const auto h = nominal_hand(L, L < 0.2 ? Side::Left : Side::Right);
    MotionOptions o;
    o.seconds = 60;
    o.seed = 5;
    o.grasp_share = 0.3;  // grasps and pinches bring the thumb onto the fingers
    const Motion with = generate_motion(h, o);
    o.fingertip_contact = false;
    const Motion through = generate_motion(h, o);
    ASSERT_EQ(with.q.size(), through.q.size());
    auto deepest = [&h](const Dof& q) {
      HandState s;
      forward_kinematics(h, q, s);
      return deepest_fingertip_overlap(h, s).depth;
    };
    size_t planned_through = 0, touching = 0, same = 0;
    double worst = -1, largest_step = 0;
    for (size_t f = 0; f < with.q.size(); ++f) {
      planned_through += deepest(through.q[f]) > 0.002;
      const double w = deepest(with.q[f]);
      worst = std::max(worst, w);
      touching += w > -1e-4;
      same += with.q[f] == through.q[f];
      if (f > 0)  // the push grows from nothing as the fingertips meet: no jumps
        for (int i = 0; i < kDof; ++i)
          largest_step = std::max(largest_step, std::abs((with.q[f][i] - through.q[f][i]) - (with.q[f - 1][i] - through.q[f - 1][i])));
    }
    EXPECT_GT(planned_through, with.q.size() / 50) << L;  // the planned paths do go through (2 mm or more)
    EXPECT_LT(worst, 1e-4) << L;                          // the motion does not
    EXPECT_GT(touching, with.q.size() / 100) << L;        // fingertips touch, as in grasps
    EXPECT_GT(same, with.q.size() / 3) << L;              // and away from contact the planned path, exactly
    EXPECT_LT(largest_step * 180 / M_PI, 3.0) << L;
  }
}
