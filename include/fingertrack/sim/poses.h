// A library of named key poses and random plausible poses.
#pragma once
#include <random>
#include <string>
#include <vector>

#include "fingertrack/sim/hand_model.h"

namespace ft::sim {

struct KeyPose {
  std::string name;
  Dof q;
};

/// The named key poses (flat, spread, fist, point, pinches, grasps, gestures, counting …)
/// for one hand; pinches and grips bring the thumb to its target by IK for this hand's size.
std::vector<KeyPose> key_poses(const HandParams& h);

/// The key pose of that name in lib, or nullptr.
const KeyPose* find_key_pose(const std::vector<KeyPose>& lib, const std::string& name);

/// Names of the key poses, in library order.
std::vector<std::string> key_pose_names();

/// A random pose within comfortable ranges, with the couplings applied.
Dof random_pose(std::mt19937_64& rng);

}  // namespace ft::sim
