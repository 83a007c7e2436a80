#include <chrono>
#include <cstdio>
#include <iostream>

#include "commands.h"
#include "progress.h"
#include "fingertrack/io/formats.h"
#include "fingertrack/sim/bvh_export.h"
#include "fingertrack/sim/capture.h"

namespace ft::cli {

namespace {
struct SynthArgs {
  std::vector<double> centre, volume;
  std::string layout = "train20", side, out, pose;
  double seconds = 60, rate = 240, hand_length = 0, noise_mm = 0.2, occlusion = 0.2, ghosts = 0.3;
  double mount_mm = 0, mount_deg = 0, slide = 1.0, grasps = -1, marker_mm = 4;
  uint64_t seed = 1, hand_seed = 0;
  bool unlabelled = false, pass_through = false, protocol = false;
};
}  // namespace

void add_synth(CLI::App& app, Runner& run) {
  auto a = std::make_shared<SynthArgs>();
  auto* c = app.add_subcommand("synth",
                               "Simulate a capture: a random hand of the population moving through key poses and random "
                               "poses, seen by a mocap system (noise, occlusions, ghosts). Writes the take (.c3d or .csv; "
                               ".bvh writes the skeleton animation) and its ground truth beside it "
                               "(<file>.truth.json, <file>.truth.c3d, e.g. take.c3d.truth.json, bound to this take by a fingerprint).");
  c->add_option("--layout", a->layout, "train20 (all 20 markers, labelled) or live5 (five fingertips, unlabelled cloud)")
      ->check(CLI::IsMember({"train20", "live5"}));
  c->add_option("--seconds", a->seconds, "length of the take (s)")->check(CLI::PositiveNumber);
  c->add_option("--rate", a->rate, "frame rate (Hz)")->check(CLI::Range(1.0, 10000.0));
  c->add_option("--seed", a->seed, "random seed; the same seed gives the same take");
  c->add_option("--hand-seed", a->hand_seed, "draw the hand from this seed instead (the same person in takes of other motions; names the person in the take)");
  c->add_option("--hand-length", a->hand_length, "hand length, wrist crease to middle fingertip, in metres (0.14-0.23); default: drawn from the population")
      ->check(CLI::Range(0.10, 0.30));
  c->add_option("--side", a->side, "left or right; default: drawn at random")->check(CLI::IsMember({"left", "right"}));
  c->add_option("--noise", a->noise_mm, "marker noise sd (mm)")->check(CLI::NonNegativeNumber);
  c->add_option("--occlusion", a->occlusion, "occlusion bursts per marker per second, before the flexion and contact factors")
      ->check(CLI::NonNegativeNumber);
  c->add_option("--ghosts", a->ghosts, "ghost markers per second")->check(CLI::NonNegativeNumber);
  c->add_option("--slide", a->slide, "scale of skin sliding (0 = markers fixed to the bones)")->check(CLI::NonNegativeNumber);
  add_marker_diameter(c, "--marker-diameter", a->marker_mm,
                 "diameter of the markers (mm): the SPEC's lab uses 4 mm; the real Qualisys capture of ../shared/fixtures 12 mm on a glove");
  c->add_option("--mount-offset", a->mount_mm, "sd of the rigid body's placement error (mm)")->check(CLI::NonNegativeNumber);
  c->add_option("--mount-rotation", a->mount_deg, "sd of the rigid body's rotation error (degrees)")->check(CLI::NonNegativeNumber);
  c->add_option("--centre", a->centre, "centre of the volume the hand moves in: X,Y,Z (m, y up; default 0,1.1,0)")->expected(3)->delimiter(',');
  c->add_option("--volume", a->volume, "half size of that volume: X,Y,Z (m; default 0.5,0.3,0.5)")->expected(3)->delimiter(',');
  c->add_option("--pose", a->pose, "hold this key pose throughout (e.g. flat: a calibration take for 'fingertrack calibrate')");
  c->add_flag("--protocol", a->protocol,
              "begin with the recording protocol that 'adapt' asks for (docs/adapt.md, about 27 s: flat, spread, fist, the knuckles "
              "bent with the fingers straight, each finger alone, the four pinches), then the usual motion")
      ->excludes(c->get_option("--pose"));
  c->add_option("--grasps", a->grasps, "share of the poses that are grasps of objects: cylinders, spheres, handles, tools, pinches, tripods, lateral pinches (1: grasps only, the hard cases)")
      ->check(CLI::Range(0.0, 1.0));
  c->add_flag("--fingertips-pass-through", a->pass_through,
              "let fingertips pass through each other as the generator did before 2026-12-22's fourth session (to make again the takes of "
              "the simulated figures dated before then; a real hand cannot)");
  c->add_flag("--unlabelled", a->unlabelled, "deliver train20 as an unlabelled marker cloud too (input for 'label')");
  c->add_option("-o,--output", a->out, "output take: .c3d, .csv (Motive 1.23) or .bvh")->required();
  c->callback([a, &run]() {
    run = [a]() {
      sim::SynthOptions o;
      o.motion.seconds = a->seconds;
      o.motion.rate = a->rate;
      o.motion.seed = a->seed;
      o.hand_seed = a->hand_seed;
      o.motion.hold_pose = a->pose;
      o.motion.protocol = a->protocol;
      o.motion.fingertip_contact = !a->pass_through;
      if (a->grasps >= 0) o.motion.grasp_share = a->grasps;
      if (!a->centre.empty()) o.motion.volume_centre = Vec3(a->centre[0], a->centre[1], a->centre[2]);
      if (!a->volume.empty()) o.motion.volume_half_size = Vec3(a->volume[0], a->volume[1], a->volume[2]);
      o.population.fixed_length = a->hand_length;
      if (!a->side.empty()) o.population.side = parse_side(a->side);
      o.population.mount_offset = a->mount_mm / 1000;
      o.population.mount_rotation = a->mount_deg * M_PI / 180;
      o.population.marker_diameter = a->marker_mm / 1000;
      o.capture.layout = parse_layout(a->layout);
      o.capture.unlabelled = a->unlabelled;
      o.capture.noise = a->noise_mm / 1000;
      o.capture.occlusion = a->occlusion;
      o.capture.ghosts = a->ghosts;
      o.capture.slide = a->slide;
      Progress shown("synth", static_cast<size_t>(std::llround(a->seconds * a->rate)));
      o.progress = [&shown](const char* stage, size_t done, size_t) { shown.step(stage, done); };
      const auto t0 = std::chrono::steady_clock::now();
      const auto s = sim::synthesize(o);
      shown.finish();
      const auto t1 = std::chrono::steady_clock::now();
      const std::string& out = a->out;
      const bool bvh = file_extension(out) == "bvh";
      if (bvh) write_bvh(out, sim::hand_to_bvh(s.hand, s.motion));
      else write_take(out, s.capture.take);
      write_truth(out, s.capture.truth);
      const auto t2 = std::chrono::steady_clock::now();
      size_t unl = 0;
      for (const auto& m : s.capture.take.markers) unl += !m.labelled;
      std::printf("wrote %s: %zu frames at %g Hz, layout %s, %s hand %.1f cm (%s), %zu marker tracks (%zu unlabelled)\n",
                  out.c_str(), s.capture.take.frames, a->rate, a->layout.c_str(), std::string(side_name(s.hand.side)).c_str(),
                  s.hand.hand_length * 100, s.hand.group.c_str(), s.capture.take.markers.size(), unl);
      std::printf("ground truth: %s, %s\n", truth_json_path(out).c_str(), truth_c3d_path(out).c_str());
      std::printf("simulated in %.3f s, written in %.3f s\n", std::chrono::duration<double>(t1 - t0).count(),
                  std::chrono::duration<double>(t2 - t1).count());
      return 0;
    };
  });
}

}  // namespace ft::cli
