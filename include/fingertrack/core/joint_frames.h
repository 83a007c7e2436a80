// Rotations of the hand's bones from its 20 joint positions, for engines that drive a skinned
// hand (OSC, C API users). Positions of a chain fix each bone's direction; the twist about the
// bone does not show in positions, so it is referenced to the knuckle line.
#pragma once
#include <Eigen/Geometry>
#include <array>

#include "fingertrack/core/topology.h"

namespace ft {

/// World rotation of the bone that starts at each joint (joint_index order), from joint
/// positions p (world). Each bone's frame: x along the bone towards the distal joint, y towards
/// the back of the hand (dorsal), z = x × y. The dorsal direction is the knuckle line
/// (Index_MCP → Pinky_MCP for a right hand, the reverse for a left) made perpendicular to the
/// bone and turned by 90° about it; where the bone is nearly parallel to the knuckle line
/// (a thumb across the palm), the palm's normal is used instead. A tip takes its last bone's
/// rotation. Degenerate input (coincident joints) gives the parent's rotation, or identity.
std::array<Eigen::Quaternionf, 20> bone_rotations(const std::array<Eigen::Vector3f, 20>& p, Side side) noexcept;

}  // namespace ft
