#include "fingertrack/train/adapt.h"

#include <Eigen/Cholesky>
#include <chrono>
#include <cstdio>
#include <random>

#include "fingertrack/sim/capture.h"
#include "fingertrack/train/dataset.h"

namespace ft::train {

std::vector<sim::HandParams> hands_around(const sim::HandFit& fit, int n, uint64_t seed, double spread) {
  std::vector<sim::HandParams> out;
  if (n <= 0) return out;
  out.push_back(fit.hand);
  const size_t k = fit.theta.size();
  Eigen::MatrixXd cov = Eigen::Map<const Eigen::MatrixXd>(fit.cov.data(), static_cast<long>(k), static_cast<long>(k));
  // The fit's covariance treats the frames as independent and the model as exact; neither is
  // (neighbouring frames share their noise, skin slides, the phalanges' split is assumed), so
  // the hands are spread wider than it says: a model sure of a slightly wrong hand is worse
  // than the population's (measured, docs/adapt.md).
  cov = spread * spread * 0.5 * (cov + cov.transpose());
  Eigen::LLT<Eigen::MatrixXd> llt(cov);
  Eigen::MatrixXd l = llt.info() == Eigen::Success ? Eigen::MatrixXd(llt.matrixL()) : Eigen::MatrixXd(cov.diagonal().cwiseMax(0).cwiseSqrt().asDiagonal());
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01(0, 1);
  for (int i = 1; i < n; ++i) {
    Eigen::VectorXd z(static_cast<long>(k));
    for (auto& v : z) v = n01(rng);
    const Eigen::VectorXd d = l * z;
    std::vector<double> th = fit.theta;
    for (size_t j = 0; j < k; ++j) th[j] += d[static_cast<long>(j)];
    sim::HandParams h = sim::hand_of_theta(fit, th);
    // What the tips cannot tell varies as in the population (sample_hand): the split of each
    // finger's length between its phalanges (its total kept) and the soft tissue.
    for (int f = 0; f < kFingers; ++f) {
      const double total = h.seg[f][0] + h.seg[f][1] + h.seg[f][2];
      for (auto& s : h.seg[f]) s *= std::exp(0.035 * n01(rng));
      const double now = h.seg[f][0] + h.seg[f][1] + h.seg[f][2];
      for (auto& s : h.seg[f]) s *= total / now;
      for (auto& s : h.skin[f]) s *= std::exp(0.10 * n01(rng));
    }
    h.group = "around the fit";
    out.push_back(std::move(h));
  }
  return out;
}

AdaptResult adapt_bundle(const ModelBundle& base, const std::vector<sim::HandParams>& hands, const AdaptOptions& opt) {
  if (hands.empty()) throw std::invalid_argument("adapt: no hand to simulate");
  if (!base.has_centres()) throw std::invalid_argument("adapt: the base model predicts no joint centres; adapt fine-tunes a model trained on simulated hands (e.g. models/default)");
  AdaptResult r;
  r.hands = hands;
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<TakeSource> sources;
  std::mt19937_64 rng(opt.seed * 7919 + 17);
  for (size_t i = 0; i < hands.size(); ++i)
    for (int k = 0; k < opt.takes_per_hand; ++k) {
      sim::MotionOptions mo;
      mo.seconds = opt.seconds;
      mo.rate = opt.rate;
      mo.seed = rng();
      mo.grasp_share = opt.grasp_share;
      sim::CaptureOptions co;
      co.seed = rng();
      const auto motion = sim::generate_motion(hands[i], mo);
      auto cap = sim::simulate_capture(hands[i], motion, co);
      cap.take.meta["person"] = "adapted";
      cap.take.source = "simulated hand " + std::to_string(i) + " (" + hands[i].group + ") take " + std::to_string(k);
      sources.push_back(make_source(std::move(cap.take), hands[i].side));
      sources.back().centres = joint_centres_of(cap.truth.points);
    }
  const auto samples = collect_samples(sources);
  const auto t1 = std::chrono::steady_clock::now();
  r.simulate_s = std::chrono::duration<double>(t1 - t0).count();
  if (opt.verbose)
    std::fprintf(stderr, "adapt: simulated %zu hands x %d takes x %.0f s: %zu frames in %.1f s\n", hands.size(), opt.takes_per_hand, opt.seconds,
                 samples.size(), r.simulate_s);

  BundleOptions o;
  o.base = &base;
  o.seed = opt.seed;
  // Held out: whole takes (the last ones), so the figure is for motions the networks did not see.
  o.split = Split::ByTake;
  o.test_fraction = 0.1;
  o.pose.seconds = 0.6 * opt.budget_s;
  o.pose.lr = opt.lr;
  o.pose.threads = opt.threads;
  o.pose.seed = opt.seed;
  o.pose.verbose = opt.verbose;
  o.centres = o.pose;
  o.centres.seconds = 0.4 * opt.budget_s;
  o.train_centres = true;
  // The augmentation of the default model: the real take's noise, jitter and mounting error.
  o.augment = simulated_hands_augment();
  r.trained = train_bundle(samples, o);
  r.train_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  return r;
}

}  // namespace ft::train
