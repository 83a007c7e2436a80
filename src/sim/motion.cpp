#include "fingertrack/sim/motion.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include "fingertrack/core/topology.h"
#include "fingertrack/sim/grasps.h"
#include "fingertrack/sim/poses.h"

namespace ft::sim {

double minimum_jerk(double t) {
  t = std::clamp(t, 0.0, 1.0);
  return t * t * t * (10 - 15 * t + 6 * t * t);
}

namespace {
constexpr double kDeg = M_PI / 180.0;

// Sum of two sinusoids per channel in the 8-12 Hz band with slowly varying amplitude.
struct Tremor {
  std::array<double, 2> f{}, ph{};
  double amp = 0;
  double at(double t) const { return amp * (std::sin(2 * M_PI * f[0] * t + ph[0]) + 0.6 * std::sin(2 * M_PI * f[1] * t + ph[1])) / 1.6; }
};

// An orientation a person would hold a hand in: any heading, palm mostly down or
// sideways, rarely up.
Quat random_orientation(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  const double yaw = M_PI * u(rng);
  const double pitch = 40 * kDeg * u(rng);
  const double roll = 100 * kDeg * u(rng);
  // World is y-up; the hand's x points along the heading, its y (dorsal) up at roll 0.
  return Quat(Eigen::AngleAxisd(yaw, Vec3::UnitY()) * Eigen::AngleAxisd(pitch, Vec3::UnitZ()) *
              Eigen::AngleAxisd(roll, Vec3::UnitX()));
}

// The protocol from the hand's key-pose library (generate_motion has it already).
std::vector<ScriptedTarget> protocol_of(const std::vector<KeyPose>& lib) {
  auto pose = [&](const char* name) { return find_key_pose(lib, name)->q; };
  const Dof flat = pose("flat"), fist = pose("fist");
  std::vector<ScriptedTarget> s = {{"flat", flat, 0.6, 1.5}, {"spread", pose("spread"), 0.5, 1.5}, {"flat", flat, 0.5, 0.3},
                                   {"fist", fist, 0.6, 1.0}, {"flat", flat, 0.6, 0.5}};
  // The knuckles bent with the fingers straight: the tips then swing on circles about the
  // knuckles, which a shorter finger on a knuckle farther out cannot follow (docs/adapt.md).
  Dof table = flat;
  for (int f = 1; f < kFingers; ++f) table[dof_index(f, 0)] = 80 * kDeg;
  s.push_back({"knuckles bent", apply_couplings(table), 0.6, 0.6});
  s.push_back({"flat", flat, 0.6, 0.3});
  // The middle and end joints bent with the knuckles straight: the tips swing about the PIPs.
  // That would show how a finger splits into its phalanges, which the fit keeps at the
  // population's (the tips did not narrow it even so: docs/adapt.md, "The recording protocol").
  s.push_back({"hook", pose("hook"), 0.6, 0.6});
  s.push_back({"flat", flat, 0.6, 0.3});
  for (int f = 0; f < kFingers; ++f) {
    const std::string name(finger_name(f));
    Dof curled = flat;
    for (int k = 0; k < 4; ++k) curled[dof_index(f, k)] = fist[dof_index(f, k)];
    if (f > 0) {
      Dof bent = flat;
      bent[dof_index(f, 0)] = 80 * kDeg;
      s.push_back({name + " bent at the knuckle", apply_couplings(bent), 0.5, 0.2});
    } else {  // the thumb straight, swung out from the palm and then across it at its base
      Dof out = flat, across = flat;
      out[dof_index(0, 1)] = 60 * kDeg;
      across[dof_index(0, 0)] = 45 * kDeg;
      across[dof_index(0, 1)] = 30 * kDeg;
      s.push_back({"Thumb out", apply_couplings(out), 0.5, 0.2});
      s.push_back({"Thumb across", apply_couplings(across), 0.5, 0.2});
    }
    s.push_back({name + " curled", apply_couplings(curled), 0.4, 0.2});
    s.push_back({"flat", flat, 0.5, 0.1});
  }
  for (const char* p : {"pinch_index", "pinch_middle", "pinch_ring", "pinch_pinky"}) s.push_back({p, pose(p), 0.6, 0.6});
  return s;
}
}  // namespace

std::vector<ScriptedTarget> adapt_protocol(const HandParams& h) { return protocol_of(key_poses(h)); }

Motion generate_motion(const HandParams& h, const MotionOptions& opt, const SimProgress& progress) {
  std::mt19937_64 rng(opt.seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> n01(0, 1);
  const auto lib = key_poses(h);
  const size_t n = static_cast<size_t>(std::llround(opt.seconds * opt.rate));
  Motion m;
  m.rate = opt.rate;
  m.q.resize(n);
  m.world_T_hand.resize(n);
  m.target.resize(n);

  auto log_uniform = [&](double lo, double hi) { return lo * std::pow(hi / lo, u(rng)); };
  const KeyPose* hold = opt.hold_pose.empty() ? nullptr : find_key_pose(lib, opt.hold_pose);
  if (!opt.hold_pose.empty() && !hold) throw std::invalid_argument("unknown key pose '" + opt.hold_pose + "'");
  if (hold && opt.protocol) throw std::invalid_argument("a held key pose and the protocol exclude each other");
  const std::vector<ScriptedTarget> script = opt.protocol ? protocol_of(lib) : std::vector<ScriptedTarget>{};
  size_t scripted = 0;  // the script's targets used
  auto pick_target = [&](std::string& name) {
    if (hold) {  // held again and again, never quite the same
      name = hold->name;
      Dof q = hold->q;
      for (auto& v : q) v += 1 * kDeg * n01(rng);
      return apply_couplings(q);
    }
    if (opt.grasp_share > 0 && u(rng) < opt.grasp_share) {
      const Grasp g = random_grasp(h, rng);
      name = "grasp " + g.name;
      return g.q;
    }
    if (u(rng) < opt.key_pose_share) {
      const auto& k = lib[static_cast<size_t>(u(rng) * lib.size()) % lib.size()];
      name = k.name;
      Dof q = k.q;
      for (auto& v : q) v += 3 * kDeg * n01(rng);  // nobody makes the same pose twice
      return apply_couplings(q);
    }
    name = "random";
    return random_pose(rng);
  };

  // Finger timeline.
  const KeyPose* start = hold ? hold : find_key_pose(lib, "relaxed");
  Dof cur = start ? start->q : lib[2].q;
  size_t f = 0;
  while (f < n) {
    std::string next_name;
    const ScriptedTarget* step = scripted < script.size() ? &script[scripted++] : nullptr;
    Dof next;
    if (step) {  // as a person follows instructions: never exactly the pose
      next_name = step->name;
      next = step->q;
      for (auto& v : next) v += 2 * kDeg * n01(rng);
      next = apply_couplings(next);
    } else {
      next = pick_target(next_name);
    }
    const double dur = step ? step->transition : log_uniform(opt.min_transition, opt.max_transition);
    const size_t nt = std::max<size_t>(1, static_cast<size_t>(dur * opt.rate));
    for (size_t i = 0; i < nt && f < n; ++i, ++f) {
      const double s = minimum_jerk(static_cast<double>(i + 1) / nt);
      for (int d = 0; d < kDof; ++d) m.q[f][d] = cur[d] + s * (next[d] - cur[d]);
      m.target[f] = next_name;
    }
    const double max_hold = next_name.rfind("grasp ", 0) == 0 ? std::max(opt.max_hold, opt.grasp_hold) : opt.max_hold;
    const size_t nh = static_cast<size_t>(opt.rate * (step ? step->hold : opt.min_hold + (max_hold - opt.min_hold) * u(rng)));
    for (size_t i = 0; i < nh && f < n; ++i, ++f) {
      m.q[f] = next;
      m.target[f] = next_name;
    }
    cur = next;
  }

  // Tremor and slow postural drift on every joint.
  std::array<Tremor, kDof> tremor;
  for (auto& t : tremor) {
    t.f = {8 + 4 * u(rng), 8 + 4 * u(rng)};
    t.ph = {2 * M_PI * u(rng), 2 * M_PI * u(rng)};
    t.amp = opt.tremor_deg * kDeg * (0.6 + 0.8 * u(rng));
  }
  // Postural drift: white noise through two first-order low-passes (smooth, ~0.7 degree sd).
  std::array<double, kDof> drift1{}, drift2{};
  const double dt = 1.0 / opt.rate, tau = 0.5, drift_sd = opt.drift_deg * kDeg;
  const double a = std::exp(-dt / tau), b = 2.0 * drift_sd * std::sqrt(1 - a * a);
  for (size_t i = 0; i < n; ++i) {
    if (progress && i % 4096 == 0) progress("motion", i, n);
    const double t = i * dt;
    for (int d = 0; d < kDof; ++d) {
      drift1[d] = a * drift1[d] + b * n01(rng);
      drift2[d] = a * drift2[d] + (1 - a) * drift1[d];
      m.q[i][d] += tremor[d].at(t) + drift2[d];
    }
    m.q[i] = apply_couplings(m.q[i]);
  }

  // Fingertips that meet push each other aside instead of passing through. Frame by frame, from
  // the last frame's correction fading out (so the side a fingertip met the other from is kept
  // however deep the planned path goes, and a finger returns to its path smoothly once clear).
  if (opt.fingertip_contact) {
    Dof offset{};
    const double fade = std::exp(-dt / std::max(opt.contact_release_s, dt));
    for (size_t i = 0; i < n; ++i) {
      if (progress && i % 4096 == 0) progress("contacts", i, n);
      const Dof planned = m.q[i];
      Dof start = planned;
      for (int d = 0; d < kDof; ++d) start[d] += fade * offset[d];
      m.q[i] = separate_fingertips(h, apply_couplings(start));
      double largest = 0;
      for (int d = 0; d < kDof; ++d) largest = std::max(largest, std::abs(offset[d] = m.q[i][d] - planned[d]));
      if (largest < 1e-6) offset = Dof{};  // faded out: the planned path exactly again
    }
  }

  // The whole hand: minimum-jerk moves between places and orientations in the volume.
  auto random_place = [&]() {
    return Vec3(opt.volume_centre.x() + opt.volume_half_size.x() * (2 * u(rng) - 1),
                opt.volume_centre.y() + opt.volume_half_size.y() * (2 * u(rng) - 1),
                opt.volume_centre.z() + opt.volume_half_size.z() * (2 * u(rng) - 1));
  };
  Vec3 p0 = random_place();
  Quat q0 = random_orientation(rng);
  f = 0;
  while (f < n) {
    const Vec3 p1 = p0 + 0.6 * (random_place() - p0);  // people wander, not teleport
    const Quat q1 = q0.slerp(0.7, random_orientation(rng));
    const double dur = 0.8 + 1.4 * u(rng);
    const size_t nt = std::max<size_t>(1, static_cast<size_t>(dur * opt.rate));
    for (size_t i = 0; i < nt && f < n; ++i, ++f) {
      const double s = minimum_jerk(static_cast<double>(i + 1) / nt);
      m.world_T_hand[f].t = p0 + s * (p1 - p0);
      m.world_T_hand[f].q = q0.slerp(s, q1);
    }
    const size_t nh = static_cast<size_t>(opt.rate * 0.15 * u(rng));
    for (size_t i = 0; i < nh && f < n; ++i, ++f) m.world_T_hand[f] = {q1, p1};
    p0 = p1;
    q0 = q1;
  }
  // Arm tremor on the whole hand: ~0.05 mm and ~0.02 degree.
  Tremor tx, rxt;
  tx.f = {8 + 4 * u(rng), 8 + 4 * u(rng)};
  tx.ph = {2 * M_PI * u(rng), 2 * M_PI * u(rng)};
  tx.amp = 0.00005;
  rxt = tx;
  rxt.ph = {2 * M_PI * u(rng), 2 * M_PI * u(rng)};
  rxt.amp = 0.02 * kDeg;
  const Vec3 taxis = Vec3(n01(rng), n01(rng), n01(rng)).normalized();
  const Vec3 raxis = Vec3(n01(rng), n01(rng), n01(rng)).normalized();
  for (size_t i = 0; i < n; ++i) {
    const double t = i * dt;
    m.world_T_hand[i].t += taxis * tx.at(t);
    m.world_T_hand[i].q = (m.world_T_hand[i].q * Quat(Eigen::AngleAxisd(rxt.at(t), raxis))).normalized();
  }
  return m;
}

}  // namespace ft::sim
