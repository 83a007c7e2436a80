#include <gtest/gtest.h>

#include "fingertrack/io/formats.h"
#include "test_util.h"

using namespace ft;
using ft::test::expect_error;

namespace {
const char* kFix = "qualisys-tsv/hand_recording.tsv";
}

TEST(QualisysTsv, ReadsTheRealHandCapture) {
  FT_REQUIRE_FIXTURE(kFix);
  const Take t = read_qualisys_tsv(ft::test::fixture(kFix));
  EXPECT_EQ(t.frames, 6000u);
  EXPECT_DOUBLE_EQ(t.rate, 100.0);
  ASSERT_EQ(t.markers.size(), 21u);
  EXPECT_EQ(t.markers[0].name, "hand_top");
  EXPECT_EQ(t.markers[3].name, "thumb_tip");
  // Frame 1 of the file: hand_top at (110.406, 135.075, 460.584) mm.
  EXPECT_NEAR(t.markers[0].p[0].x(), 0.110406, 1e-9);
  EXPECT_NEAR(t.markers[0].p[0].z(), 0.460584, 1e-9);
  // "nan" cells are occlusions (thumb_tip is lost around line 898).
  EXPECT_LT(t.markers[3].visible_frames(), 6000u);
  EXPECT_GT(t.markers[3].visible_frames(), 5000u);
}

TEST(QualisysTsv, RigidBodyIsSolvedFromTheDorsalMarkers) {
  FT_REQUIRE_FIXTURE(kFix);
  const Take t = read_take(ft::test::fixture(kFix));
  ASSERT_EQ(t.rigid_bodies.size(), 1u);
  const auto& b = t.rigid_bodies[0];
  EXPECT_EQ(b.name, "Hand");
  EXPECT_EQ(b.origin, "fit:hand_top,hand_left,hand_right");
  EXPECT_GT(b.valid_frames(), 5900u);
  // Three markers on skin: the residual is small but not zero.
  double sum = 0;
  size_t n = 0;
  for (size_t f = 0; f < t.frames; ++f)
    if (b.valid[f]) sum += b.mean_error[f], ++n;
  EXPECT_LT(sum / n, 0.002);
  ReadOptions o;
  o.rigid_body_markers = {"hand_top", "hand_left", "missing_marker"};
  expect_error([&] { read_take(ft::test::fixture(kFix), o); }, {"missing_marker"});
}

TEST(QualisysTsv, ErrorsNameTheLine) {
  FT_REQUIRE_FIXTURE(kFix);
  const auto dir = ft::test::temp_dir();
  const std::string text = ft::test::read_text(ft::test::fixture(kFix));
  // Line 14 is the second data row; put a word into its first coordinate.
  size_t p = 0;
  for (int l = 1; l < 14; ++l) p = text.find('\n', p) + 1;
  std::string bad = text;
  const size_t c = bad.find('\t', bad.find('\t', p) + 1) + 1;
  bad.replace(c, 7, "oops123");
  ft::test::write_text(dir + "/bad.tsv", bad);
  expect_error([&] { read_qualisys_tsv(dir + "/bad.tsv"); }, {"bad.tsv", "line 14", "hand_top", "not a number"});
  // A row cut short.
  std::string cut = text.substr(0, p + 40);
  ft::test::write_text(dir + "/cut.tsv", cut);
  expect_error([&] { read_qualisys_tsv(dir + "/cut.tsv"); }, {"line 14", "row truncated"});
  // Whole rows missing.
  std::string fewer = text.substr(0, p);
  ft::test::write_text(dir + "/fewer.tsv", fewer);
  expect_error([&] { read_qualisys_tsv(dir + "/fewer.tsv"); }, {"NO_OF_FRAMES says 6000, found 1"});
  // A header that claims 10^12 frames: the reader reserves room for what the file can hold
  // (twice its rows at the first row's length), not for the claim, and says what it found.
  std::string claims = text;
  claims.replace(claims.find("NO_OF_FRAMES\t6000"), 17, "NO_OF_FRAMES\t1000000000000");
  ft::test::write_text(dir + "/claims.tsv", claims);
  expect_error([&] { read_qualisys_tsv(dir + "/claims.tsv"); }, {"NO_OF_FRAMES says 1000000000000, found 6000"});
  // Not a 3D export.
  std::string six = text;
  six.replace(six.find("DATA_INCLUDED\t3D"), 16, "DATA_INCLUDED\t6D");
  ft::test::write_text(dir + "/6d.tsv", six);
  expect_error([&] { read_qualisys_tsv(dir + "/6d.tsv"); }, {"DATA_INCLUDED is not 3D"});
}
