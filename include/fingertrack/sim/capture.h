// Motion-capture simulation: skin markers, noise, occlusion bursts, ghosts, skin
// sliding, a rigid body solved from its own noisy markers, unlabelled clouds.
#pragma once
#include <cstdint>
#include <string>

#include "fingertrack/sim/hand_model.h"
#include "fingertrack/sim/motion.h"
#include "fingertrack/io/truth.h"

namespace ft::sim {

struct CaptureOptions {
  Layout layout = Layout::Train20;
  bool unlabelled = false;       ///< train20 delivered as an unlabelled cloud (live5 always is)
  double noise = 0.0002;         ///< marker position noise sd (m), white and slow parts together
  double noise_white_share = 0.15;  ///< share of that sd that is white (frame to frame); the rest drifts
  double noise_tau = 0.3;        ///< correlation time of the drifting part (s)
  double occlusion = 0.2;        ///< occlusion bursts per marker per second (before flexion/contact factors)
  double occlusion_median = 0.04;  ///< median burst length (s)
  double ghosts = 0.3;           ///< ghost markers per second
  double slide = 1.0;            ///< scale of skin sliding (1 = model default)
  double body_occlusion = 0.5;   ///< rigid-body marker occlusion relative to hand markers
  uint64_t seed = 1;
  int first_id = 100;            ///< first unlabelled ID, as Motive counts
};

struct Capture {
  Take take;
  Truth truth;
};

/// Simulates what a mocap system records of a hand performing a motion.
Capture simulate_capture(const HandParams& h, const Motion& m, const CaptureOptions& opt, const SimProgress& progress = {});

struct SynthOptions {
  MotionOptions motion;
  CaptureOptions capture;
  PopulationOptions population;
  uint64_t hand_seed = 0;  ///< > 0: the hand from this seed (the same person in takes of other motions)
  SimProgress progress;    ///< optional: where the simulation is
};
struct Synth {
  HandParams hand;
  Motion motion;
  Capture capture;
};
/// Draws a hand, generates a motion and simulates its capture, all from one seed (the hand
/// from hand_seed when given; the take then names its person "sim-hand-<hand_seed>").
Synth synthesize(const SynthOptions& opt);

}  // namespace ft::sim
