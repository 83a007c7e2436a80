#include "fingertrack/sim/hand_model.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace ft::sim {

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;

Mat3 rx(double a) { return Eigen::AngleAxisd(a, Vec3::UnitX()).toRotationMatrix(); }
Mat3 ry(double a) { return Eigen::AngleAxisd(a, Vec3::UnitY()).toRotationMatrix(); }
Mat3 rz(double a) { return Eigen::AngleAxisd(a, Vec3::UnitZ()).toRotationMatrix(); }

// Fractions of hand length; see docs/hand-model.md for their sources.
constexpr double kWristToMcp3 = 0.470;
constexpr double kDorsalDepthMid = 0.052;  // dorsal skin to joint-centre plane at mid-palm
constexpr std::array<std::array<double, 3>, kFingers> kSeg{{{0.235, 0.170, 0.150},
                                                             {0.232, 0.135, 0.108},
                                                             {0.255, 0.157, 0.118},
                                                             {0.238, 0.151, 0.108},
                                                             {0.184, 0.108, 0.097}}};
// Base joint centres relative to the middle MCP (x distal, y dorsal, z ulnar); thumb: CMC relative to the wrist.
constexpr std::array<std::array<double, 3>, kFingers> kBase{{{0.110, -0.025, -0.095},
                                                              {-0.010, -0.003, -0.105},
                                                              {0.0, 0.0, 0.0},
                                                              {-0.025, -0.004, 0.095},
                                                              {-0.070, -0.012, 0.180}}};
constexpr std::array<double, kFingers> kSplayDeg{0, -6, 0, 5, 12};
constexpr std::array<std::array<double, kLevels>, kFingers> kSkin{{{0.060, 0.040, 0.030, 0.025},
                                                                   {0.050, 0.035, 0.027, 0.022},
                                                                   {0.050, 0.035, 0.027, 0.022},
                                                                   {0.048, 0.034, 0.026, 0.021},
                                                                   {0.045, 0.031, 0.024, 0.020}}};
constexpr double kThumbYawDeg = 40, kThumbPitchDeg = 3, kThumbRollDeg = -80;

// Sign that turns "abduction away from the middle finger" into rotation towards +z (ulnar).
constexpr std::array<double, kFingers> kAbdSign{0, -1, 1, 1, 1};

JointLimits make_limits() {
  JointLimits l;
  auto set = [&](int f, int k, double lo, double hi) {
    l.lo[dof_index(f, k)] = lo * kDeg;
    l.hi[dof_index(f, k)] = hi * kDeg;
  };
  set(0, 0, -15, 50);  // thumb CMC flexion
  set(0, 1, 0, 70);    // thumb CMC palmar abduction
  set(0, 2, -10, 60);  // thumb MCP
  set(0, 3, -20, 80);  // thumb IP
  const std::array<double, kFingers> abd_lo{0, -15, -15, -15, -10}, abd_hi{0, 20, 15, 15, 25};
  for (int f = 1; f < kFingers; ++f) {
    set(f, 0, -20, 90);
    set(f, 1, abd_lo[f], abd_hi[f]);
    set(f, 2, 0, 110);
    set(f, 3, -5, 90);
  }
  return l;
}
}  // namespace

std::string dof_name(int i) {
  static constexpr std::array<std::string_view, 4> thumb{"CMC_flex", "CMC_abd", "MCP_flex", "IP_flex"};
  static constexpr std::array<std::string_view, 4> finger{"MCP_flex", "MCP_abd", "PIP_flex", "DIP_flex"};
  const int f = i / kDofPerFinger, k = i % kDofPerFinger;
  return std::string(finger_name(f)) + "_" + std::string(f == 0 ? thumb[k] : finger[k]);
}

const JointLimits& joint_limits() {
  static const JointLimits l = make_limits();
  return l;
}

Dof apply_couplings(const Dof& in) {
  const auto& lim = joint_limits();
  Dof q = in;
  for (int i = 0; i < kDof; ++i) q[i] = std::clamp(q[i], lim.lo[i], lim.hi[i]);
  // Ring and pinky (and middle) share flexor and extensor slips: limit how far apart they go.
  auto pull = [&](int a, int b, int k, double max_deg) {
    double& qa = q[dof_index(a, k)];
    double& qb = q[dof_index(b, k)];
    const double d = qa - qb, m = max_deg * kDeg;
    if (std::abs(d) > m) {
      const double excess = (std::abs(d) - m) * (d > 0 ? 1 : -1) / 2;
      qa -= excess;
      qb += excess;
    }
  };
  for (int pass = 0; pass < 3; ++pass) {
    pull(3, 4, 0, 35);
    pull(3, 2, 0, 45);
    pull(3, 4, 2, 50);
    pull(3, 2, 2, 60);
  }
  for (int f = 1; f < kFingers; ++f) {
    // DIP follows PIP: theta_DIP ~ 2/3 theta_PIP, within a band.
    const double pip = q[dof_index(f, 2)];
    double& dip = q[dof_index(f, 3)];
    dip = std::clamp(dip, 2.0 / 3.0 * pip - 15 * kDeg, 2.0 / 3.0 * pip + 10 * kDeg);
    // Collateral ligaments tighten in flexion: abduction range narrows.
    const double flex = std::clamp(q[dof_index(f, 0)], 0.0, std::numbers::pi / 2);
    const double scale = 1.0 - 0.7 * flex / (std::numbers::pi / 2);
    double& abd = q[dof_index(f, 1)];
    abd = std::clamp(abd, lim.lo[dof_index(f, 1)] * scale, lim.hi[dof_index(f, 1)] * scale);
  }
  for (int i = 0; i < kDof; ++i) q[i] = std::clamp(q[i], lim.lo[i], lim.hi[i]);
  return q;
}

HandParams nominal_hand(double L, Side side, double marker_radius) {
  HandParams h;
  h.marker_radius = marker_radius;
  h.hand_length = L;
  h.side = side;
  const double a = kWristToMcp3 * L;
  const double depth = 0.015 + kDorsalDepthMid * L;
  h.wrist = Vec3(-a / 2, -depth, 0);
  const Vec3 mcp3(a / 2, -depth, 0);
  for (int f = 0; f < kFingers; ++f) {
    const Vec3 off(kBase[f][0] * L, kBase[f][1] * L, kBase[f][2] * L);
    h.base[f] = (f == 0 ? h.wrist : mcp3) + off;
    for (int k = 0; k < 3; ++k) h.seg[f][k] = kSeg[f][k] * L;
    h.splay[f] = kSplayDeg[f] * kDeg;
    for (int k = 0; k < kLevels; ++k) h.skin[f][k] = kSkin[f][k] * L;
  }
  h.thumb_yaw = kThumbYawDeg * kDeg;
  h.thumb_pitch = kThumbPitchDeg * kDeg;
  h.thumb_roll = kThumbRollDeg * kDeg;
  // Four markers on a plate 15 mm above the back of the hand, asymmetric so that
  // the pose is unambiguous (as Motive requires).
  const double s = L / 0.19;
  h.body_markers = {{"Marker1", Vec3(0.028, 0.000, -0.014) * s},
                    {"Marker2", Vec3(-0.024, 0.000, -0.019) * s},
                    {"Marker3", Vec3(-0.016, 0.004, 0.021) * s},
                    {"Marker4", Vec3(0.016, 0.008, 0.024) * s}};
  return h;
}

void check_marker_radius(double radius, const std::string& who) {
  if (!(radius > 0 && radius < 0.025))
    throw std::invalid_argument(who + ": marker radius " + std::to_string(radius) + " m; expected 0 to 0.025 m");
}

HandParams sample_hand(std::mt19937_64& rng, const PopulationOptions& opt) {
  check_marker_radius(opt.marker_diameter / 2, "sample_hand (half the marker diameter)");
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> n01(0, 1);
  double L;
  std::string group;
  const double r = u(rng);
  // Adult hand length ~190 (sd 10) mm men, ~175 (sd 9) mm women (Pheasant & Haslegrave, Bodyspace).
  if (r < 0.15) {
    group = "child";
    L = 0.14 + 0.03 * u(rng);
  } else if (r < 0.55) {
    group = "adult female";
    L = 0.175 + 0.009 * n01(rng);
  } else if (r < 0.95) {
    group = "adult male";
    L = 0.190 + 0.010 * n01(rng);
  } else {
    group = "large adult";
    L = 0.20 + 0.03 * u(rng);
  }
  if (opt.fixed_length > 0) L = opt.fixed_length;
  L = std::clamp(L, opt.min_length, opt.max_length);
  const Side side = opt.side ? *opt.side : (u(rng) < 0.5 ? Side::Right : Side::Left);
  HandParams h = nominal_hand(L, side);
  h.group = group;
  // Individual variation: proportions (~3.5 %), spacing (~6 %), thumb placement, soft tissue.
  const Vec3 mcp3 = h.base[2];
  const double palm = std::exp(0.03 * n01(rng));
  const double spacing = 1.0 + 0.06 * n01(rng);
  for (int f = 0; f < kFingers; ++f) {
    for (int k = 0; k < 3; ++k) h.seg[f][k] *= std::exp(0.035 * n01(rng));
    for (int k = 0; k < kLevels; ++k) h.skin[f][k] *= std::exp(0.10 * n01(rng));
    if (f == 0) {
      h.base[0] += Vec3(n01(rng), n01(rng), n01(rng)) * (0.01 * L);
    } else if (f != 2) {
      Vec3 off = h.base[f] - mcp3;
      off.z() *= spacing * (1.0 + 0.03 * n01(rng));
      off.x() += 0.008 * L * n01(rng);
      h.base[f] = mcp3 + off;
    }
    h.splay[f] += 2.0 * kDeg * n01(rng);
  }
  // Palm length moves the finger bases along x relative to the wrist.
  const double dx = (palm - 1.0) * kWristToMcp3 * L;
  for (int f = 1; f < kFingers; ++f) h.base[f].x() += dx / 2;
  h.wrist.x() -= dx / 2;
  h.thumb_yaw += 4.0 * kDeg * n01(rng);
  h.thumb_pitch += 4.0 * kDeg * n01(rng);
  h.opposition *= std::exp(0.15 * n01(rng));
  h.marker_radius = opt.marker_diameter / 2;  // a lab's choice, not the person's: no draw
  if (opt.mount_offset > 0 || opt.mount_rotation > 0) {
    const Vec3 axis = Vec3(n01(rng), n01(rng), n01(rng)).normalized();
    h.hand_T_body.q = Quat(Eigen::AngleAxisd(opt.mount_rotation * n01(rng), axis));
    h.hand_T_body.t = Vec3(n01(rng), n01(rng), n01(rng)) * opt.mount_offset;
  }
  return h;
}

namespace {
// Segment orientations (right hand) of the three segments distal of each finger base.
void chain_frames(const HandParams& h, const Dof& q, int f, std::array<Mat3, 3>& seg) {
  if (f == 0) {
    const double flex = q[dof_index(0, 0)], abd = q[dof_index(0, 1)];
    const Mat3 rest = ry(h.thumb_yaw) * rz(-h.thumb_pitch) * rx(h.thumb_roll);
    // Opposition: the metacarpal pronates as it flexes and abducts (saddle joint).
    seg[0] = rest * rz(-flex) * ry(abd) * rx(-h.opposition * (flex + abd));
  } else {
    seg[0] = ry(-h.splay[f]) * ry(-kAbdSign[f] * q[dof_index(f, 1)]) * rz(-q[dof_index(f, 0)]);
  }
  seg[1] = seg[0] * rz(-q[dof_index(f, 2)]);
  seg[2] = seg[1] * rz(-q[dof_index(f, 3)]);
}
}  // namespace

void forward_kinematics(const HandParams& h, const Dof& q, HandState& out) {
  const bool left = h.side == Side::Left;
  for (int f = 0; f < kFingers; ++f) {
    std::array<Mat3, 3> seg;
    chain_frames(h, q, f, seg);
    Vec3 p = h.base[f];
    for (int k = 0; k < kLevels; ++k) {
      const int j = joint_index(f, k);
      const Mat3& r = seg[std::min(k, 2)];
      out.joint[j] = left ? mirror_z(p) : p;
      out.frame[j] = left ? mirror_z(r) : r;
      if (k < 3) p += r.col(0) * h.seg[f][k];
    }
  }
  out.wrist = left ? mirror_z(h.wrist) : h.wrist;
}

std::array<Mat3, kJoints> local_rotations(const HandParams& h, const Dof& q) {
  std::array<Mat3, kJoints> out;
  const bool left = h.side == Side::Left;
  for (int f = 0; f < kFingers; ++f) {
    std::array<Mat3, 3> seg;
    chain_frames(h, q, f, seg);
    std::array<Mat3, 3> local{seg[0], seg[0].transpose() * seg[1], seg[1].transpose() * seg[2]};
    for (int k = 0; k < 3; ++k) out[joint_index(f, k)] = left ? mirror_z(local[k]) : local[k];
    out[joint_index(f, 3)] = Mat3::Identity();
  }
  return out;
}

int flexion_dof(int joint) {
  const int f = joint_finger(joint), l = joint_level(joint);
  static constexpr std::array<int, kLevels> k{0, 2, 3, -1};
  return k[l] < 0 ? -1 : dof_index(f, k[l]);
}

namespace {
// The skin marker of level k of finger f over centres p with segment frames r (skin_markers' rule).
Vec3 skin_marker(const HandParams& h, int f, int k, const std::array<Vec3, kLevels>& p, const std::array<Mat3, kLevels>& r, double slide) {
  const double lift = h.skin[f][k] + h.marker_radius;
  if (k == kTipLevel) {
    // On the nail: over the distal phalanx, 60 % of the way from DIP (IP) to the tip.
    const Vec3 base = p[2] + 0.6 * (p[3] - p[2]);
    return base + r[k].col(1) * lift + r[k].col(0) * slide;
  }
  // Over a joint the dorsal skin lies along the bisector of the neighbouring segments.
  const Vec3 hand_dorsal = Vec3::UnitY();  // the same mirrored
  const Vec3 prox = k == 0 ? (f == 0 ? Vec3(r[k].col(1)) : hand_dorsal) : Vec3(r[k - 1].col(1));
  Vec3 dorsal = (prox + r[k].col(1)).normalized();
  if (!finite(dorsal)) dorsal = r[k].col(1);
  return p[k] + dorsal * lift + r[k].col(0) * slide;
}
}  // namespace

void finger_points(const HandParams& h, const Dof& q, int f, std::array<Vec3, kLevels>& centres, std::array<Vec3, kLevels>& markers) {
  const bool left = h.side == Side::Left;
  std::array<Mat3, 3> seg;
  chain_frames(h, q, f, seg);
  std::array<Mat3, kLevels> r;
  Vec3 p = h.base[f];
  for (int k = 0; k < kLevels; ++k) {
    const Mat3& rk = seg[std::min(k, 2)];
    centres[k] = left ? mirror_z(p) : p;
    r[k] = left ? mirror_z(rk) : rk;
    if (k < 3) p += rk.col(0) * h.seg[f][k];
  }
  for (int k = 0; k < kLevels; ++k) {
    const int d = flexion_dof(joint_index(f, k));
    markers[k] = skin_marker(h, f, k, centres, r, d < 0 ? 0.0 : flexion_slide(q[d]));
  }
}

void skin_markers(const HandParams& h, const HandState& s, const std::array<double, kJoints>& slide,
                  std::array<Vec3, kJoints>& out) {
  for (int f = 0; f < kFingers; ++f) {
    std::array<Vec3, kLevels> p;
    std::array<Mat3, kLevels> r;
    for (int k = 0; k < kLevels; ++k) p[k] = s.joint[joint_index(f, k)], r[k] = s.frame[joint_index(f, k)];
    for (int k = 0; k < kLevels; ++k) out[joint_index(f, k)] = skin_marker(h, f, k, p, r, slide[joint_index(f, k)]);
  }
}

double solve_thumb_to(const HandParams& h, Dof& q, const Vec3& target) {
  const auto& lim = joint_limits();
  HandState s;
  auto tip = [&](const Dof& d) {
    forward_kinematics(h, d, s);
    return s.joint[joint_index(0, kTipLevel)];
  };
  for (int it = 0; it < 60; ++it) {
    const Vec3 e = target - tip(q);
    if (e.norm() < 1e-5) break;
    Eigen::Matrix<double, 3, 4> jac;
    for (int k = 0; k < 4; ++k) {
      Dof d = q;
      d[k] += 1e-5;
      jac.col(k) = (tip(d) - tip(q)) / 1e-5;
    }
    const double lambda = 1e-4;
    const Eigen::Vector4d step =
        jac.transpose() * (jac * jac.transpose() + lambda * Mat3::Identity()).ldlt().solve(e);
    for (int k = 0; k < 4; ++k) q[k] = std::clamp(q[k] + 0.7 * step[k], lim.lo[k], lim.hi[k]);
  }
  return (target - tip(q)).norm();
}

double fingertip_radius(const HandParams& h, int finger) { return 1.5 * h.skin[finger][kTipLevel]; }

namespace {
// Closest distance between segments p0-p1 and q0-q1 (Ericson, Real-Time Collision Detection 5.1.9).
double segment_distance(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1) {
  const Vec3 d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  double s = 0, t = 0;
  if (a < 1e-18 && e < 1e-18) return r.norm();
  if (a < 1e-18) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e < 1e-18) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2), denom = a * e - b * b;
      s = denom > 1e-18 ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1) {
        t = 1;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  return ((p0 + d1 * s) - (q0 + d2 * t)).norm();
}

// The capsule's axis: from the DIP (thumb: IP) to the fingertip's end less the radius (the cap).
std::pair<Vec3, Vec3> fingertip_axis(const HandParams& h, const HandState& s, int f) {
  const Vec3 a = s.joint[joint_index(f, 2)], b = s.joint[joint_index(f, kTipLevel)];
  const double len = (b - a).norm(), r = fingertip_radius(h, f);
  return {a, len > r ? Vec3(b - (b - a) * (r / len)) : a};
}

// The joints that move finger f's tip in separate_fingertips, with how much the DIP follows.
struct Control {
  int dof;
  int follower = -1;  // the DIP, moved by 2/3 of the PIP's step (the coupling's centre)
};
// Writes finger f's controls at out, returns how many.
int controls_of(int f, Control* out) {
  if (f == 0) {
    for (int k = 0; k < 4; ++k) out[k] = {dof_index(0, k)};
    return 4;
  }
  out[0] = {dof_index(f, 0)};
  out[1] = {dof_index(f, 1)};
  out[2] = {dof_index(f, 2), dof_index(f, 3)};
  return 3;
}
}  // namespace

double fingertip_overlap(const HandParams& h, const HandState& s, int a, int b) {
  const auto [a0, a1] = fingertip_axis(h, s, a);
  const auto [b0, b1] = fingertip_axis(h, s, b);
  return fingertip_radius(h, a) + fingertip_radius(h, b) - segment_distance(a0, a1, b0, b1);
}

FingertipOverlap deepest_fingertip_overlap(const HandParams& h, const HandState& s) {
  FingertipOverlap d{-std::numeric_limits<double>::infinity(), -1, -1};
  for (int a = 0; a < kFingers; ++a)
    for (int b = a + 1; b < kFingers; ++b)
      if (const double o = fingertip_overlap(h, s, a, b); o > d.depth) d = {o, a, b};
  return d;
}

Dof separate_fingertips(const HandParams& h, const Dof& in) {
  Dof q = in;
  HandState s;
  forward_kinematics(h, q, s);
  // A few Gauss-Newton steps on the deepest overlap each: a step is the least-norm change of
  // the two fingers' joints that removes it to first order (a touch, and a hair more so that
  // the next pair's step does not bring it back at once).
  for (int it = 0; it < 12; ++it) {
    const auto [worst, pa, pb] = deepest_fingertip_overlap(h, s);
    if (worst <= 1e-5) break;
    std::array<Control, 8> c;
    int n = controls_of(pa, c.data());
    n += controls_of(pb, c.data() + n);
    std::array<double, 8> g{};
    double g2 = 0;
    HandState sd;
    for (int k = 0; k < n; ++k) {
      Dof d = q;
      const double eps = 1e-4;
      d[c[k].dof] += eps;
      if (c[k].follower >= 0) d[c[k].follower] += 2.0 / 3.0 * eps;
      forward_kinematics(h, d, sd);
      g[k] = (fingertip_overlap(h, sd, pa, pb) - worst) / eps;
      g2 += g[k] * g[k];
    }
    if (g2 < 1e-12) break;
    const double step = -(worst + 2e-5) / g2;
    for (int k = 0; k < n; ++k) {
      q[c[k].dof] += step * g[k];
      if (c[k].follower >= 0) q[c[k].follower] += 2.0 / 3.0 * step * g[k];
    }
    q = apply_couplings(q);  // within the limits (it clamps first) and the couplings
    forward_kinematics(h, q, s);
  }
  return q;
}

}  // namespace ft::sim
