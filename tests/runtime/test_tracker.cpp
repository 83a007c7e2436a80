// Replacing the global allocator confuses GCC's new/delete pairing check.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#include <gtest/gtest.h>

#include <thread>

#include <random>
#include <set>

#include <atomic>
#include <cstdlib>
#include <new>

#include "fingertrack/io/bundle.h"
#include "fingertrack/core/features.h"
#include "fingertrack/sim/capture.h"
#include "fingertrack/sim/kinematic_fit.h"
#include "fingertrack/sim/motion.h"
#include "fingertrack/core/topology.h"
#include "fingertrack/runtime/lagged_tracker.h"
#include "fingertrack/runtime/tracker.h"
#include "runtime/kernels.h"
#include "golden.h"
#include "test_util.h"

#include "alloc_counter.h"
#include "live_takes.h"

using namespace ft;
using ft::test::live_take;

namespace {
const ModelBundle& model() {
  static const ModelBundle b = read_bundle(std::string(FT_SOURCE_DIR) + "/models/default");
  return b;
}

struct Run {
  double mm_per_joint = 0, label_acc = 0;
  double jitter_mm = 0;  // mean |second difference| of the predicted joints relative to the rigid body
  size_t frames = 0, nan = 0;
  uint32_t flags_seen = 0;
};

// Runs the tracker over a simulated live5 take and scores it against the ground truth.
Run track(const sim::Synth& s, TrackerConfig cfg, const std::function<void(size_t, std::vector<float>&)>& edit = nullptr) {
  const auto& t = s.capture.take;
  const auto& truth = s.capture.truth;
  cfg.side = s.hand.side;
  Tracker tr(model(), cfg);
  std::vector<float> buf;
  std::vector<std::string> names;
  const auto& body = t.rigid_bodies[0];
  Run r;
  double err = 0, jit = 0;
  size_t nj = 0, right = 0, labelled = 0, njit = 0;
  const auto& pj = predicted_joints();
  std::array<std::array<Vec3, 15>, 3> hist{};  // the last three frames, body frame
  size_t run_len = 0;
  for (size_t f = 0; f < t.frames; ++f) {
    buf.clear();
    names.clear();
    for (const auto& m : t.markers)
      if (!m.labelled && finite(m.p[f])) {
        buf.insert(buf.end(), {float(m.p[f].x()), float(m.p[f].y()), float(m.p[f].z())});
        names.push_back(m.name);
      }
    if (edit) edit(f, buf);
    FrameInput in{f / t.rate, body.valid[f] != 0, body.world_T_body[f], buf.data(), static_cast<int>(buf.size() / 3)};
    FrameOutput out;
    tr.process(in, out);
    r.flags_seen |= out.flags;
    for (const auto& j : out.joints) r.nan += !j.allFinite();
    if (out.flags & (kFlagNotInitialised | kFlagBodyLost)) {
      run_len = 0;
      continue;
    }
    ++r.frames;
    const Pose bh = body.world_T_body[f].inverse();
    hist[0] = hist[1], hist[1] = hist[2];
    for (int k = 0; k < 15; ++k) hist[2][k] = bh * out.joints[pj[k]].cast<double>();
    if (++run_len >= 3)
      for (int k = 0; k < 15; ++k) jit += (hist[2][k] - 2 * hist[1][k] + hist[0][k]).norm(), ++njit;
    for (int k = 0; k < 15; ++k) {
      const auto& tm = truth.points.markers[*truth.points.find_marker("TM_" + joint_name(pj[k]))];
      err += (out.joints[pj[k]].cast<double>() - tm.p[f]).norm();
      ++nj;
    }
    for (int fi = 0; fi < 5; ++fi) {
      const int mi = out.marker_of_finger[fi];
      if (mi < 0 || mi >= static_cast<int>(names.size())) continue;
      ++labelled;
      right += truth.labels.at(names[mi]) == joint_name(joint_index(fi, kTipLevel));
    }
  }
  r.mm_per_joint = nj ? err / nj * 1000 : 0;
  r.jitter_mm = njit ? jit / njit * 1000 : 0;
  r.label_acc = labelled ? static_cast<double>(right) / labelled : 0;
  return r;
}

// Frame f of a take as the tracker gets it: its unlabelled markers (into m, reserved by the
// caller so that nothing allocates) and its first rigid body.
FrameInput cloud_frame(const Take& t, size_t f, std::vector<float>& m) {
  m.clear();
  for (const auto& mk : t.markers)
    if (!mk.labelled && finite(mk.p[f])) m.insert(m.end(), {float(mk.p[f].x()), float(mk.p[f].y()), float(mk.p[f].z())});
  return FrameInput{f / t.rate, t.rigid_bodies[0].valid[f] != 0, t.rigid_bodies[0].world_T_body[f], m.data(), static_cast<int>(m.size() / 3)};
}
}  // namespace

// Agreement within 1e-5 (pose: relative for outputs larger than 1; labeller: relative to the
// sample's largest logit) with LibTorch's outputs stored in tests/data/runtime_golden.json
// (test_train checks those against LibTorch; this test links no LibTorch).
TEST(Tracker, GoldenAgainstLibTorchOnStoredInputs) {
  const test::Golden g = test::read_golden(test::golden_path());
  ASSERT_EQ(g.model_fingerprint, test::file_fingerprint(std::string(FT_SOURCE_DIR) + "/models/default/model.json"))
      << "golden data of another model: regenerate them (tests/golden.h)";
  ASSERT_EQ(g.tips.size(), 100u);
  Tracker tr(model(), TrackerConfig{});
  const float sc = static_cast<float>(g.scale);
  for (size_t n = 0; n < g.tips.size(); ++n) {
    const long i = static_cast<long>(n);
    std::array<Eigen::Vector3f, 15> j;
    tr.pose_only(g.tips[n], sc, j);
    for (int k = 0; k < 15; ++k)
      for (int a = 0; a < 3; ++a) ASSERT_NEAR(j[k][a] / sc, g.pose(3 * k + a, i), 1e-5 * std::max(1.0f, std::abs(g.pose(3 * k + a, i))));
    float raw[25];
    tr.labeller_only(g.tips[n], sc, raw);
    // The labeller's logits reach ~30: float rounding of the large activations carries through
    // the layers into every output of that sample, so relative to the sample's largest logit.
    const int nk = labeller_outputs(model().labeller_kind);
    const float big = std::max(1.0f, g.labeller.col(i).head(nk).cwiseAbs().maxCoeff());
    for (int k = 0; k < nk; ++k) ASSERT_NEAR(raw[k], g.labeller(k, i), 1e-5 * big) << "sample " << n << ", output " << k;
  }
}

// Batch solving gives what one frame at a time gives (labels equal, joints within 1e-5 m: only
// the summation order of the matrix products differs), without allocating; with the labeller
// once (the default) and in five orders.
TEST(Tracker, NetworksBatchMatchesOneAtATime) {
  const auto s = live_take(4243, 2, Side::Right, 0, 0);
  const auto& truth = s.capture.truth.points;
  const int n = 150;  // two full batches of 64 and a short one
  std::vector<std::array<Eigen::Vector3f, 5>> cand(n);
  std::mt19937 rng(3);
  for (int i = 0; i < n; ++i) {
    const Pose h = s.motion.world_T_hand[static_cast<size_t>(i) * 3].inverse();
    for (int f = 0; f < 5; ++f)
      cand[i][f] = (h * truth.markers[*truth.find_marker("TM_" + joint_name(joint_index(f, 3)))].p[static_cast<size_t>(i) * 3]).cast<float>();
    std::shuffle(cand[i].begin(), cand[i].end(), rng);
  }
  const float scale = static_cast<float>(model().default_scale);
  for (int orders : {1, 5}) {
    TrackerConfig cfg;
    cfg.labeller_orders = orders;
    Tracker tr(model(), cfg);
    std::vector<Labels> lb(n);
    std::vector<std::array<Eigen::Vector3f, 15>> jb(n);
    const long before = g_allocs.load();
    tr.networks_batch(cand.data(), n, scale, lb.data(), jb.data());
    EXPECT_EQ(g_allocs.load() - before, 0);
    for (int i = 0; i < n; ++i) {
      Labels l;
      std::array<Eigen::Vector3f, 15> j;
      tr.networks(cand[i], scale, l, j);
      EXPECT_EQ(l.finger_of_slot, lb[i].finger_of_slot) << orders << " orders, frame " << i;
      for (int k = 0; k < 5; ++k) EXPECT_NEAR(l.confidence[k], lb[i].confidence[k], 1e-5f) << orders << " orders, frame " << i;
      for (int k = 0; k < 15; ++k) EXPECT_LT((j[k] - jb[i][k]).cwiseAbs().maxCoeff(), 1e-5f) << orders << " orders, frame " << i << " " << k;
    }
  }
}

// The labeller in five orders (TrackerConfig::labeller_orders): the mean of each slot's
// log-probabilities over the five cyclic shifts of the candidates sorted by azimuth, so the
// same logits, slot for slot, whatever order the candidates come in (all 120 of a frame's).
TEST(Tracker, TheLabellerInFiveOrdersIsTheSameInAnyOrder) {
  const test::Golden g = test::read_golden(test::golden_path());
  const float sc = static_cast<float>(g.scale);
  TrackerConfig five_cfg;
  five_cfg.labeller_orders = 5;
  Tracker five(model(), five_cfg);
  Tracker one(model(), TrackerConfig{});
  ASSERT_EQ(one.config().labeller_orders, 1);
  int order_mattered = 0;
  for (size_t n = 0; n < g.tips.size(); n += 10) {
    const auto& c = g.tips[n];
    // By hand: the azimuth order, its shifts through the network once, log-softmax rows averaged.
    std::array<int, 5> ord{0, 1, 2, 3, 4};
    std::stable_sort(ord.begin(), ord.end(), [&](int a, int b) { return std::atan2(c[a].z(), c[a].x()) < std::atan2(c[b].z(), c[b].x()); });
    std::array<float, 25> want{};
    for (int o = 0; o < 5; ++o) {
      std::array<Eigen::Vector3f, 5> co;
      for (int q = 0; q < 5; ++q) co[q] = c[ord[(q + o) % 5]];
      float raw[25];
      one.labeller_only(co, sc, raw);
      for (int q = 0; q < 5; ++q) {
        double lse = 0;
        for (int f = 0; f < 5; ++f) lse += std::exp(double{raw[5 * q + f]});
        for (int f = 0; f < 5; ++f) want[5 * ord[(q + o) % 5] + f] += static_cast<float>((raw[5 * q + f] - std::log(lse)) / 5);
      }
    }
    float got[25];
    five.labeller_logits(c, sc, got);
    for (int k = 0; k < 25; ++k) ASSERT_NEAR(got[k], want[k], 1e-4f * std::max(1.0f, std::abs(want[k]))) << "sample " << n << ", output " << k;
    // Every order of the candidates: the same logits, moved with the candidates.
    std::array<int, 5> p{0, 1, 2, 3, 4};
    std::set<std::array<int, 5>> one_labels;
    do {
      std::array<Eigen::Vector3f, 5> cp;
      for (int q = 0; q < 5; ++q) cp[q] = c[p[q]];
      float z[25];
      five.labeller_logits(cp, sc, z);
      for (int q = 0; q < 5; ++q)
        for (int f = 0; f < 5; ++f) ASSERT_NEAR(z[5 * q + f], got[5 * p[q] + f], 1e-5f * std::max(1.0f, std::abs(got[5 * p[q] + f])));
      float raw[25];
      one.labeller_only(cp, sc, raw);
      const Labels l = decode_labels(model().labeller_kind, raw);
      std::array<int, 5> finger_of_candidate{};
      for (int q = 0; q < 5; ++q) finger_of_candidate[p[q]] = l.finger_of_slot[q];
      one_labels.insert(finger_of_candidate);
    } while (std::next_permutation(p.begin(), p.end()));
    order_mattered += one_labels.size() > 1;
  }
  RecordProperty("samples_whose_labels_one_order_changes", order_mattered);
}

TEST(Tracker, RefusesOtherLabellerOrders) {
  TrackerConfig cfg;
  cfg.labeller_orders = 3;
  EXPECT_THROW(Tracker(model(), cfg), std::invalid_argument);
}

TEST(Tracker, Avx512KernelsAgreeWithPlainProducts) {
  // Chosen at run time by CPUID, also in the default build: on a CPU with AVX-512 they must be
  // in use, and every shape they take must give W x + b.
  RecordProperty("batch_instruction_set", Tracker::batch_instruction_set());
#if defined(__x86_64__)
  __builtin_cpu_init();
  if (!__builtin_cpu_supports("avx512f")) GTEST_SKIP() << "this CPU has no AVX-512";
#else
  GTEST_SKIP() << "not x86-64";
#endif
  EXPECT_STREQ(Tracker::batch_instruction_set(), "avx512");
  std::mt19937 rng(9);
  std::normal_distribution<float> nd;
  for (auto [rows, cols] : {std::pair{64, 15}, {64, 64}, {16, 64}, {32, 64}, {48, 64}}) {
    const int frames = 12;
    Eigen::MatrixXf w(rows, cols), x(cols, frames), y(rows, frames);
    Eigen::VectorXf b(rows);
    auto fill = [&](float* p, long n) {
      for (long i = 0; i < n; ++i) p[i] = nd(rng);
    };
    fill(w.data(), w.size()), fill(x.data(), x.size()), fill(b.data(), b.size());
    ASSERT_TRUE(kernels::dense_batch_avx512(w.data(), b.data(), x.data(), y.data(), rows, cols, frames)) << rows << "x" << cols;
    const Eigen::MatrixXf want = (w * x).colwise() + b;
    EXPECT_LT((y - want).cwiseAbs().maxCoeff(), 1e-4f) << rows << "x" << cols;
  }
  Eigen::MatrixXf w(40, 64), x(64, 4), y(40, 4);
  Eigen::VectorXf b(40);
  EXPECT_FALSE(kernels::dense_batch_avx512(w.data(), b.data(), x.data(), y.data(), 40, 64, 4));  // not a shape it has
  EXPECT_FALSE(kernels::dense_batch_avx512(w.data(), b.data(), x.data(), y.data(), 64, 64, 3));  // frames not a multiple of 4
  // ELU: the values of the Eigen path that training and evaluation use, over the whole range.
  Eigen::VectorXf e = Eigen::VectorXf::LinSpaced(4096, -100.0f, 20.0f), want = e;
  apply_activation(Activation::Elu, want);
  ASSERT_TRUE(kernels::elu_avx512(e.data(), static_cast<int>(e.size())));
  for (long i = 0; i < e.size(); ++i) EXPECT_NEAR(e[i], want[i], 1e-7f * std::max(1.0f, std::abs(want[i]))) << i;
  EXPECT_FALSE(kernels::elu_avx512(e.data(), 15));
}

TEST(Tracker, PerFramePathDoesNotAllocate) {
  const auto s = live_take(77, 3);
  const auto& t = s.capture.take;
  std::vector<std::vector<float>> frames(t.frames);
  for (size_t f = 0; f < t.frames; ++f)
    for (const auto& m : t.markers)
      if (!m.labelled && finite(m.p[f])) frames[f].insert(frames[f].end(), {float(m.p[f].x()), float(m.p[f].y()), float(m.p[f].z())});
  for (int orders : {1, 5}) {  // the labeller once (the default) and in five orders
    TrackerConfig cfg;
    cfg.labeller_orders = orders;
    Tracker tr(model(), cfg);
    FrameOutput out;
    const long before = g_allocs.load();
    for (size_t f = 0; f < t.frames; ++f) {
      FrameInput in{f / t.rate, t.rigid_bodies[0].valid[f] != 0, t.rigid_bodies[0].world_T_body[f], frames[f].data(),
                    static_cast<int>(frames[f].size() / 3)};
      tr.process(in, out);
    }
    EXPECT_EQ(g_allocs.load() - before, 0) << orders << " orders";
  }
}

// warm() between frames (what a busy-polling serve does) changes nothing a frame returns, and
// allocates nothing either.
TEST(Tracker, WarmBetweenFramesChangesNoOutput) {
  const auto s = live_take(78, 3);
  const auto& t = s.capture.take;
  TrackerConfig cfg;
  cfg.smoothing = true;  // the filter's state must not move either
  Tracker plain(model(), cfg), warmed(model(), cfg);
  std::vector<float> m;
  m.reserve(3 * t.markers.size());
  FrameOutput a, b;
  size_t compared = 0;
  const long before = g_allocs.load();
  for (size_t f = 0; f < t.frames; ++f) {
    const FrameInput in = cloud_frame(t, f, m);
    plain.process(in, a);
    for (int k = 0; k < 1 + static_cast<int>(f % 3); ++k) warmed.warm();
    warmed.process(in, b);
    ASSERT_EQ(a.flags, b.flags) << "frame " << f;
    ASSERT_EQ(a.marker_of_finger, b.marker_of_finger) << "frame " << f;
    ASSERT_EQ(a.confidence, b.confidence) << "frame " << f;
    for (int j = 0; j < 20; ++j) ASSERT_EQ(a.joints[j], b.joints[j]) << "frame " << f << " joint " << j;
    ++compared;
  }
  EXPECT_EQ(g_allocs.load() - before, 0);
  EXPECT_EQ(compared, t.frames);
}

// The passes that need only the labels skip the pose networks; the tracker's labels, its
// evidence and everything it decides go on exactly as with process(), frame after frame
// (occlusions, ghosts, a left hand), and without allocating.
TEST(Tracker, LabelsOnlyGoOnExactlyAsProcess) {
  for (const Side side : {Side::Right, Side::Left}) {
    const auto s = live_take(79, 4, side, 1.0, 1.0);
    const auto& t = s.capture.take;
    TrackerConfig cfg;
    cfg.side = side;
    cfg.smoothing = true;
    Tracker full(model(), cfg), labels(model(), cfg);
    std::vector<float> m;
    m.reserve(3 * t.markers.size());
    FrameOutput a, b;
    const uint32_t pose_flags = kFlagOutOfRange | kFlagLowConfidence;
    size_t labelled = 0;
    const long before = g_allocs.load();
    for (size_t f = 0; f < t.frames; ++f) {
      const FrameInput in = cloud_frame(t, f, m);
      full.process(in, a);
      labels.process_labels(in, b);
      ASSERT_EQ(a.flags & ~pose_flags, b.flags & ~pose_flags) << "frame " << f;
      ASSERT_EQ(a.marker_of_finger, b.marker_of_finger) << "frame " << f;
      ASSERT_EQ(a.confidence, b.confidence) << "frame " << f;
      const LabelStep &x = full.last_label_step(), &y = labels.last_label_step();
      ASSERT_EQ(x.observed, y.observed) << "frame " << f;
      ASSERT_EQ(x.cost, y.cost) << "frame " << f;
      ASSERT_EQ(x.swap, y.swap) << "frame " << f;
      ASSERT_EQ(x.refilled, y.refilled) << "frame " << f;
      labelled += !(a.flags & kFlagNotInitialised) && x.observed;
    }
    EXPECT_EQ(g_allocs.load() - before, 0);
    EXPECT_GT(labelled, t.frames / 3);  // frames with all five tips observed: the evidence compared
  }
}

TEST(Tracker, TracksSimulatedHandsBothSides) {
  for (Side side : {Side::Right, Side::Left}) {
    const auto r = track(live_take(300 + static_cast<int>(side), 20, side), TrackerConfig{});
    EXPECT_EQ(r.nan, 0u);
    EXPECT_GT(r.frames, 4000u);
    EXPECT_GT(r.label_acc, 0.99) << side_name(side);
    EXPECT_LT(r.mm_per_joint, 8.0) << side_name(side);
  }
}

// 1000 Hz with the online scale: the scale's window spans seconds, not frames, and fingers
// unseen for longer than the hold (240 frames = 0.24 s here) are found again.
TEST(Tracker, TracksAt1000Hz) {
  const auto s = live_take(320, 30, Side::Right, 0.2, 0.3, 1000);
  const auto r = track(s, TrackerConfig{});
  EXPECT_EQ(r.nan, 0u);
  EXPECT_GT(r.frames, 0.97 * s.capture.take.frames);
  EXPECT_GT(r.label_acc, 0.99);
  EXPECT_LT(r.mm_per_joint, 8.0);
}

TEST(Tracker, FingersHiddenLongerThanTheHoldAreHeldThenFoundAgain) {
  const auto s = live_take(321, 12, Side::Right, 0, 0);
  const auto& truth = s.capture.truth.points;
  const auto& index = truth.markers[*truth.find_marker("TM_Index_Tip")];
  const auto& ring = truth.markers[*truth.find_marker("TM_Ring_Tip")];
  Tracker tr(model(), TrackerConfig{});
  const auto& t = s.capture.take;
  std::vector<float> buf;
  size_t after = 0, found = 0, hidden = 0, held = 0;
  for (size_t f = 0; f < t.frames; ++f) {
    buf.clear();
    for (const auto& m : t.markers) {
      if (m.labelled || !finite(m.p[f])) continue;
      // Index and ring tips hidden for 2 s (the hold is 1 s at 240 Hz).
      if (f >= 480 && f < 960 && ((m.p[f] - index.p[f]).norm() < 0.005 || (m.p[f] - ring.p[f]).norm() < 0.005)) continue;
      buf.insert(buf.end(), {float(m.p[f].x()), float(m.p[f].y()), float(m.p[f].z())});
    }
    FrameInput in{f / t.rate, true, t.rigid_bodies[0].world_T_body[f], buf.data(), static_cast<int>(buf.size() / 3)};
    FrameOutput out;
    tr.process(in, out);
    if (f >= 480 && f < 960) {
      // Meanwhile, past the hold too, the two fingers are held where they were in the hand and
      // flagged; the hand does not go (before 2026-12-22 it was 'not initialised' from 1 s on,
      // its joints at the hand's origin).
      ++hidden;
      held += !(out.flags & kFlagNotInitialised) && (out.finger_flags[1] & kFlagTipOccluded) && (out.finger_flags[3] & kFlagTipOccluded) &&
              (out.flags & kFlagTipOccluded);
    }
    if (f >= 1000) {
      ++after;
      // Found again, and the right markers: the index and ring tips themselves.
      auto is = [&](int finger, const MarkerTrack& tip) {
        const int mk = out.marker_of_finger[finger];
        return mk >= 0 && (Vec3(buf[3 * mk], buf[3 * mk + 1], buf[3 * mk + 2]) - tip.p[f]).norm() < 0.005;
      };
      found += is(1, index) && is(3, ring) && !(out.flags & kFlagNotInitialised);
    }
  }
  EXPECT_GT(found, 0.98 * after) << found << " of " << after;
  EXPECT_EQ(held, hidden) << "held and flagged in " << held << " of " << hidden << " hidden frames";
}

TEST(Tracker, OccludedTipIsHeldAndFlagged) {
  const auto s = live_take(310, 10, Side::Right, 0, 0);
  const auto base = track(s, TrackerConfig{});
  // Hide the index tip (whichever marker is nearest the true tip) for 0.5 s out of every 1.5 s.
  const auto& tip = s.capture.truth.points.markers[*s.capture.truth.points.find_marker("TM_Index_Tip")];
  const auto r = track(s, TrackerConfig{}, [&](size_t f, std::vector<float>& buf) {
    if ((f % 360) < 120 || f < 240) return;
    size_t best = 0;
    double bd = 1e9;
    for (size_t k = 0; k < buf.size() / 3; ++k) {
      const double d = (Vec3(buf[3 * k], buf[3 * k + 1], buf[3 * k + 2]) - tip.p[f]).norm();
      if (d < bd) bd = d, best = k;
    }
    if (bd < 0.01) buf.erase(buf.begin() + static_cast<long>(3 * best), buf.begin() + static_cast<long>(3 * best + 3));
  });
  EXPECT_EQ(r.nan, 0u);
  EXPECT_TRUE(r.flags_seen & kFlagTipOccluded);
  EXPECT_LT(r.mm_per_joint, 3.0 * base.mm_per_joint);
}

TEST(Tracker, GhostsAndOtherMarkersAreRejected) {
  // Ten times the default ghost rate (reflections 5-40 mm from the fingertips, ~60 ms each),
  // plus five markers of another hand 25 cm away; six takes, as one take's few long ghosts
  // decide its figure.
  double acc = 0, worst = 1;
  for (uint64_t seed = 320; seed < 326; ++seed) {
    const auto clean = track(live_take(seed, 20, Side::Right, 0.2, 0.0), TrackerConfig{});
    const auto s = live_take(seed, 20, Side::Right, 0.2, 3.0);
    const auto r = track(s, TrackerConfig{}, [&](size_t f, std::vector<float>& buf) {
      const Vec3 o = s.motion.world_T_hand[f] * Vec3(0.05, 0, 0.25);
      for (int k = 0; k < 5; ++k) buf.insert(buf.end(), {float(o.x() + 0.02 * k), float(o.y()), float(o.z())});
    });
    EXPECT_EQ(r.nan, 0u);
    EXPECT_TRUE(r.flags_seen & kFlagExtraCandidates);
    EXPECT_LT(r.mm_per_joint, 1.5 * clean.mm_per_joint + 1.0) << "seed " << seed;
    acc += r.label_acc / 6;
    worst = std::min(worst, r.label_acc);
  }
  EXPECT_GT(acc, 0.99);
  EXPECT_GT(worst, 0.97);
}

// The hard cases' worst runs (docs/real-hands.md): a tip is occluded while a ghost beside
// another tip lasts a few tenths of a second; the ghost took the occluded finger's place and
// the fingers beside it shifted by one until it went. The ghost test keeps it out.
TEST(Tracker, GhostInAnOccludedTipsPlaceShiftsNoFinger) {
  const auto s = live_take(333, 20, Side::Right, 0, 0);
  const auto& truth = s.capture.truth.points;
  const auto& middle = truth.markers[*truth.find_marker("TM_Middle_Tip")];
  const auto& ring = truth.markers[*truth.find_marker("TM_Ring_Tip")];
  const auto& t = s.capture.take;
  auto run = [&](double doubt_s, bool memory) {
    TrackerConfig cfg;
    cfg.doubt_newcomer_s = doubt_s;
    cfg.ghost_memory = memory;
    Tracker tr(model(), cfg);
    std::vector<float> buf;
    size_t in_episode = 0, shifted = 0, ghost_used = 0;
    for (size_t f = 0; f < t.frames; ++f) {
      // Every 2 s from 2 s on: a ghost 7 mm from the middle tip (moving with it) for 0.4 s,
      // and the ring tip hidden from the frame after the ghost came until it goes.
      const size_t phase = f % 480;
      const bool episode = f >= 480 && phase < 96;
      buf.clear();
      for (const auto& m : t.markers) {
        if (m.labelled || !finite(m.p[f])) continue;
        if (episode && phase >= 1 && (m.p[f] - ring.p[f]).norm() < 0.005) continue;
        buf.insert(buf.end(), {float(m.p[f].x()), float(m.p[f].y()), float(m.p[f].z())});
      }
      const Vec3 ghost = middle.p[f] + Vec3(0.004, -0.004, 0.004);
      if (episode) buf.insert(buf.end(), {float(ghost.x()), float(ghost.y()), float(ghost.z())});
      FrameInput in{f / t.rate, true, t.rigid_bodies[0].world_T_body[f], buf.data(), static_cast<int>(buf.size() / 3)};
      FrameOutput out;
      tr.process(in, out);
      if (!episode) continue;
      ++in_episode;
      auto at = [&](int finger) {
        const int mk = out.marker_of_finger[finger];
        return mk < 0 ? Vec3(1e9, 0, 0) : Vec3(buf[3 * mk], buf[3 * mk + 1], buf[3 * mk + 2]);
      };
      shifted += (at(2) - middle.p[f]).norm() > 0.002;  // the middle finger not on its own tip
      for (int k = 0; k < 5; ++k) ghost_used += (at(k) - ghost).norm() < 1e-4;
    }
    return std::array<double, 2>{double(shifted) / in_episode, double(ghost_used) / in_episode};
  };
  const auto with = run(TrackerConfig{}.doubt_newcomer_s, true);
  EXPECT_LT(with[0], 0.01) << "middle finger off its tip in " << with[0] * 100 << " % of the ghost's frames";
  EXPECT_LT(with[1], 0.01) << "ghost used in " << with[1] * 100 << " %";
  // Either test alone keeps the fingers in place (the ghost memory also keeps the ghost out):
  // the doubt alone as long as it lasts the ghost's 0.4 s (the whole take's doubt). Live's
  // 0.25 s lets the ghost in after that (52 % of its frames, where the ghost memory keeps it
  // out); since the misled state's cost per second (2026-12-22) the labels hold through it
  // (the middle finger shifted in 8 % of the frames before).
  const auto doubt_only = run(TrackerConfig{}.whole_take_doubt_newcomer_s, false), memory_only = run(0, true);
  const auto live_doubt_only = run(TrackerConfig{}.doubt_newcomer_s, false);
  EXPECT_GT(live_doubt_only[1], 0.2) << "the live doubt alone no longer lets the 0.4-s ghost in";
  EXPECT_LT(doubt_only[0], 0.01) << doubt_only[0] * 100 << " %";
  EXPECT_LT(memory_only[0], 0.01) << memory_only[0] * 100 << " %";
  EXPECT_LT(memory_only[1], 0.01) << memory_only[1] * 100 << " %";
  // The scenario is the one the test exists for: without either the fingers shift.
  const auto without = run(0, false);
  EXPECT_GT(without[0], 0.2) << "without the ghost tests: " << without[0] * 100 << " %";
}

TEST(Tracker, LostRigidBodyAndNonsenseNeverGiveNaN) {
  Tracker tr(model(), TrackerConfig{});
  FrameOutput out;
  float junk[15] = {1e9f, 0, 0, -1e9f, 2, 3, 0, 0, 0, std::nanf(""), 1, 1, 0.1f, 0.1f, 0.1f};
  FrameInput in{0, false, Pose{}, junk, 5};
  tr.process(in, out);
  EXPECT_TRUE(out.flags & kFlagNotInitialised);
  for (const auto& j : out.joints) EXPECT_TRUE(j.allFinite());
  in.body_valid = true;
  in.world_T_body.t = Vec3(0, 1, 0);
  for (int i = 0; i < 10; ++i) {
    tr.process(in, out);
    for (const auto& j : out.joints) EXPECT_TRUE(j.allFinite());
  }
  EXPECT_TRUE(out.flags & kFlagNotInitialised);  // never five plausible tips
  // Five markers in a line far beyond a hand's reach of the rigid body: out of range, still finite.
  float far[15];
  for (int k = 0; k < 5; ++k) far[3 * k] = 0.2f + 0.01f * k, far[3 * k + 1] = 1.0f, far[3 * k + 2] = 0.0f;
  in.markers = far;
  tr.process(in, out);
  for (const auto& j : out.joints) EXPECT_TRUE(j.allFinite());
}

// The One Euro filter works in the hand frame: it takes the jitter out of the predicted joints
// without lagging behind the hand (it used to filter world positions: 3.1 -> 25 mm per joint).
TEST(Tracker, SmoothingReducesJitterWithoutLag) {
  const auto s = live_take(4250, 20, Side::Right, 0.2, 0.3);
  TrackerConfig smooth;
  smooth.smoothing = true;
  const auto raw = track(s, TrackerConfig{}), sm = track(s, smooth);
  std::printf("raw %.3f mm/joint, jitter %.4f mm; smoothed %.3f mm/joint, jitter %.4f mm\n", raw.mm_per_joint, raw.jitter_mm, sm.mm_per_joint, sm.jitter_mm);
  EXPECT_LT(sm.jitter_mm, 0.7 * raw.jitter_mm);
  EXPECT_LT(sm.mm_per_joint, 1.05 * raw.mm_per_joint);
  EXPECT_EQ(sm.nan, 0u);
}

// Fixed-lag labels: each frame comes out lag frames later, labelled with what came after it;
// at least as right as the live labels on grasps (where tips come close), and allocation-free.
TEST(LaggedTracker, LabelsWithWhatCameAfterWithoutAllocating) {
  sim::SynthOptions o;
  o.motion.seconds = 20;
  o.motion.seed = 4260;
  o.motion.grasp_share = 1;
  o.capture.layout = Layout::Live5;
  const auto s = sim::synthesize(o);
  const auto& t = s.capture.take;
  const auto& body = t.rigid_bodies[0];
  TrackerConfig cfg;
  cfg.side = s.hand.side;
  Tracker live(model(), cfg);
  LaggedTracker lagged(model(), cfg, 0.25, 1024);
  std::vector<std::vector<float>> clouds(t.frames);
  std::vector<std::vector<std::string>> names(t.frames);
  for (size_t f = 0; f < t.frames; ++f)
    for (const auto& m : t.markers)
      if (!m.labelled && finite(m.p[f])) {
        clouds[f].insert(clouds[f].end(), {float(m.p[f].x()), float(m.p[f].y()), float(m.p[f].z())});
        names[f].push_back(m.name);
      }
  auto score = [&](size_t f, const FrameOutput& out, size_t& right, size_t& n) {
    if (out.flags & kFlagNotInitialised) return;
    for (int fi = 0; fi < 5; ++fi) {
      const int mi = out.marker_of_finger[fi];
      if (mi < 0 || mi >= static_cast<int>(names[f].size())) continue;
      ++n;
      right += s.capture.truth.labels.at(names[f][mi]) == joint_name(joint_index(fi, kTipLevel));
    }
  };
  size_t right_live = 0, n_live = 0, right_lag = 0, n_lag = 0, given = 0;
  long allocs = 0;
  FrameOutput out_live, out_lag;
  for (size_t f = 0; f < t.frames; ++f) {
    const FrameInput in{f / t.rate, body.valid[f] != 0, body.world_T_body[f], clouds[f].data(), static_cast<int>(clouds[f].size() / 3)};
    live.process(in, out_live);
    score(f, out_live, right_live, n_live);
    const long before = g_allocs.load();
    const bool out = lagged.process(in, static_cast<int64_t>(f), out_lag);
    allocs += g_allocs.load() - before;
    if (!out) continue;
    ++given;
    // The frame given out is the one 0.25 s (60 frames at 240 Hz) before, its markers with it.
    ASSERT_EQ(lagged.lagged_tag(), static_cast<int64_t>(f) - 60);
    EXPECT_DOUBLE_EQ(lagged.lagged_time(), (f - 60) / t.rate);
    EXPECT_EQ(lagged.lagged_marker_count(), static_cast<int>(clouds[f - 60].size() / 3));
    score(f - 60, out_lag, right_lag, n_lag);
  }
  EXPECT_EQ(lagged.lag_frames(), 60);
  // solve --online --label-lag: a first pass records the steps, label_fixed_lag gives the
  // labels, a second pass applies them; the same as the live lagged tracker, frame by frame.
  {
    Tracker first(model(), cfg), second(model(), cfg), live_again(model(), cfg);
    LaggedTracker again(model(), cfg, 0.25, 1024);
    std::vector<LabelStep> steps;
    FrameOutput fo, so, lo;
    for (size_t f = 0; f < t.frames; ++f) {
      const FrameInput in{f / t.rate, body.valid[f] != 0, body.world_T_body[f], clouds[f].data(), static_cast<int>(clouds[f].size() / 3)};
      first.process(in, fo);
      steps.push_back(first.last_label_step());
    }
    std::vector<uint8_t> perms;
    label_fixed_lag(cfg.labels, steps, 60, perms);
    size_t compared = 0;
    for (size_t f = 0; f < t.frames; ++f) {
      const FrameInput in{f / t.rate, body.valid[f] != 0, body.world_T_body[f], clouds[f].data(), static_cast<int>(clouds[f].size() / 3)};
      if (!again.process(in, static_cast<int64_t>(f), lo)) continue;
      const size_t g = f - 60;
      const FrameInput old{g / t.rate, body.valid[g] != 0, body.world_T_body[g], clouds[g].data(), static_cast<int>(clouds[g].size() / 3)};
      second.process_labelled(old, perms[g], so);
      ASSERT_EQ(lo.marker_of_finger, so.marker_of_finger) << g;
      ASSERT_EQ(lo.flags, so.flags) << g;
      for (int j = 0; j < 20; ++j) ASSERT_EQ(lo.joints[j], so.joints[j]) << g << " " << j;
      ++compared;
    }
    EXPECT_EQ(compared, t.frames - 60);
  }
  EXPECT_EQ(given, t.frames - 60);
  EXPECT_EQ(allocs, 0);
  const double acc_live = static_cast<double>(right_live) / n_live, acc_lag = static_cast<double>(right_lag) / n_lag;
  std::printf("grasps, 20 s: live labels %.3f %%, with 0.25 s lag %.3f %%\n", 100 * acc_live, 100 * acc_lag);
  EXPECT_GE(acc_lag, acc_live - 1e-3);
  EXPECT_GT(acc_lag, 0.98);
  ft::test::expect_error([&] { LaggedTracker bad(model(), cfg, 0); }, {"positive"});
}

// MuJoCo's mjModel/mjData split: trackers on one shared model hold only state, and give what
// trackers with models of their own give, also from two threads at once.
TEST(Tracker, TrackersOnOneModelEqualTrackersOnTheirOwn) {
  const auto s = live_take(341, 4, Side::Right, 0.2, 0.3);
  const auto shared = TrackerModel::load(::model());
  const auto& t = s.capture.take;
  auto frames = [&](Tracker& tr) {
    std::vector<std::array<Eigen::Vector3f, 20>> joints;
    std::vector<float> buf;
    FrameOutput out;
    for (size_t f = 0; f < t.frames; ++f) {
      buf.clear();
      for (const auto& m : t.markers)
        if (!m.labelled && finite(m.p[f])) buf.insert(buf.end(), {float(m.p[f].x()), float(m.p[f].y()), float(m.p[f].z())});
      tr.process(FrameInput{f / t.rate, true, t.rigid_bodies[0].world_T_body[f], buf.data(), static_cast<int>(buf.size() / 3)}, out);
      joints.push_back(out.joints);
    }
    return joints;
  };
  Tracker own(::model(), TrackerConfig{});
  const auto expect = frames(own);
  Tracker a(shared, TrackerConfig{}), b(shared, TrackerConfig{});
  EXPECT_EQ(a.model().get(), b.model().get());
  std::vector<std::array<Eigen::Vector3f, 20>> ja, jb;
  std::thread ta([&] { ja = frames(a); }), tb([&] { jb = frames(b); });
  ta.join();
  tb.join();
  ASSERT_EQ(ja.size(), expect.size());
  for (size_t f = 0; f < expect.size(); ++f)
    for (int j = 0; j < 20; ++j) {
      ASSERT_EQ(ja[f][j], expect[f][j]) << "frame " << f;
      ASSERT_EQ(jb[f][j], expect[f][j]) << "frame " << f;
    }
  // The networks alone are pure: the same inputs at another scale change nothing after.
  std::array<Eigen::Vector3f, 15> p1, p2, p3;
  std::array<Eigen::Vector3f, 5> tips{Eigen::Vector3f(0.15f, 0, 0.04f), {0.17f, 0, 0.01f}, {0.18f, 0, 0}, {0.17f, 0, -0.02f}, {0.15f, 0, -0.04f}};
  a.pose_only(tips, 0.18f, p1);
  a.pose_only(tips, 0.12f, p2);
  a.pose_only(tips, 0.18f, p3);
  EXPECT_EQ(p1, p3);
  EXPECT_NE(p1, p2);
}

TEST(Tracker, RefusesNetworksOfOtherSizes) {
  ModelBundle b = model();
  b.pose.layers.pop_back();
  b.pose.layers.back().w.conservativeResize(45, Eigen::NoChange);
  b.pose.layers.back().b.conservativeResize(45);
  ft::test::expect_error([&] { Tracker t(b, TrackerConfig{}); }, {"15-64-64-64-45"});
}

// serve runs the kinematic fit of an adapted model on its frame thread (live::JointRefiner): no
// allocation per frame there either.
TEST(KinematicFitLive, AFrameFitDoesNotAllocate) {
  std::mt19937_64 rng(12);
  const sim::HandParams h = sim::sample_hand(rng);
  sim::MotionOptions mo;
  mo.seconds = 2;
  const sim::Motion m = sim::generate_motion(h, mo);
  std::vector<std::array<Vec3, kJoints>> in(m.q.size());
  for (size_t i = 0; i < in.size(); ++i)
    for (int f = 0; f < kFingers; ++f) {
      std::array<Vec3, kLevels> c, p;
      sim::finger_points(h, m.q[i], f, c, p);
      for (int k = 0; k < kLevels; ++k) in[i][joint_index(f, k)] = p[k] + Vec3(0.001, -0.001, 0.0005) * (k == kTipLevel ? 0 : 1);
    }
  sim::KinematicFit fit(h);
  std::array<Vec3, kJoints> om, oc;
  const long before = g_allocs.load();
  for (size_t i = 0; i < in.size(); ++i) {
    if (i == in.size() / 2) fit.reset();
    fit.fit(in[i], om, oc);
  }
  EXPECT_EQ(g_allocs.load() - before, 0) << "allocations over " << in.size() << " frames";
  EXPECT_LT((om[joint_index(1, 1)] - in.back()[joint_index(1, 1)]).norm(), 0.005);
}
