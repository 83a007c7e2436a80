// A hand skeleton with its motion as BVH (centimetres, ZXY rotations), importable in Blender.
#pragma once
#include "fingertrack/io/bvh.h"
#include "fingertrack/sim/hand_model.h"
#include "fingertrack/sim/motion.h"

namespace ft::sim {

/// BVH joint names: "Hand" (root, the canonical hand frame), then "<Finger>_<Joint>".
Bvh hand_to_bvh(const HandParams& h, const Motion& m);

}  // namespace ft::sim
