#include "motion_fit.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include "fingertrack/core/topology.h"
#include "fingertrack/runtime/solve.h"

namespace ft::cli {

std::array<int, kFingers> labelled_tip_tracks(const Take& t) {
  std::array<int, kFingers> out;
  out.fill(-1);
  for (size_t i = 0; i < t.markers.size(); ++i)
    if (const auto f = fingertip_from_label(t.markers[i].name); t.markers[i].labelled && f) out[*f] = static_cast<int>(i);
  return out;
}

bool all_labelled(const std::array<int, kFingers>& tracks) {
  return std::all_of(tracks.begin(), tracks.end(), [](int i) { return i >= 0; });
}

TakeSetup setup_take_for_fit(const std::string& take_path, const Take& in, size_t body_index, const ModelBundle& bundle,
                             const std::string& model_dir, const std::string& side, const std::string& calibration) {
  std::optional<Take> stripped;
  if (const auto tips = labelled_tip_tracks(in); side == "auto" && !in.meta.count("hand_side") && all_labelled(tips)) {
    stripped = in;
    for (int i : tips) stripped->markers[static_cast<size_t>(i)].labelled = false;
  }
  const Take& for_side = stripped ? *stripped : in;
  return setup_take(take_path, for_side, for_side.rigid_bodies[body_index], bundle, model_dir, side, calibration, 0, TrackerConfig{});
}

std::vector<std::array<Vec3, 5>> labelled_tips(const Take& in, const RigidBodyTrack& body, const std::shared_ptr<const TrackerModel>& model,
                                               const TrackerConfig& cfg, std::string& how, size_t first, size_t end) {
  end = std::min(end, in.frames);
  std::vector<std::array<Vec3, 5>> out;
  const auto named = labelled_tip_tracks(in);
  if (all_labelled(named)) {
    how = "the take's fingertip labels";
    for (size_t f = first; f < end; ++f) {
      if (!body.valid[f]) continue;
      const Pose hand_T_world = cfg.hand_T_body * body.world_T_body[f].inverse();
      std::array<Vec3, 5> t;
      bool ok = true;
      for (int k = 0; k < kFingers && ok; ++k) {
        const Vec3 p = in.markers[static_cast<size_t>(named[k])].p[f];
        ok = finite(p);
        t[k] = hand_T_world * p;
      }
      if (ok) out.push_back(t);
    }
    return out;
  }
  how = "labelled by solve with the model (whole take; frames it was sure of)";
  SolveOptions so;
  so.tracker = cfg;
  const uint32_t unsure = kFlagBodyLost | kFlagBodyJump | kFlagTipOccluded | kFlagLowConfidence | kFlagOutOfRange | kFlagNotInitialised |
                          kFlagFromHistory | kFlagAmbiguous;
  solve_take(in, body, model, so, [&](const SolvedFrame& s) {
    if (s.frame < first || s.frame >= end || (s.output.flags & unsure) || !s.input.body_valid) return;
    const Pose hand_T_world = cfg.hand_T_body * s.input.world_T_body.inverse();
    std::array<Vec3, 5> t;
    for (int k = 0; k < kFingers; ++k) {
      const int m = s.output.marker_of_finger[k];
      if (m < 0) return;
      const float* p = s.input.markers + 3 * m;
      t[k] = hand_T_world * Vec3(p[0], p[1], p[2]);
    }
    out.push_back(t);
  });
  return out;
}

std::vector<std::string> outside_the_population(const sim::HandFit& fit, bool with_mounting) {
  std::vector<std::string> out;
  for (const auto& p : fit.params)
    if ((with_mounting || p.name.rfind("mount_", 0) != 0) && p.prior_sd > 1e-5 && std::abs(p.value - p.prior_mean) > 3 * p.prior_sd)
      out.push_back(p.name);
  return out;
}

std::string names_joined(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

Pose fitted_hand_T_body(const sim::HandFit& fit, const TrackerConfig& cfg) {
  // The fit works in a right hand's frame: a left hand's correction is mirrored back.
  const Pose corr = cfg.side == Side::Left ? Pose{Quat(mirror_z(fit.correction.q.toRotationMatrix())), mirror_z(fit.correction.t)} : fit.correction;
  return corr * cfg.hand_T_body;
}

double scale_in_frame(const std::vector<std::array<Vec3, 5>>& tips, const Pose& from_hand_T_body, const Pose& hand_T_body) {
  std::vector<std::array<Vec3, 5>> moved = tips;
  const Pose step = hand_T_body * from_hand_T_body.inverse();
  for (auto& t : moved)
    for (auto& p : t) p = step * p;
  return take_scale(moved);
}

}  // namespace ft::cli
