// Kinematic hand model: anthropometric skeleton, anatomical degrees of freedom,
// clinical joint limits and couplings. Sources of every number: docs/hand-model.md.
#pragma once
#include <algorithm>
#include <array>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "fingertrack/core/geometry.h"
#include "fingertrack/core/take.h"
#include "fingertrack/core/topology.h"

namespace ft::sim {


/// Degrees of freedom per finger, in radians. Thumb: CMC flexion, CMC (palmar)
/// abduction, MCP flexion, IP flexion. Fingers: MCP flexion, MCP abduction (away from
/// the middle finger; for the middle finger towards the ulnar side), PIP, DIP.
inline constexpr int kDofPerFinger = 4;
inline constexpr int kDof = kFingers * kDofPerFinger;
using Dof = std::array<double, kDof>;
constexpr int dof_index(int finger, int k) { return finger * kDofPerFinger + k; }
/// "Thumb_CMC_flex", "Index_MCP_abd", ...
std::string dof_name(int i);

struct JointLimits {
  Dof lo{}, hi{};
};
/// Active range of motion (radians), after AAOS and Hume et al. 1990.
const JointLimits& joint_limits();

/// Clamps to the limits and applies the couplings of real hands: DIP follows PIP,
/// ring and pinky (and middle) pull each other along, abduction narrows with MCP flexion.
Dof apply_couplings(const Dof& q);

/// Geometry of one person's hand, expressed for a right hand in the canonical hand
/// frame (SPEC §4); a left hand is this mirrored through z = 0.
struct HandParams {
  double hand_length = 0.19;  ///< wrist crease to middle fingertip (m)
  Side side = Side::Right;
  std::string group = "adult male";
  Vec3 wrist{0, 0, 0};                         ///< wrist joint centre
  std::array<Vec3, kFingers> base{};           ///< thumb CMC, finger MCP joint centres
  std::array<std::array<double, 3>, kFingers> seg{};  ///< segment lengths distal of the base (m)
  std::array<double, kFingers> splay{};        ///< rest direction of each finger about y (rad, + ulnar)
  double thumb_yaw = 0, thumb_pitch = 0, thumb_roll = 0;  ///< thumb metacarpal rest orientation (rad)
  double opposition = 0.45;  ///< thumb metacarpal pronation per radian of CMC flexion + abduction
  std::array<std::array<double, kLevels>, kFingers> skin{};  ///< joint centre to dorsal skin (m), [3] = nail
  double marker_radius = 0.002;                ///< 4 mm markers
  Pose hand_T_body;                            ///< mounting of the rigid body on the hand
  std::vector<BodyMarker> body_markers;        ///< rigid-body markers in the body frame
};

/// A mean hand of the given length (no individual variation), its markers of the given radius (m).
HandParams nominal_hand(double hand_length, Side side = Side::Right, double marker_radius = HandParams{}.marker_radius);
/// Throws std::invalid_argument (who in front) unless 0 < radius < 25 mm: the radius (m) of a lab's markers.
void check_marker_radius(double radius, const std::string& who);

struct PopulationOptions {
  double min_length = 0.14, max_length = 0.23;
  double fixed_length = 0;  ///< > 0: this hand length
  std::optional<Side> side;  ///< nullopt: either, at random
  double mount_offset = 0;  ///< sd of the rigid body's placement error (m)
  double mount_rotation = 0;  ///< sd of its rotation error (rad)
  double marker_diameter = 0.004;  ///< the markers' diameter (m): 4 mm as the SPEC's lab, larger on gloves
};
/// Draws one person from the population: length, sex/age group, proportions, spacing.
HandParams sample_hand(std::mt19937_64& rng, const PopulationOptions& opt = {});

/// Posed hand in the hand frame (already mirrored for a left hand).
struct HandState {
  std::array<Vec3, kJoints> joint{};   ///< joint centres; level 3 = end of the fingertip
  std::array<Mat3, kJoints> frame{};   ///< orientation of the segment distal of each joint (level 3: distal phalanx)
  Vec3 wrist{0, 0, 0};
};

/// Forward kinematics of hand parameters and joint angles.
void forward_kinematics(const HandParams& h, const Dof& q, HandState& out);

/// Local rotation of each segment relative to its parent (the hand for level 0), as
/// used by BVH: frame[j] = frame[parent] * local[j]. Right-hand convention, mirrored for left.
std::array<Mat3, kJoints> local_rotations(const HandParams& h, const Dof& q);

/// Skin markers: dorsal surface over each joint, on the nail for tips (hand frame).
/// slide[j] moves marker j along its segment (m), as skin does over a flexing joint.
void skin_markers(const HandParams& h, const HandState& s, const std::array<double, kJoints>& slide,
                  std::array<Vec3, kJoints>& out);

/// The DOF whose flexion draws the dorsal skin over marker `joint` distally (-1: none, the nails).
int flexion_dof(int joint);
/// How far the dorsal skin over a joint is drawn distally by its flexion (m): ~0.05 mm per
/// degree, none in extension (the capture's skin model, scale 1; markers.cpp adds its wander).
inline double flexion_slide(double flexion_rad) { return 0.00005 * std::max(0.0, flexion_rad) / (3.14159265358979323846 / 180.0); }

/// One finger's joint centres and skin markers (hand frame, mirrored for a left hand) in pose q,
/// the markers drawn by flexion_slide as the capture's are on average: forward_kinematics and
/// skin_markers for that finger alone.
void finger_points(const HandParams& h, const Dof& q, int finger, std::array<Vec3, kLevels>& centres, std::array<Vec3, kLevels>& markers);

/// Radius of finger f's distal phalanx taken as a capsule about its bone (m): 1.5 x the nail's
/// depth over the bone, so that two fingertips touch with their bones about 12-13 mm apart (an
/// adult's fingertips are 15-18 mm broad and 12-14 mm deep, soft tissue that gives when pressed).
double fingertip_radius(const HandParams& h, int finger);
/// How far the distal phalanges of fingers a and b, as capsules, overlap in pose s (m; <= 0: apart).
double fingertip_overlap(const HandParams& h, const HandState& s, int a, int b);
/// The deepest of the ten pairs' overlaps in pose s (m; <= 0: no two fingertips touch) and its fingers.
struct FingertipOverlap {
  double depth;
  int a, b;
};
FingertipOverlap deepest_fingertip_overlap(const HandParams& h, const HandState& s);
/// The pose q with no two fingertips through each other: each overlap removed by the smallest
/// change of the two fingers' joints (thumb: its four; fingers: MCP flexion and abduction, PIP
/// with its DIP), within the limits and couplings. q itself where nothing overlaps; a pose that
/// moves smoothly stays smooth (the change grows from zero as the fingertips meet).
Dof separate_fingertips(const HandParams& h, const Dof& q);

/// Damped least-squares IK on the thumb's four DOF bringing the thumb tip to target (hand frame).
/// Returns the remaining distance (m).
double solve_thumb_to(const HandParams& h, Dof& q, const Vec3& target);

/// JSON text of hand parameters (hand.json's "hand", a simulated take's truth), and back.
/// hand_from_json throws (nlohmann::json's exceptions, std::invalid_argument) on a bad one.
std::string hand_to_json(const HandParams& h);
HandParams hand_from_json(const std::string& text);
/// The hand of a file: adapt's hand.json ("hand" inside), a simulated take's truth.json, or a
/// hand alone. Throws FormatError naming the file (its line and column for bad JSON).
HandParams read_hand_json(const std::string& path);

/// How a caller of adapted_hand names, in its errors, the setting and what uses the model.
struct FitRuleWords {
  std::string option = "--kinematic-fit";                ///< "<option> on", "<option> off"
  std::string solved_with = "the take is solved with";   ///< "... lives in the frame of X, but <solved_with> Y"
  std::string taken_for = "the take is taken for a";     ///< "fitted on a left hand, <taken_for> right one"
  std::string side_hint = "--side, or ";                 ///< what else mends a side that differs
};
/// The person's hand of an adapted model (MODEL/hand.json) for the kinematic fit, the one rule
/// of solve, eval, serve and the Python module: with mode "auto" when there is one, with "on"
/// always (an error naming the file when there is none), never with "off". The fitted hand lives
/// in the frame of the model's own calibration.json: throws std::invalid_argument naming both
/// when calibration_used is another (or none), or when side is not the hand's.
std::optional<HandParams> adapted_hand(const std::string& model_dir, const std::string& mode, const std::string& calibration_used, Side side,
                                       const FitRuleWords& words = {});

}  // namespace ft::sim
