// Time along a live stream, as the frames' own timestamps tell it.
#pragma once
#include <cmath>

namespace ft {

/// Longest step between two frames (s) still taken as the stream running on; a longer one, a
/// step back or a non-finite time is a jump (a replay looping, a pause, a server restarted).
inline constexpr double kMaxStreamStep = 0.5;

/// The stream time from a frame at `last` to one at `now` (s): now - last when the stream ran
/// on, 0 for a jump.
inline double stream_step(double last, double now) noexcept {
  const double dt = now - last;
  return std::isfinite(dt) && dt > 0 && dt < kMaxStreamStep ? dt : 0.0;
}

}  // namespace ft
