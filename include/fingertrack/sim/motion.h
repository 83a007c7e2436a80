// Motion generator: key poses and random poses joined by minimum-jerk transitions,
// holds with physiological tremor, the hand moving through a capture volume.
#pragma once
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "fingertrack/sim/hand_model.h"

namespace ft::sim {

/// Where a long simulation is: frames done of total in a stage ("motion", "markers", ...), for a
/// progress display; it only watches (the take is the same with or without it).
using SimProgress = std::function<void(const char* stage, size_t done, size_t total)>;

struct MotionOptions {
  double seconds = 60;
  double rate = 240;
  uint64_t seed = 1;
  double min_transition = 0.15, max_transition = 2.0;  ///< s
  double min_hold = 0.1, max_hold = 1.2;               ///< s
  double key_pose_share = 0.6;  ///< fraction of the other targets taken from the key-pose library
  double grasp_share = 0;       ///< fraction of targets that are grasps of objects (sim/grasps.h); 1: grasps only
  double grasp_hold = 1.5;      ///< a grasp is held longer, up to this (s): the object is being used
  std::string hold_pose;        ///< non-empty: every target is this key pose (e.g. "flat", a calibration take)
  /// Start with the recording protocol of docs/adapt.md (adapt_protocol), then the usual motion.
  bool protocol = false;
  double tremor_deg = 0.02;     ///< physiological tremor amplitude per joint (8-12 Hz): ~10 um at the tip
  double drift_deg = 0.7;       ///< slow postural drift of each joint (sd)
  /// Fingertips stay out of each other (separate_fingertips, frame by frame, keeping the side a
  /// fingertip met the other from); false: the generator before 2026-12-22's fourth session, whose
  /// fingertips could pass through each other (the dated simulated figures of docs were made so).
  bool fingertip_contact = true;
  double contact_release_s = 0.15;  ///< how fast a pushed-aside finger returns to its own path
  Vec3 volume_centre{0, 1.1, 0};     ///< Motive's default world is y-up, metres
  Vec3 volume_half_size{0.5, 0.3, 0.5};
};

struct Motion {
  double rate = 240;
  std::vector<Dof> q;                 ///< joint angles per frame
  std::vector<Pose> world_T_hand;     ///< canonical hand frame per frame
  std::vector<std::string> target;    ///< the pose each frame is heading to or holding
};

/// One scripted target of a motion: head to q in `transition` seconds, hold it `hold` seconds.
struct ScriptedTarget {
  std::string name;
  Dof q;
  double transition, hold;
};

/// The recording protocol that docs/adapt.md asks a lab for before `adapt` (about 27 s): flat hand,
/// spread, fist, the four fingers bent at their knuckles kept straight, then at their middle and
/// end joints with the knuckles straight (hook), each finger alone (bent at the knuckle straight,
/// then curled; the thumb swung out, across the palm, curled), the four pinches.
std::vector<ScriptedTarget> adapt_protocol(const HandParams& h);

/// Generates a motion for one hand, reproducible from opt.seed.
Motion generate_motion(const HandParams& h, const MotionOptions& opt, const SimProgress& progress = {});

/// Minimum-jerk profile s(t) for t in [0, 1].
double minimum_jerk(double t);

}  // namespace ft::sim
