#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <random>
#include <stdexcept>
#include <string>

#include "fingertrack/sim/hand_fit.h"
#include "fingertrack/sim/motion.h"
#include "fingertrack/sim/poses.h"

namespace ft::sim {
namespace {

// Tips of a simulated hand moving through the motion library, in its hand frame, with noise.
std::vector<std::array<Vec3, 5>> tips_of(const HandParams& h, double seconds, uint64_t seed, double noise = 0.0003, double grasps = 0.3,
                                        bool protocol = false) {
  MotionOptions mo;
  mo.protocol = protocol;
  mo.seconds = seconds;
  mo.rate = 120;
  mo.seed = seed;
  mo.grasp_share = grasps;
  const Motion m = generate_motion(h, mo);
  std::mt19937_64 rng(seed + 1);
  std::normal_distribution<double> n(0, noise);
  std::vector<std::array<Vec3, 5>> out;
  for (const auto& q : m.q) {
    auto t = tip_markers(h, q);
    for (auto& p : t) p += Vec3(n(rng), n(rng), n(rng));
    out.push_back(t);
  }
  return out;
}

double finger_length(const HandParams& h, int f) { return h.seg[f][0] + h.seg[f][1] + h.seg[f][2]; }

// The i-th unseen hand of a test: drawn from seed, right and left in turn, with markers of the
// given diameter (m).
HandParams unseen_hand(uint64_t seed, int i, double marker_diameter = PopulationOptions{}.marker_diameter) {
  std::mt19937_64 rng(seed);
  PopulationOptions po;
  po.side = i % 2 ? Side::Left : Side::Right;
  po.marker_diameter = marker_diameter;
  return sample_hand(rng, po);
}

TEST(HandFit, FindsTheLengthsOfUnseenHandsOfBothSides) {
  double worst_seg = 0, sum_seg = 0, worst_len = 0, bias_len = 0;
  int n_seg = 0;
  for (int i = 0; i < 4; ++i) {
    const HandParams truth = unseen_hand(7000 + i, i);
    HandFitOptions fo;
    const HandFit fit = fit_hand(tips_of(truth, 30, 50 + i), truth.side, fo);
    const HandParams nominal = nominal_hand(0.180, truth.side);
    std::printf("hand %d (%s, %.1f cm): fitted %.1f cm, rms %.2f mm, %d iterations, %.2f s\n", i, std::string(side_name(truth.side)).c_str(),
                truth.hand_length * 100, fit.hand.hand_length * 100, fit.rms_m * 1000, fit.iterations, fit.seconds);
    for (int f = 0; f < kFingers; ++f) {
      std::printf("  %-6s length true %.1f fitted %.1f (nominal %.1f) mm; segments", std::string(finger_name(f)).c_str(), finger_length(truth, f) * 1000,
                  finger_length(fit.hand, f) * 1000, finger_length(nominal, f) * 1000);
      for (int k = 0; k < 3; ++k) {
        const double e = std::abs(fit.hand.seg[f][k] - truth.seg[f][k]);
        std::printf(" %+.1f", (fit.hand.seg[f][k] - truth.seg[f][k]) * 1000);
        worst_seg = std::max(worst_seg, e);
        sum_seg += e;
        ++n_seg;
      }
      std::printf(" mm\n");
      worst_len = std::max(worst_len, std::abs(finger_length(fit.hand, f) - finger_length(truth, f)));
      bias_len += (finger_length(fit.hand, f) - finger_length(truth, f)) / 20;
    }
    EXPECT_EQ(fit.hand.side, truth.side);
    EXPECT_LT(fit.rms_m, 0.002);
  }
  std::printf("segments: mean error %.2f mm, worst %.2f mm; finger lengths worst %.2f mm, mean signed %+.2f mm\n", sum_seg / n_seg * 1000,
              worst_seg * 1000, worst_len * 1000, bias_len * 1000);
  EXPECT_LT(worst_seg, 0.003);
}

// The skin markers (tips left out: measured, not predicted) of a fitted hand against the person's
// over five poses of the library, mean distance (m).
double skin_marker_error(const HandParams& truth, const HandParams& fitted) {
  const auto lib = key_poses(truth);
  double e = 0;
  int n = 0;
  for (const char* name : {"flat", "spread", "fist", "pinch_index", "cylinder"}) {
    const KeyPose* k = find_key_pose(lib, name);
    if (!k) throw std::logic_error(std::string("no key pose ") + name);
    std::array<std::array<Vec3, kJoints>, 2> m;
    const HandParams* hs[2] = {&truth, &fitted};
    for (int h = 0; h < 2; ++h) {
      HandState st;
      forward_kinematics(*hs[h], k->q, st);
      skin_markers(*hs[h], st, {}, m[static_cast<size_t>(h)]);
    }
    for (int j = 0; j < kJoints; ++j)
      if (joint_level(j) != kTipLevel) e += (m[1][j] - m[0][j]).norm(), ++n;
  }
  return e / n;
}

// The recording protocol of docs/adapt.md (sim::adapt_protocol, then free motion) against 30 s of
// free motion of the same hands: its knuckle bends with straight fingers swing each tip about its
// knuckle, which a shorter finger on a knuckle farther out cannot follow, so the knuckles and
// lengths that the free motion trades against each other come out nearer the person's.
TEST(HandFit, TheRecordingProtocolPlacesTheJointsNearerThanFreeMotion) {
  double free_err = 0, protocol_err = 0, free_bias = 0, protocol_bias = 0;
  const int hands = 4;
  for (int i = 0; i < hands; ++i) {
    const HandParams truth = unseen_hand(7300 + i, i);
    HandFitOptions free_opt, protocol_opt;
    protocol_opt.frames = 600;  // what docs/adapt.md asks for with the protocol (--fit-frames 600)
    const HandFit a = fit_hand(tips_of(truth, 30, 90 + i), truth.side, free_opt);
    const HandFit b = fit_hand(tips_of(truth, 30, 90 + i, 0.0003, 0.3, true), truth.side, protocol_opt);
    const double ea = skin_marker_error(truth, a.hand), eb = skin_marker_error(truth, b.hand);
    double ba = 0, bb = 0;  // the fingers' mean signed length error
    for (int f = 1; f < kFingers; ++f)
      ba += (finger_length(a.hand, f) - finger_length(truth, f)) / 4, bb += (finger_length(b.hand, f) - finger_length(truth, f)) / 4;
    std::printf("hand %d: skin markers %.2f mm off from free motion, %.2f mm from the protocol; fingers %+.2f / %+.2f mm long\n", i,
                ea * 1000, eb * 1000, ba * 1000, bb * 1000);
    free_err += ea / hands, protocol_err += eb / hands, free_bias += ba / hands, protocol_bias += bb / hands;
  }
  std::printf("mean: skin markers %.2f mm (free) / %.2f mm (protocol); fingers %+.2f / %+.2f mm\n", free_err * 1000, protocol_err * 1000,
              free_bias * 1000, protocol_bias * 1000);
  EXPECT_LT(protocol_err, 0.93 * free_err);  // 0.88 x when written
}

// A lab's larger markers (12 mm, a glove's) sit 4 mm farther off the bones than the 4 mm the fit
// assumes unless told. Told, the fitted hand's markers are where the person's are and its
// segments as well found as with small markers; not told, every marker the fitted hand puts
// out is millimetres off (end to end: docs/adapt.md, "Larger markers").
TEST(HandFit, TheMarkersDiameterGivenFindsTheMarkersOfAHandWithLargeMarkers) {
  double told = 0, untold = 0, worst_seg = 0;
  for (int i = 0; i < 4; ++i) {
    const HandParams truth = unseen_hand(7200 + i, i, 0.012);
    const auto tips = tips_of(truth, 30, 60 + i);
    HandFitOptions right, wrong;
    right.marker_radius = 0.006;
    const HandFit a = fit_hand(tips, truth.side, right), b = fit_hand(tips, truth.side, wrong);
    EXPECT_DOUBLE_EQ(a.hand.marker_radius, 0.006);
    EXPECT_DOUBLE_EQ(b.hand.marker_radius, 0.002);
    EXPECT_DOUBLE_EQ(hand_of_theta(a, a.theta).marker_radius, 0.006);  // the hands simulated around the fit keep it
    if (i == 0) {
      HandFitOptions none;
      none.marker_radius = 0;
      EXPECT_THROW(fit_hand(tips, truth.side, none), std::invalid_argument);
    }
    // The skin markers of each fitted hand against the person's, over poses of the library.
    const double ea = skin_marker_error(truth, a.hand), eb = skin_marker_error(truth, b.hand);
    for (int f = 0; f < kFingers; ++f)
      for (int k = 0; k < 3; ++k) worst_seg = std::max(worst_seg, std::abs(a.hand.seg[f][k] - truth.seg[f][k]));
    std::printf("hand %d: skin markers %.2f mm off told the markers' size, %.2f mm not told\n", i, ea * 1000, eb * 1000);
    told += ea / 4, untold += eb / 4;
  }
  std::printf("mean: %.2f mm told, %.2f mm not told; segments told: worst %.2f mm\n", told * 1000, untold * 1000, worst_seg * 1000);
  EXPECT_LT(told, 0.6 * untold);
  EXPECT_LT(worst_seg, 0.004);  // small markers: 4.0 mm the worst of 180 (docs/adapt.md)
}

// Many frames of grasps only: every finger of every frame reaches its tip (none left on a poor
// branch of its angles, which a residual of millimetres in a few frames would say).
TEST(HandFit, NoFrameIsLeftOnAPoorBranchOfItsAngles) {
  for (int i = 0; i < 3; ++i) {
    const HandParams truth = unseen_hand(7100 + i, i);
    HandFitOptions fo;
    fo.frames = 1200;
    const HandFit fit = fit_hand(tips_of(truth, 40, 80 + i, 0.0003, 1.0), truth.side, fo);
    std::printf("hand %d: %zu frames, tips %.2f mm rms, %.2f mm median, %.2f s\n", i, fit.frames_used, fit.rms_m * 1000, fit.median_m * 1000, fit.seconds);
    EXPECT_LT(fit.rms_m, 0.0006) << "hand " << i;
  }
}

}  // namespace
}  // namespace ft::sim
