#include <gtest/gtest.h>

#include "fingertrack/io/formats.h"
#include "fingertrack/sim/capture.h"
#include "fingertrack/core/stats.h"
#include "test_util.h"

using namespace ft;
using namespace ft::sim;

TEST(Stats, SummaryQuantiles) {
  std::vector<double> v;
  for (int i = 0; i <= 100; ++i) v.push_back(i);
  v.push_back(kNaN);
  const auto s = summarize(v);
  EXPECT_EQ(s.n, 101u);
  EXPECT_DOUBLE_EQ(s.mean, 50);
  EXPECT_DOUBLE_EQ(s.p50, 50);
  EXPECT_DOUBLE_EQ(s.p5, 5);
  EXPECT_DOUBLE_EQ(s.p95, 95);
}

TEST(Stats, SimulatedTakeHasPlausibleHandGeometry) {
  SynthOptions o;
  o.motion.seconds = 20;
  o.population.fixed_length = 0.19;
  const auto s = synthesize(o);
  const auto st = realism_stats(s.capture.take);
  // Fingertips lie 6-20 cm from the back of the hand; neighbours' tips 1-8 cm apart.
  const auto& mid = st.rows.at("tip_to_dorsal Middle (mm)");
  EXPECT_GT(mid.p5, 50);
  EXPECT_LT(mid.p95, 200);
  const auto& im = st.rows.at("tip_to_tip Index-Middle (mm)");
  EXPECT_GT(im.p5, 5);
  EXPECT_LT(im.p95, 80);
  EXPECT_GT(st.rows.at("tip_speed Index (mm/s)").p50, 10);
}

TEST(Stats, RealCaptureIsReadable) {
  FT_REQUIRE_FIXTURE("qualisys-tsv/hand_recording.tsv");
  const auto st = realism_stats(read_take(ft::test::fixture("qualisys-tsv/hand_recording.tsv")));
  EXPECT_GT(st.rows.at("tip_to_dorsal Pinky (mm)").n, 5000u);  // "little_tip" counts as the pinky
  EXPECT_GT(st.rows.at("tip_to_dorsal Middle (mm)").mean, 50);
}

TEST(Stats, MissingTipsAreNamed) {
  Take t;
  ft::test::expect_error([&] { realism_stats(t); }, {"no fingertip marker for Thumb"});
}
