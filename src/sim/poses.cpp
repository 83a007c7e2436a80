#include "fingertrack/sim/poses.h"

#include <cmath>

namespace ft::sim {

namespace {
constexpr double kDeg = M_PI / 180.0;

struct Spec {
  const char* name;
  // Thumb (CMC flex, CMC abd, MCP, IP) then each finger (MCP flex, abd, PIP, DIP), degrees.
  std::array<std::array<double, 4>, kFingers> deg;
  int pinch_with = -1;       // finger whose tip the thumb tip meets (IK)
  int pinch_second = -1;     // tripod: midpoint of two fingertips
  bool lateral = false;      // lateral pinch: thumb pad to the side of the index middle phalanx
};

constexpr std::array<double, 4> kFistF{85, 0, 100, 65};
constexpr std::array<double, 4> kStraight{0, 0, 0, 0};
constexpr std::array<double, 4> kRelaxed{30, 0, 40, 25};

const std::vector<Spec>& specs() {
  static const std::vector<Spec> s = {
      {"flat", {{{0, 0, 0, 0}, kStraight, kStraight, kStraight, kStraight}}},
      {"spread", {{{-15, 15, 0, 0}, {0, 18, 0, 0}, {0, 0, 0, 0}, {0, 14, 0, 0}, {0, 22, 0, 0}}}},
      {"relaxed", {{{10, 30, 15, 15}, {20, 0, 30, 20}, {25, 0, 35, 22}, {30, 0, 40, 25}, {35, 0, 45, 30}}}},
      {"fist", {{{40, 20, 50, 50}, kFistF, kFistF, kFistF, kFistF}}},
      {"point", {{{35, 20, 40, 30}, kStraight, kFistF, kFistF, kFistF}}},
      {"pinch_index", {{{0, 0, 0, 0}, {40, 0, 50, 30}, kRelaxed, kRelaxed, kRelaxed}}, 1},
      {"pinch_middle", {{{0, 0, 0, 0}, {20, 0, 25, 15}, {45, 0, 55, 35}, kRelaxed, kRelaxed}}, 2},
      {"pinch_ring", {{{0, 0, 0, 0}, {15, 0, 20, 12}, {30, 0, 40, 25}, {55, 0, 60, 40}, {50, 0, 55, 35}}}, 3},
      {"pinch_pinky", {{{0, 0, 0, 0}, {15, 0, 20, 12}, {25, 0, 30, 20}, {45, 0, 55, 35}, {60, 0, 65, 40}}}, 4},
      {"tripod", {{{0, 0, 0, 0}, {40, 0, 45, 25}, {45, 0, 50, 30}, {60, 0, 80, 50}, {70, 0, 85, 55}}}, 1, 2},
      {"lateral_pinch", {{{0, 0, 0, 0}, {60, 0, 80, 40}, {75, 0, 95, 60}, {80, 0, 95, 60}, {85, 0, 95, 60}}}, 1, -1, true},
      {"cylinder", {{{30, 45, 20, 15}, {50, 0, 60, 35}, {52, 0, 62, 37}, {55, 0, 62, 38}, {58, 0, 60, 38}}}},
      {"sphere", {{{20, 55, 15, 15}, {35, 12, 35, 20}, {35, 0, 38, 22}, {35, 10, 38, 22}, {38, 18, 35, 22}}}},
      {"hook", {{{0, 10, 0, 0}, {0, 0, 90, 60}, {0, 0, 92, 62}, {0, 0, 92, 62}, {0, 0, 90, 60}}}},
      {"ok", {{{0, 0, 0, 0}, {45, 0, 55, 35}, {5, 0, 5, 3}, {5, 5, 5, 3}, {5, 12, 5, 3}}}, 1},
      {"peace", {{{35, 25, 40, 30}, {0, 15, 0, 0}, {0, 10, 0, 0}, kFistF, kFistF}}},
      {"thumbs_up", {{{-5, 25, -5, 0}, kFistF, kFistF, kFistF, kFistF}}},
      {"claw", {{{10, 35, 30, 40}, {-10, 5, 80, 60}, {-10, 0, 80, 60}, {-10, 5, 80, 60}, {-10, 8, 80, 60}}}},
      {"count_three", {{{35, 20, 40, 30}, {0, 12, 0, 0}, {0, 5, 0, 0}, {0, 8, 0, 0}, kFistF}}},
      {"count_four", {{{45, 10, 35, 35}, {0, 10, 0, 0}, {0, 3, 0, 0}, {0, 8, 0, 0}, {0, 14, 0, 0}}}},
      {"horns", {{{35, 20, 40, 30}, {0, 10, 0, 0}, kFistF, kFistF, {0, 15, 0, 0}}}},
      {"call_me", {{{-15, 20, 0, 0}, kFistF, kFistF, kFistF, {0, 20, 0, 0}}}},
      {"gun", {{{-10, 15, 0, 0}, {0, 5, 0, 0}, kFistF, kFistF, kFistF}}},
      {"grip_pen", {{{0, 0, 0, 0}, {35, 0, 30, 20}, {45, 0, 45, 30}, {65, 0, 80, 50}, {70, 0, 85, 55}}}, 1, 2},
  };
  return s;
}

Dof to_dof(const Spec& s) {
  Dof q{};
  for (int f = 0; f < kFingers; ++f)
    for (int k = 0; k < 4; ++k) q[dof_index(f, k)] = s.deg[f][k] * kDeg;
  return q;
}
}  // namespace

const KeyPose* find_key_pose(const std::vector<KeyPose>& lib, const std::string& name) {
  for (const auto& k : lib)
    if (k.name == name) return &k;
  return nullptr;
}

std::vector<std::string> key_pose_names() {
  std::vector<std::string> n;
  for (const auto& s : specs()) n.emplace_back(s.name);
  return n;
}

std::vector<KeyPose> key_poses(const HandParams& h) {
  std::vector<KeyPose> out;
  HandState st;
  for (const auto& s : specs()) {
    Dof q = apply_couplings(to_dof(s));
    if (s.pinch_with >= 0) {
      // Work in right-hand coordinates: the IK runs on the unmirrored model.
      HandParams right = h;
      right.side = Side::Right;
      forward_kinematics(right, q, st);
      const int tip = joint_index(s.pinch_with, kTipLevel);
      Vec3 target;
      if (s.lateral) {
        // Thumb pad on the radial side of the index middle phalanx.
        const Vec3 mid = 0.5 * (st.joint[joint_index(1, 1)] + st.joint[joint_index(1, 2)]);
        target = mid - st.frame[joint_index(1, 1)].col(2) * (0.05 * h.hand_length);
      } else {
        // Pulp to pulp: aim a little palmar of the fingertip end.
        Vec3 a = st.joint[tip] - st.frame[tip].col(1) * (0.03 * h.hand_length);
        if (s.pinch_second >= 0) {
          const int tip2 = joint_index(s.pinch_second, kTipLevel);
          a = 0.5 * (a + st.joint[tip2] - st.frame[tip2].col(1) * (0.03 * h.hand_length));
        }
        target = a;
      }
      // Start from an opposed thumb so the IK finds the palmar solution.
      q[dof_index(0, 0)] = 25 * kDeg;
      q[dof_index(0, 1)] = 45 * kDeg;
      q[dof_index(0, 2)] = 15 * kDeg;
      q[dof_index(0, 3)] = 15 * kDeg;
      solve_thumb_to(right, q, target);
    }
    out.push_back({s.name, q});
  }
  return out;
}

Dof random_pose(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> n01(0, 1);
  const auto& lim = joint_limits();
  Dof q{};
  // Comfortable ranges: the inner 80 % of each range, flexion-biased like daily use.
  for (int i = 0; i < kDof; ++i) {
    const double lo = lim.lo[i], hi = lim.hi[i], span = hi - lo;
    q[i] = lo + span * (0.1 + 0.8 * u(rng));
  }
  // Neighbouring fingers flex together more often than not.
  const double common = u(rng);
  for (int f = 1; f < kFingers; ++f) {
    for (int k : {0, 2}) {
      const int i = dof_index(f, k);
      const double shared = lim.lo[i] + (lim.hi[i] - lim.lo[i]) * common;
      q[i] = 0.5 * q[i] + 0.5 * shared;
    }
    q[dof_index(f, 3)] = (2.0 / 3.0) * q[dof_index(f, 2)] + 5 * kDeg * n01(rng);
  }
  return apply_couplings(q);
}

}  // namespace ft::sim
