// The paper's feature transform: fingertip markers in the hand frame to normalised
// spherical coordinates, and joint positions to normalised targets (SPEC §1).
#pragma once
#include <array>
#include <vector>

#include "fingertrack/core/geometry.h"
#include "fingertrack/core/take.h"
#include "fingertrack/core/topology.h"

namespace ft {

inline constexpr int kTips = 5;
inline constexpr int kFeatures = 15;   ///< 5 markers x 3
inline constexpr int kTargets = 45;    ///< 15 joints x 3
inline constexpr int kPredicted = 15;  ///< joints other than the tips

/// Joint indices (0..19) of the 15 predicted joints, finger-major.
const std::array<int, kPredicted>& predicted_joints();

/// One marker in the hand frame to (r / scale, azimuth / pi, elevation / (pi/2)):
/// azimuth = atan2(z, x) about the dorsal axis, elevation = asin(y / r).
void marker_to_features(const Vec3& p_hand, double scale, float* out3);
/// Inverse of marker_to_features.
Vec3 features_to_marker(const float* in3, double scale);

/// Hand scale that the live system can compute from the unlabelled cloud: the 95th
/// percentile, over frames, of the largest fingertip distance from the hand origin
/// (an extended middle finger). Frames with fewer than five candidates are skipped.
double hand_scale_from_radii(const std::vector<double>& max_tip_radius_per_frame);

/// Mirrors a left hand's points into a right hand's (SPEC §4): z -> -z in the hand frame.
inline Vec3 to_right_hand(const Vec3& p_hand, Side side) { return side == Side::Left ? mirror_z(p_hand) : p_hand; }

}  // namespace ft
