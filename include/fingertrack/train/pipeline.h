// The two networks applied to batches of frames, with Eigen (no LibTorch): what
// 'eval' and 'solve' run, and the reference the real-time tracker must match.
#pragma once
#include <Eigen/Core>
#include <array>
#include <vector>

#include "fingertrack/bundle.h"
#include "fingertrack/features.h"
#include "fingertrack/topology.h"

namespace ft::train {

struct BatchPrediction {
  std::vector<Labels> labels;                        ///< per frame, per input slot
  std::vector<std::array<Vec3, kPredicted>> joints;  ///< per frame, hand frame (right-handed), metres
  std::vector<std::array<Vec3, kJoints>> centres;    ///< the 20 joint centres, when the bundle predicts them
};

/// tips: per frame the five candidates in any order (hand frame, right-handed, metres).
/// With true_order (finger of each slot) given, the labeller is bypassed.
BatchPrediction predict(const ModelBundle& b, const std::vector<std::array<Vec3, kTips>>& tips,
                        const std::vector<float>& scale, const std::vector<std::array<int, kTips>>* true_order = nullptr);

/// Labeller outputs for a batch of features (15 x N) -> decoded labels.
std::vector<Labels> run_labeller(const ModelBundle& b, const Eigen::MatrixXf& x);

}  // namespace ft::train
