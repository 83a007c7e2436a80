// The C API with an adapted model (hand.json and calibration.json beside the networks): the
// kinematic fit onto the person's hand, as solve and serve run it, and what it refuses.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "fingertrack/fingertrack.h"
#include "fingertrack/io/bundle.h"
#include "fingertrack/sim/hand_fit.h"
#include "fingertrack/sim/motion.h"

#include "alloc_counter.h"  // libfingertrack's allocations counted too

namespace ft {
namespace {
namespace fs = std::filesystem;

// A copy of the default model with a person's hand and the calibration it lives in.
struct AdaptedDir {
  std::string dir;
  sim::HandParams hand;
  explicit AdaptedDir(const std::string& name, bool with_calibration = true) {
    dir = (fs::temp_directory_path() / ("ft_c_api_hand_" + name + "_" + std::to_string(::getpid()))).string();
    fs::remove_all(dir);
    fs::create_directories(dir);
    for (const char* f : {"model.json", "labeller.onnx", "pose.onnx", "centres.onnx"})
      fs::copy_file(std::string(FT_SOURCE_DIR) + "/models/default/" + f, dir + "/" + f);
    std::mt19937_64 rng(4242);
    sim::PopulationOptions po;
    po.side = Side::Right;
    hand = sim::sample_hand(rng, po);
    std::ofstream(dir + "/hand.json") << "{\"format\": \"fingertrack-hand-fit-1\", \"hand\": " << sim::hand_to_json(hand) << "}\n";
    if (with_calibration) write_calibration(dir + "/calibration.json", CalibrationFile{Pose{}, 0.17, Side::Right});
  }
  ~AdaptedDir() { fs::remove_all(dir); }
  // The model loaded and o set from its calibration; nullptr (a failure recorded) when not.
  ft_model* load(ft_options& o) const {
    ft_model* m = nullptr;
    if (ft_model_load(dir.c_str(), &m) != FT_OK) {
      ADD_FAILURE() << ft_last_error();
      return nullptr;
    }
    ft_default_options(&o);
    if (ft_model_calibration(m, &o) != FT_OK) ADD_FAILURE() << ft_last_error();
    return m;
  }
};

// Frames of the hand moving, the rigid body its hand frame: a tracker's output for each.
std::vector<ft_frame> run(ft_tracker* t, const sim::HandParams& h, int frames) {
  sim::MotionOptions mo;
  mo.seconds = frames / 120.0 + 0.1;
  mo.rate = 120;
  mo.seed = 9;
  const sim::Motion m = sim::generate_motion(h, mo);
  std::vector<ft_frame> out;
  const float pos[3] = {0.1f, 1.0f, -0.2f}, q[4] = {0, 0, 0, 1};
  for (int i = 0; i < frames; ++i) {
    const auto tips = sim::tip_markers(h, m.q[static_cast<size_t>(i)]);
    float mk[15];
    for (int f = 0; f < 5; ++f)
      for (int a = 0; a < 3; ++a) mk[3 * f + a] = static_cast<float>(tips[f][a]) + pos[a];
    ft_frame fr;
    EXPECT_EQ(ft_tracker_process(t, i / 120.0, 1, pos, q, mk, 5, &fr), FT_OK);
    out.push_back(fr);
  }
  return out;
}

// Mean |centre-to-centre distance - the hand's segment| over the fingers' three bones (m).
double bone_error(const ft_frame& fr, const sim::HandParams& h) {
  double e = 0;
  for (int f = 0; f < 5; ++f)
    for (int l = 0; l < 3; ++l) {
      const float* a = fr.centres + 3 * joint_index(f, l);
      const float* b = fr.centres + 3 * joint_index(f, l + 1);
      const double d = std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
      e += std::abs(d - h.seg[f][l]) / 15;
    }
  return e;
}

TEST(CApiHand, AnAdaptedModelsTrackerFitsItsJointsOntoThePersonsHand) {
  AdaptedDir d("fit");
  ft_model* m = nullptr;
  ASSERT_EQ(ft_model_load(d.dir.c_str(), &m), FT_OK) << ft_last_error();
  EXPECT_EQ(ft_model_has_hand(m), 1);
  ft_options o;
  ft_default_options(&o);
  o.left_hand = 1;  // the calibration says right
  ASSERT_EQ(ft_model_calibration(m, &o), FT_OK);
  EXPECT_EQ(o.left_hand, 0);
  EXPECT_FLOAT_EQ(o.scale, 0.17f);
  EXPECT_FLOAT_EQ(o.mount_xyzw[3], 1.f);
  ft_tracker* t = nullptr;
  ASSERT_EQ(ft_tracker_create_with_model(m, &o, &t), FT_OK);
  EXPECT_EQ(ft_tracker_kinematic_fit(t), 1);
  const auto fitted = run(t, d.hand, 120);
  // The same frames with the fit off: the networks' joints.
  ASSERT_EQ(ft_tracker_reset(t), FT_OK);
  ASSERT_EQ(ft_tracker_set_kinematic_fit(t, 0), FT_OK);
  EXPECT_EQ(ft_tracker_kinematic_fit(t), 0);
  const auto networks = run(t, d.hand, 120);
  double fit_err = 0, net_err = 0;
  for (int i = 20; i < 120; ++i) {
    ASSERT_EQ(fitted[i].flags & FT_FLAG_NOT_INITIALISED, 0u) << "frame " << i;
    EXPECT_EQ(fitted[i].has_centres, 1);
    fit_err += bone_error(fitted[i], d.hand) / 100;
    net_err += bone_error(networks[i], d.hand) / 100;
    // The tips stay as measured.
    for (int f = 0; f < 5; ++f)
      for (int a = 0; a < 3; ++a)
        EXPECT_NEAR(fitted[i].joints[3 * joint_index(f, kTipLevel) + a], networks[i].joints[3 * joint_index(f, kTipLevel) + a], 1e-6f);
  }
  std::printf("bones against the person's hand: fitted %.4f mm, networks %.4f mm\n", fit_err * 1000, net_err * 1000);
  EXPECT_LT(fit_err, 2e-5);  // the fitted hand's own bones, to float precision
  EXPECT_GT(net_err, 2e-4);  // the networks know the population, not this hand
  ASSERT_EQ(ft_tracker_set_kinematic_fit(t, 1), FT_OK);
  EXPECT_EQ(ft_tracker_kinematic_fit(t), 1);
  ft_tracker_free(t);
  ft_model_free(m);
}

TEST(CApiHand, AFittedFrameDoesNotAllocate) {
  AdaptedDir d("alloc");
  ft_options o;
  ft_model* m = d.load(o);
  ASSERT_NE(m, nullptr);
  ft_tracker* t = nullptr;
  const long at_create = g_allocs.load();
  ASSERT_EQ(ft_tracker_create_with_model(m, &o, &t), FT_OK);
  ASSERT_GT(g_allocs.load() - at_create, 0) << "the counter does not see the library's allocations";
  ASSERT_EQ(ft_tracker_kinematic_fit(t), 1);
  sim::MotionOptions mo;
  mo.seconds = 2;
  mo.rate = 120;
  const sim::Motion mot = sim::generate_motion(d.hand, mo);
  std::vector<std::array<float, 15>> frames(mot.q.size());
  for (size_t i = 0; i < frames.size(); ++i) {
    const auto tips = sim::tip_markers(d.hand, mot.q[i]);
    for (int f = 0; f < 5; ++f)
      for (int a = 0; a < 3; ++a) frames[i][3 * f + a] = static_cast<float>(tips[f][a]);
  }
  const float pos[3] = {0, 0, 0}, q[4] = {0, 0, 0, 1};
  ft_frame fr;
  for (int i = 0; i < 10; ++i) ASSERT_EQ(ft_tracker_process(t, i / 120.0, 1, pos, q, frames[i].data(), 5, &fr), FT_OK);
  const long before = g_allocs.load();
  int fitted = 0;
  for (size_t i = 10; i < frames.size(); ++i) {
    const int lost = i == frames.size() / 2;  // a frame without the body on the way
    ft_tracker_process(t, static_cast<double>(i) / 120.0, lost ? 0 : 1, pos, q, frames[i].data(), 5, &fr);
    fitted += (fr.flags & FT_FLAG_NOT_INITIALISED) == 0;
  }
  EXPECT_EQ(g_allocs.load() - before, 0) << "allocations over " << frames.size() - 10 << " frames";
  EXPECT_GT(fitted, static_cast<int>(frames.size()) - 20);
  ft_tracker_free(t);
  ft_model_free(m);
}

TEST(CApiHand, TheFitIsRefusedForAnotherSideOrMountingAndAModelWithoutAHand) {
  AdaptedDir d("refuse");
  ft_options o;
  ft_model* m = d.load(o);
  ASSERT_NE(m, nullptr);
  o.left_hand = 1;
  ft_tracker* t = nullptr;
  ASSERT_EQ(ft_tracker_create_with_model(m, &o, &t), FT_OK);
  EXPECT_EQ(ft_tracker_kinematic_fit(t), 0);  // off by default: the hand is a right one
  EXPECT_EQ(ft_tracker_set_kinematic_fit(t, 1), FT_ERROR_ARGUMENT);
  EXPECT_NE(std::string(ft_last_error()).find("fitted on a right hand, the tracker is for a left one"), std::string::npos) << ft_last_error();
  ft_tracker_free(t);
  o.left_hand = 0;
  o.mount_t[0] = 0.01f;
  ASSERT_EQ(ft_tracker_create_with_model(m, &o, &t), FT_OK);
  EXPECT_EQ(ft_tracker_kinematic_fit(t), 0);
  EXPECT_EQ(ft_tracker_set_kinematic_fit(t, 1), FT_ERROR_ARGUMENT);
  EXPECT_NE(std::string(ft_last_error()).find("calibration.json"), std::string::npos) << ft_last_error();
  ft_tracker_free(t);
  ft_model_free(m);

  // The default model: no hand, its calibration absent.
  ASSERT_EQ(ft_model_load((std::string(FT_SOURCE_DIR) + "/models/default").c_str(), &m), FT_OK);
  EXPECT_EQ(ft_model_has_hand(m), 0);
  EXPECT_EQ(ft_model_calibration(m, &o), FT_ERROR_MODEL);
  EXPECT_NE(std::string(ft_last_error()).find("calibration.json"), std::string::npos);
  ft_default_options(&o);
  ASSERT_EQ(ft_tracker_create_with_model(m, &o, &t), FT_OK);
  EXPECT_EQ(ft_tracker_kinematic_fit(t), 0);
  EXPECT_EQ(ft_tracker_set_kinematic_fit(t, 1), FT_ERROR_ARGUMENT);
  EXPECT_NE(std::string(ft_last_error()).find("no fitted hand"), std::string::npos) << ft_last_error();
  EXPECT_EQ(ft_tracker_set_kinematic_fit(t, 0), FT_OK);
  ft_tracker_free(t);
  ft_model_free(m);
}

TEST(CApiHand, AHandWithoutItsCalibrationOrABrokenOneIsAModelError) {
  {
    AdaptedDir d("nocal", false);
    ft_model* m = nullptr;
    EXPECT_EQ(ft_model_load(d.dir.c_str(), &m), FT_ERROR_MODEL);
    EXPECT_EQ(m, nullptr);
    EXPECT_NE(std::string(ft_last_error()).find("calibration.json"), std::string::npos) << ft_last_error();
  }
  {
    AdaptedDir d("broken");
    std::ofstream(d.dir + "/hand.json") << "{\"hand\": {\"side\": \"right\"}}\n";
    ft_tracker* t = nullptr;
    EXPECT_EQ(ft_tracker_create(d.dir.c_str(), nullptr, &t), FT_ERROR_MODEL);
    EXPECT_NE(std::string(ft_last_error()).find(d.dir + "/hand.json"), std::string::npos) << ft_last_error();
    std::ofstream(d.dir + "/hand.json") << "{\"hand\": ";
    EXPECT_EQ(ft_tracker_create(d.dir.c_str(), nullptr, &t), FT_ERROR_MODEL);
    EXPECT_NE(std::string(ft_last_error()).find("hand.json"), std::string::npos) << ft_last_error();
  }
}

}  // namespace
}  // namespace ft
