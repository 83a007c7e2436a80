#include "fingertrack/sim/kinematic_fit.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>

namespace ft::sim {

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;
constexpr int kRes = 3 * kLevels + 1;  // four points, the coupling
using Res = Eigen::Matrix<double, kRes, 1>;

Dof start_angles() {
  Dof q{};
  for (int f = 1; f < kFingers; ++f) q[dof_index(f, 0)] = 15 * kDeg, q[dof_index(f, 2)] = 20 * kDeg, q[dof_index(f, 3)] = 13 * kDeg;
  q[dof_index(0, 0)] = 10 * kDeg, q[dof_index(0, 1)] = 20 * kDeg, q[dof_index(0, 2)] = 10 * kDeg, q[dof_index(0, 3)] = 10 * kDeg;
  return q;
}
}  // namespace

KinematicFit::KinematicFit(const HandParams& hand, const KinematicFitOptions& opt) : hand_(hand), opt_(opt) {
  (void)joint_limits();  // built here, not in the first frame's fit (serve calls it on its frame thread)
  reset();
}

void KinematicFit::reset() noexcept { q_ = start_angles(); }

void KinematicFit::fit_world(const Pose& world_T_hand, std::array<Eigen::Vector3f, kJoints>& joints,
                             std::array<Eigen::Vector3f, kJoints>& centres) noexcept {
  const Pose hand_T_world = world_T_hand.inverse();
  std::array<Vec3, kJoints> in, m, c;
  for (int j = 0; j < kJoints; ++j) in[j] = hand_T_world * joints[j].cast<double>();
  fit(in, m, c);
  for (int j = 0; j < kJoints; ++j) {
    joints[j] = (world_T_hand * m[j]).cast<float>();
    centres[j] = (world_T_hand * c[j]).cast<float>();
  }
}

void KinematicFit::fit(const std::array<Vec3, kJoints>& joints, std::array<Vec3, kJoints>& markers,
                       std::array<Vec3, kJoints>& centres) noexcept {
  const auto& lim = joint_limits();
  const double sw = std::sqrt(opt_.coupling_weight);
  for (int f = 0; f < kFingers; ++f) {
    std::array<Vec3, kLevels> c, m;
    auto residual = [&](const Dof& q, Res& r) {
      finger_points(hand_, q, f, c, m);
      for (int k = 0; k < kLevels; ++k)
        r.segment<3>(3 * k) = (m[k] - joints[joint_index(f, k)]) / (k == kTipLevel ? opt_.tip_sd : opt_.joint_sd);
      // The redundant angle: the thumb's IP with its MCP, a finger's DIP at 2/3 of its PIP.
      r[kRes - 1] = sw * (f == 0 ? q[dof_index(0, 3)] - q[dof_index(0, 2)] : q[dof_index(f, 3)] - 2.0 / 3.0 * q[dof_index(f, 2)]);
    };
    auto clamp = [&](Dof& q) {
      for (int k = 0; k < kDofPerFinger; ++k) {
        const int i = dof_index(f, k);
        q[i] = std::clamp(q[i], lim.lo[i], lim.hi[i]);
      }
    };
    clamp(q_);
    Res r0, r1;
    residual(q_, r0);
    double cost = r0.squaredNorm(), mu = 1e-3;
    for (int it = 0; it < opt_.iterations; ++it) {
      Eigen::Matrix<double, kRes, kDofPerFinger> jac;
      for (int k = 0; k < kDofPerFinger; ++k) {
        Dof q = q_;
        q[dof_index(f, k)] += 1e-6;
        residual(q, r1);
        jac.col(k) = (r1 - r0) / 1e-6;
      }
      const Eigen::Matrix4d jtj = jac.transpose() * jac;
      const Eigen::Vector4d g = jac.transpose() * r0;
      bool better = false;
      for (int tries = 0; tries < 8 && !better; ++tries) {
        Eigen::Matrix4d a = jtj;
        a.diagonal() += mu * (jtj.diagonal().array() + 1e-9).matrix();
        const Eigen::Vector4d d = -a.ldlt().solve(g);
        Dof q = q_;
        for (int k = 0; k < kDofPerFinger; ++k) q[dof_index(f, k)] += d[k];
        clamp(q);
        residual(q, r1);
        const double c1 = r1.squaredNorm();
        if (std::isfinite(c1) && c1 < cost) {
          better = true;
          const double gain = cost - c1;
          q_ = q, r0 = r1, cost = c1, mu = std::max(mu / 3, 1e-7);
          if (gain < opt_.tolerance) it = opt_.iterations;
        } else {
          mu *= 10;
        }
      }
      if (!better) break;
    }
    finger_points(hand_, q_, f, c, m);
    for (int k = 0; k < kLevels; ++k) {
      markers[joint_index(f, k)] = k == kTipLevel ? joints[joint_index(f, k)] : m[k];
      centres[joint_index(f, k)] = c[k];
    }
  }
}

}  // namespace ft::sim
