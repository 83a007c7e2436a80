#include "fingertrack/runtime/side.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

#include "fingertrack/core/label_filter.h"
#include "fingertrack/core/stream_time.h"
#include "fingertrack/core/topology.h"

namespace ft {

std::string SideDecision::describe() const {
  char b[640];
  const int n = for_right + for_left, nb = bones_for_right + bones_for_left;
  char doubt[256], bones[256];
  if (n == 0) std::snprintf(doubt, sizeof doubt, "the labeller fits right and left alike");
  else std::snprintf(doubt, sizeof doubt, "the labeller: %d of %d stretches of a second that tell fit right better, p = %.2g", for_right, n, p);
  if (nb == 0) std::snprintf(bones, sizeof bones, "the bones keep their lengths alike");
  else if (bones_spread > 0)
    std::snprintf(bones, sizeof bones, "the bones keep their lengths better as right in %d of %d, p = %.2g, varying by %.1f %% as %s%s%s", bones_for_right, nb,
                  bones_p, 100 * bones_spread, bones_for_right > bones_for_left ? "right" : "left",
                  bones_disagree ? ": against the labeller, the hand frame may be off, see " : "", bones_disagree ? kFrameOffAdvice : "");
  else std::snprintf(bones, sizeof bones, "the bones keep their lengths better as right in %d of %d, p = %.2g", bones_for_right, nb, bones_p);
  if (decided())
    std::snprintf(b, sizeof b, "%s (%s; %s; %zu frames)", side_name(*side).data(), doubt, bones, frames);
  else
    std::snprintf(b, sizeof b, "not decided: %s; %s; %zu frames", doubt, bones, frames);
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

namespace {

// One test over the stretches' differences (positive: right fits better).
struct Tally {
  std::vector<double> told;
  int for_right = 0, for_left = 0;
  void add(double m, double min_difference) {
    if (!(std::abs(m) >= min_difference)) return;
    told.push_back(m);
    ++(m > 0 ? for_right : for_left);
  }
  double p() const { return signed_rank_p(told); }
  std::optional<Side> side(double max_p) const {
    if (told.empty() || p() >= max_p) return std::nullopt;
    return std::accumulate(told.begin(), told.end(), 0.0) > 0 ? Side::Right : Side::Left;
  }
};

}  // namespace

void BoneStretch::add(const FrameOutput& out) noexcept {
  ++frames;
  if (out.flags & (kFlagNotInitialised | kFlagOutOfRange)) return;  // a held pose would look perfectly rigid
  for (int f = 0; f < 5; ++f) {
    if (out.marker_of_finger[f] < 0) continue;
    for (int k = 0; k < 3; ++k) {
      const double l = (out.joints[joint_index(f, k + 1)] - out.joints[joint_index(f, k)]).norm();
      if (!(l > 1e-4)) continue;
      const double v = std::log(l);
      const int j = 3 * f + k;
      s[j] += v, ss[j] += v * v, ++n[j];
    }
  }
}

std::array<double, 15> BoneStretch::spreads() const noexcept {
  std::array<double, 15> sd;
  for (int j = 0; j < 15; ++j) {
    const double m = n[j] ? s[j] / n[j] : 0;
    sd[j] = n[j] > 0 && 2 * static_cast<size_t>(n[j]) >= frames ? std::sqrt(std::max(0.0, ss[j] / n[j] - m * m)) : kNaN;
  }
  return sd;
}

double BoneStretch::mean(const std::array<double, 15>& sd) noexcept {
  double sum = 0;
  int used = 0;
  for (double x : sd)
    if (std::isfinite(x)) sum += x, ++used;
  return used >= 6 ? sum / used : kNaN;
}

BoneSpread::BoneSpread(size_t stretch_frames) : len_(std::max<size_t>(stretch_frames, 1)) {}

void BoneSpread::add(const FrameOutput& out) {
  cur_.add(out);
  if (cur_.frames < len_) return;
  done_.push_back(cur_.spreads());
  cur_ = {};
}

double BoneSpread::median(size_t* count) const {
  std::vector<double> m;
  for (const auto& sd : done_)
    if (const double x = BoneStretch::mean(sd); std::isfinite(x)) m.push_back(x);
  if (count) *count = m.size();
  if (m.empty()) return kNaN;
  std::nth_element(m.begin(), m.begin() + static_cast<long>(m.size() / 2), m.end());
  return m[m.size() / 2];
}

bool LiveBoneSpread::add(const FrameOutput& out, double time) noexcept {
  // A jump of the stream's clock (a pause, a take looping) starts the stretch afresh.
  const bool jump = stream_step(last_, time) == 0;
  last_ = time;
  if (jump) {
    cur_ = {};
    start_ = time;
  }
  cur_.add(out);
  if (!(time - start_ >= 1.0)) return false;
  if (const double x = BoneStretch::mean(cur_.spreads()); std::isfinite(x)) {
    ring_[static_cast<size_t>(next_)] = x;
    next_ = (next_ + 1) % kKeep;
    count_ = std::min(count_ + 1, kKeep);
  }
  cur_ = {};
  start_ = time;
  return true;
}

double LiveBoneSpread::median(int* n) const noexcept {
  if (n) *n = count_;
  if (count_ == 0) return kNaN;
  std::array<double, kKeep> v = ring_;
  std::nth_element(v.begin(), v.begin() + count_ / 2, v.begin() + count_);
  return v[static_cast<size_t>(count_ / 2)];
}

SideDecision decide_side(const ModelBundle& bundle, const TrackerConfig& cfg, size_t n, const std::function<FrameInput(size_t)>& frame,
                         size_t stretch_frames, double max_p, double min_nats, double min_bone_spread, double max_bone_spread) {
  SideDecision d;
  const double cap = LabelModel{}.max_cost;
  const size_t len = std::max<size_t>(stretch_frames, 5);
  const size_t stretches = n / len;
  std::array<std::vector<double>, 2> doubt;
  std::vector<BoneSpread> bones(2, BoneSpread(len));
  std::vector<uint8_t> labelled(n, 1);
  FrameOutput out;
  for (int side = 0; side < 2; ++side) {
    TrackerConfig c = cfg;
    c.side = side == 1 ? Side::Left : Side::Right;
    c.smoothing = false;  // the bones' spread is the pose network's, not a filter's
    Tracker tr(bundle, c);
    doubt[side].resize(n);
    for (size_t i = 0; i < n; ++i) {
      const FrameInput in = frame(i);
      tr.process(in, out);
      double w = 0;
      for (int f = 0; f < 5; ++f)
        if (out.marker_of_finger[f] >= 0) w = std::max(w, std::min(cap, -std::log(std::max(1e-6, static_cast<double>(out.confidence[f])))));
      doubt[side][i] = w;
      if (out.flags & kFlagNotInitialised) labelled[i] = 0;
      // (A held pose, out of range, would look perfectly rigid: BoneSpread takes only the frames the network made.)
      bones[side].add(out);
    }
  }
  Tally by_doubt, by_bones;
  std::array<std::vector<double>, 2> spreads;  // per stretch with enough bones, per side
  double sum = 0;
  for (size_t st = 0; st < stretches; ++st) {
    const size_t a = st * len;
    double m = 0;
    size_t k = 0;
    for (size_t i = a; i < a + len; ++i)
      if (labelled[i]) m += doubt[1][i] - doubt[0][i], ++k;
    d.frames += k;
    sum += m;
    if (k < len / 2) continue;  // a stretch mostly without a hand says nothing
    by_doubt.add(m / static_cast<double>(k), min_nats);
    // The mean spread of the bones that both sides saw in most of the stretch's frames.
    double spread[2] = {0, 0};
    int used = 0;
    for (int j = 0; j < 15; ++j) {
      const double r = bones[0].spread(st, j), l = bones[1].spread(st, j);
      if (!std::isfinite(r) || !std::isfinite(l)) continue;
      spread[0] += r, spread[1] += l, ++used;
    }
    if (used >= 6) {
      by_bones.add((spread[1] - spread[0]) / used, min_bone_spread);
      for (int side = 0; side < 2; ++side) spreads[side].push_back(spread[side] / used);
    }
  }
  d.mean_nats = d.frames ? sum / static_cast<double>(d.frames) : 0;
  d.for_right = by_doubt.for_right, d.for_left = by_doubt.for_left, d.p = by_doubt.p();
  d.bones_for_right = by_bones.for_right, d.bones_for_left = by_bones.for_left, d.bones_p = by_bones.p();
  const auto by_labeller = by_doubt.side(max_p), by_bone = by_bones.side(max_p);
  if (by_bone) {
    auto& v = spreads[*by_bone == Side::Right ? 0 : 1];
    std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
    d.bones_spread = v[v.size() / 2];
  }
  if (by_labeller) {
    // The labeller's test, decisive, decides (as it did alone). Bones that are decisive against
    // it say that the pose does not hold together as either hand: a hand frame that is off.
    d.side = by_labeller;
    d.bones_disagree = by_bone && *by_bone != *by_labeller;
  } else if (by_bone && d.bones_spread <= max_bone_spread) {
    // The labeller cannot tell, the bones can, and the hand they prefer holds together; not
    // when the labeller leans the other way.
    const auto leaning = by_doubt.side(0.05);
    if (!leaning || *leaning == *by_bone) d.side = by_bone;
  }
  return d;
}

}  // namespace ft
