#include <gtest/gtest.h>

#include <random>

#include "fingertrack/sim/poses.h"

using namespace ft;
using namespace ft::sim;

namespace {
constexpr double kDeg = M_PI / 180;
}

TEST(HandModel, LimitsAreClinicalRanges) {
  const auto& l = joint_limits();
  EXPECT_NEAR(l.hi[dof_index(1, 2)] / kDeg, 110, 1e-9);  // PIP flexion
  EXPECT_NEAR(l.hi[dof_index(1, 3)] / kDeg, 90, 1e-9);   // DIP flexion
  EXPECT_NEAR(l.hi[dof_index(2, 0)] / kDeg, 90, 1e-9);   // MCP flexion
  EXPECT_NEAR(l.lo[dof_index(2, 0)] / kDeg, -20, 1e-9);  // MCP hyperextension
  EXPECT_NEAR(l.hi[dof_index(0, 1)] / kDeg, 70, 1e-9);   // thumb CMC palmar abduction
  for (int i = 0; i < kDof; ++i) EXPECT_LT(l.lo[i], l.hi[i]) << dof_name(i);
}

TEST(HandModel, CouplingsClampAndCouple) {
  Dof q{};
  q[dof_index(1, 2)] = 200 * kDeg;  // beyond PIP range
  q[dof_index(1, 3)] = 0;           // DIP not following
  q[dof_index(3, 0)] = 90 * kDeg;   // ring flexed, pinky straight
  q[dof_index(4, 0)] = 0;
  const Dof c = apply_couplings(q);
  EXPECT_NEAR(c[dof_index(1, 2)], 110 * kDeg, 1e-9);
  EXPECT_GE(c[dof_index(1, 3)], 2.0 / 3.0 * c[dof_index(1, 2)] - 15 * kDeg - 1e-9);
  EXPECT_LE(std::abs(c[dof_index(3, 0)] - c[dof_index(4, 0)]), 35 * kDeg + 1e-9);
  // Ring pulls pinky along and pinky holds ring back.
  EXPECT_GT(c[dof_index(4, 0)], 10 * kDeg);
  EXPECT_LT(c[dof_index(3, 0)], 80 * kDeg);
  // Abduction narrows in flexion.
  Dof a{};
  a[dof_index(1, 0)] = 90 * kDeg;
  a[dof_index(1, 1)] = 20 * kDeg;
  EXPECT_LT(apply_couplings(a)[dof_index(1, 1)], 7 * kDeg);
  // Idempotent.
  const Dof cc = apply_couplings(c);
  for (int i = 0; i < kDof; ++i) EXPECT_NEAR(cc[i], c[i], 1e-9);
}

TEST(HandModel, SegmentLengthsScaleWithHandLengthAndFkKeepsThem) {
  const auto a = nominal_hand(0.14), b = nominal_hand(0.23);
  for (int f = 0; f < kFingers; ++f)
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(b.seg[f][k] / a.seg[f][k], 0.23 / 0.14, 1e-12);
  // Middle finger chain plus palm spans the hand length (wrist centre to fingertip).
  const double middle = a.seg[2][0] + a.seg[2][1] + a.seg[2][2];
  EXPECT_NEAR((middle + (a.base[2] - a.wrist).norm()) / 0.14, 1.0, 0.01);
  std::mt19937_64 rng(2);
  HandState st;
  for (int trial = 0; trial < 20; ++trial) {
    const auto h = sample_hand(rng);
    const Dof q = random_pose(rng);
    forward_kinematics(h, q, st);
    for (int f = 0; f < kFingers; ++f)
      for (int k = 0; k < 3; ++k)
        EXPECT_NEAR((st.joint[joint_index(f, k + 1)] - st.joint[joint_index(f, k)]).norm(), h.seg[f][k], 1e-12);
  }
}

TEST(HandModel, CanonicalFrameMatchesTheSpec) {
  const auto h = nominal_hand(0.19);
  HandState st;
  forward_kinematics(h, Dof{}, st);
  const Vec3 mcp3 = st.joint[joint_index(2, 0)];
  // Origin midway between wrist and middle MCP, 15 mm above the back of the hand.
  const Vec3 mid = 0.5 * (st.wrist + mcp3);
  EXPECT_NEAR(mid.x(), 0, 1e-12);
  EXPECT_NEAR(mid.z(), 0, 1e-12);
  EXPECT_NEAR(mid.y(), -(0.015 + 0.052 * 0.19), 1e-12);  // back of the hand 0.052 L above the joint centres
  EXPECT_GT(mcp3.x(), st.wrist.x());
  EXPECT_NEAR((mcp3 - st.wrist).normalized().dot(Vec3::UnitX()), 1.0, 1e-12);
  // Right hand: the thumb on the -z side, the pinky on +z; fingers point along +x.
  EXPECT_LT(st.joint[joint_index(0, 3)].z(), 0);
  EXPECT_GT(st.joint[joint_index(4, 0)].z(), 0);
  EXPECT_GT(st.joint[joint_index(2, 3)].x(), mcp3.x() + 0.08);
  // Flexion moves fingertips palmar (-y).
  Dof q{};
  q[dof_index(1, 0)] = 60 * kDeg;
  HandState bent;
  forward_kinematics(h, q, bent);
  EXPECT_LT(bent.joint[joint_index(1, 3)].y(), st.joint[joint_index(1, 3)].y() - 0.03);
}

TEST(HandModel, LeftHandIsTheMirroredRightHand) {
  auto r = nominal_hand(0.18, Side::Right);
  auto l = r;
  l.side = Side::Left;
  std::mt19937_64 rng(9);
  const Dof q = random_pose(rng);
  HandState sr, sl;
  forward_kinematics(r, q, sr);
  forward_kinematics(l, q, sl);
  for (int j = 0; j < kJoints; ++j) EXPECT_LT((mirror_z(sr.joint[j]) - sl.joint[j]).norm(), 1e-12);
  std::array<Vec3, kJoints> mr, ml;
  skin_markers(r, sr, {}, mr);
  skin_markers(l, sl, {}, ml);
  for (int j = 0; j < kJoints; ++j) EXPECT_LT((mirror_z(mr[j]) - ml[j]).norm(), 1e-12);
}

TEST(HandModel, MarkersSitOnTheDorsalSkinNotAtJointCentres) {
  const auto h = nominal_hand(0.19);
  HandState st;
  forward_kinematics(h, Dof{}, st);
  std::array<Vec3, kJoints> m;
  skin_markers(h, st, {}, m);
  for (int j = 0; j < kJoints; ++j) {
    const double d = (m[j] - st.joint[j]).norm();
    EXPECT_GT(d, 0.004) << joint_name(j);
    EXPECT_LT(d, 0.04) << joint_name(j);
    if (joint_finger(j) != 0 && joint_level(j) < 3) { EXPECT_GT(m[j].y(), st.joint[j].y() + 0.004) << joint_name(j); }
  }
}

TEST(Population, CoversChildrenToLargeAdultsWithPublishedMeans) {
  std::mt19937_64 rng(1);
  double lo = 1, hi = 0, male = 0, female = 0;
  int nm = 0, nf = 0, left = 0;
  for (int i = 0; i < 4000; ++i) {
    const auto h = sample_hand(rng);
    lo = std::min(lo, h.hand_length), hi = std::max(hi, h.hand_length);
    if (h.group == "adult male") male += h.hand_length, ++nm;
    if (h.group == "adult female") female += h.hand_length, ++nf;
    left += h.side == Side::Left;
  }
  EXPECT_GE(lo, 0.14);
  EXPECT_LT(lo, 0.145);
  EXPECT_LE(hi, 0.23);
  EXPECT_GT(hi, 0.225);
  EXPECT_NEAR(male / nm, 0.190, 0.002);
  EXPECT_NEAR(female / nf, 0.175, 0.002);
  EXPECT_NEAR(left / 4000.0, 0.5, 0.04);
  PopulationOptions fixed;
  fixed.fixed_length = 0.2;
  fixed.side = Side::Left;
  const auto h = sample_hand(rng, fixed);
  EXPECT_DOUBLE_EQ(h.hand_length, 0.2);
  EXPECT_EQ(h.side, Side::Left);
}

TEST(Population, IndividualsDiffer) {
  std::mt19937_64 rng(5);
  PopulationOptions o;
  o.fixed_length = 0.19;
  const auto a = sample_hand(rng, o), b = sample_hand(rng, o);
  EXPECT_NE(a.seg[1][0], b.seg[1][0]);
  EXPECT_NE(a.base[4].z(), b.base[4].z());
  EXPECT_NEAR(a.seg[1][0] / b.seg[1][0], 1.0, 0.2);
}

// The markers' size is the lab's, not the person's: the same seed draws the same person, whose
// markers then sit farther off the bones by the difference of the radii, along the skin normal.
TEST(Population, TheMarkersDiameterIsTheLabsAndLiftsEveryMarkerByTheDifference) {
  PopulationOptions small, large;
  large.marker_diameter = 0.012;
  std::mt19937_64 r1(11), r2(11);
  const auto a = sample_hand(r1, small), b = sample_hand(r2, large);
  EXPECT_DOUBLE_EQ(a.marker_radius, 0.002);
  EXPECT_DOUBLE_EQ(b.marker_radius, 0.006);
  EXPECT_EQ(a.seg, b.seg);
  EXPECT_EQ(a.skin, b.skin);
  EXPECT_EQ(r1(), r2());  // no draw taken for it: what follows in a take is the same too
  Dof q{};
  q[dof_index(2, 0)] = 40 * kDeg;
  q[dof_index(2, 2)] = 60 * kDeg;
  q = apply_couplings(q);
  HandState sa, sb;
  forward_kinematics(a, q, sa);
  forward_kinematics(b, q, sb);
  std::array<Vec3, kJoints> ma, mb;
  skin_markers(a, sa, {}, ma);
  skin_markers(b, sb, {}, mb);
  for (int j = 0; j < kJoints; ++j) {
    EXPECT_LT((sa.joint[j] - sb.joint[j]).norm(), 1e-12) << joint_name(j);
    const Vec3 up = ma[j] - sa.joint[j];  // the marker's lift off its joint centre (or nail)
    EXPECT_NEAR((mb[j] - ma[j]).norm(), 0.004, 1e-9) << joint_name(j);
    EXPECT_GT((mb[j] - ma[j]).dot(up), 0) << joint_name(j);
  }
  PopulationOptions none;
  none.marker_diameter = 0;
  EXPECT_THROW(sample_hand(r1, none), std::invalid_argument);
}

TEST(KeyPoses, LibraryHasTheNamedPosesAndPinchesClose) {
  const auto names = key_pose_names();
  EXPECT_GE(names.size(), 20u);
  for (const char* n : {"flat", "spread", "fist", "point", "pinch_index", "pinch_middle", "pinch_ring", "pinch_pinky",
                        "tripod", "lateral_pinch", "cylinder", "sphere", "hook", "ok", "peace", "thumbs_up", "claw"})
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
  for (double L : {0.14, 0.19, 0.23}) {
    const auto h = nominal_hand(L);
    const auto lib = key_poses(h);
    HandState st;
    const auto& lim = joint_limits();
    for (const auto& k : lib) {
      for (int i = 0; i < kDof; ++i) {
        EXPECT_GE(k.q[i], lim.lo[i] - 1e-9) << k.name << " " << dof_name(i);
        EXPECT_LE(k.q[i], lim.hi[i] + 1e-9) << k.name << " " << dof_name(i);
      }
      if (k.name.rfind("pinch_", 0) == 0 || k.name == "ok") {
        forward_kinematics(h, k.q, st);
        const int f = k.name == "ok" ? 1 : k.name == "pinch_index" ? 1 : k.name == "pinch_middle" ? 2 : k.name == "pinch_ring" ? 3 : 4;
        const double d = (st.joint[joint_index(0, 3)] - st.joint[joint_index(f, 3)]).norm();
        EXPECT_LT(d, 0.05 * L + 0.004) << k.name << " at " << L;  // tips meet, pulp to pulp
      }
    }
  }
}

TEST(IK, ThumbReachesAReachableTarget) {
  const auto h = nominal_hand(0.19);
  Dof q{};
  q[dof_index(0, 0)] = 20 * kDeg;
  q[dof_index(0, 1)] = 30 * kDeg;
  q[dof_index(0, 2)] = 20 * kDeg;
  HandState st;
  forward_kinematics(h, q, st);
  const Vec3 target = st.joint[joint_index(0, 3)];
  Dof start{};
  EXPECT_LT(solve_thumb_to(h, start, target), 1e-4);
}

TEST(Fingertips, OverlapIsSymmetricAndApartInTheFlatHand) {
  for (double L : {0.14, 0.19, 0.23}) {
    const auto h = nominal_hand(L, L < 0.2 ? Side::Right : Side::Left);
    HandState st;
    forward_kinematics(h, Dof{}, st);
    for (int a = 0; a < kFingers; ++a)
      for (int b = a + 1; b < kFingers; ++b) {
        EXPECT_DOUBLE_EQ(fingertip_overlap(h, st, a, b), fingertip_overlap(h, st, b, a));
        EXPECT_LT(fingertip_overlap(h, st, a, b), 0) << a << "-" << b << " at " << L;  // a flat hand's fingertips do not touch
      }
    // Two fingertips meet with their bones about 12-13 mm apart on an adult's hand (scaled).
    EXPECT_NEAR(fingertip_radius(h, 1) + fingertip_radius(h, 2), 0.0125 * L / 0.19, 0.0015 * L / 0.19);
  }
}

TEST(Fingertips, SeparatingMovesOnlyTheTwoFingersThatMeetAndOnlyAsFarAsNeeded) {
  const auto h = nominal_hand(0.19);
  const auto lib = key_poses(h);
  const auto cyl = std::find_if(lib.begin(), lib.end(), [](const KeyPose& k) { return k.name == "cylinder"; });
  ASSERT_NE(cyl, lib.end());
  HandState st;
  forward_kinematics(h, cyl->q, st);
  // The cylinder key pose closes the thumb over the index's tip: through it, as planned.
  ASSERT_GT(fingertip_overlap(h, st, 0, 1), 0.002);
  const Dof q = separate_fingertips(h, cyl->q);
  forward_kinematics(h, q, st);
  for (int a = 0; a < kFingers; ++a)
    for (int b = a + 1; b < kFingers; ++b) EXPECT_LT(fingertip_overlap(h, st, a, b), 5e-5) << a << "-" << b;
  EXPECT_GT(fingertip_overlap(h, st, 0, 1), -5e-4);  // touching, not pushed far apart
  double moved = 0;
  for (int i = 0; i < kDof; ++i) {
    if (i >= dof_index(2, 0)) {
      EXPECT_EQ(q[i], cyl->q[i]) << dof_name(i);  // middle, ring, pinky untouched
    }
    moved = std::max(moved, std::abs(q[i] - cyl->q[i]));
  }
  EXPECT_GT(moved, 0.2 * kDeg);
  EXPECT_LT(moved, 6 * kDeg);
  // Nothing to separate: the pose itself, bit for bit.
  const auto flat = std::find_if(lib.begin(), lib.end(), [](const KeyPose& k) { return k.name == "flat"; });
  ASSERT_NE(flat, lib.end());
  EXPECT_EQ(separate_fingertips(h, flat->q), flat->q);
}
