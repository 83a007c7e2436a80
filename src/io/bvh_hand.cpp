#include <numbers>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "fingertrack/io/bvh.h"
#include "fingertrack/core/topology.h"

namespace ft {

namespace {
double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// R = Rz(a) Rx(b) Ry(c): the channel order "Zrotation Xrotation Yrotation", in degrees.
Vec3 zxy_degrees(const Mat3& r) { return r.eulerAngles(2, 0, 1) * (180.0 / std::numbers::pi); }
}  // namespace

Bvh hand_bvh_from_positions(const std::vector<Pose>& world_T_hand, const std::vector<std::array<Vec3, 20>>& p,
                            const std::vector<uint8_t>& valid, double rate, double unit) {
  const size_t n = p.size();
  if (world_T_hand.size() != n || valid.size() != n) throw std::invalid_argument("hand BVH: per-frame inputs differ in length");
  if (n == 0) throw std::invalid_argument("hand BVH: no frames");
  // Rest skeleton: median base positions and segment lengths over the valid frames.
  std::array<Vec3, kFingers> base;
  std::array<std::array<double, 3>, kFingers> len;
  for (int f = 0; f < kFingers; ++f) {
    for (int a = 0; a < 3; ++a) {
      std::vector<double> v;
      for (size_t i = 0; i < n; ++i)
        if (valid[i]) v.push_back(p[i][joint_index(f, 0)][a]);
      base[f][a] = median(v);
    }
    for (int k = 0; k < 3; ++k) {
      std::vector<double> v;
      for (size_t i = 0; i < n; ++i)
        if (valid[i]) v.push_back((p[i][joint_index(f, k + 1)] - p[i][joint_index(f, k)]).norm());
      len[f][k] = median(v);
    }
  }
  Bvh b;
  b.frame_time = 1.0 / rate;
  // Every finger joint has position channels besides its rotation: they give the joint's
  // translation from its parent in the parent's frame (replacing the OFFSET, which is the rest
  // pose, as Blender reads them), so the file gives back the solve's positions exactly even where
  // a bone's predicted length varies from frame to frame; the tip is a joint of its own
  // (positions only) with a short End Site, so that it keeps its name.
  const std::vector<std::string> pos_rot{"Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation"};
  const std::vector<std::string> pos{"Xposition", "Yposition", "Zposition"};
  constexpr double kTipStub = 0.005;  // metres: the tip bone viewers draw
  b.joints.push_back({"Hand", -1, Vec3::Zero(), pos_rot, false, 0});
  std::array<std::array<Vec3, kLevels>, kFingers> rest;
  for (int f = 0; f < kFingers; ++f) {
    int parent = 0;
    for (int k = 0; k < kLevels; ++k) {
      rest[f][k] = k == 0 ? base[f] : Vec3(len[f][k - 1], 0, 0);
      b.joints.push_back({joint_name(joint_index(f, k)), parent, rest[f][k] * unit, k < kTipLevel ? pos_rot : pos, false, 0});
      parent = static_cast<int>(b.joints.size()) - 1;
    }
    b.joints.push_back({"", parent, Vec3(kTipStub, 0, 0) * unit, {}, true, 0});
  }
  size_t ch = 0;
  for (auto& j : b.joints) j.first_channel = ch, ch += j.channels.size();
  b.motion.resize(n);
  size_t last = 0;
  bool have = false;
  for (size_t i = 0; i < n; ++i) {
    if (valid[i]) last = i, have = true;
    const size_t src = have ? last : i;
    auto& row = b.motion[i];
    const Pose& w = world_T_hand[src];
    const Vec3 e = zxy_degrees(w.rotation());
    row = {w.t.x() * unit, w.t.y() * unit, w.t.z() * unit, e[0], e[1], e[2]};
    for (int f = 0; f < kFingers; ++f) {
      Mat3 parent = Mat3::Identity();  // the frame the joint's offset is given in (hand frame first)
      for (int k = 0; k < kLevels; ++k) {
        // Position channels: the joint's translation from its parent, in the parent's frame.
        const Vec3 from = k == 0 ? Vec3::Zero() : p[src][joint_index(f, k - 1)];
        const Vec3 local_t = parent.transpose() * (p[src][joint_index(f, k)] - from);
        row.insert(row.end(), {local_t.x() * unit, local_t.y() * unit, local_t.z() * unit});
        if (k == kTipLevel) break;
        Vec3 d = p[src][joint_index(f, k + 1)] - p[src][joint_index(f, k)];
        Mat3 local = Mat3::Identity();
        if (d.norm() > 1e-9) {
          // Smallest rotation from the parent's x axis onto the bone, in the parent's frame.
          const Vec3 dl = (parent.transpose() * d).normalized();
          local = Quat::FromTwoVectors(Vec3::UnitX(), dl).toRotationMatrix();
        }
        const Vec3 r = zxy_degrees(local);
        row.insert(row.end(), {r[0], r[1], r[2]});
        parent = parent * local;
      }
    }
  }
  return b;
}

}  // namespace ft
