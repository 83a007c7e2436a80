// Helpers shared by train, eval and sweep.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "fingertrack/train/dataset.h"
#include "fingertrack/sim/motion.h"
#include "fingertrack/train/evaluate.h"

namespace CLI {
class App;
}

namespace ft::cli {

/// Reads takes (any format) into training sources; side: left, right or auto.
/// side: nullopt, from each take's names (train::named_side), right where they do not say.
/// body: the name of the hand's rigid body in the takes.
std::vector<train::TakeSource> load_sources(const std::vector<std::string>& files, std::optional<Side> side, const std::string& body = "Hand");
struct SimulationArgs {
  int hands = 0;             ///< hands drawn from the population, alternately right and left
  int takes_per_hand = 1;    ///< takes of each hand, each with its own motion
  double seconds = 30;       ///< per take
  double occlusion = 0.2;    ///< occlusion bursts per marker per second
  double hand_length = 0;    ///< > 0: every hand this long (m)
  double grasps = sim::MotionOptions{}.grasp_share;  ///< share of the poses that are grasps of objects
  std::vector<double> marker_mm{4};  ///< the markers' diameters (mm): 4 as the SPEC's; several: the hands take them in turn, each size on right and left hands
  bool right_only = false;
};
/// Sets the side of a take given none: its names, else `calibrated` (the calibration `how_calibrated`
/// says), else the fingertips as `b` labels them; std::invalid_argument naming `take` and asking
/// for --side where they do not decide. Returns how the side was found.
std::string find_take_side(train::TakeSource& s, const ModelBundle& b, const std::string& take, const std::optional<Side>& calibrated = std::nullopt,
                           const std::string& how_calibrated = "");
/// Simulated labelled train20 takes.
std::vector<train::TakeSource> simulated_sources(const SimulationArgs& a, uint64_t seed);
/// A labelled take's own labels checked before it is used (train/label_audit.h): where they
/// jump, the take is labelled afresh and the frames the two disagree on are relabelled, left
/// out, or an error (`what`: --swapped-labels relabel|leave-out|error; keep: not called); `use`
/// says on the terminal what is done with the frames ("trained on"). A take whose labels do not
/// jump is used as it is.
void check_take_labels(train::TakeSource& s, const std::string& what, const std::string& use);
/// train's and eval's --swapped-labels option (default: what `what` holds).
void add_swapped_labels(CLI::App* c, std::string& what, const std::string& use);
/// Increasing frames as stretches "a-b, c, ...", the first `most` of them, then ", ..." if more.
std::string frame_stretches(const std::vector<size_t>& frames, size_t most = 6);
/// Prints an evaluation table to stdout.
void print_report(const train::EvalReport& r);

}  // namespace ft::cli
