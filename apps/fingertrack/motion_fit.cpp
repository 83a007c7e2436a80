#include "motion_fit.h"

namespace ft::cli {

TakeSetup setup_take_for_fit(const std::string& take_path, const Take& in, size_t body_index, const ModelBundle& bundle,
                             const std::string& model_dir, const std::string& side, const std::string& calibration) {
  std::optional<Take> stripped;
  if (const auto tips = sim::labelled_tip_tracks(in); side == "auto" && !in.meta.count("hand_side") && sim::all_labelled(tips)) {
    stripped = in;
    for (int i : tips) stripped->markers[static_cast<size_t>(i)].labelled = false;
  }
  const Take& for_side = stripped ? *stripped : in;
  return setup_take(take_path, for_side, for_side.rigid_bodies[body_index], bundle, model_dir, side, calibration, 0, TrackerConfig{});
}

std::string names_joined(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

}  // namespace ft::cli
