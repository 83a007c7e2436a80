#include "fingertrack/train/offline_label.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cstdint>
#include <map>
#include <stdexcept>

#include "fingertrack/core/assignment.h"
#include "fingertrack/core/alive_tracks.h"
#include "fingertrack/core/features.h"
#include "fingertrack/sim/poses.h"
#include "fingertrack/core/topology.h"

namespace ft::train {

namespace {

struct Model {
  sim::HandParams hand;
  sim::HandState st;
  std::array<Vec3, kJoints> mk;
  std::array<Vec3, kJoints> offset = zeros();  // this person's marker offsets, in each segment's frame
  static std::array<Vec3, kJoints> zeros() {
    std::array<Vec3, kJoints> z;
    z.fill(Vec3::Zero());
    return z;
  }
  const std::array<Vec3, kJoints>& markers(const sim::Dof& q) {
    sim::forward_kinematics(hand, q, st);
    sim::skin_markers(hand, st, {}, mk);
    for (int j = 0; j < kJoints; ++j) mk[j] += st.frame[j] * offset[j];
    return mk;
  }
};

struct Fit {
  sim::Dof q{};
  std::vector<int> assign;  // per observation: joint or -1
  double rms = 1e9;
  int used = 0;
};

// Nearest-neighbour assignment (Hungarian, gated) then Gauss-Newton on the joint angles, repeated.
Fit icp(Model& m, const std::vector<Vec3>& obs, sim::Dof q, int iters, double gate) {
  const auto& lim = sim::joint_limits();
  Fit f;
  const int no = static_cast<int>(obs.size());
  std::vector<double> cost(static_cast<size_t>(no) * kJoints);
  for (int it = 0; it < iters; ++it) {
    const auto mk = m.markers(q);
    for (int o = 0; o < no; ++o)
      for (int j = 0; j < kJoints; ++j) cost[static_cast<size_t>(o) * kJoints + j] = (obs[o] - mk[j]).norm();
    f.assign = hungarian(cost, no, kJoints, gate);
    // Gauss-Newton step with a numerical Jacobian, damped (Levenberg-Marquardt).
    std::vector<std::pair<int, int>> pairs;
    for (int o = 0; o < no; ++o)
      if (f.assign[o] >= 0) pairs.push_back({o, f.assign[o]});
    if (pairs.size() < 6) break;
    const int nr = static_cast<int>(3 * pairs.size());
    Eigen::VectorXd r(nr);
    for (size_t k = 0; k < pairs.size(); ++k) r.segment<3>(3 * static_cast<long>(k)) = obs[pairs[k].first] - mk[pairs[k].second];
    Eigen::MatrixXd jac(nr, sim::kDof);
    const auto base = mk;
    for (int d = 0; d < sim::kDof; ++d) {
      sim::Dof qd = q;
      qd[d] += 1e-4;
      const auto& md = m.markers(qd);
      for (size_t k = 0; k < pairs.size(); ++k) jac.block<3, 1>(3 * static_cast<long>(k), d) = (md[pairs[k].second] - base[pairs[k].second]) / 1e-4;
    }
    Eigen::MatrixXd h = jac.transpose() * jac;
    h.diagonal().array() += 1e-6 + 1e-3 * h.diagonal().array();
    const Eigen::VectorXd step = h.ldlt().solve(jac.transpose() * r);
    for (int d = 0; d < sim::kDof; ++d) q[d] = std::clamp(q[d] + step[d], lim.lo[d], lim.hi[d]);
  }
  // Final assignment and residual at the fitted pose.
  const auto mk = m.markers(q);
  for (int o = 0; o < no; ++o)
    for (int j = 0; j < kJoints; ++j) cost[static_cast<size_t>(o) * kJoints + j] = (obs[o] - mk[j]).norm();
  f.assign = hungarian(cost, no, kJoints, gate);
  double ss = 0;
  f.used = 0;
  for (int o = 0; o < no; ++o)
    if (f.assign[o] >= 0) ss += (obs[o] - mk[f.assign[o]]).squaredNorm(), ++f.used;
  f.rms = f.used ? std::sqrt(ss / f.used) : 1e9;
  f.q = q;
  return f;
}

// A pose it can recognise: the best of every key pose as a starting point.
Fit seed(Model& m, const std::vector<Vec3>& obs, double gate) {
  Fit best;
  for (const auto& k : sim::key_poses(m.hand)) {
    Fit f = icp(m, obs, k.q, 4, gate * 2);
    f = icp(m, obs, f.q, 2, gate);
    // Prefer fits that explain more markers, then lower residual.
    if (f.used > best.used + 1 || (f.used >= best.used - 1 && f.rms < best.rms)) best = f;
  }
  return best;
}

}  // namespace

LabelResult label_take(const Take& in, const LabelOptions& opt) {
  const auto bi = in.find_rigid_body(opt.body);
  if (!bi) throw std::invalid_argument((in.source.empty() ? std::string("take") : in.source) + ": no rigid body '" + opt.body + "' to label against");
  const auto& body = in.rigid_bodies[*bi];
  std::vector<size_t> cloud;  // candidate tracks: unlabelled, or labelled but not a joint nor a body marker
  for (size_t i = 0; i < in.markers.size(); ++i) {
    const auto& m = in.markers[i];
    bool body_marker = false;
    for (const auto& d : body.definition) body_marker = body_marker || iequals(strip_prefix(m.name), d.name);
    if (!m.labelled && !body_marker) cloud.push_back(i);
  }
  // The cloud's markers of frame f among the tracks given (the cloud, or those alive at f).
  auto observations_of = [&](const std::vector<size_t>& tracks, size_t f, std::vector<Vec3>& obs, std::vector<size_t>& track) {
    obs.clear();
    track.clear();
    if (!body.valid[f]) return;
    const Pose h = body.world_T_body[f].inverse();
    for (size_t c : tracks)
      if (finite(in.markers[c].p[f])) {
        obs.push_back(to_right_hand(h * in.markers[c].p[f], opt.side));
        track.push_back(c);
      }
  };
  auto observations = [&](size_t f, std::vector<Vec3>& obs, std::vector<size_t>& track) { observations_of(cloud, f, obs, track); };

  // Hand size: fit the key poses at a few well-populated frames for each candidate length.
  LabelResult res;
  Model m;
  std::vector<Vec3> obs;
  std::vector<size_t> track;
  std::vector<size_t> seed_frames;
  for (size_t f = 0; f < in.frames && seed_frames.size() < 5; f += std::max<size_t>(1, in.frames / 50)) {
    observations(f, obs, track);
    if (obs.size() >= 18) seed_frames.push_back(f);
  }
  if (seed_frames.empty()) throw std::invalid_argument("no frame shows 18 or more hand markers and the rigid body: nothing to seed from");
  double best_len = 0.19, best_cost = 1e18;
  for (double L = 0.14; L <= 0.2301; L += 0.01) {
    m.hand = sim::nominal_hand(L);
    double cost = 0;
    for (size_t f : seed_frames) {
      observations(f, obs, track);
      const Fit s = seed(m, obs, opt.gate);
      cost += s.rms * s.rms * s.used + (static_cast<double>(obs.size()) - s.used) * opt.gate * opt.gate;
    }
    if (cost < best_cost) best_cost = cost, best_len = L;
  }
  res.hand_length = best_len;
  m.hand = sim::nominal_hand(best_len);

  // Track through the take: the previous pose predicts the next. The first pass learns
  // where this person's markers sit relative to the nominal model; the second labels.
  // Per track, the label of each frame of its stored span (-1: none); a take's tracks are
  // seen for seconds each, so this is about a byte per observation, not per track and frame.
  std::vector<std::vector<int8_t>> frame_label(in.markers.size());
  auto label_at = [&](size_t i, size_t f) -> int8_t& { return frame_label[i][f - in.markers[i].p.first_stored()]; };
  std::vector<std::vector<Vec3>> local_res(kJoints);
  auto track_pass = [&](bool learn) {
    for (size_t i = 0; i < frame_label.size(); ++i) frame_label[i].assign(in.markers[i].p.stored(), -1);
    res.unresolved.clear();
    res.seeds = 0;
    bool have = false;
    sim::Dof q{}, q_prev{};
    // Only the tracks alive around each frame: a long cloud has thousands, each seen for seconds.
    AliveTracks alive(in, cloud);
    for (size_t f = 0; f < in.frames; ++f) {
      if ((f & 1023) == 0 && opt.on_frame) opt.on_frame(f);
      observations_of(alive.at(f), f, obs, track);
      if (obs.size() < 6) {
        have = false;
        if (body.valid[f]) res.unresolved.push_back(f);
        continue;
      }
      Fit fit;
      if (have) {
        sim::Dof pred = q;
        for (int d = 0; d < sim::kDof; ++d) pred[d] = q[d] + 0.5 * (q[d] - q_prev[d]);  // damped constant velocity
        fit = icp(m, obs, pred, 2, opt.gate);
      }
      // A marker left unexplained may mean the fit slid along a finger: try the recognised poses.
      if (!have || fit.rms > opt.reseed_rms || fit.used < static_cast<int>(std::min<size_t>(obs.size(), kJoints))) {
        const Fit s = seed(m, obs, opt.gate);
        if (!have || s.used > fit.used || (s.used == fit.used && s.rms < fit.rms)) fit = s;
        ++res.seeds;
      }
      q_prev = have ? q : fit.q;
      q = fit.q;
      have = true;
      if (fit.rms > opt.reseed_rms) res.unresolved.push_back(f);
      if (learn && fit.rms < opt.reseed_rms && f % 4 == 0) {
        const auto& mk = m.markers(q);
        for (size_t o = 0; o < obs.size(); ++o)
          if (fit.assign[o] >= 0) {
            const int jj = fit.assign[o];
            local_res[jj].push_back(m.st.frame[jj].transpose() * (obs[o] - mk[jj]) + m.offset[jj]);
          }
      }
      for (size_t o = 0; o < obs.size(); ++o) label_at(track[o], f) = static_cast<int8_t>(fit.assign[o]);
    }
  };
  track_pass(true);

  for (int jj = 0; jj < kJoints; ++jj) {
    if (local_res[jj].size() < 20) continue;
    // Median per axis: robust to the frames where the first pass swapped markers.
    Vec3 med;
    for (int a = 0; a < 3; ++a) {
      std::vector<double> v;
      for (const auto& r : local_res[jj]) v.push_back(r[a]);
      std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
      med[a] = v[v.size() / 2];
    }
    m.offset[jj] = med;
  }
  track_pass(false);

  // Each piece of a track between the frames where it jumped (a capture system's swap, where
  // two markers passed close) takes its majority label; a piece that disagrees with itself is
  // labelled frame by frame.
  // The output: everything of the input but its markers (rebuilt below, so not copied first).
  Take out = in.empty_like();
  out.rigid_bodies = in.rigid_bodies;
  out.source = in.source;
  out.format = in.format;
  std::vector<MarkerTrack> labelled(kJoints);
  for (int j = 0; j < kJoints; ++j) labelled[j] = {joint_name(j), true, TrackPoints(in.frames)};
  std::vector<MarkerTrack> rest;
  const auto jumps = trajectory_jumps(in, cloud, body);
  struct Piece {
    size_t track, f0, f1;             // frames [f0, f1) of the track
    std::map<int, size_t> votes;      // label -> frames
    size_t vis = 0;
    int choice = -1;
  };
  std::vector<Piece> pieces;
  std::vector<size_t> first_piece(in.markers.size(), SIZE_MAX), slot(in.markers.size(), SIZE_MAX);
  for (size_t k = 0; k < cloud.size(); ++k) {
    const size_t c = cloud[k];
    const TrackPoints& src = in.markers[c].p;
    first_piece[c] = pieces.size(), slot[c] = k;
    for (size_t j = 0, f0 = src.first_stored(); j <= jumps[k].size() && f0 < src.end_stored(); ++j) {
      const size_t f1 = j < jumps[k].size() ? jumps[k][j] : src.end_stored();
      Piece p{c, f0, f1, {}, 0, -1};
      for (size_t f = f0; f < f1; ++f)
        if (finite(src[f])) {
          ++p.vis;
          if (const int l = label_at(c, f); l >= 0) ++p.votes[l];
        }
      pieces.push_back(std::move(p));
      f0 = f1;
    }
  }
  // Pieces claim labels in order of how sure they are; a label already held by an
  // overlapping piece goes to the claimant's next choice, else its frames are labelled singly.
  {
    std::vector<std::pair<double, size_t>> order;
    for (size_t u = 0; u < pieces.size(); ++u) {
      size_t best = 0;
      for (const auto& [l, n] : pieces[u].votes) best = std::max(best, n);
      const size_t vis = pieces[u].vis;
      if (vis) order.push_back({static_cast<double>(best) / vis + 1e-7 * vis, u});
    }
    std::sort(order.rbegin(), order.rend());
    std::vector<std::vector<uint8_t>> held(kJoints, std::vector<uint8_t>(in.frames, 0));
    for (const auto& [conf, u] : order) {
      Piece& pc = pieces[u];
      std::vector<std::pair<size_t, int>> cand;
      for (const auto& [l, n] : pc.votes) cand.push_back({n, l});
      std::sort(cand.rbegin(), cand.rend());
      const TrackPoints& src = in.markers[pc.track].p;
      for (const auto& [n, l] : cand) {
        if (static_cast<double>(n) < 0.3 * pc.vis) break;
        bool clash = false;
        for (size_t f = pc.f0; f < pc.f1 && !clash; ++f) clash = finite(src[f]) && held[l][f];
        if (clash) continue;
        // Take it only if the piece mostly agrees, or it is the best remaining explanation.
        if (static_cast<double>(n) >= opt.min_agreement * pc.vis || l == cand.front().second || n >= 0.5 * pc.vis) {
          pc.choice = l;
          for (size_t f = pc.f0; f < pc.f1; ++f)
            if (finite(src[f])) held[l][f] = 1;
        }
        break;
      }
    }
  }
  for (size_t i = 0; i < in.markers.size(); ++i) {
    if (slot[i] == SIZE_MAX) {
      rest.push_back(in.markers[i]);
      continue;
    }
    const auto& src = in.markers[i];
    const auto& jm = jumps[slot[i]];
    MarkerTrack left_over{src.name, false, TrackPoints(in.frames)};
    bool any_left = false;
    int track_label = -2;  // the one label of all its pieces; -1 when they differ or one is split
    for (size_t u = first_piece[i]; u < pieces.size() && pieces[u].track == i; ++u) track_label = track_label == -2 || track_label == pieces[u].choice ? pieces[u].choice : -1;
    for (size_t f = src.p.first_stored(); f < src.p.end_stored(); ++f) {
      if (!finite(src.p[f])) continue;
      const Piece& pc = pieces[first_piece[i] + static_cast<size_t>(std::upper_bound(jm.begin(), jm.end(), f) - jm.begin())];
      const int l = pc.choice >= 0 ? pc.choice : label_at(i, f);  // f is a frame it was seen in: inside its span
      if (l >= 0 && !finite(labelled[l].p[f])) {
        labelled[l].p.set(f, src.p[f]);
      } else {
        if (l >= 0) res.unresolved.push_back(f);  // two tracks claim one joint
        left_over.p.set(f, src.p[f]);
        any_left = true;
      }
    }
    res.track_label[src.name] = track_label >= 0 ? joint_name(track_label) : "";
    if (any_left) rest.push_back(std::move(left_over));
  }
  std::sort(res.unresolved.begin(), res.unresolved.end());
  res.unresolved.erase(std::unique(res.unresolved.begin(), res.unresolved.end()), res.unresolved.end());
  out.markers.clear();
  for (auto& l : labelled) out.markers.push_back(std::move(l));
  for (auto& r : rest) out.markers.push_back(std::move(r));
  out.meta["labelled_by"] = "fingertrack label (hand model " + std::to_string(best_len).substr(0, 5) + " m)";
  res.take = std::move(out);
  return res;
}

}  // namespace ft::train
