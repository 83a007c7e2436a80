#include "fingertrack/sim/motion_fit.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "fingertrack/core/topology.h"
#include "fingertrack/io/bundle.h"
#include "fingertrack/runtime/solve.h"

namespace ft::sim {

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

std::vector<std::string> outside_the_population(const HandFit& fit, bool with_mounting) {
  std::vector<std::string> out;
  for (const auto& p : fit.params)
    if ((with_mounting || p.name.rfind("mount_", 0) != 0) && p.prior_sd > 1e-5 && std::abs(p.value - p.prior_mean) > 3 * p.prior_sd)
      out.push_back(p.name);
  return out;
}

Pose fitted_hand_T_body(const HandFit& fit, const TrackerConfig& cfg) {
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

MotionCalibration calibrate_from_motion(const Take& take, const RigidBodyTrack& body, const std::shared_ptr<const TrackerModel>& model,
                                        const TrackerConfig& cfg, double marker_diameter_m, size_t first, size_t end) {
  MotionCalibration r;
  // Without a scale, the take's (as solve's offline pass takes it), not one estimated frame by frame.
  TrackerConfig c = cfg;
  if (!(c.scale > 0)) c.scale = take_scale(five_tip_frames(take, body, c.hand_T_body.inverse()));
  if (!std::isfinite(c.scale)) c.scale = 0;
  const auto tips = labelled_tips(take, body, model, c, r.how, first, end);
  r.tip_frames = tips.size();
  HandFitOptions fo;
  fo.marker_radius = marker_diameter_m / 2;
  fo.mount_sd_m = kFreeMountSdM;
  fo.mount_sd_rad = kFreeMountSdRad;
  try {
    r.fit = fit_hand(tips, cfg.side, fo);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string(e.what()) + " (frames with the rigid body and all five fingertips known: " + std::to_string(tips.size()) + ")");
  }
  r.hand_T_body = fitted_hand_T_body(r.fit, cfg);
  r.scale = scale_in_frame(tips, cfg.hand_T_body, r.hand_T_body);
  for (const auto& p : r.fit.params) {
    if (p.name.rfind("mount_rotation_", 0) == 0) r.rotation_sd_rad = std::max(r.rotation_sd_rad, p.sd);
    if (p.name.rfind("mount_translation_", 0) == 0) r.translation_sd_m = std::max(r.translation_sd_m, p.sd);
  }
  r.outside = outside_the_population(r.fit, false);
  return r;
}

void write_motion_calibration(const std::string& path, const MotionCalibration& mc, Side side, double fallback_scale,
                              double marker_diameter_m, const std::vector<std::pair<std::string, std::string>>& strings) {
  nlohmann::json j;
  j["method"] = "from-motion";
  j["frames"] = mc.fit.frames_used;
  j["fit_rms_m"] = mc.fit.rms_m;
  j["hand_length_m"] = mc.fit.hand.hand_length;
  j["mount_rotation_sd_rad"] = mc.rotation_sd_rad;
  j["mount_translation_sd_m"] = mc.translation_sd_m;
  j["marker_diameter_m"] = marker_diameter_m;
  j["outside_the_population"] = mc.outside;
  for (const auto& [k, v] : strings) j[k] = v;
  write_calibration(path, CalibrationFile{mc.hand_T_body, mc.scale_or(fallback_scale), side}, j.dump());
}

}  // namespace ft::sim
