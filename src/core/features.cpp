#include "fingertrack/core/features.h"

#include <numbers>
#include <algorithm>
#include <cmath>

#include "fingertrack/core/topology.h"

namespace ft {

const std::array<int, kPredicted>& predicted_joints() {
  static const std::array<int, kPredicted> j = [] {
    std::array<int, kPredicted> a{};
    int k = 0;
    for (int i = 0; i < kJoints; ++i)
      if (joint_level(i) != kTipLevel) a[k++] = i;
    return a;
  }();
  return j;
}

void marker_to_features(const Vec3& p, double scale, float* out) {
  const double r = p.norm();
  out[0] = static_cast<float>(r / scale);
  out[1] = static_cast<float>(std::atan2(p.z(), p.x()) / std::numbers::pi);
  out[2] = static_cast<float>((r > 0 ? std::asin(std::clamp(p.y() / r, -1.0, 1.0)) : 0.0) / (std::numbers::pi / 2));
}

Vec3 features_to_marker(const float* in, double scale) {
  const double r = in[0] * scale, az = in[1] * std::numbers::pi, el = in[2] * (std::numbers::pi / 2);
  return {r * std::cos(el) * std::cos(az), r * std::sin(el), r * std::cos(el) * std::sin(az)};
}

double hand_scale_from_radii(const std::vector<double>& radii) {
  std::vector<double> v;
  for (double r : radii)
    if (std::isfinite(r)) v.push_back(r);
  if (v.empty()) return kNaN;
  const size_t k = static_cast<size_t>(0.95 * (v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<long>(k), v.end());
  return v[k];
}

}  // namespace ft
