#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "progress.h"
#include "fingertrack/io/bundle.h"
#include "fingertrack/io/formats.h"
#include "fingertrack/sim/calibration.h"
#include "fingertrack/sim/hand_fit.h"
#include "motion_fit.h"

namespace ft::cli {

namespace {
struct CalibArgs {
  std::string in, out, body = "Hand", side = "auto", model, calibration;
  double seconds = 0, start = 0, marker_mm = 4;
  bool any_pose = false, from_motion = false;
};

/// The angle of a rotation in degrees.
double degrees(const Quat& q) { return Eigen::AngleAxisd(q).angle() * 180 / M_PI; }

// calibrate --from-motion: the simulator's hand fitted to the tips of [first, end), the
// mounting free (adapt --fit-mounting's fit, without the model it writes).
int run_from_motion(const CalibArgs& a, const Take& t, size_t body_index, size_t first, size_t end) {
  const std::string dir = a.model.empty() ? default_model_dir() : a.model;
  const auto bundle = read_bundle(dir);
  const auto setup = setup_take_for_fit(a.in, t, body_index, bundle, dir, a.side, a.calibration);
  const TrackerConfig& cfg = setup.cfg;
  sim::MotionCalibration mc;
  try {
    mc = sim::calibrate_from_motion(t, t.rigid_bodies[body_index], TrackerModel::load(bundle), cfg, a.marker_mm / 1000, first, end);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(a.in + ": " + e.what());
  }
  const sim::HandFit& fit = mc.fit;
  const Pose& hb = mc.hand_T_body;
  if (!mc.outside.empty())
    std::fprintf(stderr,
                 "fingertrack calibrate: warning: the hand fitted with this mounting lies more than 3 population standard deviations "
                 "out in %s: the rigid body may be turned farther from the hand frame than the fit reaches (about 20 degrees, 20 mm); "
                 "calibrate from a flat hand first and pass it with --calibration\n",
                 names_joined(mc.outside).c_str());
  const std::string started_from = setup.calibration_path.empty() ? "the rigid body's frame" : setup.calibration_path;
  sim::write_motion_calibration(
      a.out, mc, cfg.side, bundle.default_scale, a.marker_mm / 1000,
      {{"source", a.in},
       {"started_from", started_from},
       {"note", "the simulator's hand fitted to the fingertips over the take's motion, the mounting free (adapt --fit-mounting's fit); "
                "on the real Qualisys capture, fitted on one half, the single-frame labels of the other half went from 97.6-99.4 % to 100 %"}});
  std::printf("calibrated from the motion of %zu frames (%zu with all five fingertips: %s), %s hand (%s): mounting rotation %.1f degrees, "
              "offset %.1f mm (+- %.1f degrees, %.1f mm; %.1f degrees, %.1f mm from %s); scale %.1f mm; fingertips %.2f mm rms from the "
              "fitted hand of %.0f mm (markers of %g mm%s)\n",
              fit.frames_used, mc.tip_frames, mc.how.c_str(), side_name(cfg.side).data(), setup.side_how.c_str(), degrees(hb.q), hb.t.norm() * 1000,
              mc.rotation_sd_rad * 180 / M_PI, mc.translation_sd_m * 1000, degrees(hb.q * cfg.hand_T_body.q.inverse()),
              (hb.t - cfg.hand_T_body.t).norm() * 1000, started_from.c_str(), mc.scale_or(bundle.default_scale) * 1000, fit.rms_m * 1000,
              fit.hand.hand_length * 1000, a.marker_mm, a.marker_mm == 4 ? ", the default: --marker-diameter for others" : "");
  std::printf("wrote %s\n", a.out.c_str());
  return 0;
}
}  // namespace

void add_calibrate(CLI::App& app, Runner& run) {
  auto a = std::make_shared<CalibArgs>();
  auto* c = app.add_subcommand("calibrate", "Estimate the rigid body's mounting (rotation and translation) and the hand scale from a "
                                            "few seconds of a flat, open hand (the flat pose of a nominal hand of the tips' spread is "
                                            "fitted to the fingertips), or with --from-motion from any varied motion (the simulator's "
                                            "hand fitted over it). Writes calibration.json for solve, serve and the C API.");
  c->add_option("input", a->in, "take of a flat, open hand, or of any motion with --from-motion (live5 cloud or labelled markers, with the rigid body)")->required();
  c->add_option("-o,--output", a->out, "calibration file, e.g. MODELDIR/calibration.json")->required();
  c->add_option("--seconds", a->seconds, "use only this many seconds of the take (0: all to its end)")->check(CLI::NonNegativeNumber);
  c->add_option("--start", a->start, "from this many seconds into the take (where the flat hand is held; default 0)")->check(CLI::NonNegativeNumber);
  c->add_option("--rigid-body", a->body, "name of the hand's rigid body");
  c->add_flag("--any-pose", a->any_pose,
              "write the calibration even when the tips do not look like a flat, open hand (over 10 mm rms from the fitted flat hand)");
  c->add_option("--side", a->side, "left, right or auto (from the take's names, else the side that fits better; with --from-motion, its fingertips)")
      ->check(CLI::IsMember({"left", "right", "auto"}));
  c->add_flag("--from-motion", a->from_motion,
              "fit the mounting from any varied motion of the hand (30 s or more; a flat hand not needed): the simulator's hand is fitted "
              "to the fingertips with the mounting free, within about 20 degrees and 20 mm of the rigid body's frame (or of --calibration's); "
              "a cloud's fingertips are labelled by solve with --model first (docs/real-hands.md, \"The rigid body's mounting\")");
  c->add_option("--model", a->model, "with --from-motion: the model that labels a cloud's fingertips and tests the side (default: the default model)");
  c->add_option("--calibration", a->calibration, "with --from-motion: a calibration to start from (e.g. a flat hand's, for a rigid body turned farther)");
  add_marker_diameter(c, "--marker-diameter", a->marker_mm,
                "diameter of the fingertip markers (mm; default 4, the SPEC's): a 12 mm marker on a glove sits 4 mm farther off the nail; "
                "told its size, the frame comes nearer the hand (simulated, 12 mm markers: 10.9 -> 9.6 mm from the truth)");
  c->callback([a, &run]() {
    run = [a]() {
      ReadOptions ro;
      ro.rigid_body_name = a->body;
      const Take t = read_take_shown("calibrate", a->in, ro);
      const size_t body_index = t.rigid_body_index(a->body);
      const auto& b = t.rigid_bodies[body_index];
      const size_t first = static_cast<size_t>(std::llround(a->start * t.rate));
      if (first >= t.frames) {
        char msg[256];
        std::snprintf(msg, sizeof msg, ": --start %g s is past the take's end (%.2f s)", a->start, static_cast<double>(t.frames) / t.rate);
        throw std::invalid_argument(a->in + msg);
      }
      const size_t frames = a->seconds > 0 ? std::min(t.frames, first + static_cast<size_t>(a->seconds * t.rate)) : t.frames;
      if (a->from_motion && a->any_pose) throw std::invalid_argument("calibrate: --any-pose is the flat hand's; --from-motion takes any pose");
      if (a->from_motion) return run_from_motion(*a, t, body_index, first, frames);
      if (!a->model.empty() || !a->calibration.empty()) throw std::invalid_argument("calibrate: --model and --calibration go with --from-motion");
      std::vector<std::array<Vec3, 5>> tips_body;
      for (size_t f = first; f < frames; ++f) {
        if (!b.valid[f]) continue;
        const Pose h = b.world_T_body[f].inverse();
        std::vector<Vec3> tips;
        for (const auto& m : t.markers) {
          if (!finite(m.p[f])) continue;
          if (m.labelled && !fingertip_from_label(m.name)) continue;  // the unlabelled cloud, or tips named as such
          const Vec3 p = h * m.p[f];
          if (p.norm() > 0.05 && p.norm() < 0.3) tips.push_back(p);
        }
        if (tips.size() == 5) tips_body.push_back({tips[0], tips[1], tips[2], tips[3], tips[4]});
      }
      std::optional<Side> side = side_from_name(a->side);  // "auto": from the take's names, else the better fit
      if (!side)
        if (const auto it = t.meta.find("hand_side"); it != t.meta.end()) side = side_from_name(it->second);
      sim::FlatHandCalibration cal;
      try {
        cal = sim::calibrate_flat_hand(tips_body, side, a->marker_mm / 2000);
      } catch (const std::invalid_argument& e) {
        throw std::invalid_argument(a->in + ": " + e.what());
      }
      const Pose& hb = cal.hand_T_body;
      // A take of another pose gives a frame that is far off (35° on the real Qualisys capture),
      // worse than none: refused unless asked for.
      if (cal.fit_rms > sim::kFlatHandMaxFitRms && !a->any_pose) {
        char msg[1024];  // the file's name goes in front, whatever its length
        std::snprintf(msg, sizeof msg,
                      ": the fingertips are %.1f mm rms from the flat hand fitted to them (a flat, open hand fits within about "
                      "2-6 mm; over %.0f mm it is not one): this take does not show a flat hand, and its calibration (mounting "
                      "turned %.1f degrees, moved %.1f mm) would put the hand frame off. Record a few seconds of the hand held "
                      "flat and open (or pick them with --start and --seconds); --any-pose writes it anyway; without a flat hand, "
                      "--from-motion fits the mounting from any varied motion",
                      cal.fit_rms * 1000, sim::kFlatHandMaxFitRms * 1000, degrees(hb.q), hb.t.norm() * 1000);
        throw std::invalid_argument(a->in + msg);
      }
      nlohmann::json j;
      j["hand_length_m"] = cal.hand_length;
      j["plane_residual_m"] = cal.plane_rms;
      j["fit_rms_m"] = cal.fit_rms;
      j["frames"] = cal.frames;
      j["marker_diameter_m"] = a->marker_mm / 1000;
      j["source"] = a->in;
      j["note"] = "the flat pose of a nominal hand fitted to the fingertips; on simulated hands of the whole population the "
                  "mounting comes out within about 9 mm (mean) and 5.5 degrees";
      write_calibration(a->out, CalibrationFile{hb, cal.scale, cal.side}, j.dump());
      std::printf("calibrated from %zu frames: scale %.1f mm, %s hand of about %.0f mm, mounting rotation %.1f degrees, offset %.1f mm; "
                  "fingertips %.1f mm rms from the fitted flat hand (markers of %g mm%s)\n",
                  cal.frames, cal.scale * 1000, side_name(cal.side).data(), cal.hand_length * 1000,
                  degrees(hb.q), hb.t.norm() * 1000, cal.fit_rms * 1000, a->marker_mm,
                  a->marker_mm == 4 ? ", the default: --marker-diameter for others" : "");
      std::printf("wrote %s\n", a->out.c_str());
      return 0;
    };
  });
}

}  // namespace ft::cli
