// Training a whole bundle, and the paper's experiments (Fig. 3, Fig. 4, Table 1).
#pragma once
#include <string>
#include <vector>

#include "fingertrack/io/bundle.h"
#include "fingertrack/train/dataset.h"
#include "fingertrack/train/evaluate.h"
#include "fingertrack/train/trainer.h"

namespace ft::train {

struct BundleOptions {
  TrainConfig pose, labeller;
  TrainConfig centres;        ///< the joint-centres network, when the samples carry centres
  bool train_centres = false;
  /// Choose the augmentation by validation: a fifth of the training takes held out, the pose
  /// estimator trained with each candidate (none, half, full) for choose_share of its budget
  /// (seconds or epochs), the best kept and trained on from its weights with all training takes
  /// for the rest. Needs two or more training takes; the time comes out of the pose estimator's
  /// (with an epoch budget the kept network gets all its epochs, the others come on top).
  bool choose_augment = false;
  double choose_share = 0.15;
  /// Also train a plain MLP (3 x 64 ELU, hand-frame positions in and out, no features, no
  /// augmentation) on the same split for as long as the pose estimator, to compare against.
  bool baseline = false;
  std::string labeller_kind = "both";  ///< codes, assignment, or both (the better on held-out data is kept)
  Augment augment;
  Split split = Split::RandomFrames;
  double test_fraction = 0.2;
  uint64_t seed = 1;
  std::string curves_dir;  ///< where learning curves go (CSV); empty: nowhere
  /// Fine-tuning: the pose and centres networks start from this bundle's weights and its
  /// labeller is kept as it is (not trained); nullptr: everything from scratch.
  const ModelBundle* base = nullptr;
  /// Going on from a model: every network (the labeller only of this model's kind) starts from
  /// this bundle's weights and is trained as usual; nullptr: random initialisation.
  const ModelBundle* init = nullptr;
  /// With choose_augment: a model the trials also start from (each candidate then gets half of
  /// choose_share); when one of those wins, every network goes on from this model as with init.
  const ModelBundle* init_candidate = nullptr;
};

struct BundleResult {
  ModelBundle bundle;
  EvalReport test;                     ///< end to end on the held-out samples
  double codes_accuracy = -1, assignment_accuracy = -1;  ///< held-out, -1 when not trained
  double centres_mm = -1;                                ///< held-out joint-centre error (mm per joint), -1 when not trained
  struct AugmentTrial {
    std::string name;
    Augment augment;
    double validation_mm = 0;  ///< mm per joint on the held-out take
    std::shared_ptr<const MlpWeights> weights;  ///< what the trial reached (the kept one is trained on)
    bool from_model = false;                    ///< started from the candidate model (BundleOptions::init_candidate)
  };
  std::vector<AugmentTrial> augment_trials;  ///< when chosen by validation (the first is the one kept)
  Augment augment;                           ///< what the pose estimator was trained with
  double baseline_mm = -1;                   ///< the plain MLP on the test part (mm per joint), -1 when not trained
  std::vector<std::pair<std::string, TrainResult>> runs;
  size_t train_samples = 0, test_samples = 0;
};

/// Trains the labeller(s), the pose estimator and (train_centres, with samples that carry them)
/// the joint-centres network on the samples, and evaluates on the held-out part.
BundleResult train_bundle(const PoseSamples& all, const BundleOptions& o);

/// The candidates none, half and full (the given augmentation), each used to train the pose
/// estimator for share of its budget on the training samples but one take, ranked by the error
/// on that take; with start_too, each also from those weights. Empty with fewer than two takes.
std::vector<BundleResult::AugmentTrial> choose_augmentation(const PoseSamples& train, const TrainConfig& pose, const Augment& given, double share,
                                                            uint64_t seed, std::shared_ptr<const MlpWeights> start_too = nullptr);
/// The plain MLP baseline (see BundleOptions::baseline): its error on test, mm per joint.
double plain_mlp_mm(const PoseSamples& train, const PoseSamples& test, const TrainConfig& pose, uint64_t seed);

/// Writes a learning curve as CSV: seconds, epoch, train_loss, validation.
void write_curve_csv(const std::string& path, const TrainResult& r, const std::string& val_name);

struct SweepRun {
  std::string name;
  TrainConfig cfg;
  double paper_cm = -1;  ///< the paper's number where it gives one
  TrainResult result;
  double final_cm = 0;   ///< cm_per_frame on the test frames at the end
};

/// The runs of a preset: fig3 (batch sizes), fig4 (hidden layers, activations, optimisers), table1 (16 runs).
std::vector<SweepRun> sweep_runs(const std::string& preset, double seconds_per_run);
/// Runs them on one simulated hand: 18,000 frames (75 s at 240 Hz), 14,400 for training and
/// 3,600 for testing, split at random (the paper's protocol).
void run_sweep(std::vector<SweepRun>& runs, uint64_t seed, int threads);

}  // namespace ft::train
