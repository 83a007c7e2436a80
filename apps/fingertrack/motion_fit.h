// The CLI's side of the hand fitted to a take's tips (adapt, calibrate --from-motion): the take's
// setup for the fit; the fit itself is the library's (fingertrack/sim/motion_fit.h).
#pragma once
#include <string>
#include <vector>

#include "fingertrack/core/take.h"
#include "fingertrack/sim/motion_fit.h"
#include "take_setup.h"

namespace ft::cli {

/// setup_take for a fit to the take's tips (adapt, calibrate --from-motion): a take whose
/// fingertips are labelled (a 20-marker take, a labelled capture) has no cloud for the side
/// test to run on, so with side "auto" and no side in its names the test runs on a copy with
/// those labels taken off.
TakeSetup setup_take_for_fit(const std::string& take_path, const Take& in, size_t body_index, const ModelBundle& bundle,
                             const std::string& model_dir, const std::string& side, const std::string& calibration);

/// Names joined by ", " (a warning's list).
std::string names_joined(const std::vector<std::string>& names);

}  // namespace ft::cli
