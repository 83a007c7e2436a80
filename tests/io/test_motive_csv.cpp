#include <gtest/gtest.h>

#include "fingertrack/io/formats.h"
#include "fingertrack/sim/capture.h"
#include "test_util.h"

using namespace ft;
using ft::test::expect_error;

namespace {
const char* kFix = "motive-csv/sample_optitrack_take_v1.21.csv";

Take small_take(Layout layout) {
  sim::SynthOptions o;
  o.motion.seconds = 1;
  o.motion.seed = 11;
  o.capture.layout = layout;
  o.capture.occlusion = 2.0;
  return sim::synthesize(o).capture.take;
}

}  // namespace

TEST(MotiveCsv, ReadsTheRealV121Export) {
  FT_REQUIRE_FIXTURE(kFix);
  const Take t = read_motive_csv(ft::test::fixture(kFix));
  EXPECT_EQ(t.format, "motive-csv 1.21");
  EXPECT_EQ(t.frames, 250u);
  EXPECT_DOUBLE_EQ(t.rate, 120.0);
  ASSERT_EQ(t.rigid_bodies.size(), 1u);
  const auto& b = t.rigid_bodies[0];
  EXPECT_EQ(b.name, "Rigid Body 1");
  EXPECT_EQ(b.valid_frames(), 250u);
  // Frame 0: rotation (x y z w) = (0.000035, 0.000016, -0.000030, -1), position (0.060002, 0.019150, 0.076611) m.
  EXPECT_NEAR(b.world_T_body[0].q.w(), -1.0, 1e-6);
  EXPECT_NEAR(b.world_T_body[0].q.x(), 0.000035, 1e-7);
  EXPECT_NEAR(b.world_T_body[0].t.x(), 0.060002, 1e-9);
  EXPECT_NEAR(b.world_T_body[0].t.z(), 0.076611, 1e-9);
  EXPECT_NEAR(b.mean_error[0], 0.000004, 1e-9);
  // Three rigid-body markers define the body; their measured counterparts are markers of the take.
  ASSERT_EQ(b.definition.size(), 3u);
  EXPECT_EQ(b.definition[0].name, "Marker1");
  EXPECT_TRUE(t.find_marker("Rigid Body 1:Marker1"));
  const auto m1 = t.markers[*t.find_marker("Unlabeled:108")];
  EXPECT_FALSE(m1.labelled);
  EXPECT_NEAR(m1.p[0].x(), -0.724127, 1e-9);
  EXPECT_NEAR(m1.p[0].z(), 2.824065, 1e-9);
  // Empty cells are occlusions.
  EXPECT_EQ(t.markers[*t.find_marker("Unlabeled:105")].visible_frames(), 0u);
}

TEST(MotiveCsv, FixtureSurvivesWritingAs123) {
  FT_REQUIRE_FIXTURE(kFix);
  const auto dir = ft::test::temp_dir();
  const Take a = read_motive_csv(ft::test::fixture(kFix));
  write_motive_csv(dir + "/t.csv", a);
  const Take b = read_motive_csv(dir + "/t.csv");
  EXPECT_EQ(b.format, "motive-csv 1.23");
  ft::test::expect_same_markers(a, b, 1e-6);
  ASSERT_EQ(b.rigid_bodies.size(), 1u);
  for (size_t f = 0; f < a.frames; ++f) {
    EXPECT_LT((a.rigid_bodies[0].world_T_body[f].t - b.rigid_bodies[0].world_T_body[f].t).norm(), 1e-6);
    EXPECT_LT(a.rigid_bodies[0].world_T_body[f].q.angularDistance(b.rigid_bodies[0].world_T_body[f].q), 1e-5);
  }
}

TEST(MotiveCsv, RoundTripOfSimulatedTakes) {
  const auto dir = ft::test::temp_dir();
  for (Layout l : {Layout::Train20, Layout::Live5}) {
    const Take a = small_take(l);
    write_motive_csv(dir + "/t.csv", a);
    const Take b = read_motive_csv(dir + "/t.csv");
    ft::test::expect_same_markers(a, b, 1e-6);
    ASSERT_EQ(b.rigid_bodies.size(), 1u);
    EXPECT_EQ(b.rigid_bodies[0].definition.size(), 4u);
    for (size_t k = 0; k < 4; ++k)
      EXPECT_LT((b.rigid_bodies[0].definition[k].p_body - a.rigid_bodies[0].definition[k].p_body).norm(), 2e-6);
    EXPECT_EQ(b.rigid_bodies[0].valid, a.rigid_bodies[0].valid);
  }
}

TEST(MotiveCsv, MillimetresAreConverted) {
  const auto dir = ft::test::temp_dir();
  ft::test::write_text(dir + "/mm.csv",
                       "Format Version,1.23,Export Frame Rate,100.000000,Total Exported Frames,2,Rotation Type,Quaternion,"
                       "Length Units,Millimeters\n\n,Type,Marker,Marker,Marker\n,Name,Hand:Index_Tip,Hand:Index_Tip,"
                       "Hand:Index_Tip\n,ID,1,1,1\n,,Position,Position,Position\nFrame,Time (Seconds),X,Y,Z\n"
                       "0,0.000,100.0,200.0,300.0\n1,0.010,,,\n");
  const Take t = read_motive_csv(dir + "/mm.csv");
  ASSERT_EQ(t.markers.size(), 1u);
  EXPECT_NEAR(t.markers[0].p[0].y(), 0.2, 1e-12);
  EXPECT_FALSE(finite(t.markers[0].p[1]));
  EXPECT_EQ(t.find_marker("index_tip"), 0u);
}

TEST(MotiveCsv, ErrorsNameTheLineAndTheProblem) {
  FT_REQUIRE_FIXTURE(kFix);
  const auto dir = ft::test::temp_dir();
  const std::string text = ft::test::read_text(ft::test::fixture(kFix));
  // A letter where a number belongs (data row of frame 3 is line 11).
  std::string bad = text;
  const size_t l11 = [&] {
    size_t p = 0;
    for (int l = 1; l < 11; ++l) p = bad.find('\n', p) + 1;
    return p;
  }();
  const size_t comma = bad.find(',', bad.find(',', l11) + 1);
  bad[comma + 1] = 'x';
  ft::test::write_text(dir + "/x.csv", bad);
  expect_error([&] { read_motive_csv(dir + "/x.csv"); }, {"x.csv", "line 11", "is not a number"});
  // Truncated: the header promises 250 frames.
  std::string cut = text.substr(0, text.size() / 2);
  cut = cut.substr(0, cut.rfind('\n') + 1);
  ft::test::write_text(dir + "/cut.csv", cut);
  expect_error([&] { read_motive_csv(dir + "/cut.csv"); }, {"truncated", "250"});
  // Unknown units.
  std::string units = text;
  units.replace(units.find("Meters"), 6, "Furlongs");
  ft::test::write_text(dir + "/u.csv", units);
  expect_error([&] { read_motive_csv(dir + "/u.csv"); }, {"line 1", "Length Units 'Furlongs'"});
  // Unsupported version.
  std::string ver = text;
  ver.replace(ver.find("1.21"), 4, "2.00");
  ft::test::write_text(dir + "/v.csv", ver);
  expect_error([&] { read_motive_csv(dir + "/v.csv"); }, {"Format Version 2.00 is not supported"});
  // A quaternion that is not one: frame 0's w of -1.000000 becomes -3.000000.
  std::string q = text;
  q.replace(q.find("-1.000000"), 9, "-3.000000");
  ft::test::write_text(dir + "/q.csv", q);
  expect_error([&] { read_motive_csv(dir + "/q.csv"); }, {"line 8", "quaternion has norm"});
}

TEST(MotiveCsv, EulerRotationsAreRefusedClearly) {
  FT_REQUIRE_FIXTURE(kFix);
  const auto dir = ft::test::temp_dir();
  std::string text = ft::test::read_text(ft::test::fixture(kFix));
  text.replace(text.find("Quaternion"), 10, "XYZ");
  ft::test::write_text(dir + "/e.csv", text);
  expect_error([&] { read_motive_csv(dir + "/e.csv"); }, {"Rotation Type 'XYZ' is not supported"});
}
