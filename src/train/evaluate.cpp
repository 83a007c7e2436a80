#include "fingertrack/train/evaluate.h"

#include <algorithm>
#include <nlohmann/json.hpp>
#include <numeric>

#include "fingertrack/core/topology.h"
#include "fingertrack/sim/kinematic_fit.h"
#include "fingertrack/train/pipeline.h"

namespace ft::train {

namespace {
// The predictions fitted onto the person's hand, sample by sample (each take's consecutive
// frames warm-started from the last): the joints replaced, the centres those of the fit.
void fit_samples_onto_hand(const sim::HandParams& hand, const PoseSamples& s, const std::vector<std::array<Vec3, kTips>>& shuffled,
                   BatchPrediction& p) {
  sim::HandParams right = hand;
  right.side = Side::Right;  // the samples are right-handed (a left hand mirrored)
  sim::KinematicFit fit(right);
  const auto& pj = predicted_joints();
  if (p.centres.size() != s.size()) p.centres.assign(s.size(), {});
  std::array<Vec3, kJoints> in, m, c;
  for (size_t i = 0; i < s.size(); ++i) {
    if (i == 0 || s.take[i] != s.take[i - 1] || s.frame[i] != s.frame[i - 1] + 1) fit.reset();
    for (int slot = 0; slot < kTips; ++slot) in[joint_index(p.labels[i].finger_of_slot[slot], kTipLevel)] = shuffled[i][slot];
    for (int k = 0; k < kPredicted; ++k) in[pj[k]] = p.joints[i][k];
    fit.fit(in, m, c);
    for (int k = 0; k < kPredicted; ++k) p.joints[i][k] = m[pj[k]];
    p.centres[i] = c;
  }
}
}  // namespace

ErrorSummary summarize_errors(const PoseSamples& s, const std::vector<std::array<Vec3, kPredicted>>& joints) {
  ErrorSummary e;
  if (s.size() == 0) return e;
  std::vector<double> single;
  single.reserve(s.size() * kPredicted);
  double sum = 0;
  std::array<double, kFingers> fsum{};
  std::array<size_t, kFingers> fn{};
  const auto& pj = predicted_joints();
  for (size_t i = 0; i < s.size(); ++i)
    for (int k = 0; k < kPredicted; ++k) {
      const double d = (joints[i][k] - s.joints[i][k]).norm();
      sum += d;
      single.push_back(d);
      fsum[joint_finger(pj[k])] += d;
      fn[joint_finger(pj[k])]++;
    }
  e.cm_per_frame = sum / s.size() * 100;
  e.mm_per_joint = sum / single.size() * 1000;
  const size_t k95 = static_cast<size_t>(0.95 * (single.size() - 1));
  std::nth_element(single.begin(), single.begin() + static_cast<long>(k95), single.end());
  e.p95_mm_per_joint = single[k95] * 1000;
  for (int f = 0; f < kFingers; ++f) e.finger_mm[f] = fn[f] ? fsum[f] / fn[f] * 1000 : 0;
  return e;
}

SideDecision detect_side(const ModelBundle& b, const TakeSource& src) {
  // The tips as measured (collected as a right hand, nothing mirrored), handed to the tracker
  // as a cloud in the hand frame.
  TakeSource s = src;
  s.side = Side::Right;
  // A take without joint markers by its tips alone (a train20 take by the frames it is evaluated on).
  TipSamples ps;
  if (has_all_joints(s.take)) {
    PoseSamples all = collect_samples({s});
    ps.tips = std::move(all.tips), ps.scale = std::move(all.scale);
  } else {
    ps = collect_tip_samples({s});
  }
  TrackerConfig cfg;
  cfg.scale = ps.size() ? ps.scale[0] : b.default_scale;
  std::vector<float> m(15);
  const double rate = std::max(1.0, src.take.rate);
  return decide_side(
      b, cfg, ps.size(),
      [&](size_t i) {
        for (int k = 0; k < 5; ++k)
          for (int a = 0; a < 3; ++a) m[3 * k + a] = static_cast<float>(ps.tips[i][k][a]);
        return FrameInput{static_cast<double>(i) / rate, true, Pose{}, m.data(), 5};
      },
      static_cast<size_t>(rate));
}

namespace {
// Each frame's tips in a random order (seed), and the finger of each slot.
struct Shuffled {
  std::vector<std::array<Vec3, kTips>> tips;
  std::vector<std::array<int, kTips>> truth;
};
Shuffled shuffle_tips(const std::vector<std::array<Vec3, kTips>>& tips, uint64_t seed) {
  Shuffled sh{std::vector<std::array<Vec3, kTips>>(tips.size()), std::vector<std::array<int, kTips>>(tips.size())};
  std::mt19937_64 rng(seed);
  std::array<int, kTips> perm{0, 1, 2, 3, 4};
  for (size_t i = 0; i < tips.size(); ++i) {
    std::shuffle(perm.begin(), perm.end(), rng);
    for (int slot = 0; slot < kTips; ++slot) sh.tips[i][slot] = tips[i][perm[slot]];
    sh.truth[i] = perm;
  }
  return sh;
}
// The labeller's labels of the shuffled tips against the truth: frames, accuracy, per finger.
void score_labels(const BatchPrediction& p, const Shuffled& sh, EvalReport& r) {
  const size_t n = sh.tips.size();
  size_t right = 0;
  std::array<size_t, kFingers> fr{};
  for (size_t i = 0; i < n; ++i)
    for (int slot = 0; slot < kTips; ++slot)
      if (p.labels[i].finger_of_slot[slot] == sh.truth[i][slot]) ++right, ++fr[sh.truth[i][slot]];
  r.frames = n;
  r.label_accuracy = n ? static_cast<double>(right) / (5.0 * n) : 0;
  for (int f = 0; f < kFingers; ++f) r.finger_label_accuracy[f] = n ? static_cast<double>(fr[f]) / n : 0;
}
}  // namespace

EvalReport evaluate_labels(const ModelBundle& b, const TipSamples& s, uint64_t seed, int labeller_orders) {
  EvalReport r;
  r.labeller_orders = labeller_orders_run(b, labeller_orders);
  const Shuffled sh = shuffle_tips(s.tips, seed);
  score_labels(predict(b, sh.tips, s.scale, nullptr, labeller_orders), sh, r);
  r.labels_only = true;
  return r;
}

EvalReport evaluate(const ModelBundle& b, const PoseSamples& s, uint64_t seed, const sim::HandParams* hand, int labeller_orders) {
  EvalReport r;
  r.labeller_orders = labeller_orders_run(b, labeller_orders);
  const Shuffled sh = shuffle_tips(s.tips, seed);
  const auto& shuffled = sh.tips;
  const auto& truth = sh.truth;
  auto p = predict(b, shuffled, s.scale, nullptr, labeller_orders);
  score_labels(p, sh, r);
  if (hand) fit_samples_onto_hand(*hand, s, shuffled, p);
  r.end_to_end = summarize_errors(s, p.joints);
  if (s.has_centres() && !p.centres.empty()) {
    double sum = 0;
    for (size_t i = 0; i < s.size(); ++i)
      for (int j = 0; j < kJoints; ++j) sum += (p.centres[i][j] - s.centres[i][j]).norm();
    r.centres_mm = sum / (s.size() * kJoints) * 1000;
  }
  auto t = predict(b, shuffled, s.scale, &truth);
  if (hand) fit_samples_onto_hand(*hand, s, shuffled, t);
  r.true_labels = summarize_errors(s, t.joints);
  return r;
}

std::string report_json(const EvalReport& r) {
  auto errs = [](const ErrorSummary& e) {
    nlohmann::json j;
    j["cm_per_frame"] = e.cm_per_frame;
    j["mm_per_joint"] = e.mm_per_joint;
    j["p95_mm_per_joint"] = e.p95_mm_per_joint;
    for (int f = 0; f < kFingers; ++f) j["per_finger_mm_per_joint"][std::string(finger_name(f))] = e.finger_mm[f];
    return j;
  };
  nlohmann::json j;
  j["frames"] = r.frames;
  j["label_accuracy"] = r.label_accuracy;
  for (int f = 0; f < kFingers; ++f) j["per_finger_label_accuracy"][std::string(finger_name(f))] = r.finger_label_accuracy[f];
  j["sides"] = r.sides;
  if (!r.calibration.empty()) j["calibration"] = r.calibration;
  if (r.labeller_orders > 0) j["labeller_orders"] = r.labeller_orders;
  if (r.labels_only) {
    j["labels_only"] = true;  // no joint markers: no pose error to report
    return j.dump();
  }
  const auto e = errs(r.end_to_end);
  for (auto it = e.begin(); it != e.end(); ++it) j[it.key()] = it.value();
  j["true_labels"] = errs(r.true_labels);
  if (!r.kinematic_fit.empty()) j["kinematic_fit"] = r.kinematic_fit;
  if (r.centres_mm >= 0) j["centres_mm_per_joint"] = r.centres_mm;
  return j.dump();
}

}  // namespace ft::train
