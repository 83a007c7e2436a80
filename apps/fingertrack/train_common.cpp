#include "train_common.h"

#include "commands.h"
#include "progress.h"

#include <cstdio>
#include <random>

#include "fingertrack/io/formats.h"
#include "fingertrack/train/label_audit.h"
#include "fingertrack/sim/capture.h"
#include "fingertrack/core/topology.h"

namespace ft::cli {

std::vector<train::TakeSource> load_sources(const std::vector<std::string>& files, std::optional<Side> side, const std::string& body) {
  std::vector<train::TakeSource> out;
  ReadOptions ro;
  ro.rigid_body_name = body;
  for (const auto& f : files) {
    out.push_back(train::make_source(read_take_shown(f, f, ro), side));
    out.back().body = body;
    out.back().take.rigid_body_index(body);  // a take without it is an error naming the file and the bodies it has
    // A simulated take's joint centres come with its ground truth.
    if (const auto truth = truth_for_scoring(f)) out.back().centres = train::joint_centres_of(truth->points);
  }
  return out;
}

std::string frame_stretches(const std::vector<size_t>& frames, size_t most) {
  std::string out;
  size_t shown = 0, i = 0;
  for (; i < frames.size() && shown < most; ++i) {
    const size_t from = i;
    while (i + 1 < frames.size() && frames[i + 1] == frames[i] + 1) ++i;
    out += (shown++ ? ", " : "") + std::to_string(frames[from]) + (i > from ? "-" + std::to_string(frames[i]) : "");
  }
  return out + (i < frames.size() ? ", ..." : "");
}

void check_take_labels(train::TakeSource& s, const std::string& what, const std::string& use) {
  const std::string& file = s.take.source;
  // The hand model, on the side the take is used as.
  const auto a = train::audit_labels(s.take, s.body, s.side);
  if (a.jumps.empty() && a.takeovers.empty()) return;
  std::string head = file + ": ";
  if (!a.takeovers.empty()) {
    head += std::to_string(a.takeovers.size()) + " times a label was carried on with a marker beside its own while its own went on unlabelled (";
    for (size_t k = 0; k < std::min<size_t>(a.takeovers.size(), 4); ++k)
      head += (k ? ", " : "") + a.takeovers[k].label + " frames " + std::to_string(a.takeovers[k].from) + "-" + std::to_string(a.takeovers[k].to - 1);
    head += (a.takeovers.size() > 4 ? ", ...)" : ")") + std::string(a.jumps.empty() ? "" : "; ");
  }
  if (!a.jumps.empty()) {
    head += std::to_string(a.jumps.size()) + " times a label's trajectory jumped onto another marker (";
    for (size_t k = 0; k < std::min<size_t>(a.jumps.size(), 4); ++k)
      head += (k ? ", " : "") + a.jumps[k].label + " at frame " + std::to_string(a.jumps[k].frame);
    head += (a.jumps.size() > 4 ? ", ...)" : ")") + std::string("; labelled afresh from positions (") + a.labeller + ")";
  }
  if (a.disputed.empty()) {
    std::fprintf(stderr, "%s: agrees with the take's labels in every frame, nothing changed\n", head.c_str());
    return;
  }
  const double share = 100.0 * static_cast<double>(a.disputed_observations) / static_cast<double>(std::max<size_t>(1, a.observations));
  char pct[32];
  std::snprintf(pct, sizeof pct, "%.2f", share);
  const std::string said = std::string(a.jumps.empty() ? "taken over for " : a.takeovers.empty() ? "another label for " : "another label or taken over for ") +
                           pct + " % of the take's labelled observations, in " + std::to_string(a.disputed.size()) +
                           " frames (" + frame_stretches(a.disputed) + ")";
  // The side matters to the check only where the hand model labelled afresh (label --check
  // labels by reference, with no side, what train does too).
  const bool side_matters = a.labeller == "hand model";
  const std::string list =
      "fingertrack label " + file + " --check" + (side_matters ? " --side " + std::string(side_name(s.side)) : std::string()) + " lists them";
  // Most of the take disputed: either its labels are mostly wrong or the fresh labelling is;
  // relabelling or leaving out most of the take would hide which.
  if (share > 50)
    throw std::invalid_argument(head + ": " + said + "; either most of its labels are wrong or the fresh labelling is (" +
                                (side_matters ? "is the side right? --side left|right; " : "") + list + "); --swapped-labels keep: " + use +
                                " the labels as they are");
  if (what == "error")
    throw std::invalid_argument(head + ": " + said + " (--swapped-labels error; " + list +
                                "); --swapped-labels relabel: " + use + " them as labelled afresh, leave-out: without them");
  if (what == "relabel") {
    const std::string how = a.jumps.empty()       ? "with each label's own marker"
                            : a.takeovers.empty() ? "as labelled afresh"
                                                  : "as labelled afresh, the takeovers with each label's own marker,";
    std::fprintf(stderr, "%s: %s: %s %s there (in memory: the file is as it was; --swapped-labels leave-out leaves those frames out; %s)\n",
                 head.c_str(), said.c_str(), use.c_str(), how.c_str(), list.c_str());
    train::relabel_disputed(s.take, a);
    return;
  }
  std::fprintf(stderr, "%s: %s: those frames are left out (--swapped-labels relabel: %s as labelled afresh, keep: as they were; %s)\n",
               head.c_str(), said.c_str(), use.c_str(), list.c_str());
  s.left_out = a.disputed;
}

void add_swapped_labels(CLI::App* c, std::string& what, const std::string& use) {
  c->add_option("--swapped-labels", what,
                "where a take's labels jump onto another marker's trajectory (a swap), the take is labelled afresh from positions; where a "
                "label went on with a marker beside its own while its own went on unlabelled (a takeover), those frames are disputed: relabel "
                "(the frames where the two disagree are " + use + " as labelled afresh, a takeover's with the label's own marker; the file "
                "is not changed), leave-out (those frames are not), error (stop), keep (the labels as they are)")
      ->check(CLI::IsMember({"relabel", "leave-out", "error", "keep"}));
}

std::string find_take_side(train::TakeSource& s, const ModelBundle& b, const std::string& take, const std::optional<Side>& calibrated,
                           const std::string& how_calibrated) {
  if (const auto named = train::named_side(s.take)) {
    s.side = *named;
    return "from the take's names";
  }
  if (calibrated) {
    s.side = *calibrated;
    return how_calibrated;
  }
  const auto d = train::detect_side(b, s);
  if (!d.decided()) throw std::invalid_argument(take + ": which hand it is was " + d.describe() + ": give --side left or --side right");
  s.side = *d.side;
  return "from the fingertips: " + d.describe();
}

std::vector<train::TakeSource> simulated_sources(const SimulationArgs& a, uint64_t seed) {
  std::vector<train::TakeSource> out;
  for (int i = 0; i < a.hands; ++i) {
    std::mt19937_64 rng(seed * 1000003 + static_cast<uint64_t>(i));
    sim::PopulationOptions po;
    po.side = a.right_only || i % 2 == 0 ? Side::Right : Side::Left;
    po.fixed_length = a.hand_length;
    // Hands 2j and 2j + 1 (a right and a left one, unless right only) take the j-th size, in turn.
    const double marker_mm = a.marker_mm.empty() ? 4.0 : a.marker_mm[static_cast<size_t>(i / 2) % a.marker_mm.size()];
    po.marker_diameter = marker_mm / 1000;
    const auto hand = sim::sample_hand(rng, po);
    for (int k = 0; k < a.takes_per_hand; ++k) {
      sim::MotionOptions mo;
      mo.seconds = a.seconds;
      mo.seed = rng();
      sim::CaptureOptions co;
      co.occlusion = a.occlusion;
      co.seed = rng();
      mo.grasp_share = a.grasps;
      const auto motion = sim::generate_motion(hand, mo);
      auto cap = sim::simulate_capture(hand, motion, co);
      cap.take.meta["person"] = "sim-hand-" + std::to_string(seed) + "-" + std::to_string(i);
      char name[128];
      char markers[48] = "";
      if (marker_mm != 4.0) std::snprintf(markers, sizeof markers, ", %g mm markers", marker_mm);
      std::snprintf(name, sizeof name, "simulated hand %d take %d (%s, %.1f cm%s)", i, k, std::string(side_name(hand.side)).c_str(),
                    hand.hand_length * 100, markers);
      cap.take.source = name;
      out.push_back(train::make_source(std::move(cap.take), hand.side));
      out.back().centres = train::joint_centres_of(cap.truth.points);
    }
  }
  return out;
}

namespace {
// The pose errors of a report with joint markers: end to end and with true labels, per finger.
void print_pose_errors(const train::EvalReport& r) {
  std::printf("%-22s %12s %12s %16s\n", "", "cm_per_frame", "mm_per_joint", "p95 mm per joint");
  std::printf("%-22s %12.3f %12.3f %16.3f\n", "end to end", r.end_to_end.cm_per_frame, r.end_to_end.mm_per_joint, r.end_to_end.p95_mm_per_joint);
  std::printf("%-22s %12.3f %12.3f %16.3f\n", "with true labels", r.true_labels.cm_per_frame, r.true_labels.mm_per_joint, r.true_labels.p95_mm_per_joint);
  std::printf("%-10s %16s %20s %20s\n", "finger", "label accuracy", "mm/joint end to end", "mm/joint true labels");
  for (int f = 0; f < kFingers; ++f)
    std::printf("%-10s %15.3f%% %20.3f %20.3f\n", std::string(finger_name(f)).c_str(), r.finger_label_accuracy[f] * 100,
                r.end_to_end.finger_mm[f], r.true_labels.finger_mm[f]);
  if (r.centres_mm >= 0) std::printf("joint centres, end to end: %.3f mm per joint (all 20)\n", r.centres_mm);
}
}  // namespace

void print_report(const train::EvalReport& r) {
  std::printf("frames evaluated: %zu\n", r.frames);
  std::printf("label_accuracy:   %.4f %%\n", r.label_accuracy * 100);
  if (r.labels_only) {
    // Tips alone (no joint markers): the labeller's accuracy is all there is to score.
    std::printf("%-10s %16s\n", "finger", "label accuracy");
    for (int f = 0; f < kFingers; ++f) std::printf("%-10s %15.3f%%\n", std::string(finger_name(f)).c_str(), r.finger_label_accuracy[f] * 100);
    std::printf("pose: not measured (the takes label their fingertips only, no joint markers to compare with)\n");
  } else {
    print_pose_errors(r);
  }
  for (const auto& s : r.sides) std::printf("side: %s\n", s.c_str());
}

}  // namespace ft::cli
