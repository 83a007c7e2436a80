#include "fingertrack/sim/grasps.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ft::sim {

namespace {
constexpr double kDeg = M_PI / 180.0;

// An object as a signed distance (positive outside) and its outward normal.
struct Object {
  enum Kind { Cylinder, Sphere } kind = Cylinder;
  Vec3 c{0, 0, 0};  // centre, or a point of the axis
  Vec3 u{0, 0, 1};  // axis direction (cylinder)
  double r = 0.02;
  double dist(const Vec3& p) const {
    const Vec3 d = p - c;
    return (kind == Sphere ? d : Vec3(d - d.dot(u) * u)).norm() - r;
  }
  Vec3 normal(const Vec3& p) const {
    const Vec3 d = p - c;
    const Vec3 radial = kind == Sphere ? d : Vec3(d - d.dot(u) * u);
    return radial.norm() > 1e-12 ? Vec3(radial.normalized()) : Vec3(-Vec3::UnitY());
  }
};

// Palmar surface of finger f (1-4): three points along each phalanx, the half thickness of the
// finger (about the dorsal skin depth: fingers are nearly round) palmar of the bone; the last
// point is the pulp of the distal phalanx.
std::array<Vec3, 9> palmar_points(const HandParams& h, const HandState& s, int f) {
  std::array<Vec3, 9> pts;
  for (int l = 0; l < 3; ++l) {
    const Vec3 a = s.joint[joint_index(f, l)], b = s.joint[joint_index(f, l + 1)];
    const Vec3 palmar = -s.frame[joint_index(f, l)].col(1);
    const double th = h.skin[f][l + 1];
    for (int k = 0; k < 3; ++k) pts[3 * l + k] = a + (b - a) * (0.3 + 0.3 * k) + palmar * th;
  }
  return pts;
}
Vec3 pulp(const HandParams& h, const HandState& s, int f) { return palmar_points(h, s, f)[7]; }

// Closes finger f on the object as a hand does: MCP, PIP and DIP flex together until a palmar
// point touches (phase 1), then PIP and DIP go on until the pulp touches (phase 2). mcp_share
// scales the MCP's part (small for hook grasps). Returns how far the finger stays from the
// surface where it is nearest (0 when it touches, as it should).
double close_finger(const HandParams& h, Dof& q, int f, const Object& obj, double mcp_share, double max_curl = 1.0) {
  const auto& lim = joint_limits();
  const int mcp = dof_index(f, 0), pip = dof_index(f, 2), dip = dof_index(f, 3);
  HandState s;
  auto pose = [&](double c, double extra_pip) {
    q[mcp] = std::min(lim.hi[mcp], c * 90 * kDeg * mcp_share);
    q[pip] = std::min(lim.hi[pip], c * 100 * kDeg + extra_pip);
    q[dip] = std::min(lim.hi[dip], 2.0 / 3.0 * q[pip]);
  };
  auto min_dist = [&](int from) {
    forward_kinematics(h, q, s);
    const auto pts = palmar_points(h, s, f);
    double m = 1e9;
    for (int k = from; k < 9; ++k) m = std::min(m, obj.dist(pts[k]));
    return m;
  };
  // The first contact as the joint closes: stepped forward (a curling finger can sweep through
  // a small object and out of it again, so the distance is not monotonic), then bisected.
  auto first_contact = [&](double max, int from, auto&& at) {
    double prev = 0;
    at(0.0);
    if (min_dist(from) <= 0) return 0.0;  // touching already
    const int steps = 40;
    for (int k = 1; k <= steps; ++k) {
      const double x = max * k / steps;
      at(x);
      if (min_dist(from) <= 0) {
        double lo = prev, hi = x;
        for (int it = 0; it < 20; ++it) {
          const double m = 0.5 * (lo + hi);
          at(m);
          (min_dist(from) > 0 ? lo : hi) = m;
        }
        return lo;
      }
      prev = x;
    }
    return max;  // never touches: closes fully
  };
  // Phase 1: all joints together until a palmar point touches.
  const double c = first_contact(max_curl, 0, [&](double x) { pose(x, 0); });
  // Phase 2: the distal joints on until the distal phalanx touches.
  const double elo = first_contact(std::max(0.0, lim.hi[pip] - c * 100 * kDeg), 6, [&](double e) { pose(c, e); });
  pose(c, elo);
  // How far the finger stays from the surface where it is nearest (0: touching).
  return std::abs(min_dist(0));
}

// Flexes finger f to curl c without an object (MCP, PIP, DIP together).
void curl(Dof& q, int f, double c) {
  const auto& lim = joint_limits();
  q[dof_index(f, 0)] = std::min(lim.hi[dof_index(f, 0)], c * 85 * kDeg);
  q[dof_index(f, 2)] = std::min(lim.hi[dof_index(f, 2)], c * 100 * kDeg);
  q[dof_index(f, 3)] = 2.0 / 3.0 * q[dof_index(f, 2)];
}

void oppose(Dof& q) {
  q[dof_index(0, 0)] = 25 * kDeg;
  q[dof_index(0, 1)] = 45 * kDeg;
  q[dof_index(0, 2)] = 15 * kDeg;
  q[dof_index(0, 3)] = 15 * kDeg;
}

// Where the thumb tip is when the thumb is opposed halfway: thumbs close on objects from there.
Vec3 opposed_thumb_tip(const HandParams& h, Dof q) {
  oppose(q);
  HandState s;
  forward_kinematics(h, q, s);
  return s.joint[joint_index(0, kTipLevel)];
}

// The thumb tip brought to touch contact (a point of a surface with outward normal n), from an
// opposed start. Returns how far the tip stayed from its target.
double thumb_to(const HandParams& h, Dof& q, const Vec3& contact, const Vec3& n) {
  oppose(q);
  return solve_thumb_to(h, q, contact + n * h.skin[0][3]);
}

// The thumb onto the object at the surface point nearest to the opposed thumb.
double thumb_onto(const HandParams& h, Dof& q, const Object& o) {
  const Vec3 t0 = opposed_thumb_tip(h, q);
  const Vec3 n = o.normal(t0);
  return thumb_to(h, q, t0 - n * o.dist(t0), n);
}

struct Landmarks {
  std::array<Vec3, kFingers> base;
  double palm_y;  // palmar skin of the palm
  double L;
};
Landmarks landmarks(const HandParams& h) {
  HandState s;
  forward_kinematics(h, Dof{}, s);
  Landmarks m;
  for (int f = 0; f < kFingers; ++f) m.base[f] = s.joint[joint_index(f, 0)];
  m.L = h.hand_length;
  m.palm_y = m.base[2].y() - 0.09 * m.L;  // the palm is about 0.14 L thick, the joints nearer its back
  return m;
}

std::string cm(double m) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f cm", m * 100);
  return b;
}

}  // namespace

std::string_view grasp_family_name(GraspFamily f) {
  switch (f) {
    case GraspFamily::Cylinder: return "cylinder";
    case GraspFamily::Sphere: return "sphere";
    case GraspFamily::Handle: return "handle";
    case GraspFamily::Tool: return "tool";
    case GraspFamily::Pinch: return "pinch";
    case GraspFamily::Tripod: return "tripod";
    case GraspFamily::Lateral: return "lateral";
  }
  return "?";
}

GraspFamily parse_grasp_family(std::string_view s) {
  for (int i = 0; i < kGraspFamilies; ++i)
    if (s == grasp_family_name(static_cast<GraspFamily>(i))) return static_cast<GraspFamily>(i);
  throw std::invalid_argument("unknown grasp family '" + std::string(s) + "' (cylinder, sphere, handle, tool, pinch, tripod, lateral)");
}

std::pair<double, double> grasp_size_range(GraspFamily f) {
  switch (f) {
    case GraspFamily::Cylinder: return {0.02, 0.10};
    case GraspFamily::Sphere: return {0.03, 0.10};
    case GraspFamily::Handle: return {0.015, 0.03};
    case GraspFamily::Tool: return {0.015, 0.035};
    case GraspFamily::Pinch: return {0.0, 0.08};
    case GraspFamily::Tripod: return {0.008, 0.05};
    case GraspFamily::Lateral: return {0.001, 0.008};
  }
  return {0, 0};
}

Grasp make_grasp(const HandParams& hand, GraspFamily family, double size, std::mt19937_64& rng) {
  // On the unmirrored model, as the key poses (the mirror is applied by forward kinematics).
  HandParams h = hand;
  h.side = Side::Right;
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> n01(0, 1);
  const Landmarks lm = landmarks(h);
  const double L = lm.L;
  Grasp g;
  g.family = family;
  g.size = size;
  Dof q{};
  std::vector<double> contact;
  HandState s;

  switch (family) {
    case GraspFamily::Cylinder:
    case GraspFamily::Tool: {
      // Across the palm, touching it, under the distal palm; tilted with its ulnar end towards
      // the wrist as a handle lies in a hand (tools more obliquely).
      Object o;
      o.r = size / 2;
      const double tilt = (family == GraspFamily::Tool ? 30 + 30 * u(rng) : 10 + 25 * u(rng)) * kDeg;
      o.u = Vec3(-std::sin(tilt), 0, std::cos(tilt));
      o.c = Vec3(lm.base[2].x() - 0.06 * L + 0.01 * L * n01(rng), lm.palm_y - o.r, lm.base[2].z());
      const bool index_along = family == GraspFamily::Tool && u(rng) < 0.4;  // a finger laid along a knife or a screwdriver
      for (int f = 1; f < kFingers; ++f) {
        if (f == 1 && index_along) {
          curl(q, 1, 0.15 + 0.15 * u(rng));
          continue;
        }
        contact.push_back(close_finger(h, q, f, o, 0.9));
      }
      contact.push_back(thumb_onto(h, q, o));
      g.name = std::string(grasp_family_name(family)) + " " + cm(size) + (index_along ? ", index along" : "");
      break;
    }
    case GraspFamily::Sphere: {
      Object o;
      o.kind = Object::Sphere;
      o.r = size / 2;
      o.c = Vec3(lm.base[2].x() - 0.02 * L + 0.3 * o.r, lm.palm_y - o.r, lm.base[2].z() + 0.005 * n01(rng));
      // The fingers spread round a ball, more for a bigger one.
      const double spread = std::clamp(o.r / 0.05, 0.2, 1.0);
      q[dof_index(1, 1)] = 15 * kDeg * spread;
      q[dof_index(3, 1)] = 10 * kDeg * spread;
      q[dof_index(4, 1)] = 20 * kDeg * spread;
      for (int f = 1; f < kFingers; ++f) contact.push_back(close_finger(h, q, f, o, 0.8));
      contact.push_back(thumb_onto(h, q, o));
      g.name = "sphere " + cm(size);
      break;
    }
    case GraspFamily::Handle: {
      // A mug's handle through the fingers at their middle phalanges; index, middle (and
      // ring) hook it, the pinky curls, the thumb presses on it beside the index's PIP.
      Object o;
      o.r = size / 2;
      HandState flat;
      forward_kinematics(h, Dof{}, flat);
      const Vec3 pip = flat.joint[joint_index(2, 1)];
      o.c = Vec3(pip.x() + 0.1 * L, pip.y() - h.skin[2][1] - o.r - 0.01 * L, pip.z());
      const int hooked = u(rng) < 0.5 ? 3 : 2;  // index..ring or index..middle in the handle
      for (int f = 1; f <= hooked; ++f) contact.push_back(close_finger(h, q, f, o, 0.35));
      for (int f = hooked + 1; f < kFingers; ++f) curl(q, f, 0.6 + 0.3 * u(rng));
      // The thumb pad on top of the handle, against the radial side of the index's proximal
      // phalanx: thumb and index tips close together.
      forward_kinematics(h, q, s);
      const Vec3 at = 0.35 * s.joint[joint_index(1, 0)] + 0.65 * s.joint[joint_index(1, 1)];
      const Vec3 n = -s.frame[joint_index(1, 0)].col(2);
      contact.push_back(thumb_to(h, q, at + n * (h.skin[1][1] + 0.5 * size), n));
      g.name = "handle " + cm(size);
      break;
    }
    case GraspFamily::Pinch: {
      // Thumb pulp against one finger's pulp across an object of the aperture; the finger
      // flexes less for a larger object, the others rest.
      // Ring and pinky only pinch small things: the thumb reaches them with little room.
      const double w = u(rng);
      const int f = size > 0.03 ? (w < 0.7 ? 1 : 2) : w < 0.5 ? 1 : w < 0.75 ? 2 : w < 0.9 ? 3 : 4;
      const double c = std::clamp(0.55 - 2.5 * size + 0.15 * n01(rng), 0.1, 0.75);
      for (int k = 1; k < kFingers; ++k) curl(q, k, k == f ? c : std::clamp(0.3 + 0.25 * u(rng) + (k > f ? 0.2 : 0.0), 0.0, 0.9));
      forward_kinematics(h, q, s);
      // The object spans the aperture from the finger's pulp towards the opposed thumb.
      const Vec3 p = pulp(h, s, f);
      const Vec3 n = (opposed_thumb_tip(h, q) - p).normalized();
      contact.push_back(thumb_to(h, q, p + n * size, n));
      g.name = std::string("pinch ") + std::string(finger_name(f)) + " " + cm(size);
      break;
    }
    case GraspFamily::Tripod: {
      // Thumb, index and middle round a small object or a pen; ring and pinky tucked.
      const double c = std::clamp(0.5 - 2.0 * size + 0.1 * n01(rng), 0.15, 0.7);
      curl(q, 1, c);
      curl(q, 2, std::min(0.8, c + 0.08));
      curl(q, 3, 0.6 + 0.25 * u(rng));
      curl(q, 4, 0.65 + 0.25 * u(rng));
      forward_kinematics(h, q, s);
      const Vec3 mid = 0.5 * (pulp(h, s, 1) + pulp(h, s, 2));
      const Vec3 n = (opposed_thumb_tip(h, q) - mid).normalized();
      contact.push_back(thumb_to(h, q, mid + n * size, n));
      g.name = "tripod " + cm(size);
      break;
    }
    case GraspFamily::Lateral: {
      // A key or a card: the thumb pulp presses it onto the radial side of the index's middle
      // phalanx; the other fingers curl.
      curl(q, 1, 0.6 + 0.2 * u(rng));
      for (int k = 2; k < kFingers; ++k) curl(q, k, 0.65 + 0.25 * u(rng));
      forward_kinematics(h, q, s);
      const Vec3 mid = 0.5 * (s.joint[joint_index(1, 1)] + s.joint[joint_index(1, 2)]);
      const Vec3 n = -s.frame[joint_index(1, 1)].col(2);  // radial side of the phalanx
      contact.push_back(thumb_to(h, q, mid + n * (h.skin[1][2] + size), n));
      g.name = "lateral " + cm(size);
      break;
    }
  }
  g.q = apply_couplings(q);
  // The thumb's residual is the last contact of every family.
  g.thumb_error = contact.empty() ? 0 : contact.back();
  double sum = 0;
  for (size_t i = 0; i + 1 < contact.size(); ++i) sum += std::abs(contact[i]);
  g.finger_error = contact.size() > 1 ? sum / static_cast<double>(contact.size() - 1) : 0;
  return g;
}

Grasp random_grasp(const HandParams& h, std::mt19937_64& rng) {
  // How often each family comes up: power grasps and pinches most (daily use, Bullock 2013).
  static const std::array<double, kGraspFamilies> weight{0.22, 0.12, 0.12, 0.1, 0.22, 0.12, 0.1};
  std::uniform_real_distribution<double> u(0, 1);
  double w = u(rng) * 1.0, acc = 0;
  int f = 0;
  for (; f < kGraspFamilies - 1; ++f) {
    acc += weight[f];
    if (w < acc) break;
  }
  const auto fam = static_cast<GraspFamily>(f);
  const auto [lo, hi] = grasp_size_range(fam);
  // A grasp this hand cannot make (a thumb that does not reach a 10 cm cylinder in a 14 cm
  // hand) is drawn again, a smaller object each time; the best of the tries is kept.
  Grasp best;
  double best_err = 1e9, top = hi;
  for (int attempt = 0; attempt < 5; ++attempt) {
    Grasp g = make_grasp(h, fam, lo + (top - lo) * u(rng), rng);
    const double err = g.thumb_error + g.finger_error;
    if (err < best_err) best_err = err, best = std::move(g);
    if (best.thumb_error < 0.015 && best.finger_error < 0.01) break;
    top = lo + 0.7 * (top - lo);
  }
  return best;
}

}  // namespace ft::sim
