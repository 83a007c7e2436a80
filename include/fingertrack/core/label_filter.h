// Labelling with memory: which of five tracked fingertips is which finger, decided from the
// evidence of every frame so far (live) or of the whole take (offline), not frame by frame.
//
// The state is one of the 120 permutations "track k is finger perm[k]", each with the
// labeller either trusted or misled. Each frame adds
//   - trusted: the labeller's evidence, -w * sum_k min(cost[k][perm[k]], max_cost) (cost = -log p
//     of the labeller, capped so that no single frame is decisive, and weighted down because its
//     errors persist over neighbouring frames);
//   - misled: what the labeller's own best labelling would cost (its evidence set aside) plus
//     misled_frame_cost; entering it costs misled_cost. A labeller fooled by a pose (thumb and
//     index 2 cm apart round a handle) is wrong for as long as the pose lasts, a second or more:
//     its evidence then is one mistake, not a hundred independent frames. Tracks whose
//     continuity says they did not trade markers keep their labels through it, while a wrong
//     labelling (given to a track taken up anew by a misled labeller) is still undone once the
//     labeller has said otherwise for about as long as it said the wrong thing: the labelling
//     misled since the refill then costs less than the one misled since the labeller turned;
// and allows these transitions from the frame before (from either state into trusted):
//   - nothing changes: free;
//   - tracks i and j trade identities: swap_base + swap[i][j], where swap[i][j] says how
//     plausible it is that the continuity took i's marker for j's and j's for i's this frame
//     (tips that pass close to each other: small; far apart: large);
//   - tracks taken up anew (after being unseen longer than the hold) may be any fingers the
//     others leave: refill_cost;
//   - anything else: change_cost, so that evidence that keeps contradicting a wrong state
//     undoes it within change_cost / (w * margin) frames.
// Live, the best permutation after each frame is taken (max-product filtering); offline, the
// best sequence of permutations over the whole take (Viterbi), with each frame's margin against
// the best sequence that labels it otherwise. Neither allocates per frame.
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

namespace ft {

inline constexpr int kPerms = 120;
inline constexpr int kPairs = 10;  ///< pairs of five tracks

/// The 120 permutations (perm[k]: finger of track k), in lexicographic order; index 0 is the identity.
const std::array<std::array<uint8_t, 5>, kPerms>& permutations() noexcept;
/// Index of a permutation given as finger of track (each 0-4 once).
int permutation_index(const std::array<int, 5>& finger_of_track) noexcept;
/// The tracks of pair p (0-9): (0,1), (0,2), ... (3,4).
std::array<int, 2> track_pair(int p) noexcept;

struct LabelModel {
  float evidence_weight = 0.35f;  ///< w: the labeller's -log p per frame, scaled
  float max_cost = 6.0f;          ///< -log p per track is capped here: an overconfident labeller (a ghost among the
                                  ///< tips) must not outweigh the history in one frame (as an outlier share of e^-6 would)
  float swap_base = 3.0f;         ///< cost of two tracks trading identities, beyond the association's
  float change_cost = 200.0f;     ///< any other change of labels: markers do not change fingers by themselves
  float refill_cost = 0.5f;       ///< labels of tracks taken up anew
  float settle_swap = 1.0f;       ///< while a track taken up anew settles (settle_s), it trades identities at this cost
  double settle_s = 0.2;          ///< how long that lasts (s)
  /// Entering the misled state (nats); 0: no such state. Anything from 12 to 18 gave the same
  /// labels on the simulated hard cases, ordinary motion and the real capture (docs/real-hands.md).
  float misled_cost = 15.0f;
  /// Each second misled costs this beyond the labeller's own best (nats): a labeller's mistake
  /// lasts a time, not a number of frames. 5: 0.05 a frame at 100 Hz, where it was chosen on the
  /// real capture; 0.021 at 240 Hz (0.05 a frame there before 2026-12-22 held a misled labeller's
  /// labels for 2.4 times less long: docs/real-hands.md). Steps of unknown duration
  /// (LabelStep::dt 0) cost misled_frame_cost.
  float misled_cost_per_s = 5.0f;
  float misled_frame_cost = 0.05f;  ///< each step of unknown duration misled costs this beyond the labeller's own best
  /// What one step misled costs: dt seconds (clamped to 50 ms: a gap in the frames is no
  /// evidence either way), or one frame of unknown duration.
  float misled_step_cost(double dt) const noexcept {
    return dt > 0 ? static_cast<float>(misled_cost_per_s * (dt < 0.05 ? dt : 0.05)) : misled_frame_cost;
  }
};

/// The model of the offline pass (label_viterbi over a whole take): changes of labels other
/// than swaps and refills cost 2000 (they must be borne out for far longer than a labeller's
/// mistake lasts), measured on the hard-case set and the real capture; with the misled state
/// as live (docs/real-hands.md).
inline LabelModel whole_take_label_model() noexcept {
  LabelModel m;
  m.change_cost = 2000.0f;
  return m;
}

/// What one frame says about the labels of the five tracks.
struct LabelStep {
  bool observed = false;                         ///< the labeller ran on the five tracks
  std::array<std::array<float, 5>, 5> cost{};    ///< cost[track][finger]: the labeller's -log p
  std::array<float, kPairs> swap{};              ///< per pair: how implausible a swap of the two is (>= 0; infinity: impossible)
  uint8_t refilled = 0;                          ///< bit k: track k taken up anew this frame
  double dt = 0;                                 ///< seconds since the step before (0: unknown)
  LabelStep() { swap.fill(std::numeric_limits<float>::infinity()); }
};

/// Scores (log, relative to the best) of the 120 permutations with the labeller trusted and
/// misled; -infinity: impossible (misled, in a model without that state).
struct LabelScores {
  std::array<float, kPerms> trusted{}, misled{};
  /// The start: every permutation equally likely, the labeller trusted.
  static LabelScores start(const LabelModel& m) noexcept;
  /// Best score of permutation p in either state.
  float of(int p) const noexcept { return trusted[p] > misled[p] ? trusted[p] : misled[p]; }
  /// The best permutation (the first of equals) in its better state: p (trusted) or kPerms + p (misled).
  int best_state() const noexcept;
};
/// Where each state of the next frame came from: index p (trusted) or kPerms + p (misled).
using LabelFrom = std::array<uint8_t, 2 * kPerms>;

/// Live: the belief over the 120 permutations, updated frame by frame.
class LabelFilter {
 public:
  explicit LabelFilter(const LabelModel& m = {}) noexcept : m_(m) { reset(); }
  /// Forgets everything: every permutation equally likely.
  void reset() noexcept;
  /// Adds one frame; returns the best permutation now.
  int update(const LabelStep& step) noexcept;
  int best() const noexcept { return best_; }
  /// Score of the best permutation minus that of the runner-up (0: undecided).
  float margin() const noexcept { return margin_; }
  const LabelScores& scores() const noexcept { return s_; }
  /// Whether the best permutation's best state is the misled one (its labels kept over the labeller's).
  bool misled() const noexcept { return s_.misled[best_] > s_.trusted[best_]; }
  const LabelModel& model() const noexcept { return m_; }

 private:
  LabelModel m_;
  LabelScores s_{};
  int best_ = 0;
  float margin_ = 0;
};

/// One transition and observation of the model: next from prev (max-product), with from the
/// state each came from. Shared by the filter and the fixed-lag passes.
void label_step(const LabelModel& m, const LabelScores& prev, const LabelStep& step, LabelScores& next, LabelFrom* from) noexcept;

/// Offline: the best sequence of permutations for the steps of a whole take (Viterbi), and per
/// frame the margin of that sequence over the best one that labels the frame otherwise.
/// Memory: the scores are kept every block_frames frames and recomputed per block on the way
/// back (the same numbers for any block size), so a take costs its steps and little more.
/// The margin compares the best sequence with the best one that gives the frame another
/// permutation, in either state.
void label_viterbi(const LabelModel& m, const std::vector<LabelStep>& steps, std::vector<uint8_t>& best, std::vector<float>& margin,
                   std::size_t block_frames = 1024);

/// Fixed lag: the labels a live tracker with a lag of lag frames gives (LaggedTracker): frame t
/// from the best sequence through frame t + lag; the last lag frames from the best sequence
/// through the last frame. lag 0: the live filter's labels.
void label_fixed_lag(const LabelModel& m, const std::vector<LabelStep>& steps, int lag, std::vector<uint8_t>& best);

}  // namespace ft
