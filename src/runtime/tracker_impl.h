// The real-time tracker's internals (tracker.cpp): the model's networks and a tracker's state,
// with the stages of a frame. In a header of their own so that the stages can be tested one by
// one (tests/runtime/test_tracker_stages.cpp); nothing outside src/runtime and its tests uses it.
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <numbers>

#include "fingertrack/core/label_filter.h"
#include "fingertrack/core/labelling.h"
#include "fingertrack/runtime/tracker.h"
#include "runtime/fixed_mlp.h"

namespace ft {

namespace detail {

inline constexpr int kMaxCandidates = 32;

// One Euro filter (Casiez, Roussel & Vogel, CHI 2012) on one value.
struct OneEuro {
  double x = 0, dx = 0, t = -1;
  static double alpha(double cutoff, double dt) {
    const double tau = 1.0 / (2 * std::numbers::pi * cutoff);
    return 1.0 / (1.0 + tau / dt);
  }
  double filter(double v, double time, double min_cutoff, double beta, double d_cutoff) noexcept {
    if (t < 0 || time <= t) {
      t = time;
      x = v;
      dx = 0;
      return v;
    }
    const double dt = time - t;
    t = time;
    const double d = (v - x) / dt;
    dx += alpha(d_cutoff, dt) * (d - dx);
    const double cutoff = min_cutoff + beta * std::abs(dx);
    x += alpha(cutoff, dt) * (v - x);
    return x;
  }
};

inline constexpr int kBatch = 64;
struct BatchScratch {
  Eigen::Matrix<float, 15, kBatch> x, xs, xo;  // xo: the labeller's orders (TrackerConfig::labeller_orders)
  Eigen::Matrix<float, kernels::kH, kBatch> h, g;
  Eigen::Matrix<float, 5, kBatch> yc;
  Eigen::Matrix<float, 25, kBatch> ya;
  Eigen::Matrix<float, 45, kBatch> yp;
  Eigen::Matrix<float, 64, kBatch> pad;  // padded output layers (up to the 60 joint-centre outputs)
};

}  // namespace detail

// The model: networks checked and laid out once, never written after construction.
struct TrackerModel::Nets {
  LabellerKind kind = LabellerKind::Assignment;
  using Codes = kernels::FixedMlp<5>;
  using Assign = kernels::FixedMlp<25>;
  using Pose = kernels::FixedMlp<45>;
  using Centres = kernels::FixedMlp<60>;  // the 20 joint centres, when the bundle has them
  Codes codes;
  Assign assign;
  Pose pose;
  Centres centres;
  bool has_centres = false;
  float default_scale = 0.15f;

  void labeller_from(const kernels::V15& x, float* out) const noexcept {
    if (kind == LabellerKind::Codes) {
      Eigen::Matrix<float, 5, 1> y;
      codes.forward(x, y);
      for (int i = 0; i < 5; ++i) out[i] = y[i];
    } else {
      Eigen::Matrix<float, 25, 1> y;
      assign.forward(x, y);
      for (int i = 0; i < 25; ++i) out[i] = y[i];
    }
  }
  // The labeller's logits for the slots of x as TrackerConfig::labeller_orders asks: 1, the
  // network once in the given order; 5 (an assignment labeller only; a codes labeller runs
  // once), the network on the five cyclic shifts of the slots sorted by azimuth and each
  // slot's log-probabilities averaged over them. The network is not quite indifferent to the
  // slots' order (the real capture: 98.29 % of single-frame labels right over one shuffle,
  // 98.04 % in azimuth order); every marker in every slot once, from an order the markers
  // themselves fix, cancels that and makes the result the same in any input order
  // (docs/real-hands.md, "The labeller in five orders").
  static constexpr int kOrders = 5;
  // The slots of x by azimuth (x[3s + 1]), ties kept in slot order: the first of the orders.
  static void azimuth_order(const kernels::V15& x, int ord[5]) noexcept {
    for (int s = 0; s < 5; ++s) ord[s] = s;
    for (int a = 1; a < 5; ++a)
      for (int b = a; b > 0 && x[3 * ord[b] + 1] < x[3 * ord[b - 1] + 1]; --b) std::swap(ord[b], ord[b - 1]);
  }
  // Order o of x: slot q holds x's slot src[q] = ord[(q + o) % 5].
  static void shifted(const kernels::V15& x, const int ord[5], int o, float* xo, int src[5]) noexcept {
    for (int q = 0; q < 5; ++q) {
      src[q] = ord[(q + o) % 5];
      for (int c = 0; c < 3; ++c) xo[3 * q + c] = x[3 * src[q] + c];
    }
  }
  // Adds each row q's log-probabilities of one order's logits y (minus assignment_costs, the
  // filter's evidence) to row src[q] of sum.
  static void add_log_probs(const float* y, const int src[5], float* sum) noexcept {
    std::array<std::array<float, 5>, 5> cost;
    assignment_costs(y, cost);
    for (int q = 0; q < 5; ++q)
      for (int f = 0; f < 5; ++f) sum[5 * src[q] + f] -= cost[q][f];
  }
  // The mean over the orders of the sums add_log_probs made, in place: the logits to decode.
  static void mean_of_orders(float* sum) noexcept {
    for (int i = 0; i < 25; ++i) sum[i] *= 1.0f / kOrders;
  }
  bool in_orders(int orders) const noexcept { return orders >= kOrders && kind == LabellerKind::Assignment; }
  void labeller_in_orders(const kernels::V15& x, float* out, int orders) const noexcept {
    if (!in_orders(orders)) return labeller_from(x, out);
    int ord[5], src[5];
    azimuth_order(x, ord);
    float sum[25] = {};
    for (int o = 0; o < kOrders; ++o) {
      kernels::V15 xo;
      Eigen::Matrix<float, 25, 1> y;
      shifted(x, ord, o, xo.data(), src);
      assign.forward(xo, y);
      add_log_probs(y.data(), src, sum);
    }
    mean_of_orders(sum);
    std::copy(sum, sum + 25, out);
  }
  void pose_from(const kernels::V15& x, std::array<Eigen::Vector3f, 15>& j, float scale) const noexcept {
    Eigen::Matrix<float, 45, 1> y;
    pose.forward(x, y);
    for (int k = 0; k < 15; ++k) j[k] = y.segment<3>(3 * k) * scale;
  }
  void centres_from(const kernels::V15& x, std::array<Eigen::Vector3f, 20>& c, float scale) const noexcept {
    Eigen::Matrix<float, 60, 1> y;
    centres.forward(x, y);
    for (int k = 0; k < 20; ++k) c[k] = y.segment<3>(3 * k) * scale;
  }
};

// A tracker's state: the model it runs, its configuration, and what it remembers of the frames so far.
struct Tracker::Impl {
  TrackerConfig cfg;
  std::unique_ptr<detail::BatchScratch> batch = std::make_unique<detail::BatchScratch>();
  std::shared_ptr<const TrackerModel> model;  // shared, immutable
  const TrackerModel::Nets* nets = nullptr;   // model's, for the per-frame path
  float scale = 0.15f, default_scale = 0.15f;
  Pose body_T_hand;

  // State.
  bool have_body = false;
  Pose world_T_hand;
  Vec3 last_body_t{0, 0, 0};
  int body_age = 0;
  double body_seen_time = 0;  // time of the last frame with the body (s)
  // Five tracks (continuity only) and which finger each is (the label filter's belief).
  std::array<Eigen::Vector3f, 5> tip{};      // last position per track, hand frame (right-handed)
  std::array<Eigen::Vector3f, 5> tip_before{};  // and the one the frame before, where seen_twice
  uint8_t seen_twice = 0;                    // tracks with the same marker in the last two frames (no newcomer)
  std::array<int, 5> tip_age{};              // frames since seen (the hold itself is a time: TrackerConfig::hold_s)
  std::array<double, 5> seen_time{};         // when each track last had a marker (s)
  LabelFilter filter;
  std::array<int, 5> finger_of_track{0, 1, 2, 3, 4};
  uint8_t pending_refill = 0;                // tracks taken up anew whose labels no labeller has seen yet
  std::array<double, 5> settle_until{};      // a track taken up anew trades labels cheaply until then (time, s)
  double last_run_time = NAN;                // time of the frame before that reached the labels (s); NaN: none
  uint8_t ever_seen = 0;                     // bit k: track k has had a marker since the reset (its tip is a finger's last place)
  LabelStep last_step;                       // what the last frame told the filter
  std::array<int, 5> last_marker_of_track{-1, -1, -1, -1, -1};  // input marker per track, last frame
  // Doubt about markers a track takes again (TrackerConfig::doubt_newcomer_s): per track, the
  // finger the labeller gave it at the last frame it saw all five, how many such frames in a
  // row it said so, and since when (time, frames) a newcomer has been left out.
  std::array<int8_t, 5> lab_ref{};
  std::array<int, 5> lab_ref_n{};
  // A newcomer is doubted only for changing what the labeller has said of a track in this many
  // frames with all five in a row (0.1 s at 240 Hz): not for the labeller undoing a mistake of
  // a few frames (simulated 10-minute take: 16 -> 7 wrong runs > 0.25 s; 3 before, 12-32 the same).
  static constexpr int kSettledFrames = 24;
  uint8_t intact = 0;                        // tracks whose tip since that frame is the one they had then (seen, or back in place)
  uint8_t unvetted = 0;                      // tracks whose marker came anew and no frame has vetted yet
  std::array<double, 5> doubt_since{};
  std::array<int, 5> doubt_frames{};
  std::array<double, 5> steady_since{};      // since when a track has had a vetted marker without a break
  std::array<int, 5> steady_frames{};
  uint8_t steady_paused = 0;                 // tracks hidden after a steady spell: it goes on if the tip comes back in place
  std::array<double, 5> back_since{};        // when the spell went on after a flicker (-inf: it did not)
  std::array<int, 5> back_frames{};
  // Time since `since` (s); from frames at 240 Hz when the caller gives no increasing times.
  static double elapsed(double now, double since, int frames) noexcept { return now > since ? now - since : frames / 240.0; }
  // Markers no track took last frame (ghosts, mostly), hand and world frame, and per marker the
  // tracks that had a marker of their own while it was there: it is none of theirs.
  static constexpr int kSpares = 8;
  static constexpr float kSpareGate = 0.006f;  // a spare's step from frame to frame (m)
  // A held track does not retake a marker this close to another track's (m): a ghost or a split
  // beside that tip. Not more: in a fist the tips come 12 mm apart (simulated 120-s take, seed 71:
  // with 15 mm a middle tip back beside the ring's was kept out 0.79 s).
  static constexpr float kRetakeApart = 0.010f;
  // How far from its held tip a held track may retake a marker: 3 cm + 0.6 m/s x the time unseen,
  // up to 15 cm (tips seen back after 0.1-0.13 s: 7-10 cm, and 12.6 cm after a fast extension
  // while hidden, kept out 0.95 s at 12 cm (simulated 10-minute take); another hand's markers:
  // 18-20 cm).
  static constexpr float kRetakeReach = 0.03f, kRetakeSpeed = 0.6f, kRetakeReachMax = 0.15f;
  // A tip back this close to where its track lost it (m) within TrackerConfig::back_in_place_s
  // is no newcomer (the tips came back within 8 mm: 8, 12 and 20 mm gave the same labels);
  // except in a frame with two tracks' markers closer than kBackInPlaceApart (m): two
  // fingertips' markers do not come that close (simulated since the fingertip contacts: never
  // within 8 mm; the real capture's closest 15.6 mm), tips that passed through each other in the
  // takes of before did (0.8 mm).
  static constexpr float kBackInPlace = 0.012f, kBackInPlaceApart = 0.008f;
  std::array<Eigen::Vector3f, kSpares> spare_h{}, spare_w{};
  std::array<uint8_t, kSpares> spare_not_of{};
  // Tracks whose heading, when the spare appeared, it was nearer than the marker the track took:
  // lost soon after, that track's marker was more likely the ghost (remember_spares).
  std::array<uint8_t, kSpares> spare_fork{};
  std::array<double, kSpares> spare_born{};  // when each spare appeared (s), and frames since
  std::array<int, kSpares> spare_frames{};
  // Where a fingertip can be: between these multiples of the scale from the hand frame's origin
  // (candidates outside are no fingertip's; tips outside make the pose out of range).
  static constexpr float kReachMin = 0.3f, kReachMax = 1.4f;
  static constexpr double kFlicker = 0.03;    // a tip back in place after at most this long (s) keeps its steady spell
  static constexpr double kSpareProof = 0.1;  // how long a track's marker must have been there before a spare (s)
  static constexpr double kYoungSpell = 0.25;  // a marker held less long (s) is young: lost, it no longer speaks against the spares beside it; stepped to, its track keeps its anchor (below)
  // A hidden track that came back by a long step (continue_tracks): where it had lost its tip
  // (hand frame), how far the step went and when; a marker that appears nearer to that place
  // within TrackerConfig::second_look_s of the step is taken instead (the step took a ghost
  // that came first).
  std::array<Eigen::Vector3f, 5> jump_from{};
  std::array<float, 5> jump_dist{};
  std::array<double, 5> jump_time{};
  std::array<int, 5> jump_frames{};
  uint8_t jump_open = 0;
  static constexpr float kSecondLookShare = 0.5f;  // the nearer marker within this share of the step
  static constexpr float kSecondLookNear = 0.020f;  // and within this of where the tip was lost (m; 12 mm before 2026-12-23: a grasp's thumb back 17 mm from there)
  static constexpr float kContestMin = 0.003f;   // a step shorter than this (m) is the tip's own, whatever comes beside it
  static constexpr float kContestShare = 2.0f;   // a new marker within this multiple of the step contests it
  static constexpr float kAnchorLookNear = 0.005f;  // the same look from a young marker's anchor: within this of it (m)
  // A track's anchor: the last marker it was sure of, while the one it holds now is young. A
  // marker a track takes again by a long step, steps to too fast or unlike its step before
  // (kGhostStepSpeed, kGhostAccel), or takes up while held is young until held kYoungSpell; the tip the track had before it, where and when last
  // seen (time, and frames since for callers without times), stays its anchor meanwhile: the
  // young marker may be a ghost, and the tip the track lost what another track takes again
  // (swap_evidence) or what comes back after the young marker went (take_up_dead_tracks).
  std::array<Eigen::Vector3f, 5> anchor{};
  std::array<double, 5> anchor_seen{};
  std::array<int, 5> anchor_frames{};
  uint8_t anchor_open = 0;
  uint8_t anchor_sure = 0;  // anchors held kSpareProof or longer before the step: a young track takes its tip back there (continue_tracks)
  std::array<double, 5> young_since{};
  std::array<int, 5> young_frames{};
  uint8_t young = 0;
  // m/s^2: a marker whose step differs from the step before by more than this (a fingertip's
  // second difference, over the frame time squared) is no tip's own (simulated: 570 and 705 m/s^2
  // where a ghost took over a tip 10 mm off as it went; tips at most 260 m/s^2 at 240 Hz in 8
  // takes, the real capture's 188 at 100 Hz).
  static constexpr float kGhostAccel = 400.0f;
  static constexpr float kGhostStepSpeed = 4.0f;  // m/s: a step from one frame to the next faster than a fingertip moves in the hand
  double since_anchor(const FrameInput& in, int k) const noexcept { return elapsed(in.time, anchor_seen[k], anchor_frames[k]); }
  int n_spare = 0;
  bool have_joints = false;
  std::array<Eigen::Vector3f, 15> joints_h{};  // last good predicted joints, hand frame (right-handed)
  std::array<Eigen::Vector3f, 20> centres_h{};  // and joint centres
  std::array<detail::OneEuro, 45> euro{};    // the 15 predicted joints, hand frame
  std::array<detail::OneEuro, 60> euro_c{};  // the 20 joint centres
  // Online hand scale (when none is given): the 95th percentile of the largest fingertip
  // radius over the last frames with exactly five candidates (features.h's rule). Sampled at
  // most 240 times a second, so that the window spans the same ~17 s at 1000 Hz as at 240 Hz
  // (a short window shrinks the scale while a fist is held, and then rejects extended tips).
  static constexpr int kScaleWindow = 4096;
  static constexpr double kScaleSamplePeriod = 1.0 / 240.0;
  double last_radius_time = -1e300;
  std::array<float, kScaleWindow> radii{}, radii_sorted{};
  int radii_n = 0, radii_pos = 0, since_update = 0;
  bool adaptive = false;
  void observe_radius(float r) noexcept {
    radii[radii_pos] = r;
    radii_pos = (radii_pos + 1) % kScaleWindow;
    radii_n = std::min(radii_n + 1, kScaleWindow);
    if (++since_update >= 120 && radii_n >= 240) {
      since_update = 0;
      std::copy(radii.begin(), radii.begin() + radii_n, radii_sorted.begin());
      const int k = static_cast<int>(0.95 * (radii_n - 1));
      std::nth_element(radii_sorted.begin(), radii_sorted.begin() + k, radii_sorted.begin() + radii_n);
      scale = radii_sorted[k];
    }
  }
  // Scratch, allocated with the tracker.
  std::array<Eigen::Vector3f, detail::kMaxCandidates> cand{};
  std::array<int, detail::kMaxCandidates> cand_index{};

  // Features in float (the same transform as features.h, computed once per frame). The ten
  // angles go through one vectorised atan2 (elevation = asin(y/r) = atan2(y, hypot(x, z))),
  // evaluated in double so that the float features round as libm's would: libm's scalar
  // atan2f/asinf were a third of the per-frame time.
  static void features(const std::array<Eigen::Vector3f, 5>& c, float scale, kernels::V15& x) noexcept {
    using A16 = Eigen::Array<double, 16, 1>;
    A16 num = A16::Zero(), den = A16::Ones();
    double r[5];
    for (int s = 0; s < 5; ++s) {
      const double px = c[s].x(), py = c[s].y(), pz = c[s].z();
      const double h2 = px * px + pz * pz;
      r[s] = std::sqrt(h2 + py * py);
      num[s] = pz, den[s] = px;                      // azimuth
      num[8 + s] = py, den[8 + s] = std::sqrt(h2);  // elevation
    }
    const A16 ang = atan2_vec(num, den);
    for (int s = 0; s < 5; ++s) {
      x[3 * s] = static_cast<float>(r[s] / scale);
      x[3 * s + 1] = static_cast<float>(ang[s] * (1.0 / std::numbers::pi));
      x[3 * s + 2] = static_cast<float>(ang[8 + s] * (2.0 / std::numbers::pi));
    }
  }
  // atan2 on 16 lanes: Cephes' double atan (rational 4/5, relative error ~1e-16) after reducing
  // to [0, 1] by |y|/|x| or |x|/|y| and above 0.66 by atan(a) = pi/4 + atan((a-1)/(a+1)).
  template <class A>
  static A atan2_vec(const A& y, const A& x) noexcept {
    const A ax = x.abs(), ay = y.abs();
    const A hi = ax.max(ay), lo = ax.min(ay);
    const A a = (hi > 0.0).select(lo / hi.max(1e-300), A::Zero());
    const auto big = a > 0.66;
    const A t = big.select((a - 1.0) / (a + 1.0), a);
    const A z = t * t;
    const A p = (((-8.750608600031904122785e-1 * z - 1.615753718733365076637e1) * z - 7.500855792314704667340e1) * z - 1.228866684490136173410e2) * z -
                6.485021904942025371773e1;
    const A q = ((((z + 2.485846490142306297962e1) * z + 1.650270098316988542046e2) * z + 4.328810604912902668951e2) * z + 4.853903996359136964868e2) * z +
                1.945506571482613964425e2;
    A r = t * (z * p / q) + t;
    r = big.select(r + (std::numbers::pi / 4 + 0.5 * 6.123233995736765886130e-17), r);
    r = (ay > ax).select(std::numbers::pi / 2 - r, r);
    r = (x < 0.0).select(std::numbers::pi - r, r);
    return (y < 0.0).select(-r, r);
  }
  // The labeller as the label filter weighs it (TrackerConfig::labeller_orders).
  void labeller_from(const kernels::V15& x, float* out) const noexcept { nets->labeller_in_orders(x, out, cfg.labeller_orders); }
  void labeller_raw(const std::array<Eigen::Vector3f, 5>& c, float* out) const noexcept {
    kernels::V15 x;
    features(c, scale, x);
    // One order: the refill's trials compare combinations by the labeller's confidence, and
    // five orders there made the real capture's second half with ghosts (seed 4) take a ghost
    // for 0.37 s where one order took the tip (and would cost five times each trial).
    nets->labeller_from(x, out);
  }
  void pose_from(const kernels::V15& x, std::array<Eigen::Vector3f, 15>& j) const noexcept { nets->pose_from(x, j, scale); }
  void centres_from(const kernels::V15& x, std::array<Eigen::Vector3f, 20>& c) const noexcept { nets->centres_from(x, c, scale); }

  // A doubt paused with the track's marker gone (its doubt_since and doubt_frames kept): where and
  // when the marker was doubted last. The same marker back there within kDoubtFlicker goes on
  // with that doubt instead of a fresh one (doubt_newcomers; after the state the per-frame path
  // reads every frame, which keeps its layout).
  uint8_t doubt_paused = 0;
  std::array<Eigen::Vector3f, 5> doubt_at{};
  std::array<double, 5> doubt_last{};
  std::array<int, 5> doubt_gap_frames{};  // frames since doubted last (for callers without times)
  static constexpr double kDoubtFlicker = 0.1;   // s
  static constexpr float kDoubtPlace = 0.003f;  // m, in the hand frame

  // The second look after a trade (continue_tracks; after the state the per-frame path reads
  // every frame, as above).
  std::array<double, 5> jump_lost_time{};  // when the track had lost the tip before its step (s)
  std::array<int8_t, 5> jump_finger{};      // the finger the labeller named the track at its step (lab_ref)
  // Per finger, where the track the labeller named so last lost its tip (hand frame) and when
  // that track came back (s); the labeller's costs (-log p) of each track's fingers in the last
  // frame with all five (with lab_ref).
  std::array<Eigen::Vector3f, 5> finger_lost_at{};
  std::array<double, 5> finger_back_time{};
  std::array<std::array<float, 5>, 5> lab_cost{};
  static constexpr float kTradeSure = 3.0f;  // nats: a trade the labeller is this much surer of than of the two as before

  // A track back by a long step after retake_s (TrackerConfig::reopen_s; swap_evidence): until
  // when its labels trade cheaply, with a track whose marker came after when it last had a tip
  // it was sure of; and per track when that was last (held, vetted, not young, kYoungSpell or
  // longer: keep_anchors). After the state the per-frame path reads every frame, as above.
  std::array<double, 5> reopen_until{};
  std::array<double, 5> reopen_lost{};
  std::array<double, 5> sure_seen{};

  // One frame's working state, passed from stage to stage (on the stack: nothing allocated).
  struct Work {
    int nc = 0;                                    // candidates (cand, cand_index)
    std::array<int, 5> cand_of{-1, -1, -1, -1, -1};  // candidate per track
    std::array<float, 5> cont_conf{};              // continuity's confidence per track
    bool alive[5] = {};
    int n_alive = 0;
    bool used_c[detail::kMaxCandidates] = {};
    int8_t spare_of[detail::kMaxCandidates];  // the spare of last frame a candidate continues, or -1
    uint8_t kept_from[detail::kMaxCandidates] = {};  // tracks the ghost memory kept each candidate from (continue_tracks)
    uint8_t jumped = 0;        // tracks whose marker moved further than 0.4 x the gate since last seen
    LabelStep step;            // what this frame tells the label filter
    int matched = 0;           // tracks with a marker
    uint8_t refilled_now = 0;  // tracks taken up anew this frame
    bool observed = false;     // all five tracks have a marker and the labeller spoke
    bool partial = false;      // four have, the fifth just hidden: the labeller spoke of the four
    bool lab_x_is_tips = false;  // lab_x holds the features of the tips the pose will see (in track order)
    Labels lab;
    std::array<int, 5> lab_finger_of_track{};
    kernels::V15 lab_x;
    uint8_t doubted = 0, newcomer = 0;
    uint8_t back = 0;          // tracks whose tip came back in place (TrackerConfig::back_in_place_s)
    uint8_t held_sure = 0;     // tracks whose tip until this frame was held, vetted, kSpareProof or longer (doubt_newcomers)
    uint8_t anchor_back = 0;   // tracks that left a young marker for one back at their anchor (continue_tracks)
    std::array<int, 5> chosen{-1, -1, -1, -1, -1};  // candidate per finger
    std::array<int, 5> track_of_finger{};
    std::array<Eigen::Vector3f, 5> tips;  // hand frame, finger order
    std::array<int8_t, 5> doubted_cand{-1, -1, -1, -1, -1};  // per track whose doubt began this frame, the marker left out
  };
  // The stages of a frame, in order (Tracker::run).
  bool hand_frame(const FrameInput& in, FrameOutput& out) noexcept;
  void find_candidates(const FrameInput& in, Work& w) noexcept;
  void continue_tracks(const FrameInput& in, Work& w, FrameOutput& out) noexcept;
  void take_up_dead_tracks(const FrameInput& in, Work& w) noexcept;
  void observe(const FrameInput& in, Work& w) noexcept;
  void doubt_newcomers(const FrameInput& in, Work& w, FrameOutput& out) noexcept;
  void keep_anchors(const FrameInput& in, Work& w) noexcept;
  void swap_evidence(const FrameInput& in, Work& w) noexcept;
  void remember_spares(const FrameInput& in, Work& w) noexcept;
  void decide_labels(int forced_perm, Work& w, FrameOutput& out) noexcept;
  bool tips_in_finger_order(const FrameInput& in, const std::array<int, 5>* tip_of_finger, Work& w, FrameOutput& out) noexcept;
  void pose_and_world(const FrameInput& in, Work& w, FrameOutput& out) noexcept;
  // Seconds since track k last had a marker (frames at 240 Hz when the caller gives no times).
  double unseen(const FrameInput& in, int k) const noexcept {
    const double dt = in.time - seen_time[k];
    return dt >= 0 && dt < 1e6 ? dt : tip_age[k] / 240.0;
  }
  // Candidate c as the caller gave it (world frame).
  Eigen::Vector3f world_of(const FrameInput& in, int c) const noexcept {
    return Eigen::Vector3f(in.markers[3 * cand_index[c]], in.markers[3 * cand_index[c] + 1], in.markers[3 * cand_index[c] + 2]);
  }
  bool plausible(const std::array<Eigen::Vector3f, 15>& j) const noexcept {
    for (const auto& p : j)
      if (!p.allFinite() || p.norm() > 1.6f * scale) return false;
    // Bones of a finger keep a sane length (a hand folded through itself does not).
    for (int f = 0; f < 5; ++f)
      for (int l = 0; l + 1 < 3; ++l) {
        const float d = (j[3 * f + l + 1] - j[3 * f + l]).norm();
        if (d < 0.05f * scale || d > 0.6f * scale) return false;
      }
    return true;
  }
};

}  // namespace ft
