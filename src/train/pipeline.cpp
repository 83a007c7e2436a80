#include "fingertrack/train/pipeline.h"

namespace ft::train {

std::vector<Labels> run_labeller(const ModelBundle& b, const Eigen::MatrixXf& x) {
  const Eigen::MatrixXf out = mlp_forward(b.labeller, x);
  std::vector<Labels> l(static_cast<size_t>(x.cols()));
  for (long i = 0; i < x.cols(); ++i) l[static_cast<size_t>(i)] = decode_labels(b.labeller_kind, out.col(i).data());
  return l;
}

BatchPrediction predict(const ModelBundle& b, const std::vector<std::array<Vec3, kTips>>& tips, const std::vector<float>& scale,
                        const std::vector<std::array<int, kTips>>* true_order) {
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
