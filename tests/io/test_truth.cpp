#include <gtest/gtest.h>

#include "fingertrack/io/formats.h"
#include "fingertrack/sim/capture.h"
#include "fingertrack/io/truth.h"
#include "test_util.h"

using namespace ft;

TEST(Truth, WrittenBesideTheTakeAndReadBack) {
  const auto dir = ft::test::temp_dir();
  sim::SynthOptions o;
  o.motion.seconds = 0.5;
  o.capture.layout = Layout::Live5;
  const auto s = sim::synthesize(o);
  write_take(dir + "/take.c3d", s.capture.take);
  write_truth(dir + "/take.c3d", s.capture.truth);
  EXPECT_EQ(truth_json_path(dir + "/take.c3d"), dir + "/take.c3d.truth.json");
  const Truth t = read_truth(dir + "/take.c3d");
  EXPECT_EQ(t.labels, s.capture.truth.labels);
  ASSERT_EQ(t.dof.size(), s.capture.truth.dof.size());
  for (size_t f = 0; f < t.dof.size(); ++f)
    for (size_t d = 0; d < t.dof[f].size(); ++d) ASSERT_NEAR(t.dof[f][d], s.capture.truth.dof[f][d], 0.6e-3);
  ft::test::expect_same_markers(s.capture.truth.points, t.points, 1e-6);
  // The canonical hand frame comes back from its three virtual points.
  ASSERT_TRUE(t.points.find_rigid_body("HandFrame"));
  const auto& hf = t.points.rigid_bodies[*t.points.find_rigid_body("HandFrame")];
  for (size_t f = 0; f < t.points.frames; ++f) {
    EXPECT_LT((hf.world_T_body[f].t - s.motion.world_T_hand[f].t).norm(), 1e-6);
    EXPECT_LT(hf.world_T_body[f].q.angularDistance(s.motion.world_T_hand[f].q), 1e-4);
  }
  const auto h = sim::hand_from_json(t.hand_json);
  EXPECT_DOUBLE_EQ(h.hand_length, s.hand.hand_length);
  EXPECT_EQ(h.side, s.hand.side);
}

TEST(Truth, MissingTruthIsAClearError) {
  const auto dir = ft::test::temp_dir();
  ft::test::expect_error([&] { read_truth(dir + "/none.c3d"); }, {"none.c3d.truth.json", "no ground truth"});
  ft::test::write_text(dir + "/x.c3d.truth.json", "{\"hand\": ");
  ft::test::expect_error([&] { read_truth(dir + "/x.c3d"); }, {"x.c3d.truth.json", "line 1"});
}
