#include "fingertrack/train/label_audit.h"

#include <algorithm>
#include <array>
#include <optional>
#include <set>
#include <stdexcept>

#include "fingertrack/core/alive_tracks.h"
#include "fingertrack/core/rigid.h"
#include "fingertrack/core/topology.h"
#include "fingertrack/train/offline_label.h"
#include "fingertrack/train/reference_label.h"

namespace ft::train {

namespace {
// The take with its takeovers given back.
void give_back(Take& t, const std::vector<LabelTakeover>& takeovers) {
  for (const auto& k : takeovers)
    for (size_t f = k.from; f < k.to; ++f) {
      const Vec3 p = t.markers[k.track].p[f], q = t.markers[k.other].p[f];
      t.markers[k.track].p.set(f, q), t.markers[k.other].p.set(f, p);
    }
}
// The labelled markers an audit looks at: all but the rigid bodies' own (they are the frame, not labels to check).
std::vector<size_t> audited_markers(const Take& t) {
  const auto own = rigid_body_markers(t);
  std::vector<size_t> out;
  for (size_t i = 0; i < t.markers.size(); ++i)
    if (t.markers[i].labelled && !own[i]) out.push_back(i);
  return out;
}
}  // namespace

LabelAudit audit_labels(const Take& original, const std::string& body, std::optional<Side> side) {
  LabelAudit a;
  const auto& rb = original.rigid_bodies[original.rigid_body_index(body)];
  const std::vector<size_t> labelled = audited_markers(original);
  std::vector<size_t> cloud;
  for (size_t i = 0; i < original.markers.size(); ++i)
    if (!original.markers[i].labelled) cloud.push_back(i);
  a.markers = labelled.size();
  for (const auto& k : label_takeovers(original, labelled, cloud, rb, 0.005))
    a.takeovers.push_back({k.from, k.to, original.markers[k.track].name, original.markers[k.other].name, k.track, k.other});
  // The rest is looked for with the takeovers given back.
  std::optional<Take> given_back;
  if (!a.takeovers.empty()) give_back(given_back.emplace(original), a.takeovers);
  const Take& take = given_back ? *given_back : original;
  // Also across gaps of up to 0.25 s: labels exchanged as two markers hidden together come back,
  // together or one after the other (0.1 s until 2026-12-24: staggered returns then went unseen).
  const auto jumps = trajectory_jumps(take, labelled, rb, 0.005, static_cast<size_t>(0.25 * take.rate));
  for (size_t k = 0; k < labelled.size(); ++k)
    for (size_t f : jumps[k]) a.jumps.push_back({f, take.markers[labelled[k]].name});
  std::stable_sort(a.jumps.begin(), a.jumps.end(), [](const LabelJump& x, const LabelJump& y) { return x.frame < y.frame; });
  // A takeover's frames are disputed whatever a fresh labelling says: the label's own marker
  // was seen elsewhere.
  std::set<std::pair<size_t, std::string>> disputed;  // (frame, label): an observation disputed once however many say so
  for (const auto& k : a.takeovers)
    for (size_t f = k.from; f < k.to; ++f) {
      a.disputes.push_back({f, k.label, k.by, true});
      disputed.insert({f, k.label});
    }
  auto finish = [&] {
    a.disputed_observations = disputed.size();
    for (const auto& [f, label] : disputed)
      if (a.disputed.empty() || a.disputed.back() != f) a.disputed.push_back(f);
    std::stable_sort(a.disputes.begin(), a.disputes.end(), [](const DisputedLabel& x, const DisputedLabel& y) { return x.frame < y.frame; });
    return a;
  };
  if (a.jumps.empty()) {
    if (!a.takeovers.empty())
      for (size_t i : labelled)
        for (size_t f = 0; f < take.frames; ++f) a.observations += finite(take.markers[i].p[f]);
    return finish();
  }

  const Take stripped = strip_labels(take);
  // The hand model where it knows the layout (all 20 joints labelled, the side given), else by
  // reference. The stripped cloud's tracks are the take's visible runs, which both labellers
  // follow only between their jumps, so a swapped run is labelled by the marker it carries.
  std::array<bool, kJoints> named{};
  for (size_t i : labelled)
    if (const auto j = joint_from_label(take.markers[i].name)) named[*j] = true;
  std::optional<Take> fresh_take;
  std::set<std::string> compared;  // the labels (their keys) compared with the fresh labelling's
  const bool hand_model = side && std::all_of(named.begin(), named.end(), [](bool n) { return n; });
  // What a label is compared by: the joint for the hand model (its names are the canonical
  // ones, the take's may carry a prefix or another case), else the name.
  auto key = [&](const std::string& name) {
    if (!hand_model) return name;
    const auto j = joint_from_label(name);
    return j ? joint_name(*j) : name;
  };
  if (hand_model) {
    LabelOptions o;
    o.body = body;
    o.side = *side;
    fresh_take = label_take(stripped, o).take;
    a.labeller = "hand model";
    for (size_t i : labelled)
      if (joint_from_label(take.markers[i].name)) compared.insert(key(take.markers[i].name));
  } else {
    // Seeded from the take's own labels where they are most to be trusted: before the first
    // jump (within the reference labeller's 5 s), its frame and the distances between its
    // markers (anchors learnt across a swap would tie a label to the wrong marker); else from
    // its first 5 s.
    const size_t window = static_cast<size_t>(std::max(1.0, 5 * take.rate));
    const size_t first_jump = a.jumps.front().frame;
    a.reference_frame = best_reference_frame(take, body, std::min(window, first_jump));
    size_t until = std::min(a.reference_frame + window, first_jump);
    if (!rb.valid[a.reference_frame] || until <= a.reference_frame) {
      a.reference_frame = best_reference_frame(take, body, window);
      until = a.reference_frame + window;
    }
    const Reference ref = reference_from_frame(take, a.reference_frame, body);
    for (const auto& [label, p] : ref) compared.insert(label);
    ReferenceLabelOptions o;
    o.body = body;
    // The stretch before the first jump may be short and still: of partners about as steady,
    // the nearer (0.5 mm of sd per 100 mm of distance; on the real capture swapped at 20 mm the
    // middle tip was otherwise tied to the index's middle marker, docs/real-hands.md).
    fresh_take =
        label_by_reference(stripped, ref, o, reference_anchors(take, ref, a.reference_frame, until - a.reference_frame, 0.005)).take;
    a.labeller = "by reference, frames " + std::to_string(a.reference_frame) + "-" + std::to_string(until - 1) + " taken as right";
  }
  a.labelled_afresh = true;
  std::vector<std::pair<std::string, const TrackPoints*>> given;  // label (its key) -> its track, afresh
  for (const auto& m : fresh_take->markers)
    if (m.labelled && compared.count(key(m.name))) given.push_back({key(m.name), &m.p});
  std::vector<std::string> keys;
  for (size_t i : labelled) keys.push_back(key(take.markers[i].name));
  for (size_t k = 0; k < labelled.size(); ++k) {
    if (!compared.count(keys[k])) continue;
    const auto g = std::find_if(given.begin(), given.end(), [&](const auto& x) { return x.first == keys[k]; });
    a.afresh.push_back({labelled[k], g != given.end() ? *g->second : TrackPoints(take.frames)});
  }
  for (size_t f = 0; f < take.frames; ++f) {
    for (size_t k = 0; k < labelled.size(); ++k) {
      const auto& m = take.markers[labelled[k]];
      const Vec3& p = m.p[f];
      if (!finite(p) || !compared.count(keys[k])) continue;
      ++a.observations;
      // Positions are copied, not computed, so the same observation compares equal.
      const auto other = std::find_if(given.begin(), given.end(), [&](const auto& g) { return g.first != keys[k] && (*g.second)[f] == p; });
      if (other == given.end()) continue;
      a.disputes.push_back({f, m.name, other->first});
      disputed.insert({f, m.name});
    }
  }
  return finish();
}

LabelAuditScore score_label_audit(const Take& audited, const Take& as_made, const LabelAudit& audit, const std::string& body) {
  auto who = [](const Take& t) { return t.source.empty() ? std::string("take") : t.source; };
  if (audited.frames != as_made.frames)
    throw std::invalid_argument(who(audited) + " has " + std::to_string(audited.frames) + " frames, " + who(as_made) + " (to score against) " +
                                std::to_string(as_made.frames) + ": not the take it was made from");
  (void)audited.rigid_body_index(body);  // the audit's body: named in the error where absent
  std::set<std::pair<size_t, std::string>> disputed;  // (frame, label)
  for (const auto& d : audit.disputes) disputed.insert({d.frame, d.label});
  std::set<size_t> wrong_frames;
  LabelAuditScore s;
  for (size_t i : audited_markers(audited)) {
    const auto& m = audited.markers[i];
    const auto j = as_made.find_marker(m.name);
    if (!j || !as_made.markers[*j].labelled) throw std::invalid_argument(who(as_made) + " (to score against) has no marker labelled '" + m.name + "'");
    const TrackPoints& made = as_made.markers[*j].p;
    for (size_t f = 0; f < audited.frames; ++f) {
      const Vec3 p = m.p[f];
      if (!finite(p)) continue;
      const Vec3 q = made[f];
      const bool wrong = !finite(q) || (p - q).norm() > 1e-5;
      const bool disp = disputed.count({f, m.name}) > 0;
      if (wrong) {
        ++s.wrong_observations, wrong_frames.insert(f);
        if (disp) ++s.found_observations;
      } else if (disp) {
        ++s.needless_observations;
      }
    }
  }
  const std::set<size_t> frames(audit.disputed.begin(), audit.disputed.end());
  s.wrong_frames = wrong_frames.size();
  for (size_t f : frames) (wrong_frames.count(f) ? s.found_frames : s.needless_frames)++;
  return s;
}

void relabel_disputed(Take& take, const LabelAudit& audit) {
  const std::string who = take.source.empty() ? std::string("take") : take.source;
  for (const auto& [i, fresh] : audit.afresh)
    if (i >= take.markers.size() || fresh.size() != take.frames) throw std::invalid_argument(who + ": the label audit is of another take");
  for (const auto& k : audit.takeovers)
    if (std::max(k.track, k.other) >= take.markers.size() || k.to > take.frames || take.markers[k.track].name != k.label ||
        take.markers[k.other].name != k.by)
      throw std::invalid_argument(who + ": the label audit is of another take");
  give_back(take, audit.takeovers);
  // The fresh labelling's disputed frames (a takeover's frames are given back above).
  std::set<size_t> afresh_frames;
  for (const auto& d : audit.disputes)
    if (!d.takeover) afresh_frames.insert(d.frame);
  std::vector<Vec3> seen;  // the frame's recorded observations of the markers compared
  for (size_t f : afresh_frames) {
    seen.clear();
    for (const auto& [i, fresh] : audit.afresh)
      if (finite(take.markers[i].p[f])) seen.push_back(take.markers[i].p[f]);
    // Only the recorded observations change hands: a point the fresh labelling took from
    // elsewhere (a ghost, a stray marker) is not given to a joint.
    for (const auto& [i, fresh] : audit.afresh) {
      const Vec3& q = fresh[f];
      const bool recorded = finite(q) && std::any_of(seen.begin(), seen.end(), [&](const Vec3& p) { return p == q; });
      take.markers[i].p.set(f, recorded ? q : nan_vec());
    }
  }
  take.check_consistent();
}

}  // namespace ft::train
