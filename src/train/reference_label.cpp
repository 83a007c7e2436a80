#include "fingertrack/train/reference_label.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <set>
#include <stdexcept>

#include "fingertrack/core/alive_tracks.h"
#include "fingertrack/core/assignment.h"
#include "fingertrack/core/rigid.h"

namespace ft::train {

namespace {
const RigidBodyTrack& find_body(const Take& t, const std::string& body) {
  return t.rigid_bodies[t.rigid_body_index(body)];
}
}  // namespace

Reference reference_from_frame(const Take& t, size_t frame, const std::string& body, double radius) {
  const auto& b = find_body(t, body);
  if (frame >= t.frames || !b.valid[frame])
    throw std::invalid_argument("reference frame " + std::to_string(frame) + ": the rigid body '" + body + "' is not tracked there");
  const auto own = rigid_body_markers(t, b.name);
  const Pose body_T_world = b.world_T_body[frame].inverse();
  Reference r;
  for (size_t i = 0; i < t.markers.size(); ++i) {
    const auto& m = t.markers[i];
    if (!m.labelled || own[i] || !finite(m.p[frame])) continue;
    const Vec3 p = body_T_world * m.p[frame];
    if (p.norm() <= radius) r[m.name] = p;
  }
  if (r.empty()) throw std::invalid_argument("reference frame " + std::to_string(frame) + ": no labelled marker within " + std::to_string(radius) + " m of the rigid body");
  return r;
}

size_t best_reference_frame(const Take& t, const std::string& body, size_t frames) {
  const size_t b = t.rigid_body_index(body);
  size_t best = 0, most = 0;
  for (size_t f = 0; f < std::min(frames, t.frames); ++f) {
    if (!t.rigid_bodies[b].valid[f]) continue;
    size_t n = 0;
    for (const auto& m : t.markers) n += m.labelled && finite(m.p[f]);
    if (n > most) most = n, best = f;
  }
  return best;
}

Take strip_labels(const Take& recorded, std::map<std::string, std::string>* truth, double swap_within, std::vector<sim::TrajectorySwap>* swaps) {
  const auto own = rigid_body_markers(recorded);
  // The capture system's swaps first: its trajectories carry on across them.
  std::optional<Take> swapped;
  if (swap_within > 0) {
    swapped.emplace(recorded);
    std::vector<size_t> among;
    for (size_t i = 0; i < recorded.markers.size(); ++i)
      if (!own[i]) among.push_back(i);
    auto ev = sim::swap_at_close_approaches(*swapped, among, swap_within);
    if (swaps) *swaps = std::move(ev);
  } else if (swaps) {
    swaps->clear();
  }
  const Take& in = swapped ? *swapped : recorded;
  Take out = in.empty_like();  // everything but the markers, rebuilt below
  out.rigid_bodies = in.rigid_bodies;
  out.source = in.source;
  out.format = in.format;
  int next = 1;
  for (size_t i = 0; i < in.markers.size(); ++i) {
    const auto& m = in.markers[i];
    if (own[i]) {
      out.markers.push_back(m);  // the rigid body's markers stay as they are
      continue;
    }
    size_t f = 0;
    while (f < in.frames) {
      while (f < in.frames && !finite(m.p[f])) ++f;
      if (f >= in.frames) break;
      MarkerTrack t{"Unlabeled:" + std::to_string(next++), false, TrackPoints(in.frames)};
      while (f < in.frames && finite(m.p[f])) t.p.set(f, m.p[f]), ++f;
      if (truth) (*truth)[t.name] = m.name;
      out.markers.push_back(std::move(t));
    }
  }
  out.meta["labels_stripped"] = "1";
  return out;
}

Anchors reference_anchors(const Take& t, const Reference& ref, size_t first, size_t count, double nearness) {
  const size_t end = count > t.frames - std::min(first, t.frames) ? t.frames : first + count;
  std::vector<const MarkerTrack*> tr;
  std::vector<std::string> names;
  for (const auto& [n, p] : ref)
    if (const auto i = t.find_marker(n)) tr.push_back(&t.markers[*i]), names.push_back(n);
  Anchors out;
  for (size_t a = 0; a < tr.size(); ++a) {
    double best = std::numeric_limits<double>::infinity(), best_mean = 0, best_sd = 0;
    size_t arg = a;
    for (size_t b = 0; b < tr.size(); ++b) {
      if (b == a) continue;
      double s = 0, s2 = 0;
      size_t n = 0, vis = 0;
      for (size_t f = first; f < end; ++f) {
        vis += finite(tr[a]->p[f]);
        if (!finite(tr[a]->p[f]) || !finite(tr[b]->p[f])) continue;
        const double d = (tr[a]->p[f] - tr[b]->p[f]).norm();
        s += d, s2 += d * d, ++n;
      }
      if (n < 10 || n < vis / 2) continue;
      const double sd = std::sqrt(std::max(0.0, s2 / n - (s / n) * (s / n)));
      const double score = sd + nearness * s / n;
      if (score < best) best = score, best_sd = sd, best_mean = s / n, arg = b;
    }
    if (arg != a) out[names[a]] = {names[arg], best_mean, best_sd};
  }
  return out;
}

ReferenceLabelResult label_by_reference(const Take& in, const Reference& ref, const ReferenceLabelOptions& opt, const Anchors& anchors) {
  const auto& body = find_body(in, opt.body);
  std::vector<std::string> names;
  std::vector<Vec3> ref_p;
  for (const auto& [n, p] : ref) names.push_back(n), ref_p.push_back(p);
  const int nl = static_cast<int>(names.size());
  const std::vector<size_t> tracks = unlabelled_tracks(in);
  // A track is followed as one marker only between the frames where it jumped (a capture
  // system's swap): its pieces. piece(k, f): the piece of track k at frame f, numbered over all.
  const auto jumps = trajectory_jumps(in, tracks, body);
  std::vector<int> piece_base(tracks.size() + 1, 0);
  for (size_t k = 0; k < tracks.size(); ++k) piece_base[k + 1] = piece_base[k] + 1 + static_cast<int>(jumps[k].size());
  auto piece = [&](size_t k, size_t f) { return piece_base[k] + static_cast<int>(std::upper_bound(jumps[k].begin(), jumps[k].end(), f) - jumps[k].begin()); };

  // Per label: last two positions in the body frame, frames since seen, the piece of track it was on.
  struct State {
    Vec3 p1, p0;  // last and the one before
    int age = 1 << 20, seen = 0;
    int track = -1;
  };
  std::vector<State> st(nl);
  for (int l = 0; l < nl; ++l) st[l].p1 = ref_p[l];
  // Anchor of each label (index) and the label's last offset from it, body frame.
  std::vector<int> anchor(nl, -1);
  std::vector<Vec3> offset(nl, Vec3::Zero());
  std::vector<double> a_mean(nl, 0), a_sd(nl, 0);
  for (int l = 0; l < nl; ++l)
    if (const auto it = anchors.find(names[l]); it != anchors.end()) {
      const auto k = std::find(names.begin(), names.end(), it->second.label);
      if (k == names.end()) continue;
      anchor[l] = static_cast<int>(k - names.begin());
      offset[l] = ref_p[l] - ref_p[anchor[l]];
      a_mean[l] = it->second.mean;
      a_sd[l] = std::max(it->second.sd, 0.002);
    }
  // frame_label[f][k]: the label (index) given to track k's point at frame f, -1 none.
  std::vector<std::vector<int>> given(in.frames);
  ReferenceLabelResult res;
  std::vector<int> cand_track, cand_piece;
  std::vector<Vec3> cand;
  std::vector<double> cost;
  constexpr double kInf = 1e9;
  for (size_t f = 0; f < in.frames; ++f) {
    given[f].assign(tracks.size(), -1);
    if (!body.valid[f]) {
      for (auto& s : st) ++s.age;
      continue;
    }
    const Pose body_T_world = body.world_T_body[f].inverse();
    cand.clear();
    cand_track.clear();
    cand_piece.clear();
    for (size_t k = 0; k < tracks.size(); ++k) {
      const Vec3& p = in.markers[tracks[k]].p[f];
      if (!finite(p)) continue;
      cand.push_back(body_T_world * p);
      cand_track.push_back(static_cast<int>(k));
      cand_piece.push_back(piece(k, f));
    }
    const int nc = static_cast<int>(cand.size());
    cost.assign(static_cast<size_t>(nl) * nc, kInf);
    std::vector<double> gate(nl);
    for (int l = 0; l < nl; ++l) {
      const auto& s = st[l];
      // Prediction: constant velocity over one frame while followed, else the last position
      // (or the reference) with a gate that widens while the label is unseen.
      Vec3 pred = s.age == 0 && s.seen >= 2 ? Vec3(2 * s.p1 - s.p0) : s.p1;
      // Unseen: where its anchor (the marker it keeps its distance to) says it is.
      if (s.age > 0 && anchor[l] >= 0 && st[anchor[l]].age == 0) pred = st[anchor[l]].p1 + offset[l];
      gate[l] = std::min(opt.max_gate, opt.gate + opt.gate_growth * std::min(s.age, 1000));
      for (int c = 0; c < nc; ++c) {
        double d = (cand[c] - pred).norm();
        if (anchor[l] >= 0 && st[anchor[l]].age == 0) {
          // Found again: it must also keep its usual distance to its anchor (a finger's two
          // markers keep theirs; a neighbouring finger's tip does not).
          const double dev = std::abs((cand[c] - st[anchor[l]].p1).norm() - a_mean[l]) / a_sd[l];
          d = 0.5 * d + 0.004 * dev;
        }
        if (s.track >= 0 && cand_piece[c] == s.track) d *= 0.5;  // the same track, not jumped since: the same marker
        if (d <= gate[l]) cost[static_cast<size_t>(l) * nc + c] = d / gate[l];
      }
    }
    const auto a = hungarian(cost, nl, nc, 1.0);
    bool ambiguous = false;
    std::vector<int> owner(nc, -1);
    for (int l = 0; l < nl; ++l) {
      auto& s = st[l];
      const int c = a[l];
      if (c < 0 || cost[static_cast<size_t>(l) * nc + c] >= 1.0) {
        ++s.age;
        continue;
      }
      // A rival within the ambiguity factor that is not the same track: flag the frame.
      const double best = cost[static_cast<size_t>(l) * nc + c];
      for (int o = 0; o < nc; ++o)
        if (o != c && cost[static_cast<size_t>(l) * nc + o] < std::max(best * opt.ambiguity, 0.15) && cand_piece[o] != s.track) ambiguous = true;
      owner[c] = l;
      s.p0 = s.age == 0 ? s.p1 : cand[c];
      s.p1 = cand[c];
      s.seen = s.age == 0 ? s.seen + 1 : 1;
      s.age = 0;
      s.track = cand_piece[c];
      given[f][static_cast<size_t>(cand_track[c])] = l;
    }
    for (int l = 0; l < nl; ++l)
      if (st[l].age == 0 && anchor[l] >= 0 && st[anchor[l]].age == 0) offset[l] = st[l].p1 - st[anchor[l]].p1;
    if (ambiguous) res.unresolved.push_back(f);
  }

  // Each piece of a track takes the label most of its frames got; a piece that disagrees with
  // itself is labelled frame by frame.
  res.take = in;
  res.take.markers.clear();
  std::vector<MarkerTrack> out(nl);
  for (int l = 0; l < nl; ++l) out[l] = {names[l], true, TrackPoints(in.frames)};
  for (const auto& m : in.markers)
    if (m.labelled) res.take.markers.push_back(m);
  std::vector<MarkerTrack> leftover;
  for (size_t k = 0; k < tracks.size(); ++k) {
    const auto& m = in.markers[tracks[k]];
    MarkerTrack rest{m.name, false, TrackPoints(in.frames)};
    bool any_rest = false;
    int track_label = -2;  // the one label of all its pieces; -1 when they differ or one is split
    for (size_t j = 0, f0 = m.p.first_stored(); j <= jumps[k].size(); ++j) {
      const size_t f1 = j < jumps[k].size() ? jumps[k][j] : m.p.end_stored();
      std::vector<size_t> votes(nl + 1, 0);
      size_t n = 0;
      for (size_t f = f0; f < f1; ++f)
        if (finite(m.p[f])) ++n, ++votes[given[f][k] + 1];
      const size_t best = static_cast<size_t>(std::max_element(votes.begin() + 1, votes.end()) - votes.begin());
      const bool whole = n && votes[best] >= opt.min_agreement * n;
      for (size_t f = f0; f < f1; ++f) {
        if (!finite(m.p[f])) continue;
        const int l = whole ? static_cast<int>(best) - 1 : given[f][k];
        if (l >= 0 && !finite(out[l].p[f])) out[l].p.set(f, m.p[f]);
        else rest.p.set(f, m.p[f]), any_rest = true;
      }
      const int pl = whole ? static_cast<int>(best) - 1 : -1;
      track_label = track_label == -2 || track_label == pl ? pl : -1;
      f0 = f1;
    }
    res.track_label[m.name] = track_label >= 0 ? names[static_cast<size_t>(track_label)] : "";
    if (any_rest) leftover.push_back(std::move(rest));  // nothing recorded is dropped
  }
  for (auto& t : out) res.take.markers.push_back(std::move(t));
  for (auto& t : leftover) res.take.markers.push_back(std::move(t));
  res.take.meta["labelled_by"] = "fingertrack label --reference";
  return res;
}

}  // namespace ft::train
