// The networks applied to batches of frames (no LibTorch): what 'eval' runs. A model of the
// shapes the real-time tracker takes runs on the tracker's own networks (tracker.h), so that eval
// measures what serve and solve compute; any other architecture (sweeps, --config) on the
// generic Eigen networks of mlp.h.
#pragma once
#include <Eigen/Core>
#include <array>
#include <vector>

#include "fingertrack/io/bundle.h"
#include "fingertrack/core/features.h"
#include "fingertrack/core/topology.h"
#include "fingertrack/runtime/tracker.h"

namespace ft::train {

struct BatchPrediction {
  std::vector<Labels> labels;                        ///< per frame, per input slot
  std::vector<std::array<Vec3, kPredicted>> joints;  ///< per frame, hand frame (right-handed), metres
  std::vector<std::array<Vec3, kJoints>> centres;    ///< the 20 joint centres, when the bundle predicts them
};

/// tips: per frame the five candidates in any order (hand frame, right-handed, metres).
/// With true_order (finger of each slot) given, the labeller is bypassed. labeller_orders:
/// TrackerConfig::labeller_orders, for bundles of the real-time tracker's shapes (others run
/// their labeller once).
BatchPrediction predict(const ModelBundle& b, const std::vector<std::array<Vec3, kTips>>& tips,
                        const std::vector<float>& scale, const std::vector<std::array<int, kTips>>* true_order = nullptr,
                        int labeller_orders = TrackerConfig{}.labeller_orders);

/// The labeller orders predict runs for labeller_orders asked of bundle b: 5 only for an
/// assignment labeller of the real-time tracker's shapes (TrackerModel::runs), else 1.
int labeller_orders_run(const ModelBundle& b, int labeller_orders);

/// Labeller outputs for a batch of features (15 x N) -> decoded labels.
std::vector<Labels> run_labeller(const ModelBundle& b, const Eigen::MatrixXf& x);

}  // namespace ft::train
