// Grasps of objects, generated for each hand: the fingers close on the object's surface as a
// hand does (all joints together until a phalanx touches, then the distal joints until the
// pulp does), the thumb opposes by IK. Families and sizes after the grasp taxonomies of
// Feix et al. 2016 and Cutkosky 1989: power grasps of cylinders 2-10 cm and spheres 3-10 cm,
// mug handles, tools (thin cylinders held obliquely), precision pinches of 0-8 cm aperture with
// each finger, tripods and pen grips, lateral pinches of thin objects (keys, cards).
// These are where fingertips come close to each other (thumb against index around a handle,
// fingers curled round a cylinder): the cases that labelling must survive.
#pragma once
#include <random>
#include <string>
#include <vector>

#include "fingertrack/sim/hand_model.h"

namespace ft::sim {

enum class GraspFamily { Cylinder, Sphere, Handle, Tool, Pinch, Tripod, Lateral };
inline constexpr int kGraspFamilies = 7;
std::string_view grasp_family_name(GraspFamily f);
/// Parses a family name (cylinder, sphere, handle, tool, pinch, tripod, lateral).
GraspFamily parse_grasp_family(std::string_view s);

struct Grasp {
  std::string name;  ///< e.g. "cylinder 6.2 cm", "pinch index 2.5 cm"
  GraspFamily family = GraspFamily::Cylinder;
  double size = 0;   ///< object diameter or pinch aperture (m)
  Dof q{};
  double finger_error = 0;  ///< mean distance of the closing fingers from the surface (m; 0: all touch)
  double thumb_error = 0;   ///< distance of the thumb tip from where it should touch (m)
};

/// One grasp of the family with object size size (m); rng draws the details (which finger
/// pinches, the object's tilt and place, spread). Works for left hands too (computed on the
/// right-hand model, as the key poses are).
Grasp make_grasp(const HandParams& h, GraspFamily family, double size, std::mt19937_64& rng);

/// A grasp of a random family and size within the family's range.
Grasp random_grasp(const HandParams& h, std::mt19937_64& rng);

/// Size range of a family (m).
std::pair<double, double> grasp_size_range(GraspFamily f);

}  // namespace ft::sim
