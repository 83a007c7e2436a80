// The simulator's capture artefacts, ghosts (reflections near a marker) and occlusion bursts:
// one model for synth's captures (markers.cpp) and for what perturb adds to recorded takes
// (perturb.cpp).
#pragma once
#include <algorithm>
#include <cstddef>
#include <utility>

#include "fingertrack/core/geometry.h"

namespace ft::sim::artefact_model {

/// Median (s) and log-sd of a ghost's life; the longest it lives (s).
inline constexpr double kMedianLife = 0.06, kLifeSigma = 0.9, kMaxLife = 2.0;

/// A ghost's offset from its marker (a random direction, 5-40 mm) and its life in frames at
/// `rate` (lognormal, 1 frame to kMaxLife), drawn in this order from the caller's distributions
/// (uniform on [0, 1), standard normal, and lognormal(log kMedianLife, kLifeSigma)), so that a
/// take made before the model was shared is made again the same.
template <class Rng, class Uniform, class Normal, class Life>
std::pair<Vec3, size_t> draw(Rng& rng, Uniform& u, Normal& n01, Life& life, double rate) {
  const Vec3 dir = Vec3(n01(rng), n01(rng), n01(rng)).normalized();
  const double dist = 0.005 + 0.035 * u(rng);
  const size_t len = std::clamp<size_t>(static_cast<size_t>(life(rng) * rate), 1, static_cast<size_t>(std::max(1.0, kMaxLife * rate)));
  return {dir * dist, len};
}

/// Log-sd of an occlusion burst's length (its median is the caller's option).
inline constexpr double kBurstSigma = 0.8;

/// An occlusion burst's length in frames at `rate`, from the caller's
/// lognormal(log median, kBurstSigma): 1 frame to a second.
template <class Rng, class Burst>
size_t burst_frames(Rng& rng, Burst& burst, double rate) {
  return std::clamp<size_t>(static_cast<size_t>(burst(rng) * rate), 1, static_cast<size_t>(std::max(1.0, rate)));
}

}  // namespace ft::sim::artefact_model
