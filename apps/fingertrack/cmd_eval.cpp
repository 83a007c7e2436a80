#include <algorithm>
#include <cstdio>
#include <optional>

#include "commands.h"
#include "take_setup.h"
#include "fingertrack/train/evaluate.h"
#include "train_common.h"

namespace ft::cli {

namespace {
struct EvalArgs {
  std::vector<std::string> takes;
  std::string model, side = "auto", calibration, body = "Hand", kinematic_fit = "auto", swapped_labels = "relabel";
  bool json = false;
  uint64_t seed = 1;
  int labeller_orders = TrackerConfig{}.labeller_orders;
};
}  // namespace

void add_eval(CLI::App& app, Runner& run) {
  auto a = std::make_shared<EvalArgs>();
  auto* c = app.add_subcommand("eval", "Evaluate a model on labelled train20 takes: shuffle the fingertips of every frame, "
                                       "label them, estimate the 15 joints, compare with the recorded markers. Takes that label "
                                       "their fingertips only (a five-marker capture) score the labels alone.");
  c->add_option("takes", a->takes, "labelled train20 takes (or takes with labelled fingertips only)")->required();
  c->add_option("--model", a->model, "model directory (default: models/default)");
  c->add_option("--side", a->side, "left, right or auto: from the take's names, else from the markers' geometry")
      ->check(CLI::IsMember({"left", "right", "auto"}));
  c->add_option("--calibration", a->calibration,
                "calibration.json from 'fingertrack calibrate' (the rigid body's mounting and the hand scale), as solve takes it; default: "
                "MODEL/calibration.json if present");
  c->add_option("--rigid-body", a->body, "name of the hand's rigid body in the takes");
  c->add_option("--kinematic-fit", a->kinematic_fit, kKinematicFitHelp)->check(CLI::IsMember({"auto", "on", "off"}));
  c->add_option("--labeller-orders", a->labeller_orders, kLabellerOrdersHelp)->check(CLI::IsMember({1, 5}));
  add_swapped_labels(c, a->swapped_labels, "scored against");
  c->add_flag("--json", a->json, "print exactly one JSON object");
  c->add_option("--seed", a->seed, "seed of the shuffling");
  c->callback([a, &run]() {
    run = [a]() {
      const std::string dir = a->model.empty() ? default_model_dir() : a->model;
      const auto b = read_bundle(dir);
      auto sources = load_sources(a->takes, a->side == "auto" ? Side::Right : parse_side(a->side), a->body);
      // The mounting and scale solve would use: the calibration given, else the model's.
      const FoundCalibration found = find_calibration(dir, a->calibration);
      const std::string& cal_path = found.path;
      const std::optional<CalibrationFile>& cal = found.cal;
      std::vector<std::string> sides;
      for (size_t i = 0; i < sources.size(); ++i) {
        auto& s = sources[i];
        if (cal) s.hand_T_body = cal->hand_T_body, s.scale = cal->scale;
        const std::string how = a->side != "auto" ? "given"
                                : find_take_side(s, b, a->takes[i], cal ? cal->side : std::nullopt, "from the calibration " + cal_path);
        check_calibration_side(found, a->takes[i], s.side, "evaluated");
        // Scored against labels that swapped, a model would be charged for the take's errors.
        if (a->swapped_labels != "keep") check_take_labels(s, a->swapped_labels, "scored against");
        sides.push_back(a->takes[i] + ": " + std::string(side_name(s.side)) + " (" + how + ")");
      }
      // Takes that label their tips only (a five-marker capture): the labeller alone is scored.
      const size_t with_joints = static_cast<size_t>(std::count_if(sources.begin(), sources.end(), [](const auto& s) { return train::has_all_joints(s.take); }));
      if (with_joints > 0 && with_joints < sources.size())
        throw std::invalid_argument("eval: some takes label all 20 joints and some only their tips: evaluate them apart (the tips-only ones score the labels alone)");
      // An adapted model's hand (read once): every take must be of its side.
      std::optional<sim::HandParams> hand;
      train::EvalReport r;
      if (with_joints == 0) {
        r = train::evaluate_labels(b, train::collect_tip_samples(sources), a->seed, a->labeller_orders);
      } else {
        hand = sim::adapted_hand(dir, a->kinematic_fit, cal_path, sources.front().side);
        for (const auto& src : sources)
          if (hand && src.side != hand->side) sim::adapted_hand(dir, a->kinematic_fit, cal_path, src.side);  // throws, naming both sides
        r = train::evaluate(b, train::collect_samples(sources), a->seed, hand ? &*hand : nullptr, a->labeller_orders);
        if (hand) r.kinematic_fit = dir + "/hand.json";
      }
      r.sides = sides;
      r.calibration = cal_path;
      if (a->json) std::printf("%s\n", train::report_json(r).c_str());
      else {
        std::printf("model: %s (labeller: %s, %s)%s\n", dir.c_str(), labeller_kind_name(b.labeller_kind).c_str(),
                    r.labeller_orders == 5 ? "in five orders of the markers" : "once per frame", r.labels_only ? "; fingertips only: the labels of single frames scored" : "");
        if (cal) std::printf("calibration: %s (scale %.1f mm)\n", cal_path.c_str(), cal->scale * 1000);
        print_report(r);
        if (hand) std::printf("joints fitted frame by frame onto the hand of %s (--kinematic-fit off gives the networks' own)\n", r.kinematic_fit.c_str());
      }
      return 0;
    };
  });
}

}  // namespace ft::cli
