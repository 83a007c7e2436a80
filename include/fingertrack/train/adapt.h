// Fine-tuning a model bundle to one person's hand: the hand (fitted from a tips-only take by
// sim::fit_hand, or given) is simulated through the motion and grasp library, and the base
// model's pose and joint-centre networks are trained on from their weights on those takes.
// The labeller is the base model's, unchanged: it was trained on the whole population and
// checked on the real capture, and a person's proportions barely move which tip is which.
#pragma once
#include <functional>
#include <string>
#include <vector>

#include "fingertrack/io/bundle.h"
#include "fingertrack/sim/hand_fit.h"
#include "fingertrack/train/sweep.h"

namespace ft::train {

struct AdaptOptions {
  int hands = 6;              ///< simulated hands: the fitted one and hands drawn around it (its uncertainty)
  int takes_per_hand = 12;
  double seconds = 60;        ///< per simulated take
  /// Frame rate of the simulated takes (Hz): frames 1/60 s apart differ, at 240 Hz most of them
  /// repeat their neighbours; the motion's variety is what a model of one hand must not overfit.
  double rate = 60;
  double grasp_share = 0.2;   ///< share of the simulated poses that are grasps
  double budget_s = 150;      ///< training time, pose and centres networks together (s)
  double lr = 3e-4;           ///< fine-tuning learning rate (the base was trained at 1e-3)
  int threads = 1;
  uint64_t seed = 1;
  bool verbose = true;
};

struct AdaptResult {
  BundleResult trained;        ///< the bundle and its report on held-out simulated frames
  std::vector<sim::HandParams> hands;  ///< what was simulated (the first is the fit itself)
  double simulate_s = 0, train_s = 0;
};

/// Hands drawn around a fit: each parameter from the fit's mean and standard deviation (the
/// population's where the take did not constrain it), its spread times `spread`; the first is
/// the fit's mean.
std::vector<sim::HandParams> hands_around(const sim::HandFit& fit, int n, uint64_t seed, double spread = 1.0);

/// Simulates the hands (train20, with joint centres) and fine-tunes base on them.
AdaptResult adapt_bundle(const ModelBundle& base, const std::vector<sim::HandParams>& hands, const AdaptOptions& opt);

}  // namespace ft::train
