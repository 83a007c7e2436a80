#include <cstdio>
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <optional>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "fingertrack/io/json_field.h"
#include "fingertrack/train/evaluate.h"
#include "fingertrack/train/export.h"
#include "fingertrack/train/sweep.h"
#include "train_common.h"

namespace ft::cli {

namespace {
struct TrainArgs {
  std::vector<std::string> takes, persons, check_labels;
  std::string out, config, split = "frames", labeller = "both", side = "auto", augment = "auto", init, body = "Hand";
  bool baseline = false;
  double budget = 120, test_fraction = 0.2;
  std::string swapped_labels = "relabel";
  int threads = 1;
  SimulationArgs sim;
  uint64_t seed = 1;
};

// Unknown keys are errors: a misspelt "epoch" must not train with the default silently.
void only_keys(const JsonField& f, std::initializer_list<const char*> keys) {
  for (const auto& [k, v] : f.json().items()) {
    bool known = false;
    for (const char* x : keys) known |= k == x;
    if (!known) {
      std::string list;
      for (const char* x : keys) list += (list.empty() ? "" : ", ") + std::string(x);
      f.fail("unknown key '" + k + "' (known: " + list + ")");
    }
  }
}

void apply_config(const std::string& path, train::BundleOptions& o) {
  const nlohmann::json doc = read_json_file(path, "a training configuration");
  const JsonField j(path, doc);
  if (!doc.is_object()) j.fail("expected an object");
  only_keys(j, {"pose", "labeller", "augment", "labeller_kind"});
  auto net = [&](const char* key, train::TrainConfig& c) {
    if (!j.has(key)) return;
    const JsonField n = j[key];
    only_keys(n, {"hidden", "activation", "optimizer", "lr", "lr_end", "batch", "epochs", "seconds", "reshuffle", "seed"});
    if (n.has("hidden")) {
      c.hidden.clear();
      for (size_t i = 0; i < n["hidden"].size(); ++i) c.hidden.push_back(static_cast<int>(n["hidden"][i].integer(1, 4096)));
    }
    if (n.has("activation")) try {
        c.activation = parse_activation(n["activation"].string());
      } catch (const std::invalid_argument& e) {
        n["activation"].fail(e.what());
      }
    if (n.has("optimizer")) c.optimizer = n["optimizer"].one_of({"adam", "adagrad", "sgd", "rmsprop"});
    if (n.has("lr")) c.lr = n["lr"].number(1e-9, 10);
    if (n.has("lr_end")) c.lr_end = n["lr_end"].number(0, 1);
    if (n.has("batch")) c.batch = static_cast<int>(n["batch"].integer(0, 1 << 24));
    if (n.has("epochs")) c.max_epochs = static_cast<int>(n["epochs"].integer(0, 1 << 30));
    if (n.has("seconds")) c.seconds = n["seconds"].number(0, 1e7);
    if (n.has("reshuffle")) c.reshuffle = n["reshuffle"].boolean();
    if (n.has("seed")) c.seed = static_cast<uint64_t>(n["seed"].integer(0, INT64_MAX));
  };
  net("pose", o.pose);
  net("labeller", o.labeller);
  if (j.has("augment")) {
    const JsonField a = j["augment"];
    only_keys(a, {"tip_noise_m", "body_jitter_m", "body_jitter_rad", "mount_m", "mount_rad", "scale_error"});
    auto get = [&](const char* k, double& v, double hi) {
      if (a.has(k)) v = a[k].number(0, hi);
    };
    get("tip_noise_m", o.augment.tip_noise, 0.1);
    get("body_jitter_m", o.augment.body_jitter_m, 0.1);
    get("body_jitter_rad", o.augment.body_jitter_rad, 1);
    get("mount_m", o.augment.mount_m, 0.1);
    get("mount_rad", o.augment.mount_rad, 1);
    get("scale_error", o.augment.scale_error, 1);
  }
  if (j.has("labeller_kind")) o.labeller_kind = j["labeller_kind"].one_of({"codes", "assignment", "both"});
}

// The --check-labels takes, read (and their tips' labels checked) before anything is trained.
std::vector<train::TakeSource> load_check_takes(const TrainArgs& a) {
  auto sources = load_sources(a.check_labels, a.side == "auto" ? Side::Right : parse_side(a.side), a.body);
  if (train::collect_tip_samples(sources).size() == 0)
    throw std::invalid_argument("--check-labels: no frame of " + a.check_labels.front() + (a.check_labels.size() > 1 ? " and the others" : "") +
                                " shows all five labelled fingertips and the rigid body");
  return sources;
}
// The labeller chosen on a lab's own frames (train --check-labels): the single-frame labels of
// the takes' labelled tips, by the labeller trained and by the one it went on from (--init);
// where the one gone on from is better, its labeller is kept. Labellers trained on from the
// default on simulated hands differed on the real capture by more than their held-out figures
// said (single frames 96.9-99.2 %, live labels 98.8-99.99 %: docs/real-hands.md). Returns the
// line that says so.
std::string choose_labeller_on_takes(const TrainArgs& a, std::vector<train::TakeSource>& sources, ModelBundle& trained, const ModelBundle* from, nlohmann::json& info) {
  if (a.side == "auto")
    for (size_t i = 0; i < sources.size(); ++i) find_take_side(sources[i], from ? *from : trained, a.check_labels[i] + " (--check-labels)");
  const auto tips = train::collect_tip_samples(sources);
  const double mine = train::evaluate_labels(trained, tips, a.seed).label_accuracy;
  nlohmann::json check = {{"takes", a.check_labels}, {"frames", tips.size()}, {"trained", mine}};
  char line[512];
  std::snprintf(line, sizeof line, "labels of single frames on the --check-labels takes (%zu frames): trained %.3f %%", tips.size(), mine * 100);
  std::string said = line;
  bool keep_from = false;
  if (from && from->features == trained.features) {
    const double theirs = train::evaluate_labels(*from, tips, a.seed).label_accuracy;
    keep_from = theirs > mine;
    check["init"] = theirs;
    std::snprintf(line, sizeof line, ", %s's %.3f %% -> kept ", a.init.c_str(), theirs * 100);
    said += line + (keep_from ? "the labeller of " + a.init + " (the held-out labelling above is the trained one's)" : std::string("the one trained"));
  }
  check["kept"] = keep_from ? "init" : "trained";
  info["labeller_checked_on"] = check;
  if (keep_from) trained.labeller_kind = from->labeller_kind, trained.labeller = from->labeller;
  return said;
}
}  // namespace

void add_train(CLI::App& app, Runner& run) {
  auto a = std::make_shared<TrainArgs>();
  auto* c = app.add_subcommand("train", "Train the labeller and the pose estimator on labelled train20 takes (or simulated "
                                        "hands) and write a model bundle: model.json, labeller.onnx, pose.onnx, learning curves.");
  c->add_option("takes", a->takes, "labelled train20 takes (.c3d, .csv, .tsv)");
  c->add_option("-o,--output", a->out, "model directory")->required();
  c->add_option("--config", a->config, "JSON with 'pose', 'labeller' (hidden, activation, optimizer, lr, batch, epochs, seconds), 'augment', 'labeller_kind'");
  c->add_option("--budget-seconds", a->budget, "training time for all networks together (s): 50 % pose estimator (60 % with one labeller), the rest for the labellers; with joint centres 40 % of the pose share goes to the centres network");
  c->add_option("--split", a->split, "held-out data: frames (random), take, hand")->check(CLI::IsMember({"frames", "take", "hand"}));
  c->add_option("--test-fraction", a->test_fraction, "share held out for testing");
  c->add_option("--labeller", a->labeller, "codes (the paper's), assignment (5x5 scores) or both (keep the better)")
      ->check(CLI::IsMember({"codes", "assignment", "both"}));
  c->add_option("--augment", a->augment,
                "auto (a lab's own takes: chosen by validation on a held-out take among none, half and the default; simulated hands: "
                "the default), default (noise, jitter, mounting and scale errors of simulated hands) or none")
      ->check(CLI::IsMember({"auto", "default", "none"}));
  c->add_flag("--baseline", a->baseline, "also train a plain MLP (3 x 64 ELU on hand-frame positions) on the same split and time, and compare");
  c->add_option("--persons", a->persons, "who each take shows, in the order of the takes (A,B,...): counted and split by (--split hand) only where named")
      ->delimiter(',');
  c->add_option("--side", a->side, "left, right or auto (from the take's names)")->check(CLI::IsMember({"left", "right", "auto"}));
  c->add_option("--rigid-body", a->body, "name of the hand's rigid body in the takes");
  c->add_option("--threads", a->threads, "LibTorch threads");
  add_swapped_labels(c, a->swapped_labels, "trained on");
  c->add_option("--simulate-hands", a->sim.hands, "train on this many simulated hands of the population as well (right and left)");
  c->add_option("--simulate-takes", a->sim.takes_per_hand, "takes per simulated hand");
  c->add_option("--simulate-seconds", a->sim.seconds, "seconds per simulated take");
  c->add_option("--simulate-occlusion", a->sim.occlusion, "occlusion bursts per marker per second in the simulated takes");
  c->add_option("--simulate-hand-length", a->sim.hand_length, "fixed hand length of the simulated hands (m)");
  c->add_option("--simulate-marker-diameter", a->sim.marker_mm,
                "diameter of the simulated markers (mm; default 4): a lab whose markers are larger (a glove's) trains for them; several, "
                "comma-separated (4,8,12): the hands take them in turn, each size on right and left hands")
      ->delimiter(',')
      ->check(CLI::Range(1.0, 30.0));
  c->add_flag("--simulate-right-only", a->sim.right_only, "simulate right hands only");
  c->add_option("--simulate-grasps", a->sim.grasps, "share of the simulated poses that are grasps of objects (cylinders, spheres, handles, tools, pinches)")
      ->check(CLI::Range(0.0, 1.0));
  c->add_option("--seed", a->seed, "seed for data splits, simulation and initialisation");
  c->add_option("--init", a->init,
                "go on from this model: every network starts from its weights (the labeller of its kind only); 'none': from random weights. "
                "Default: random weights, and for two or more of a lab's takes with --augment auto and no --config, the default model as well, "
                "chosen by validation on a held-out take");
  c->add_option("--check-labels", a->check_labels,
                "takes of the lab's own hands whose fingertips are labelled (tips alone will do): the trained labeller's single frames are "
                "scored on them, and with --init beside the labeller it went on from, which is kept where it labels them better")
      ->check(CLI::ExistingFile);
  c->callback([a, &run]() {
    run = [a]() {
      train::BundleOptions o;
      o.seed = a->seed;
      o.split = train::parse_split(a->split);
      o.test_fraction = a->test_fraction;
      o.labeller_kind = a->labeller;
      const int nlab = a->labeller == "both" ? 2 : 1;
      o.pose.seconds = a->budget * (nlab == 2 ? 0.5 : 0.6);
      o.labeller.seconds = (a->budget - o.pose.seconds) / nlab;
      o.pose.threads = o.labeller.threads = a->threads;
      o.pose.seed = o.labeller.seed = a->seed;
      o.labeller.activation = Activation::Softsign;  // the paper's labeller: 3x64 softsign, Adam, batch 900
      o.labeller.batch = 900;
      o.augment = train::simulated_hands_augment();
      if (a->augment == "none") o.augment = train::Augment{};
      if (!a->config.empty()) apply_config(a->config, o);  // before the takes: a bad config fails at once
      std::optional<ModelBundle> init;
      if (!a->init.empty() && a->init != "none") {
        init = read_bundle(a->init);
        o.init = &*init;
      }
      if (a->takes.empty() && a->sim.hands == 0) throw std::invalid_argument("train needs takes or --simulate-hands");
      auto check_takes = a->check_labels.empty() ? std::vector<train::TakeSource>{} : load_check_takes(*a);
      auto sources = load_sources(a->takes, a->side == "auto" ? std::nullopt : std::optional<Side>(parse_side(a->side)), a->body);
      if (a->swapped_labels != "keep")
        for (auto& s : sources) check_take_labels(s, a->swapped_labels, "trained on");
      if (!a->persons.empty()) {
        if (a->persons.size() != sources.size())
          throw std::invalid_argument("--persons names " + std::to_string(a->persons.size()) + " persons for " + std::to_string(sources.size()) + " takes");
        for (size_t i = 0; i < sources.size(); ++i) sources[i].person = a->persons[i];
      }
      if (a->sim.hands > 0) {
        std::fprintf(stderr, "simulating %d hands x %d takes x %.0f s\n", a->sim.hands, a->sim.takes_per_hand, a->sim.seconds);
        auto sim = simulated_sources(a->sim, a->seed);
        for (auto& s : sim) sources.push_back(std::move(s));
      }
      const auto samples = train::collect_samples(sources);
      size_t named = 0;
      for (const auto& p : samples.persons) named += !p.empty();
      const bool unnamed = std::any_of(sources.begin(), sources.end(), [](const train::TakeSource& s) { return s.person.empty(); });
      std::fprintf(stderr, "%zu frames from %zu takes, %zu persons named%s%s\n", samples.size(), sources.size(), named,
                   unnamed ? " (some takes do not say who they are: --persons)" : "", samples.has_centres() ? ", with joint centres" : "");
      // Joint centres known (simulated hands): a third network predicts them, from part of the pose budget.
      if (samples.has_centres()) {
        o.centres = o.pose;
        o.centres.seconds = 0.4 * o.pose.seconds;
        o.pose.seconds -= o.centres.seconds;
        o.train_centres = true;
      }
      // A lab's own takes: the augmentation meant for simulated hands may not fit them (it lost
      // to no augmentation on real takes); the held-out take decides.
      if (a->augment == "auto" && a->sim.hands == 0 && sources.size() >= 2) {
        o.choose_augment = true;
        // Going on from the default model is one more candidate start (its networks have the
        // shapes of the default configuration, hence not with --config).
        if (a->init.empty() && a->config.empty() && std::filesystem::exists(default_model_dir() + "/model.json")) {
          init = read_bundle(default_model_dir());
          o.init_candidate = &*init;
          std::fprintf(stderr, "trying both starts: random weights and the default model (%s); --init none for random weights only\n",
                       default_model_dir().c_str());
        }
      }
      o.baseline = a->baseline;
      std::filesystem::create_directories(a->out);
      o.curves_dir = a->out;
      auto r = train::train_bundle(samples, o);
      auto info = nlohmann::json::parse(r.bundle.info_json);
      std::vector<std::string> files;
      for (const auto& s : sources) files.push_back(s.take.source);
      info["data"] = files;
      if (info.contains("initialised_from"))
        info["initialised_from"] = {{"model", o.init ? a->init : default_model_dir()}, {"its_data", info["initialised_from"]}};
      const std::string checked = a->check_labels.empty() ? "" : choose_labeller_on_takes(*a, check_takes, r.bundle, o.init, info);
      r.bundle.info_json = info.dump();
      write_bundle(a->out, r.bundle);
      train::write_onnx(a->out + "/labeller.onnx", r.bundle.labeller, "fingertrack_labeller");
      train::write_onnx(a->out + "/pose.onnx", r.bundle.pose, "fingertrack_pose");
      if (r.bundle.has_centres()) train::write_onnx(a->out + "/centres.onnx", r.bundle.centres, "fingertrack_centres");
      // A labeller that was not trained reports a negative accuracy.
      auto pct = [](double a) { return a < 0 ? std::string("not trained") : std::to_string(a * 100).substr(0, 7) + " %"; };
      std::printf("held-out labelling: codes %s, assignment %s -> kept %s\n", pct(r.codes_accuracy).c_str(), pct(r.assignment_accuracy).c_str(),
                  labeller_kind_name(r.bundle.labeller_kind).c_str());
      std::printf("%zu training frames, %zu test frames\n", r.train_samples, r.test_samples);
      print_report(r.test);
      if (r.centres_mm >= 0) std::printf("joint centres, held out: %.3f mm per joint (true labels)\n", r.centres_mm);
      for (const auto& t : r.augment_trials)
        std::printf("augmentation %-5s %.3f mm per joint on a held-out take of the training part%s\n", t.name.c_str(), t.validation_mm,
                    &t == &r.augment_trials.front() ? "  <- kept" : "");
      if (r.baseline_mm >= 0)
        std::printf("plain MLP baseline: %.3f mm per joint on the test part; the pose estimator (true labels): %.3f mm: %s\n", r.baseline_mm,
                    r.test.true_labels.mm_per_joint, r.test.true_labels.mm_per_joint <= r.baseline_mm ? "better" : "WORSE");
      if (!checked.empty()) std::printf("%s\n", checked.c_str());
      std::printf("wrote %s/model.json, labeller.onnx, pose.onnx%s, curve-*.csv\n", a->out.c_str(), r.bundle.has_centres() ? ", centres.onnx" : "");
      return 0;
    };
  });
}

}  // namespace ft::cli
