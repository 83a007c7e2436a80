// Training pairs from labelled train20 takes: 5 fingertip markers -> 15 joint markers,
// in the canonical hand frame of a right hand (left hands mirrored), normalised by the
// hand scale the live system computes (features.h).
#pragma once
#include "fingertrack/core/labelling.h"  // kFingerCodes
#include <Eigen/Core>
#include <array>
#include <random>
#include <string>
#include <vector>

#include "fingertrack/core/features.h"
#include "fingertrack/core/take.h"
#include "fingertrack/core/topology.h"

namespace ft::train {

struct TakeSource {
  Take take;
  std::string person;      ///< who ("": the take does not say); splits by hand use it
  Side side = Side::Right;  ///< a left hand is mirrored into a right one
  Pose hand_T_body;        ///< rigid-body mounting (identity: the body frame is the hand frame)
  double scale = 0;        ///< hand scale (m) of a calibration; 0: from the take's fingertips (take_hand_scale)
  std::string body = "Hand";
  /// Joint centres of the take's frames, JC_<Finger>_<Joint> in the world (the simulator's
  /// ground truth); no markers: not known.
  Take centres;
  /// Frames not to learn from, increasing (labels disputed: label_audit.h); the others are used.
  std::vector<size_t> left_out;
};

/// The side a take's own names say: meta "hand_side", else a "Left"/"L" prefix of its markers; nullopt when they do not say.
std::optional<Side> named_side(const Take& take);
/// Builds a TakeSource: the side given, else named_side (right when it does not say); person from meta ("" when it does not say).
TakeSource make_source(Take take, std::optional<Side> side = std::nullopt);
/// The joint centres of a simulated take's ground-truth points (its JC_<joint> markers), for TakeSource::centres.
Take joint_centres_of(const Take& truth_points);

struct PoseSamples {
  std::vector<std::array<Vec3, kTips>> tips;          ///< hand frame, right-handed, metres, finger order
  std::vector<std::array<Vec3, kPredicted>> joints;   ///< hand frame, right-handed, metres
  std::vector<float> scale;                           ///< per sample: its take's hand scale (m)
  /// The 20 joint centres (joint_index order) per sample, hand frame, right-handed; empty
  /// unless every source knows them.
  std::vector<std::array<Vec3, kJoints>> centres;
  bool has_centres() const { return !tips.empty() && centres.size() == tips.size(); }
  std::vector<int> take, person;                      ///< indices into the source list / person list
  std::vector<size_t> frame;
  std::vector<std::string> persons;
  size_t size() const { return tips.size(); }
  /// A subset by sample index.
  PoseSamples subset(const std::vector<size_t>& idx) const;
};

/// Every frame with the rigid body, all 5 tips and all 15 joint markers visible.
PoseSamples collect_samples(const std::vector<TakeSource>& sources);

/// The fingertips alone: every frame with the rigid body and the five labelled tips visible
/// (the frames left out excepted), for takes without joint markers (a five-marker capture).
struct TipSamples {
  std::vector<std::array<Vec3, kTips>> tips;  ///< hand frame, right-handed, metres, finger order
  std::vector<float> scale;                   ///< per sample: its take's hand scale (m)
  std::vector<int> take;                      ///< index into the source list
  std::vector<size_t> frame;
  size_t size() const { return tips.size(); }
};
/// The tips of each source's frames (std::invalid_argument naming the take and the tip where one is not labelled).
TipSamples collect_tip_samples(const std::vector<TakeSource>& sources);
/// Whether the take labels all 20 train20 joints (else only its tips can be evaluated).
bool has_all_joints(const Take& take);

/// Hand scale of a take from its fingertip candidates (the live system's rule).
double take_hand_scale(const TakeSource& s);

enum class Split { RandomFrames, ByTake, ByHand };
Split parse_split(const std::string& s);
/// Training and test indices: random frames (test_fraction of them), whole takes or whole
/// persons held out (the last ones in order, at least one, about test_fraction).
void split_samples(const PoseSamples& s, Split how, double test_fraction, uint64_t seed, std::vector<size_t>& train,
                   std::vector<size_t>& test);

/// Network inputs (15 x N) and targets (45 x N) for the pose estimator.
void pose_matrices(const PoseSamples& s, Eigen::MatrixXf& x, Eigen::MatrixXf& y);
/// Inputs (15 x N) and targets (60 x N: the 20 joint centres, over the scale) for the centres network.
void centre_matrices(const PoseSamples& s, Eigen::MatrixXf& x, Eigen::MatrixXf& y);

struct Augment {
  double tip_noise = 0.0;      ///< extra sensor noise sd on the tips (m)
  double body_jitter_m = 0.0;  ///< rigid-body translation jitter sd (m)
  double body_jitter_rad = 0.0;
  double mount_m = 0.0;        ///< mounting offset sd (m), one draw per sample
  double mount_rad = 0.0;
  double scale_error = 0.0;    ///< relative sd of the hand-scale estimate
  bool any() const { return tip_noise > 0 || body_jitter_m > 0 || body_jitter_rad > 0 || mount_m > 0 || mount_rad > 0 || scale_error > 0; }
};
/// The augmentation the default model was trained with (noise, jitter, mounting and scale
/// errors of simulated hands): train's default and adapt's.
Augment simulated_hands_augment();
/// pose_matrices of an augmented copy (a fresh draw each call).
void pose_matrices_augmented(const PoseSamples& s, const Augment& a, std::mt19937_64& rng, Eigen::MatrixXf& x,
                             Eigen::MatrixXf& y);
/// centre_matrices of an augmented copy (a fresh draw each call).
void centre_matrices_augmented(const PoseSamples& s, const Augment& a, std::mt19937_64& rng, Eigen::MatrixXf& x, Eigen::MatrixXf& y);

/// Labeller pairs: each sample's tips in a random order. y_codes: 5 x N finger codes (paper);
/// y_class: 5 x N finger indices of each input slot (assignment labeller).
void labeller_matrices(const PoseSamples& s, std::mt19937_64& rng, Eigen::MatrixXf& x, Eigen::MatrixXf& y_codes,
                       Eigen::MatrixXf& y_class, const Augment* a = nullptr);

/// Pose error of predictions (45 x N, normalised) against the samples: per sample, the sum
/// over the 15 joints of the distance (m); optional per-joint distances (15 x N).
std::vector<double> pose_errors(const PoseSamples& s, const Eigen::MatrixXf& pred, Eigen::MatrixXf* per_joint = nullptr);

}  // namespace ft::train
