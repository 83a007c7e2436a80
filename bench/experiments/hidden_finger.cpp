// A fingertip hidden longer than the hold (docs/real-hands.md, "A finger hidden past the hold"):
// a simulated 8-s live5 take (seed 7, right hand, no other occlusion or ghosts) with the pinky
// hidden for 2.5 s from 2 s on, through the default model; what the tracker says meanwhile.
// Built beside the benchmarks; run from the repository root: build/release/bench/hidden_finger
#include <cmath>
#include <cstdio>
#include <vector>

#include "fingertrack/core/topology.h"
#include "fingertrack/io/bundle.h"
#include "fingertrack/runtime/tracker.h"
#include "live_takes.h"

int main() {
  using namespace ft;
  const auto s = test::live_take(7, 8, Side::Right, 0, 0);  // the tests' simulated takes
  const auto& t = s.capture.take;
  const auto& truth = s.capture.truth.points;
  const auto& pinky = truth.markers[*truth.find_marker("TM_Pinky_Tip")];
  const auto& index_pip = truth.markers[*truth.find_marker("TM_Index_PIP")];
  Tracker tr(TrackerModel::load(read_bundle("models/default")), TrackerConfig{});
  std::vector<float> buf;
  const size_t from = 480, hidden = 600;  // 2 s and 2.5 s at 240 Hz
  size_t uninitialised = 0, occluded = 0, solved = 0;
  double pip_m = 0;
  for (size_t f = 0; f < t.frames; ++f) {
    const bool hide = f >= from && f < from + hidden;
    buf.clear();
    for (const auto& m : t.markers) {
      if (m.labelled || !std::isfinite(m.p[f].x())) continue;
      if (hide && (m.p[f] - pinky.p[f]).norm() < 0.005) continue;
      buf.insert(buf.end(), {float(m.p[f].x()), float(m.p[f].y()), float(m.p[f].z())});
    }
    const FrameInput in{f / t.rate, true, t.rigid_bodies[0].world_T_body[f], buf.data(), static_cast<int>(buf.size() / 3)};
    FrameOutput out;
    tr.process(in, out);
    if (!hide) continue;
    occluded += (out.finger_flags[4] & kFlagTipOccluded) != 0;
    if (out.flags & kFlagNotInitialised) {
      ++uninitialised;
      continue;
    }
    pip_m += (out.joints[joint_index(1, 1)].cast<double>() - index_pip.p[f]).norm();
    ++solved;
  }
  std::printf("pinky hidden %zu frames: %zu not initialised, %zu with the pinky flagged tip_occluded; index PIP %.1f mm from the truth over the %zu solved\n",
              hidden, uninitialised, occluded, solved ? 1e3 * pip_m / solved : 0.0, solved);
}
