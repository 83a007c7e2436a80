// The hand fitted to a take's five fingertips over its motion: what adapt fits a person's hand
// from, and what calibrate --from-motion takes the rigid body's mounting from.
#pragma once
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "fingertrack/core/geometry.h"
#include "fingertrack/core/take.h"
#include "fingertrack/runtime/tracker.h"
#include "fingertrack/sim/hand_fit.h"
#include "take_setup.h"

namespace ft::cli {

/// The prior of the mounting when the fit frees it (adapt --fit-mounting, calibrate
/// --from-motion): within about 20 mm and 20 degrees of the frame the tips are given in.
inline constexpr double kFreeMountSdM = 0.02, kFreeMountSdRad = 0.35;

/// The take's track labelled as each finger's tip (<Finger>_Tip), -1 where none is.
std::array<int, kFingers> labelled_tip_tracks(const Take& t);
/// Whether every finger has one.
bool all_labelled(const std::array<int, kFingers>& tracks);

/// setup_take for a fit to the take's tips (adapt, calibrate --from-motion): a take whose
/// fingertips are labelled (a 20-marker take, a labelled capture) has no cloud for the side
/// test to run on, so with side "auto" and no side in its names the test runs on a copy with
/// those labels taken off.
TakeSetup setup_take_for_fit(const std::string& take_path, const Take& in, size_t body_index, const ModelBundle& bundle,
                             const std::string& model_dir, const std::string& side, const std::string& calibration);

/// The five fingertips (hand frame of cfg's calibration, as measured) of every frame in
/// [first, end) where they are known: the take's own labels (<Finger>_Tip), else what solve
/// labels with the model (the whole take solved), keeping only the frames it is sure of (no
/// flag but extra candidates). how: which of the two, for the terminal.
std::vector<std::array<Vec3, 5>> labelled_tips(const Take& in, const RigidBodyTrack& body, const std::shared_ptr<const TrackerModel>& model,
                                               const TrackerConfig& cfg, std::string& how, size_t first = 0, size_t end = SIZE_MAX);

/// The fitted parameters that lie more than 3 population standard deviations from their prior
/// (held ones, prior sd ~0, left out; the mounting's only with_mounting): a hand that far out
/// says the frame is wrong, not the hand. names_joined: them, joined by ", ".
std::vector<std::string> outside_the_population(const sim::HandFit& fit, bool with_mounting);
std::string names_joined(const std::vector<std::string>& names);

/// The mounting a fit found: the fit's correction applied to cfg's mounting (a left hand's
/// mirrored back into its own frame).
Pose fitted_hand_T_body(const sim::HandFit& fit, const TrackerConfig& cfg);
/// The hand scale of tips given in the frame of from_hand_T_body once moved into that of
/// hand_T_body (what the tracker then computes); NaN without tips.
double scale_in_frame(const std::vector<std::array<Vec3, 5>>& tips, const Pose& from_hand_T_body, const Pose& hand_T_body);

}  // namespace ft::cli
