// The PNG renderer (src/render) on the simulator's key poses.
#include <gtest/gtest.h>

#include "fingertrack/render/render.h"
#include "fingertrack/sim/hand_model.h"
#include "fingertrack/sim/poses.h"
#include "test_util.h"

using namespace ft;
using namespace ft::sim;

TEST(Render, DrawsPosesAndHistogramsToPng) {
  const auto dir = ft::test::temp_dir();
  const auto h = nominal_hand(0.19);
  const auto lib = key_poses(h);
  render::hand_grid_png(dir + "/p.png", {{"flat", h, lib[0].q, true}, {"fist", h, lib[3].q, true}}, 2, 200);
  render::histograms_png(dir + "/h.png", {{"x", {1, 2, 3, 40}, 0, 90}}, 1);
  for (const char* f : {"/p.png", "/h.png"}) {
    const auto b = ft::test::read_bytes(dir + f);
    ASSERT_GT(b.size(), 1000u);
    EXPECT_EQ(std::string(b.begin() + 1, b.begin() + 4), "PNG");
  }
}
