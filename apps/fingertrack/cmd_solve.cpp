#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include "commands.h"
#include "take_setup.h"
#include "progress.h"
#include "fingertrack/io/bvh.h"
#include "fingertrack/io/formats.h"
#include "fingertrack/io/part_file.h"
#include "fingertrack/runtime/side.h"
#include "fingertrack/runtime/solve.h"
#include "fingertrack/core/topology.h"
#include "fingertrack/runtime/tracker.h"
#include "fingertrack/io/truth.h"
#include "fingertrack/runtime/fit_frame.h"

namespace ft::cli {

namespace {
struct SolveArgs {
  std::string in, out, model, side = "auto", calibration, body = "Hand";
  double scale = 0;
  std::string points = "markers";
  std::string kinematic_fit = "auto";
  bool smoothing = false, strip = false, online = false, no_fill = false;
  double label_lag_ms = 0;
  int labeller_orders = TrackerConfig{}.labeller_orders;
  double smoothing_min_cutoff = TrackerConfig{}.oe_min_cutoff, smoothing_beta = TrackerConfig{}.oe_beta;
};

// The tracker's labels against the truth: per fingertip observation, and the runs of
// consecutive frames in which a finger took a wrong marker (what a user sees as a swap).
struct LabelScore {
  std::array<size_t, kFingers> right{}, total{}, run{}, run_from{};
  std::array<int, kFingers> run_took{};  // what the run's first frame gave the finger: kNothing, kStray or a finger
  size_t runs = 0, long_runs = 0;  // wrong runs; those over a quarter of a second
  size_t long_frames = 0;          // frames of a quarter second at the take's rate
  size_t longest = 0, longest_from = 0;
  size_t stray = 0;  // fingertip frames with a marker taken while the finger's own was hidden
  int longest_finger = -1;
  static constexpr int kNothing = -1, kStray = -2;
  struct Run {
    int finger, took;
    size_t from, frames;
  };
  std::vector<Run> long_list;  // the runs over a quarter second, in the order they ended
  /// One observation of a finger whose marker is in view: what it took (right when its own).
  void add(int finger, int took, size_t frame) {
    ++total[finger];
    if (took == finger) {
      ++right[finger];
      end(finger);
    } else if (run[finger]++ == 0) {
      ++runs;
      run_from[finger] = frame;
      run_took[finger] = took;
    }
  }
  void end(int finger) {
    if (run[finger] > long_frames) ++long_runs, long_list.push_back({finger, run_took[finger], run_from[finger], run[finger]});
    if (run[finger] > longest) longest = run[finger], longest_from = run_from[finger], longest_finger = finger;
    run[finger] = 0;
  }
  void print(double rate) {
    for (int f = 0; f < kFingers; ++f) end(f);
    size_t r = 0, n = 0;
    for (int f = 0; f < kFingers; ++f) r += right[f], n += total[f];
    std::printf("labels against the truth: %.3f %% of %zu fingertip observations right; %zu wrong runs, %zu longer than 0.25 s, the longest %zu frames (%.2f s)",
                n ? 100.0 * r / n : 0.0, n, runs, long_runs, longest, longest / rate);
    if (longest_finger >= 0) std::printf(", %s from frame %zu", std::string(finger_name(longest_finger)).c_str(), longest_from);
    std::printf("; %zu fingertip frames with a marker taken while the finger's own was hidden", stray);
    std::printf("\n  per finger:");
    for (int f = 0; f < kFingers; ++f) std::printf(" %s %.2f %%", std::string(finger_name(f)).c_str(), total[f] ? 100.0 * right[f] / total[f] : 0.0);
    std::printf("\n");
    // Where to look: each long run, by its first frame (the first ten).
    std::sort(long_list.begin(), long_list.end(), [](const Run& x, const Run& y) { return x.from < y.from || (x.from == y.from && x.finger < y.finger); });
    for (size_t i = 0; i < long_list.size() && i < 10; ++i) {
      const auto& w = long_list[i];
      const std::string took = w.took == kNothing ? "no marker (its own in view)"
                               : w.took == kStray ? "a marker that is no fingertip's (a ghost or a stray)"
                                                  : std::string(finger_name(w.took)) + "'s marker";
      std::printf("  wrong run: %s from frame %zu, %zu frames (%.2f s), first took %s\n", std::string(finger_name(w.finger)).c_str(), w.from,
                  w.frames, w.frames / rate, took.c_str());
    }
    if (long_list.size() > 10) std::printf("  ... and %zu more\n", long_list.size() - 10);
  }
};

const char* flag_names(uint32_t f, std::string& buf) {
  buf.clear();
  for (int b = 0; b < kTrackerFlags; ++b)
    if (f & (1u << b)) buf += (buf.empty() ? "" : "|") + std::string(tracker_flag_name(b));
  return buf.c_str();
}

}  // namespace

void add_solve(CLI::App& app, Runner& run) {
  auto a = std::make_shared<SolveArgs>();
  auto* c = app.add_subcommand("solve", "Solve a whole live5 take (C3D, Motive CSV, Qualisys TSV): the tracker labels the "
                                        "fingertips and estimates the 15 hidden joints of every frame. Writes all 20 joints "
                                        "labelled (.c3d or .csv) or a hand skeleton (.bvh), and <stem>.flags.csv with per-frame flags and confidences.");
  c->add_option("input", a->in, "live5 take: unlabelled fingertip markers and the hand's rigid body")->required();
  c->add_option("-o,--output", a->out, "output: .c3d or .csv (all 20 joints labelled, the input kept), or .bvh (a hand skeleton animation, centimetres: import into Blender with scale 0.01, see README)")->required();
  c->add_option("--model", a->model, "model directory (default: models/default)");
  c->add_option("--side", a->side, "left, right, auto (from the take's names, else the calibration's side, else the fingertips; an error when they do not decide) or detect (from the fingertips only)")
      ->check(CLI::IsMember({"left", "right", "auto", "detect"}));
  c->add_option("--calibration", a->calibration, "calibration.json from 'fingertrack calibrate' (default: MODEL/calibration.json if present)");
  c->add_option("--scale", a->scale, "hand scale (m); default: estimated from the take");
  c->add_option("--rigid-body", a->body, "name of the hand's rigid body");
  c->add_flag("--smooth", a->smoothing, "One Euro filter on the predicted joints, relative to the hand (no lag behind the hand's motion)");
  c->add_option("--smooth-min-cutoff", a->smoothing_min_cutoff, "with --smooth: the filter's cutoff at rest (Hz; lower: smoother, more lag)")->check(CLI::PositiveNumber);
  c->add_option("--smooth-beta", a->smoothing_beta, "with --smooth: how fast the cutoff rises with the joints' speed (Hz per m/s; higher: less lag)")->check(CLI::NonNegativeNumber);
  c->add_option("--points", a->points,
                "what the output's <Finger>_<Joint> points are: markers (skin markers, as a 20-marker capture records them) or centres "
                "(joint centres, to drive a skeleton; models trained on simulated hands predict them). BVH takes centres when the model has them")
      ->check(CLI::IsMember({"markers", "centres"}));
  c->add_option("--kinematic-fit", a->kinematic_fit, kKinematicFitHelp)->check(CLI::IsMember({"auto", "on", "off"}));
  c->add_option("--labeller-orders", a->labeller_orders, kLabellerOrdersHelp)->check(CLI::IsMember({1, 5}));
  c->add_flag("--online", a->online,
              "label frame by frame from what came before, exactly as serve does live; default: from the whole take (a second pass "
              "with the labels the whole take supports best, frames it leaves ambiguous flagged)");
  c->add_option("--label-lag", a->label_lag_ms,
                "with --online: labels with a fixed lag (ms), exactly as serve --label-lag gives them: each frame labelled with what the frames "
                "up to that much later said")
      ->check(CLI::Range(0.0, 2000.0));
  c->add_flag("--no-fill", a->no_fill,
              "whole take: leave a finger without a marker where the tracks left it so (a tip doubted as a ghost, a track not taken up), "
              "instead of giving it the take's track its life with the finger supports");
  c->add_flag("--strip-labels", a->strip,
              "the take's labelled fingertips (e.g. Thumb_Tip, little_tip) go to the tracker as an unlabelled cloud, and its labels are scored against their names");
  c->callback([a, &run]() {
    run = [a]() {
      if (a->label_lag_ms > 0 && !a->online)
        throw std::invalid_argument("--label-lag applies to --online: without it the labels already use the whole take");
      if (a->no_fill && a->online)
        throw std::invalid_argument("--no-fill applies to the whole take's labels: --online gives what serve gives, frame by frame, and never fills");
      const std::string dir = a->model.empty() ? default_model_dir() : a->model;
      const auto bundle = read_bundle(dir);
      ReadOptions ro;
      ro.rigid_body_name = a->body;
      Take in = read_take_shown("solve", a->in, ro);
      // Which finger each track truly is: the stripped names, or the simulator's ground truth.
      std::vector<int> truth_finger(in.markers.size(), -1);
      if (a->strip) {
        size_t stripped = 0;
        for (size_t i = 0; i < in.markers.size(); ++i)
          if (const auto f = fingertip_from_label(in.markers[i].name); in.markers[i].labelled && f) {
            in.markers[i].labelled = false;
            truth_finger[i] = *f;
            ++stripped;
          }
        if (stripped == 0) throw std::invalid_argument(a->in + ": --strip-labels: no marker is labelled as a fingertip (<Finger>_Tip)");
      }
      // The tracker reads only the unlabelled cloud; a fully labelled take would give 'not
      // initialised' in every frame.
      if (std::none_of(in.markers.begin(), in.markers.end(), [](const MarkerTrack& m) { return !m.labelled; }))
        throw std::invalid_argument(a->in + ": no unlabelled markers: solve tracks the unlabelled fingertip markers of a live5 take; " +
                                    "for a take whose fingertips are labelled (e.g. Thumb_Tip) add --strip-labels");
      // The truth's labels now; its points block by block as the frames are scored (a long take's
      // truth would otherwise be most of what solve holds).
      const auto truth = a->strip ? std::nullopt : truth_for_scoring(a->in, false);
      if (truth)
        for (size_t i = 0; i < in.markers.size(); ++i)
          if (const auto t = truth->labels.find(in.markers[i].name); t != truth->labels.end())
            if (const auto f = fingertip_from_label(t->second)) truth_finger[i] = *f;
      const bool score_labels = std::any_of(truth_finger.begin(), truth_finger.end(), [](int f) { return f >= 0; });
      LabelScore labels;
      labels.long_frames = static_cast<size_t>(0.25 * in.rate);
      // The output: the 20 joints, then everything recorded, unchanged; its header is written
      // now and its frames as they are solved (the rigid bodies move into it: a CSV writes their
      // poses frame by frame).
      Take out = in.empty_like();
      for (int j = 0; j < kJoints; ++j) out.markers.push_back({joint_name(j), true, TrackPoints(in.frames)});
      for (const auto& m : in.markers) out.markers.push_back({m.name, m.labelled, TrackPoints(in.frames)});
      const size_t body_index = in.rigid_body_index(a->body);
      out.rigid_bodies = std::move(in.rigid_bodies);
      in.rigid_bodies.clear();
      const auto& body = out.rigid_bodies[body_index];
      TrackerConfig cfg;
      cfg.smoothing = a->smoothing;
      cfg.oe_min_cutoff = a->smoothing_min_cutoff;
      cfg.oe_beta = a->smoothing_beta;
      cfg.labeller_orders = a->labeller_orders;
      const auto setup = setup_take(a->in, in, body, bundle, dir, a->side, a->calibration, a->scale, cfg);
      cfg = setup.cfg;
      const std::string& side_how = setup.side_how;
      const auto model = TrackerModel::load(bundle);  // a model the tracker cannot run fails here, before any file is written
      if (a->points == "centres" && !bundle.has_centres())
        throw std::invalid_argument(dir + ": this model predicts skin markers only (trained on takes without joint centres): --points markers, or a model trained on simulated hands");
      const bool centres = a->points == "centres";
      // The person's hand of an adapted model: the joints are fitted onto it (in the frame the
      // hand was fitted in, the model's own calibration).
      std::optional<sim::KinematicFit> kfit;
      const std::string hand_path = dir + "/hand.json";
      if (const auto hand = sim::adapted_hand(dir, a->kinematic_fit, setup.calibration_path, cfg.side)) kfit.emplace(*hand);
      const bool bvh_centres = bundle.has_centres() || kfit;  // a skeleton is driven with centres where there are any
      // Scoring against a simulated take's ground truth: skin markers (TM_) and joint centres (JC_).
      // Points TM_<joint> (j) and JC_<joint> (kJoints + j) of the truth, read a block at a time.
      std::optional<C3dReader> truth_points;
      std::vector<size_t> truth_index;
      std::vector<Vec3> truth_block;
      size_t truth_f0 = 0, truth_n = 0;
      if (truth) {
        if (truth->points.frames != in.frames)
          throw FormatError(truth_c3d_path(a->in), "", "holds " + std::to_string(truth->points.frames) + " frames, the take " + std::to_string(in.frames));
        const Take& tl = truth->points;  // the truth's layout: names, no positions
        truth_points.emplace(truth_c3d_path(a->in));
        truth_index.resize(2 * kJoints);
        for (int j = 0; j < kJoints; ++j) {
          const auto tm = tl.find_marker("TM_" + joint_name(j)), jc = tl.find_marker("JC_" + joint_name(j));
          if (!tm || !jc) throw FormatError(truth_c3d_path(a->in), "", "no point TM_/JC_" + joint_name(j));
          truth_index[j] = *tm;
          truth_index[kJoints + j] = *jc;
        }
      }
      // Truth point k at frame f (f in increasing order).
      auto true_point = [&](size_t k, size_t f) -> const Vec3& {
        if (f < truth_f0 || f >= truth_f0 + truth_n) {
          truth_f0 = f;
          truth_n = std::min<size_t>(512, in.frames - f);
          truth_block.resize(truth_index.size() * truth_n);
          truth_points->read(truth_f0, truth_n, truth_index, truth_block.data());
        }
        return truth_block[k * truth_n + (f - truth_f0)];
      };
      double err_m = 0, err_tips = 0, err_c = 0;
      size_t n_m = 0, n_tips = 0, n_c = 0;

      out.meta["solved_by"] = "fingertrack solve, model " + dir;
      const bool bvh = file_extension(a->out) == "bvh";
      // Written as <output>.part until every frame is in (TakeWriter).
      const auto writer = bvh ? nullptr : open_take_writer(a->out, out);
      // The solved joints of the frames not yet written: a block of them, then to the file.
      constexpr size_t kBlock = 256;
      std::vector<std::array<Vec3, kJoints>> joints_block(bvh ? 0 : kBlock);
      auto flush = [&](size_t n) {
        writer->write(n, [&](size_t i, size_t f0, size_t nb, Vec3* o) {
          const size_t b0 = f0 - writer->written();
          if (i < kJoints)
            for (size_t k = 0; k < nb; ++k) o[k] = joints_block[b0 + k][i];
          else
            for (size_t k = 0; k < nb; ++k) o[k] = in.markers[i - kJoints].p[f0 + k];
        });
      };
      const std::string flags_path = a->out.substr(0, a->out.rfind('.')) + ".flags.csv";
      // Under <flags>.part as the output is: both take their names only when the solve is done.
      io::PartFile flags_file(flags_path, std::ios::out);
      std::ofstream& fl = flags_file.out();
      fl << "frame,time_s,flags,names,conf_thumb,conf_index,conf_middle,conf_ring,conf_pinky\n";
      // For BVH: the joints in the hand frame and the hand's pose, per frame (only then: a
      // long take's would be most of the memory solve needs).
      std::vector<Pose> world_T_hand(bvh ? in.frames : 0);
      std::vector<std::array<Vec3, 20>> p_hand(bvh ? in.frames : 0);
      std::vector<uint8_t> valid(bvh ? in.frames : 0, 0);
      const Pose body_T_hand = cfg.hand_T_body.inverse();
      Pose last_hand;
      std::array<Vec3, kJoints> frame_m, frame_c;
      FrameOutput fitted;
      std::string names;
      // A long take: where it is, how fast, how long still (on a terminal only).
      Progress shown("solve", in.frames);
      SolveOptions so;
      so.tracker = cfg;
      so.online = a->online;
      so.label_lag_s = a->label_lag_ms / 1000;
      so.fill_from_track_life = !a->no_fill;
      const bool lagged = a->online && a->label_lag_ms > 0;
      const auto sum = solve_take(
          in, body, model, so,
          [&](const SolvedFrame& s) {
            const size_t f = s.frame;
            const FrameOutput& fo = s.output;
            if (body.valid[f]) last_hand = body.world_T_body[f] * body_T_hand;
            if (bvh) world_T_hand[f] = last_hand;
            const bool solved = !(fo.flags & kFlagNotInitialised);
            // The frame's skin markers and centres (world), fitted onto the person's hand when there
            // is one, as serve does it live (its JointRefiner).
            const FrameOutput* use = &fo;
            if (kfit) {
              fitted = fo;
              if (fit_frame(*kfit, last_hand, fitted)) use = &fitted;
            }
            for (int j = 0; j < kJoints; ++j) frame_m[j] = use->joints[j].cast<double>(), frame_c[j] = use->centres[j].cast<double>();
            if (!bvh) {
              auto& row = joints_block[f - writer->written()];
              for (int j = 0; j < kJoints; ++j) row[j] = solved ? (centres ? frame_c[j] : frame_m[j]) : nan_vec();
            }
            if (solved) {
              if (bvh) {
                valid[f] = 1;
                const Pose h = last_hand.inverse();
                for (int j = 0; j < kJoints; ++j) p_hand[f][j] = h * (bvh_centres ? frame_c[j] : frame_m[j]);
              }
              if (truth)
                for (int j = 0; j < kJoints; ++j) {
                  const double d = (frame_m[j] - true_point(j, f)).norm();
                  if (joint_level(j) == kTipLevel) err_tips += d, ++n_tips;
                  else err_m += d, ++n_m;
                  if (use->has_centres) err_c += (frame_c[j] - true_point(kJoints + j, f)).norm(), ++n_c;
                }
            }
            if (score_labels && !(fo.flags & kFlagNotInitialised)) {
              // Every finger whose true marker is in view: did it take that marker?
              const auto& track = s.track_of_marker;
              for (int fi = 0; fi < kFingers; ++fi) {
                bool visible = false;
                for (size_t k = 0; k < track.size() && !visible; ++k) visible = truth_finger[track[k]] == fi;
                const int mk = fo.marker_of_finger[fi];
                if (!visible) {
                  labels.stray += mk >= 0;  // its own hidden: any marker it took is another's or a ghost
                  continue;
                }
                int took = LabelScore::kNothing;
                if (mk >= 0) {
                  const int of = truth_finger[track[static_cast<size_t>(mk)]];
                  took = of >= 0 ? of : LabelScore::kStray;
                }
                labels.add(fi, took, f);
              }
            }
            char line[256];
            std::snprintf(line, sizeof line, "%zu,%.6f,0x%03x,%s,%.3f,%.3f,%.3f,%.3f,%.3f\n", f, s.input.time, fo.flags, flag_names(fo.flags, names),
                          fo.confidence[0], fo.confidence[1], fo.confidence[2], fo.confidence[3], fo.confidence[4]);
            fl << line;
            if (!bvh && f + 1 - writer->written() == kBlock) flush(kBlock);
          },
          [&](const char* pass, size_t f) { shown.step(pass, f); });
      shown.finish();
      if (bvh) {
        write_bvh(a->out, hand_bvh_from_positions(world_T_hand, p_hand, valid, in.rate));
      } else {
        flush(in.frames - writer->written());
        writer->close();
      }
      flags_file.commit();
      std::printf("solved %zu frames (%s hand, %s; scale %.1f mm): tracker %.2f us per frame (%.0f frames/s)\n", in.frames,
                  side_name(cfg.side).data(), side_how.c_str(), cfg.scale * 1000, sum.tracker_s / in.frames * 1e6, in.frames / sum.tracker_s);
      std::printf("flags: %zu body lost, %zu tip occluded, %zu extra candidates, %zu low confidence, %zu out of range, %zu not initialised, %zu ambiguous (%s labels)\n",
                  sum.flag_count[0], sum.flag_count[2], sum.flag_count[3], sum.flag_count[4], sum.flag_count[5], sum.flag_count[6], sum.flag_count[8],
                  lagged ? ("online, " + std::to_string(static_cast<int>(a->label_lag_ms)) + " ms lag").c_str() : a->online ? "online" : "whole-take");
      if (sum.bone_stretches) {
        const bool off = !bones_hold_together(sum.bone_spread, sum.bone_stretches);
        std::printf("bones: the solved hand's bone lengths vary by %.1f %% (median over %zu stretches of a second)%s%s%s\n", 100 * sum.bone_spread,
                    sum.bone_stretches, off ? "; more than a hand that holds together: is the rigid body mounted as the hand frame assumes? (" : "",
                    off ? kFrameOffAdvice : "", off ? ")" : "");
      }
      if (kfit)
        std::printf("joints fitted frame by frame onto the hand of %s (its bones, knuckles and thumb base; the measured tips kept; "
                    "--kinematic-fit off gives the networks' own)\n", hand_path.c_str());
      std::printf("wrote %s and %s\n", a->out.c_str(), flags_path.c_str());
      if (score_labels) labels.print(in.rate);
      // Simulated input: scored against the ground truth beside it.
      if (truth) {
        if (n_m == 0) std::printf("against the ground truth: no joint was predicted in any frame (see the flags), nothing to score\n");
        else
          std::printf("against the ground truth: %.2f mm per predicted joint (%.3f cm per frame), fingertips %.2f mm (skin markers)\n",
                      err_m / n_m * 1000, err_m / n_m * 15 * 100, n_tips ? err_tips / n_tips * 1000 : 0.0);
        if (n_c) std::printf("against the ground truth: %.2f mm per joint centre (all 20)\n", err_c / n_c * 1000);
      }
      if (bvh) std::printf("the BVH's joints are %s\n", bvh_centres ? "joint centres" : "skin markers (this model predicts no joint centres)");
      return 0;
    };
  });
}

}  // namespace ft::cli
