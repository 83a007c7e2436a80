// Predicted joints brought onto one person's kinematic hand (the hand `adapt` fitted), frame by
// frame: each finger's four angles are fitted to its measured tip (closely) and to the
// network's predicted joints (loosely), so that the output keeps the person's bone lengths,
// knuckles and thumb base while the network resolves what the tip alone cannot (how a
// finger shares its flexion between PIP and DIP). solve, eval and serve's frame thread
// (allocation-free); docs/adapt.md.
#pragma once
#include <array>

#include "fingertrack/core/geometry.h"
#include "fingertrack/sim/hand_model.h"

namespace ft::sim {

struct KinematicFitOptions {
  // Chosen on five simulated hands adapted for it (not those of docs/adapt.md's table): tip
  // 0.5-4 mm, joints 7-15 mm, coupling 0.3-3 came within 5 % of one another.
  double tip_sd = 0.002;     ///< how closely the fitted tip follows the measured one (m)
  double joint_sd = 0.010;   ///< how closely the other joints follow the network's (m)
  /// Weight (per rad^2) of a finger's DIP for its coupling to the PIP (2/3 of it), the thumb's
  /// IP for its MCP: the redundant angle where the network does not decide.
  double coupling_weight = 1.0;
  int iterations = 12;       ///< Levenberg-Marquardt iterations per finger and frame at most
  /// A finger's fit stops when a step lowers its cost (the squared residuals in units of their
  /// sd) by less than this: 1e-3 gave the errors of 1e-9 to 0.01 mm in half the time. Absolute,
  /// not relative: from a fresh start (after a gap) the cost is large and its progress slow.
  double tolerance = 1e-3;
};

/// One hand's fit over consecutive frames (each frame starts from the last one's angles).
class KinematicFit {
 public:
  /// hand: the person's hand (side as measured: a left hand's points are mirrored ones).
  explicit KinematicFit(const HandParams& hand, const KinematicFitOptions& opt = {});
  /// Fits one frame. joints: the 20 skin markers in the hand frame of `hand` (joint_index
  /// order: 15 predicted, 5 measured tips). Writes the fitted hand's skin markers (the tips
  /// as measured) and its joint centres (the tips' ends included).
  void fit(const std::array<Vec3, kJoints>& joints, std::array<Vec3, kJoints>& markers, std::array<Vec3, kJoints>& centres) noexcept;
  /// fit() in the world, as a tracker's output has them: joints (world, joint_index order) are
  /// replaced by the fitted hand's skin markers and centres written; world_T_hand: the frame of
  /// `hand` (the rigid body's pose and the calibration's mounting) in that frame.
  void fit_world(const Pose& world_T_hand, std::array<Eigen::Vector3f, kJoints>& joints, std::array<Eigen::Vector3f, kJoints>& centres) noexcept;
  /// Forgets the last frame's angles (after frames without a hand).
  void reset() noexcept;
  /// The angles of the last frame fitted.
  const Dof& angles() const noexcept { return q_; }

 private:
  HandParams hand_;
  KinematicFitOptions opt_;
  Dof q_{};
};

}  // namespace ft::sim
