#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "progress.h"
#include "fingertrack/io/formats.h"
#include "fingertrack/io/json_field.h"
#include "fingertrack/render/render.h"
#include "fingertrack/sim/capture.h"
#include "fingertrack/sim/poses.h"
#include "fingertrack/runtime/solve.h"
#include "fingertrack/train/adapt.h"
#include "fingertrack/train/export.h"
#include "fingertrack/train/trainer.h"
#include "motion_fit.h"
#include "take_setup.h"
#include "train_common.h"

namespace ft::cli {

namespace {
struct AdaptArgs {
  std::string in, out, model, side = "auto", calibration, body = "Hand", hand;
  double budget = 150, seconds = 60;
  int takes = 12;
  double lr = 3e-4;
  bool fit_mounting = false, no_fine_tune = false;
  double spread = 1.0, marker_mm = 4;
  bool marker_given = false;
  int hands = 6, frames = 240, threads = 1;
  uint64_t seed = 1;
};

}  // namespace

void add_adapt(CLI::App& app, Runner& run) {
  auto a = std::make_shared<AdaptArgs>();
  auto* c = app.add_subcommand("adapt",
                               "Fit this person's hand (segment lengths, knuckles, thumb, the rigid body's mounting) to a take of the five "
                               "fingertips and the rigid body, simulate that hand through the motion and grasp library, fine-tune the base "
                               "model on it, and write a bundle with hand.json (the fit, with uncertainties), calibration.json and hand.png.");
  c->add_option("take", a->in, "a take of the person's five fingertip markers and the hand's rigid body (.c3d, .csv, .tsv); 30 s of varied motion")
      ->required();
  c->add_option("-o,--output", a->out, "model directory to write")->required();
  c->add_option("--model", a->model, "base model (default: the shipped default model)");
  c->add_option("--side", a->side, "left, right, or auto (the take's names, else its fingertips)")->check(CLI::IsMember({"left", "right", "auto"}));
  c->add_option("--calibration", a->calibration, "calibration.json of the take's rigid body (default: the base model's, if any)");
  c->add_option("--rigid-body,--body", a->body, "name of the hand's rigid body in the take (as solve takes it)");
  c->add_option("--budget-seconds", a->budget, "fine-tuning time, pose and joint-centre networks together (s)")->check(CLI::Range(1.0, 1e6));
  c->add_flag("--no-fine-tune", a->no_fine_tune,
              "fit the hand only (seconds): the base model's networks are kept and solve and eval fit their joints onto the hand; "
              "on simulated hands nearly as good as fine-tuning (docs/adapt.md)");
  c->add_option("--hands", a->hands, "hands simulated: the fitted one and others drawn from the fit's uncertainty")->check(CLI::Range(1, 100));
  c->add_option("--simulate-takes", a->takes, "simulated takes per hand, each of its own motion")->check(CLI::Range(1, 1000));
  c->add_option("--simulate-seconds", a->seconds, "seconds per simulated take")->check(CLI::Range(5.0, 3600.0));
  c->add_option("--fit-frames", a->frames, "frames of the take the fit uses; 600 for a take that follows the recording protocol of docs/adapt.md "
                "(its knuckle bends with straight fingers then outweigh the fit's pose preferences; with free motion more frames do worse)")->check(CLI::Range(30, 5000));
  c->add_flag("--fit-mounting", a->fit_mounting,
              "also fit the rigid body's mounting (prior: within about 20 mm and 20 degrees of the calibration's), for a rigid body whose "
              "frame is not the hand frame and was not calibrated; by default the calibration's (or the rigid body's own frame) is kept: "
              "to the tips a turn of the whole hand is nearly the same as flexing every knuckle");
  c->add_option("--spread", a->spread, "the simulated hands spread this many times the fit's standard deviations around it")->check(CLI::Range(0.0, 10.0));
  c->add_option("--learning-rate", a->lr, "fine-tuning learning rate (Adam)")->check(CLI::Range(1e-7, 1.0));
  c->add_option("--hand", a->hand, "skip the fit: simulate this hand (hand.json of an earlier adapt, or a simulated take's truth.json)");
  auto* marker = add_marker_diameter(c, "--marker-diameter", a->marker_mm,
                               "diameter of the markers (mm), as the lab put them on (a glove's included): given, not fitted, as the tips do "
                               "not tell it; it sets how far the fitted hand's markers sit off its bones (docs/adapt.md: 12 mm markers taken "
                               "for 4 mm ones cost two thirds of what adapting gains)");
  c->add_option("--threads", a->threads, "LibTorch threads")->check(CLI::Range(1, 256));
  c->add_option("--seed", a->seed, "seed of the simulation and the training");
  c->callback([a, marker, &run]() {
    a->marker_given = marker->count() > 0;
    run = [a]() {
      const auto t0 = std::chrono::steady_clock::now();
      const double marker_radius = a->marker_mm / 2000;
      const std::string dir = a->model.empty() ? default_model_dir() : a->model;
      const auto bundle = read_bundle(dir);
      if (!bundle.has_centres())
        throw std::invalid_argument(dir + ": this model predicts no joint centres; adapt fine-tunes a model trained on simulated hands (e.g. the default)");
      ReadOptions ro;
      ro.rigid_body_name = a->body;
      const Take in = read_take_shown("adapt", a->in, ro);
      const size_t bi = in.rigid_body_index(a->body);
      const auto& body = in.rigid_bodies[bi];
      const auto setup = setup_take_for_fit(a->in, in, bi, bundle, dir, a->side, a->calibration);
      const TrackerConfig& cfg = setup.cfg;
      const auto model = TrackerModel::load(bundle);
      train::set_torch_threads(a->threads);

      std::string how;
      const auto tips = sim::labelled_tips(in, body, model, cfg, how);
      std::printf("%s: %s hand (%s), %zu of %zu frames with all five fingertips (%s)\n", a->in.c_str(), side_name(cfg.side).data(),
                  setup.side_how.c_str(), tips.size(), in.frames, how.c_str());
      sim::HandFit fit;
      std::vector<sim::HandParams> hands;
      std::vector<std::string> fit_warnings;
      if (a->hand.empty()) {
        sim::HandFitOptions fo;
        fo.frames = a->frames;
        fo.marker_radius = marker_radius;
        if (a->fit_mounting) {
          fo.mount_sd_m = sim::kFreeMountSdM;
          fo.mount_sd_rad = sim::kFreeMountSdRad;
        } else {
          fo.mount_sd_m = fo.mount_sd_rad = 1e-6;  // held at the calibration's
        }
        try {
          fit = sim::fit_hand(tips, cfg.side, fo);
        } catch (const std::invalid_argument& e) {
          throw std::invalid_argument(a->in + ": " + e.what());
        }
        std::printf("fitted the hand to %zu frames in %.1f s (%d iterations): tips %.2f mm rms, %.2f mm median from the fitted hand\n",
                    fit.frames_used, fit.seconds, fit.iterations, fit.rms_m * 1000, fit.median_m * 1000);
        std::printf("%-28s %12s %12s %12s  %s\n", "parameter", "prior", "fitted", "+-", "");
        for (const auto& p : fit.params)
          std::printf("%-28s %12.4f %12.4f %12.4f  %s\n", p.name.c_str(), p.prior_mean, p.value, p.sd,
                      p.prior_sd <= 1e-5 ? "held at the calibration's (--fit-mounting refines it)"
                      : p.constrained    ? "constrained by the take"
                                         : "NOT constrained: stays near the population prior");
        std::printf("%-28s %12s %12s %12s  %s\n", "measure (mm)", "population", "fitted", "+-", "");
        for (const auto& p : fit.measures)
          std::printf("%-28s %7.1f +-%4.1f %12.1f %12.1f  %s\n", p.name.c_str(), p.prior_mean * 1000, p.prior_sd * 1000, p.value * 1000, p.sd * 1000,
                      p.constrained ? "constrained by the take" : "NOT constrained: stays near the population prior");
        // A hand far outside the population says the frame is wrong, not the hand.
        const std::vector<std::string> odd = sim::outside_the_population(fit, true);
        if (!odd.empty()) {
          const std::string list = names_joined(odd);
          std::fprintf(stderr,
                       "fingertrack adapt: warning: the fitted hand lies more than 3 population standard deviations out in %s: the rigid "
                       "body is probably not mounted as the hand frame assumes; give a calibration (fingertrack calibrate) or --fit-mounting\n",
                       list.c_str());
        }
        fit_warnings = odd;
        std::printf("%-28s %12s %12.1f %12s  %s\n", "marker diameter (mm)", "", a->marker_mm, "",
                    a->marker_given ? "given (--marker-diameter), not fitted" : "not fitted: 4 mm unless --marker-diameter says otherwise");
        hands = train::hands_around(fit, a->hands, a->seed, a->spread);
      } else {
        fit.hand = sim::read_hand_json(a->hand);
        if (fit.hand.side != cfg.side)
          throw std::invalid_argument(a->hand + ": a " + std::string(side_name(fit.hand.side)) + " hand, but " + a->in + " is taken as a " +
                                      std::string(side_name(cfg.side)) + " one");
        fit.hand.hand_T_body = Pose{};  // the take's mounting is the calibration's
        if (a->marker_given) fit.hand.marker_radius = marker_radius;
        hands.assign(static_cast<size_t>(a->hands), fit.hand);
        std::printf("hand from %s (not fitted): length %.1f mm, markers %.1f mm (%s)\n", a->hand.c_str(), fit.hand.hand_length * 1000,
                    fit.hand.marker_radius * 2000, a->marker_given ? "--marker-diameter" : "the file's");
      }
      if (!a->no_fine_tune && a->hands * a->takes < 2)
        throw std::invalid_argument("adapt holds out whole simulated takes: --hands times --simulate-takes must be at least 2");
      train::AdaptOptions ao;
      ao.hands = a->hands;
      ao.seconds = a->seconds;
      ao.takes_per_hand = a->takes;
      ao.lr = a->lr;
      ao.budget_s = a->budget;
      ao.threads = a->threads;
      ao.seed = a->seed;
      train::AdaptResult r;
      if (a->no_fine_tune) {
        r.trained.bundle = bundle;  // the base model's networks, as they are
        r.hands = {fit.hand};
      } else {
        r = train::adapt_bundle(bundle, hands, ao);
      }

      // The mounting: the fit's correction, in the take's frame (a left hand's mirrored back).
      Pose hand_T_body = cfg.hand_T_body;
      if (a->hand.empty() && a->fit_mounting) hand_T_body = sim::fitted_hand_T_body(fit, cfg);  // held: exactly the calibration's, not its numerical echo
      // The hand scale of the fit's own fingertips in the new frame (what the tracker then computes).
      const double scale = sim::scale_in_frame(tips, cfg.hand_T_body, hand_T_body);
      auto info = nlohmann::json::parse(r.trained.bundle.info_json);
      info["adapted_from"] = {{"base_model", dir}, {"take", a->in}, {"hand", a->hand.empty() ? "fitted (hand.json)" : a->hand},
                              {"networks", a->no_fine_tune ? "the base model's (--no-fine-tune)" : "fine-tuned on the simulated hands"}};
      r.trained.bundle.info_json = info.dump();
      write_bundle(a->out, r.trained.bundle);
      train::write_onnx(a->out + "/labeller.onnx", r.trained.bundle.labeller, "fingertrack_labeller");
      train::write_onnx(a->out + "/pose.onnx", r.trained.bundle.pose, "fingertrack_pose");
      train::write_onnx(a->out + "/centres.onnx", r.trained.bundle.centres, "fingertrack_centres");
      {
        nlohmann::json j;
        j["source"] = a->in;
        j["note"] = "written by fingertrack adapt: the rigid body's mounting as the fitted hand has it, and the take's hand scale in that frame";
        write_calibration(a->out + "/calibration.json", CalibrationFile{hand_T_body, std::isfinite(scale) ? scale : bundle.default_scale, cfg.side},
                          j.dump());
      }
      {
        nlohmann::json j = a->hand.empty() ? nlohmann::json::parse(sim::hand_fit_to_json(fit)) : nlohmann::json{{"format", "fingertrack-hand-fit-1"}};
        if (!a->hand.empty()) {
          j["hand"] = nlohmann::json::parse(sim::hand_to_json(fit.hand));
          j["fitted"] = false;
          j["given"] = a->hand;
        }
        j["source"] = a->in;
        j["simulated_hands"] = a->no_fine_tune ? 0 : r.hands.size();
        j["outside_the_population"] = fit_warnings;  // parameters more than 3 prior sd out
        std::ofstream out(a->out + "/hand.json");
        if (!(out << j.dump(1) << '\n')) throw std::runtime_error(a->out + "/hand.json: cannot write");
      }
      // The fitted hand beside the nominal one of its length, flat and in a fist.
      {
        const auto nominal = sim::nominal_hand(fit.hand.hand_length, fit.hand.side, fit.hand.marker_radius);
        std::vector<render::HandView> views;
        const auto lib = sim::key_poses(nominal);
        for (const char* pose : {"flat", "fist"}) {
          const sim::KeyPose* k = sim::find_key_pose(lib, pose);
          const sim::Dof q = k ? k->q : sim::Dof{};
          views.push_back({std::string("fitted, ") + pose, fit.hand, q, true});
          views.push_back({std::string("nominal ") + std::to_string(static_cast<int>(std::lround(fit.hand.hand_length * 1000))) + " mm, " + pose, nominal, q, true});
        }
        render::hand_grid_png(a->out + "/hand.png", views, 2);
      }
      const auto& rep = r.trained.test;
      if (a->no_fine_tune)
        std::printf("not fine-tuned (--no-fine-tune): the base model's networks, their joints fitted onto this hand by solve and eval\n");
      else
        std::printf("fine-tuned on %zu simulated frames of %zu hands (%.0f s simulating, %.0f s training): held out %.3f mm per joint (true labels), "
                  "joint centres %.3f mm\n",
                  r.trained.train_samples + r.trained.test_samples, r.hands.size(), r.simulate_s, r.train_s, rep.true_labels.mm_per_joint,
                  r.trained.centres_mm);
      std::printf("mounting corrected by %.1f degrees, %.1f mm; scale %.1f mm\n",
                  Eigen::AngleAxisd(hand_T_body.q * cfg.hand_T_body.q.inverse()).angle() * 180 / M_PI, (hand_T_body.t - cfg.hand_T_body.t).norm() * 1000,
                  scale * 1000);
      std::printf("wrote %s: model.json, labeller.onnx, pose.onnx, centres.onnx, calibration.json, hand.json, hand.png (%.0f s in all)\n",
                  a->out.c_str(), std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      return 0;
    };
  });
}

}  // namespace ft::cli
