// Geometry types. Quaternions are Eigen's (w, x, y, z internally); files and the
// wire use x, y, z, w (OptiTrack's order) and convert only in io/ and live/.
#pragma once
#include <Eigen/Geometry>
#include <cmath>
#include <limits>

namespace ft {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;

/// A rigid transform a_T_b: maps coordinates in frame b to frame a.
struct Pose {
  Quat q{1, 0, 0, 0};
  Vec3 t{0, 0, 0};

  static Pose identity() { return {}; }
  Vec3 operator*(const Vec3& p) const { return q * p + t; }
  Pose operator*(const Pose& o) const { return {q * o.q, q * o.t + t}; }
  Pose inverse() const {
    const Quat qi = q.conjugate();
    return {qi, -(qi * t)};
  }
  Mat3 rotation() const { return q.toRotationMatrix(); }
};

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
inline Vec3 nan_vec() { return Vec3::Constant(kNaN); }
/// True when every coordinate is finite (an occluded marker is stored as NaN).
inline bool finite(const Vec3& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }

/// Quaternion from OptiTrack order (x, y, z, w).
inline Quat quat_from_xyzw(double x, double y, double z, double w) { return Quat(w, x, y, z); }

/// Mirror through the hand frame's x-y plane (z -> -z): right hand <-> left hand (SPEC §4).
inline Vec3 mirror_z(const Vec3& v) { return {v.x(), v.y(), -v.z()}; }
inline Mat3 mirror_z(const Mat3& r) {
  const Eigen::DiagonalMatrix<double, 3> m(1, 1, -1);
  return m * r * m;
}

}  // namespace ft
