#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <algorithm>
#include <fstream>
#include <map>
#include <optional>

#include "commands.h"
#include "progress.h"
#include "train_common.h"
#include "fingertrack/core/alive_tracks.h"
#include "fingertrack/io/formats.h"
#include "fingertrack/core/topology.h"
#include "fingertrack/train/label_audit.h"
#include "fingertrack/train/offline_label.h"
#include "fingertrack/train/reference_label.h"
#include "fingertrack/io/truth.h"

namespace ft::cli {

namespace {
struct LabelArgs {
  std::string in, out, side = "right", body = "Hand", reference, against;
  long reference_frame = -1;
  double reference_seconds = 5;
  bool strip = false, check = false;
  double swap_within_mm = 0;
};

// The input's own labels checked (train/label_audit.h), as train checks them: where a label's
// trajectory jumps, the frames a fresh labelling disputes; with -o, each disputed observation
// as CSV. Exit status 0 either way: what is found is the result.
int check_labels(const LabelArgs& a) {
  ReadOptions ro;
  ro.rigid_body_name = a.body;
  const Take t = read_take_shown("label", a.in, ro);
  // A train20 take by the hand model, on the side given (right unless told, as label labels);
  // any other layout by reference.
  const auto r = train::audit_labels(t, a.body, parse_side(a.side));
  size_t labelled = 0;
  for (const auto& m : t.markers) labelled += m.labelled;
  std::printf("%s: %zu labelled markers (%zu of them the rigid bodies' own, not checked), %zu frames\n", a.in.c_str(), labelled,
              labelled - r.markers, t.frames);
  if (r.markers == 0) {
    std::printf("no labelled marker besides the rigid bodies' own: nothing to check\n");
  } else if (r.jumps.empty() && r.takeovers.empty()) {
    std::printf("no label's trajectory jumps onto another marker, nor is taken over: the labels are not disputed\n");
  } else {
    if (!r.takeovers.empty()) {
      size_t frames = 0;
      for (const auto& k : r.takeovers) frames += k.to - k.from;
      std::printf("%zu times a label was carried on with a marker beside its own while its own went on unlabelled (%zu frames):\n",
                  r.takeovers.size(), frames);
      for (const auto& k : r.takeovers)
        std::printf("  %-16s frames %zu-%zu, its marker on %s\n", k.label.c_str(), k.from, k.to - 1, k.by.c_str());
    }
  }
  if (!r.jumps.empty()) {
    std::map<std::string, size_t> per;
    for (const auto& j : r.jumps) ++per[j.label];
    std::printf("%zu times a label's trajectory jumped onto another marker:", r.jumps.size());
    for (const auto& [l, n] : per) std::printf(" %s %zu;", l.c_str(), n);
    std::vector<size_t> frames;  // of the fresh labelling's disputes
    std::map<std::pair<std::string, std::string>, size_t> pairs;
    for (const auto& d : r.disputes)
      if (!d.takeover) {
        ++pairs[{d.label, d.afresh}];
        if (frames.empty() || frames.back() != d.frame) frames.push_back(d.frame);
      }
    size_t n = 0;
    for (const auto& [k, c] : pairs) n += c;
    std::printf("\nlabelled afresh from positions (%s): another label for %zu of %zu observations (%.3f %%), in %zu frames (%s)\n",
                r.labeller.c_str(), n, r.observations, 100.0 * static_cast<double>(n) / static_cast<double>(std::max<size_t>(1, r.observations)),
                frames.size(), frames.empty() ? "none" : frame_stretches(frames).c_str());
    for (const auto& [k, c] : pairs) std::printf("  %-16s labelled %-16s afresh: %zu observations\n", k.first.c_str(), k.second.c_str(), c);
  }
  if (!r.disputes.empty() && !r.takeovers.empty())
    std::printf("disputed: %zu of %zu observations (%.3f %%), in %zu frames\n", r.disputed_observations, r.observations,
                100.0 * static_cast<double>(r.disputed_observations) / static_cast<double>(std::max<size_t>(1, r.observations)), r.disputed.size());
  if (!a.against.empty()) {
    // The check scored: which of the frames the perturbation made wrong it disputed.
    const Take made = read_take_shown("label", a.against, ro);
    const auto s = train::score_label_audit(t, made, r, a.body);
    auto pct = [](size_t n, size_t of) { return 100.0 * static_cast<double>(n) / static_cast<double>(std::max<size_t>(1, of)); };
    std::printf("against %s: %zu frames with a label on another point than there (%zu observations); disputed %zu of those frames (%.2f %%) and "
                "%zu of the observations (%.2f %%); needlessly %zu frames (%zu observations)\n",
                a.against.c_str(), s.wrong_frames, s.wrong_observations, s.found_frames, pct(s.found_frames, s.wrong_frames), s.found_observations,
                pct(s.found_observations, s.wrong_observations), s.needless_frames, s.needless_observations);
  }
  if (!a.out.empty()) {
    std::ofstream o(a.out);
    if (!o) throw std::runtime_error(a.out + ": cannot write");
    // labelled_afresh: the fresh labelling's label, or for a takeover the unlabelled track that
    // carried the label's own marker.
    o << "frame,time_s,label,labelled_afresh,why\n";
    for (const auto& d : r.disputes)
      o << d.frame << ',' << t.start_time + d.frame / t.rate << ',' << d.label << ',' << d.afresh << ',' << (d.takeover ? "takeover" : "afresh") << '\n';
    std::printf("wrote %s (%zu disputed observations)\n", a.out.c_str(), r.disputes.size());
  }
  return 0;
}

// Labelling by reference, scored against the labels that were stripped.
int label_with_reference(const LabelArgs& a) {
  ReadOptions ro;
  ro.rigid_body_name = a.body;
  const Take original = read_take_shown("label", a.in, ro);
  std::vector<sim::TrajectorySwap> swaps;
  Take in = a.strip ? train::strip_labels(original, nullptr, a.swap_within_mm / 1000, &swaps) : original;
  if (!a.strip && a.swap_within_mm > 0)  // the input's own cloud swaps
    swaps = sim::swap_at_close_approaches(in, unlabelled_tracks(in), a.swap_within_mm / 1000);
  if (a.swap_within_mm > 0)
    std::printf("the cloud's trajectories swapped where two markers passed within %.1f mm: %zu swaps\n", a.swap_within_mm, swaps.size());
  const Take ref_take = a.reference.empty() ? original : read_take_shown("label", a.reference, ro);
  // Only the first seconds of the reference are used: a short labelled calibration.
  const size_t window = static_cast<size_t>(std::max(1.0, a.reference_seconds * ref_take.rate));
  const size_t rf = a.reference_frame >= 0 ? static_cast<size_t>(a.reference_frame) : train::best_reference_frame(ref_take, a.body, window);
  const auto ref = train::reference_from_frame(ref_take, rf, a.body);
  train::ReferenceLabelOptions o;
  o.body = a.body;
  const auto anchors = train::reference_anchors(ref_take, ref, rf, window);
  std::printf("anchors (the marker each keeps its distance to):");
  for (const auto& [l, an] : anchors) std::printf(" %s~%s %.1f+-%.1f mm;", l.c_str(), an.label.c_str(), an.mean * 1000, an.sd * 1000);
  std::printf("\n");
  const auto r = train::label_by_reference(in, ref, o, anchors);
  write_take(a.out, r.take);
  const std::string flags = a.out.substr(0, a.out.rfind('.')) + ".flags.csv";
  std::ofstream fl(flags);
  fl << "frame,time_s,flag\n";
  for (size_t f : r.unresolved) fl << f << ',' << in.start_time + f / in.rate << ",unresolved\n";
  size_t labelled = 0;
  for (const auto& [t, l] : r.track_label) labelled += !l.empty();
  std::printf("reference: %zu labels from frame %zu of %s, marker pairs from its %.1f s from there\n", ref.size(), rf,
              (a.reference.empty() ? a.in : a.reference).c_str(), window / ref_take.rate);
  std::printf("labelled %zu of %zu tracks; %zu frames flagged unresolved (%s)\nwrote %s\n", labelled, r.track_label.size(), r.unresolved.size(),
              flags.c_str(), a.out.c_str());
  if (!a.strip) return 0;
  // Score: each observation of a labelled marker of the input against the label it had, by
  // position (a track of the stripped cloud may carry two markers when they swapped).
  std::map<std::string, std::array<size_t, 3>> per;  // label -> right, wrong, missed
  for (const auto& m : original.markers) {
    if (!m.labelled || !ref.count(m.name)) continue;
    for (size_t f = 0; f < original.frames; ++f) {
      if (!finite(m.p[f])) continue;
      std::string got;
      for (const auto& o2 : r.take.markers)
        if (o2.labelled && ref.count(o2.name) && o2.p[f] == m.p[f]) got = o2.name;
      auto& c = per[m.name];
      ++c[got == m.name ? 0 : got.empty() ? 2 : 1];
    }
  }
  size_t right = 0, n = 0;
  for (const auto& [l, c] : per) right += c[0], n += c[0] + c[1] + c[2];
  std::printf("against the stripped labels: %.3f %% of %zu observations labelled correctly\n", n ? 100.0 * right / n : 0.0, n);
  for (const auto& [l, c] : per)
    std::printf("  %-16s %8.3f %%  (%zu wrong, %zu left unlabelled)\n", l.c_str(), 100.0 * c[0] / std::max<size_t>(1, c[0] + c[1] + c[2]), c[1], c[2]);
  return 0;
}

// Scores the labels against the simulator's ground truth beside the input.
void score(const Take& in, const Take& out, const Truth& truth) {
  std::array<size_t, kFingers> right{}, total{};
  size_t ghosts_labelled = 0;
  std::map<std::pair<int, int>, size_t> confusion;
  for (size_t f = 0; f < in.frames; ++f)
    for (const auto& m : in.markers) {
      if (m.labelled || !finite(m.p[f])) continue;
      const auto t = truth.labels.find(m.name);
      if (t == truth.labels.end()) continue;
      const auto tj = joint_from_label(t->second);
      int got = -1;
      for (int j = 0; j < kJoints; ++j)
        if (out.markers[j].p[f] == m.p[f]) got = j;
      if (!tj) {
        ghosts_labelled += got >= 0;
        continue;
      }
      total[joint_finger(*tj)]++;
      right[joint_finger(*tj)] += got == *tj;
      if (got != *tj) confusion[{*tj, got}]++;
    }
  size_t r = 0, n = 0;
  for (int f = 0; f < kFingers; ++f) r += right[f], n += total[f];
  std::printf("against the ground truth: %.3f %% of %zu marker observations labelled correctly\n", n ? 100.0 * r / n : 0.0, n);
  for (int f = 0; f < kFingers; ++f)
    std::printf("  %-7s %.3f %%\n", std::string(finger_name(f)).c_str(), total[f] ? 100.0 * right[f] / total[f] : 0.0);
  std::printf("  ghost markers given a joint label: %zu observations\n", ghosts_labelled);
  std::vector<std::pair<size_t, std::pair<int, int>>> worst;
  for (const auto& [k, n] : confusion) worst.push_back({n, k});
  std::sort(worst.rbegin(), worst.rend());
  for (size_t i = 0; i < std::min<size_t>(worst.size(), 4); ++i)
    std::printf("  %s taken for %s: %zu observations\n", joint_name(worst[i].second.first).c_str(),
                worst[i].second.second < 0 ? "nothing (left unlabelled)" : joint_name(worst[i].second.second).c_str(), worst[i].first);
}
}  // namespace

void add_label(CLI::App& app, Runner& run) {
  auto a = std::make_shared<LabelArgs>();
  auto* c = app.add_subcommand("label", "Label a take whose 20 hand markers arrive unlabelled: the kinematic hand model is "
                                        "fitted frame by frame (nearest neighbours plus motion prediction, seeded from "
                                        "recognised key poses). Writes the labelled take and <stem>.flags.csv with the frames "
                                        "it could not resolve; scores itself when ground truth lies beside the input.");
  c->add_option("input", a->in, "take with an unlabelled marker cloud and the hand's rigid body")->required();
  c->add_option("-o,--output", a->out, "labelled take (.c3d or .csv); with --check, the disputed observations (.csv)");
  c->add_option("--side", a->side, "left or right")->check(CLI::IsMember({"left", "right"}));
  c->add_option("--rigid-body", a->body, "name of the hand's rigid body");
  c->add_option("--reference", a->reference, "any marker layout: a labelled take whose labels are followed (from one of its frames) "
                                             "instead of the train20 hand model");
  c->add_option("--reference-frame", a->reference_frame, "frame of the reference to take the labels from (default: the one with the most labelled markers)");
  c->add_option("--reference-seconds", a->reference_seconds, "seconds of the reference used (the reference frame and the distances between markers)");
  c->add_option("--swap-within", a->swap_within_mm, "a check against a capture system's swaps: the input's unlabelled trajectories (with --strip-labels "
                                                   "the stripped ones) exchange their markers where two pass closer than this (mm); "
                                                   "the score is by position, against the take as recorded")
      ->check(CLI::Range(0.0, 100.0));
  c->add_flag("--strip-labels", a->strip, "treat the input's labels as unknown (Motive-style unlabelled tracks), label it by reference "
                                          "(itself, unless --reference) and score the result against the labels it had");
  c->add_flag("--check", a->check, "check the input's own labels, as train does: where a label's trajectory jumps onto another marker (a "
                                    "swap), label the take afresh from positions (a train20 take by the hand model, on --side; any other layout by reference) "
                                    "and list the frames where the two disagree; writes nothing but -o's list (.csv)");
  c->add_option("--against", a->against, "with --check: the take the input was made from (the recording or take before perturb; its "
                                         "ghosts are unlabelled and do not count); says how many of the frames where a label holds another point "
                                         "than there the check disputed, and how many it disputed needlessly");
  c->callback([a, &run]() {
    run = [a]() {
      if (!a->against.empty() && !a->check) throw std::invalid_argument("label --against scores label --check: give --check too");
      if (a->check) {
        if (a->strip || !a->reference.empty() || a->swap_within_mm > 0)
          throw std::invalid_argument("label --check checks the input's own labels: not with --strip-labels, --reference or --swap-within");
        return check_labels(*a);
      }
      if (a->out.empty()) throw std::invalid_argument("label: -o/--output is required (the labelled take)");
      if (a->strip || !a->reference.empty()) return label_with_reference(*a);
      ReadOptions ro;
      ro.rigid_body_name = a->body;
      const Take recorded = read_take_shown("label", a->in, ro);
      // A check of the labeller against a capture system's swaps: the cloud's trajectories
      // exchange their markers where two pass close; the score below is by position, so it
      // holds the labels against the take as recorded.
      std::optional<Take> swapped;
      if (a->swap_within_mm > 0) {
        swapped.emplace(recorded);
        const auto ev = sim::swap_at_close_approaches(*swapped, unlabelled_tracks(recorded), a->swap_within_mm / 1000);
        std::printf("the cloud's trajectories swapped where two markers passed within %.1f mm: %zu swaps\n", a->swap_within_mm, ev.size());
      }
      const Take& in = swapped ? *swapped : recorded;
      train::LabelOptions o;
      o.body = a->body;
      o.side = parse_side(a->side);
      Progress shown("label", in.frames);
      o.on_frame = [&](size_t f) { shown.step("fitting the hand model", f); };
      const auto r = train::label_take(in, o);
      shown.finish();
      write_take(a->out, r.take);
      const std::string flags = a->out.substr(0, a->out.rfind('.')) + ".flags.csv";
      std::ofstream fl(flags);
      fl << "frame,time_s,flag\n";
      for (size_t f : r.unresolved) fl << f << ',' << in.start_time + f / in.rate << ",unresolved\n";
      size_t labelled = 0;
      for (const auto& [t, l] : r.track_label) labelled += !l.empty();
      std::printf("labelled %zu of %zu tracks; hand model %.0f cm; %zu (re)seeds; %zu frames flagged unresolved (%s)\n", labelled,
                  r.track_label.size(), r.hand_length * 100, r.seeds, r.unresolved.size(), flags.c_str());
      std::printf("wrote %s\n", a->out.c_str());
      if (const auto truth = truth_for_scoring(a->in)) score(recorded, r.take, *truth);
      return 0;
    };
  });
}

}  // namespace ft::cli
