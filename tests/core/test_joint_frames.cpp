// Bone rotations from joint positions: the axes on a known hand, both sides, and invariance
// under a rigid motion of the whole hand.
#include <gtest/gtest.h>

#include <cmath>

#include "fingertrack/core/joint_frames.h"
#include "fingertrack/core/topology.h"

namespace ft {
namespace {

using V = Eigen::Vector3f;

// A flat right hand, palm down in a world with x forward, y left, z up: fingers along +x, the
// thumb on the left (+y), the little finger on the right; the index finger's PIP flexed 90°.
std::array<V, 20> flat_right_hand() {
  std::array<V, 20> p;
  const float side[5] = {0.04f, 0.025f, 0.005f, -0.015f, -0.035f};
  for (int f = 0; f < 5; ++f)
    for (int k = 0; k < 4; ++k) p[joint_index(f, k)] = V(f == 0 ? 0.02f * k : 0.08f + 0.03f * k, side[f] + (f == 0 ? 0.01f * k : 0.f), 0);
  // Index PIP flexed: the middle and distal phalanges point down (palmar).
  const V pip = p[joint_index(1, 1)];
  p[joint_index(1, 2)] = pip + V(0, 0, -0.025f);
  p[joint_index(1, 3)] = pip + V(0, 0, -0.045f);
  return p;
}

void expect_axis(const Eigen::Quaternionf& q, int axis, const V& want, const char* what) {
  const V got = q.toRotationMatrix().col(axis);
  EXPECT_NEAR((got - want).norm(), 0.f, 1e-4f) << what << ": axis " << axis << " is " << got.transpose() << ", want " << want.transpose();
}

TEST(BoneRotations, AxesAlongTheBoneDorsalAndUlnar) {
  const auto r = bone_rotations(flat_right_hand(), Side::Right);
  expect_axis(r[joint_index(2, 0)], 0, V(1, 0, 0), "Middle_MCP x along the bone");
  expect_axis(r[joint_index(2, 0)], 1, V(0, 0, 1), "Middle_MCP y dorsal");
  expect_axis(r[joint_index(2, 0)], 2, V(0, -1, 0), "Middle_MCP z to the little finger");
  expect_axis(r[joint_index(1, 1)], 0, V(0, 0, -1), "Index_PIP flexed: x palmar");
  expect_axis(r[joint_index(1, 1)], 1, V(1, 0, 0), "Index_PIP flexed: y forward");
  expect_axis(r[joint_index(1, 1)], 2, V(0, -1, 0), "Index_PIP: flexion about the same axis");
  // The tip has its last bone's rotation.
  EXPECT_NEAR(r[joint_index(1, 3)].angularDistance(r[joint_index(1, 2)]), 0.f, 1e-5f);
}

TEST(BoneRotations, LeftHandIsTheMirrorWithYStillDorsal) {
  auto p = flat_right_hand();
  for (auto& x : p) x.y() = -x.y();  // mirrored: a left hand, palm down
  const auto r = bone_rotations(p, Side::Left);
  expect_axis(r[joint_index(2, 0)], 0, V(1, 0, 0), "left Middle_MCP x");
  expect_axis(r[joint_index(2, 0)], 1, V(0, 0, 1), "left Middle_MCP y dorsal");
  expect_axis(r[joint_index(1, 1)], 0, V(0, 0, -1), "left Index_PIP x palmar");
}

TEST(BoneRotations, MoveWithTheHand) {
  const auto p = flat_right_hand();
  const Eigen::Quaternionf q(Eigen::AngleAxisf(1.1f, V(0.3f, -0.5f, 0.8f).normalized()));
  std::array<V, 20> moved;
  for (int j = 0; j < 20; ++j) moved[j] = q * p[j] + V(0.4f, 1.2f, -0.3f);
  const auto a = bone_rotations(p, Side::Right), b = bone_rotations(moved, Side::Right);
  for (int j = 0; j < 20; ++j) EXPECT_NEAR((q * a[j]).angularDistance(b[j]), 0.f, 1e-4f) << joint_name(j);
}

TEST(BoneRotations, DegenerateInputGivesUnitQuaternions) {
  std::array<V, 20> same;
  same.fill(V(0.1f, 0.2f, 0.3f));
  for (const auto& q : bone_rotations(same, Side::Right)) EXPECT_NEAR(q.norm(), 1.f, 1e-6f);
  auto p = flat_right_hand();
  p[joint_index(3, 2)] = V(NAN, 0, 0);
  for (const auto& q : bone_rotations(p, Side::Right)) {
    EXPECT_TRUE(std::isfinite(q.w())) << "a NaN joint must not poison the rotations";
    EXPECT_NEAR(q.norm(), 1.f, 1e-5f);
  }
}

}  // namespace
}  // namespace ft
