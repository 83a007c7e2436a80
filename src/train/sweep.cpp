#include "fingertrack/train/sweep.h"

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "fingertrack/sim/capture.h"
#include "fingertrack/train/pipeline.h"

namespace ft::train {

void write_curve_csv(const std::string& path, const TrainResult& r, const std::string& val_name) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path + ": cannot create file");
  out << "seconds,epoch,train_loss," << val_name << "\n";
  for (const auto& p : r.curve) out << p.seconds << ',' << p.epoch << ',' << p.train_loss << ',' << p.val << '\n';
}

namespace {
// The pose estimator's test error in cm per frame (SPEC §2), for training curves.
Metric cm_per_frame_metric(const PoseSamples& test, const Eigen::MatrixXf& xt) {
  return [&test, &xt](const MlpWeights& w) {
    const auto e = pose_errors(test, mlp_forward(w, xt));
    double sum = 0;
    for (double v : e) sum += v;
    return sum / e.size() * 100;
  };
}

// Mean distance (mm) of predicted joint centres (60 x N, over the scale) from the samples'.
double centres_mm(const PoseSamples& s, const Eigen::MatrixXf& pred) {
  double sum = 0;
  for (size_t i = 0; i < s.size(); ++i)
    for (int j = 0; j < kJoints; ++j) sum += (pred.block<3, 1>(3 * j, static_cast<long>(i)).cast<double>() * s.scale[i] - s.centres[i][j]).norm();
  return s.size() ? sum / (s.size() * kJoints) * 1000 : 0;
}

double label_accuracy(const ModelBundle& b, const Eigen::MatrixXf& x, const Eigen::MatrixXf& ycls) {
  const auto l = run_labeller(b, x);
  size_t right = 0;
  for (long i = 0; i < x.cols(); ++i)
    for (int s = 0; s < 5; ++s) right += l[static_cast<size_t>(i)].finger_of_slot[s] == static_cast<int>(ycls(s, i));
  return static_cast<double>(right) / (5.0 * x.cols());
}

nlohmann::json cfg_json(const TrainConfig& c) {
  return {{"hidden", c.hidden}, {"activation", activation_name(c.activation)}, {"optimizer", c.optimizer}, {"lr", c.lr},
          {"batch", c.batch}, {"max_epochs", c.max_epochs}, {"seconds", c.seconds}, {"reshuffle", c.reshuffle},
          {"seed", c.seed}, {"threads", c.threads}};
}
}  // namespace

std::vector<BundleResult::AugmentTrial> choose_augmentation(const PoseSamples& train, const TrainConfig& pose, const Augment& given, double share,
                                                            uint64_t seed, std::shared_ptr<const MlpWeights> start_too) {
  std::vector<BundleResult::AugmentTrial> trials;
  std::vector<size_t> tr, va;
  try {
    split_samples(train, Split::ByTake, 0.2, seed, tr, va);
  } catch (const std::invalid_argument&) {
    return trials;  // one take: nothing to validate on
  }
  const PoseSamples fit = train.subset(tr), val = train.subset(va);
  Eigen::MatrixXf x, y, xv, yv;
  pose_matrices(fit, x, y);
  pose_matrices(val, xv, yv);
  Augment light = given;  // half of every error
  light.tip_noise /= 2, light.body_jitter_m /= 2, light.body_jitter_rad /= 2, light.mount_m /= 2, light.mount_rad /= 2, light.scale_error /= 2;
  struct Candidate {
    std::string name;
    Augment augment;
    bool from_model;
  };
  std::vector<Candidate> candidates;
  for (const bool from_model : {false, true})
    if (!from_model || start_too)
      for (const auto& [name, a] : std::vector<std::pair<std::string, Augment>>{{"none", Augment{}}, {"half", light}, {"full", given}})
        candidates.push_back({from_model ? name + ", from the model" : name, a, from_model});
  for (const auto& [name, a, from_model] : candidates) {
    TrainConfig c = pose;
    if (from_model) c.init = start_too;
    c.seconds = pose.seconds * share;
    c.max_epochs = pose.max_epochs > 0 ? std::max(1, static_cast<int>(pose.max_epochs * share)) : 0;
    c.name = "pose, augmentation " + name;
    c.verbose = false;
    EpochData data = nullptr;
    if (a.any()) data = [&, a](std::mt19937_64& rng, Eigen::MatrixXf& ex, Eigen::MatrixXf& ey) { pose_matrices_augmented(fit, a, rng, ex, ey); };
    const auto r = train_mlp(x, y, c, cm_per_frame_metric(val, xv), data);
    const auto e = pose_errors(val, mlp_forward(r.weights, xv));
    double sum = 0;
    for (double v : e) sum += v;
    trials.push_back({name, a, sum / (e.size() * kPredicted) * 1000, std::make_shared<const MlpWeights>(r.weights), from_model});
    std::fprintf(stderr, "augmentation %s: %.3f mm per joint on the held-out take\n", name.c_str(), trials.back().validation_mm);
  }
  std::stable_sort(trials.begin(), trials.end(), [](const auto& p, const auto& q) { return p.validation_mm < q.validation_mm; });
  return trials;
}

double plain_mlp_mm(const PoseSamples& train, const PoseSamples& test, const TrainConfig& pose, uint64_t seed) {
  // Hand-frame positions in and out (metres), no normalisation, no features, no augmentation.
  auto mats = [](const PoseSamples& s, Eigen::MatrixXf& x, Eigen::MatrixXf& y) {
    x.resize(15, static_cast<long>(s.size()));
    y.resize(45, static_cast<long>(s.size()));
    for (size_t i = 0; i < s.size(); ++i) {
      for (int k = 0; k < kTips; ++k) x.block<3, 1>(3 * k, static_cast<long>(i)) = s.tips[i][k].cast<float>();
      for (int k = 0; k < kPredicted; ++k) y.block<3, 1>(3 * k, static_cast<long>(i)) = s.joints[i][k].cast<float>();
    }
  };
  Eigen::MatrixXf x, y, xt, yt;
  mats(train, x, y);
  mats(test, xt, yt);
  auto mm = [&](const MlpWeights& w) { return static_cast<double>((mlp_forward(w, xt) - yt).colwise().norm().sum()) / static_cast<double>(xt.cols()); };
  TrainConfig c = pose;
  c.hidden = {64, 64, 64};
  c.activation = Activation::Elu;
  c.name = "plain MLP (baseline)";
  c.seed = seed;
  const auto r = train_mlp(x, y, c, mm);
  // Mean distance per joint: the sum over 15 joints of each sample, over samples and joints.
  double sum = 0;
  const Eigen::MatrixXf p = mlp_forward(r.weights, xt);
  for (long i = 0; i < p.cols(); ++i)
    for (int k = 0; k < kPredicted; ++k) sum += (p.block<3, 1>(3 * k, i) - yt.block<3, 1>(3 * k, i)).norm();
  return sum / (static_cast<double>(p.cols()) * kPredicted) * 1000;
}

BundleResult train_bundle(const PoseSamples& all, const BundleOptions& o) {
  std::vector<size_t> tr, te;
  split_samples(all, o.split, o.test_fraction, o.seed, tr, te);
  const PoseSamples train = all.subset(tr), test = all.subset(te);
  if (train.size() == 0 || test.size() == 0) throw std::invalid_argument("not enough frames to train and test");
  BundleResult res;
  res.train_samples = train.size();
  res.test_samples = test.size();
  ModelBundle& b = res.bundle;
  double scale_sum = 0;
  for (float s : train.scale) scale_sum += s;
  b.default_scale = scale_sum / train.size();

  // Pose estimator: true labels in, 15 joints out.
  Eigen::MatrixXf x, y, xt, yt;
  pose_matrices(train, x, y);
  pose_matrices(test, xt, yt);
  const Metric pose_metric = cm_per_frame_metric(test, xt);
  Augment augment = o.augment;
  TrainConfig pc = o.pose;
  if ((o.base != nullptr) + (o.init != nullptr) + (o.init_candidate != nullptr) > 1)
    throw std::invalid_argument("a fine-tuning base, a model to go on from and a model to try going on from are three ways of starting: give one");
  const ModelBundle* init = o.init;  // the model every network goes on from: given, or chosen below
  const ModelBundle* from = o.base ? o.base : init;
  if (from) pc.init = std::make_shared<const MlpWeights>(from->pose);
  if (o.choose_augment) {
    const auto candidate = o.init_candidate ? std::make_shared<const MlpWeights>(o.init_candidate->pose) : nullptr;
    const double share = o.choose_share * (candidate ? 0.5 : 1.0);  // of each trial: twice the trials with two starts
    res.augment_trials = choose_augmentation(train, pc, o.augment, share, o.seed, candidate);  // from the model gone on from, if any
    if (!res.augment_trials.empty()) {
      const auto& best = res.augment_trials.front();
      augment = best.augment;
      if (best.from_model) from = init = o.init_candidate;  // the other networks go on from it too
      pc.init = best.weights;  // the time spent on the winner is not lost
      if (pc.seconds > 0) pc.seconds = std::max(1.0, pc.seconds * (1 - share * static_cast<double>(res.augment_trials.size())));
      if (pc.max_epochs > 0) pc.max_epochs = std::max(1, pc.max_epochs - static_cast<int>(pc.max_epochs * share));
    }
  }
  res.augment = augment;
  EpochData aug_pose = nullptr;
  if (augment.any())
    aug_pose = [&](std::mt19937_64& rng, Eigen::MatrixXf& ex, Eigen::MatrixXf& ey) { pose_matrices_augmented(train, augment, rng, ex, ey); };
  pc.name = "pose";
  auto pr = train_mlp(x, y, pc, pose_metric, aug_pose);
  b.pose = pr.weights;
  res.runs.push_back({"pose", pr});

  // Joint centres (when the samples carry them): the same inputs, 20 centres out.
  if (o.train_centres && train.has_centres() && test.has_centres()) {
    Eigen::MatrixXf cx, cy, cxt, cyt;
    centre_matrices(train, cx, cy);
    centre_matrices(test, cxt, cyt);
    const Metric metric = [&test, &cxt](const MlpWeights& w) { return centres_mm(test, mlp_forward(w, cxt)); };
    EpochData aug = nullptr;
    if (augment.any())
      aug = [&](std::mt19937_64& rng, Eigen::MatrixXf& ex, Eigen::MatrixXf& ey) { centre_matrices_augmented(train, augment, rng, ex, ey); };
    TrainConfig cc = o.centres;
    if (from && from->has_centres()) cc.init = std::make_shared<const MlpWeights>(from->centres);
    cc.name = "centres";
    auto cr = train_mlp(cx, cy, cc, metric, aug);
    b.centres = cr.weights;
    res.centres_mm = centres_mm(test, mlp_forward(b.centres, cxt));
    res.runs.push_back({"centres", cr});
  } else if (init && init->has_centres()) {
    b.centres = init->centres;  // no centres in these takes to go on with: the model's stay
  }

  // Labellers: shuffled tips in; a fresh shuffle every epoch.
  std::mt19937_64 rng(o.seed + 7);
  Eigen::MatrixXf lx, lcodes, lcls, tx, tcodes, tcls;
  labeller_matrices(train, rng, lx, lcodes, lcls);
  labeller_matrices(test, rng, tx, tcodes, tcls);
  const Augment* aug = o.augment.any() ? &o.augment : nullptr;
  double best_acc = -1;
  if (o.base) {  // the base's labeller, kept: measured on the held-out frames all the same
    b.labeller = o.base->labeller;
    b.labeller_kind = o.base->labeller_kind;
    (b.labeller_kind == LabellerKind::Codes ? res.codes_accuracy : res.assignment_accuracy) = label_accuracy(b, tx, tcls);
  }
  for (const std::string kind : {"codes", "assignment"}) {
    if (o.base) break;
    if (o.labeller_kind != "both" && o.labeller_kind != kind) continue;
    ModelBundle probe = b;
    probe.labeller_kind = parse_labeller_kind(kind);
    if (init && probe.labeller_kind != init->labeller_kind) continue;  // only the kind there is to go on from
    TrainConfig lc = o.labeller;
    if (init) lc.init = std::make_shared<const MlpWeights>(init->labeller);
    lc.name = "labeller-" + kind;
    lc.loss = kind == "codes" ? Loss::Mse : Loss::Assignment5;
    auto metric = [&](const MlpWeights& w) {
      probe.labeller = w;
      return 1.0 - label_accuracy(probe, tx, tcls);
    };
    EpochData data = [&, kind](std::mt19937_64& r, Eigen::MatrixXf& ex, Eigen::MatrixXf& ey) {
      Eigen::MatrixXf c, k;
      labeller_matrices(train, r, ex, c, k, aug);
      ey = kind == "codes" ? c : k;
    };
    auto lr = train_mlp(lx, kind == "codes" ? lcodes : lcls, lc, metric, data);
    probe.labeller = lr.weights;
    const double acc = label_accuracy(probe, tx, tcls);
    (kind == "codes" ? res.codes_accuracy : res.assignment_accuracy) = acc;
    res.runs.push_back({"labeller-" + kind, lr});
    if (acc > best_acc) {
      best_acc = acc;
      b.labeller = lr.weights;
      b.labeller_kind = probe.labeller_kind;
    }
  }
  res.test = evaluate(b, test, o.seed + 11);
  if (o.baseline) res.baseline_mm = plain_mlp_mm(train, test, o.pose, o.seed);
  if (!o.curves_dir.empty())
    for (const auto& [name, r] : res.runs)
      write_curve_csv(o.curves_dir + "/curve-" + name + ".csv", r,
                      name == "pose" ? "test_cm_per_frame" : name == "centres" ? "test_mm_per_centre" : "test_label_error");

  nlohmann::json info;
  info["pose_training"] = cfg_json(o.pose);
  if (o.base) info["labeller_training"] = "kept from the base model (fine-tuned from it)";
  else info["labeller_training"] = cfg_json(o.labeller);
  if (init) info["initialised_from"] = init->info_json.empty() ? nlohmann::json("a given model") : nlohmann::json::parse(init->info_json).value("data", nlohmann::json("a given model"));
  if (res.centres_mm >= 0) {
    info["centres_training"] = cfg_json(o.centres);
    info["held_out_centres_mm_per_joint"] = res.centres_mm;
  }
  info["labeller_kind_selected"] = labeller_kind_name(b.labeller_kind);
  info["held_out_label_accuracy"] = {{"codes", res.codes_accuracy}, {"assignment", res.assignment_accuracy}};
  auto aug_json = [](const Augment& a) {
    return nlohmann::json{{"tip_noise_m", a.tip_noise}, {"body_jitter_m", a.body_jitter_m}, {"body_jitter_rad", a.body_jitter_rad},
                          {"mount_m", a.mount_m},        {"mount_rad", a.mount_rad},         {"scale_error", a.scale_error}};
  };
  info["augmentation"] = aug_json(augment);
  for (const auto& t : res.augment_trials)
    info["augmentation_trials"].push_back({{"name", t.name}, {"augment", aug_json(t.augment)}, {"validation_mm_per_joint", t.validation_mm}});
  if (res.baseline_mm >= 0) info["plain_mlp_baseline_mm_per_joint"] = res.baseline_mm;
  info["split"] = o.split == Split::RandomFrames ? "frames" : o.split == Split::ByTake ? "take" : "hand";
  info["train_samples"] = res.train_samples;
  info["test_samples"] = res.test_samples;
  nlohmann::json named = nlohmann::json::array();
  for (const auto& p : all.persons)
    if (!p.empty()) named.push_back(p);
  info["persons"] = named;  // only those the takes name
  info["test_report"] = nlohmann::json::parse(report_json(res.test));
  for (const auto& [name, r] : res.runs) info["runs"][name] = {{"epochs", r.epochs}, {"seconds", r.seconds}};
  b.info_json = info.dump();
  return res;
}

std::vector<SweepRun> sweep_runs(const std::string& preset, double sec) {
  std::vector<SweepRun> runs;
  auto cfg = [&](std::vector<int> hidden, Activation a, const std::string& opt, double lr, int batch) {
    TrainConfig c;
    c.hidden = std::move(hidden);
    c.activation = a;
    c.optimizer = opt;
    c.lr = lr;
    c.batch = batch;
    c.seconds = sec;
    c.eval_every = std::max(0.5, sec / 40);
    c.verbose = false;
    return c;
  };
  const std::vector<int> h2{64, 64}, h3{64, 64, 64};
  if (preset == "fig3") {
    // Batch sizes on the paper's base network (15-64-64-45, sigmoid, Adam); 0 = full batch.
    for (int b : {0, 7200, 3600, 1800, 900, 450, 100})
      runs.push_back({b == 0 ? "full batch" : "batch " + std::to_string(b), cfg(h2, Activation::Sigmoid, "adam", 1e-3, b),
                      b == 0 ? 5.48 : b == 1800 ? 4.75 : -1, {}, 0});
  } else if (preset == "fig4") {
    for (int n : {0, 1, 2, 3})
      runs.push_back({std::to_string(n) + " hidden", cfg(std::vector<int>(static_cast<size_t>(n), 64), Activation::Sigmoid, "adam", 1e-3, 1800),
                      n == 0 ? 8.15 : -1, {}, 0});
    for (Activation a : {Activation::Tanh, Activation::Relu, Activation::Elu, Activation::Softsign, Activation::Softplus})
      runs.push_back({activation_name(a), cfg(h2, a, "adam", 1e-3, 1800), a == Activation::Softplus ? 7.73 : a == Activation::Elu ? 4.74 : -1, {}, 0});
    runs.push_back({"adagrad", cfg(h2, Activation::Sigmoid, "adagrad", 1e-2, 1800), 10.24, {}, 0});
    runs.push_back({"sgd", cfg(h2, Activation::Sigmoid, "sgd", 1e-2, 1800), 30.0, {}, 0});
    runs.push_back({"rmsprop", cfg(h2, Activation::Sigmoid, "rmsprop", 1e-3, 1800), -1, {}, 0});
  } else if (preset == "table1") {
    const double paper[16] = {3.075, 3.841, 3.087, 5.077, 2.515, 3.307, 2.548, 3.993,
                              3.087, 3.974, 3.117, 5.193, 2.414, 3.422, 2.431, 4.267};
    int k = 0;
    for (int b : {900, 1800})
      for (const auto& h : {h2, h3})
        for (Activation a : {Activation::Elu, Activation::Softsign})
          for (const std::string opt : {"adam", "adagrad"}) {
            char name[64];
            std::snprintf(name, sizeof name, "%d/%zu/%s/%s", b, h.size(), activation_name(a).c_str(), opt.c_str());
            runs.push_back({name, cfg(h, a, opt, opt == "adam" ? 1e-3 : 1e-2, b), paper[k++], {}, 0});
          }
  } else {
    throw std::invalid_argument("unknown sweep preset '" + preset + "' (fig3, fig4, table1)");
  }
  return runs;
}

void run_sweep(std::vector<SweepRun>& runs, uint64_t seed, int threads) {
  sim::SynthOptions o;
  o.motion.seconds = 75;
  o.motion.rate = 240;
  o.motion.seed = seed;
  o.population.fixed_length = 0.19;
  o.population.side = Side::Right;
  o.capture.occlusion = 0;  // the paper's frames are complete
  o.capture.ghosts = 0;
  auto s = sim::synthesize(o);
  s.capture.take.meta["person"] = "sim-sweep";
  const PoseSamples all = collect_samples({make_source(std::move(s.capture.take), Side::Right)});
  std::vector<size_t> tr, te;
  split_samples(all, Split::RandomFrames, 0.2, seed, tr, te);
  const PoseSamples train = all.subset(tr), test = all.subset(te);
  Eigen::MatrixXf x, y, xt, yt;
  pose_matrices(train, x, y);
  pose_matrices(test, xt, yt);
  const Metric metric = cm_per_frame_metric(test, xt);
  // Each run trains for its budget: what is left is the sum of the budgets still to come.
  double left_s = 0;
  for (const auto& r : runs) left_s += r.cfg.seconds;
  size_t k = 0;
  for (auto& r : runs) {
    r.cfg.threads = threads;
    r.cfg.seed = seed;
    std::fprintf(stderr, "sweep: run %zu of %zu (%.0f %%, about %.0f s left): %s (%zu training, %zu test frames, %.0f s)\n", k + 1, runs.size(),
                 100.0 * static_cast<double>(k) / static_cast<double>(runs.size()), left_s, r.name.c_str(), train.size(), test.size(), r.cfg.seconds);
    left_s -= r.cfg.seconds;
    ++k;
    r.result = train_mlp(x, y, r.cfg, metric);
    r.final_cm = r.result.curve.back().val;
    std::fprintf(stderr, "sweep: %s -> %.3f cm per frame after %d epochs\n", r.name.c_str(), r.final_cm, r.result.epochs);
  }
}

}  // namespace ft::train
