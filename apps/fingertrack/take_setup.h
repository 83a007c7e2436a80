// How solve and adapt set the tracker up for a take: the calibration (given, or MODEL's), the
// hand scale (given, the calibration's, or the take's) and the side (given, the take's names,
// or its fingertips; never a silent guess).
#pragma once
#include <optional>
#include <string>

#include "fingertrack/io/bundle.h"
#include "fingertrack/core/take.h"
#include "fingertrack/runtime/tracker.h"
#include "fingertrack/sim/hand_model.h"
#include "fingertrack/sim/kinematic_fit.h"

namespace ft::cli {

/// The option --kinematic-fit of solve, eval and serve.
inline constexpr const char* kKinematicFitHelp =
    "auto (on when MODEL holds the hand.json of 'fingertrack adapt'), on or off: the "
    "predicted joints fitted frame by frame onto that person's hand (its bones, knuckles and thumb base; the measured tips kept; "
    "docs/adapt.md), or the networks' joints as they are";

/// The option --labeller-orders of solve, eval and serve (TrackerConfig::labeller_orders).
inline constexpr const char* kLabellerOrdersHelp =
    "how many orders of the five markers the labeller sees in each frame: 1, the network once (the default); 5, the five cyclic "
    "shifts of the markers sorted by azimuth, their log-probabilities averaged: labels that do not depend on the order the markers "
    "come in (the real capture of docs/real-hands.md: single-frame labels 98.29 -> 100 %), at 2.4 times the time per frame";

/// The calibration a command uses: the file given, else MODEL_DIR/calibration.json when present;
/// none ("" and nullopt) else. The file is read and checked (read_calibration).
struct FoundCalibration {
  std::string path;
  std::optional<CalibrationFile> cal;
};
FoundCalibration find_calibration(const std::string& model_dir, const std::string& given);
/// Throws std::invalid_argument naming both when the calibration says it was made on the other
/// hand than the take is taken for (verb: "solved", "evaluated").
void check_calibration_side(const FoundCalibration& c, const std::string& take_path, Side side, const char* verb);

struct TakeSetup {
  TrackerConfig cfg;
  std::string side_how = "given";      ///< how the side was found, for the terminal
  std::optional<CalibrationFile> cal;  ///< the calibration used, if any
  std::string calibration_path;
};

/// cfg: the caller's configuration (smoothing etc.), completed here. side: left, right, auto
/// (the take's names, else the calibration's side, else its fingertips) or detect (its
/// fingertips); calibration: a file or
/// "" (MODEL_DIR/calibration.json when present); scale > 0 overrides. Throws
/// std::invalid_argument naming the take when the side cannot be decided or the calibration
/// was made on the other hand.
TakeSetup setup_take(const std::string& take_path, const Take& in, const RigidBodyTrack& body, const ModelBundle& bundle,
                     const std::string& model_dir, const std::string& side, const std::string& calibration, double scale, TrackerConfig cfg);

}  // namespace ft::cli
