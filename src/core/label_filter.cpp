#include "fingertrack/core/label_filter.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ft {

namespace {

struct Tables {
  std::array<std::array<uint8_t, 5>, kPerms> perm{};
  std::array<std::array<uint8_t, kPerms>, kPairs> swapped_by_pair{};  // [q][p]: permutation p with pair q's fingers exchanged
  std::array<std::array<int, 2>, kPairs> pair{};
  std::array<uint16_t, 3125> index_of{};  // by sum perm[k] * 5^k
  Tables() {
    std::array<uint8_t, 5> p{0, 1, 2, 3, 4};
    int n = 0;
    do perm[n++] = p;
    while (std::next_permutation(p.begin(), p.end()));
    int q = 0;
    for (int i = 0; i < 5; ++i)
      for (int j = i + 1; j < 5; ++j) pair[q++] = {i, j};
    for (int k = 0; k < kPerms; ++k) index_of[code(perm[k])] = static_cast<uint16_t>(k);
    for (int k = 0; k < kPerms; ++k)
      for (int r = 0; r < kPairs; ++r) {
        auto s = perm[k];
        std::swap(s[pair[r][0]], s[pair[r][1]]);
        swapped_by_pair[r][k] = static_cast<uint8_t>(index_of[code(s)]);
      }
  }
  static int code(const std::array<uint8_t, 5>& p) {
    int c = 0;
    for (int k = 4; k >= 0; --k) c = c * 5 + p[k];
    return c;
  }
};

const Tables& tables() noexcept {
  static const Tables t;
  return t;
}

constexpr float kNegInf = -std::numeric_limits<float>::infinity();

// The largest of the 120 scores, in eight lanes that the compiler vectorises (a float max
// reduction it would not); exact, as max is. The filter's per-frame scans were a third of its time.
float max_of(const std::array<float, kPerms>& v) noexcept {
  static_assert(kPerms % 8 == 0);
  std::array<float, 8> lane;
  lane.fill(kNegInf);
  for (int i = 0; i < kPerms; i += 8)
    for (int j = 0; j < 8; ++j) lane[j] = lane[j] < v[i + j] ? v[i + j] : lane[j];
  float m = lane[0];
  for (int j = 1; j < 8; ++j) m = m < lane[j] ? lane[j] : m;
  return m;
}

// The first of the 120 that holds x (the argmax when x is their max, as a scan with > finds it).
int first_of(const std::array<float, kPerms>& v, float x) noexcept {
  for (int p = 0; p < kPerms; ++p)
    if (v[p] == x) return p;
  return 0;
}

// The transitions alone: next[p] = best over the sources of p of prev[source] - cost.
void transition(const LabelModel& m, const std::array<float, kPerms>& prev, const LabelStep& step, std::array<float, kPerms>& next,
                std::array<uint8_t, kPerms>* from) noexcept {
  const Tables& t = tables();
  const float best_prev = max_of(prev);
  const int bi = first_of(prev, best_prev);
  const float any = best_prev - m.change_cost;
  // Tracks taken up anew: the best source agreeing with p on the other tracks.
  std::array<float, 3125> kept_best;
  std::array<uint8_t, 3125> kept_arg;
  const uint8_t refill = step.refilled & 31;
  auto key = [&](int p) {
    int c = 0;
    for (int k = 4; k >= 0; --k) c = c * 5 + ((refill >> k) & 1 ? 0 : t.perm[p][k]);
    return c;
  };
  if (refill) {
    for (int p = 0; p < kPerms; ++p) kept_best[key(p)] = kNegInf;
    for (int p = 0; p < kPerms; ++p)
      if (const int k = key(p); prev[p] > kept_best[k]) kept_best[k] = prev[p], kept_arg[k] = static_cast<uint8_t>(p);
  }
  // Staying, then each possible swap in pair order (the first best wins ties), as one sweep over
  // the permutations per pair: the compiler vectorises it.
  std::array<float, kPerms> v = prev;
  std::array<uint8_t, kPerms> arg;
  for (int p = 0; p < kPerms; ++p) arg[p] = static_cast<uint8_t>(p);
  for (int q = 0; q < kPairs; ++q) {
    // A swap dearer than any change never wins (the change from the best source is at least as
    // good, and it is tried after): tips far apart, most pairs at the 1 mm sd, cost nothing here.
    if (!std::isfinite(step.swap[q]) || m.swap_base + step.swap[q] > m.change_cost) continue;
    const float base = m.swap_base, swap = step.swap[q];
    for (int p = 0; p < kPerms; ++p) {
      const uint8_t s = t.swapped_by_pair[q][p];
      const float c = prev[s] - base - swap;  // the order of the terms as before: the same floats
      if (c > v[p]) v[p] = c, arg[p] = s;
    }
  }
  for (int p = 0; p < kPerms; ++p) {
    int src = arg[p];
    if (any > v[p]) v[p] = any, src = bi;
    if (refill) {
      const int k = key(p);
      if (const float c = kept_best[k] - m.refill_cost; c > v[p]) v[p] = c, src = kept_arg[k];
    }
    next[p] = v[p];
    if (from) (*from)[p] = static_cast<uint8_t>(src);
  }
}

// Adds the labeller's evidence; returns that of its own best permutation (0 when it did not run).
float observe(const LabelModel& m, const LabelStep& step, std::array<float, kPerms>& s) noexcept {
  if (!step.observed) return 0;
  const Tables& t = tables();
  float best = std::numeric_limits<float>::infinity();
  for (int p = 0; p < kPerms; ++p) {
    float c = 0;
    for (int k = 0; k < 5; ++k) c += std::min(step.cost[k][t.perm[p][k]], m.max_cost);
    s[p] -= m.evidence_weight * c;
    best = std::min(best, c);
  }
  return -m.evidence_weight * best;
}

// Scores relative to their best, so that they stay small over any length of take.
void normalise(std::array<float, kPerms>& s) noexcept {
  const float mx = max_of(s);
  if (std::isfinite(mx))
    for (auto& v : s) v -= mx;
}

// The same over both states, relative to the best of either.
void normalise(LabelScores& s) noexcept {
  const float mt = max_of(s.trusted), mm = max_of(s.misled), mx = mt < mm ? mm : mt;
  if (std::isfinite(mx))
    for (int p = 0; p < kPerms; ++p) s.trusted[p] -= mx, s.misled[p] -= mx;
}

// The model without the misled state, on the trusted scores alone (the offline pass).
void step_trusted(const LabelModel& m, const std::array<float, kPerms>& prev, const LabelStep& step, std::array<float, kPerms>& next,
                  std::array<uint8_t, kPerms>* from) noexcept {
  transition(m, prev, step, next, from);
  observe(m, step, next);
  normalise(next);
}

}  // namespace

const std::array<std::array<uint8_t, 5>, kPerms>& permutations() noexcept { return tables().perm; }

int permutation_index(const std::array<int, 5>& f) noexcept {
  std::array<uint8_t, 5> p;
  for (int k = 0; k < 5; ++k) p[k] = static_cast<uint8_t>(f[k]);
  return tables().index_of[Tables::code(p)];
}

std::array<int, 2> track_pair(int p) noexcept { return tables().pair[p]; }

LabelScores LabelScores::start(const LabelModel& m) noexcept {
  LabelScores s;
  s.trusted.fill(0);
  s.misled.fill(m.misled_cost > 0 ? -m.misled_cost : kNegInf);
  return s;
}

int LabelScores::best_state() const noexcept {
  std::array<float, kPerms> v;
  for (int p = 0; p < kPerms; ++p) v[p] = of(p);
  const int p = first_of(v, max_of(v));
  return misled[p] > trusted[p] ? kPerms + p : p;
}

void label_step(const LabelModel& m, const LabelScores& prev, const LabelStep& step, LabelScores& next, LabelFrom* from) noexcept {
  if (!(m.misled_cost > 0)) {
    // Without the misled state: the trusted scores alone, exactly as they always were.
    std::array<uint8_t, kPerms> src;
    step_trusted(m, prev.trusted, step, next.trusted, from ? &src : nullptr);
    next.misled.fill(kNegInf);
    if (from)
      for (int p = 0; p < kPerms; ++p) (*from)[p] = src[p], (*from)[kPerms + p] = static_cast<uint8_t>(kPerms + p);
    return;
  }
  // Into trusted: the transitions from the better state of each permutation.
  std::array<float, kPerms> base;
  for (int p = 0; p < kPerms; ++p) base[p] = prev.of(p);
  std::array<uint8_t, kPerms> src;
  transition(m, base, step, next.trusted, from ? &src : nullptr);
  const float own_best = observe(m, step, next.trusted);
  // Misled: the same permutation, stayed in or entered from trusted; the frame costs what the
  // labeller's own best labelling gets, and a little more.
  const float frame = own_best - m.misled_step_cost(step.dt);
  for (int p = 0; p < kPerms; ++p) next.misled[p] = std::max(prev.misled[p], prev.trusted[p] - m.misled_cost) + frame;
  if (from)
    for (int p = 0; p < kPerms; ++p) {
      const int s = src[p];
      (*from)[p] = static_cast<uint8_t>(prev.misled[s] > prev.trusted[s] ? kPerms + s : s);  // ties: trusted
      (*from)[kPerms + p] = static_cast<uint8_t>(prev.misled[p] >= prev.trusted[p] - m.misled_cost ? kPerms + p : p);
    }
  normalise(next);
}

void LabelFilter::reset() noexcept {
  s_ = LabelScores::start(m_);
  best_ = 0;
  margin_ = 0;
}

int LabelFilter::update(const LabelStep& step) noexcept {
  LabelScores next;
  label_step(m_, s_, step, next, nullptr);
  s_ = next;
  std::array<float, kPerms> v;
  for (int p = 0; p < kPerms; ++p) v[p] = s_.of(p);
  const float top = max_of(v);
  best_ = first_of(v, top);
  v[best_] = kNegInf;
  margin_ = top - max_of(v);  // over the runner-up
  return best_;
}

void label_viterbi(const LabelModel& m, const std::vector<LabelStep>& steps, std::vector<uint8_t>& best, std::vector<float>& margin,
                   size_t block_frames) {
  const size_t n = steps.size();
  best.assign(n, 0);
  margin.assign(n, 0);
  if (n == 0) return;
  const bool misled = m.misled_cost > 0;
  // Checkpointed: the forward scores are kept only at the end of each block of kBlock frames,
  // and each block's scores and back-pointers are computed again on the way back (the same
  // operations in the same order, so the same numbers). A whole take then costs 960 B per
  // block instead of 1.2 kB per frame (an hour at 240 Hz: 1 GB).
  const size_t kBlock = std::max<size_t>(1, block_frames);
  const size_t blocks = (n + kBlock - 1) / kBlock;
  std::vector<LabelScores> before(blocks);  // alpha at the frame before each block's first
  const LabelScores start = LabelScores::start(m);
  LabelScores a, next;
  label_step(m, start, steps[0], a, nullptr);
  for (size_t t = 1; t < n; ++t) {
    if (t % kBlock == 0) before[t / kBlock] = a;
    label_step(m, a, steps[t], next, nullptr);
    a = next;
  }
  int p = a.best_state();
  std::vector<LabelScores> alpha(std::min(n, kBlock));
  std::vector<LabelFrom> from(std::min(n, kBlock));
  // Margins from the max-marginals alpha + beta; beta runs backwards through the same
  // (symmetric) transitions: with e the evidence of frame t + 1 in each state,
  //   beta_t(trusted p) = max(T(beta_{t+1} + e)(p), beta_{t+1}(misled p) + e - misled_cost),
  //   beta_t(misled p)  = max(T(beta_{t+1} + e)(p), beta_{t+1}(misled p) + e),
  // where T is the transitions into trusted. Without the misled state, the trusted scores alone.
  LabelScores beta;
  beta.trusted.fill(0);
  beta.misled.fill(misled ? 0 : kNegInf);
  std::array<float, kPerms> tmp, x;
  for (size_t b = blocks; b-- > 0;) {
    const size_t t0 = b * kBlock, t1 = std::min(n, t0 + kBlock);
    label_step(m, b == 0 ? start : before[b], steps[t0], alpha[0], &from[0]);
    for (size_t t = t0 + 1; t < t1; ++t) label_step(m, alpha[t - 1 - t0], steps[t], alpha[t - t0], &from[t - t0]);
    for (size_t t = t1; t-- > t0;) {
      best[t] = static_cast<uint8_t>(p % kPerms);
      if (t > 0) p = from[t - t0][static_cast<size_t>(p)];
    }
    for (size_t t = t1; t-- > t0;) {
      float on = kNegInf, off = kNegInf;
      const LabelScores& al = alpha[t - t0];
      for (int q = 0; q < kPerms; ++q) {
        const float v = std::max(al.trusted[q] + beta.trusted[q], al.misled[q] + beta.misled[q]);
        if (q == best[t]) on = v;
        else off = std::max(off, v);
      }
      margin[t] = on - off;
      if (t == 0) break;
      tmp = beta.trusted;
      const float own_best = observe(m, steps[t], tmp);
      transition(m, tmp, steps[t], x, nullptr);
      if (misled) {
        const float frame = own_best - m.misled_step_cost(steps[t].dt);
        for (int q = 0; q < kPerms; ++q) {
          const float stay = beta.misled[q] + frame;
          beta.trusted[q] = std::max(x[q], stay - m.misled_cost);
          beta.misled[q] = std::max(x[q], stay);
        }
        normalise(beta);
      } else {
        beta.trusted = x;
        normalise(beta.trusted);
      }
    }
  }
}

void label_fixed_lag(const LabelModel& m, const std::vector<LabelStep>& steps, int lag, std::vector<uint8_t>& best) {
  const size_t n = steps.size();
  best.assign(n, 0);
  if (n == 0) return;
  const size_t L = static_cast<size_t>(std::max(0, lag));
  // Back-pointers of the last L + 1 frames only: a trace never goes further back.
  const size_t ring = std::min(n, L + 1);
  std::vector<LabelFrom> from(ring);
  auto at = [&](size_t t) -> LabelFrom& { return from[t % ring]; };
  LabelScores s = LabelScores::start(m), next;
  auto argmax = [&] { return s.best_state(); };  // the live filter's best permutation, in its better state
  auto trace = [&](size_t t, size_t back) {  // state at t - back on the best path through t
    int p = argmax();
    for (size_t k = 0; k < back; ++k) p = at(t - k)[static_cast<size_t>(p)];
    return p;
  };
  for (size_t t = 0; t < n; ++t) {
    label_step(m, s, steps[t], next, &at(t));
    s = next;
    if (t >= L) best[t - L] = static_cast<uint8_t>(trace(t, L) % kPerms);
  }
  // The frames still held at the end: the best sequence through the last frame.
  int p = argmax();
  for (size_t t = n; t-- > 0;) {
    if (t + L < n) break;
    best[t] = static_cast<uint8_t>(p % kPerms);
    p = at(t)[static_cast<size_t>(p)];
  }
}

}  // namespace ft
