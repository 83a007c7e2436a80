#include <limits>
#include <gtest/gtest.h>
#include <algorithm>
#include <cmath>

#include <opencv2/dnn.hpp>
#include <random>
#include <set>

#include "fingertrack/core/alive_tracks.h"
#include "fingertrack/core/assignment.h"
#include "fingertrack/io/bundle.h"
#include "fingertrack/core/features.h"
#include "fingertrack/core/labelling.h"
#include "fingertrack/sim/capture.h"
#include "fingertrack/sim/perturb.h"
#include "fingertrack/train/dataset.h"
#include "fingertrack/train/evaluate.h"
#include "fingertrack/train/export.h"
#include "fingertrack/train/pipeline.h"
#include "fingertrack/train/sweep.h"
#include "fingertrack/train/adapt.h"
#include "fingertrack/sim/hand_fit.h"
#include "fingertrack/io/formats.h"
#include "fingertrack/train/label_audit.h"
#include "fingertrack/train/offline_label.h"
#include "fingertrack/train/reference_label.h"
#include "fingertrack/core/topology.h"
#include "fingertrack/runtime/tracker.h"
#include "fingertrack/train/trainer.h"
#include "golden.h"
#include "test_util.h"

using namespace ft;
using namespace ft::train;

namespace {
MlpWeights random_net(std::vector<int> sizes, Activation a, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> n01(0, 1);
  MlpWeights w;
  w.hidden = a;
  for (size_t i = 0; i + 1 < sizes.size(); ++i) {
    // Scaled like a trained layer (Glorot), so outputs are of order 1.
    const float sd = 1.5f / std::sqrt(static_cast<float>(sizes[i]));
    auto n = [&](std::mt19937_64& r) { return sd * n01(r); };
    DenseLayer d;
    d.w.resize(sizes[i + 1], sizes[i]);
    d.b.resize(sizes[i + 1]);
    for (long k = 0; k < d.w.size(); ++k) d.w.data()[k] = n(rng);
    for (long k = 0; k < d.b.size(); ++k) d.b[k] = n(rng);
    w.layers.push_back(d);
  }
  return w;
}

Eigen::MatrixXf random_inputs(int rows, int cols, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> n(0, 1);
  Eigen::MatrixXf x(rows, cols);
  for (long k = 0; k < x.size(); ++k) x.data()[k] = n(rng);
  return x;
}

std::vector<TakeSource> sim_sources(int hands, double seconds) {
  std::vector<TakeSource> out;
  for (int i = 0; i < hands; ++i) {
    sim::SynthOptions o;
    o.motion.seconds = seconds;
    o.motion.seed = 100 + i;
    o.population.side = i % 2 ? Side::Left : Side::Right;
    auto s = sim::synthesize(o);
    s.capture.take.meta["person"] = "p" + std::to_string(i);
    out.push_back(make_source(std::move(s.capture.take)));
  }
  return out;
}
}  // namespace

TEST(Golden, EigenForwardMatchesLibTorchForEveryActivation) {
  const Eigen::MatrixXf x = random_inputs(15, 257, 1);
  for (Activation a : {Activation::Sigmoid, Activation::Tanh, Activation::Relu, Activation::Elu, Activation::Softsign,
                       Activation::Softplus}) {
    const auto w = random_net({15, 64, 64, 64, 45}, a, 2);
    const Eigen::MatrixXf e = mlp_forward(w, x), t = torch_forward(w, x);
    EXPECT_LT((e - t).cwiseAbs().maxCoeff(), 1e-5f) << activation_name(a);
  }
}

// The golden data test_runtime checks the runtime against are LibTorch's outputs for the
// default model: recomputed here from the stored features and compared. FT_WRITE_GOLDEN=1
// writes the file anew (after retraining the default model): fingertips of a fixed simulated
// take (seed 4242), 100 frames.
TEST(Golden, StoredRuntimeGoldenDataIsLibTorchs) {
  const std::string dir = std::string(FT_SOURCE_DIR) + "/models/default";
  const ModelBundle b = read_bundle(dir);
  if (const char* w = std::getenv("FT_WRITE_GOLDEN"); w && std::string(w) == "1") {
    sim::SynthOptions o;
    o.motion.seconds = 2;
    o.motion.rate = 240;
    o.motion.seed = 4242;
    o.population.side = Side::Right;
    o.capture.layout = Layout::Live5;
    o.capture.occlusion = 0;
    o.capture.ghosts = 0;
    const auto s = sim::synthesize(o);
    const auto& truth = s.capture.truth.points;
    test::Golden g;
    g.model_fingerprint = test::file_fingerprint(dir + "/model.json");
    g.scale = static_cast<float>(b.default_scale);
    g.features.resize(15, 100);
    for (int i = 0; i < 100; ++i) {
      const Pose h = s.motion.world_T_hand[static_cast<size_t>(i) * 4].inverse();
      std::array<Eigen::Vector3f, 5> tips;
      for (int f = 0; f < 5; ++f) {
        tips[f] = (h * truth.markers[*truth.find_marker("TM_" + joint_name(joint_index(f, 3)))].p[static_cast<size_t>(i) * 4]).cast<float>();
        marker_to_features(tips[f].cast<double>(), static_cast<float>(g.scale), g.features.col(i).data() + 3 * f);
      }
      g.tips.push_back(tips);
    }
    g.pose = torch_forward(b.pose, g.features);
    g.labeller = torch_forward(b.labeller, g.features);
    test::write_golden(test::golden_path(), g);
    std::printf("wrote %s\n", test::golden_path().c_str());
  }
  const test::Golden g = test::read_golden(test::golden_path());
  ASSERT_EQ(g.model_fingerprint, test::file_fingerprint(dir + "/model.json"))
      << "the default model changed since the golden data were written: FT_WRITE_GOLDEN=1 tests/test_train --gtest_filter=Golden.StoredRuntimeGoldenDataIsLibTorchs";
  ASSERT_EQ(g.tips.size(), 100u);
  // The stored features are the tips' (core's feature transform), and LibTorch gives the
  // stored outputs for them.
  for (size_t i = 0; i < g.tips.size(); ++i) {
    float x[15];
    for (int f = 0; f < 5; ++f) marker_to_features(g.tips[i][f].cast<double>(), static_cast<float>(g.scale), x + 3 * f);
    for (int k = 0; k < 15; ++k) ASSERT_FLOAT_EQ(x[k], g.features(k, static_cast<long>(i)));
  }
  const Eigen::MatrixXf pose = torch_forward(b.pose, g.features), lab = torch_forward(b.labeller, g.features);
  EXPECT_LT((pose - g.pose).cwiseAbs().maxCoeff(), 1e-6f);
  EXPECT_LT((lab - g.labeller).cwiseAbs().maxCoeff(), 1e-5f * std::max(1.0f, g.labeller.cwiseAbs().maxCoeff()));
}

TEST(Onnx, ExportPassesTheCheckerAndOpenCvRunsIt) {
  const auto dir = ft::test::temp_dir();
  for (Activation a : {Activation::Elu, Activation::Softsign, Activation::Sigmoid}) {
    const auto w = random_net({15, 64, 64, 25}, a, 3);
    const std::string path = dir + "/net.onnx";
    write_onnx(path, w, "test");
    EXPECT_NO_THROW(check_onnx(path));
    cv::dnn::Net net = cv::dnn::readNetFromONNX(path);
    const Eigen::MatrixXf x = random_inputs(15, 8, 4);
    // OpenCV wants samples as rows: Eigen's column-major 15 x N is that memory.
    cv::Mat in(8, 15, CV_32F, const_cast<float*>(x.data()));
    net.setInput(in);
    cv::Mat out = net.forward();
    ASSERT_EQ(out.rows, 8);
    ASSERT_EQ(out.cols, 25);
    const Eigen::MatrixXf ref = mlp_forward(w, x);
    for (int i = 0; i < 8; ++i)
      for (int k = 0; k < 25; ++k) ASSERT_NEAR(out.at<float>(i, k), ref(k, i), 1e-4) << activation_name(a);
  }
  ft::test::write_text(dir + "/bad.onnx", "not a protobuf at all");
  ft::test::expect_error([&] { check_onnx(dir + "/bad.onnx"); }, {"bad.onnx"});
}

TEST(Bundle, RoundTripAndClearErrors) {
  const auto dir = ft::test::temp_dir();
  ModelBundle b;
  b.labeller = random_net({15, 64, 25}, Activation::Softsign, 5);
  b.pose = random_net({15, 64, 64, 45}, Activation::Elu, 6);
  b.default_scale = 0.151;
  write_bundle(dir + "/m", b);
  const auto r = read_bundle(dir + "/m");
  EXPECT_EQ(r.labeller_kind, LabellerKind::Assignment);
  EXPECT_DOUBLE_EQ(r.default_scale, 0.151);
  ASSERT_EQ(r.pose.layers.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(r.pose.layers[i].w, b.pose.layers[i].w);
    EXPECT_EQ(r.pose.layers[i].b, b.pose.layers[i].b);
  }
  ft::test::expect_error([&] { read_bundle(dir + "/none"); }, {"model.json", "no model bundle"});
  std::string text = ft::test::read_text(dir + "/m/model.json");
  ft::test::write_text(dir + "/m/model.json", text.substr(0, text.size() / 2));
  ft::test::expect_error([&] { read_bundle(dir + "/m"); }, {"model.json", "line ", "column "});
  b.pose = random_net({15, 64, 44}, Activation::Elu, 6);
  write_bundle(dir + "/m2", b);
  ft::test::expect_error([&] { read_bundle(dir + "/m2"); }, {"key 'pose'", "must map 15 inputs to 45 outputs, has 15 to 44"});
}

TEST(Labelling, AssignmentDecodingIsTheMinimumCostPermutation) {
  // Decoding skips the costs' log-sum-exp (the same for every permutation): it must still pick
  // the permutation of least total -log softmax, with the softmax as confidence.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<float> u(-8, 8);
  std::array<int, 5> perm{0, 1, 2, 3, 4};
  for (int t = 0; t < 300; ++t) {
    float z[25];
    for (float& v : z) v = u(rng);
    std::array<std::array<float, 5>, 5> cost;
    assignment_costs(z, cost);
    const Labels l = decode_assignment(z);
    auto total = [&](const std::array<int, 5>& p) {
      double c = 0;
      for (int s = 0; s < 5; ++s) c += cost[s][p[s]];
      return c;
    };
    std::sort(perm.begin(), perm.end());
    double best = 1e30;
    do best = std::min(best, total(perm));
    while (std::next_permutation(perm.begin(), perm.end()));
    EXPECT_NEAR(total(l.finger_of_slot), best, 1e-4) << t;
    for (int s = 0; s < 5; ++s) EXPECT_NEAR(l.confidence[s], std::exp(-cost[s][l.finger_of_slot[s]]), 1e-5f) << t;
  }
}

TEST(Labelling, DecodingAlwaysGivesAPermutation) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<float> u(-3, 3);
  for (int t = 0; t < 500; ++t) {
    float codes[5], logits[25];
    for (float& v : codes) v = u(rng);
    for (float& v : logits) v = u(rng);
    for (const Labels& l : {decode_codes(codes), decode_assignment(logits)}) {
      std::set<int> s(l.finger_of_slot.begin(), l.finger_of_slot.end());
      EXPECT_EQ(s.size(), 5u);
      for (float c : l.confidence) EXPECT_TRUE(c >= 0 && c <= 1);
    }
  }
  const float exact[5] = {0.5f, 0.1f, 0.9f, 0.3f, 0.7f};
  const auto l = decode_codes(exact);
  EXPECT_EQ(l.finger_of_slot, (std::array<int, 5>{2, 0, 4, 1, 3}));
  EXPECT_FLOAT_EQ(l.min_confidence, 1.0f);
  // Two outputs near the same code: one of them must give way, with low confidence.
  const float clash[5] = {0.31f, 0.29f, 0.5f, 0.7f, 0.9f};
  const auto c = decode_codes(clash);
  EXPECT_EQ(std::set<int>(c.finger_of_slot.begin(), c.finger_of_slot.end()).size(), 5u);
  EXPECT_LT(c.min_confidence, 0.01f);
}

TEST(Features, SphericalTransformInverts) {
  std::mt19937_64 rng(8);
  std::normal_distribution<double> n(0, 0.1);
  for (int i = 0; i < 100; ++i) {
    const Vec3 p(n(rng) + 0.1, n(rng), n(rng));
    float f[3];
    marker_to_features(p, 0.15, f);
    EXPECT_LT((features_to_marker(f, 0.15) - p).norm(), 1e-6);
    EXPECT_GE(f[1], -1.0f);
    EXPECT_LE(f[1], 1.0f);
  }
}

TEST(Dataset, SamplesAreRightHandedHandFramePairs) {
  const auto src = sim_sources(2, 3);
  const auto s = collect_samples(src);
  EXPECT_GT(s.size(), 2 * 3 * 240 * 0.5);
  EXPECT_EQ(s.persons.size(), 2u);
  EXPECT_EQ(src[1].side, Side::Left);
  for (size_t i = 0; i < s.size(); i += 50) {
    // Right-handed after mirroring: the thumb tip at -z, the pinky tip at +z of the middle's.
    EXPECT_LT(s.tips[i][0].z(), s.tips[i][4].z()) << i;
    EXPECT_GT(s.scale[i], 0.08f);
    EXPECT_LT(s.scale[i], 0.25f);
  }
  std::vector<size_t> tr, te;
  split_samples(s, Split::ByHand, 0.5, 1, tr, te);
  std::set<int> ptr, pte;
  for (size_t i : tr) ptr.insert(s.person[i]);
  for (size_t i : te) pte.insert(s.person[i]);
  EXPECT_EQ(ptr.size(), 1u);
  EXPECT_EQ(pte.size(), 1u);
  EXPECT_NE(*ptr.begin(), *pte.begin());
  split_samples(s, Split::RandomFrames, 0.2, 1, tr, te);
  EXPECT_NEAR(static_cast<double>(te.size()) / s.size(), 0.2, 0.01);
  std::set<size_t> all(tr.begin(), tr.end());
  for (size_t i : te) EXPECT_FALSE(all.count(i));
  ft::test::expect_error([&] {
    auto one = collect_samples({src[0]});
    split_samples(one, Split::ByTake, 0.2, 1, tr, te);
  }, {"at least two takes"});
}

// Options for short, reproducible runs: budgets in epochs, the assignment labeller only.
static BundleOptions epoch_budget(int pose_epochs, int labeller_epochs) {
  BundleOptions o;
  o.pose.seconds = 0;
  o.pose.max_epochs = pose_epochs;
  o.pose.batch = 256;
  o.pose.verbose = false;
  o.labeller = o.pose;
  o.labeller.max_epochs = labeller_epochs;
  o.labeller_kind = "assignment";
  return o;
}

TEST(Training, ShortRunLearnsAndPipelineAgreesWithTheNetworks) {
  const auto samples = collect_samples(sim_sources(1, 8));
  BundleOptions o = epoch_budget(60, 60);
  const auto r = train_bundle(samples, o);
  const auto& curve = r.runs[0].second.curve;
  ASSERT_GE(curve.size(), 2u);
  EXPECT_LT(curve.back().val, curve.front().val / 3);  // test error fell
  EXPECT_GT(r.test.label_accuracy, 0.8);
  EXPECT_LT(r.test.true_labels.mm_per_joint, 15.0);
  EXPECT_GE(r.test.end_to_end.mm_per_joint, r.test.true_labels.mm_per_joint - 1e-9);
  EXPECT_NE(r.bundle.info_json.find("\"labeller_kind_selected\":\"assignment\""), std::string::npos);
}

// eval measures what the tracker computes: predict() runs the runtime's own networks on the
// shipped shapes (the same floats as Tracker::networks), the generic ones on any other.
TEST(Pipeline, PredictIsTheRuntimesNetworksAndAnyShapeStillRuns) {
  const ModelBundle b = read_bundle(std::string(FT_SOURCE_DIR) + "/models/default");
  const auto samples = collect_samples(sim_sources(1, 2));
  ASSERT_GT(samples.size(), 100u);
  std::vector<std::array<Vec3, kTips>> tips;
  std::vector<float> scale;
  std::mt19937 rng(5);
  for (size_t i = 0; i < samples.size(); i += 7) {
    auto t = samples.tips[i];
    std::shuffle(t.begin(), t.end(), rng);  // candidates in any order
    tips.push_back(t);
    scale.push_back(samples.scale[i]);
  }
  const auto p = predict(b, tips, scale);
  const Tracker tr(b, TrackerConfig{});
  for (size_t i = 0; i < tips.size(); ++i) {
    std::array<Eigen::Vector3f, kTips> c;
    for (int s = 0; s < kTips; ++s) c[s] = tips[i][s].cast<float>();
    Labels l;
    std::array<Eigen::Vector3f, kPredicted> j;
    tr.networks(c, scale[i], l, j);
    ASSERT_EQ(l.finger_of_slot, p.labels[i].finger_of_slot) << i;
    for (int k = 0; k < kPredicted; ++k) ASSERT_EQ(j[k].cast<double>(), p.joints[i][k]) << i << " joint " << k;
  }
  ASSERT_EQ(p.centres.size(), tips.size());  // the default model predicts centres
  // A model the real-time tracker cannot run (another width) still predicts, on the generic networks.
  ModelBundle wide = b;
  MlpWeights w;
  w.hidden = Activation::Elu;
  std::mt19937 g(3);
  std::normal_distribution<float> nd(0, 0.1f);
  for (auto [rows, cols] : {std::pair{32, 15}, {32, 32}, {45, 32}}) {
    DenseLayer layer;
    layer.w = Eigen::MatrixXf::NullaryExpr(rows, cols, [&] { return nd(g); });
    layer.b = Eigen::VectorXf::Zero(rows);
    w.layers.push_back(layer);
  }
  wide.pose = w;
  EXPECT_TRUE(TrackerModel::runs(b));
  EXPECT_FALSE(TrackerModel::runs(wide));  // what the constructor checks
  EXPECT_THROW(TrackerModel wide_model(wide), std::invalid_argument);
  const auto q = predict(wide, tips, scale);
  ASSERT_EQ(q.joints.size(), tips.size());
  EXPECT_EQ(q.labels[0].finger_of_slot, p.labels[0].finger_of_slot);  // same labeller
  EXPECT_TRUE(std::isfinite(q.joints[0][0].x()));
}

TEST(Training, StartsFromGivenWeightsOfTheSameShapeOnly) {
  const auto samples = collect_samples(sim_sources(1, 2));
  Eigen::MatrixXf x, y;
  pose_matrices(samples, x, y);
  TrainConfig c;
  c.seconds = 0;
  c.max_epochs = 3;
  c.verbose = false;
  const auto first = train_mlp(x, y, c, nullptr);
  // Learning rate 0: the optimiser leaves the starting weights exactly as they were.
  TrainConfig again = c;
  again.lr = 0;
  again.init = std::make_shared<const MlpWeights>(first.weights);
  const auto same = train_mlp(x, y, again, nullptr);
  ASSERT_EQ(same.weights.layers.size(), first.weights.layers.size());
  for (size_t i = 0; i < same.weights.layers.size(); ++i) {
    EXPECT_EQ(same.weights.layers[i].w, first.weights.layers[i].w) << i;
    EXPECT_EQ(same.weights.layers[i].b, first.weights.layers[i].b) << i;
  }
  TrainConfig other = again;
  other.hidden = {32, 32};
  other.name = "pose";
  ft::test::expect_error([&] { train_mlp(x, y, other, nullptr); }, {"pose", "shape"});
}

// train --init: every network goes on from the given model's weights, the labeller only of
// the kind the model has; a fine-tuning base and a model to go on from exclude each other.
TEST(Training, GoesOnFromAModelItsLabellerIncluded) {
  const ModelBundle from = read_bundle(std::string(FT_SOURCE_DIR) + "/models/default");
  ASSERT_TRUE(from.has_centres());
  const auto samples = collect_samples(sim_sources(1, 2));
  BundleOptions o = epoch_budget(2, 2);
  o.labeller.activation = Activation::Softsign;  // the default model's labeller
  o.labeller_kind = "both";
  o.pose.lr = o.labeller.lr = 0;  // the optimiser leaves the starting weights as they are
  o.centres = o.pose;
  o.train_centres = true;
  o.init = &from;
  const auto r = train_bundle(samples, o);
  EXPECT_EQ(r.bundle.labeller_kind, from.labeller_kind);
  EXPECT_LT(from.labeller_kind == LabellerKind::Codes ? r.assignment_accuracy : r.codes_accuracy, 0);  // the other kind: not trained
  auto same = [](const MlpWeights& a, const MlpWeights& b, const char* what) {
    ASSERT_EQ(a.layers.size(), b.layers.size()) << what;
    for (size_t l = 0; l < a.layers.size(); ++l) {
      EXPECT_EQ(a.layers[l].w, b.layers[l].w) << what << " layer " << l;
      EXPECT_EQ(a.layers[l].b, b.layers[l].b) << what << " layer " << l;
    }
  };
  same(r.bundle.pose, from.pose, "pose");
  same(r.bundle.centres, from.centres, "centres");
  same(r.bundle.labeller, from.labeller, "labeller");
  EXPECT_GT(std::max(r.assignment_accuracy, r.codes_accuracy), 0.99);  // the default's labeller on these hands
  EXPECT_NE(r.bundle.info_json.find("initialised_from"), std::string::npos);
  // Trained (learning rate > 0): the weights move on from the model's.
  BundleOptions on = o;
  on.labeller.lr = 1e-4;
  on.labeller_kind = "assignment";
  const auto t = train_bundle(samples, on);
  EXPECT_NE(t.bundle.labeller.layers[0].w, from.labeller.layers[0].w);
  EXPECT_GT(t.assignment_accuracy, 0.99);
  BundleOptions both = o;
  both.base = &from;
  ft::test::expect_error([&] { train_bundle(samples, both); }, {"give one"});
}

TEST(Training, AugmentationChosenOnAHeldOutTakeAndTrainedOn) {
  // Four takes of two persons: one take of the training part is held out to choose.
  auto src = sim_sources(4, 3);
  const auto samples = collect_samples(src);
  BundleOptions o = epoch_budget(40, 2);
  o.split = Split::ByTake;
  o.test_fraction = 0.25;
  o.augment.tip_noise = 0.0002;
  o.augment.scale_error = 0.03;
  o.choose_augment = true;
  const auto r = train_bundle(samples, o);
  ASSERT_EQ(r.augment_trials.size(), 3u);
  std::set<std::string> names;
  for (size_t i = 0; i < r.augment_trials.size(); ++i) {
    names.insert(r.augment_trials[i].name);
    EXPECT_GT(r.augment_trials[i].validation_mm, 0);
    ASSERT_TRUE(r.augment_trials[i].weights);
    if (i) {
      EXPECT_LE(r.augment_trials[i - 1].validation_mm, r.augment_trials[i].validation_mm);
    }
  }
  EXPECT_EQ(names, (std::set<std::string>{"none", "half", "full"}));
  EXPECT_EQ(r.augment.tip_noise, r.augment_trials.front().augment.tip_noise);
  EXPECT_EQ(r.augment.scale_error, r.augment_trials.front().augment.scale_error);
  // The kept network went on from the winner's 6 epochs for the remaining 34.
  EXPECT_EQ(r.runs[0].second.epochs, 34);
  EXPECT_LT(r.test.true_labels.mm_per_joint, 20.0);
}

// A lab's takes: going on from the default model is a candidate start beside random weights,
// chosen on the same held-out take; when it wins every network goes on from that model.
TEST(Training, StartChosenOnAHeldOutTakeBesideTheAugmentation) {
  const ModelBundle def = read_bundle(std::string(FT_SOURCE_DIR) + "/models/default");
  const auto samples = collect_samples(sim_sources(4, 3));
  BundleOptions o = epoch_budget(40, 2);
  o.labeller.activation = Activation::Softsign;  // the default model's labeller
  o.split = Split::ByTake;
  o.test_fraction = 0.25;
  o.augment.tip_noise = 0.0002;
  o.choose_augment = true;
  o.init_candidate = &def;
  const auto r = train_bundle(samples, o);
  ASSERT_EQ(r.augment_trials.size(), 6u);
  std::set<std::string> names;
  int from_model = 0;
  for (size_t i = 0; i < r.augment_trials.size(); ++i) {
    names.insert(r.augment_trials[i].name);
    from_model += r.augment_trials[i].from_model;
    if (i) {
      EXPECT_LE(r.augment_trials[i - 1].validation_mm, r.augment_trials[i].validation_mm);
    }
  }
  EXPECT_EQ(names, (std::set<std::string>{"none", "half", "full", "none, from the model", "half, from the model", "full, from the model"}));
  EXPECT_EQ(from_model, 3);
  // Three epochs from random weights are far from the default model's quality on these hands.
  ASSERT_TRUE(r.augment_trials.front().from_model) << r.augment_trials.front().name << " " << r.augment_trials.front().validation_mm;
  EXPECT_NE(r.bundle.info_json.find("initialised_from"), std::string::npos);
  EXPECT_EQ(r.bundle.labeller_kind, def.labeller_kind);
  EXPECT_GT(r.assignment_accuracy, 0.99);  // the labeller went on from the default's
  EXPECT_EQ(r.runs[0].second.epochs, 37);  // each trial had 3 of the 40 epochs (half the share)
  BundleOptions two = o;
  two.init = &def;
  ft::test::expect_error([&] { train_bundle(samples, two); }, {"give one"});
}

TEST(Hungarian, MatchesBruteForceAndGates) {
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(0, 1);
  for (int t = 0; t < 100; ++t) {
    std::vector<double> c(25);
    for (auto& v : c) v = u(rng);
    if (t % 2) {  // a confident labeller: a cheap permutation (the no-search path), or nearly one
      std::array<int, 5> p{0, 1, 2, 3, 4};
      std::shuffle(p.begin(), p.end(), rng);
      for (int r = 0; r < 5; ++r) c[r * 5 + p[r]] -= t % 4 == 1 ? 1.0 : 0.3;
    }
    const auto h = hungarian(c, 5, 5, 10.0);
    std::array<std::array<float, 5>, 5> cf;
    for (int r = 0; r < 5; ++r)
      for (int k = 0; k < 5; ++k) cf[r][k] = static_cast<float>(c[r * 5 + k]);
    const auto b = best_assignment5(cf);
    double ch = 0, cb = 0;
    for (int r = 0; r < 5; ++r) ch += c[r * 5 + h[r]], cb += c[r * 5 + b[r]];
    EXPECT_NEAR(ch, cb, 1e-5);
  }
  // Rectangular, with one row too far from everything: it stays unassigned.
  const std::vector<double> c{0.1, 5, 5, /**/ 5, 0.2, 5, /**/ 9, 9, 9};
  const auto a = hungarian(c, 3, 3, 1.0);
  EXPECT_EQ(a, (std::vector<int>{0, 1, -1}));
}

// Labelling by reference on the real Qualisys capture (tips and middle phalanges of five
// fingers, three dorsal markers, elbow, back, pillow): labels stripped into Motive-style
// tracks, one frame and the first 5 s as the reference, scored against the labels it had.
TEST(ReferenceLabel, RealQualisysCaptureWithLabelsStripped) {
  FT_REQUIRE_FIXTURE("qualisys-tsv/hand_recording.tsv");
  const Take t = read_take(test::fixture("qualisys-tsv/hand_recording.tsv"));
  std::map<std::string, std::string> truth;
  const Take cloud = strip_labels(t, &truth);
  size_t obs_in = 0, obs_out = 0;
  for (const auto& m : t.markers)
    for (const auto& p : m.p) obs_in += finite(p);
  for (const auto& m : cloud.markers)
    for (const auto& p : m.p) obs_out += finite(p);
  EXPECT_EQ(obs_in, obs_out);  // nothing lost in stripping
  EXPECT_GT(cloud.markers.size(), t.markers.size());  // gaps break the tracks
  const auto ref = reference_from_frame(t, 0, "Hand");
  EXPECT_TRUE(ref.count("index_tip") && ref.count("thumb_middle"));
  EXPECT_FALSE(ref.count("hand_top"));  // the rigid body's own markers are not labels to find
  EXPECT_FALSE(ref.count("pillow_top"));  // farther than 25 cm
  const auto anchors = reference_anchors(t, ref, 0, 500);
  EXPECT_EQ(anchors.at("ring_tip").label, "ring_middle");
  const auto r = label_by_reference(cloud, ref, ReferenceLabelOptions{}, anchors);
  size_t right = 0, n = 0;
  for (const auto& m : cloud.markers) {
    const auto it = truth.find(m.name);
    if (it == truth.end() || !ref.count(it->second)) continue;
    const auto& out = r.take.markers[*r.take.find_marker(it->second)];
    for (size_t f = 0; f < cloud.frames; ++f)
      if (finite(m.p[f])) ++n, right += out.p[f] == m.p[f];
  }
  EXPECT_GT(n, 60000u);
  EXPECT_GT(static_cast<double>(right) / n, 0.999) << right << " of " << n;
  // Everything recorded is still there: labelled, or kept as an unlabelled track.
  size_t obs_labelled = 0;
  for (const auto& m : r.take.markers)
    for (const auto& p : m.p) obs_labelled += finite(p);
  EXPECT_EQ(obs_labelled, obs_out);
}

// The same capture with its trajectories swapping wherever two markers pass within 30 mm (214
// swaps, as a capture system's trajectories swap where markers pass close): each track is
// followed only between the frames where it jumped, so the labels follow the markers, not the
// tracks (86.5 % before, every stretch after a swap given the track's first label).
TEST(ReferenceLabel, RealCaptureWhoseTrajectoriesSwapWhereMarkersPassClose) {
  FT_REQUIRE_FIXTURE("qualisys-tsv/hand_recording.tsv");
  const Take t = read_take(test::fixture("qualisys-tsv/hand_recording.tsv"));
  std::vector<sim::TrajectorySwap> swaps;
  const Take cloud = strip_labels(t, nullptr, 0.03, &swaps);
  EXPECT_GT(swaps.size(), 100u);
  const auto ref = reference_from_frame(t, 0, "Hand");
  const auto r = label_by_reference(cloud, ref, ReferenceLabelOptions{}, reference_anchors(t, ref, 0, 500));
  size_t right = 0, n = 0;
  for (const auto& m : t.markers) {
    if (!m.labelled || !ref.count(m.name)) continue;
    const auto& out = r.take.markers[*r.take.find_marker(m.name)];
    for (size_t f = 0; f < t.frames; ++f)
      if (finite(m.p[f])) ++n, right += out.p[f] == m.p[f];
  }
  EXPECT_GT(n, 60000u);
  EXPECT_GT(static_cast<double>(right) / n, 0.9995) << right << " of " << n;
}

namespace {
// A 10-s simulated train20 capture of a right hand, labelled or delivered as an unlabelled cloud.
sim::Synth simulated_train20(uint64_t seed, bool unlabelled) {
  sim::SynthOptions o;
  o.motion.seconds = 10;
  o.motion.seed = seed;
  o.population.side = Side::Right;
  o.capture.unlabelled = unlabelled;
  return sim::synthesize(o);
}
sim::Synth simulated_cloud() { return simulated_train20(21, true); }
// Every observation of a hand marker of the cloud as made, against the labelled take, by
// position: {right, total}.
std::pair<size_t, size_t> labelled_right(const sim::Synth& s, const Take& labelled) {
  size_t right = 0, total = 0;
  for (const auto& m : s.capture.take.markers) {
    if (m.labelled) continue;
    const auto j = joint_from_label(s.capture.truth.labels.at(m.name));
    if (!j) continue;
    for (size_t f = 0; f < m.p.size(); ++f)
      if (finite(m.p[f])) ++total, right += labelled.markers[*j].p[f] == m.p[f];
  }
  return {right, total};
}
}  // namespace

TEST(OfflineLabel, LabelsASimulatedCloudAlmostPerfectly) {
  const auto s = simulated_cloud();
  LabelOptions lo;
  const auto r = label_take(s.capture.take, lo);
  const auto [right, total] = labelled_right(s, r.take);
  EXPECT_GT(total, 20u * 2000);
  EXPECT_GT(static_cast<double>(right) / total, 0.995);
  // Nothing is lost: every input observation is somewhere in the output.
  size_t in_obs = 0, out_obs = 0;
  for (const auto& m : s.capture.take.markers) in_obs += m.visible_frames();
  for (const auto& m : r.take.markers) out_obs += m.visible_frames();
  EXPECT_EQ(in_obs, out_obs);
  Take bare = s.capture.take;
  bare.rigid_bodies.clear();
  ft::test::expect_error([&] { label_take(bare, lo); }, {"no rigid body 'Hand'"});
}

// The same cloud with its trajectories swapping wherever two markers pass within 20 mm (a
// capture system's swaps): each piece of a track between the frames where it jumped takes a
// label of its own, so the labels follow the markers (85.6 % before, each track taking one label
// for its whole life).
TEST(OfflineLabel, ACloudWhoseTrajectoriesSwapIsLabelledByItsMarkers) {
  const auto s = simulated_cloud();
  Take swapped = s.capture.take;
  EXPECT_GT(sim::swap_at_close_approaches(swapped, unlabelled_tracks(swapped), 0.02).size(), 100u);
  const auto r = label_take(swapped, LabelOptions{});
  // Scored by position against the cloud as made: the swaps moved no observation.
  const auto [right, total] = labelled_right(s, r.take);
  EXPECT_GT(total, 20u * 2000);
  EXPECT_GT(static_cast<double>(right) / total, 0.995) << right << " of " << total;
}

// A labelled take's own labels checked before training (label_audit.h): labels that never
// jump are used as they are, without labelling the take afresh; labels that swap where two
// joint markers pass close (a capture system's or an auto-labeller's swap) are disputed in the
// frames where they are wrong, and those frames are relabelled or left out.
namespace {
sim::Synth simulated_labelled_take() { return simulated_train20(22, false); }
// The take's markers labelled as hand joints.
std::vector<size_t> joint_markers(const Take& t) {
  std::vector<size_t> joints;
  for (size_t i = 0; i < t.markers.size(); ++i)
    if (t.markers[i].labelled && joint_from_label(t.markers[i].name)) joints.push_back(i);
  return joints;
}
}  // namespace

TEST(LabelAudit, LabelsThatNeverJumpAreUsedAsTheyAre) {
  const auto s = simulated_labelled_take();
  const auto a = audit_labels(s.capture.take, "Hand");
  EXPECT_TRUE(a.jumps.empty());
  EXPECT_FALSE(a.labelled_afresh);
  EXPECT_TRUE(a.disputed.empty());
  Take bare = s.capture.take;
  bare.rigid_bodies.clear();
  ft::test::expect_error([&] { audit_labels(bare, "Hand"); }, {"no rigid body 'Hand'"});
}

// An audit scored against the take as made, observation by observation: moved points are
// wrong (not one moved less than 0.01 mm), a point where the take as made has none is wrong,
// a disputed right one is needless; frames count each once.
TEST(LabelAudit, ScoredAgainstTheTakeAsMade) {
  const auto s = simulated_labelled_take();
  const Take& made = s.capture.take;
  const std::vector<size_t> joints = joint_markers(made);
  const size_t ia = joints[3], ib = joints[7], ic = joints[12];
  const std::string A = made.markers[ia].name, B = made.markers[ib].name, C = made.markers[ic].name;
  // Frames where the three are seen (a simulated take hides some).
  std::vector<size_t> seen;
  for (size_t f = 0; f < made.frames && seen.size() < 5; f += 10)
    if (finite(made.markers[ia].p[f]) && finite(made.markers[ib].p[f]) && finite(made.markers[ic].p[f])) seen.push_back(f);
  ASSERT_EQ(seen.size(), 5u);
  const size_t f1 = seen[0], f2 = seen[1], f3 = seen[2], f4 = seen[3], f5 = seen[4];
  Take audited = made, as_made = made;
  auto move = [&](size_t i, size_t f, double by) { audited.markers[i].p.set(f, made.markers[i].p[f] + Vec3(by, 0, 0)); };
  move(ia, f1, 0.005);
  move(ib, f1, 0.004);
  move(ib, f2, 0.003);
  move(ib, f5, 0.000005);  // 0.005 mm: the same point written at another precision
  as_made.markers[ia].p.set(f3, Vec3::Constant(std::numeric_limits<double>::quiet_NaN()));
  LabelAudit a;
  a.disputes = {{f1, A, "Unlabeled:1", true}, {f2, C, B, false}, {f4, A, C, false}};
  a.disputed = {f1, f2, f4};
  const auto r = score_label_audit(audited, as_made, a, "Hand");
  EXPECT_EQ(r.wrong_observations, 4u);  // A and B at f1, B at f2, A at f3
  EXPECT_EQ(r.wrong_frames, 3u);
  EXPECT_EQ(r.found_observations, 1u);  // A at f1
  EXPECT_EQ(r.found_frames, 2u);        // f1, f2
  EXPECT_EQ(r.needless_observations, 2u);  // C at f2, A at f4
  EXPECT_EQ(r.needless_frames, 1u);        // f4
  Take shorter = as_made;
  shorter.frames -= 1;
  shorter.source = "made.c3d";
  ft::test::expect_error([&] { score_label_audit(audited, shorter, a, "Hand"); }, {"made.c3d (to score against)", "frames"});
  Take renamed = as_made;
  renamed.markers[ic].name = "Other";
  ft::test::expect_error([&] { score_label_audit(audited, renamed, a, "Hand"); }, {"no marker labelled '" + C + "'"});
}

namespace {
// The audit of `audited` scored against the take as made (score_label_audit): the frames whose
// labels a swap made wrong, how many of them it disputed, how many right ones needlessly.
LabelAuditScore caught(const Take& made, const Take& audited, const LabelAudit& a) { return score_label_audit(audited, made, a, "Hand"); }
// At least `min_wrong` frames made wrong; of them ≥ 99 % disputed, and ≤ 1 % of the `frames`
// others needlessly.
void expect_found(const LabelAuditScore& c, size_t frames, size_t min_wrong) {
  ASSERT_GT(c.wrong_frames, min_wrong);
  EXPECT_GE(c.found_frames, 0.99 * c.wrong_frames) << c.found_frames << " of " << c.wrong_frames;
  EXPECT_LE(c.needless_frames, 0.01 * (frames - c.wrong_frames)) << c.needless_frames;
}
// The real capture's ten finger markers (<finger>_tip, <finger>_middle).
std::vector<size_t> finger_markers(const Take& t) {
  std::vector<size_t> fingers;
  for (size_t i = 0; i < t.markers.size(); ++i)
    for (const char* f : {"thumb_", "index_", "middle_", "ring_", "little_"})
      if (t.markers[i].name.rfind(f, 0) == 0) fingers.push_back(i);
  return fingers;
}
// The audit's disputed frames left out of `t` (a right hand): collect_samples skips them and keeps the rest.
void expect_disputed_left_out(const Take& t, const LabelAudit& a) {
  TakeSource src = make_source(t, Side::Right);
  const size_t all = collect_samples({src}).size();
  src.left_out = a.disputed;
  const auto kept = collect_samples({src});
  EXPECT_LT(kept.size(), all);
  EXPECT_GE(kept.size() + a.disputed.size(), all);
  const std::set<size_t> disputed(a.disputed.begin(), a.disputed.end());
  for (size_t f : kept.frame) EXPECT_FALSE(disputed.count(f)) << f;
}
}  // namespace

// Both fresh labellings, the hand model (side given) and by reference (no side): the frames the
// swaps made wrong are disputed, and hardly another; relabelled there, the take is the take as
// made; left out, collect_samples skips them.
TEST(LabelAudit, SwappedLabelsAreDisputedWhereTheyAreWrongThenRelabelledOrLeftOut) {
  const auto s = simulated_labelled_take();
  const Take& made = s.capture.take;
  const std::vector<size_t> joints = joint_markers(made);
  ASSERT_EQ(joints.size(), static_cast<size_t>(kJoints));
  Take swapped = made;
  EXPECT_GE(sim::swap_at_close_approaches(swapped, joints, 0.012).size(), 5u);
  for (const std::optional<Side> side : {std::optional<Side>(Side::Right), std::optional<Side>()}) {
    SCOPED_TRACE(side ? "hand model" : "by reference");
    const auto a = audit_labels(swapped, "Hand", side);
    EXPECT_TRUE(a.labelled_afresh);
    EXPECT_EQ(a.labeller.rfind(side ? "hand model" : "by reference", 0), 0u) << a.labeller;
    EXPECT_FALSE(a.jumps.empty());
    const LabelAuditScore c = caught(made, swapped, a);
    expect_found(c, made.frames, 100u);
    EXPECT_EQ(a.disputes.size(), a.disputed_observations);
    // Relabelled in the disputed frames: the recorded observations, as the take was made.
    Take fixed = swapped;
    relabel_disputed(fixed, a);
    size_t same = 0, seen = 0;
    for (size_t i : joints)
      for (size_t f : a.disputed)
        if (finite(fixed.markers[i].p[f])) ++seen, same += fixed.markers[i].p[f] == made.markers[i].p[f];
    EXPECT_GT(seen, 0.9 * a.observations * a.disputed.size() / made.frames);
    EXPECT_GE(same, 0.999 * seen) << same << " of " << seen;
    // Left out instead: collect_samples skips those frames and keeps the rest.
    expect_disputed_left_out(swapped, a);
  }
  // Hidden together as they swap (a labeller's mistake as two markers come back): found as well.
  Take hidden = made;
  const auto hidden_swaps = sim::swap_at_close_approaches(hidden, joints, 0.012, 10);
  EXPECT_GE(hidden_swaps.size(), 5u);
  // The two markers of each swap are seen nowhere around it, whichever tracks carry them then.
  for (const auto& e : hidden_swaps)
    for (size_t f = e.frame - std::min<size_t>(e.frame, 5); f < std::min(made.frames, e.frame + 5); ++f)
      for (size_t i : joints)
        EXPECT_FALSE(hidden.markers[i].p[f] == made.markers[e.a].p[f] || hidden.markers[i].p[f] == made.markers[e.b].p[f]) << f;
  const auto ah = audit_labels(hidden, "Hand", Side::Right);
  const LabelAuditScore ch = caught(made, hidden, ah);
  expect_found(ch, made.frames, 100u);
  // Back one after the other (the second 0.1 s later, 0.14 s hidden in all): found as well.
  Take staggered = made;
  EXPECT_GE(sim::swap_at_close_approaches(staggered, joints, 0.012, 10, 24).size(), 5u);
  const auto as = audit_labels(staggered, "Hand", Side::Right);
  EXPECT_FALSE(as.jumps.empty());
  const LabelAuditScore cs = caught(made, staggered, as);
  expect_found(cs, made.frames, 100u);
  Take other = made;
  other.frames = 10;
  const auto a = audit_labels(swapped, "Hand", Side::Right);
  ft::test::expect_error([&] { relabel_disputed(other, a); }, {"the label audit is of another take"});
}

// The real capture's labels (Qualisys, its own labelling): no label jumps, so nothing is looked
// at further; with its ten finger markers' labels swapped wherever two pass within 30 mm, the
// frames made wrong are found by reference (any layout), and no others.
TEST(LabelAudit, RealCaptureLabelsStandAndTheirSwapsAreFound) {
  FT_REQUIRE_FIXTURE("qualisys-tsv/hand_recording.tsv");
  const Take t = read_take(test::fixture("qualisys-tsv/hand_recording.tsv"));
  const auto as_recorded = audit_labels(t, "Hand");
  EXPECT_TRUE(as_recorded.jumps.empty());
  EXPECT_FALSE(as_recorded.labelled_afresh);
  const std::vector<size_t> fingers = finger_markers(t);
  ASSERT_EQ(fingers.size(), 10u);
  Take swapped = t;
  EXPECT_GT(sim::swap_at_close_approaches(swapped, fingers, 0.03).size(), 100u);
  const auto a = audit_labels(swapped, "Hand");
  const LabelAuditScore c = caught(t, swapped, a);
  expect_found(c, t.frames, 3000u);
  // Both hidden 50 ms as they swap and the second back 0.1 s after the first: found as well.
  Take staggered = t;
  EXPECT_GT(sim::swap_at_close_approaches(staggered, fingers, 0.03, 5, 10).size(), 100u);
  const auto as = audit_labels(staggered, "Hand");
  const LabelAuditScore cs = caught(t, staggered, as);
  expect_found(cs, t.frames, 3000u);
}

namespace {
// Of `markers`, the observations of `relabelled` that are `made`'s, and all of them.
std::pair<size_t, size_t> same_observations(const Take& made, const Take& relabelled, const std::vector<size_t>& markers) {
  size_t same = 0, seen = 0;
  for (size_t i : markers)
    for (size_t f = 0; f < made.frames; ++f)
      if (finite(relabelled.markers[i].p[f])) ++seen, same += relabelled.markers[i].p[f] == made.markers[i].p[f];
  return {same, seen};
}
}  // namespace

// A label carried on with a ghost beside its marker while the marker goes on unlabelled
// (perturb's takeover, an auto-labeller's mistake): those frames are disputed, and no other,
// without labelling the take afresh; relabelled, each label has its own marker's observations
// back. With swaps in the same take, both are found. The same ghosts without takeovers: nothing.
TEST(LabelAudit, ALabelTakenOverByAGhostIsDisputedAndGivenBack) {
  const auto s = simulated_labelled_take();
  const Take& made = s.capture.take;
  const std::vector<size_t> joints = joint_markers(made);
  sim::PerturbOptions o;
  o.ghosts = 3;
  o.seed = 5;
  const auto plain = sim::perturb_take(made, joints, o);
  EXPECT_TRUE(audit_labels(plain.take, "Hand", Side::Right).takeovers.empty());
  o.takeover = 1;
  const auto taken = sim::perturb_take(made, joints, o);
  ASSERT_GT(taken.takeovers, 10u);
  const auto a = audit_labels(taken.take, "Hand", Side::Right);
  EXPECT_GE(a.takeovers.size(), taken.takeovers * 95 / 100);
  EXPECT_LE(a.takeovers.size(), taken.takeovers);
  EXPECT_TRUE(a.jumps.empty());
  EXPECT_FALSE(a.labelled_afresh);
  const LabelAuditScore c = caught(plain.take, taken.take, a);
  ASSERT_GT(c.wrong_frames, 50u);
  EXPECT_GE(c.found_frames, 0.99 * c.wrong_frames) << c.found_frames << " of " << c.wrong_frames;
  EXPECT_EQ(c.needless_frames, 0u);
  EXPECT_EQ(a.disputes.size(), a.disputed_observations);
  for (const auto& d : a.disputes) EXPECT_TRUE(d.takeover && d.afresh.rfind("Unlabeled:", 0) == 0) << d.frame << " " << d.afresh;
  Take fixed = taken.take;
  relabel_disputed(fixed, a);
  const auto [same, seen] = same_observations(plain.take, fixed, joints);
  EXPECT_EQ(seen, same_observations(plain.take, plain.take, joints).second);  // nothing lost
  EXPECT_GE(same, seen - (c.wrong_frames - c.found_frames) * 2) << same << " of " << seen;
  // Left out instead: collect_samples skips those frames and keeps the rest.
  expect_disputed_left_out(taken.take, a);
  // Swaps too (labelled afresh by the hand model): both found, and relabelled as made.
  o.swap_within = 0.012;
  const auto both = sim::perturb_take(made, joints, o);
  ASSERT_GE(both.swaps.size(), 5u);
  const auto ab = audit_labels(both.take, "Hand", Side::Right);
  EXPECT_TRUE(ab.labelled_afresh);
  EXPECT_GE(ab.takeovers.size(), taken.takeovers * 95 / 100);
  const LabelAuditScore cb = caught(plain.take, both.take, ab);
  EXPECT_GE(cb.found_frames, 0.99 * cb.wrong_frames) << cb.found_frames << " of " << cb.wrong_frames;
  EXPECT_LE(cb.needless_frames, 0.01 * (made.frames - cb.wrong_frames)) << cb.needless_frames;
  Take fixed_both = both.take;
  relabel_disputed(fixed_both, ab);
  const auto [same_b, seen_b] = same_observations(plain.take, fixed_both, joints);
  EXPECT_GE(same_b, 0.999 * seen_b) << same_b << " of " << seen_b;
  // An audit of another take is refused.
  Take renamed = taken.take;
  renamed.markers[a.takeovers.front().other].name = "Unlabeled:other";
  ft::test::expect_error([&] { relabel_disputed(renamed, a); }, {"the label audit is of another take"});
}

// The real capture (Qualisys, 100 Hz) with ghosts at ten times synth's rate beside its ten
// finger markers, each taking its marker's label: the takeovers are found by the same test
// (no fresh labelling), and no frame needlessly; the same ghosts without takeovers: nothing.
TEST(LabelAudit, RealCaptureTakeoversAreFound) {
  FT_REQUIRE_FIXTURE("qualisys-tsv/hand_recording.tsv");
  const Take t = read_take(test::fixture("qualisys-tsv/hand_recording.tsv"));
  const std::vector<size_t> fingers = finger_markers(t);
  ASSERT_EQ(fingers.size(), 10u);
  sim::PerturbOptions o;
  o.ghosts = 3;
  o.seed = 3;
  const auto plain = sim::perturb_take(t, fingers, o);
  const auto none = audit_labels(plain.take, "Hand");
  EXPECT_TRUE(none.takeovers.empty());
  EXPECT_TRUE(none.jumps.empty());
  o.takeover = 1;
  const auto taken = sim::perturb_take(t, fingers, o);
  ASSERT_GT(taken.takeovers, 100u);
  const auto a = audit_labels(taken.take, "Hand");
  EXPECT_GE(a.takeovers.size(), taken.takeovers * 98 / 100);
  const LabelAuditScore c = caught(plain.take, taken.take, a);
  ASSERT_GT(c.wrong_frames, 1000u);
  EXPECT_GE(c.found_frames, 0.99 * c.wrong_frames) << c.found_frames << " of " << c.wrong_frames;
  EXPECT_EQ(c.needless_frames, 0u);
  Take fixed = taken.take;
  relabel_disputed(fixed, a);
  const auto [same, seen] = same_observations(plain.take, fixed, fingers);
  EXPECT_GE(same, 0.999 * seen) << same << " of " << seen;
}

// A take that labels its fingertips only (a five-marker capture): eval scores the labeller
// alone on it, on the frames where the tips and the body are seen (a train20 take's frames with
// all 20 among them, the same tips there), and its side is found from the tips.
TEST(Evaluate, TakesWithTheirTipsOnlyScoreTheLabelsAlone) {
  const auto s = simulated_labelled_take();
  const Take& made = s.capture.take;
  Take tips_only = made;
  std::erase_if(tips_only.markers, [](const auto& m) {
    const auto j = joint_from_label(m.name);
    return m.labelled && j && joint_level(*j) != kTipLevel;
  });
  EXPECT_TRUE(has_all_joints(made));
  EXPECT_FALSE(has_all_joints(tips_only));
  const PoseSamples all = collect_samples({make_source(made, Side::Right)});
  const TipSamples tips = collect_tip_samples({make_source(tips_only, Side::Right)});
  ASSERT_GT(all.size(), 100u);
  ASSERT_GE(tips.size(), all.size());
  size_t i = 0;
  while (i < tips.size() && tips.frame[i] != all.frame[0]) ++i;
  ASSERT_LT(i, tips.size());
  for (int f = 0; f < kFingers; ++f) EXPECT_EQ(tips.tips[i][f], all.tips[0][f]);
  EXPECT_EQ(tips.scale[i], all.scale[0]);
  const ModelBundle b = read_bundle(std::string(FT_SOURCE_DIR) + "/models/default");
  const EvalReport r = evaluate_labels(b, tips, 1);
  EXPECT_TRUE(r.labels_only);
  EXPECT_EQ(r.frames, tips.size());
  EXPECT_GT(r.label_accuracy, 0.98);
  EXPECT_NE(report_json(r).find("\"labels_only\":true"), std::string::npos);
  EXPECT_EQ(report_json(r).find("mm_per_joint"), std::string::npos);
  // 10 s are too few to decide (p 0.03), but every stretch that tells fits right better.
  const auto side = detect_side(b, make_source(tips_only, Side::Right));
  EXPECT_GT(side.for_right, 3) << side.describe();
  EXPECT_EQ(side.for_left, 0) << side.describe();
  // Mirrored (taken for a left hand), the labeller is wrong nearly everywhere.
  EXPECT_LT(evaluate_labels(b, collect_tip_samples({make_source(tips_only, Side::Left)}), 1).label_accuracy, 0.5);
}

// The real capture's single frames (its five tips; docs/real-hands.md): the labeller right for
// at least 98 % of them, its side found from the tips.
TEST(Evaluate, RealCaptureTipsScoreTheLabelsAlone) {
  FT_REQUIRE_FIXTURE("qualisys-tsv/hand_recording.tsv");
  const Take t = read_take(test::fixture("qualisys-tsv/hand_recording.tsv"));
  EXPECT_FALSE(has_all_joints(t));
  const ModelBundle b = read_bundle(std::string(FT_SOURCE_DIR) + "/models/default");
  const auto side = detect_side(b, make_source(t, Side::Right));
  ASSERT_TRUE(side.decided()) << side.describe();
  EXPECT_EQ(*side.side, Side::Right);
  const TipSamples tips = collect_tip_samples({make_source(t, Side::Right)});
  EXPECT_GT(tips.size(), 5000u);
  EXPECT_GE(evaluate_labels(b, tips, 1).label_accuracy, 0.98);
}

// adapt: the simulated hands around a fit, and fine-tuning that keeps the base's labeller.
TEST(Adapt, HandsAroundAFitSpreadOnlyWhereTheFitIsUnsure) {
  std::mt19937_64 rng(11);
  const sim::HandParams truth = sim::sample_hand(rng, {});
  std::vector<std::array<Vec3, 5>> tips;
  sim::MotionOptions mo;
  mo.seconds = 20;
  mo.rate = 60;
  const auto m = sim::generate_motion(truth, mo);
  for (const auto& q : m.q) tips.push_back(sim::tip_markers(truth, q));
  const sim::HandFit fit = sim::fit_hand(tips, truth.side);
  const auto hands = train::hands_around(fit, 5, 3);
  ASSERT_EQ(hands.size(), 5u);
  EXPECT_EQ(hands[0].hand_length, fit.hand.hand_length);  // the first is the fit itself
  double spread = 0;
  for (size_t i = 1; i < hands.size(); ++i) {
    EXPECT_EQ(hands[i].side, truth.side);
    for (int f = 0; f < kFingers; ++f) {
      const double total = hands[i].seg[f][0] + hands[i].seg[f][1] + hands[i].seg[f][2];
      const double fitted = fit.hand.seg[f][0] + fit.hand.seg[f][1] + fit.hand.seg[f][2];
      spread = std::max(spread, std::abs(total - fitted));
    }
  }
  EXPECT_GT(spread, 0.0);     // they differ
  EXPECT_LT(spread, 0.012);   // but not by more than the fit's uncertainty allows (a finger within 12 mm)
  // Noise-free tips of a 20 s take: every finger's length is constrained, and found within 4 mm.
  ASSERT_EQ(fit.measures.size(), 8u);
  for (int f = 0; f < kFingers; ++f) {
    const auto& p = fit.measures[static_cast<size_t>(f)];
    EXPECT_TRUE(p.constrained) << p.name << " sd " << p.sd << " prior " << p.prior_sd;
    EXPECT_NEAR(p.value, truth.seg[f][0] + truth.seg[f][1] + truth.seg[f][2], 0.004) << p.name;
  }
}

TEST(Adapt, FineTuningStartsFromTheBaseAndKeepsItsLabeller) {
  const ModelBundle base = read_bundle(std::string(FT_SOURCE_DIR) + "/models/default");
  const sim::HandParams hand = sim::nominal_hand(0.2, Side::Left);
  train::AdaptOptions o;
  o.hands = 1;
  o.takes_per_hand = 3;
  o.seconds = 10;
  o.budget_s = 2;
  o.verbose = false;
  const auto r = train::adapt_bundle(base, {hand}, o);
  const ModelBundle& b = r.trained.bundle;
  ASSERT_EQ(b.labeller.layers.size(), base.labeller.layers.size());
  for (size_t l = 0; l < b.labeller.layers.size(); ++l) EXPECT_EQ(b.labeller.layers[l].w, base.labeller.layers[l].w);  // not trained
  EXPECT_EQ(b.labeller_kind, base.labeller_kind);
  ASSERT_TRUE(b.has_centres());
  EXPECT_NE(b.pose.layers[0].w, base.pose.layers[0].w);  // trained on from the base's weights
  // The first validation point (after one epoch) is the base's quality on the held-out take of
  // this hand, ~4 cm per frame; from random weights one epoch is tens of centimetres off.
  const auto pose_run = std::find_if(r.trained.runs.begin(), r.trained.runs.end(), [](const auto& x) { return x.first == "pose"; });
  ASSERT_NE(pose_run, r.trained.runs.end());
  ASSERT_FALSE(pose_run->second.curve.empty());
  EXPECT_LT(pose_run->second.curve.front().val, 6.0);
  EXPECT_EQ(r.hands.size(), 1u);
  EXPECT_GT(std::max(r.trained.assignment_accuracy, r.trained.codes_accuracy), 0.95);  // measured on the held-out frames
  EXPECT_THROW(train::adapt_bundle(base, {}, o), std::invalid_argument);
}
