#include "fingertrack/runtime/solve.h"

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <cmath>
#include <optional>
#include <stdexcept>

#include "fingertrack/core/features.h"
#include "fingertrack/core/label_filter.h"
#include "fingertrack/runtime/lagged_tracker.h"

namespace ft {

TakeCloud::TakeCloud(const Take& take, const RigidBodyTrack& body) : take_(take), body_(body), alive_(take) {}

FrameInput TakeCloud::at(size_t f) {
  xyz_.clear();
  track_.clear();
  for (size_t i : alive_.at(f))
    if (const Vec3& p = take_.markers[i].p[f]; finite(p)) {
      xyz_.insert(xyz_.end(), {float(p.x()), float(p.y()), float(p.z())});
      track_.push_back(i);
    }
  return FrameInput{take_.start_time + f / take_.rate, body_.valid[f] != 0, body_.world_T_body[f], xyz_.data(), static_cast<int>(track_.size())};
}

std::vector<std::array<Vec3, 5>> five_tip_frames(const Take& t, const RigidBodyTrack& body, const Pose& body_T_hand) {
  std::vector<std::array<Vec3, 5>> out;
  AliveTracks tracks(t);
  std::array<Vec3, 5> tips;
  for (size_t f = 0; f < t.frames; ++f) {
    const auto& alive = tracks.at(f);
    if (!body.valid[f]) continue;
    const Pose h = (body.world_T_body[f] * body_T_hand).inverse();
    int n = 0;
    for (size_t i : alive)
      if (finite(t.markers[i].p[f]) && n++ < 5) tips[n - 1] = h * t.markers[i].p[f];
    if (n == 5) out.push_back(tips);
  }
  return out;
}

double take_scale(const std::vector<std::array<Vec3, 5>>& frames) {
  std::vector<double> radii;
  radii.reserve(frames.size());
  for (const auto& tips : frames) {
    double r = 0;
    for (const auto& p : tips) r = std::max(r, p.norm());
    radii.push_back(r);
  }
  return hand_scale_from_radii(radii);
}

SideDecision detect_take_side(const Take& take, const RigidBodyTrack& body, const ModelBundle& bundle, const TrackerConfig& cfg) {
  // decide_side runs the take twice (as either hand), each pass in frame order from frame 0.
  std::optional<TakeCloud> cloud;
  return decide_side(
      bundle, cfg, take.frames,
      [&](size_t f) {
        if (f == 0) cloud.emplace(take, body);
        return cloud->at(f);
      },
      static_cast<size_t>(std::max(1.0, take.rate)));
}

std::vector<GivenTip> tips_from_track_life(const Take& take, const std::vector<uint8_t>& perms, const std::vector<std::array<int32_t, 5>>& track_ids) {
  const size_t n = std::min(perms.size(), track_ids.size());
  const auto& P = permutations();
  // The take's track each finger holds in frame t (-1: none).
  auto of_finger = [&](size_t t, int finger) -> int32_t {
    for (int k = 0; k < 5; ++k)
      if (P[perms[t]][k] == finger) return track_ids[t][k];
    return -1;
  };
  auto held = [&](size_t t, int32_t id) {
    for (int k = 0; k < 5; ++k)
      if (track_ids[t][k] == id) return true;
    return false;
  };
  auto visible = [&](size_t t, int32_t id) { return id >= 0 && static_cast<size_t>(id) < take.markers.size() && finite(take.markers[id].p[t]); };
  // How many frames, from frame t on in direction dir (at most room), the finger may take track
  // id: those in which it is in view and no track holds it, if the finger holds it, in the
  // frames on the other side of t (up to three times as many), for at least as many; else 0.
  auto fill_length = [&](int finger, int32_t id, ptrdiff_t t, ptrdiff_t dir, ptrdiff_t room) -> ptrdiff_t {
    ptrdiff_t want = 0;
    while (want < room && visible(static_cast<size_t>(t + dir * want), id) && !held(static_cast<size_t>(t + dir * want), id)) ++want;
    ptrdiff_t with = 0;
    for (ptrdiff_t k = 1, u = t - dir; k <= 3 * want && with < want && u >= 0 && u < static_cast<ptrdiff_t>(n); ++k, u -= dir)
      with += of_finger(static_cast<size_t>(u), finger) == id;
    return with >= want ? want : 0;
  };
  std::vector<GivenTip> out;
  for (int finger = 0; finger < 5; ++finger) {
    for (size_t s = 0; s < n;) {
      if (of_finger(s, finger) >= 0) {
        ++s;
        continue;
      }
      size_t e = s;
      while (e < n && of_finger(e, finger) < 0) ++e;
      // [s, e): the finger has no marker. Back from the end, the track it takes next (the
      // tracks took it after weighing it: a doubted newcomer that proved itself, the tip that
      // came back while a ghost held its place); then the track it had before, on while
      // nobody holds it. Each only where the finger's life with the track supports it: a
      // ghost that the tracks doubted and then took for a moment is not given the frames it
      // was doubted in (simulated hard cases: without the rule, the frames in which a finger
      // took a marker while its own was hidden 68 -> 141).
      size_t b = e;
      if (e < n) {
        const int32_t id = of_finger(e, finger);
        b = e - static_cast<size_t>(fill_length(finger, id, static_cast<ptrdiff_t>(e) - 1, -1, static_cast<ptrdiff_t>(e - s)));
        for (size_t t = b; t < e; ++t) out.push_back({t, finger, id});
      }
      if (s > 0) {
        const int32_t id = of_finger(s - 1, finger);
        const size_t a = s + static_cast<size_t>(fill_length(finger, id, static_cast<ptrdiff_t>(s), 1, static_cast<ptrdiff_t>(b - s)));
        for (size_t t = s; t < a; ++t) out.push_back({t, finger, id});
      }
      s = e;
    }
  }
  std::sort(out.begin(), out.end(), [](const GivenTip& x, const GivenTip& y) { return x.frame != y.frame ? x.frame < y.frame : x.track != y.track ? x.track < y.track : x.finger < y.finger; });
  // A track that two fingers' lives claim in one frame goes to neither.
  std::vector<GivenTip> kept;
  for (size_t i = 0, j; i < out.size(); i = j) {
    for (j = i + 1; j < out.size() && out[j].frame == out[i].frame && out[j].track == out[i].track;) ++j;
    if (j == i + 1) kept.push_back(out[i]);
  }
  std::sort(kept.begin(), kept.end(), [](const GivenTip& x, const GivenTip& y) { return x.frame != y.frame ? x.frame < y.frame : x.finger < y.finger; });
  return kept;
}

SolveSummary solve_take(const Take& in, const RigidBodyTrack& body, std::shared_ptr<const TrackerModel> model, const SolveOptions& opt,
                        const std::function<void(const SolvedFrame&)>& sink, const std::function<void(const char*, size_t)>& progress) {
  if (opt.label_lag_s > 0 && !opt.online) throw std::invalid_argument("a label lag applies to online labels: without it the labels already use the whole take");
  if (body.world_T_body.size() < in.frames || body.valid.size() < in.frames)
    throw std::invalid_argument("the rigid body '" + body.name + "' has fewer frames than the take");
  if (!model) throw std::invalid_argument("solve_take: no model");
  const auto& cfg = opt.tracker;
  SolveSummary sum;
  sum.frames = in.frames;
  FrameOutput fo;
  auto step = [&](const char* pass, size_t f) {
    if (progress && (f & 1023) == 0) progress(pass, f);
  };
  // Offline: a first pass records what each frame told the label filter; the labels the whole
  // take supports best (Viterbi over the 120 labellings) then drive the second pass. With a
  // label lag the online labels come from the same first pass: the fixed-lag sequence that
  // serve --label-lag gives (LaggedTracker).
  const bool lagged = opt.online && opt.label_lag_s > 0;
  const bool fill = !opt.online && opt.fill_from_track_life;
  // The doubt of newcomers makes the tracks, so both passes of the whole take use its own.
  TrackerConfig tracks_cfg = cfg;
  if (!opt.online) tracks_cfg.doubt_newcomer_s = cfg.whole_take_doubt_newcomer_s;
  std::vector<uint8_t> perms;
  std::vector<float> margins;
  std::vector<std::array<int32_t, 5>> track_ids;  // the take's track each tracker track held, per frame (whole take)
  std::vector<GivenTip> given;
  if (!opt.online || lagged) {
    std::vector<LabelStep> steps(in.frames);
    TakeCloud cloud(in, body);
    // The tracks do not depend on the swap model (only the label filter reads it), so the first
    // pass of the whole-take labels may use the offline one and the second pass keeps its tracks.
    TrackerConfig first_cfg = tracks_cfg;
    if (!lagged) first_cfg.swap_sd = cfg.whole_take_swap_sd;
    Tracker first(model, first_cfg);
    if (fill) track_ids.resize(in.frames);
    const auto t0 = std::chrono::steady_clock::now();
    for (size_t f = 0; f < in.frames; ++f) {
      step(lagged ? "first pass (label lag)" : "first pass (whole-take labels)", f);
      first.process_labels(cloud.at(f), fo);  // the steps are all it needs
      steps[f] = first.last_label_step();
      if (fill) {
        const auto& mk = first.last_marker_of_track();
        for (int k = 0; k < 5; ++k) track_ids[f][k] = mk[k] >= 0 ? static_cast<int32_t>(cloud.tracks()[static_cast<size_t>(mk[k])]) : -1;
      }
    }
    if (lagged) {
      // The lag in frames as the live tracker takes it.
      const int lag = LaggedTracker::frames_for(opt.label_lag_s, in.rate, static_cast<int>(in.frames));
      label_fixed_lag(cfg.labels, steps, lag, perms);
    } else {
      label_viterbi(cfg.whole_take_labels, steps, perms, margins);
      if (fill) given = tips_from_track_life(in, perms, track_ids);
      track_ids = {};
    }
    sum.tracker_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  Tracker tracker(model, tracks_cfg);
  TakeCloud cloud(in, body);
  size_t next_given = 0;
  std::array<int, 5> tips_given;
  BoneSpread bones(static_cast<size_t>(std::max(1.0, std::round(in.rate))));
  for (size_t f = 0; f < in.frames; ++f) {
    step(opt.online && !lagged ? "tracking" : "second pass", f);
    const FrameInput fi = cloud.at(f);
    const auto t0 = std::chrono::steady_clock::now();
    if (opt.online && !lagged) {
      tracker.process(fi, fo);
    } else {
      tips_given.fill(-1);
      bool any_given = false;
      for (; next_given < given.size() && given[next_given].frame == f; ++next_given) {
        // The take's track as this frame's input marker.
        const auto tr = cloud.tracks();
        const auto at = std::find(tr.begin(), tr.end(), given[next_given].track);
        if (at != tr.end()) tips_given[given[next_given].finger] = static_cast<int>(at - tr.begin()), any_given = true;
      }
      if (any_given) tracker.process_labelled(fi, perms[f], tips_given, fo);
      else tracker.process_labelled(fi, perms[f], fo);
      // Where the whole take fits another labelling almost as well, say so.
      if (!lagged && margins[f] < opt.ambiguous_margin && !(fo.flags & kFlagNotInitialised)) fo.flags |= kFlagAmbiguous;
    }
    sum.tracker_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    for (int b = 0; b < kTrackerFlags; ++b) sum.flag_count[b] += (fo.flags >> b) & 1;
    bones.add(fo);
    sink(SolvedFrame{f, fi, fo, cloud.tracks()});
  }
  sum.bone_spread = bones.median(&sum.bone_stretches);
  return sum;
}

}  // namespace ft
