#include "fingertrack/core/joint_frames.h"

#include <cmath>

#include "fingertrack/core/topology.h"

namespace ft {

std::array<Eigen::Quaternionf, 20> bone_rotations(const std::array<Eigen::Vector3f, 20>& p, Side side) noexcept {
  using V = Eigen::Vector3f;
  std::array<Eigen::Quaternionf, 20> out;
  out.fill(Eigen::Quaternionf::Identity());
  // z of a right hand's bones points to the little finger's side; y = z × x is then dorsal.
  V knuckles = p[joint_index(4, 0)] - p[joint_index(1, 0)];
  if (side == Side::Left) knuckles = -knuckles;
  // Palm normal (dorsal): from the knuckle line and the thumb's base towards the middle finger.
  V palm = knuckles.cross(p[joint_index(2, 0)] - p[joint_index(0, 0)]);
  const bool have_knuckles = knuckles.squaredNorm() > 1e-12f && std::isfinite(knuckles.squaredNorm());
  const bool have_palm = palm.squaredNorm() > 1e-12f && std::isfinite(palm.squaredNorm());
  if (have_knuckles) knuckles.normalize();
  if (have_palm) palm.normalize();
  for (int f = 0; f < kFingers; ++f) {
    Eigen::Quaternionf prev = Eigen::Quaternionf::Identity();
    for (int k = 0; k < kTipLevel; ++k) {
      const int j = joint_index(f, k);
      V x = p[j + 1] - p[j];
      const float len = x.norm();
      if (!(len > 1e-6f) || !std::isfinite(len)) {
        out[j] = prev;
        continue;
      }
      x /= len;
      // The reference made perpendicular to the bone: z from the knuckle line when it is not
      // too close to the bone (sin > 0.25), else y from the palm's normal.
      Eigen::Matrix3f r;
      const V zk = have_knuckles ? V(knuckles - knuckles.dot(x) * x) : V::Zero();
      if (zk.norm() > 0.25f) {
        const V z = zk.normalized();
        r << x, z.cross(x), z;
      } else if (have_palm && (palm - palm.dot(x) * x).norm() > 0.25f) {
        const V y = (palm - palm.dot(x) * x).normalized();
        r << x, y, x.cross(y);
      } else {
        out[j] = prev;
        continue;
      }
      out[j] = Eigen::Quaternionf(r).normalized();
      prev = out[j];
    }
    out[joint_index(f, kTipLevel)] = prev;
  }
  return out;
}

}  // namespace ft
