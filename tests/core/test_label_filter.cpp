// The label filter: which of five tracks is which finger, from evidence over time.
#include <gtest/gtest.h>

#include <random>
#include <set>

#include "fingertrack/core/label_filter.h"

namespace ft {
namespace {

// A frame in which the labeller says "track k is finger want[k]" with the given certainty.
LabelStep says(const std::array<int, 5>& want, float sure = 8.0f) {
  LabelStep s;
  s.observed = true;
  for (int k = 0; k < 5; ++k)
    for (int f = 0; f < 5; ++f) s.cost[k][f] = f == want[k] ? 0.0f : sure;
  return s;
}
const std::array<int, 5> kId{0, 1, 2, 3, 4}, kSwap12{0, 2, 1, 3, 4}, kShift{0, 2, 3, 4, 1};

int index_of(const std::array<int, 5>& p) { return permutation_index(p); }

TEST(LabelFilter, PermutationTables) {
  const auto& P = permutations();
  std::set<std::array<uint8_t, 5>> seen(P.begin(), P.end());
  EXPECT_EQ(seen.size(), 120u);
  EXPECT_EQ(index_of(kId), 0);
  for (int p = 0; p < kPerms; ++p) {
    std::array<int, 5> f;
    for (int k = 0; k < 5; ++k) f[k] = P[p][k];
    EXPECT_EQ(index_of(f), p);
  }
  std::set<std::pair<int, int>> pairs;
  for (int q = 0; q < kPairs; ++q) {
    const auto [i, j] = track_pair(q);
    EXPECT_LT(i, j);
    pairs.insert({i, j});
  }
  EXPECT_EQ(pairs.size(), 10u);
}

TEST(LabelFilter, FollowsConsistentEvidence) {
  LabelFilter f;
  for (int t = 0; t < 5; ++t) f.update(says(kSwap12));
  EXPECT_EQ(f.best(), index_of(kSwap12));
  EXPECT_GT(f.margin(), 5.0f);
}

LabelModel without_misled() {
  LabelModel m;
  m.misled_cost = 0;
  return m;
}

// Tracks that never came close: a labeller that suddenly says otherwise is not believed at
// once (markers do not change fingers by themselves), only if it keeps saying so.
TEST(LabelFilter, WithoutAmbiguityLabelsHaveInertia) {
  const LabelModel m = without_misled();
  LabelFilter f(m);
  for (int t = 0; t < 50; ++t) f.update(says(kId));
  int frames = 0;
  while (f.best() == index_of(kId) && frames < 1000) f.update(says(kSwap12)), ++frames;
  // Two tracks' evidence flips (each capped): change_cost / (w * 2 * max_cost) frames at least.
  const float per_frame = m.evidence_weight * 2 * m.max_cost;
  EXPECT_GE(frames, static_cast<int>(m.change_cost / per_frame) - 1);
  EXPECT_LE(frames, static_cast<int>(m.change_cost / per_frame) + 3);
  EXPECT_EQ(f.best(), index_of(kSwap12));  // and then it does follow
  // With the misled state (the default), the labeller saying otherwise is taken to be misled
  // while the labelling it now gives was not given for longer (a labelling it contradicted all
  // along is one it might have been misled about all along): after N frames of one, N frames
  // of the other, up to (change - misled) / misled_frame_cost frames.
  const LabelModel d;
  for (const int n : {50, 400, 8000}) {
    LabelFilter g(d);
    for (int t = 0; t < n; ++t) g.update(says(kId));
    frames = 0;
    while (g.best() == index_of(kId) && frames < 10000) {
      g.update(says(kSwap12));
      if (++frames == 20) {
        EXPECT_TRUE(g.misled()) << n;
      }
    }
    const int expect = std::min(n, static_cast<int>((d.change_cost - d.misled_cost) / d.misled_frame_cost));
    EXPECT_GE(frames, expect - 5) << n;
    EXPECT_LE(frames, expect + 5) << n;
    EXPECT_EQ(g.best(), index_of(kSwap12)) << n;
    EXPECT_FALSE(g.misled()) << n;
  }
}

// A misled labeller's labels are held for a time, not a number of frames: the same episode at
// 100 and 240 Hz (a swap that continuity finds implausible, 25 nats, where the labeller turns,
// then the labeller sure of the swap, after 5 s of the labels) keeps the tracks' labels for the same seconds, about
// (swap_base + 25 - misled_cost) / misled_cost_per_s. Before 2026-12-22 the cost was per frame,
// and 240 Hz gave up the labels 2.4 times sooner than 100 Hz.
TEST(LabelFilter, AMisledStateCostsTimeNotFrames) {
  const LabelModel m;
  std::array<double, 2> held{};
  for (const int r : {0, 1}) {
    const double rate = r == 0 ? 100.0 : 240.0;
    LabelFilter f(m);
    auto step = [&](const std::array<int, 5>& want) {
      LabelStep s = says(want);
      s.dt = 1.0 / rate;
      return s;
    };
    for (int t = 0; t < static_cast<int>(5 * rate); ++t) f.update(step(kId));  // long enough not to bound the hold
    LabelStep turn = step({1, 0, 2, 3, 4});
    turn.swap[0] = 25.0f;  // pair (0, 1), where the labeller turns
    f.update(turn);
    int frames = 1;
    while (f.best() == index_of(kId) && frames < 10 * rate) f.update(step({1, 0, 2, 3, 4})), ++frames;
    held[r] = frames / rate;
  }
  const double expect = (m.swap_base + 25.0 - m.misled_cost) / m.misled_cost_per_s;
  EXPECT_NEAR(held[0], expect, 0.1);
  EXPECT_NEAR(held[1], expect, 0.1);
  EXPECT_NEAR(held[0], held[1], 0.03);
  // Steps of unknown duration cost a frame each, as before.
  EXPECT_FLOAT_EQ(m.misled_step_cost(0), m.misled_frame_cost);
  EXPECT_FLOAT_EQ(m.misled_step_cost(0.01), 0.01f * m.misled_cost_per_s);
  EXPECT_FLOAT_EQ(m.misled_step_cost(1.0), 0.05f * m.misled_cost_per_s);  // a gap counts as 50 ms
}

// Simulated hard case 10 in small: thumb and index tips 2 cm apart round a handle, tracked
// without a break, and a labeller that drifts into swapping them for 1.3 s (150 frames at 120
// Hz), sure of it. The tracks' continuity says they did not trade markers (a swap of tips that
// far apart costs ~200 nats at the 1 mm sd); the labeller's mistake is one mistake, not 150
// independent ones: the labels stay. Without the misled state they follow it within a few frames.
TEST(LabelFilter, AMisledLabellerDoesNotCarryTracksThatStayedApart) {
  auto apart = [](LabelStep s) {
    s.swap[0] = 200.0f;  // pair (0, 1): thumb and index
    return s;
  };
  for (const bool misled : {true, false}) {
    LabelFilter f(misled ? LabelModel{} : without_misled());
    int wrong = 0, misled_frames = 0;
    for (int t = 0; t < 400; ++t) {
      const bool fooled = t >= 200 && t < 350;
      f.update(apart(says(fooled ? std::array<int, 5>{1, 0, 2, 3, 4} : kId)));
      wrong += f.best() != index_of(kId);
      misled_frames += f.misled();
    }
    if (misled) {
      EXPECT_EQ(wrong, 0);
      EXPECT_GE(misled_frames, 140);  // and it says so
      EXPECT_LE(misled_frames, 150);
    } else {
      EXPECT_GT(wrong, 100);
    }
  }
}

// The other way round: tracks taken up anew while the labeller was wrong get its wrong labels
// (20 frames); once it says otherwise the filter turns within as many frames (the labelling
// before, with the labeller misled since the refill, against the new one with the labeller
// misled since it turned), sooner than without the misled state.
TEST(LabelFilter, AWrongLabellingIsUndoneAsSoonAsTheLabellerTurns) {
  std::array<int, 2> frames{};
  for (const bool misled : {true, false}) {
    LabelFilter f(misled ? LabelModel{} : without_misled());
    for (int t = 0; t < 50; ++t) f.update(says(kId));
    LabelStep r = says(kSwap12);
    r.refilled = 0b00110;  // tracks 1 and 2
    f.update(r);
    EXPECT_EQ(f.best(), index_of(kSwap12));
    for (int t = 0; t < 20; ++t) f.update(says(kSwap12));
    EXPECT_EQ(f.best(), index_of(kSwap12));
    int& n = frames[misled ? 0 : 1];
    while (f.best() != index_of(kId) && n < 1000) f.update(says(kId)), ++n;
    EXPECT_EQ(f.best(), index_of(kId));
  }
  EXPECT_LE(frames[0], 21);
  EXPECT_LT(frames[0], frames[1]);
}

// The same evidence where the two tracks passed close to each other: followed within a frame or two.
TEST(LabelFilter, AmbiguousTracksSwapQuickly) {
  LabelFilter f;
  for (int t = 0; t < 50; ++t) f.update(says(kId));
  int frames = 0;
  while (f.best() == index_of(kId) && frames < 100) {
    LabelStep s = says(kSwap12);
    s.swap[4] = 0.5f;  // pair (1, 2)
    f.update(s);
    ++frames;
  }
  EXPECT_LE(frames, 2);
  EXPECT_EQ(f.best(), index_of(kSwap12));
}

// A ghost among the tips: one frame of a confident labeller saying "shifted by one" changes nothing.
TEST(LabelFilter, OneConfidentWrongFrameChangesNothing) {
  LabelFilter f;
  for (int t = 0; t < 50; ++t) f.update(says(kId));
  for (int t = 0; t < 3; ++t) f.update(says(kShift, 100.0f));  // extreme costs are capped
  EXPECT_EQ(f.best(), index_of(kId));
}

// Tracks taken up anew get whatever labels the evidence gives them, at once; the others keep theirs.
TEST(LabelFilter, RefilledTracksTakeTheEvidencesLabels) {
  LabelFilter f;
  for (int t = 0; t < 50; ++t) f.update(says(kId));
  LabelStep s = says(kSwap12);
  s.refilled = 0b00110;  // tracks 1 and 2
  f.update(s);
  EXPECT_EQ(f.best(), index_of(kSwap12));
  // Not a way to change the labels of tracks that were not taken up anew.
  LabelFilter g;
  for (int t = 0; t < 50; ++t) g.update(says(kId));
  LabelStep r = says(kShift);
  r.refilled = 0b00001;  // only track 0: the shift concerns tracks 1-4
  g.update(r);
  EXPECT_EQ(g.best(), index_of(kId));
}

TEST(LabelFilter, HeldTipsGiveNoEvidence) {
  LabelFilter f;
  for (int t = 0; t < 20; ++t) f.update(says(kId));
  LabelStep none;
  const float before = f.margin();
  for (int t = 0; t < 100; ++t) f.update(none);
  EXPECT_EQ(f.best(), 0);                   // nothing is decided without evidence
  EXPECT_LE(f.margin(), before + 1e-4f);    // and nothing grows surer
  EXPECT_NEAR(f.margin(), before, 1e-3);
}

// Offline, the evidence after an ambiguous moment decides it. Two tracks pass near each other
// while hidden from the labeller (no evidence) and really trade identities; once they part, a
// weak labeller says so. Live, that weak evidence must first pay for the swap: frames late.
// Offline, the swap is placed where they met.
TEST(LabelFilter, ViterbiUsesWhatComesAfter) {
  std::vector<LabelStep> steps;
  for (int t = 0; t < 40; ++t) steps.push_back(says(kId));
  for (int t = 0; t < 5; ++t) {
    LabelStep s;  // not observed
    s.swap[4] = 8.0f;  // a swap of tracks 1 and 2 was possible, not likely
    steps.push_back(s);
  }
  for (int t = 0; t < 120; ++t) steps.push_back(says(kSwap12, 1.0f));
  LabelFilter live;
  int live_wrong = 0;
  for (size_t t = 0; t < steps.size(); ++t) {
    const int b = live.update(steps[t]);
    if (t >= 45 && b != index_of(kSwap12)) ++live_wrong;
  }
  std::vector<uint8_t> best;
  std::vector<float> margin;
  label_viterbi(without_misled(), steps, best, margin);
  int offline_wrong = 0;
  for (size_t t = 0; t < steps.size(); ++t) offline_wrong += (t < 40 && best[t] != 0) || (t >= 45 && best[t] != index_of(kSwap12));
  EXPECT_GT(live_wrong, 10);
  EXPECT_EQ(offline_wrong, 0);
  // Where the tracks met, either labelling fits what was seen: small margins; elsewhere large.
  EXPECT_LT(margin[42], margin[10]);
  EXPECT_GT(margin[10], 10.0f);
  EXPECT_GT(margin[100], 10.0f);
}

// The fixed lag lies between the two: no lag is the live filter, a lag as long as the take is
// the whole-take Viterbi, and a lag longer than the live filter's wrong run undoes it.
TEST(LabelFilter, FixedLagBetweenLiveAndWholeTake) {
  std::vector<LabelStep> steps;
  for (int t = 0; t < 40; ++t) steps.push_back(says(kId));
  for (int t = 0; t < 5; ++t) {
    LabelStep s;
    s.swap[4] = 8.0f;
    steps.push_back(s);
  }
  for (int t = 0; t < 120; ++t) steps.push_back(says(kSwap12, 1.0f));
  LabelFilter live;
  std::vector<uint8_t> live_best, lag0, lag_all, lag30, viterbi;
  std::vector<float> margin;
  int last_wrong = -1;
  for (size_t t = 0; t < steps.size(); ++t) {
    live_best.push_back(static_cast<uint8_t>(live.update(steps[t])));
    if (t >= 45 && live_best.back() != index_of(kSwap12)) last_wrong = static_cast<int>(t);
  }
  label_fixed_lag(LabelModel{}, steps, 0, lag0);
  EXPECT_EQ(lag0, live_best);
  for (const LabelModel& m : {LabelModel{}, without_misled()}) {
    label_fixed_lag(m, steps, static_cast<int>(steps.size()), lag_all);
    label_viterbi(m, steps, viterbi, margin);
    EXPECT_EQ(lag_all, viterbi) << m.misled_cost;
  }
  ASSERT_GT(last_wrong, 45);
  const int run = last_wrong - 45 + 1;  // the live filter's wrong run after the meeting
  label_fixed_lag(LabelModel{}, steps, run + 5, lag30);
  for (size_t t = 45; t < steps.size(); ++t) EXPECT_EQ(lag30[t], index_of(kSwap12)) << t;
  std::vector<uint8_t> none;
  label_fixed_lag(LabelModel{}, {}, 10, none);
  EXPECT_TRUE(none.empty());
}


// A long take of evidence that changes its mind: random labeller costs, swaps sometimes
// plausible, frames unobserved, tracks taken up anew.
std::vector<LabelStep> random_steps(size_t n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<LabelStep> steps(n);
  std::array<int, 5> truth = kId;
  for (size_t t = 0; t < n; ++t) {
    if (u(rng) < 0.01f) std::swap(truth[rng() % 5], truth[rng() % 5]);
    LabelStep& s = steps[t];
    s.observed = u(rng) > 0.1f;
    for (int k = 0; k < 5; ++k)
      for (int f = 0; f < 5; ++f) s.cost[k][f] = f == truth[k] ? 2.0f * u(rng) : 1.0f + 6.0f * u(rng);
    for (auto& w : s.swap) w = u(rng) < 0.05f ? 3.0f * u(rng) : std::numeric_limits<float>::infinity();
    if (u(rng) < 0.01f) s.refilled = static_cast<uint8_t>(1u << (rng() % 5));
  }
  return steps;
}

// Checkpointing is a matter of memory only: any block size gives the same labels and margins
// as one block holding the whole take (the plain Viterbi).
TEST(LabelFilter, CheckpointedViterbiEqualsThePlainOne) {
  const auto steps = random_steps(5000, 3);
  LabelModel with;  // with the misled state
  with.change_cost = 20;  // so that the labels follow the random truth's changes,
  with.misled_frame_cost = 0.5f;  // rather than stay misled all along
  for (const LabelModel& m : {with, without_misled()}) {
    std::vector<uint8_t> plain, best;
    std::vector<float> plain_margin, margin;
    label_viterbi(m, steps, plain, plain_margin, steps.size());
    std::set<uint8_t> seen(plain.begin(), plain.end());
    EXPECT_GT(seen.size(), 3u);  // the evidence changed its mind often enough to test anything
    for (const size_t block : {size_t{1}, size_t{7}, size_t{1024}, size_t{4999}}) {
      label_viterbi(m, steps, best, margin, block);
      EXPECT_EQ(best, plain) << block;
      EXPECT_EQ(margin, plain_margin) << block;
    }
  }
}

// The margins with the misled state: never negative, zero nowhere the labels are clear, and a
// misled state that costs too much to enter gives the margins of the model without it.
TEST(LabelFilter, ViterbiMarginsWithTheMisledState) {
  const auto steps = random_steps(3000, 5);
  LabelModel with;
  with.change_cost = 20;  // so that the labels follow the random truth's changes,
  with.misled_frame_cost = 0.5f;  // rather than stay misled all along
  LabelModel never = with;
  never.misled_cost = 1e6f;
  LabelModel none = with;
  none.misled_cost = 0;
  std::vector<uint8_t> best_with, best_never, best_none;
  std::vector<float> m_with, m_never, m_none;
  label_viterbi(with, steps, best_with, m_with);
  label_viterbi(never, steps, best_never, m_never);
  label_viterbi(none, steps, best_none, m_none);
  EXPECT_EQ(best_never, best_none);
  for (size_t t = 0; t < steps.size(); ++t) {
    ASSERT_GE(m_with[t], 0.0f) << t;
    ASSERT_NEAR(m_never[t], m_none[t], 1e-3f * std::max(1.0f, m_none[t])) << t;
  }
  size_t differ = 0;
  for (size_t t = 0; t < steps.size(); ++t) differ += best_with[t] != best_none[t];
  EXPECT_GT(differ, 0u);  // the state changes what the whole take says somewhere
}

// The fixed lag keeps only the last lag + 1 frames of back-pointers; the same labels as
// tracing back through all of them.
TEST(LabelFilter, FixedLagEqualsATraceThroughTheWholeTake) {
  const auto steps = random_steps(3000, 4);
  const LabelModel m;  // with the misled state: the traces run through both
  std::vector<LabelFrom> from(steps.size());
  std::vector<LabelScores> score(steps.size());
  LabelScores s = LabelScores::start(m);
  size_t misled = 0;
  for (size_t t = 0; t < steps.size(); ++t) {
    label_step(m, s, steps[t], score[t], &from[t]);
    s = score[t];
    misled += s.best_state() >= kPerms;
  }
  EXPECT_GT(misled, 10u);  // the random labeller misleads it now and then
  auto argmax = [](const LabelScores& a) { return a.best_state(); };
  for (const int lag : {0, 1, 7, 120}) {
    std::vector<uint8_t> got;
    label_fixed_lag(m, steps, lag, got);
    ASSERT_EQ(got.size(), steps.size());
    const size_t L = static_cast<size_t>(lag), n = steps.size();
    for (size_t t = 0; t < n; ++t) {
      const size_t end = std::min(n - 1, t + L);  // the frame whose best path labels t
      int p = argmax(score[end]);
      for (size_t k = end; k > t; --k) p = from[k][static_cast<size_t>(p)];
      ASSERT_EQ(got[t], p % kPerms) << "lag " << lag << ", frame " << t;
    }
  }
}

}  // namespace
}  // namespace ft
