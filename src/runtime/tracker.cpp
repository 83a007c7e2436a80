#include "fingertrack/runtime/tracker.h"

#include <algorithm>
#include <numbers>
#include <cmath>
#include <stdexcept>
#include <string>

#include "fingertrack/core/assignment.h"
#include "fingertrack/core/features.h"
#include "fingertrack/core/label_filter.h"
#include "fingertrack/core/labelling.h"
#include "fingertrack/core/topology.h"
#include "runtime/fixed_mlp.h"
#include "runtime/tracker_impl.h"
#include "runtime/kernels.h"

namespace ft {

namespace {

using detail::kBatch;
using detail::kMaxCandidates;
using detail::OneEuro;
using kernels::FixedMlp;
using kernels::kH;
using V15 = kernels::V15;

Vec3 mirror_if(const Vec3& p, bool left) { return left ? mirror_z(p) : p; }

}  // namespace


TrackerModel::TrackerModel(const ModelBundle& b) : nets_(std::make_unique<Nets>()) {
  auto& n = *nets_;
  n.kind = b.labeller_kind;
  if (n.kind == LabellerKind::Codes) n.codes.load(b.labeller, "labeller");
  else n.assign.load(b.labeller, "labeller");
  n.pose.load(b.pose, "pose estimator");
  if (b.has_centres()) {
    n.centres.load(b.centres, "joint-centres network");
    n.has_centres = true;
  }
  n.default_scale = static_cast<float>(b.default_scale);
}
TrackerModel::~TrackerModel() = default;
bool TrackerModel::runs(const ModelBundle& b) noexcept {
  const bool labeller = b.labeller_kind == LabellerKind::Codes ? Nets::Codes::fits(b.labeller) : Nets::Assign::fits(b.labeller);
  return labeller && Nets::Pose::fits(b.pose) && (!b.has_centres() || Nets::Centres::fits(b.centres));
}
std::shared_ptr<const TrackerModel> TrackerModel::load(const ModelBundle& b) { return std::make_shared<const TrackerModel>(b); }
bool TrackerModel::has_centres() const noexcept { return nets_->has_centres; }
double TrackerModel::default_scale() const noexcept { return nets_->default_scale; }


Tracker::Tracker(const ModelBundle& b, const TrackerConfig& cfg) : Tracker(TrackerModel::load(b), cfg) {}

Tracker::Tracker(std::shared_ptr<const TrackerModel> model, const TrackerConfig& cfg) : impl_(std::make_unique<Impl>()) {
  if (!model) throw std::invalid_argument("Tracker: no model");
  if (cfg.labeller_orders != 1 && cfg.labeller_orders != 5)
    throw std::invalid_argument("Tracker: labeller_orders is " + std::to_string(cfg.labeller_orders) + ", must be 1 or 5");
  auto& m = *impl_;
  m.cfg = cfg;
  m.model = std::move(model);
  m.nets = &m.model->nets();
  m.scale = static_cast<float>(cfg.scale > 0 ? cfg.scale : m.nets->default_scale);
  m.adaptive = !(cfg.scale > 0);
  m.default_scale = m.scale;
  m.body_T_hand = cfg.hand_T_body.inverse();
  reset();
}

Tracker::~Tracker() = default;
Tracker::Tracker(Tracker&&) noexcept = default;
Tracker& Tracker::operator=(Tracker&&) noexcept = default;
const TrackerConfig& Tracker::config() const noexcept { return impl_->cfg; }

void Tracker::reset() noexcept {
  auto& m = *impl_;
  m.have_body = false;
  m.have_joints = false;
  m.body_age = 0;
  m.tip_age.fill(1 << 20);
  m.filter = LabelFilter(m.cfg.labels);
  m.finger_of_track = {0, 1, 2, 3, 4};
  m.pending_refill = 0;
  m.settle_until.fill(-1e300);
  m.reopen_until.fill(-1e300);
  m.sure_seen.fill(-1e300);
  m.ever_seen = 0;
  m.last_run_time = NAN;
  m.lab_ref.fill(-1);
  m.lab_ref_n.fill(0);
  m.intact = 0;
  m.doubt_since.fill(0);
  m.doubt_frames.fill(0);
  m.doubt_paused = 0;
  m.unvetted = 0;
  m.steady_since.fill(0);
  m.steady_frames.fill(0);
  m.steady_paused = 0;
  m.back_since.fill(-1e300);
  m.back_frames.fill(0);
  m.n_spare = 0;
  m.jump_open = 0;
  m.finger_back_time.fill(-1e300);
  m.anchor_open = m.anchor_sure = 0;
  m.young = 0;
  m.seen_twice = 0;
  m.seen_time.fill(-1e300);
  m.radii_n = m.radii_pos = m.since_update = 0;
  m.last_radius_time = -1e300;
  if (m.adaptive) m.scale = m.default_scale;
  for (auto& e : m.euro) e = OneEuro{};
  for (auto& e : m.euro_c) e = OneEuro{};
}

void Tracker::pose_only(const std::array<Eigen::Vector3f, 5>& t, float scale, std::array<Eigen::Vector3f, 15>& j) const noexcept {
  V15 x;
  Impl::features(t, scale, x);
  impl_->nets->pose_from(x, j, scale);
}

bool Tracker::centres_only(const std::array<Eigen::Vector3f, 5>& t, float scale, std::array<Eigen::Vector3f, 20>& c) const noexcept {
  if (!impl_->nets->has_centres) return false;
  V15 x;
  Impl::features(t, scale, x);
  impl_->nets->centres_from(x, c, scale);
  return true;
}

void Tracker::networks(const std::array<Eigen::Vector3f, 5>& cand, float scale, Labels& labels,
                       std::array<Eigen::Vector3f, 15>& joints) const noexcept {
  auto& m = *impl_;
  V15 x, xs;
  Impl::features(cand, scale, x);
  float raw[25];
  m.labeller_from(x, raw);
  labels = decode_labels(m.nets->kind, raw);
  for (int k = 0; k < 5; ++k) xs.segment<3>(3 * labels.finger_of_slot[k]) = x.segment<3>(3 * k);
  m.nets->pose_from(xs, joints, scale);
}

void Tracker::warm() const noexcept {
  Labels l;
  std::array<Eigen::Vector3f, 15> j;
  networks(impl_->tip, impl_->scale, l, j);
  asm volatile("" : : "r"(j.data()), "r"(&l) : "memory");  // the results count as used
}

const char* Tracker::batch_instruction_set() noexcept {
  if (kernels::have_avx512()) return "avx512";
#if defined(__AVX2__) && defined(__FMA__)
  return "avx2";
#else
  return "generic";
#endif
}

void Tracker::networks_batch(const std::array<Eigen::Vector3f, 5>* cand, int n, float scale, Labels* labels,
                             std::array<Eigen::Vector3f, 15>* joints) const noexcept {
  auto& m = *impl_;
  auto& b = *m.batch;
  for (int start = 0; start < n; start += kBatch) {
    const int k = std::min(kBatch, n - start);
    V15 x;
    for (int i = 0; i < kBatch; ++i) {  // a short last batch repeats its last frame
      Impl::features(cand[start + std::min(i, k - 1)], scale, x);
      b.x.col(i) = x;
    }
    auto sort_by_label = [&](int i, const Labels& l) {
      for (int s = 0; s < 5; ++s) b.xs.block<3, 1>(3 * l.finger_of_slot[s], i) = b.x.block<3, 1>(3 * s, i);
      if (i < k) labels[start + i] = l;
    };
    if (m.nets->in_orders(m.cfg.labeller_orders)) {
      // Five orders a frame: the labeller's batches hold kPerBatch frames in five columns each.
      constexpr int kO = TrackerModel::Nets::kOrders, kPerBatch = kBatch / kO;
      int src[kBatch][5];
      for (int f0 = 0; f0 < kBatch; f0 += kPerBatch) {
        const int nf = std::min(kPerBatch, kBatch - f0);
        for (int i = 0; i < nf; ++i) {
          int ord[5];
          const V15 xi = b.x.col(f0 + i);
          TrackerModel::Nets::azimuth_order(xi, ord);
          for (int o = 0; o < kO; ++o) TrackerModel::Nets::shifted(xi, ord, o, b.xo.col(kO * i + o).data(), src[kO * i + o]);
        }
        for (int c = kO * nf; c < kBatch; ++c) b.xo.col(c) = b.xo.col(kO * nf - 1);  // the rest: no frame's
        m.nets->assign.forward_batch(b.xo, b.ya, b.h, b.g, b.pad.data());
        for (int i = 0; i < nf; ++i) {
          float sum[25] = {};
          for (int o = 0; o < kO; ++o) TrackerModel::Nets::add_log_probs(b.ya.col(kO * i + o).data(), src[kO * i + o], sum);
          TrackerModel::Nets::mean_of_orders(sum);
          sort_by_label(f0 + i, decode_labels(m.nets->kind, sum));
        }
      }
    } else {
      if (m.nets->kind == LabellerKind::Codes) m.nets->codes.forward_batch(b.x, b.yc, b.h, b.g, b.pad.data());
      else m.nets->assign.forward_batch(b.x, b.ya, b.h, b.g, b.pad.data());
      for (int i = 0; i < kBatch; ++i)
        sort_by_label(i, decode_labels(m.nets->kind, m.nets->kind == LabellerKind::Codes ? b.yc.col(i).data() : b.ya.col(i).data()));
    }
    m.nets->pose.forward_batch(b.xs, b.yp, b.h, b.g, b.pad.data());
    for (int i = 0; i < k; ++i)
      for (int j = 0; j < 15; ++j) joints[start + i][j] = b.yp.block<3, 1>(3 * j, i) * scale;
  }
}

void Tracker::labeller_only(const std::array<Eigen::Vector3f, 5>& c, float scale, float* out) const noexcept {
  V15 x;
  Impl::features(c, scale, x);
  impl_->nets->labeller_from(x, out);
}
void Tracker::labeller_logits(const std::array<Eigen::Vector3f, 5>& c, float scale, float* out) const noexcept {
  V15 x;
  Impl::features(c, scale, x);
  impl_->labeller_from(x, out);
}

const std::shared_ptr<const TrackerModel>& Tracker::model() const noexcept { return impl_->model; }

const char* tracker_flag_name(int bit) noexcept {
  static const char* names[kTrackerFlags] = {"body_lost",      "body_jump",       "tip_occluded", "extra_candidates", "low_confidence",
                                             "out_of_range",   "not_initialised", "from_history", "ambiguous"};
  return bit >= 0 && bit < kTrackerFlags ? names[bit] : "?";
}

void Tracker::process(const FrameInput& in, FrameOutput& out) noexcept { run(in, -1, true, nullptr, out); }
void Tracker::process_labelled(const FrameInput& in, int perm, FrameOutput& out) noexcept { run(in, perm, true, nullptr, out); }
void Tracker::process_labelled(const FrameInput& in, int perm, const std::array<int, 5>& tip_of_finger, FrameOutput& out) noexcept {
  run(in, perm, true, &tip_of_finger, out);
}
void Tracker::process_labels(const FrameInput& in, FrameOutput& out) noexcept { run(in, -1, false, nullptr, out); }
const LabelStep& Tracker::last_label_step() const noexcept { return impl_->last_step; }
const std::array<int, 5>& Tracker::last_marker_of_track() const noexcept { return impl_->last_marker_of_track; }

// 1. The hand frame from the rigid body, held for a while when it is lost; false (the output
// says not initialised) when there is none.
bool Tracker::Impl::hand_frame(const FrameInput& in, FrameOutput& out) noexcept {
  if (in.body_valid && in.world_T_body.q.coeffs().allFinite() && finite(in.world_T_body.t)) {
    const bool jump = have_body && (in.world_T_body.t - last_body_t).norm() > cfg.body_jump;
    if (jump) out.flags |= kFlagBodyJump;
    const Pose held = world_T_hand;
    world_T_hand = in.world_T_body * body_T_hand;
    // Back after a loss (the frame was held while the hand moved on) or after a jump: the
    // tracks' last tips and the spares were measured in another hand frame. The markers did not
    // move in the world, so they go over through it; otherwise every tip would seem to jump and
    // continuity would pair them anew (simulated: a ring and a pinky track traded markers so,
    // held for 1.3 s live).
    if (have_body && (body_age > 0 || jump)) {
      const bool left = cfg.side == Side::Left;
      const Pose to_new = world_T_hand.inverse() * held;
      auto over = [&](Eigen::Vector3f& p) { p = mirror_if(to_new * mirror_if(p.cast<double>(), left), left).cast<float>(); };
      for (auto& p : tip) over(p);
      for (auto& p : anchor) over(p);
      for (auto& p : tip_before) over(p);
      for (int q = 0; q < n_spare; ++q) over(spare_h[q]);
    }
    last_body_t = in.world_T_body.t;
    have_body = true;
    body_age = 0;
    body_seen_time = in.time;
  } else {
    ++body_age;
    out.flags |= kFlagBodyLost;
  }
  // (1e-9 s: a hold of exactly n frames is n frames whatever the rounding of the times.)
  if (!have_body || Impl::elapsed(in.time, body_seen_time, body_age) > cfg.hold_s + 1e-9) {
    const Vec3 o = have_body ? world_T_hand.t : Vec3::Zero();
    for (auto& j : out.joints) j = o.cast<float>();
    out.centres = out.joints;
    out.flags |= kFlagNotInitialised;
    return false;
  }
  return true;
}

// 2. The markers that may be fingertips, in the hand frame (right-handed).
void Tracker::Impl::find_candidates(const FrameInput& in, Work& w) noexcept {
  const Pose hand_T_world = world_T_hand.inverse();
  const float s = scale;
  // Markers in the hand frame at a fingertip's distance.
  for (int i = 0; i < in.marker_count && w.nc < kMaxCandidates; ++i) {
    const Vec3 p(in.markers[3 * i], in.markers[3 * i + 1], in.markers[3 * i + 2]);
    if (!finite(p)) continue;
    const Vec3 ph = mirror_if(hand_T_world * p, cfg.side == Side::Left);
    const double r = ph.norm();
    // Rigid-body markers, the other hand, stray reflections: where no fingertip can be, the same
    // reach as the pose's in-range test (a ghost inside the palm taken for a hidden tip kept the
    // tip, back beside it, out for a second: docs/real-hands.md).
    if (r < Impl::kReachMin * s || r > Impl::kReachMax * s) continue;
    cand[w.nc] = ph.cast<float>();
    cand_index[w.nc] = i;
    ++w.nc;
  }
}

// 3. Which candidate is which finger, in stages 3a-3g. Each of the five tracks keeps its marker
// by continuity (no finger in it); the labeller's evidence and the track history then decide,
// through the label filter, which track is which finger (label_filter.h).
// 3a. Each live track keeps its marker by continuity.
void Tracker::Impl::continue_tracks(const FrameInput& in, Work& w, FrameOutput& out) noexcept {
  const float gate = static_cast<float>(cfg.continuity_gate);
  // A track is alive while its tip has been unseen (this frame included) for at most the hold.
  for (int k = 0; k < 5; ++k)
    w.n_alive += (w.alive[k] = (ever_seen >> k & 1) && Impl::elapsed(in.time, seen_time[k], tip_age[k] + 1) <= cfg.hold_s + 1e-9);
  if (w.nc > 5) out.flags |= kFlagExtraCandidates;
  std::fill(w.spare_of, w.spare_of + w.nc, int8_t{-1});
  if (w.n_alive > 0) {
    // Continuity: each track takes the nearest candidate within a gate that widens while it
    // is unseen (closest pairs first, in the hand: not in shares of the gates, which gave a
    // hidden track's wide gate the marker of a track seen a frame before, nearer to it: the real
    // capture's ring, 10 against 17 mm, 0.24 s wrong live); a track with none is held, a ghost
    // stays unused. The gate widens with the time unseen at a fast fingertip's speed in the
    // hand (0.2 m/s), up to 8 cm: the same at any frame rate.
    std::array<float, 5 * kMaxCandidates> dist, key;
    auto gate_of = [&](int k) { return std::min(gate + 0.2f * static_cast<float>(unseen(in, k)), 0.08f); };
    for (int k = 0; k < 5; ++k) {
      const float g = gate_of(k);
      // A hidden track that lost a young marker (keep_anchors): its tip may be back where the
      // track was sure of it, so the nearer of the two places counts (simulated grasp take: a
      // ring tip back 1 mm from its anchor after its track's ghost went, taken by the index's
      // track, hidden, 34 mm off, 0.38 s wrong).
      const bool from_anchor = w.alive[k] && tip_age[k] > 0 && ((young & anchor_open & anchor_sure) >> k & 1);
      const float ga = from_anchor ? std::min(gate + 0.2f * static_cast<float>(since_anchor(in, k)), 0.08f) : 1.0f;  // the anchor's gate
      for (int c = 0; c < w.nc; ++c) {
        const size_t i = static_cast<size_t>(k * w.nc + c);
        if (!w.alive[k]) {
          dist[i] = 2.0f, key[i] = 1e30f;  // no pair (key set all the same: nothing reads it unset)
          continue;
        }
        const float d = (cand[c] - tip[k]).norm();
        dist[i] = d / g, key[i] = d;
        if (from_anchor) {
          const float da = (cand[c] - anchor[k]).norm();
          if (da / ga < dist[i]) dist[i] = da / ga, key[i] = da;
        }
      }
    }
    // A marker that continues one nobody took last frame is not the tip of a track that had a
    // marker of its own beside it (a tip is in one place): those tracks do not take it.
    // Which marker continues the spare is decided with the track beside it: of the two markers
    // nearest the spare's last place (within twice a spare's step), the one that moves the spare
    // and a steady track (the same marker two frames running) less in all, the track taken on at
    // its speed, where the other is that track's own nearest marker (the real capture's last 30 s,
    // ghosts at ten times synth's rate, seed 17: a ghost 7 mm beside the middle tip, the two
    // crossing; the tip 3.2 mm from the ghost's last place and 7.5 mm from where it was heading,
    // the ghost 6.1 mm on and 13.6 mm from there: the tip was kept from its track as the spare
    // going on, and the track stepped to the ghost, 1.25 s wrong live). For any track and not the
    // one whose step it is, the sums took tips for ghosts (the whole capture at ten times, seed 2:
    // a track 135 mm off, 0.45 s); the heading keeps a fast tip's last place from standing for it.
    for (int q = 0; q < (cfg.ghost_memory ? n_spare : 0); ++q) {
      int bc = -1, c2 = -1;
      float bd = 2 * Impl::kSpareGate, d2 = 2 * Impl::kSpareGate;
      for (int c = 0; c < w.nc; ++c) {
        const float d = std::min((cand[c] - spare_h[q]).norm(), (world_of(in, c) - spare_w[q]).norm());
        if (d < bd) d2 = bd, c2 = bc, bd = d, bc = c;
        else if (d < d2) d2 = d, c2 = c;
      }
      if (bd >= Impl::kSpareGate) continue;
      for (int k = 0; k < 5 && c2 >= 0; ++k) {
        if (!(spare_not_of[q] >> k & 1) || !w.alive[k] || tip_age[k] != 0 || !(seen_twice >> k & 1)) continue;
        const Eigen::Vector3f ahead = 2 * tip[k] - tip_before[k];
        const float to_bc = (cand[bc] - ahead).norm();
        if (to_bc + d2 >= (cand[c2] - ahead).norm() + bd) continue;
        // Only for the track whose own step bc is (its nearest marker): for any other the sums say nothing.
        bool nearest = true;
        for (int c = 0; c < w.nc && nearest; ++c) nearest = (cand[c] - ahead).norm() >= to_bc;
        if (nearest) {
          std::swap(bc, c2), std::swap(bd, d2);
          break;
        }
      }
      w.spare_of[bc] = static_cast<int8_t>(q);
      for (int k = 0; k < 5; ++k)
        if ((spare_not_of[q] >> k & 1) && bd < (cand[bc] - tip[k]).norm())
          dist[static_cast<size_t>(k * w.nc + bc)] = 2.0f, w.kept_from[bc] |= static_cast<uint8_t>(1u << k);
    }
    bool done_k[5] = {};
    for (int it = 0; it < 5; ++it) {
      float best_key = 1e30f;
      int bk = -1, bc = -1;
      for (int k = 0; k < 5; ++k)
        for (int c = 0; c < w.nc; ++c) {
          const size_t i = static_cast<size_t>(k * w.nc + c);
          if (!done_k[k] && !w.used_c[c] && dist[i] < 1.0f && key[i] < best_key) best_key = key[i], bk = k, bc = c;
        }
      if (bk < 0) break;
      const float best = dist[static_cast<size_t>(bk * w.nc + bc)];
      done_k[bk] = w.used_c[bc] = true;
      w.cand_of[bk] = bc;
      w.cont_conf[bk] = 1.0f - 0.5f * best;
      if (best > 0.4f) w.jumped |= static_cast<uint8_t>(1u << bk);  // a long step: doubted as a newcomer
    }
    // A track seen last frame whose marker another track took now (by a short step of its own,
    // the other's last place nearer it, the marker within kContestShare of that step of this
    // track's last place: two tracks last seen within kRetakeApart) no longer speaks against the
    // spares its marker kept from it: that marker was the other's. It takes the nearest of them
    // within its gate, as a newcomer that the ghost test vets (the real capture with simulated
    // merges at 22 mm, frame 1830: middle and ring tips apart after a merge, the middle's track
    // stepped to the ring's tip, the middle's tip doubted as the ring's track's newcomer; the
    // ring's track took its tip back 0.06 s later, and the middle's tip, kept from the middle's
    // track as a spare beside its marker, stayed unclaimed for a second).
    for (int k = 0; k < 5; ++k) {
      if (!w.alive[k] || w.cand_of[k] >= 0 || tip_age[k] != 0) continue;
      const float g = gate_of(k);
      bool taken = false;
      for (int j = 0; j < 5; ++j) {
        if (j == k || w.cand_of[j] < 0 || (w.jumped >> j & 1) || (tip[j] - tip[k]).norm() >= Impl::kRetakeApart) continue;
        const Eigen::Vector3f& c = cand[w.cand_of[j]];
        const float to_k = (c - tip[k]).norm();
        // Contested: as near k's last place as kContestShare times the other's own step.
        taken = taken || (to_k < 0.4f * g && to_k < Impl::kContestShare * (c - tip[j]).norm());
      }
      if (!taken) continue;
      int bc = -1;
      float bd = g;
      for (int c = 0; c < w.nc; ++c) {
        if (w.used_c[c] || !(w.kept_from[c] >> k & 1)) continue;
        if (const float d = (cand[c] - tip[k]).norm(); d < bd) bd = d, bc = c;
      }
      if (bc < 0) continue;
      w.used_c[bc] = true;
      w.cand_of[k] = bc;
      w.cont_conf[k] = 1.0f - 0.5f * bd / g;
      w.jumped |= static_cast<uint8_t>(1u << k);
    }
  }
  // A second look after a hidden track's long step: the step took the first marker within the
  // widened gate, and a ghost that appears beside a hidden tip comes first as often as not (hard
  // cases: a middle tip hidden 0.2 s, a ghost 37 mm from it taken two frames before the tip
  // came back, held 0.32 s). A marker that no track took and that was not there before the step,
  // appearing within second_look_s of it where the tip was lost (within kSecondLookNear, and
  // within kSecondLookShare of the step's length), is the tip: the track takes it instead, as a
  // newcomer (a grasp: a thumb hidden 0.14 s stepped 45 mm to a ghost, its tip back 17 mm from
  // where it was lost a frame later). Not later, nor further: a tip that moved while hidden is
  // what the step took, and a ghost may come where it was (ordinary motion: 16 mm from there
  // 0.15 s on, taken for 1.4 s).
  // Track k takes instead the candidate nearest `at` within `within` (m) that no track took and
  // that was not a spare before `since` (s); the track's marker goes back unused. Whether it did.
  auto take_instead = [&](int k, const Eigen::Vector3f& at, float within, double since) {
    int bc = -1;
    float bd = within;
    for (int c = 0; c < w.nc; ++c) {
      if (w.used_c[c]) continue;
      if (const int q = w.spare_of[c]; q >= 0 && spare_born[q] < since) continue;  // there before the step
      const float d = (cand[c] - at).norm();
      if (d < bd) bd = d, bc = c;
    }
    if (bc < 0) return false;
    w.used_c[w.cand_of[k]] = false;
    w.used_c[bc] = true;
    w.cand_of[k] = bc;
    w.cont_conf[k] = 0.5f;
    w.jumped |= static_cast<uint8_t>(1u << k);  // a newcomer: the ghost test vets it
    return true;
  };
  // Where each finger's tip was lost (as the labeller last named the track that lost it) and
  // when its track came back: the second look's place for a track the labeller has since traded.
  // Before the labeller has seen all five (lab_ref -1) no track is named.
  for (int k = 0; k < 5; ++k)
    if (w.cand_of[k] >= 0 && tip_age[k] > 0 && lab_ref[k] >= 0) finger_lost_at[lab_ref[k]] = tip[k], finger_back_time[lab_ref[k]] = in.time;
  // Whether the labeller, in the last frame with all five, named track k another finger than
  // at its step, traded with the track it now names k's finger of then, and surely so: the two
  // named the other way round cost it kTradeSure more (its -log p).
  auto traded_surely = [&](int k) {
    const int nf = lab_ref[k], jf = jump_finger[k];
    if (nf == jf || nf < 0 || jf < 0) return false;
    for (int j = 0; j < 5; ++j)
      if (j != k && lab_ref[j] == jf) return lab_cost[k][jf] + lab_cost[j][nf] - lab_cost[k][nf] - lab_cost[j][jf] >= Impl::kTradeSure;
    return false;
  };
  for (int k = 0; k < 5; ++k) {
    const int c0 = w.cand_of[k];
    if (c0 < 0) {
      jump_open &= static_cast<uint8_t>(~(1u << k));
      continue;
    }
    if ((w.jumped >> k & 1) && tip_age[k] > 0 && cfg.second_look_s > 0) {
      jump_finger[k] = lab_ref[k];
      jump_from[k] = tip[k];
      jump_dist[k] = (cand[c0] - tip[k]).norm();
      jump_lost_time[k] = in.time - unseen(in, k);
      jump_time[k] = in.time;
      jump_frames[k] = 0;
      jump_open |= static_cast<uint8_t>(1u << k);
      continue;
    }
    if (!(jump_open >> k & 1)) continue;
    ++jump_frames[k];
    if (Impl::elapsed(in.time, jump_time[k], jump_frames[k]) > cfg.second_look_s) {
      jump_open &= static_cast<uint8_t>(~(1u << k));
      continue;
    }
    // A track the labeller has surely traded since its step is the finger it now names: that
    // finger's tip was lost elsewhere, and a marker beside where the track's own was lost is no
    // sign of it (the real capture, ten times synth's ghosts, seed 16: middle and ring tips
    // hidden 0.46 s, the ring's back first to the middle's track, the middle's then to the
    // ring's track by a long step, the labeller trading the two, and a ghost 18 mm from where
    // the ring's tip was lost taken for the middle's track's tip: 0.98 s wrong). It looks where
    // that finger's tip was lost, if its track came back since this one lost its tip; else not at all.
    Eigen::Vector3f from = jump_from[k];
    if (traded_surely(k)) {
      const int f = lab_ref[k];
      if (finger_back_time[f] < jump_lost_time[k] - 1e-9) {
        jump_open &= static_cast<uint8_t>(~(1u << k));
        continue;
      }
      from = finger_lost_at[f];
    }
    const float within = std::min({Impl::kSecondLookNear, Impl::kSecondLookShare * jump_dist[k], (cand[c0] - from).norm()});
    if (take_instead(k, from, within, jump_time[k])) jump_open &= static_cast<uint8_t>(~(1u << k));
  }
  // The same look from a young marker's anchor (keep_anchors), for as long as it is young, where
  // the track had held the anchor's marker kSpareProof or longer: a marker that no track took,
  // that was not there before the step, and that comes back right where the track was last
  // sure of its tip (within kAnchorLookNear, and within kSecondLookShare of the young marker's
  // distance from there) is that tip; the young one was a ghost (simulated 120-s take: a pinky
  // track stepped 35 mm to a ghost as its tip went, the tip came back 1.4 mm from its anchor
  // 0.12 s later, after the window above, and was left unclaimed for 1.2 s). A separate pass, so
  // that a marker another track's second look gave up in this frame is seen whatever the
  // tracks' order.
  for (int k = 0; k < 5; ++k) {
    const uint8_t bit = static_cast<uint8_t>(1u << k);
    const int c0 = w.cand_of[k];
    if (c0 < 0 || (w.jumped & bit) || !(young & bit) || !(anchor_open & bit & anchor_sure)) continue;
    const float within = std::min(Impl::kAnchorLookNear, Impl::kSecondLookShare * (cand[c0] - anchor[k]).norm());
    if (take_instead(k, anchor[k], within, young_since[k])) w.anchor_back |= bit;
  }
}

// 3b. Dead tracks take up the candidates nobody claimed: the subset the labeller is surest of.
void Tracker::Impl::take_up_dead_tracks(const FrameInput& in, Work& w) noexcept {
  // Dead tracks are taken up anew from the candidates nobody claimed: those the labeller is
  // surest of, with the live tracks' markers (at most 8 candidates considered).
  for (int k = 0; k < 5; ++k) w.matched += w.cand_of[k] >= 0;
  // So are tracks held for retake_s or longer, when every track without a marker has been: a
  // tip that comes back beyond its track's gate (it moved fast while hidden) is otherwise out
  // of use until the hold ends, a second later. Held tracks are not dead, so what they take
  // must look like their own tip: a marker that appeared after they lost theirs (the ghost
  // memory), within a fast tip's reach of where they lost theirs, not one beside another
  // track's marker, and one with which the labeller
  // labels all five tracks as it last did. Like everything that makes the tracks, this reads
  // the labeller and never the labels, so the offline second pass keeps the same tracks.
  const bool dead = w.n_alive < 5;
  bool held = false;
  if (!dead && w.matched < 5 && cfg.retake_s > 0) {
    held = true;
    for (int k = 0; k < 5; ++k)
      if (w.cand_of[k] < 0 && (unseen(in, k) < cfg.retake_s || lab_ref_n[k] == 0)) held = false;
  }
  if (!dead && !held) return;
  uint8_t missing_bits = 0;
  for (int k = 0; k < 5; ++k)
    if (w.cand_of[k] < 0) missing_bits |= static_cast<uint8_t>(1u << k);
  auto eligible = [&](int c) {
    if (w.used_c[c]) return false;
    if (!held) return true;
    if (const int q = w.spare_of[c]; q >= 0) {
      if (spare_not_of[q] & missing_bits) return false;
      // There before a track lost its tip (another hand's marker, a reflection): not that tip.
      const double age = Impl::elapsed(in.time, spare_born[q], spare_frames[q]);
      // A track that lost a young marker lost its tip when it left its anchor (keep_anchors).
      for (int k = 0; k < 5; ++k)
        if ((missing_bits >> k & 1) && age >= unseen(in, k) && !((anchor_open >> k & 1) && age < since_anchor(in, k))) return false;
    }
    auto reach = [](double unseen_s) { return std::min(kRetakeReach + kRetakeSpeed * static_cast<float>(unseen_s), kRetakeReachMax); };
    for (int k = 0; k < 5; ++k) {
      if (w.cand_of[k] >= 0 && (cand[c] - cand[w.cand_of[k]]).norm() < kRetakeApart) return false;
      // Within a fast fingertip's reach of where the track lost its tip (another hand is not), or of its anchor.
      if ((missing_bits >> k & 1) && (cand[c] - tip[k]).norm() > reach(unseen(in, k)) &&
          !((anchor_open >> k & 1) && (cand[c] - anchor[k]).norm() <= reach(since_anchor(in, k))))
        return false;
    }
    return true;
  };
  int un[kMaxCandidates];
  int nu = 0;
  for (int c = 0; c < w.nc; ++c)
    if (eligible(c)) un[nu++] = c;
  const int missing = 5 - w.matched;
  nu = std::min(nu, 8);
  if (missing <= 0 || nu < missing) return;
  std::array<int, 5> slots{}, track_of_slot{};
  int ns = 0;
  for (int k = 0; k < 5; ++k)
    if (w.cand_of[k] >= 0) track_of_slot[ns] = k, slots[ns++] = w.cand_of[k];
  for (int k = 0, nm = 0; k < 5; ++k)
    if (w.cand_of[k] < 0) track_of_slot[w.matched + nm++] = k;
  std::array<int, 5> comb{}, trial = slots, best = slots;
  for (int k = 0; k < missing; ++k) comb[k] = k;
  float best_conf = -1;
  Labels best_labels{};
  for (;;) {
    for (int k = 0; k < missing; ++k) trial[w.matched + k] = un[comb[k]];
    std::array<Eigen::Vector3f, 5> c;
    for (int k = 0; k < 5; ++k) c[k] = cand[trial[k]];
    float raw[25];
    labeller_raw(c, raw);
    const Labels l = decode_labels(nets->kind, raw);
    float sum = 0;
    for (float v : l.confidence) sum += v;
    if (sum > best_conf) best_conf = sum, best = trial, best_labels = l;
    int k = missing - 1;  // next combination of `missing` out of nu
    while (k >= 0 && comb[k] == nu - missing + k) --k;
    if (k < 0) break;
    ++comb[k];
    for (int q = k + 1; q < missing; ++q) comb[q] = comb[q - 1] + 1;
  }
  if (held) {
    // Not the tip the track lost, unless the labeller only trades the track's finger with that of
    // a track holding a young marker (keep_anchors) or one it took anew that no frame with all
    // five has vetted: that one may have stepped to this tip, or taken it back as its own (two
    // tips hidden together and back one by one: the real capture with ghosts added at ten times
    // synth's rate, seed 5, a ring tip back first, taken by the middle's track, and the middle's
    // tip, back 0.03 s later, left unclaimed 1.65 s), and the label filter weighs the trade
    // (swap_evidence).
    int differ[2] = {-1, -1}, n_differ = 0;
    for (int sl = 0; sl < 5; ++sl)
      if (best_labels.finger_of_slot[sl] != lab_ref[track_of_slot[sl]]) {
        if (n_differ == 2) return;
        differ[n_differ++] = sl;
      }
    if (n_differ == 1) return;
    if (n_differ == 2) {
      const int s0 = differ[0], s1 = differ[1], t0 = track_of_slot[s0], t1 = track_of_slot[s1];
      const bool traded = best_labels.finger_of_slot[s0] == lab_ref[t1] && best_labels.finger_of_slot[s1] == lab_ref[t0];
      // A marker the track may have taken from the held one: young, or new and not yet vetted.
      auto unsure_held = [&](int t) { return w.cand_of[t] >= 0 && (((young & anchor_open) | unvetted) >> t & 1); };
      const bool one_taking_one_unsure = (missing_bits >> t0 & 1) ? unsure_held(t1) : (missing_bits >> t1 & 1) && unsure_held(t0);
      if (!traded || !one_taking_one_unsure) return;
    }
  }
  for (int k = 0; k < missing; ++k) {
    const int t = track_of_slot[w.matched + k];
    w.cand_of[t] = best[w.matched + k];
    w.cont_conf[t] = 0;
    w.refilled_now |= static_cast<uint8_t>(1u << t);
  }
  w.matched = 5;
}

// 3c. The labeller's evidence, when all five tracks have a marker, and of four when the fifth
// was hidden only just (TrackerConfig::partial_evidence_s).
void Tracker::Impl::observe(const FrameInput& in, Work& w) noexcept {
  w.observed = w.matched == 5;
  // One tip hidden, seen within partial_evidence_s: the labeller speaks of the other four, the
  // hidden tip at its last place, and says nothing of the hidden track. Tips hidden in turn frame
  // after frame (a fist, a grasp: flexion occludes) otherwise leave the labels without evidence
  // for as long (a 60-s take: a thumb/index swap after a pinch held 1.29 s, one tip or another
  // hidden in nearly every frame). Only a tip just hidden: its last place stands for it well
  // enough, where a tip hidden 0.2 s skews the labeller's view of the others (on the real
  // capture: labels over the whole take 100 -> 99.93 %).
  int miss = -1;
  if (!w.observed) {
    if (w.matched != 4 || cfg.partial_evidence_s <= 0) return;
    for (int k = 0; k < 5; ++k)
      if (w.cand_of[k] < 0) miss = k;
    if (!w.alive[miss] || unseen(in, miss) > cfg.partial_evidence_s + 1e-9) return;
    w.partial = true;
  }
  // The slots as the tips will stand (tips_in_finger_order: a held tip at its last place), so
  // the pose reuses these features.
  std::array<Eigen::Vector3f, 5> slots;
  for (int k = 0; k < 5; ++k) slots[k] = k == miss ? tip[k] : cand[w.cand_of[k]];
  float raw[25];
  Impl::features(slots, scale, w.lab_x);
  w.lab_x_is_tips = true;
  labeller_from(w.lab_x, raw);
  if (nets->kind == LabellerKind::Assignment) {
    assignment_costs(raw, w.step.cost);
  } else {
    for (int k = 0; k < 5; ++k)
      for (int f = 0; f < 5; ++f) w.step.cost[k][f] = std::abs(raw[k] - kFingerCodes[f]) / 0.1f;
  }
  if (w.partial) {
    w.step.cost[miss].fill(0.0f);
    return;
  }
  w.lab = decode_labels(nets->kind, raw);
  w.lab_finger_of_track = w.lab.finger_of_slot;
}

// 3d. Newcomers that would change the labeller's mind about the tracks seen all along stay out.
void Tracker::Impl::doubt_newcomers(const FrameInput& in, Work& w, FrameOutput& out) noexcept {
  // A marker a track takes anew (after being unseen, taken up anew, or after a long step) is
  // unvetted until a frame with all five shows that the labeller keeps its mind about the tracks
  // seen all along. One that makes it change its mind about them is more likely a ghost than
  // the tip: it stays out, and the track is held, for up to doubt_newcomer_s after it was
  // first doubted. (Hard cases: a ghost beside the tips took the place of an occluded tip, and
  // the tracks beside it shifted by one finger until it went.) The labeller's mind about a track
  // is what it said in the last kSettledFrames frames with all five: one that has only just
  // changed it may be turning back to the truth, and the tip that came back is no ghost. It depends only on the tracks
  // and the labeller, never on the labels, so a second pass with other labels
  // (process_labelled) keeps the same tracks.
  // Two tracks' markers closer than fingertips' markers come: no tip counts as back in place.
  // Asked only of a tip that would be (most frames have none).
  auto crowded = [&]() {
    for (int i = 0; i < 5; ++i)
      for (int j = i + 1; j < 5; ++j)
        if (w.cand_of[i] >= 0 && w.cand_of[j] >= 0 && (cand[w.cand_of[i]] - cand[w.cand_of[j]]).norm() < Impl::kBackInPlaceApart) return true;
    return false;
  };
  for (int k = 0; k < 5; ++k) {
    if (w.cand_of[k] < 0) continue;
    // A marker that was a spare last frame is not the one the track had.
    const bool anew = ((w.refilled_now | w.jumped) >> k & 1) || w.spare_of[w.cand_of[k]] >= 0;
    // A tip back by the track's own short step where it was lost, after a moment, is the tip
    // it had (TrackerConfig::back_in_place_s), whatever the labeller now says of the others.
    const bool back = !anew && tip_age[k] > 0 && unseen(in, k) <= cfg.back_in_place_s + 1e-9 &&
                      (cand[w.cand_of[k]] - tip[k]).norm() <= Impl::kBackInPlace && !crowded();
    if (anew || (tip_age[k] > 0 && !back)) w.newcomer |= static_cast<uint8_t>(1u << k);
    if (back) w.back |= static_cast<uint8_t>(1u << k);
    // A tip back in place is the tip the track had: where it had been seen all along before it
    // went, it still speaks for the labeller's settled mind (simulated ghost-heavy take 4: the
    // middle tip back in place while the thumb was hidden; a ghost the thumb's track then took
    // changed the labeller's mind about the middle track, and no track seen all along was left
    // to say so: held 1.4 s). Any other marker after a gap is not the one it had.
    if (tip_age[k] > 0 && !back) intact &= static_cast<uint8_t>(~(1u << k));
  }
  unvetted |= w.newcomer;
  // Track k's marker left out, doubted, for up to doubt_newcomer_s from doubt_since (then the
  // labeller may be right after all, and it is kept).
  auto doubt = [&](int k) {
    if (Impl::elapsed(in.time, doubt_since[k], doubt_frames[k]) >= cfg.doubt_newcomer_s) return;
    ++doubt_frames[k];
    doubt_at[k] = cand[w.cand_of[k]], doubt_last[k] = in.time;
    w.doubted |= static_cast<uint8_t>(1u << k);
    if (doubt_frames[k] == 1) w.doubted_cand[k] = static_cast<int8_t>(w.cand_of[k]);
    w.cand_of[k] = -1;
    --w.matched;
  };
  if (w.observed && cfg.doubt_newcomer_s > 0 && unvetted) {
    // A settled mind changed about a track seen all along is the newcomers' doing where it
    // involves them: a newcomer now labelled other than it was (or never settled), or a track
    // beside now given a newcomer's finger. Two tracks beside that trade their fingers for a
    // frame are the labeller's own doubt, not a ghost's (the real capture, frame 4289: a thumb
    // back, ring and little traded for one frame, the thumb doubted; 60-s seed 12 live 99.942 ->
    // 99.986 %).
    uint8_t newcomers_fingers = 0;
    bool newcomer_moved = false;
    for (int j = 0; j < 5; ++j) {
      if (!(unvetted >> j & 1) || w.cand_of[j] < 0) continue;
      if (lab_ref_n[j] < Impl::kSettledFrames) newcomer_moved = true;
      else newcomers_fingers |= static_cast<uint8_t>(1u << lab_ref[j]), newcomer_moved = newcomer_moved || w.lab_finger_of_track[j] != lab_ref[j];
    }
    bool conflict = false;
    uint8_t taken_fingers = 0;  // the fingers the tracks seen all along were newly given
    for (int k = 0; k < 5; ++k)
      if (!(unvetted >> k & 1) && (intact >> k & 1) && lab_ref_n[k] >= Impl::kSettledFrames && w.lab_finger_of_track[k] != lab_ref[k] &&
          (newcomer_moved || (newcomers_fingers >> w.lab_finger_of_track[k] & 1)))
        conflict = true, taken_fingers |= static_cast<uint8_t>(1u << w.lab_finger_of_track[k]);
    for (int k = 0; k < 5 && conflict; ++k) {
      if (!(unvetted >> k & 1)) continue;
      // Only the newcomers the changed mind involves are doubted: one new this frame, one never
      // settled, one now labelled other than it was, or one whose finger a track seen all along
      // was given. A marker taken in an earlier frame that it leaves as it was is its tip (the
      // real capture with simulated merges at 22 mm, frame 2373: middle and ring apart, the ring's
      // tip doubted, and the thumb, unvetted since a frame of the merge that hid five, held with
      // it for 0.25 s). One new this frame stays doubted (without that, a pinch whose tips pass
      // through each other, the old generator's 60-s seed 12, went 100 -> 99.545 % over the
      // whole take, a thumb run of 0.67 s).
      if (w.cand_of[k] >= 0 && !(w.newcomer >> k & 1) && lab_ref_n[k] >= Impl::kSettledFrames && w.lab_finger_of_track[k] == lab_ref[k] &&
          !(taken_fingers >> lab_ref[k] & 1))
        continue;
      const uint8_t bit = static_cast<uint8_t>(1u << k);
      if (doubt_paused & bit) {
        // A marker doubted, gone a moment and back where it was doubted is the same marker: its
        // doubt goes on (simulated fresh take 66: a middle tip flickering in a fist, the labeller
        // wrong about it, doubted afresh each time it came, 0.34 s live -> 0.11 s).
        doubt_paused &= static_cast<uint8_t>(~bit);
        if (Impl::elapsed(in.time, doubt_last[k], doubt_gap_frames[k] + 1) > Impl::kDoubtFlicker + 1e-9 ||
            (cand[w.cand_of[k]] - doubt_at[k]).norm() > Impl::kDoubtPlace)
          doubt_frames[k] = 0;
      }
      if (doubt_frames[k] == 0) doubt_since[k] = in.time;
      doubt(k);
    }
    if (w.doubted) w.observed = w.lab_x_is_tips = false;  // a doubted track is held at its last place
  } else if (!w.observed && cfg.doubt_newcomer_s > 0 && unvetted) {
    // A doubt goes on through frames without all five, while the doubted marker stays where it
    // was doubted the frame before: taken there, it would become the track's tip, and the track
    // would follow it rather than its own tip when that came back (simulated ghost-heavy take 4:
    // a ghost doubted for the hidden thumb, taken while the little finger was hidden for 12
    // frames, held 1.4 s, the thumb's tip back 60 mm from it).
    for (int k = 0; k < 5; ++k) {
      const uint8_t bit = static_cast<uint8_t>(1u << k);
      if ((unvetted & bit) && w.cand_of[k] >= 0 && doubt_frames[k] > 0 && !(doubt_paused & bit) &&
          (cand[w.cand_of[k]] - doubt_at[k]).norm() <= Impl::kDoubtPlace)
        doubt(k);
    }
    if (w.doubted) w.partial = w.lab_x_is_tips = false;  // four tracks' evidence would have had it
  }
  if (w.observed) unvetted = 0;  // vetted (or doubted long enough)
  for (int k = 0; k < 5; ++k) {
    // A track that loses its marker (not to doubt) starts afresh with the next one.
    if (w.cand_of[k] < 0 && !(w.doubted >> k & 1)) unvetted &= static_cast<uint8_t>(~(1u << k));
    if (!(unvetted >> k & 1)) {
      const uint8_t bit = static_cast<uint8_t>(1u << k);
      if (w.cand_of[k] >= 0) doubt_paused &= static_cast<uint8_t>(~bit), doubt_frames[k] = 0;  // a vetted marker: nothing to go on with
      else if (doubt_paused & bit) ++doubt_gap_frames[k];
      else if (doubt_frames[k] > 0) doubt_paused |= bit, doubt_gap_frames[k] = 1;  // lost while doubted: paused
    }
    // How long each track has had a vetted marker without a break (for the ghost memory). A tip
    // back in place after a flicker (kFlicker) is no break: it is the tip the track had
    // (simulated 10-minute take: the ring hidden 5 frames, then a ghost 22 mm off that a fresh
    // spell could not exclude, taken by the ring's track when the tip went again, held 0.71 s).
    const uint8_t bit = static_cast<uint8_t>(1u << k);
    // Whether the tip the track had until now was held, vetted, kSpareProof or longer (the
    // time a marker must have been held to speak against a spare beside it): an anchor to take
    // back (keep_anchors).
    if (steady_frames[k] > 0 && Impl::elapsed(seen_time[k], steady_since[k], steady_frames[k]) >= Impl::kSpareProof) w.held_sure |= bit;
    if (w.cand_of[k] >= 0 && !(unvetted & bit)) {
      const bool resume = (steady_paused & bit) && (w.back & bit) && unseen(in, k) <= Impl::kFlicker + 1e-9;
      if (steady_frames[k] == 0 || ((steady_paused & bit) && !resume)) steady_since[k] = in.time, steady_frames[k] = 0, back_since[k] = -1e300;
      if (resume) back_since[k] = in.time, back_frames[k] = 0;
      steady_paused &= static_cast<uint8_t>(~bit);
      steady_frames[k] = std::min(steady_frames[k] + 1, 1 << 30);  // days of a live hand: no overflow
      back_frames[k] = std::min(back_frames[k] + 1, 1 << 30);
    } else if (w.cand_of[k] < 0 && steady_frames[k] > 0) {
      // Hidden, or its marker doubted (then the track is held as if hidden: the tip it had was
      // held long, an anchor to take back; simulated 120-s take, seed 37: a ring track's ghost
      // doubted, its tip then not counted sure, a second ghost held 0.15 s live).
      steady_paused |= bit;
    } else {
      steady_frames[k] = 0;
      steady_paused &= static_cast<uint8_t>(~bit);
    }
  }
  for (int k = 0; k < 5; ++k)
    if (w.refilled_now >> k & 1 && w.cand_of[k] >= 0) {
      pending_refill |= static_cast<uint8_t>(1u << k);
      settle_until[k] = in.time + cfg.labels.settle_s;
    } else if ((w.jumped >> k & 1) && w.cand_of[k] >= 0 && tip_age[k] > 0 && cfg.reopen_s > 0 && cfg.retake_s > 0 && unseen(in, k) >= cfg.retake_s - 1e-9) {
      // Back by a long step after retake_s: its labels trade cheaply for reopen_s (swap_evidence)
      // with tracks whose marker came after it last held a tip it was sure of (keep_anchors).
      reopen_until[k] = in.time + cfg.reopen_s;
      reopen_lost[k] = sure_seen[k];
    }
  // Four tracks' evidence is not taken while one of the four holds a marker that no frame with all
  // five has vetted and that is young (keep_anchors: a long step, a step too fast or contested) or
  // was stepped to or taken up in this frame: without all five the ghost test cannot speak, and
  // such a marker is as likely a ghost (the real capture in the fitted frame, ghosts at ten times
  // synth's rate, seed 12: middle and ring hidden, the middle's track stepped 37 mm to a ghost
  // 10 mm from the index tip, and four tracks' evidence traded index and middle, 0.38 s wrong live).
  for (int k = 0; k < 5 && w.partial; ++k)
    if (w.cand_of[k] >= 0 && (unvetted >> k & 1) && ((young | w.jumped | w.refilled_now) >> k & 1)) w.partial = w.lab_x_is_tips = false;
  if (w.partial) w.step.observed = true;  // four tracks' evidence (observe); nothing was doubted without all five
  if (w.observed) {
    w.step.observed = true;
    w.step.refilled = pending_refill;
    pending_refill = 0;
    for (int k = 0; k < 5; ++k) {
      const bool same = w.lab_finger_of_track[k] == lab_ref[k] && !(w.newcomer >> k & 1);
      lab_ref_n[k] = same ? std::min(lab_ref_n[k] + 1, 1000) : 1;
      lab_ref[k] = static_cast<int8_t>(w.lab_finger_of_track[k]);
      lab_cost[k] = w.step.cost[k];
    }
    intact = 0x1f;
    for (int k = 0; k < 5; ++k)
      if (w.cand_of[k] >= 0 && w.lab.confidence[k] < cfg.min_confidence) out.flags |= kFlagLowConfidence;
  } else {
    // A hidden track stays intact until it takes a marker (decided then, above); a doubted
    // marker was not its tip.
    intact &= static_cast<uint8_t>(~w.doubted);
  }
}

// 3d'. Each track's anchor (tracker_impl.h): the last marker it was sure of while it holds a young one.
void Tracker::Impl::keep_anchors(const FrameInput& in, Work& w) noexcept {
  uint32_t taken_c = 0;  // the candidates some track holds (this stage changes none)
  static_assert(detail::kMaxCandidates <= 32);
  for (int k = 0; k < 5; ++k)
    if (w.cand_of[k] >= 0) taken_c |= 1u << w.cand_of[k];
  for (int k = 0; k < 5; ++k) {
    const uint8_t bit = static_cast<uint8_t>(1u << k);
    const bool has = w.cand_of[k] >= 0;
    const double dt = in.time > seen_time[k] ? in.time - seen_time[k] : 1 / 240.0;  // since the frame before, when seen then
    // From one frame to the next, a step faster than a fingertip moves in the hand is no tip's
    // own (simulated: a pinky track stepped 28 mm in 1/240 s to a ghost as its tip went; a fist
    // closing at 14 mm a frame is a tip's).
    auto too_fast = [&] { return (cand[w.cand_of[k]] - tip[k]).norm() > Impl::kGhostStepSpeed * dt; };
    // The same marker in the two frames before: a step unlike the one before it (kGhostAccel), however short.
    auto jerked = [&] {
      return tip_age[k] == 0 && (seen_twice & bit) && (cand[w.cand_of[k]] - 2 * tip[k] + tip_before[k]).norm() > Impl::kGhostAccel * dt * dt;
    };
    if (has && (w.anchor_back & bit)) {
      // Back at its anchor (continue_tracks): the track has the tip it was sure of again.
      young &= static_cast<uint8_t>(~bit), anchor_open &= static_cast<uint8_t>(~bit);
      continue;
    }
    // Back in place, but not right where it was lost: it may be a ghost that came as the tip went,
    // and the tip come back after it (simulated ghost-heavy take 9: a ring track back at a ghost
    // 10 mm off two frames after its tip went, the tip back 1 mm from where it was lost 16 frames
    // later, kept out 1 s).
    auto back_off = [&] { return (w.back & bit) && (cand[w.cand_of[k]] - tip[k]).norm() > Impl::kAnchorLookNear; };
    // A step from one frame to the next to a marker that may continue last frame's spare beside
    // the track, with a marker that came only now about as near (both within kContestShare of
    // the step): either may be the tip, the one taken the ghost that stood beside it (the real
    // capture with ghosts added, seed 4: a ring tip stepped 7.4 mm in 1/100 s, the track took
    // the ghost, 4.6 mm from its last place, and the tip, left beside it, was kept out 1.03 s).
    // Not without such a spare: a tip that steps as a ghost appears beside it is the tip, and the
    // ghost memory keeps the ghost out (simulated 10-minute take, a fist closing at 5 mm a frame).
    // The other marker may also be one the ghost memory kept from the track as the spare going
    // on, if nearer than the one taken: which of two markers goes on as the spare is as open as
    // which the tip is (the real capture with ghosts and occlusions added, seed 9: a ring tip
    // stepped 7.2 mm, to 5 mm from where the ghost beside it had been, and was kept from the
    // ring's track as that ghost; the track took the ghost 14 mm off, and the tip only 0.28 s
    // later). Not one farther: that is the ghost going on beside the tip (simulated ghost-heavy
    // take 3: a ring tip at 1 m/s, a ghost 6 mm beside it; 0.05 s wrong when it counted).
    auto contested = [&] {
      if (tip_age[k] != 0) return false;
      const Eigen::Vector3f& taken_p = cand[w.cand_of[k]];
      const float d = (taken_p - tip[k]).norm();
      if (d < Impl::kContestMin) return false;
      bool from_spare = false;
      for (int q = 0; q < n_spare; ++q) from_spare = from_spare || (taken_p - spare_h[q]).norm() < Impl::kContestShare * d;
      if (!from_spare) return false;
      for (int c = 0; c < w.nc; ++c) {
        if (taken_c >> c & 1) continue;
        const float dc = (cand[c] - tip[k]).norm();
        if ((w.spare_of[c] < 0 && dc < Impl::kContestShare * d) || ((w.kept_from[c] & bit) && dc < d)) return true;
      }
      return false;
    };
    if (has && ((w.refilled_now & bit) || ((w.jumped & bit) && (tip_age[k] > 0 || too_fast())) || jerked() || back_off() || contested())) {
      // Taken by a long step after being hidden, by a step too fast or unlike the one before from
      // one frame to the next (a ghost may have come as the tip went), or taken up while held:
      // young. Not every newcomer: a tip that moved while hidden (the real capture: a middle tip
      // back 25 mm off after 0.1 s, then the ring's beside where the middle was lost, which a
      // misled labeller would have traded for it). The tip the track had is the anchor unless
      // that was young too (then the one before stays).
      if (!(young & bit)) {
        anchor[k] = tip[k], anchor_seen[k] = seen_time[k], anchor_frames[k] = tip_age[k], anchor_open |= bit;
        // Sure of it: held, vetted, kSpareProof or longer (a track's newcomer of three frames is
        // no anchor to take back: the old generator's take 4, a middle track back at such a
        // marker, 0.23 s wrong; with kYoungSpell instead, a grasp take lost 0.1 s).
        anchor_sure = static_cast<uint8_t>((w.held_sure & bit) ? anchor_sure | bit : anchor_sure & ~bit);
      }
      young |= bit;
      young_since[k] = in.time;
      young_frames[k] = 0;
    } else if (young & bit) {
      ++young_frames[k];
      // Held long enough (the tip it lost may have been hidden meanwhile): sure of it now.
      if (has && Impl::elapsed(in.time, young_since[k], young_frames[k]) >= Impl::kYoungSpell) young &= static_cast<uint8_t>(~bit), anchor_open &= static_cast<uint8_t>(~bit);
    }
    if (anchor_open & bit) {
      ++anchor_frames[k];
      // An anchor older than the hold: the track is dead or taken up anew; the anchor says nothing.
      if (since_anchor(in, k) > cfg.hold_s) anchor_open &= static_cast<uint8_t>(~bit), young &= static_cast<uint8_t>(~bit);
    }
    // The last frame with a tip the track was sure of: held, vetted, kYoungSpell or longer (a
    // ghost it held a moment after its tip went is none; swap_evidence's reopening).
    if (has && !((young | unvetted) & bit) && steady_frames[k] > 0 && Impl::elapsed(in.time, steady_since[k], steady_frames[k]) >= Impl::kYoungSpell - 1e-9)
      sure_seen[k] = in.time;
  }
}

// 3e. How plausible it is that two tracks traded their markers, for the label filter.
void Tracker::Impl::swap_evidence(const FrameInput& in, Work& w) noexcept {
  // How plausible it is that continuity took one track's marker for another's and the other's
  // for the one: the cost of the exchanged pairing over the chosen one, in a motion model of sd
  // 3 mm + 0.15 m/s x the time unseen (up to 3 cm). Two tracks that both have a marker now may
  // have traded them; so may a track that takes a marker again after being unseen and one that
  // has none, at that moment only (the marker may be the other's, as when two hidden tips come
  // back one by one). Not at every frame of an occlusion: swaps compounding frame after frame
  // rotated labels with no evidence at all.
  auto assoc = [&](int k, int c) {
    const float sd = std::min(static_cast<float>(cfg.swap_sd) + 0.15f * static_cast<float>(unseen(in, k)), 0.03f);
    return (cand[c] - tip[k]).squaredNorm() / (2 * sd * sd);
  };
  // A track with a young marker is weighed from its anchor when another track takes a marker
  // again: the young one may be a ghost and the other track have taken the tip it lost
  // (simulated: a ring track stepped to a ghost 38 mm off, the index's track, hidden 8 frames,
  // took the ring's tip back 8 mm from where it was lost, and the two kept each other's labels
  // for 10 s live and over the whole take).
  auto assoc_from_anchor = [&](int k, int c) {
    const float sd = std::min(static_cast<float>(cfg.swap_sd) + 0.15f * static_cast<float>(since_anchor(in, k)), 0.03f);
    return (cand[c] - anchor[k]).squaredNorm() / (2 * sd * sd);
  };
  auto again = [&](int k) { return tip_age[k] > 0 || (w.jumped >> k & 1); };
  // A track whose marker is doubted from this frame on is weighed with that marker: which of
  // the two tracks continues with which marker is continuity's question, whatever the ghost
  // test then does with one of them (the real capture with simulated merges at 22 mm, frame
  // 2373: middle and ring apart after 0.24 s as one blob, the ring's track, which held the
  // blob, stepped 11 mm to the middle's tip, the ring's tip doubted as the middle's track's
  // newcomer; with no trade weighed, the labels stayed swapped 2.4 s after the doubt).
  auto marker_of = [&](int k) { return w.cand_of[k] >= 0 ? w.cand_of[k] : int{w.doubted_cand[k]}; };
  for (int q = 0; q < kPairs; ++q) {
    const auto [i, j] = track_pair(q);
    const int a = marker_of(i), b = marker_of(j);
    if (!w.alive[i] || !w.alive[j] || (a < 0 && b < 0)) continue;
    float d;
    if (a >= 0 && b >= 0) {
      d = assoc(i, b) + assoc(j, a) - assoc(i, a) - assoc(j, b);
      if (again(i) && !again(j) && (anchor_open >> j & 1)) d = std::min(d, assoc(i, b) + assoc_from_anchor(j, a) - assoc(i, a) - assoc_from_anchor(j, b));
      if (again(j) && !again(i) && (anchor_open >> i & 1)) d = std::min(d, assoc(j, a) + assoc_from_anchor(i, b) - assoc(j, b) - assoc_from_anchor(i, a));
    } else if (a >= 0 && again(i)) d = assoc(j, a) - assoc(i, a);  // i takes a marker again or anew: j's?
    else if (b >= 0 && again(j)) d = assoc(i, b) - assoc(j, b);
    else continue;
    // A swap this implausible never beats the other transitions: left out (it costs time).
    if (d < 50) w.step.swap[q] = std::max(d, 0.0f);
  }
  // Tracks taken up anew are still settling: their labels trade cheaply while evidence gathers.
  // So do a track back by a long step after retake_s (TrackerConfig::reopen_s) and one whose
  // marker came after the first last held a tip it was sure of: two tips hidden together and
  // back one by one, the step may have taken the other's, within the widened gate where a held
  // track's retake would have taken it up anew (the real capture's second half, ghosts at ten
  // times synth's rate, seed 1: middle and ring hidden, the ring's tip back to the middle's
  // track, then the ring's track, which had held a ghost, stepped 76 mm to the middle tip after
  // 0.22 s unseen; the labeller sure at once that the two had traded, the labels held against it
  // 1.07 s by the misled state). Not with a track that has held its marker since before: a
  // labeller misled by a pose would rotate those tracks' labels through the one back (the first
  // half in the rigid body's frame, synth's ghosts and occlusions, seed 4: 0 -> 0.70 s).
  auto came_since = [&](int j, double t) { return steady_frames[j] > 0 && steady_since[j] > t; };
  for (int q = 0; q < kPairs; ++q) {
    const auto [i, j] = track_pair(q);
    if (!w.alive[i] || !w.alive[j]) continue;
    if (in.time < settle_until[i] || in.time < settle_until[j] || (in.time < reopen_until[i] && came_since(j, reopen_lost[i])) ||
        (in.time < reopen_until[j] && came_since(i, reopen_lost[j])))
      w.step.swap[q] = std::min(w.step.swap[q], cfg.labels.settle_swap);
  }
}

// 3f. The markers no track took, for the next frame's ghost test.
void Tracker::Impl::remember_spares(const FrameInput& in, Work& w) noexcept {
  // The spares for the next frame: what no track took now, with the tracks that had a marker
  // beside it. Only a marker the track had held, vetted, for kSpareProof before the spare
  // appeared speaks against it: a ghost that filled an occluded tip's place says nothing of the
  // tip that comes back beside it. A track taken up anew starts without its old exclusions.
  // A track that loses a marker it had held only briefly no longer speaks against the markers
  // that came beside it: the one it held may have been the ghost (simulated 60-s take: an index
  // track took a ghost 4 frames after its tip went, and the tip, back 0.11 s later, was kept out
  // 0.45 s, beyond the ghost's life).
  uint8_t fresh = 0, dropped = 0, lost = 0;
  std::array<double, 5> steady{}, since_back{};
  for (int k = 0; k < 5; ++k) {
    const uint8_t bit = static_cast<uint8_t>(1u << k);
    double spell = steady_frames[k] > 0 ? Impl::elapsed(in.time, steady_since[k], steady_frames[k]) : -1.0;
    // A young marker's spell is its own (keep_anchors): the step to it may have taken a ghost.
    if (spell >= 0 && (young & bit)) spell = std::min(spell, Impl::elapsed(in.time, young_since[k], young_frames[k]));
    steady[k] = w.cand_of[k] >= 0 ? spell : -1.0;
    since_back[k] = Impl::elapsed(in.time, back_since[k], back_frames[k]);
    if (w.refilled_now & bit && w.cand_of[k] >= 0) fresh |= bit;
    // So does one that loses a young marker it never held vetted (a long step to it: keep_anchors).
    if (w.cand_of[k] < 0 && !(w.doubted & bit) && tip_age[k] == 0) lost |= bit;
    if ((lost & bit) && (spell >= 0 ? spell < Impl::kYoungSpell : (young & bit) != 0)) dropped |= bit;
  }
  bool taken[kMaxCandidates] = {};
  for (int k = 0; k < 5; ++k)
    if (w.cand_of[k] >= 0) taken[w.cand_of[k]] = true;
  const auto prev_not_of = spare_not_of;
  const auto prev_fork = spare_fork;
  const auto prev_born = spare_born;
  const auto prev_frames = spare_frames;
  int n = 0;
  for (int c = 0; c < w.nc && n < Impl::kSpares; ++c) {
    if (taken[c]) continue;
    const int q = w.spare_of[c];
    uint8_t not_of = q >= 0 ? static_cast<uint8_t>(prev_not_of[q] & ~fresh & ~dropped) : uint8_t{0};
    spare_born[n] = q >= 0 ? prev_born[q] : in.time;
    spare_frames[n] = q >= 0 ? prev_frames[q] + 1 : 1;
    const double age = Impl::elapsed(in.time, spare_born[n], spare_frames[n]);
    // A marker that appeared nearer a track's heading than the one the track took (the track
    // stepping to a ghost that came nearer its last place), when that track loses what it took
    // soon after: the one that went was the ghost, so this one is no longer kept from it (the
    // real capture with ten times synth's ghosts, seed 15: a ring tip kept out 0.42 s).
    uint8_t fork = 0;
    if (q >= 0) {
      fork = prev_fork[q];
    } else {
      for (int k = 0; k < 5; ++k) {
        const int ck = w.cand_of[k];
        if (ck < 0 || tip_age[k] != 0 || !(seen_twice >> k & 1)) continue;
        const Eigen::Vector3f heading = 2 * tip[k] - tip_before[k];
        if ((cand[c] - heading).norm() < (cand[ck] - heading).norm()) fork |= static_cast<uint8_t>(1u << k);
      }
    }
    if (age < Impl::kYoungSpell) not_of &= static_cast<uint8_t>(~(lost & fork));
    // After a flicker, only a marker that came once the tip had been back a moment (kFlicker): one
    // that came with it may be the tip, and what came back in place a ghost (simulated 60-s
    // takes: a ghost where a tip was lost 2 frames before, the tip beside it a frame later).
    for (int k = 0; k < 5; ++k)
      if (steady[k] >= 0 && steady[k] - age >= Impl::kSpareProof && since_back[k] - age >= Impl::kFlicker)
        not_of |= static_cast<uint8_t>(1u << k);
    spare_h[n] = cand[c];
    spare_w[n] = world_of(in, c);
    spare_not_of[n] = not_of;
    spare_fork[n] = fork;
    ++n;
  }
  n_spare = n;
}

// 3g. Which track is which finger: the label filter (or the labels given), and the confidences.
void Tracker::Impl::decide_labels(int forced_perm, Work& w, FrameOutput& out) noexcept {
  last_step = w.step;
  if (forced_perm >= 0 && forced_perm < kPerms) {
    const auto& perm = permutations()[forced_perm];
    for (int k = 0; k < 5; ++k) finger_of_track[k] = perm[k];
  } else if (w.n_alive > 0 || w.observed) {
    const auto& perm = permutations()[filter.update(w.step)];
    for (int k = 0; k < 5; ++k) finger_of_track[k] = perm[k];
  }
  bool differs = false;
  for (int k = 0; k < 5; ++k) {
    const int f = finger_of_track[k];
    w.track_of_finger[f] = k;
    w.chosen[f] = w.cand_of[k];
    const bool seen = w.observed && w.cand_of[k] >= 0;
    differs = differs || (seen && f != w.lab_finger_of_track[k]);
    // What the labeller says of the finger the track is given (its probability; for codes,
    // 1 - the distance to the code in half spacings), else the continuity's confidence.
    out.confidence[f] = !seen ? w.cont_conf[k]
                        : nets->kind == LabellerKind::Assignment ? std::exp(-w.step.cost[k][f])
                                                             : std::clamp(1.0f - w.step.cost[k][f], 0.0f, 1.0f);
  }
  if (differs) out.flags |= kFlagFromHistory;
  // The evidence so far does not decide (live only: offline, the caller flags what the whole take leaves ambiguous).
  if (forced_perm < 0 && w.observed && filter.margin() < 1.0f) out.flags |= kFlagLowConfidence;
}

// 4. The tips in finger order, observed or held; false (not initialised) while a finger was never seen.
bool Tracker::Impl::tips_in_finger_order(const FrameInput& in, const std::array<int, 5>* tip_of_finger, Work& w, FrameOutput& out) noexcept {
  bool any_unknown = false;
  // Tips given from elsewhere, for fingers that have none: candidates no finger holds.
  std::array<int, 5> given{-1, -1, -1, -1, -1};
  if (tip_of_finger)
    for (int f = 0; f < 5; ++f) {
      const int i = (*tip_of_finger)[f];
      if (w.chosen[f] >= 0 || i < 0) continue;
      for (int c = 0; c < w.nc; ++c)
        if (cand_index[c] == i) given[f] = c;
      for (int g = 0; g < 5; ++g)
        if (given[f] >= 0 && (w.chosen[g] == given[f] || (g < f && given[g] == given[f]))) given[f] = -1;
    }
  for (int f = 0; f < 5; ++f) {
    const int k = w.track_of_finger[f];
    if (w.chosen[f] >= 0 || given[f] >= 0) {
      const int c = w.chosen[f] >= 0 ? w.chosen[f] : given[f];
      if (w.chosen[f] < 0) w.lab_x_is_tips = false;  // a tip given here, not the one the labeller saw
      w.tips[f] = cand[c];
      out.marker_of_finger[f] = cand_index[c];
    } else if (w.alive[k] || (w.doubted >> k & 1) || (ever_seen >> k & 1)) {
      // Held: within the hold, or beyond it (the track dead, free to take up a marker anew)
      // where the finger stays where it was in the hand rather than the whole hand going.
      w.tips[f] = tip[k];
      out.finger_flags[f] |= kFlagTipOccluded;
      out.flags |= kFlagTipOccluded;
    } else {
      any_unknown = true;
    }
  }
  if (any_unknown) {
    // A finger never seen since the start (or a reset): nothing to estimate from yet.
    const Vec3 o = world_T_hand.t;
    for (auto& j : out.joints) j = o.cast<float>();
    out.centres = out.joints;
    out.flags |= kFlagNotInitialised;
    return false;
  }
  if (adaptive && w.chosen[0] >= 0 && w.chosen[1] >= 0 && w.chosen[2] >= 0 && w.chosen[3] >= 0 && w.chosen[4] >= 0) {
    float rmax = 0;
    for (const auto& t : w.tips) rmax = std::max(rmax, t.norm());
    // Times that do not increase (a caller that passes none) sample every frame.
    if (!(in.time > last_radius_time) || in.time - last_radius_time >= Impl::kScaleSamplePeriod * 0.999) {
      observe_radius(rmax);
      last_radius_time = in.time;
    }
  }
  for (int k = 0; k < 5; ++k) {
    if (w.cand_of[k] >= 0) {
      // The same marker in the last two frames: seen the frame before, and no newcomer now.
      const bool twice = tip_age[k] == 0 && !(w.newcomer >> k & 1);
      seen_twice = twice ? static_cast<uint8_t>(seen_twice | (1u << k)) : static_cast<uint8_t>(seen_twice & ~(1u << k));
      tip_before[k] = tip[k];
      tip[k] = cand[w.cand_of[k]];
      ever_seen |= static_cast<uint8_t>(1u << k);
      tip_age[k] = 0;
      seen_time[k] = in.time;
    } else {
      ++tip_age[k];
    }
  }
  // The given tips reach the output (after the scale's sample and the tracks: neither sees them).
  for (int f = 0; f < 5; ++f)
    if (given[f] >= 0) w.chosen[f] = given[f];
  return true;
}

// 5. The pose estimator and the joint centres (implausible outputs replaced by the last good
// ones), the filter, then back to the world.
void Tracker::Impl::pose_and_world(const FrameInput& in, Work& w, FrameOutput& out) noexcept {
  const float s = scale;
  std::array<Eigen::Vector3f, 15> j;
  std::array<Eigen::Vector3f, 20> c;
  V15 x;
  if (w.lab_x_is_tips) {
    // The labeller's features (a held tip at its last place, as in w.tips), reordered by finger:
    // no second transform.
    for (int k = 0; k < 5; ++k) x.segment<3>(3 * finger_of_track[k]) = w.lab_x.segment<3>(3 * k);
  } else {
    Impl::features(w.tips, scale, x);
  }
  pose_from(x, j);
  if (nets->has_centres) centres_from(x, c);
  bool in_range = true;
  for (const auto& t : w.tips) in_range = in_range && t.norm() < Impl::kReachMax * s && t.norm() > Impl::kReachMin * s;
  if (!in_range || !plausible(j)) {
    out.flags |= kFlagOutOfRange;
    if (have_joints) {
      j = joints_h;
      c = centres_h;
    } else {
      for (auto& p : j) p = p.allFinite() ? Eigen::Vector3f(p.cwiseMax(-1.6f * s).cwiseMin(1.6f * s)) : Eigen::Vector3f::Zero();
      for (auto& p : c) p = p.allFinite() ? Eigen::Vector3f(p.cwiseMax(-1.6f * s).cwiseMin(1.6f * s)) : Eigen::Vector3f::Zero();
    }
  } else {
    joints_h = j;
    centres_h = c;
    have_joints = true;
  }
  for (int f = 0; f < 5; ++f)
    if (out.confidence[f] < cfg.min_confidence) out.finger_flags[f] |= kFlagLowConfidence;

  // Smoothing in the hand frame: the jitter of the predictions relative to the hand goes, the
  // hand's own motion (the rigid body) passes unfiltered, so nothing lags behind it; measured
  // fingertips stay as measured.
  if (cfg.smoothing) {
    for (int k = 0; k < 15; ++k)
      for (int a = 0; a < 3; ++a) j[k][a] = static_cast<float>(euro[3 * k + a].filter(j[k][a], in.time, cfg.oe_min_cutoff, cfg.oe_beta, cfg.oe_d_cutoff));
    if (nets->has_centres)
      for (int k = 0; k < 20; ++k)
        for (int a = 0; a < 3; ++a) c[k][a] = static_cast<float>(euro_c[3 * k + a].filter(c[k][a], in.time, cfg.oe_min_cutoff, cfg.oe_beta, cfg.oe_d_cutoff));
  }

  // 6. Back to the world.
  const auto& pj = predicted_joints();
  const Mat3 r = world_T_hand.rotation();
  const Vec3 t = world_T_hand.t;
  // An explicit return type: an Eigen expression returned by value would dangle.
  auto to_world = [&](const Eigen::Vector3f& p) -> Eigen::Vector3f { return (r * mirror_if(p.cast<double>(), cfg.side == Side::Left) + t).cast<float>(); };
  for (int k = 0; k < 15; ++k) out.joints[pj[k]] = to_world(j[k]);
  for (int f = 0; f < 5; ++f) {
    const int ji = joint_index(f, kTipLevel);
    out.joints[ji] = w.chosen[f] >= 0 ? Eigen::Vector3f(in.markers[3 * cand_index[w.chosen[f]]], in.markers[3 * cand_index[w.chosen[f]] + 1],
                                                      in.markers[3 * cand_index[w.chosen[f]] + 2])
                                    : to_world(w.tips[f]);
  }
  if (nets->has_centres)
    for (int k = 0; k < 20; ++k) out.centres[k] = to_world(c[k]);
}

void Tracker::run(const FrameInput& in, int forced_perm, bool pose, const std::array<int, 5>* tip_of_finger, FrameOutput& out) noexcept {
  auto& m = *impl_;
  m.last_step = LabelStep{};
  m.last_marker_of_track.fill(-1);
  out.flags = 0;
  out.finger_flags.fill(0);
  out.marker_of_finger.fill(-1);
  out.confidence.fill(0);
  out.has_centres = m.nets->has_centres;

  Impl::Work w;
  if (!m.hand_frame(in, out)) return;
  m.find_candidates(in, w);
  m.continue_tracks(in, w, out);
  m.take_up_dead_tracks(in, w);
  m.observe(in, w);
  m.doubt_newcomers(in, w, out);
  m.keep_anchors(in, w);
  m.swap_evidence(in, w);
  m.remember_spares(in, w);
  // The step's duration, for the misled state's cost per second; unknown where the times do
  // not increase (a caller that passes none).
  w.step.dt = in.time > m.last_run_time ? in.time - m.last_run_time : 0.0;  // false for NaN: the first frame
  m.last_run_time = in.time;
  m.decide_labels(forced_perm, w, out);
  for (int k = 0; k < 5; ++k) m.last_marker_of_track[k] = w.cand_of[k] >= 0 ? m.cand_index[w.cand_of[k]] : -1;
  if (!m.tips_in_finger_order(in, tip_of_finger, w, out)) return;
  // Nothing before this reads what the pose writes (the last good joints, the filters).
  if (pose) m.pose_and_world(in, w, out);
}

}  // namespace ft
