// An adapted model's kinematic fit (sim/kinematic_fit.h) applied to one tracker frame: the one
// rule that solve, serve, the C API and the Python module share. Header-only, so that ft_hand
// need not know the tracker's output; its callers link ft_hand.
#pragma once
#include "fingertrack/runtime/tracker.h"
#include "fingertrack/sim/kinematic_fit.h"

namespace ft {

/// Fits a solved frame's joints onto the person's hand: out.joints become the fitted hand's skin
/// markers (the tips as measured) and out.centres its joint centres (world, as out's). A frame
/// the tracker did not solve (not initialised) stays as it is and starts the fit afresh.
/// world_T_hand: the hand frame (the last valid rigid body and the mounting). Returns whether it fitted.
inline bool fit_frame(sim::KinematicFit& fit, const Pose& world_T_hand, FrameOutput& out) noexcept {
  if (out.flags & kFlagNotInitialised) {
    fit.reset();
    return false;
  }
  fit.fit_world(world_T_hand, out.joints, out.centres);
  out.has_centres = true;
  return true;
}

}  // namespace ft
