// BVH (Biovision hierarchy): skeleton with offsets and channels, then motion rows.
#pragma once
#include <string>
#include <vector>

#include "fingertrack/core/take.h"

namespace ft {

struct BvhJoint {
  std::string name;
  int parent = -1;                    ///< -1 for a root
  Vec3 offset{0, 0, 0};               ///< in the parent's frame, file units
  std::vector<std::string> channels;  ///< e.g. Xposition, Zrotation, in file order
  bool end_site = false;
  size_t first_channel = 0;           ///< index of the joint's first channel in a motion row
};

struct Bvh {
  std::vector<BvhJoint> joints;
  double frame_time = 1.0 / 120;
  std::vector<std::vector<double>> motion;  ///< one row per frame, channels in joint order
  size_t channel_count() const;
};

/// Parses a BVH file; errors name the line.
Bvh read_bvh(const std::string& path);
void write_bvh(const std::string& path, const Bvh& bvh);

/// Forward kinematics: world positions of every joint (end sites too) per frame, in file units.
std::vector<std::vector<Vec3>> bvh_positions(const Bvh& bvh);

/// A take whose markers are the BVH joints' positions (metres = file units * unit_m).
Take bvh_to_take(const Bvh& bvh, double unit_m, const std::string& source = "");

}  // namespace ft

#include <array>

namespace ft {

/// A hand skeleton animation from joint positions (what 'solve' estimates): root "Hand" moves
/// with world_T_hand; each finger is a chain base -> ... -> tip (a joint too, with a short End
/// Site) whose rest offsets are the median positions (base) and segment lengths over the
/// frames; each joint's rotation is the smallest rotation turning its bone from the parent's x
/// axis onto the observed direction, and its position channels give its translation from its
/// parent in that frame (replacing the rest OFFSET), so that every joint is reproduced exactly.
/// p_hand: the 20 joints in the hand frame per frame (joint_index order); frames with valid 0
/// repeat the last good pose. unit: file units per metre (100: centimetres).
Bvh hand_bvh_from_positions(const std::vector<Pose>& world_T_hand, const std::vector<std::array<Vec3, 20>>& p_hand,
                            const std::vector<uint8_t>& valid, double rate, double unit = 100.0);

}  // namespace ft
