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

std::vector<int32_t> continued_tracks(const Take& take, const RigidBodyTrack& body, double max_gap_s, double max_apart_m) {
  const size_t m = take.markers.size();
  std::vector<int32_t> next(m, -1);
  const size_t gap = static_cast<size_t>(std::max(0.0, std::floor(max_gap_s * take.rate + 1e-9)));
  const double apart2 = max_apart_m * max_apart_m;
  // Each unlabelled track's ends, in the rigid body's frame (where the body was tracked).
  struct End {
    size_t first, last;
    Vec3 p_first, p_last;
    bool ok_first, ok_last;
  };
  std::vector<End> ends(m);
  std::vector<size_t> by_first;
  auto in_body = [&](size_t i, size_t f, Vec3& p) {
    if (f >= body.valid.size() || !body.valid[f]) return false;
    p = body.world_T_body[f].inverse() * take.markers[i].p[f];
    return true;
  };
  for (size_t i = 0; i < m; ++i) {
    const auto& tp = take.markers[i].p;
    if (take.markers[i].labelled || !tp.stored()) continue;
    size_t f0 = tp.first_stored(), f1 = tp.end_stored();
    while (f0 < f1 && !finite(tp[f0])) ++f0;
    while (f1 > f0 && !finite(tp[f1 - 1])) --f1;
    if (f0 >= f1) continue;
    End& e = ends[i];
    e.first = f0, e.last = f1 - 1;
    e.ok_first = in_body(i, f0, e.p_first), e.ok_last = in_body(i, f1 - 1, e.p_last);
    by_first.push_back(i);
  }
  std::sort(by_first.begin(), by_first.end(), [&](size_t x, size_t y) { return ends[x].first < ends[y].first; });
  // Candidate pairs: j starts after i ended, within the gap, near where i ended.
  std::vector<int> partners_out(m, 0), partners_in(m, 0);
  std::vector<std::pair<size_t, size_t>> pairs;
  for (size_t i : by_first) {
    const End& a = ends[i];
    if (!a.ok_last) continue;
    auto lo = std::lower_bound(by_first.begin(), by_first.end(), a.last + 1, [&](size_t x, size_t f) { return ends[x].first < f; });
    for (auto it = lo; it != by_first.end() && ends[*it].first <= a.last + 1 + gap; ++it) {
      const End& b = ends[*it];
      if (!b.ok_first || (b.p_first - a.p_last).squaredNorm() > apart2) continue;
      pairs.emplace_back(i, *it);
      ++partners_out[i], ++partners_in[*it];
    }
  }
  for (const auto& [i, j] : pairs)
    if (partners_out[i] == 1 && partners_in[j] == 1) next[i] = static_cast<int32_t>(j);
  return next;
}

std::vector<GivenTip> tips_from_track_life(const Take& take, const std::vector<uint8_t>& perms, const std::vector<std::array<int32_t, 5>>& track_ids,
                                           const std::vector<int32_t>& next) {
  const size_t n = std::min(perms.size(), track_ids.size());
  const auto& P = permutations();
  // Lives: chains of the take's tracks that continue one another (each track alone without next).
  const size_t m = take.markers.size();
  std::vector<int32_t> life_of(m, -1);
  std::vector<std::vector<int32_t>> members;  // per life, its tracks in time order
  {
    std::vector<char> has_prev(m, 0);
    for (size_t i = 0; i < next.size() && i < m; ++i)
      if (next[i] >= 0 && static_cast<size_t>(next[i]) < m) has_prev[static_cast<size_t>(next[i])] = 1;
    for (size_t i = 0; i < m; ++i) {
      if (has_prev[i] || life_of[i] >= 0) continue;
      const auto l = static_cast<int32_t>(members.size());
      members.emplace_back();
      for (int32_t j = static_cast<int32_t>(i); j >= 0 && life_of[static_cast<size_t>(j)] < 0;
           j = static_cast<size_t>(j) < next.size() ? next[static_cast<size_t>(j)] : -1) {
        life_of[static_cast<size_t>(j)] = l;
        members.back().push_back(j);
      }
    }
  }
  auto life = [&](int32_t id) { return id >= 0 && static_cast<size_t>(id) < m ? life_of[static_cast<size_t>(id)] : -1; };
  auto visible_id = [&](size_t t, int32_t id) { return id >= 0 && static_cast<size_t>(id) < m && finite(take.markers[id].p[t]); };
  // The life's track in view in frame t (-1: none), and whether t lies in a gap between two of
  // its tracks (a gap the system's tracks have inside themselves is no such gap).
  auto member_at = [&](int32_t l, size_t t) -> int32_t {
    for (int32_t id : members[static_cast<size_t>(l)])
      if (visible_id(t, id)) return id;
    return -1;
  };
  auto between = [&](int32_t l, size_t t) {
    const auto& mb = members[static_cast<size_t>(l)];
    for (size_t q = 0; q + 1 < mb.size(); ++q) {
      const auto& a = take.markers[static_cast<size_t>(mb[q])].p;
      const auto& b = take.markers[static_cast<size_t>(mb[q + 1])].p;
      if (t >= a.end_stored() && t < b.first_stored()) return true;
    }
    return false;
  };
  // The take's track each finger holds in frame t (-1: none); the fills of one round are
  // holdings in the next.
  std::vector<std::array<int32_t, 5>> holds(n);
  for (size_t t = 0; t < n; ++t)
    for (int k = 0; k < 5; ++k) holds[t][P[perms[t]][k]] = track_ids[t][k];
  auto of_finger = [&](size_t t, int finger) { return life(holds[t][finger]); };
  auto held = [&](size_t t, int32_t l) {
    for (int f = 0; f < 5; ++f)
      if (life(holds[t][f]) == l) return true;
    return false;
  };
  // How many frames, from frame t on in direction dir (at most room), the finger may take life
  // l: those in which its next track is in view (after the gap between two of its tracks that
  // t may lie in) and nobody holds it, if the finger holds the life, in the frames on the other
  // side of t (up to three times as many as it would be given), for at least as many; else 0.
  // One track at a time: each track's frames need the support of what the finger already
  // holds, as for a track alone, and a round's fill is the next round's support.
  auto fill_length = [&](int finger, int32_t l, ptrdiff_t t, ptrdiff_t dir, ptrdiff_t room) -> ptrdiff_t {
    if (l < 0) return 0;
    ptrdiff_t walk = 0, give = 0;
    while (walk < room) {
      const auto u = static_cast<size_t>(t + dir * walk);
      if (held(u, l)) break;
      if (member_at(l, u) >= 0) ++give;
      else if (give > 0 || !between(l, u)) break;  // one track of the life per round
      ++walk;
    }
    while (walk > 0 && member_at(l, static_cast<size_t>(t + dir * (walk - 1))) < 0) --walk;  // not ending in a gap
    ptrdiff_t with = 0;
    for (ptrdiff_t k = 1, u = t - dir; k <= 3 * give && with < give && u >= 0 && u < static_cast<ptrdiff_t>(n); ++k, u -= dir)
      with += of_finger(static_cast<size_t>(u), finger) == l;
    return with >= give ? walk : 0;
  };
  std::vector<GivenTip> all;
  // A fill of one track of a life supports the fill of the track before or after it in the
  // next round, until no round gives more (at most 64; 18 simulated fresh takes and a 60-minute
  // one needed one to four).
  for (int round = 0; round < 64; ++round) {
    std::vector<GivenTip> out;
    auto give = [&](size_t from, size_t to, int finger, int32_t l) {
      for (size_t t = from; t < to; ++t)
        if (const int32_t id = member_at(l, t); id >= 0) out.push_back({t, finger, id});
    };
    for (int finger = 0; finger < 5; ++finger) {
      for (size_t s = 0; s < n;) {
        if (holds[s][finger] >= 0) {
          ++s;
          continue;
        }
        size_t e = s;
        while (e < n && holds[e][finger] < 0) ++e;
        // [s, e): the finger has no marker. Back from the end, the life it takes next (the
        // tracks took it after weighing it: a doubted newcomer that proved itself, the tip that
        // came back while a ghost held its place); then the life it had before, on while
        // nobody holds it. Each only where the finger's life with the track supports it: a
        // ghost that the tracks doubted and then took for a moment is not given the frames it
        // was doubted in (simulated hard cases: without the rule, the frames in which a finger
        // took a marker while its own was hidden 68 -> 141).
        size_t b = e;
        if (e < n) {
          const int32_t l = of_finger(e, finger);
          b = e - static_cast<size_t>(fill_length(finger, l, static_cast<ptrdiff_t>(e) - 1, -1, static_cast<ptrdiff_t>(e - s)));
          give(b, e, finger, l);
        }
        if (s > 0) {
          const int32_t l = of_finger(s - 1, finger);
          const size_t a = s + static_cast<size_t>(fill_length(finger, l, static_cast<ptrdiff_t>(s), 1, static_cast<ptrdiff_t>(b - s)));
          give(s, a, finger, l);
        }
        s = e;
      }
    }
    std::sort(out.begin(), out.end(), [](const GivenTip& x, const GivenTip& y) { return x.frame != y.frame ? x.frame < y.frame : x.track != y.track ? x.track < y.track : x.finger < y.finger; });
    // A track that two fingers' lives claim in one frame goes to neither.
    size_t kept = 0;
    for (size_t i = 0, j; i < out.size(); i = j) {
      for (j = i + 1; j < out.size() && out[j].frame == out[i].frame && out[j].track == out[i].track;) ++j;
      if (j == i + 1) {
        holds[out[i].frame][out[i].finger] = out[i].track;
        all.push_back(out[i]);
        ++kept;
      }
    }
    if (kept == 0) break;
  }
  std::sort(all.begin(), all.end(), [](const GivenTip& x, const GivenTip& y) { return x.frame != y.frame ? x.frame < y.frame : x.finger < y.finger; });
  return all;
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
    // The tracks do not depend on the swap model or the reopening (only the label filter reads
    // them), so the first pass of the whole-take labels may use the offline ones and the second
    // pass keeps its tracks.
    TrackerConfig first_cfg = tracks_cfg;
    if (!lagged) first_cfg.swap_sd = cfg.whole_take_swap_sd, first_cfg.reopen_s = cfg.whole_take_reopen_s;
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
      if (fill) given = tips_from_track_life(in, perms, track_ids, continued_tracks(in, body));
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
