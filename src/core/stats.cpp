#include "fingertrack/core/stats.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "fingertrack/core/topology.h"

namespace ft {

Summary summarize(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  Summary s;
  s.n = v.size();
  if (v.empty()) return s;
  double sum = 0, sq = 0;
  for (double x : v) sum += x, sq += x * x;
  s.mean = sum / v.size();
  s.sd = std::sqrt(std::max(0.0, sq / v.size() - s.mean * s.mean));
  std::sort(v.begin(), v.end());
  auto q = [&](double p) { return v[std::min(v.size() - 1, static_cast<size_t>(p * (v.size() - 1) + 0.5))]; };
  s.p5 = q(0.05), s.p50 = q(0.5), s.p95 = q(0.95);
  return s;
}

RealismStats realism_stats(const Take& t, const std::string& body_name) {
  static const std::array<std::vector<std::string>, kFingers> aliases{
      {{"thumb"}, {"index"}, {"middle"}, {"ring"}, {"pinky", "little"}}};
  std::array<const MarkerTrack*, kFingers> tip{};
  for (int f = 0; f < kFingers; ++f) {
    for (const auto& a : aliases[f])
      if (auto i = t.find_marker(a + "_tip")) tip[f] = &t.markers[*i];
    if (!tip[f]) throw std::invalid_argument("no fingertip marker for " + std::string(finger_name(f)) + " (e.g. " +
                                             std::string(finger_name(f)) + "_Tip)");
  }
  const auto bi = t.find_rigid_body(body_name);
  if (!bi) throw std::invalid_argument("no rigid body '" + body_name + "' in the take");
  const auto& body = t.rigid_bodies[*bi];
  Vec3 c_body = Vec3::Zero();
  for (const auto& d : body.definition) c_body += d.p_body;
  if (!body.definition.empty()) c_body /= static_cast<double>(body.definition.size());
  std::vector<Vec3> dorsal(t.frames, nan_vec());
  for (size_t f = 0; f < t.frames; ++f)
    if (body.valid[f]) dorsal[f] = body.world_T_body[f] * c_body;

  RealismStats out;
  auto add = [&](const std::string& name, std::vector<double> v) {
    out.order.push_back(name);
    out.rows[name] = summarize(std::move(v));
  };
  for (int f = 0; f < kFingers; ++f) {
    std::vector<double> d;
    for (size_t i = 0; i < t.frames; ++i) d.push_back((tip[f]->p[i] - dorsal[i]).norm() * 1000);
    add("tip_to_dorsal " + std::string(finger_name(f)) + " (mm)", d);
  }
  const std::array<std::pair<int, int>, 4> pairs{{{0, 1}, {1, 2}, {2, 3}, {3, 4}}};
  for (auto [a, b] : pairs) {
    std::vector<double> d;
    for (size_t i = 0; i < t.frames; ++i) d.push_back((tip[a]->p[i] - tip[b]->p[i]).norm() * 1000);
    add("tip_to_tip " + std::string(finger_name(a)) + "-" + std::string(finger_name(b)) + " (mm)", d);
  }
  const size_t k = std::max<size_t>(1, static_cast<size_t>(std::lround(0.02 * t.rate)));
  const double h = k / t.rate;
  auto deriv = [&](const auto& p, std::vector<double>& speed, std::vector<double>& acc) {
    for (size_t i = k; i + k < p.size(); ++i) {
      const Vec3 a = p[i - k], b = p[i], c = p[i + k];
      speed.push_back((c - a).norm() / (2 * h) * 1000);
      acc.push_back((c - 2 * b + a).norm() / (h * h) * 1000);
    }
  };
  for (int f = 0; f < kFingers; ++f) {
    std::vector<double> s, a;
    deriv(tip[f]->p, s, a);
    add("tip_speed " + std::string(finger_name(f)) + " (mm/s)", s);
    add("tip_accel " + std::string(finger_name(f)) + " (mm/s^2)", a);
  }
  // Tip speed relative to the back of the hand: finger motion without the arm's.
  for (int f = 0; f < kFingers; ++f) {
    std::vector<Vec3> rel(t.frames);
    for (size_t i = 0; i < t.frames; ++i)
      rel[i] = body.valid[i] ? Vec3(body.world_T_body[i].inverse() * tip[f]->p[i]) : nan_vec();
    std::vector<double> s, a;
    deriv(rel, s, a);
    add("tip_speed_in_hand " + std::string(finger_name(f)) + " (mm/s)", s);
  }
  std::vector<double> s, a;
  deriv(dorsal, s, a);
  add("dorsal_speed (mm/s)", s);
  return out;
}

}  // namespace ft
