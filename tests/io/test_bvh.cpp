#include <gtest/gtest.h>

#include <random>

#include "fingertrack/io/bvh.h"
#include "fingertrack/io/formats.h"
#include "fingertrack/sim/bvh_export.h"
#include "fingertrack/sim/poses.h"
#include "test_util.h"

using namespace ft;
using ft::test::expect_error;

namespace {
sim::Motion short_motion(const sim::HandParams& h) {
  sim::MotionOptions o;
  o.seconds = 0.5;
  o.rate = 120;
  o.seed = 4;
  return sim::generate_motion(h, o);
}
}  // namespace

TEST(Bvh, HandSkeletonRoundTripReproducesTheJointCentres) {
  const auto dir = ft::test::temp_dir();
  for (auto side : {Side::Right, Side::Left}) {
    std::mt19937_64 rng(3);
    sim::PopulationOptions po;
    po.side = side;
    const auto h = sim::sample_hand(rng, po);
    const auto m = short_motion(h);
    write_bvh(dir + "/hand.bvh", sim::hand_to_bvh(h, m));
    const Bvh b = read_bvh(dir + "/hand.bvh");
    EXPECT_EQ(b.motion.size(), m.q.size());
    EXPECT_NEAR(b.frame_time, 1.0 / 120, 1e-8);
    const Take t = bvh_to_take(b, 0.01);
    sim::HandState st;
    for (size_t f = 0; f < m.q.size(); ++f) {
      sim::forward_kinematics(h, m.q[f], st);
      for (int j = 0; j < kJoints; ++j) {
        const auto idx = t.find_marker(joint_name(j));
        ASSERT_TRUE(idx) << joint_name(j);
        const Vec3 expect = m.world_T_hand[f] * st.joint[j];
        // Six decimals of centimetres and degrees in the file: ~0.01 mm.
        ASSERT_LT((t.markers[*idx].p[f] - expect).norm(), 2e-5) << joint_name(j) << " frame " << f;
      }
    }
  }
}

TEST(Bvh, ChannelsInAnyOrderAndEndSites) {
  const auto dir = ft::test::temp_dir();
  ft::test::write_text(dir + "/a.bvh",
                       "HIERARCHY\nROOT Root\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition Yrotation Xrotation Zrotation\n"
                       "  JOINT A\n  {\n    OFFSET 10 0 0\n    CHANNELS 3 Xrotation Zrotation Yrotation\n    End Site\n    {\n      OFFSET 0 5 0\n    }\n  }\n}\n"
                       "MOTION\nFrames: 2\nFrame Time: 0.01\n0 0 0 0 0 0 0 0 0\n1 2 3 90 0 0 0 90 0\n");
  const Bvh b = read_bvh(dir + "/a.bvh");
  ASSERT_EQ(b.joints.size(), 3u);
  const auto p = bvh_positions(b);
  EXPECT_LT((p[0][1] - Vec3(10, 0, 0)).norm(), 1e-9);
  EXPECT_LT((p[0][2] - Vec3(10, 5, 0)).norm(), 1e-9);
  // Frame 1: root at (1,2,3) turned 90 deg about Y: A's offset (10,0,0) -> (0,0,-10);
  // A turned 90 deg about Z: the end site's (0,5,0) -> (-5,0,0) in A, then the root's Y turn -> (0,0,5).
  EXPECT_LT((p[1][1] - Vec3(1, 2, -7)).norm(), 1e-9);
  EXPECT_LT((p[1][2] - Vec3(1, 2, -2)).norm(), 1e-9);
}

TEST(Bvh, ErrorsNameTheLine) {
  const auto dir = ft::test::temp_dir();
  const std::string good =
      "HIERARCHY\nROOT Root\n{\n  OFFSET 0 0 0\n  CHANNELS 3 Xposition Yposition Zposition\n}\nMOTION\nFrames: 2\nFrame Time: 0.01\n1 2 3\n4 5 6\n";
  ft::test::write_text(dir + "/ok.bvh", good);
  EXPECT_EQ(read_bvh(dir + "/ok.bvh").motion.size(), 2u);
  std::string s = good;
  s.replace(s.find("4 5 6"), 5, "4 x 6");
  ft::test::write_text(dir + "/num.bvh", s);
  expect_error([&] { read_bvh(dir + "/num.bvh"); }, {"num.bvh", "line 11", "'x' is not a number"});
  s = good;
  s.replace(s.find("4 5 6"), 5, "4 5");
  ft::test::write_text(dir + "/short.bvh", s);
  expect_error([&] { read_bvh(dir + "/short.bvh"); }, {"line 11", "2 values", "3 channels"});
  s = good.substr(0, good.find("4 5 6"));
  ft::test::write_text(dir + "/cut.bvh", s);
  expect_error([&] { read_bvh(dir + "/cut.bvh"); }, {"Frames: says 2", "holds 1"});
  s = good;
  s.replace(s.find("Zposition"), 9, "Wposition");
  ft::test::write_text(dir + "/ch.bvh", s);
  expect_error([&] { read_bvh(dir + "/ch.bvh"); }, {"line 5", "unknown channel 'Wposition'"});
}

// A joint's position channels replace its OFFSET (as Blender's importer reads them): a joint
// 10 units along x at rest whose Xposition is 3 lies at x = 3.
TEST(Bvh, PositionChannelsReplaceTheOffset) {
  const auto dir = ft::test::temp_dir();
  ft::test::write_text(dir + "/p.bvh",
                       "HIERARCHY\nROOT Root\n{\n  OFFSET 0 0 0\n  CHANNELS 3 Xposition Yposition Zposition\n"
                       "  JOINT A\n  {\n    OFFSET 10 0 0\n    CHANNELS 3 Xposition Yposition Zposition\n    End Site\n    {\n      OFFSET 0 5 0\n    }\n  }\n}\n"
                       "MOTION\nFrames: 1\nFrame Time: 0.01\n1 0 0 3 2 0\n");
  const Take t = bvh_to_take(read_bvh(dir + "/p.bvh"), 1.0);
  EXPECT_NEAR((t.markers[*t.find_marker("A")].p[0] - Vec3(4, 2, 0)).norm(), 0, 1e-12);
}

TEST(Bvh, SkeletonFromJointPositionsReproducesThem) {
  // Joint positions from the hand model with 2 mm of noise on each (as a network's, whose bone
  // lengths and bases vary from frame to frame): the reconstruction is exact up to the
  // rounding of the file.
  const auto dir = ft::test::temp_dir();
  for (auto side : {Side::Right, Side::Left}) {
    auto h = sim::nominal_hand(0.18, side);
    const auto m = short_motion(h);
    std::vector<std::array<Vec3, 20>> p(m.q.size());
    sim::HandState st;
    std::mt19937 rng(7);
    std::normal_distribution<double> noise(0, 0.002);  // a network's positions: bone lengths vary per frame
    for (size_t f = 0; f < m.q.size(); ++f) {
      sim::forward_kinematics(h, m.q[f], st);
      for (int j = 0; j < kJoints; ++j) p[f][j] = st.joint[j] + Vec3(noise(rng), noise(rng), noise(rng));
    }
    std::vector<uint8_t> valid(m.q.size(), 1);
    write_bvh(dir + "/solved.bvh", hand_bvh_from_positions(m.world_T_hand, p, valid, 120));
    const Take t = bvh_to_take(read_bvh(dir + "/solved.bvh"), 0.01);
    for (size_t f = 0; f < m.q.size(); ++f)
      for (int j = 0; j < kJoints; ++j) {
        const Vec3 expect = m.world_T_hand[f] * p[f][j];
        ASSERT_LT((t.markers[*t.find_marker(joint_name(j))].p[f] - expect).norm(), 5e-5) << joint_name(j) << " frame " << f;
      }
  }
}
