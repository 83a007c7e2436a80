// The simulator's hand fitted to a take's five fingertips over its motion: what `adapt` fits a
// person's hand from, and what `calibrate --from-motion` (and the Python module's
// Tracker.calibrate_from_motion) take the rigid body's mounting from.
#pragma once
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "fingertrack/core/geometry.h"
#include "fingertrack/core/take.h"
#include "fingertrack/core/topology.h"
#include "fingertrack/runtime/tracker.h"
#include "fingertrack/sim/hand_fit.h"

namespace ft::sim {

/// The prior of the mounting when the fit frees it (adapt --fit-mounting, calibrate
/// --from-motion): within about 20 mm and 20 degrees of the frame the tips are given in.
inline constexpr double kFreeMountSdM = 0.02, kFreeMountSdRad = 0.35;

/// The take's track labelled as each finger's tip (<Finger>_Tip), -1 where none is.
std::array<int, kFingers> labelled_tip_tracks(const Take& t);
/// Whether every finger has one.
bool all_labelled(const std::array<int, kFingers>& tracks);

/// The five fingertips (hand frame of cfg's calibration, as measured) of every frame in
/// [first, end) where they are known: the take's own labels (<Finger>_Tip), else what solve
/// labels with the model (the whole take solved), keeping only the frames it is sure of (no
/// flag but extra candidates). how: which of the two, for the terminal.
std::vector<std::array<Vec3, 5>> labelled_tips(const Take& in, const RigidBodyTrack& body, const std::shared_ptr<const TrackerModel>& model,
                                               const TrackerConfig& cfg, std::string& how, size_t first = 0, size_t end = SIZE_MAX);

/// The fitted parameters that lie more than 3 population standard deviations from their prior
/// (held ones, prior sd ~0, left out; the mounting's only with_mounting): a hand that far out
/// says the frame is wrong, not the hand.
std::vector<std::string> outside_the_population(const HandFit& fit, bool with_mounting);

/// The mounting a fit found: the fit's correction applied to cfg's mounting (a left hand's
/// mirrored back into its own frame).
Pose fitted_hand_T_body(const HandFit& fit, const TrackerConfig& cfg);
/// The hand scale of tips given in the frame of from_hand_T_body once moved into that of
/// hand_T_body (what the tracker then computes); NaN without tips.
double scale_in_frame(const std::vector<std::array<Vec3, 5>>& tips, const Pose& from_hand_T_body, const Pose& hand_T_body);

/// The rigid body's mounting fitted from a take's motion (calibrate --from-motion).
struct MotionCalibration {
  Pose hand_T_body;                 ///< the fitted mounting (the tracker's TrackerConfig::hand_T_body)
  double scale = 0;                 ///< the take's hand scale in that frame (m); NaN without tips
  HandFit fit;                      ///< the hand fitted with the mounting free
  size_t tip_frames = 0;            ///< frames of [first, end) with the body and all five tips known
  std::string how;                  ///< where the tips' labels came from (labelled_tips)
  double rotation_sd_rad = 0;       ///< how well the take fixed the mounting: its posterior sd
  double translation_sd_m = 0;
  std::vector<std::string> outside; ///< outside_the_population, the mounting left out (it is what was found)
  /// The scale a calibration file gets: the take's, else fallback (a bundle's default scale).
  double scale_or(double fallback) const { return std::isfinite(scale) ? scale : fallback; }
};

/// The simulator's hand fitted to the tips of frames [first, end) with the mounting free, within
/// about 20 degrees and 20 mm (kFreeMountSd*) of cfg.hand_T_body; cfg.side is the hand's side. A
/// cloud's tips are labelled by solve with `model` first (at cfg.scale, else the take's scale as
/// solve's offline pass takes it). marker_diameter_m: the fingertip
/// markers' size. std::invalid_argument when too few frames have all five tips.
MotionCalibration calibrate_from_motion(const Take& take, const RigidBodyTrack& body, const std::shared_ptr<const TrackerModel>& model,
                                        const TrackerConfig& cfg, double marker_diameter_m, size_t first = 0, size_t end = SIZE_MAX);

/// Writes mc as a calibration file (write_calibration): its mounting, its scale (fallback_scale
/// where the take gave none) and side, and the fit's figures under "method": "from-motion";
/// `strings`: the writer's own fields (source, note, ...).
void write_motion_calibration(const std::string& path, const MotionCalibration& mc, Side side, double fallback_scale,
                              double marker_diameter_m, const std::vector<std::pair<std::string, std::string>>& strings);

}  // namespace ft::sim
