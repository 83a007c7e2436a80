#include "fingertrack/sim/calibration.h"

#include <Eigen/SVD>
#include <algorithm>
#include <stdexcept>

#include "fingertrack/core/features.h"
#include "fingertrack/core/rigid.h"
#include "fingertrack/sim/hand_model.h"
#include "fingertrack/sim/poses.h"
#include "fingertrack/core/topology.h"

namespace ft::sim {

namespace {

// The five fingertip markers of a nominal hand held flat, in the hand frame.
std::array<Vec3, 5> flat_tips(double length, Side side, double marker_radius) {
  const HandParams h = nominal_hand(length, side, marker_radius);
  const auto lib = key_poses(h);
  const KeyPose* flat = find_key_pose(lib, "flat");
  HandState st;
  forward_kinematics(h, flat ? flat->q : Dof{}, st);
  std::array<double, kJoints> slide{};
  std::array<Vec3, kJoints> mk;
  skin_markers(h, st, slide, mk);
  std::array<Vec3, 5> out;
  for (int f = 0; f < 5; ++f) out[f] = mk[joint_index(f, kTipLevel)];
  return out;
}

// Mean distance between two fingertips: the hand's spread, which does not depend on where the
// rigid body sits (the tips' distance from the body origin would).
double spread(const std::array<Vec3, 5>& p) {
  double d = 0;
  for (int i = 0; i < 5; ++i)
    for (int j = i + 1; j < 5; ++j) d += (p[i] - p[j]).norm();
  return d / 10;
}

struct Fit {
  Pose body_T_hand;
  double scale = 0, length = 0, rms = 1e9;
};

// Alternates: correspondences by the tips' order across the hand (z), the nominal hand of the
// length their spread gives, and the rigid fit of its flat tips to the observed mean tips.
Fit fit_side(const std::vector<std::array<Vec3, 5>>& tips, Side side, const Pose& start, double marker_radius) {
  const double k = spread(flat_tips(0.19, side, marker_radius)) / 0.19;  // spread per metre of hand length
  double observed = 0;
  for (const auto& fr : tips) observed += spread(fr);
  observed /= static_cast<double>(tips.size());
  Fit fit;
  fit.body_T_hand = start;
  fit.length = std::clamp(observed / k, 0.12, 0.26);
  const auto model = flat_tips(fit.length, side, marker_radius);
  std::array<int, 5> finger_of_rank{0, 1, 2, 3, 4};
  std::sort(finger_of_rank.begin(), finger_of_rank.end(), [&](int a, int b) { return model[a].z() < model[b].z(); });
  const std::vector<Vec3> model_v(model.begin(), model.end());
  for (int it = 0; it < 6; ++it) {
    const Pose hand_T_body = fit.body_T_hand.inverse();
    std::array<Vec3, 5> mean;
    mean.fill(Vec3::Zero());
    for (const auto& fr : tips) {
      std::array<int, 5> idx{0, 1, 2, 3, 4};
      std::array<Vec3, 5> h;
      for (int i = 0; i < 5; ++i) h[i] = hand_T_body * fr[i];
      std::sort(idx.begin(), idx.end(), [&](int a, int b) { return h[a].z() < h[b].z(); });
      for (int r = 0; r < 5; ++r) mean[finger_of_rank[r]] += fr[idx[r]];
    }
    for (auto& m : mean) m /= static_cast<double>(tips.size());
    const RigidFit rf = fit_rigid(model_v, std::vector<Vec3>(mean.begin(), mean.end()));
    if (!rf.ok) break;
    fit.body_T_hand = rf.world_T_body;
    fit.rms = rf.rms;
  }
  // The scale as the live system measures it, from the hand origin found.
  const Pose hand_T_body = fit.body_T_hand.inverse();
  std::vector<double> radii;
  radii.reserve(tips.size());
  for (const auto& fr : tips) {
    double r = 0;
    for (const auto& p : fr) r = std::max(r, (hand_T_body * p).norm());
    radii.push_back(r);
  }
  fit.scale = hand_scale_from_radii(radii);
  return fit;
}

}  // namespace

FlatHandCalibration calibrate_flat_hand(const std::vector<std::array<Vec3, 5>>& tips, std::optional<Side> side, double marker_radius) {
  if (tips.size() < 10) throw std::invalid_argument("fewer than 10 frames show the rigid body and exactly five fingertips");
  check_marker_radius(marker_radius, "calibrate_flat_hand");
  // A first frame from the tips' plane (its normal towards the body on the back of the hand)
  // and their mean direction, with the origin at the body's: where the fit starts.
  Vec3 cen = Vec3::Zero();
  for (const auto& fr : tips)
    for (const auto& p : fr) cen += p;
  cen /= static_cast<double>(5 * tips.size());
  Eigen::MatrixXd m(3, static_cast<long>(5 * tips.size()));
  long c = 0;
  for (const auto& fr : tips)
    for (const auto& p : fr) {
      const Vec3 d = p - cen;
      for (int k = 0; k < 3; ++k) m(k, c) = d[k];
      ++c;
    }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(m, Eigen::ComputeThinU);
  Vec3 n = svd.matrixU().col(2);
  if (n.dot(-cen) < 0) n = -n;
  Vec3 x = cen - cen.dot(n) * n;
  x.normalize();
  Mat3 r;
  r << x, n, x.cross(n);
  const Pose start{Quat(r).normalized(), Vec3::Zero()};
  double plane = 0;
  for (const auto& fr : tips)
    for (const auto& p : fr) plane += std::pow((p - cen).dot(n), 2);

  Fit best;
  Side fitted = Side::Right;
  for (const Side s : {Side::Right, Side::Left}) {
    if (side && s != *side) continue;
    const Fit f = fit_side(tips, s, start, marker_radius);
    if (f.rms < best.rms) best = f, fitted = s;
  }
  FlatHandCalibration out;
  out.hand_T_body = best.body_T_hand.inverse();
  out.scale = best.scale;
  out.hand_length = best.length;
  out.side = fitted;
  out.plane_rms = std::sqrt(plane / static_cast<double>(5 * tips.size()));
  out.fit_rms = best.rms;
  out.frames = tips.size();
  return out;
}

}  // namespace ft::sim
