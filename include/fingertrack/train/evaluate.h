// End-to-end evaluation on labelled train20 takes: shuffle the fingertips of every
// frame, label them, estimate the pose, compare with the recorded joint markers.
#pragma once
#include <string>
#include <vector>

#include "fingertrack/io/bundle.h"
#include "fingertrack/runtime/side.h"
#include "fingertrack/core/topology.h"
#include "fingertrack/sim/hand_model.h"
#include "fingertrack/train/dataset.h"

namespace ft::train {

struct ErrorSummary {
  double cm_per_frame = 0;   ///< SPEC §2: mean over frames of the summed joint errors (cm)
  double mm_per_joint = 0;   ///< cm_per_frame / 15 in mm
  double p95_mm_per_joint = 0;  ///< 95th percentile of single joint errors (mm)
  std::array<double, kFingers> finger_mm{};  ///< mean joint error per finger (mm)
};

struct EvalReport {
  size_t frames = 0;
  double label_accuracy = 0;
  std::array<double, kFingers> finger_label_accuracy{};
  ErrorSummary end_to_end, true_labels;
  double centres_mm = -1;  ///< joint centres, end to end (mm per joint, all 20), when model and samples have them
  std::vector<std::string> sides;  ///< per take: the side used and how it was found
  std::string calibration;         ///< the calibration file whose mounting and scale were used ("": none)
  std::string kinematic_fit;       ///< the hand.json the joints were fitted onto ("": the networks' own)
  bool labels_only = false;        ///< the takes have no joint markers: the labels scored, no pose error measured
  int labeller_orders = 0;         ///< the labeller orders the labels were decoded with (labeller_orders_run)
};

/// Decides a take's side from its fingertips (side.h: the side whose labeller explains them
/// decisively better); undecided when they do not tell.
SideDecision detect_side(const ModelBundle& b, const TakeSource& s);

/// Evaluates the bundle on the samples (already in right-hand frames). seed: tip shuffling.
/// hand: the person's hand (adapt's hand.json), onto which the predicted joints are fitted
/// frame by frame as solve does (sim/kinematic_fit.h); none: the networks' joints.
EvalReport evaluate(const ModelBundle& b, const PoseSamples& s, uint64_t seed, const sim::HandParams* hand = nullptr,
                    int labeller_orders = TrackerConfig{}.labeller_orders);
/// Evaluates the bundle's labeller alone on the samples' fingertips (already in right-hand
/// frames): shuffled as evaluate shuffles them, labelled, scored; labels_only set.
EvalReport evaluate_labels(const ModelBundle& b, const TipSamples& s, uint64_t seed, int labeller_orders = TrackerConfig{}.labeller_orders);
/// Summary of pose errors of a batch of predictions.
ErrorSummary summarize_errors(const PoseSamples& s, const std::vector<std::array<Vec3, kPredicted>>& joints);

/// The report as one JSON object (the keys SPEC §2 names).
std::string report_json(const EvalReport& r);

}  // namespace ft::train
