// Files an attacker or an accident hands the readers: special files, deep nesting, numbers
// out of range, malformed models and calibrations, ground truth of another take. Each must
// give an error that names the file and the place, never a crash, a hang or a silent result.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "fingertrack/io/bundle.h"
#include "fingertrack/io/bvh.h"
#include "fingertrack/io/formats.h"
#include "fingertrack/sim/capture.h"
#include "fingertrack/io/truth.h"
#include "test_util.h"

namespace ft {
namespace {

using test::expect_error;

TEST(HostileInput, SpecialFilesAreRefusedNotRead) {
  const auto dir = test::temp_dir();
  const std::string fifo = dir + "/take.csv";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  expect_error([&] { read_take(fifo); }, {fifo, "FIFO"});  // would block or read forever
  expect_error([&] { read_take("/dev/zero"); }, {"/dev/zero", "device"});
  expect_error([&] { read_c3d("/dev/zero"); }, {"/dev/zero", "device"});
  expect_error([&] { read_take(dir); }, {dir, "directory"});
  expect_error([&] { read_bvh(dir + "/none.bvh"); }, {"none.bvh", "cannot open"});
}

nlohmann::json default_model() {
  return nlohmann::json::parse(test::read_text(std::string(FT_SOURCE_DIR) + "/models/default/model.json"));
}
std::string write_model(const std::string& dir, const std::string& text) {
  std::filesystem::create_directories(dir);
  test::write_text(dir + "/model.json", text);
  return dir;
}

TEST(HostileInput, ModelBundleIsCheckedFieldByField) {
  const auto dir = test::temp_dir();
  EXPECT_NO_THROW(read_bundle(std::string(FT_SOURCE_DIR) + "/models/default"));
  // A directory where the file should be.
  std::filesystem::create_directories(dir + "/d/model.json");
  expect_error([&] { read_bundle(dir + "/d"); }, {"d/model.json", "directory"});
  // A number beyond double: named with its line.
  auto j = default_model();
  std::string text = j.dump(1);
  text.replace(text.find("\"default_scale_m\": ") + 19, 5, "1e999");
  expect_error([&] { read_bundle(write_model(dir + "/huge", text)); }, {"huge/model.json", "line ", "1e999"});
  // A bias that float cannot hold: infinite outputs on every frame.
  j = default_model();
  j["labeller"]["layers"][0]["b"][3] = 1e308;
  expect_error([&] { read_bundle(write_model(dir + "/inf", j.dump())); }, {"inf/model.json", "labeller.layers[0].b[3]", "finite 32-bit"});
  j = default_model();
  j["pose"]["layers"][2]["w"][10] = 3e7;
  expect_error([&] { read_bundle(write_model(dir + "/big", j.dump())); }, {"pose.layers[2].w[10]", "magnitude"});
  j = default_model();
  j["pose"]["layers"][1]["w"].erase(0);
  expect_error([&] { read_bundle(write_model(dir + "/short", j.dump())); }, {"pose.layers[1].w", "expected 4096"});
  j = default_model();
  j["pose"]["layers"][1]["in"] = 63;
  expect_error([&] { read_bundle(write_model(dir + "/chain", j.dump())); }, {"pose.layers[1].in"});
  j = default_model();
  j["labeller"]["activation"] = "swish";
  expect_error([&] { read_bundle(write_model(dir + "/act", j.dump())); }, {"labeller.activation", "swish"});
  j = default_model();
  j["labeller"]["kind"] = 3;
  expect_error([&] { read_bundle(write_model(dir + "/kind", j.dump())); }, {"labeller.kind", "expected a string"});
  j = default_model();
  j.erase("pose");
  expect_error([&] { read_bundle(write_model(dir + "/nopose", j.dump())); }, {"key 'pose' is missing"});
  expect_error([&] { read_bundle(write_model(dir + "/syntax", "{\n  \"format\": \"fingertrack-model 1\",\n  \"features\" \"x\"\n}")); },
               {"syntax/model.json", "line 3"});
}

TEST(HostileInput, CalibrationIsCheckedFieldByField) {
  const auto dir = test::temp_dir();
  auto cal = [&](const std::string& q, const std::string& extra = "") {
    const std::string p = dir + "/c.json";
    test::write_text(p, "{\"hand_T_body\": {\"q_xyzw\": " + q + ", \"t\": [0.01, 0, 0]}, \"scale_m\": 0.15" + extra + "}");
    return p;
  };
  const auto ok = read_calibration(cal("[0, 0, 0, 1]", ", \"side\": \"left\""));
  EXPECT_EQ(ok.side, Side::Left);
  EXPECT_NEAR(ok.hand_T_body.t.x(), 0.01, 1e-12);
  expect_error([&] { read_calibration(cal("[0, 0, 0, 0]")); }, {"c.json", "hand_T_body.q_xyzw", "unit quaternion"});
  expect_error([&] { read_calibration(cal("[1e300, 0, 0, 0]")); }, {"hand_T_body.q_xyzw[0]", "outside"});
  expect_error([&] { read_calibration(cal("[0, 0, 0, 1, 0]")); }, {"hand_T_body.q_xyzw", "5 elements, expected 4"});
  expect_error([&] { read_calibration(cal("[0, 0, \"a\", 1]")); }, {"hand_T_body.q_xyzw[2]", "expected a number"});
  expect_error([&] { read_calibration(cal("[0, 0, 0, 1]", ", \"side\": \"up\"")); }, {"key 'side'", "'up' is not one of left, right"});
  test::write_text(dir + "/s.json", "{\"hand_T_body\": {\"q_xyzw\": [0,0,0,1], \"t\": [0,0,0]}, \"scale_m\": -1}");
  expect_error([&] { read_calibration(dir + "/s.json"); }, {"s.json", "scale_m"});
  test::write_text(dir + "/m.json", "{\"scale_m\": 0.15}");
  expect_error([&] { read_calibration(dir + "/m.json"); }, {"m.json", "key 'hand_T_body' is missing"});
}

// 50,000 nested joints: a recursive parser overflows the stack near 17,000.
std::string nested_bvh(size_t depth) {
  std::string s = "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 3 Xposition Yposition Zposition\n";
  for (size_t i = 0; i < depth; ++i) s += "JOINT j" + std::to_string(i) + "\n{\nOFFSET 0 0.1 0\nCHANNELS 0\n";
  for (size_t i = 0; i <= depth; ++i) s += "}\n";
  s += "MOTION\nFrames: 1\nFrame Time: 0.01\n0 0 0\n";
  return s;
}

TEST(HostileInput, DeeplyNestedBvhParsesWithoutRecursion) {
  const auto dir = test::temp_dir();
  test::write_text(dir + "/deep.bvh", nested_bvh(50000));
  const Bvh b = read_bvh(dir + "/deep.bvh");
  ASSERT_EQ(b.joints.size(), 50001u);
  EXPECT_EQ(b.joints.back().parent, 49999);
  EXPECT_EQ(b.joints.back().name, "j49999");
  test::write_text(dir + "/deeper.bvh", nested_bvh(100000));
  expect_error([&] { read_bvh(dir + "/deeper.bvh"); }, {"deeper.bvh", "line ", "more than 100000 joints"});
  std::string s = nested_bvh(2);
  s.replace(s.find("Frames: 1"), 9, "Frames: 1e300");
  test::write_text(dir + "/frames.bvh", s);
  expect_error([&] { read_bvh(dir + "/frames.bvh"); }, {"frames.bvh", "Frames:"});
  s = nested_bvh(2) + "0 0 0\n";
  test::write_text(dir + "/rows.bvh", s);
  expect_error([&] { read_bvh(dir + "/rows.bvh"); }, {"rows.bvh", "more motion rows than the 1"});
}

Take small_take(uint64_t seed) {
  sim::SynthOptions o;
  o.motion.seconds = 0.5;
  o.motion.seed = seed;
  o.capture.layout = Layout::Live5;
  o.capture.seed = seed;
  return sim::synthesize(o).capture.take;
}

// synth -o x.c3d then -o x.csv used to share x.truth.*; a replaced take kept the old truth.
TEST(HostileInput, GroundTruthBelongsToItsTake) {
  const auto dir = test::temp_dir();
  sim::SynthOptions o;
  o.motion.seconds = 0.5;
  o.capture.layout = Layout::Live5;
  const auto a = sim::synthesize(o);
  o.motion.seed = 9;
  const auto b = sim::synthesize(o);
  write_take(dir + "/x.c3d", a.capture.take);
  write_truth(dir + "/x.c3d", a.capture.truth);
  write_take(dir + "/x.csv", b.capture.take);
  write_truth(dir + "/x.csv", b.capture.truth);
  EXPECT_EQ(truth_json_path(dir + "/x.c3d"), dir + "/x.c3d.truth.json");
  EXPECT_EQ(read_truth(dir + "/x.c3d").dof, read_truth(dir + "/x.c3d").dof);
  EXPECT_NE(read_truth(dir + "/x.c3d").dof, read_truth(dir + "/x.csv").dof);
  // The take replaced by another one: its old truth is refused.
  write_take(dir + "/x.c3d", small_take(11));
  expect_error([&] { read_truth(dir + "/x.c3d"); }, {"x.c3d.truth.json", "belongs to another take"});
  // A truth file without a take cannot be written.
  expect_error([&] { write_truth(dir + "/none.c3d", a.capture.truth); }, {"none.c3d"});
}

}  // namespace
}  // namespace ft
