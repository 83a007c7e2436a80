#include "fingertrack/sim/hand_fit.h"

#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "fingertrack/sim/capture.h"

namespace ft::sim {

namespace {
constexpr double kDeg = M_PI / 180.0;
constexpr int kMountRot = 24, kMountT = 27, kParams = 30;
// The fingers whose knuckles move relative to the middle one's (the middle's is the reference).
constexpr std::array<int, 3> kSideFingers{1, 3, 4};

using VecP = Eigen::Matrix<double, kParams, 1>;
using MatP = Eigen::Matrix<double, kParams, kParams>;

// Population mean and spread of the hand length (sample_hand's mixture of groups), in log units.
constexpr double kLogLengthMean = -1.7148;  // log(0.180 m)
constexpr double kLogLengthSd = 0.095;

std::vector<HandFit::Param> prior_params(const HandFitOptions& o) {
  std::vector<HandFit::Param> p;
  auto add = [&](std::string name, std::string unit, double mean, double sd) { p.push_back({std::move(name), std::move(unit), mean, sd, mean, sd, false}); };
  add("log_hand_length", "log m", kLogLengthMean, kLogLengthSd);
  // Each finger's three segments vary by ~3.5 % each (sample_hand); their sum by about 2.1 %.
  for (int f = 0; f < kFingers; ++f) add("log_length_factor_" + std::string(finger_name(f)), "log", 0, 0.021);
  add("log_palm_length", "log", 0, 0.03);
  add("knuckle_spacing", "share", 0, 0.06);
  for (int f : kSideFingers) add("knuckle_distal_" + std::string(finger_name(f)), "hand lengths", 0, 0.008);
  for (int f : kSideFingers) add("knuckle_spread_" + std::string(finger_name(f)), "share", 0, 0.03);
  add("thumb_base_x", "hand lengths", 0, 0.01);
  add("thumb_base_y", "hand lengths", 0, 0.01);
  add("thumb_base_z", "hand lengths", 0, 0.01);
  for (int f = 1; f < kFingers; ++f) add("splay_" + std::string(finger_name(f)), "rad", 0, 2 * kDeg);
  add("thumb_yaw", "rad", 0, 4 * kDeg);
  add("thumb_pitch", "rad", 0, 4 * kDeg);
  add("log_opposition", "log", 0, 0.15);
  for (const char* a : {"x", "y", "z"}) add(std::string("mount_rotation_") + a, "rad", 0, o.mount_sd_rad);
  for (const char* a : {"x", "y", "z"}) add(std::string("mount_translation_") + a, "m", 0, o.mount_sd_m);
  return p;
}

// The hand of a parameter vector, for a right hand (the fit works in the right hand's frame);
// the same steps as sample_hand, with the draws replaced by the parameters.
HandParams right_hand_of(const double* th, double marker_radius) {
  const double L = std::exp(th[0]);
  HandParams h = nominal_hand(L, Side::Right, marker_radius);  // the lab's markers, given: the tips do not tell it
  h.group = "fitted";
  const Vec3 mcp3 = h.base[2];
  for (int f = 0; f < kFingers; ++f)
    for (int k = 0; k < 3; ++k) h.seg[f][k] *= std::exp(th[1 + f]);
  const double palm = std::exp(th[6]), spacing = 1.0 + th[7];
  for (int i = 0; i < 3; ++i) {
    const int f = kSideFingers[static_cast<size_t>(i)];
    Vec3 off = h.base[f] - mcp3;
    off.z() *= spacing * (1.0 + th[11 + i]);
    off.x() += th[8 + i] * L;
    h.base[f] = mcp3 + off;
  }
  h.base[0] += Vec3(th[14], th[15], th[16]) * L;
  for (int f = 1; f < kFingers; ++f) h.splay[f] += th[16 + f];
  const double dx = (palm - 1.0) * 0.470 * L;  // hand_model.cpp's wrist-to-MCP share
  for (int f = 1; f < kFingers; ++f) h.base[f].x() += dx / 2;
  h.wrist.x() -= dx / 2;
  h.thumb_yaw += th[21];
  h.thumb_pitch += th[22];
  h.opposition *= std::exp(th[23]);
  return h;
}

Mat3 rotation_of(const double* w) {
  const Vec3 v(w[0], w[1], w[2]);
  const double a = v.norm();
  return a < 1e-12 ? Mat3::Identity() : Mat3(Eigen::AngleAxisd(a, v / a));
}

// Frames used: half evenly spread over the take, half the most distinct poses (farthest-point
// sampling of the 15 tip coordinates), which holds the extremes that fix the lengths.
std::vector<size_t> choose_frames(const std::vector<std::array<Vec3, 5>>& tips, int want) {
  const size_t n = tips.size();
  if (static_cast<int>(n) <= want) {
    std::vector<size_t> all(n);
    for (size_t i = 0; i < n; ++i) all[i] = i;
    return all;
  }
  std::vector<char> used(n, 0);
  std::vector<size_t> out;
  const int even = want / 2;
  for (int i = 0; i < even; ++i) {
    const size_t k = static_cast<size_t>((static_cast<double>(i) + 0.5) * static_cast<double>(n) / even);
    if (!used[k]) used[k] = 1, out.push_back(k);
  }
  auto dist2 = [&](size_t a, size_t b) {
    double d = 0;
    for (int f = 0; f < 5; ++f) d += (tips[a][f] - tips[b][f]).squaredNorm();
    return d;
  };
  std::vector<double> dmin(n, 1e300);
  for (size_t k : out)
    for (size_t i = 0; i < n; ++i) dmin[i] = std::min(dmin[i], dist2(i, k));
  while (static_cast<int>(out.size()) < want) {
    size_t best = 0;
    for (size_t i = 1; i < n; ++i)
      if (dmin[i] > dmin[best]) best = i;
    if (dmin[best] <= 0) break;
    used[best] = 1;
    out.push_back(best);
    for (size_t i = 0; i < n; ++i) dmin[i] = std::min(dmin[i], dist2(i, best));
  }
  std::sort(out.begin(), out.end());
  return out;
}

Dof start_pose() {
  Dof q{};
  q[dof_index(0, 0)] = 10 * kDeg;
  q[dof_index(0, 1)] = 20 * kDeg;
  q[dof_index(0, 2)] = 10 * kDeg;
  q[dof_index(0, 3)] = 10 * kDeg;
  for (int f = 1; f < kFingers; ++f) {
    q[dof_index(f, 0)] = 15 * kDeg;
    q[dof_index(f, 2)] = 20 * kDeg;
    q[dof_index(f, 3)] = 13 * kDeg;
  }
  return q;
}

// The two "straight joint" residuals of a finger (per sqrt(weight)): PIP and DIP off its
// coupling for fingers, MCP and IP for the thumb.
std::array<double, 2> straight(const Dof& q, int f) {
  if (f == 0) return {q[dof_index(0, 2)], q[dof_index(0, 3)]};
  return {q[dof_index(f, 2)], q[dof_index(f, 3)] - 2.0 / 3.0 * q[dof_index(f, 2)]};
}

struct Problem {
  const HandFitOptions& o;
  std::vector<std::array<Vec3, 5>> obs;  // right-hand frame
  std::vector<Dof> q;
  VecP theta, mean, sd;

  // Weights of a finger's two pose residuals (straight()): the thumb's MCP and IP; a finger's
  // PIP and its DIP off the coupling.
  std::array<double, 2> pose_weights(int f) const {
    return f == 0 ? std::array<double, 2>{o.thumb_weight, o.thumb_weight} : std::array<double, 2>{o.pip_weight, o.dip_weight};
  }
  double robust(double r2) const {  // Cauchy: c^2 log(1 + s^2 / c^2), s in sigmas
    const double c2 = o.cauchy * o.cauchy, s2 = r2 / (o.tip_sigma * o.tip_sigma);
    return c2 * std::log1p(s2 / c2);
  }
  double weight(double r2) const {
    const double c2 = o.cauchy * o.cauchy, s2 = r2 / (o.tip_sigma * o.tip_sigma);
    return 1.0 / (1.0 + s2 / c2);
  }
  static Mat3 mount_r(const VecP& th) { return rotation_of(&th[kMountRot]); }
  static Vec3 mount_t(const VecP& th) { return Vec3(th[kMountT], th[kMountT + 1], th[kMountT + 2]); }
  // A finger's tip marker in the given frame (the mounting applied): one finger's kinematics.
  static Vec3 tip(const HandParams& h, const Mat3& r, const Vec3& t, const Dof& qq, int f) {
    std::array<Vec3, kLevels> c, m;
    finger_points(h, qq, f, c, m);
    return r * m[kTipLevel] + t;
  }
  // A finger's cost in frame i: its tip (robust) and its pose terms.
  double finger_cost(const Vec3& p, const Dof& qq, size_t i, int f) const {
    const auto s = straight(qq, f);
    const auto w = pose_weights(f);
    return robust((p - obs[i][f]).squaredNorm()) + w[0] * s[0] * s[0] + w[1] * s[1] * s[1];
  }
  double frame_cost(const HandParams& h, const VecP& th, const Dof& qq, size_t i) const {
    const Mat3 r = mount_r(th);
    const Vec3 t = mount_t(th);
    double c = 0;
    for (int f = 0; f < kFingers; ++f) c += finger_cost(tip(h, r, t, qq, f), qq, i, f);
    return c;
  }
  double prior_cost(const VecP& th) const { return ((th - mean).cwiseQuotient(sd)).squaredNorm(); }
  double cost(const VecP& th, const std::vector<Dof>& qs) const {
    const HandParams h = right_hand_of(th.data(), o.marker_radius);
    double c = prior_cost(th);
    for (size_t i = 0; i < obs.size(); ++i) c += frame_cost(h, th, qs[i], i);
    return c;
  }

  // A finger's Gauss-Newton system in its four angles at frame i (the hand held): a dq = -g.
  // Also gives the tip's residual, its IRLS weight and its Jacobian in the angles.
  struct FingerSystem {
    Eigen::Matrix4d a;
    Eigen::Vector4d g;
    Eigen::Matrix<double, 3, 4> jq;
    Vec3 e, p;
    double w = 0;
  };
  void finger_system(const HandParams& h, const Mat3& r, const Vec3& t, const Dof& qq, size_t i, int f, FingerSystem& fs) const {
    constexpr double eps_q = 1e-6;
    fs.p = tip(h, r, t, qq, f);
    fs.e = fs.p - obs[i][f];
    fs.w = weight(fs.e.squaredNorm()) / (o.tip_sigma * o.tip_sigma);
    for (int k = 0; k < 4; ++k) {
      Dof d = qq;
      d[dof_index(f, k)] += eps_q;
      fs.jq.col(k) = (tip(h, r, t, d, f) - fs.p) / eps_q;
    }
    fs.a = fs.w * fs.jq.transpose() * fs.jq;
    fs.g = fs.w * fs.jq.transpose() * fs.e;
    // Straight-joint residuals and their (constant) Jacobians.
    const auto s = straight(qq, f);
    Eigen::Matrix<double, 2, 4> js = Eigen::Matrix<double, 2, 4>::Zero();
    if (f == 0) js(0, 2) = 1, js(1, 3) = 1;
    else js(0, 2) = 1, js(1, 2) = -2.0 / 3.0, js(1, 3) = 1;
    const auto pw = pose_weights(f);
    const Eigen::Vector2d sw(std::sqrt(pw[0]), std::sqrt(pw[1]));
    js = sw.asDiagonal() * js;
    fs.a += js.transpose() * js;
    fs.g += js.transpose() * Eigen::Vector2d(sw[0] * s[0], sw[1] * s[1]);
  }

  // Each finger of each frame alone, the hand held: damped steps of its four angles until they
  // gain nothing. Given the hand, a finger's angles depend on nothing else, so each takes its
  // own damping: the start, where joint steps with one damping for all left frames on poor
  // branches for dozens of iterations (2.6 mm rms of tips after 40 on a simulated take fitted
  // with 1,200 frames and weaker pose terms). Not repeated
  // between joint steps: that left more frames stranded on exact tips (0.2 -> 0.8 mm rms).
  void refine_angles(int steps) {
    const HandParams h = right_hand_of(theta.data(), o.marker_radius);
    const Mat3 r = mount_r(theta);
    const Vec3 t = mount_t(theta);
    for (size_t i = 0; i < obs.size(); ++i)
      for (int f = 0; f < kFingers; ++f) {
        double mu = 1e-3;
        FingerSystem fs;
        finger_system(h, r, t, q[i], i, f, fs);
        double c = finger_cost(fs.p, q[i], i, f);
        for (int s = 0; s < steps; ++s) {
          bool taken = false;
          for (int attempt = 0; attempt < 6 && !taken; ++attempt) {
            Eigen::Matrix4d a = fs.a;
            a.diagonal() *= 1 + mu;
            a.diagonal().array() += 1e-9;
            const Eigen::Vector4d dq = -a.ldlt().solve(fs.g);
            Dof qq = q[i];
            for (int k = 0; k < 4; ++k) qq[dof_index(f, k)] += std::clamp(dq[k], -0.5, 0.5);
            qq = apply_couplings(qq);
            const double cn = finger_cost(tip(h, r, t, qq, f), qq, i, f);
            if (cn < c) {
              taken = c - cn > 1e-9 * c;
              q[i] = qq;
              c = cn;
              mu = std::max(1e-9, mu / 4);
              if (!taken) break;
            } else {
              mu *= 8;
            }
          }
          if (!taken) break;
          finger_system(h, r, t, q[i], i, f, fs);
        }
      }
  }

  struct Normal {
    std::vector<std::array<Eigen::Matrix4d, 5>> a;
    std::vector<std::array<Eigen::Matrix<double, 4, kParams>, 5>> b;
    std::vector<std::array<Eigen::Vector4d, 5>> g;
    MatP hth;
    VecP gth;
  };

  // Gauss-Newton normal equations at (theta, q), IRLS weights of the robust loss: per finger and
  // frame its angles' block (a, g) and their coupling to the hand's parameters (b); the hand's (hth, gth).
  void normal(Normal& n) const {
    const size_t m = obs.size();
    n.a.resize(m);
    n.b.resize(m);
    n.g.resize(m);
    n.hth.setZero();
    n.gth.setZero();
    const HandParams h0 = right_hand_of(theta.data(), o.marker_radius);
    std::array<HandParams, kMountRot> hk;
    std::array<double, kMountRot> eps_t{};
    for (int k = 0; k < kMountRot; ++k) {
      VecP t = theta;
      eps_t[k] = 1e-6 * std::max(1.0, std::abs(theta[k]));
      t[k] += eps_t[k];
      hk[k] = right_hand_of(t.data(), o.marker_radius);
    }
    const Mat3 r = mount_r(theta);
    const Vec3 t = mount_t(theta);
    std::array<Mat3, 3> dr;  // d r / d w_k
    for (int k = 0; k < 3; ++k) {
      VecP tk = theta;
      tk[kMountRot + k] += 1e-7;
      dr[k] = (rotation_of(&tk[kMountRot]) - r) / 1e-7;
    }
    for (size_t i = 0; i < m; ++i)
      for (int f = 0; f < 5; ++f) {
        FingerSystem fs;
        finger_system(h0, r, t, q[i], i, f, fs);
        Eigen::Matrix<double, 3, kParams> jt;
        for (int k = 0; k < kMountRot; ++k) jt.col(k) = (tip(hk[k], r, t, q[i], f) - fs.p) / eps_t[k];
        // The mounting: p = r p_hand + t.
        const Vec3 ph = r.transpose() * (fs.p - t);
        for (int k = 0; k < 3; ++k) jt.col(kMountRot + k) = dr[k] * ph;
        jt.block<3, 3>(0, kMountT).setIdentity();
        n.a[i][f] = fs.a;
        n.g[i][f] = fs.g;
        n.b[i][f] = fs.w * fs.jq.transpose() * jt;
        n.hth += fs.w * jt.transpose() * jt;
        n.gth += fs.w * jt.transpose() * fs.e;
      }
    n.hth.diagonal() += sd.cwiseInverse().cwiseAbs2();
    n.gth += (theta - mean).cwiseQuotient(sd.cwiseAbs2());
  }
};
}  // namespace

std::array<Vec3, 5> tip_markers(const HandParams& h, const Dof& q) {
  std::array<Vec3, 5> out;
  HandState s;
  forward_kinematics(h, q, s);
  std::array<Vec3, kJoints> m;
  skin_markers(h, s, std::array<double, kJoints>{}, m);
  for (int f = 0; f < kFingers; ++f) out[f] = m[joint_index(f, kTipLevel)];
  return out;
}

HandParams hand_of_theta(const HandFit& fit, const std::vector<double>& theta) {
  if (theta.size() != kParams) throw std::invalid_argument("hand_of_theta: expected " + std::to_string(kParams) + " parameters");
  HandParams h = right_hand_of(theta.data(), fit.hand.marker_radius);
  h.side = fit.hand.side;
  return h;
}

HandFit fit_hand(const std::vector<std::array<Vec3, 5>>& tips_hand, Side side, const HandFitOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  check_marker_radius(opt.marker_radius, "fit_hand");
  if (tips_hand.size() < 30)
    throw std::invalid_argument("fit_hand: " + std::to_string(tips_hand.size()) + " frames with all five fingertips; at least 30 are needed");
  const bool left = side == Side::Left;
  std::vector<std::array<Vec3, 5>> right(tips_hand.size());
  for (size_t i = 0; i < tips_hand.size(); ++i)
    for (int f = 0; f < 5; ++f) {
      if (!finite(tips_hand[i][f])) throw std::invalid_argument("fit_hand: frame " + std::to_string(i) + " has a fingertip that is not finite");
      right[i][f] = left ? mirror_z(tips_hand[i][f]) : tips_hand[i][f];
    }
  const auto frames = choose_frames(right, opt.frames);

  HandFit fit;
  fit.params = prior_params(opt);
  fit.frames_given = tips_hand.size();
  fit.frames_used = frames.size();
  Problem pb{opt, {}, {}, VecP::Zero(), VecP::Zero(), VecP::Zero()};
  for (size_t i : frames) pb.obs.push_back(right[i]);
  for (int k = 0; k < kParams; ++k) {
    pb.mean[k] = fit.params[static_cast<size_t>(k)].prior_mean;
    pb.sd[k] = fit.params[static_cast<size_t>(k)].prior_sd;
  }
  pb.q.assign(pb.obs.size(), start_pose());

  // One damped step of the hand and all angles together.
  // current: the cost at (theta, q), kept up to date so no step evaluates it twice.
  double current = 0;
  auto iterate = [&](double& mu) {
    Problem::Normal n;
    pb.normal(n);
    const double before = current;
    for (int attempt = 0; attempt < 8; ++attempt) {
      // The hand's step from the Schur complement (the angles eliminated), damped.
      MatP s = n.hth;
      VecP rhs = n.gth;
      for (size_t i = 0; i < pb.obs.size(); ++i)
        for (int f = 0; f < 5; ++f) {
          Eigen::Matrix4d a = n.a[i][f];
          a.diagonal() *= 1 + mu;
          a.diagonal().array() += 1e-9;
          const Eigen::Matrix4d ai = a.inverse();
          s -= n.b[i][f].transpose() * ai * n.b[i][f];
          rhs -= n.b[i][f].transpose() * ai * n.g[i][f];
        }
      s.diagonal() *= 1 + mu;
      const VecP dth = -s.ldlt().solve(rhs);
      VecP th = pb.theta + dth;
      std::vector<Dof> qs = pb.q;
      for (size_t i = 0; i < pb.obs.size(); ++i) {
        for (int f = 0; f < 5; ++f) {
          Eigen::Matrix4d a = n.a[i][f];
          a.diagonal() *= 1 + mu;
          a.diagonal().array() += 1e-9;
          const Eigen::Vector4d dq = -a.ldlt().solve(n.g[i][f] + n.b[i][f] * dth);
          for (int k = 0; k < 4; ++k) qs[i][dof_index(f, k)] += std::clamp(dq[k], -0.5, 0.5);
        }
        qs[i] = apply_couplings(qs[i]);
      }
      const double after = pb.cost(th, qs);
      if (after < before) {
        pb.theta = th;
        pb.q = std::move(qs);
        current = after;
        mu = std::max(1e-6, mu / 3);
        return before - after;
      }
      mu *= 4;
    }
    return 0.0;
  };

  // The hand length first, by the best fit of the joint angles alone over a grid (the
  // proportions at the population's mean); then everything together.
  double best_cost = 1e300, best_log_l = kLogLengthMean;
  for (double l = 0.14; l <= 0.2301; l += 0.01) {
    pb.theta = pb.mean;
    pb.theta[0] = std::log(l);
    pb.q.assign(pb.obs.size(), start_pose());
    pb.refine_angles(6);
    current = pb.cost(pb.theta, pb.q);
    const double c = current;
    if (c < best_cost) best_cost = c, best_log_l = pb.theta[0];
  }
  pb.theta = pb.mean;
  pb.theta[0] = best_log_l;
  pb.q.assign(pb.obs.size(), start_pose());
  pb.refine_angles(20);
  current = pb.cost(pb.theta, pb.q);
  double mu = 1e-2;
  int it = 0;
  for (; it < opt.iterations; ++it) {
    const double before = current;
    const double gain = iterate(mu);
    if (gain <= 1e-6 * before && mu > 1e3) break;
    if (gain > 0 && gain < 1e-7 * before) break;
  }
  fit.iterations = it;

  // Posterior covariance: the inverse of the Schur complement at the optimum.
  Problem::Normal n;
  pb.normal(n);
  MatP s = n.hth;
  for (size_t i = 0; i < pb.obs.size(); ++i)
    for (int f = 0; f < 5; ++f) {
      Eigen::Matrix4d a = n.a[i][f];
      a.diagonal().array() += 1e-9;
      s -= n.b[i][f].transpose() * a.inverse() * n.b[i][f];
    }
  const MatP cov = s.ldlt().solve(MatP::Identity());
  fit.theta.assign(pb.theta.data(), pb.theta.data() + kParams);
  fit.cov.assign(cov.data(), cov.data() + kParams * kParams);  // symmetric: row- and column-major agree
  for (int k = 0; k < kParams; ++k) {
    auto& p = fit.params[static_cast<size_t>(k)];
    p.value = pb.theta[k];
    p.sd = std::sqrt(std::max(0.0, cov(k, k)));
    p.constrained = p.prior_sd > 1e-5 && p.sd < 0.5 * p.prior_sd;  // a prior that narrow holds it: not the take's doing
  }
  // Derived measures, their prior and posterior spread through the Jacobian at the fit.
  auto measures = [&opt](const VecP& th) {
    const HandParams h = right_hand_of(th.data(), opt.marker_radius);
    std::array<double, 8> m{};
    for (int f = 0; f < kFingers; ++f) m[static_cast<size_t>(f)] = h.seg[f][0] + h.seg[f][1] + h.seg[f][2];
    m[5] = h.hand_length;
    m[6] = (h.base[1] - h.base[4]).norm();
    m[7] = (h.base[0] - h.base[2]).norm();
    return m;
  };
  const auto m0 = measures(pb.theta);
  Eigen::Matrix<double, 8, kParams> jm;
  for (int k = 0; k < kParams; ++k) {
    VecP t = pb.theta;
    t[k] += 1e-6;
    const auto m1 = measures(t);
    for (int r = 0; r < 8; ++r) jm(r, k) = (m1[static_cast<size_t>(r)] - m0[static_cast<size_t>(r)]) / 1e-6;
  }
  const Eigen::Matrix<double, 8, 8> post = jm * cov * jm.transpose();
  const Eigen::Matrix<double, 8, 8> prior = jm * pb.sd.cwiseAbs2().asDiagonal() * jm.transpose();
  const auto m_prior = measures(pb.mean);
  for (int r = 0; r < 8; ++r) {
    const std::string name = r < 5 ? "finger_length_" + std::string(finger_name(r)) : r == 5 ? "hand_length" : r == 6 ? "knuckle_span" : "thumb_base_to_middle_knuckle";
    HandFit::Param p{name, "m", m_prior[static_cast<size_t>(r)], std::sqrt(prior(r, r)), m0[static_cast<size_t>(r)], std::sqrt(std::max(0.0, post(r, r))), false};
    p.constrained = p.sd < 0.5 * p.prior_sd;
    fit.measures.push_back(p);
  }
  fit.hand = right_hand_of(pb.theta.data(), opt.marker_radius);
  fit.hand.side = side;
  const Mat3 r = rotation_of(&pb.theta[kMountRot]);
  const Vec3 t(pb.theta[kMountT], pb.theta[kMountT + 1], pb.theta[kMountT + 2]);
  // Model: p_given = r p_fitted + t, so p_fitted = r^T (p_given - t).
  fit.correction.q = Quat(r.transpose());
  fit.correction.t = -(r.transpose() * t);
  std::vector<double> res;
  const HandParams h = right_hand_of(pb.theta.data(), opt.marker_radius);
  double ss = 0;
  for (size_t i = 0; i < pb.obs.size(); ++i) {
    for (int f = 0; f < 5; ++f) {
      const double d = (Problem::tip(h, r, t, pb.q[i], f) - pb.obs[i][f]).norm();
      res.push_back(d);
      ss += d * d;
    }
  }
  fit.rms_m = std::sqrt(ss / static_cast<double>(res.size()));
  std::nth_element(res.begin(), res.begin() + static_cast<long>(res.size() / 2), res.end());
  fit.median_m = res[res.size() / 2];
  fit.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return fit;
}

std::string hand_fit_to_json(const HandFit& fit) {
  nlohmann::json j;
  j["format"] = "fingertrack-hand-fit-1";
  j["hand"] = nlohmann::json::parse(hand_to_json(fit.hand));
  nlohmann::json ps = nlohmann::json::array();
  for (const auto& p : fit.params)
    ps.push_back({{"name", p.name}, {"unit", p.unit}, {"prior_mean", p.prior_mean}, {"prior_sd", p.prior_sd}, {"value", p.value}, {"sd", p.sd},
                  {"constrained", p.constrained}});
  j["parameters"] = ps;
  nlohmann::json ms = nlohmann::json::array();
  for (const auto& p : fit.measures)
    ms.push_back({{"name", p.name}, {"unit", p.unit}, {"prior_mean", p.prior_mean}, {"prior_sd", p.prior_sd}, {"value", p.value}, {"sd", p.sd},
                  {"constrained", p.constrained}});
  j["measures"] = ms;
  j["not_fitted"] = {"the split of each finger's length between its phalanges (population proportions)",
                     "soft tissue between bones and markers (population mean)", "the wrist (not seen by the tips)",
                     "the markers' diameter (given: adapt --marker-diameter, 4 mm unless said; hand.marker_radius_m)"};
  j["theta"] = fit.theta;
  j["covariance"] = fit.cov;
  j["mount_correction"] = {{"q_xyzw", {fit.correction.q.x(), fit.correction.q.y(), fit.correction.q.z(), fit.correction.q.w()}},
                           {"t", {fit.correction.t.x(), fit.correction.t.y(), fit.correction.t.z()}},
                           {"frame", "p_fitted = correction * p_given, right-hand frame (a left hand mirrored z -> -z)"}};
  j["residual_m"] = {{"rms", fit.rms_m}, {"median", fit.median_m}};
  j["frames"] = {{"given", fit.frames_given}, {"used", fit.frames_used}};
  j["iterations"] = fit.iterations;
  j["seconds"] = fit.seconds;
  return j.dump(1);
}

}  // namespace ft::sim
