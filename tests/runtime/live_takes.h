// Simulated live5 takes for the runtime's tests (test_tracker.cpp, test_solve.cpp).
#pragma once
#include <cstdint>

#include "fingertrack/sim/capture.h"

namespace ft::test {

/// A simulated live5 take of one hand of the population: occlusion bursts and ghosts per
/// second as given (0.2 and 0.3 are the simulator's defaults), grasp_share of its targets grasps.
inline sim::Synth live_take(uint64_t seed, double seconds, Side side = Side::Right, double occlusion = 0.2, double ghosts = 0.3,
                            double rate = 240, double grasp_share = 0) {
  sim::SynthOptions o;
  o.motion.seconds = seconds;
  o.motion.rate = rate;
  o.motion.seed = seed;
  o.motion.grasp_share = grasp_share;
  o.population.side = side;
  o.capture.layout = Layout::Live5;
  o.capture.occlusion = occlusion;
  o.capture.ghosts = ghosts;
  return sim::synthesize(o);
}

}  // namespace ft::test
