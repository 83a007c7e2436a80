// Calibration of a hand's rigid body from a few seconds of a flat, open hand: the mounting
// (rotation and translation of the body on the hand) and the hand scale.
#pragma once
#include <array>
#include <optional>
#include <vector>

#include "fingertrack/core/geometry.h"
#include "fingertrack/core/topology.h"

namespace ft::sim {

struct FlatHandCalibration {
  Pose hand_T_body;       ///< p_hand = hand_T_body * p_body
  double scale = 0;       ///< hand scale (features.h's rule) measured from the hand origin found
  double hand_length = 0; ///< length of the nominal hand that fits the tips (m)
  Side side = Side::Right;  ///< side used (given, or the better fit)
  double plane_rms = 0;   ///< fingertips' distance from their plane, rms (m)
  double fit_rms = 0;     ///< fingertips' distance from the fitted nominal flat hand, rms (m)
  size_t frames = 0;
};

/// Largest fit_rms of a take that calibrate takes for a flat, open hand (m). Measured
/// 2026-12-18: 26 simulated flat-hand takes of the population (mounting errors up to 9 mm, 6°)
/// 2.3-6.1 mm; simulated takes of ordinary motion and of grasps 14.8-25.3 mm; the real
/// Qualisys capture (no flat hand in it) 12.9 mm, whose calibration turned the frame by 35°.
inline constexpr double kFlatHandMaxFitRms = 0.010;

/// Fits the flat pose of a nominal hand to five fingertips per frame, given in the rigid body's
/// frame (any order). The tips' plane gives the back of the hand and its normal; the fingertips'
/// mean position against the nominal hand's (of the length that matches their spread) gives the
/// finger direction and where the canonical origin lies. side: the hand given, or nullopt: whichever fits
/// better. marker_radius: the lab's markers' (m; the SPEC's 4 mm markers unless said): a larger
/// marker sits farther off the nail, and a frame fitted with the wrong size sits farther from the
/// hand. Throws std::invalid_argument with fewer than 10 frames or a radius outside 0-25 mm.
FlatHandCalibration calibrate_flat_hand(const std::vector<std::array<Vec3, 5>>& tips_body, std::optional<Side> side = std::nullopt,
                                        double marker_radius = 0.002);

}  // namespace ft::sim
