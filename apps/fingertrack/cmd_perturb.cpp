#include <cstdio>
#include <filesystem>

#include "commands.h"
#include "progress.h"
#include "fingertrack/io/formats.h"
#include "fingertrack/core/topology.h"
#include "fingertrack/sim/perturb.h"

namespace ft::cli {

namespace {
struct PerturbArgs {
  std::string in, out, body = "Hand";
  std::vector<std::string> near, body_markers;
  double ghosts = 0.3, occlusion = 0, occlusion_median = 0.04, merge_within_mm = 0, swap_within_mm = 0, swap_hidden_ms = 0, swap_stagger_ms = 0, takeover = 0;
  uint64_t seed = 1;
};
}  // namespace

void add_perturb(CLI::App& app, Runner& run) {
  auto a = std::make_shared<PerturbArgs>();
  auto* c = app.add_subcommand("perturb",
                               "Add ghosts and occlusions to a recorded take, as synth makes them, merges and trajectory (label) swaps where "
                               "markers pass close: a real capture under a worse lab's conditions, to check the tracker on real motion "
                               "(solve OUT --strip-labels scores it) and the label check (label OUT --check). "
                               "Writes a new take (.c3d or .csv); the input is read only.");
  c->add_option("take", a->in, "the take (.c3d, .csv, .tsv)")->required()->check(CLI::ExistingFile);
  c->add_option("-o,--output", a->out, "the perturbed take (.c3d or .csv), not the input")->required();
  c->add_option("--ghosts", a->ghosts, "ghost markers per second, near the markers perturbed (synth's default, 0.3; 3 for ten times that)")
      ->check(CLI::Range(0.0, 1000.0));
  c->add_option("--occlusion", a->occlusion, "occlusion bursts per marker per second of the markers perturbed (default 0: the take's own; synth's is 0.2)")
      ->check(CLI::Range(0.0, 100.0));
  c->add_option("--occlusion-median", a->occlusion_median, "median occlusion burst (s)")->check(CLI::Range(0.001, 1.0));
  c->add_option("--merge-within", a->merge_within_mm, "where two of the markers perturbed pass closer than this (mm), the cameras see one: "
                                                     "their midpoint, an unlabelled track of its own, both markers unseen (default 0: never)")
      ->check(CLI::Range(0.0, 100.0));
  c->add_option("--swap-within", a->swap_within_mm, "where two of the markers perturbed pass closer than this (mm), their trajectories exchange "
                                                   "from there on, labels included: a capture system's or a labelling's swap (default 0: never)")
      ->check(CLI::Range(0.0, 100.0));
  c->add_option("--swap-hidden", a->swap_hidden_ms, "with --swap-within: both markers unseen for this long (ms) around each swap, so that "
                                                   "they come back the other way round (default 0)")
      ->check(CLI::Range(0.0, 1000.0));
  c->add_option("--swap-stagger", a->swap_stagger_ms, "with --swap-hidden: the second marker of each swap unseen this much longer (ms), so "
                                                     "that the first comes back, with the other's label, while it is still hidden (default 0)")
      ->check(CLI::Range(0.0, 1000.0));
  c->add_option("--takeover", a->takeover, "share of the ghosts of labelled markers that take their marker's label while seen, the marker going "
                                          "on unlabelled meanwhile: an auto-labeller's takeover (default 0)")
      ->check(CLI::Range(0.0, 1.0));
  c->add_option("--near", a->near, "markers to perturb, by name, or 'joints' for every marker named as a hand joint (<Finger>_<Joint>); "
                                   "default: those named as fingertips (<Finger>_Tip, little_tip)");
  c->add_option("--seed", a->seed, "random seed; the same seed gives the same perturbation");
  c->add_option("--body", a->body, "rigid body name");
  c->add_option("--body-markers", a->body_markers, "markers to solve the rigid body from when the file stores none (default: hand_*)");
  run = [a]() {
    namespace fs = std::filesystem;
    std::error_code ec;
    if (fs::exists(a->out) && fs::equivalent(a->in, a->out, ec))
      throw std::invalid_argument(a->out + ": is the input take; perturb writes a new one and never alters what was recorded");
    ReadOptions ro;
    ro.rigid_body_name = a->body;
    ro.rigid_body_markers = a->body_markers;
    const Take in = read_take_shown("perturb", a->in, ro);
    std::vector<size_t> near;
    if (a->near.empty()) {
      near = sim::fingertip_markers(in);
      if (near.empty()) throw std::invalid_argument(a->in + ": no marker is named as a fingertip (<Finger>_Tip); name the markers to perturb with --near");
    } else if (a->near.size() == 1 && a->near[0] == "joints") {
      for (size_t i = 0; i < in.markers.size(); ++i)
        if (joint_from_label(in.markers[i].name)) near.push_back(i);
      if (near.empty()) throw std::invalid_argument(a->in + ": --near joints: no marker is named as a hand joint (<Finger>_<Joint>)");
    } else {
      for (const auto& name : a->near) {
        const auto i = in.find_marker(name);
        if (!i) throw std::invalid_argument(a->in + ": --near " + name + ": no marker of that name");
        near.push_back(*i);
      }
    }
    sim::PerturbOptions o;
    o.ghosts = a->ghosts;
    o.occlusion = a->occlusion;
    o.occlusion_median = a->occlusion_median;
    o.merge_within = a->merge_within_mm / 1000;
    o.swap_within = a->swap_within_mm / 1000;
    o.swap_hidden = a->swap_hidden_ms / 1000;
    o.swap_stagger = a->swap_stagger_ms / 1000;
    o.takeover = a->takeover;
    o.seed = a->seed;
    const auto r = sim::perturb_take(in, near, o);
    write_take(a->out, r.take);
    const double secs = in.frames / in.rate;
    std::printf("perturbed %zu markers of %s (%zu frames, %.1f s):\n", near.size(), a->in.c_str(), in.frames, secs);
    std::printf("  added %zu ghosts (%.2f per second, seen %zu frames in all), as unlabelled tracks\n", r.ghosts, secs > 0 ? r.ghosts / secs : 0.0,
                r.ghost_frames);
    std::printf("  hid %zu frames of them in %zu occlusion bursts\n", r.hidden_frames, r.bursts);
    if (a->merge_within_mm > 0)
      std::printf("  saw two as one in %zu stretches (%zu frames) where they passed within %.1f mm\n", r.merges, r.merged_frames, a->merge_within_mm);
    if (a->takeover > 0) std::printf("  %zu ghosts took their marker's label while seen\n", r.takeovers);
    if (a->swap_within_mm > 0)
      std::printf("  exchanged two trajectories %zu times where their markers passed within %.1f mm\n", r.swaps.size(), a->swap_within_mm);
    std::printf("wrote %s\n", a->out.c_str());
    return 0;
  };
}

}  // namespace ft::cli
