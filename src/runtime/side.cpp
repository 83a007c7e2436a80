#include "fingertrack/runtime/side.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

#include "fingertrack/core/label_filter.h"

namespace ft {

std::string SideDecision::describe() const {
  char b[200];
  const int n = for_right + for_left;
  if (decided())
    std::snprintf(b, sizeof b, "%s (%d of %d stretches of a second that tell fit it better, p = %.1g; %zu frames)", side_name(*side).data(),
                  side == Side::Right ? for_right : for_left, n, p, frames);
  else if (n == 0) std::snprintf(b, sizeof b, "not decided: the %zu frames fit right and left alike", frames);
  else std::snprintf(b, sizeof b, "not decided: right fits better in %d stretches, left in %d (p = %.2g, %zu frames)", for_right, for_left, p, frames);
  return b;
}

double signed_rank_p(const std::vector<double>& values) {
  std::vector<double> v;
  for (double x : values)
    if (x != 0 && std::isfinite(x)) v.push_back(x);
  const size_t n = v.size();
  if (n == 0) return 1;
  // Mid-ranks of |v|, doubled so that they stay integers.
  std::vector<size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return std::abs(v[a]) < std::abs(v[b]); });
  std::vector<int> rank2(n);
  for (size_t i = 0; i < n;) {
    size_t j = i;
    while (j + 1 < n && std::abs(v[order[j + 1]]) == std::abs(v[order[i]])) ++j;
    for (size_t k = i; k <= j; ++k) rank2[order[k]] = static_cast<int>(i + j + 2);  // 2 x the mean of ranks i+1..j+1
    i = j + 1;
  }
  int w = 0, total = 0;
  for (size_t i = 0; i < n; ++i) {
    total += rank2[i];
    if (v[i] > 0) w += rank2[i];
  }
  // The null distribution of W+ (each rank positive or negative with probability 1/2), by
  // dynamic programming over the sums.
  std::vector<double> dist(static_cast<size_t>(total) + 1, 0.0);
  dist[0] = 1;
  for (size_t i = 0; i < n; ++i)
    for (int s = total; s >= rank2[i]; --s) dist[s] += dist[s - rank2[i]];
  const double all = std::ldexp(1.0, static_cast<int>(n));
  double lo = 0, hi = 0;
  for (int s = 0; s <= total; ++s) {
    if (s <= w) lo += dist[s];
    if (s >= w) hi += dist[s];
  }
  return std::min(1.0, 2 * std::min(lo, hi) / all);
}

SideDecision decide_side(const ModelBundle& bundle, const TrackerConfig& cfg, size_t n, const std::function<FrameInput(size_t)>& frame,
                         size_t stretch_frames, double max_p, double min_nats) {
  SideDecision d;
  const double cap = LabelModel{}.max_cost;
  std::array<std::vector<double>, 2> doubt;
  std::vector<uint8_t> labelled(n, 1);
  FrameOutput out;
  for (int side = 0; side < 2; ++side) {
    TrackerConfig c = cfg;
    c.side = side == 1 ? Side::Left : Side::Right;
    Tracker tr(bundle, c);
    doubt[side].resize(n);
    for (size_t i = 0; i < n; ++i) {
      tr.process_labels(frame(i), out);  // confidences and flags: no pose needed
      double w = 0;
      for (int f = 0; f < 5; ++f)
        if (out.marker_of_finger[f] >= 0) w = std::max(w, std::min(cap, -std::log(std::max(1e-6, static_cast<double>(out.confidence[f])))));
      doubt[side][i] = w;
      if (out.flags & kFlagNotInitialised) labelled[i] = 0;
    }
  }
  std::vector<double> stretches;
  const size_t len = std::max<size_t>(stretch_frames, 5);
  double sum = 0;
  for (size_t a = 0; a + len <= n; a += len) {
    double m = 0;
    size_t k = 0;
    for (size_t i = a; i < a + len; ++i)
      if (labelled[i]) m += doubt[1][i] - doubt[0][i], ++k;
    d.frames += k;
    sum += m;
    if (k < len / 2) continue;  // a stretch mostly without a hand says nothing
    m /= static_cast<double>(k);
    if (std::abs(m) < min_nats) continue;
    stretches.push_back(m);
    ++(m > 0 ? d.for_right : d.for_left);
  }
  d.mean_nats = d.frames ? sum / static_cast<double>(d.frames) : 0;
  d.p = signed_rank_p(stretches);
  if (!stretches.empty() && d.p < max_p) d.side = std::accumulate(stretches.begin(), stretches.end(), 0.0) > 0 ? Side::Right : Side::Left;
  return d;
}

}  // namespace ft
