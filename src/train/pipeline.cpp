#include "fingertrack/train/pipeline.h"

#include <stdexcept>

#include "fingertrack/runtime/tracker.h"

namespace ft::train {

std::vector<Labels> run_labeller(const ModelBundle& b, const Eigen::MatrixXf& x) {
  const Eigen::MatrixXf out = mlp_forward(b.labeller, x);
  std::vector<Labels> l(static_cast<size_t>(x.cols()));
  for (long i = 0; i < x.cols(); ++i) l[static_cast<size_t>(i)] = decode_labels(b.labeller_kind, out.col(i).data());
  return l;
}

namespace {
// The runtime's own networks (tracker.h), frame by frame: what eval measures is then what the
// tracker computes. Only for the shapes the real-time tracker runs (15-64-64-64-…).
BatchPrediction predict_runtime(const ModelBundle& b, const Tracker& tr, const std::vector<std::array<Vec3, kTips>>& tips,
                                const std::vector<float>& scale, const std::vector<std::array<int, kTips>>* true_order) {
  BatchPrediction p;
  const size_t n = tips.size();
  p.labels.resize(n);
  p.joints.resize(n);
  if (b.has_centres()) p.centres.resize(n);
  std::array<Eigen::Vector3f, kTips> c, sorted;
  std::array<Eigen::Vector3f, kPredicted> j;
  std::array<Eigen::Vector3f, kJoints> cs;
  float raw[25];
  for (size_t i = 0; i < n; ++i) {
    for (int s = 0; s < kTips; ++s) c[s] = tips[i][s].cast<float>();
    Labels& l = p.labels[i];
    if (true_order) {
      l.finger_of_slot = (*true_order)[i];
      l.confidence.fill(1.0f);
      l.min_confidence = 1.0f;
    } else {
      tr.labeller_logits(c, scale[i], raw);
      l = decode_labels(b.labeller_kind, raw);
    }
    for (int s = 0; s < kTips; ++s) sorted[l.finger_of_slot[s]] = c[s];
    tr.pose_only(sorted, scale[i], j);
    for (int k = 0; k < kPredicted; ++k) p.joints[i][k] = j[k].cast<double>();
    if (b.has_centres() && tr.centres_only(sorted, scale[i], cs))
      for (int k = 0; k < kJoints; ++k) p.centres[i][k] = cs[k].cast<double>();
  }
  return p;
}
}  // namespace

int labeller_orders_run(const ModelBundle& b, int labeller_orders) {
  return labeller_orders >= 5 && b.labeller_kind == LabellerKind::Assignment && TrackerModel::runs(b) ? 5 : 1;
}

BatchPrediction predict(const ModelBundle& b, const std::vector<std::array<Vec3, kTips>>& tips, const std::vector<float>& scale,
                        const std::vector<std::array<int, kTips>>* true_order, int labeller_orders) {
  // Another architecture (a sweep's, a --config of other sizes) runs on the generic networks below.
  if (TrackerModel::runs(b)) {
    TrackerConfig cfg;
    cfg.labeller_orders = labeller_orders;
    return predict_runtime(b, Tracker(TrackerModel::load(b), cfg), tips, scale, true_order);
  }
  const long n = static_cast<long>(tips.size());
  BatchPrediction p;
  Eigen::MatrixXf x(kFeatures, n);
  for (long i = 0; i < n; ++i)
    for (int s = 0; s < kTips; ++s) marker_to_features(tips[static_cast<size_t>(i)][s], scale[static_cast<size_t>(i)], x.col(i).data() + 3 * s);
  if (true_order) {
    p.labels.resize(static_cast<size_t>(n));
    for (long i = 0; i < n; ++i) {
      p.labels[static_cast<size_t>(i)].finger_of_slot = (*true_order)[static_cast<size_t>(i)];
      p.labels[static_cast<size_t>(i)].confidence.fill(1.0f);
      p.labels[static_cast<size_t>(i)].min_confidence = 1.0f;
    }
  } else {
    p.labels = run_labeller(b, x);
  }
  // Sort the candidates by finger for the pose estimator.
  Eigen::MatrixXf xs(kFeatures, n);
  for (long i = 0; i < n; ++i)
    for (int s = 0; s < kTips; ++s) xs.block<3, 1>(3 * p.labels[static_cast<size_t>(i)].finger_of_slot[s], i) = x.block<3, 1>(3 * s, i);
  const Eigen::MatrixXf y = mlp_forward(b.pose, xs);
  p.joints.resize(static_cast<size_t>(n));
  for (long i = 0; i < n; ++i)
    for (int k = 0; k < kPredicted; ++k)
      p.joints[static_cast<size_t>(i)][k] = y.block<3, 1>(3 * k, i).cast<double>() * scale[static_cast<size_t>(i)];
  if (b.has_centres()) {
    const Eigen::MatrixXf c = mlp_forward(b.centres, xs);
    p.centres.resize(static_cast<size_t>(n));
    for (long i = 0; i < n; ++i)
      for (int k = 0; k < kJoints; ++k) p.centres[static_cast<size_t>(i)][k] = c.block<3, 1>(3 * k, i).cast<double>() * scale[static_cast<size_t>(i)];
  }
  return p;
}

}  // namespace ft::train
