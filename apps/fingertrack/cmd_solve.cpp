#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "fingertrack/bvh.h"
#include "fingertrack/features.h"
#include "fingertrack/formats.h"
#include "fingertrack/topology.h"
#include "fingertrack/tracker.h"
#include "fingertrack/truth.h"

namespace ft::cli {

namespace {
struct SolveArgs {
  std::string in, out, model, side = "auto", calibration, body = "Hand";
  double scale = 0;
  bool smoothing = false;
};

const char* flag_names(uint32_t f, std::string& buf) {
  buf.clear();
  static const std::pair<uint32_t, const char*> names[] = {
      {kFlagBodyLost, "body_lost"}, {kFlagBodyJump, "body_jump"}, {kFlagTipOccluded, "tip_occluded"},
      {kFlagExtraCandidates, "extra_candidates"}, {kFlagLowConfidence, "low_confidence"}, {kFlagOutOfRange, "out_of_range"},
      {kFlagNotInitialised, "not_initialised"}, {kFlagFromHistory, "from_history"}};
  for (const auto& [bit, n] : names)
    if (f & bit) buf += (buf.empty() ? "" : "|") + std::string(n);
  return buf.c_str();
}

// The unlabelled tracks visible around each frame, visited in frame order. Motive-style clouds
// give every re-acquired marker a track of its own (thousands in a long take), each visible for
// a while: looking at only the live ones keeps a frame's cost independent of the take's length.
class AliveTracks {
 public:
  explicit AliveTracks(const Take& t) : span_(t.markers.size(), {1, 0}) {
    for (size_t i = 0; i < t.markers.size(); ++i) {
      if (t.markers[i].labelled) continue;
      const auto& p = t.markers[i].p;
      for (size_t f = 0; f < t.frames; ++f)
        if (finite(p[f])) {
          span_[i].first = f;
          break;
        }
      for (size_t f = t.frames; f-- > span_[i].first;)
        if (finite(p[f])) {
          span_[i].second = f;
          break;
        }
      if (span_[i].first <= span_[i].second) by_first_.push_back(i);
    }
    std::stable_sort(by_first_.begin(), by_first_.end(), [&](size_t a, size_t b) { return span_[a].first < span_[b].first; });
  }
  /// Tracks with frame f inside their first..last visible frame, in the file's order; f must not decrease.
  const std::vector<size_t>& at(size_t f) {
    bool changed = false;
    while (next_ < by_first_.size() && span_[by_first_[next_]].first <= f) alive_.push_back(by_first_[next_++]), changed = true;
    changed |= std::erase_if(alive_, [&](size_t i) { return span_[i].second < f; }) > 0;
    if (changed) std::sort(alive_.begin(), alive_.end());
    return alive_;
  }

 private:
  std::vector<std::pair<size_t, size_t>> span_;  // first, last visible frame
  std::vector<size_t> by_first_, alive_;
  size_t next_ = 0;
};

// Scale of the take for batch solving: the rule of features.h over every frame with five candidates.
double take_scale(const Take& t, const RigidBodyTrack& body, const Pose& body_T_hand) {
  std::vector<double> radii;
  AliveTracks tracks(t);
  std::vector<double> r;
  for (size_t f = 0; f < t.frames; ++f) {
    const auto& alive = tracks.at(f);
    if (!body.valid[f]) continue;
    const Pose h = (body.world_T_body[f] * body_T_hand).inverse();
    r.clear();
    for (size_t i : alive)
      if (finite(t.markers[i].p[f])) r.push_back((h * t.markers[i].p[f]).norm());
    if (r.size() == 5) radii.push_back(*std::max_element(r.begin(), r.end()));
  }
  return hand_scale_from_radii(radii);
}
}  // namespace

void add_solve(CLI::App& app, Runner& run) {
  auto a = std::make_shared<SolveArgs>();
  auto* c = app.add_subcommand("solve", "Solve a whole live5 take (C3D, Motive CSV, Qualisys TSV): the tracker labels the "
                                        "fingertips and estimates the 15 hidden joints of every frame. Writes all 20 joints "
                                        "labelled (.c3d or .csv) or a hand skeleton (.bvh), and <stem>.flags.csv with per-frame flags and confidences.");
  c->add_option("input", a->in, "live5 take: unlabelled fingertip markers and the hand's rigid body")->required();
  c->add_option("-o,--output", a->out, "output: .c3d or .csv (all 20 joints labelled, the input kept), or .bvh (a hand skeleton animation, centimetres, Blender imports it)")->required();
  c->add_option("--model", a->model, "model directory (default: models/default)");
  c->add_option("--side", a->side, "left, right or auto (from the take's names, else right)")->check(CLI::IsMember({"left", "right", "auto"}));
  c->add_option("--calibration", a->calibration, "calibration.json from 'fingertrack calibrate' (default: MODEL/calibration.json if present)");
  c->add_option("--scale", a->scale, "hand scale (m); default: estimated from the take");
  c->add_option("--rigid-body", a->body, "name of the hand's rigid body");
  c->add_flag("--smooth", a->smoothing, "One Euro filter on the joints");
  c->callback([a, &run]() {
    run = [a]() {
      const std::string dir = a->model.empty() ? default_model_dir() : a->model;
      const auto bundle = read_bundle(dir);
      ReadOptions ro;
      ro.rigid_body_name = a->body;
      Take in = read_take(a->in, ro);
      const auto bi = in.find_rigid_body(a->body);
      if (!bi) throw std::invalid_argument(a->in + ": no rigid body '" + a->body + "'");
      const auto& body = in.rigid_bodies[*bi];
      TrackerConfig cfg;
      cfg.smoothing = a->smoothing;
      if (a->side == "auto") {
        const auto it = in.meta.find("hand_side");
        cfg.left = it != in.meta.end() && it->second == "left";
      } else {
        cfg.left = a->side == "left";
      }
      std::string calib = a->calibration;
      if (calib.empty() && std::filesystem::exists(dir + "/calibration.json")) calib = dir + "/calibration.json";
      if (!calib.empty()) {
        const auto c = read_calibration(calib);
        if (!c.side.empty() && c.side != (cfg.left ? "left" : "right"))
          throw std::invalid_argument(calib + ": calibrated on a " + c.side + " hand, but " + a->in + " is solved as a " + (cfg.left ? "left" : "right") + " hand");
        cfg.hand_T_body = c.hand_T_body;
        cfg.scale = c.scale;
      }
      if (a->scale > 0) cfg.scale = a->scale;
      if (!(cfg.scale > 0)) cfg.scale = take_scale(in, body, cfg.hand_T_body.inverse());
      if (!std::isfinite(cfg.scale)) cfg.scale = 0;  // the tracker estimates it online
      Tracker tracker(bundle, cfg);

      Take out;
      out.rate = in.rate;
      out.frames = in.frames;
      out.start_time = in.start_time;
      out.meta = in.meta;
      out.meta["solved_by"] = "fingertrack solve, model " + dir;
      for (int j = 0; j < kJoints; ++j) out.markers.push_back({joint_name(j), true, std::vector<Vec3>(in.frames, nan_vec())});
      const std::string flags_path = a->out.substr(0, a->out.rfind('.')) + ".flags.csv";
      std::ofstream fl(flags_path);
      fl << "frame,time_s,flags,names,conf_thumb,conf_index,conf_middle,conf_ring,conf_pinky\n";
      // For BVH: the joints in the hand frame and the hand's pose, per frame.
      std::vector<Pose> world_T_hand(in.frames);
      std::vector<std::array<Vec3, 20>> p_hand(in.frames);
      std::vector<uint8_t> valid(in.frames, 0);
      const Pose body_T_hand = cfg.hand_T_body.inverse();
      Pose last_hand;
      std::vector<float> buf;
      FrameOutput fo;
      std::string names;
      std::array<size_t, 9> flag_count{};
      double tracker_s = 0;
      AliveTracks tracks(in);
      for (size_t f = 0; f < in.frames; ++f) {
        buf.clear();
        for (size_t i : tracks.at(f))
          if (const Vec3& p = in.markers[i].p[f]; finite(p)) buf.insert(buf.end(), {float(p.x()), float(p.y()), float(p.z())});
        FrameInput fi{in.start_time + f / in.rate, body.valid[f] != 0, body.world_T_body[f], buf.data(), static_cast<int>(buf.size() / 3)};
        const auto t0 = std::chrono::steady_clock::now();
        tracker.process(fi, fo);
        tracker_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (body.valid[f]) last_hand = body.world_T_body[f] * body_T_hand;
        world_T_hand[f] = last_hand;
        if (!(fo.flags & kFlagNotInitialised)) {
          valid[f] = 1;
          const Pose h = last_hand.inverse();
          for (int j = 0; j < kJoints; ++j) {
            out.markers[j].p[f] = fo.joints[j].cast<double>();
            p_hand[f][j] = h * out.markers[j].p[f];
          }
        }
        for (int b = 0; b < 8; ++b) flag_count[b] += (fo.flags >> b) & 1;
        char line[256];
        std::snprintf(line, sizeof line, "%zu,%.6f,0x%02x,%s,%.3f,%.3f,%.3f,%.3f,%.3f\n", f, fi.time, fo.flags, flag_names(fo.flags, names),
                      fo.confidence[0], fo.confidence[1], fo.confidence[2], fo.confidence[3], fo.confidence[4]);
        fl << line;
      }
      // Everything recorded stays in the output; moved, not copied (a long take is gigabytes).
      for (auto& m : in.markers) out.markers.push_back(std::move(m));
      in.markers.clear();
      out.rigid_bodies = std::move(in.rigid_bodies);
      const bool bvh = a->out.size() > 4 && a->out.substr(a->out.size() - 4) == ".bvh";
      if (bvh) write_bvh(a->out, hand_bvh_from_positions(world_T_hand, p_hand, valid, in.rate));
      else write_take(a->out, out);
      std::printf("solved %zu frames (%s hand, scale %.1f mm): tracker %.2f us per frame (%.0f frames/s)\n", in.frames,
                  cfg.left ? "left" : "right", cfg.scale * 1000, tracker_s / in.frames * 1e6, in.frames / tracker_s);
      std::printf("flags: %zu body lost, %zu tip occluded, %zu extra candidates, %zu low confidence, %zu out of range, %zu not initialised\n",
                  flag_count[0], flag_count[2], flag_count[3], flag_count[4], flag_count[5], flag_count[6]);
      std::printf("wrote %s and %s\n", a->out.c_str(), flags_path.c_str());
      // Simulated input: score against the ground truth beside it.
      if (const auto truth = truth_for_scoring(a->in)) {
        if (truth->points.frames != in.frames)
          throw FormatError(truth_c3d_path(a->in), "", "holds " + std::to_string(truth->points.frames) + " frames, the take " + std::to_string(in.frames));
        double err = 0, err_tips = 0;
        size_t n = 0, nt = 0;
        for (int j = 0; j < kJoints; ++j) {
          const auto ti = truth->points.find_marker("TM_" + joint_name(j));
          if (!ti) throw FormatError(truth_c3d_path(a->in), "", "no point TM_" + joint_name(j));
          const auto& tm = truth->points.markers[*ti];
          for (size_t f = 0; f < in.frames; ++f) {
            if (!finite(out.markers[j].p[f])) continue;
            const double d = (out.markers[j].p[f] - tm.p[f]).norm();
            if (joint_level(j) == kTipLevel) err_tips += d, ++nt;
            else err += d, ++n;
          }
        }
        if (n == 0) std::printf("against the ground truth: no joint was predicted in any frame (see the flags), nothing to score\n");
        else
          std::printf("against the ground truth: %.2f mm per predicted joint (%.3f cm per frame), fingertips %.2f mm\n", err / n * 1000,
                      err / n * 15 * 100, nt ? err_tips / nt * 1000 : 0.0);
      }
      return 0;
    };
  });
}

}  // namespace ft::cli
