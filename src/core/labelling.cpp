#include "fingertrack/core/labelling.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "fingertrack/core/assignment.h"

namespace ft {

LabellerKind parse_labeller_kind(const std::string& s) {
  if (s == "codes" || s == "paper") return LabellerKind::Codes;
  if (s == "assignment") return LabellerKind::Assignment;
  throw std::invalid_argument("unknown labeller '" + s + "' (codes, assignment)");
}

std::string labeller_kind_name(LabellerKind k) { return k == LabellerKind::Codes ? "codes" : "assignment"; }

Labels decode_codes(const float* out) noexcept {
  std::array<std::array<float, 5>, 5> cost;
  for (int s = 0; s < 5; ++s)
    for (int f = 0; f < 5; ++f) cost[s][f] = std::abs(out[s] - kFingerCodes[f]);
  Labels l;
  l.finger_of_slot = best_assignment5(cost);
  l.min_confidence = 1;
  for (int s = 0; s < 5; ++s) {
    l.confidence[s] = std::clamp(1.0f - cost[s][l.finger_of_slot[s]] / 0.1f, 0.0f, 1.0f);
    l.min_confidence = std::min(l.min_confidence, l.confidence[s]);
  }
  return l;
}

namespace {
// Each row's logits less the row's maximum (mx), and their exps: the 25 in four 8-wide packets
// (padded with exp(-100) = 0). Shared by the costs and the decoding.
void shifted_exp(const float* z, float* mx, Eigen::Array<float, 32, 1>& e) noexcept {
  Eigen::Array<float, 32, 1> v;
  for (int s = 0; s < 5; ++s) {
    mx[s] = z[5 * s];
    for (int f = 1; f < 5; ++f) mx[s] = std::max(mx[s], z[5 * s + f]);
    for (int f = 0; f < 5; ++f) v[5 * s + f] = z[5 * s + f] - mx[s];
  }
  v.tail<7>().setConstant(-100.0f);
  e = v.exp();
}
float row_sum(const Eigen::Array<float, 32, 1>& e, int s) noexcept {
  return e[5 * s] + e[5 * s + 1] + e[5 * s + 2] + e[5 * s + 3] + e[5 * s + 4];
}
}  // namespace

void assignment_costs(const float* z, std::array<std::array<float, 5>, 5>& cost) noexcept {
  // Cost = -log softmax = logsumexp(row) - z; the five logs in one packet.
  float mx[5];
  Eigen::Array<float, 32, 1> e;
  shifted_exp(z, mx, e);
  Eigen::Array<float, 8, 1> sum = Eigen::Array<float, 8, 1>::Ones();
  for (int s = 0; s < 5; ++s) sum[s] = row_sum(e, s);
  const Eigen::Array<float, 8, 1> lg = sum.log();
  for (int s = 0; s < 5; ++s)
    for (int f = 0; f < 5; ++f) cost[s][f] = mx[s] + lg[s] - z[5 * s + f];
}

Labels decode_assignment(const float* z) noexcept {
  // Every one-to-one assignment takes one entry of each row, so the rows' log-sum-exp terms of
  // the costs are the same for all of them: the best assignment is the one with the largest
  // sum of logits, and each slot's probability is its softmax, exp(z - max) / sum. No log.
  float mx[5];
  Eigen::Array<float, 32, 1> e;
  shifted_exp(z, mx, e);
  std::array<std::array<float, 5>, 5> neg;
  for (int s = 0; s < 5; ++s)
    for (int f = 0; f < 5; ++f) neg[s][f] = mx[s] - z[5 * s + f];
  Labels l;
  l.finger_of_slot = best_assignment5(neg);
  l.min_confidence = 1;
  for (int s = 0; s < 5; ++s) {
    l.confidence[s] = e[5 * s + l.finger_of_slot[s]] / row_sum(e, s);
    l.min_confidence = std::min(l.min_confidence, l.confidence[s]);
  }
  return l;
}

}  // namespace ft
