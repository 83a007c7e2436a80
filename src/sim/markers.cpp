#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <random>

#include "sim/artefact_model.h"
#include "fingertrack/core/rigid.h"
#include "fingertrack/sim/capture.h"

namespace ft::sim {

namespace {
constexpr double kDeg = M_PI / 180.0;


struct Segment {
  int source;  // marker index (0..19 hand, 20.. rigid body), -1 ghost
  size_t start, end;  // [start, end)
  std::vector<Vec3> p;
};
}  // namespace

Capture simulate_capture(const HandParams& h, const Motion& m, const CaptureOptions& opt, const SimProgress& progress) {
  std::mt19937_64 rng(opt.seed ^ 0x9e3779b97f4a7c15ULL);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> n01(0, 1);
  const size_t n = m.q.size();
  const double dt = 1.0 / m.rate;
  const auto joints = layout_joints(opt.layout);
  const size_t nb = h.body_markers.size();
  const size_t nsrc = kJoints + nb;

  Capture cap;
  Take& truth = cap.truth.points;
  truth.rate = m.rate;
  truth.frames = n;
  for (int j = 0; j < kJoints; ++j) truth.markers.push_back({"JC_" + joint_name(j), true, TrackPoints(n)});
  truth.markers.push_back({"JC_Wrist", true, TrackPoints(n)});
  for (int j = 0; j < kJoints; ++j) truth.markers.push_back({"TM_" + joint_name(j), true, TrackPoints(n)});
  // The canonical hand frame as three virtual points, so its pose survives any file.
  const std::array<std::pair<const char*, Vec3>, 3> frame_pts{
      {{"O", Vec3::Zero()}, {"X", Vec3(0.05, 0, 0)}, {"Y", Vec3(0, 0.05, 0)}}};
  for (const auto& [name, p] : frame_pts) truth.markers.push_back({std::string("HandFrame:") + name, true, TrackPoints(n)});
  RigidBodyTrack frame_body;
  frame_body.name = "HandFrame";
  frame_body.origin = "truth";
  for (const auto& [name, p] : frame_pts) frame_body.definition.push_back({name, p});
  frame_body.world_T_body = m.world_T_hand;
  frame_body.valid.assign(n, 1);
  frame_body.mean_error.assign(n, 0.0);
  truth.rigid_bodies.push_back(frame_body);

  // Clean world positions of every marker source.
  std::vector<std::array<Vec3, kJoints>> clean(n);
  std::vector<std::vector<Vec3>> body_clean(n, std::vector<Vec3>(nb));
  std::array<double, kJoints> wander{}, slide{};
  const double tau = 0.5, a = std::exp(-dt / tau), b = 0.0003 * opt.slide * std::sqrt(1 - a * a);
  HandState st;
  std::array<Vec3, kJoints> mk;
  std::vector<std::array<double, kJoints>> flex(n);
  for (size_t f = 0; f < n; ++f) {
    if (progress && f % 4096 == 0) progress("markers", f, n);
    forward_kinematics(h, m.q[f], st);
    for (int j = 0; j < kJoints; ++j) {
      wander[j] = a * wander[j] + b * n01(rng);
      const int d = flexion_dof(j);
      // Dorsal skin is drawn distally over a flexing joint.
      slide[j] = wander[j] + (d < 0 ? 0.0 : opt.slide * flexion_slide(m.q[f][d]));
      flex[f][j] = d < 0 ? 0.0 : std::max(0.0, m.q[f][d]);
    }
    skin_markers(h, st, slide, mk);
    const Pose& w = m.world_T_hand[f];
    for (int j = 0; j < kJoints; ++j) {
      clean[f][j] = w * mk[j];
      truth.markers[j].p.set(f, w * st.joint[j]);
      truth.markers[kJoints + 1 + j].p.set(f, clean[f][j]);
    }
    truth.markers[kJoints].p.set(f, w * st.wrist);
    for (size_t k = 0; k < frame_pts.size(); ++k) truth.markers[2 * kJoints + 1 + k].p.set(f, w * frame_pts[k].second);
    const Pose world_T_body = w * h.hand_T_body;
    for (size_t k = 0; k < nb; ++k) body_clean[f][k] = world_T_body * h.body_markers[k].p_body;
  }

  // Visibility: occlusion bursts, more frequent for flexed fingers and touching markers.
  std::vector<std::vector<uint8_t>> vis(nsrc, std::vector<uint8_t>(n, 1));
  std::vector<size_t> hidden_left(nsrc, 0);
  std::lognormal_distribution<double> burst(std::log(opt.occlusion_median), artefact_model::kBurstSigma);
  for (size_t f = 0; f < n; ++f) {
    if (progress && f % 4096 == 0) progress("occlusion", f, n);
    for (size_t s = 0; s < nsrc; ++s) {
      if (hidden_left[s] > 0) {
        vis[s][f] = 0;
        --hidden_left[s];
        continue;
      }
      double rate = opt.occlusion;
      if (s < static_cast<size_t>(kJoints)) {
        const int fi = joint_finger(static_cast<int>(s));
        double finger_flex = 0;
        for (int l = 0; l < 3; ++l) finger_flex += flex[f][joint_index(fi, l)];
        bool touching = false;
        for (int o = 0; o < kJoints && !touching; ++o)
          if (joint_finger(o) != fi && (clean[f][o] - clean[f][s]).norm() < 0.015) touching = true;
        rate *= 1.0 + 2.0 * finger_flex / (200 * kDeg) + (touching ? 3.0 : 0.0);
      } else {
        rate *= opt.body_occlusion;
      }
      if (u(rng) < rate * dt) {
        const size_t len = artefact_model::burst_frames(rng, burst, m.rate);
        vis[s][f] = 0;
        hidden_left[s] = len - 1;
      }
    }
  }

  // Noise: reconstruction error drifts as camera sets change, plus white jitter; one
  // slow process per marker source (ghosts share their anchor's). Total sd = opt.noise.
  const double sw = opt.noise * opt.noise_white_share;
  const double sc = opt.noise * std::sqrt(std::max(0.0, 1 - opt.noise_white_share * opt.noise_white_share));
  const double na = std::exp(-dt / std::max(opt.noise_tau, 1e-9)), nbn = sc * std::sqrt(1 - na * na);
  std::vector<std::vector<Vec3>> drift(nsrc, std::vector<Vec3>(n));
  for (size_t s = 0; s < nsrc; ++s) {
    Vec3 d = sc * Vec3(n01(rng), n01(rng), n01(rng));
    for (size_t f = 0; f < n; ++f) {
      d = na * d + nbn * Vec3(n01(rng), n01(rng), n01(rng));
      drift[s][f] = d;
    }
  }
  auto noisy_src = [&](const Vec3& p, size_t src, size_t f) {
    return Vec3(p + drift[src][f] + sw * Vec3(n01(rng), n01(rng), n01(rng)));
  };

  // Rigid body: Motive solves its pose from its own markers, so do we; the jitter follows.
  RigidBodyTrack body;
  body.name = "Hand";
  body.origin = "file";
  body.definition = h.body_markers;
  body.world_T_body.assign(n, Pose{});
  body.valid.assign(n, 0);
  body.mean_error.assign(n, kNaN);
  std::vector<std::vector<Vec3>> body_obs(nb, std::vector<Vec3>(n, nan_vec()));
  {
    std::vector<Vec3> pb, pw(nb);
    for (const auto& bm : h.body_markers) pb.push_back(bm.p_body);
    for (size_t f = 0; f < n; ++f) {
      if (progress && f % 4096 == 0) progress("rigid body", f, n);
      for (size_t k = 0; k < nb; ++k) {
        pw[k] = vis[kJoints + k][f] ? noisy_src(body_clean[f][k], kJoints + k, f) : nan_vec();
        body_obs[k][f] = pw[k];
      }
      const auto fit = fit_rigid(pb, pw);
      if (fit.ok) {
        body.world_T_body[f] = fit.world_T_body;
        body.valid[f] = 1;
        body.mean_error[f] = fit.rms;
      }
    }
  }

  // Hand markers and ghosts as segments.
  std::vector<Segment> segs;
  for (int j : joints) {
    size_t f = 0;
    while (f < n) {
      while (f < n && !vis[j][f]) ++f;
      if (f >= n) break;
      Segment s{j, f, f, {}};
      while (f < n && vis[j][f]) s.p.push_back(noisy_src(clean[f][j], static_cast<size_t>(j), f)), ++f;
      s.end = f;
      segs.push_back(std::move(s));
    }
  }
  std::lognormal_distribution<double> ghost_life(std::log(artefact_model::kMedianLife), artefact_model::kLifeSigma);
  for (size_t f = 0; f < n; ++f) {
    if (u(rng) >= opt.ghosts * dt) continue;
    // A reflection near a marker of the hand (a nail, a joint, the rigid body).
    const int anchor = joints[static_cast<size_t>(u(rng) * joints.size()) % joints.size()];
    const auto [offset, len] = artefact_model::draw(rng, u, n01, ghost_life, m.rate);
    Segment s{-1, f, std::min(n, f + len), {}};
    for (size_t g = s.start; g < s.end; ++g) s.p.push_back(noisy_src(clean[g][anchor] + offset, static_cast<size_t>(anchor), g));
    segs.push_back(std::move(s));
  }
  std::sort(segs.begin(), segs.end(), [](const Segment& x, const Segment& y) {
    return x.start != y.start ? x.start < y.start : x.source < y.source;
  });

  Take& t = cap.take;
  t.rate = m.rate;
  t.frames = n;
  t.format = "simulated";
  const bool cloud = opt.layout == Layout::Live5 || opt.unlabelled;
  int next_id = opt.first_id;
  if (!cloud) {
    for (int j : joints) {
      MarkerTrack tr{joint_name(j), true, TrackPoints(n)};
      for (const auto& s : segs)
        if (s.source == j)
          for (size_t g = s.start; g < s.end; ++g) tr.p.set(g, s.p[g - s.start]);
      cap.truth.labels[tr.name] = tr.name;
      t.markers.push_back(std::move(tr));
    }
  }
  for (const auto& s : segs) {
    if (!cloud && s.source >= 0) continue;
    MarkerTrack tr{"Unlabeled:" + std::to_string(next_id++), false, TrackPoints(n)};
    for (size_t g = s.start; g < s.end; ++g) tr.p.set(g, s.p[g - s.start]);
    cap.truth.labels[tr.name] = s.source >= 0 ? joint_name(s.source) : "ghost";
    t.markers.push_back(std::move(tr));
  }
  for (size_t k = 0; k < nb; ++k) {
    const std::string name = "Hand:" + h.body_markers[k].name;
    t.markers.push_back({name, true, body_obs[k]});
    cap.truth.labels[name] = "rigid:" + h.body_markers[k].name;
  }
  t.rigid_bodies.push_back(std::move(body));
  t.meta["layout"] = std::string(layout_name(opt.layout));
  t.meta["hand_side"] = std::string(side_name(h.side));

  cap.truth.dof_names.clear();
  for (int d = 0; d < kDof; ++d) cap.truth.dof_names.push_back(dof_name(d));
  cap.truth.dof.resize(n);
  for (size_t f = 0; f < n; ++f) cap.truth.dof[f].assign(m.q[f].begin(), m.q[f].end());
  cap.truth.hand_json = hand_to_json(h);
  nlohmann::json o;
  o["layout"] = layout_name(opt.layout);
  o["unlabelled"] = cloud;
  o["noise_m"] = opt.noise;
  o["noise_white_share"] = opt.noise_white_share;
  o["noise_tau_s"] = opt.noise_tau;
  o["occlusion_per_s"] = opt.occlusion;
  o["occlusion_median_s"] = opt.occlusion_median;
  o["ghosts_per_s"] = opt.ghosts;
  o["slide"] = opt.slide;
  o["seed"] = opt.seed;
  o["rate"] = m.rate;
  cap.truth.options_json = o.dump();
  return cap;
}

Synth synthesize(const SynthOptions& opt) {
  Synth s;
  std::mt19937_64 rng(opt.motion.seed);
  s.hand = sample_hand(rng, opt.population);
  if (opt.hand_seed) {
    std::mt19937_64 hr(opt.hand_seed);
    s.hand = sample_hand(hr, opt.population);
  }
  MotionOptions mo = opt.motion;
  mo.seed = rng();
  s.motion = generate_motion(s.hand, mo, opt.progress);
  CaptureOptions co = opt.capture;
  co.seed = rng();
  s.capture = simulate_capture(s.hand, s.motion, co, opt.progress);
  if (opt.hand_seed) s.capture.take.meta["person"] = "sim-hand-" + std::to_string(opt.hand_seed);
  return s;
}

}  // namespace ft::sim
