// The simulator against a real hand (docs/hand-model.md, "fingertips that meet"): per frame the two closest fingertip markers of a simulated take's ground truth, as a
// share of frames in distance bins. A real hand cannot bring two 4-mm nail markers closer than 4 mm.
// Built beside the benchmarks: build/release/bench/tip_distances TAKE.c3d... (each with its
// TAKE.c3d.truth.c3d beside it, as synth writes it).
#include <algorithm>
#include <array>
#include <cstdio>
#include <string>

#include "fingertrack/core/topology.h"
#include "fingertrack/io/formats.h"

int main(int argc, char** argv) {
  using namespace ft;
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s TAKE.c3d... (simulated takes with TAKE.c3d.truth.c3d beside them)\n", argv[0]);
    return 2;
  }
  constexpr std::array<double, 5> kEdges{4, 6, 8, 10, 15};  // mm
  std::array<long, kEdges.size()> bins{};
  long frames = 0;
  for (int a = 1; a < argc; ++a) {
    const std::string path = std::string(argv[a]) + ".truth.c3d";
    const Take t = read_c3d(path);
    std::array<const MarkerTrack*, kFingers> tip{};
    for (int f = 0; f < kFingers; ++f) {
      const auto m = t.find_marker("TM_" + joint_name(joint_index(f, kTipLevel)));
      if (!m) {
        std::fprintf(stderr, "%s: no point TM_%s (not a simulated take's truth)\n", path.c_str(), joint_name(joint_index(f, kTipLevel)).c_str());
        return 2;
      }
      tip[f] = &t.markers[*m];
    }
    for (size_t fr = 0; fr < t.frames; ++fr) {
      double closest = 1e9;
      for (int i = 0; i < kFingers; ++i)
        for (int j = i + 1; j < kFingers; ++j) closest = std::min(closest, ((*tip[i]).p[fr] - (*tip[j]).p[fr]).norm() * 1e3);
      ++frames;
      for (size_t b = 0; b < kEdges.size(); ++b)
        if (closest < kEdges[b]) {
          ++bins[b];
          break;
        }
    }
  }
  std::printf("%ld frames; the closest two tip markers:", frames);
  for (size_t b = 0; b < kEdges.size(); ++b)
    std::printf(" %s%.0f mm %.3f %%", b == 0 ? "< " : (std::to_string(static_cast<int>(kEdges[b - 1])) + "-").c_str(), kEdges[b], 100.0 * bins[b] / frames);
  std::printf("\n");
}
