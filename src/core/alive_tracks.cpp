#include "fingertrack/core/alive_tracks.h"

#include <algorithm>
#include <cstdint>

namespace ft {

std::vector<size_t> unlabelled_tracks(const Take& t) {
  std::vector<size_t> v;
  for (size_t i = 0; i < t.markers.size(); ++i)
    if (!t.markers[i].labelled) v.push_back(i);
  return v;
}

// The stored span of a track holds every frame it was seen in (take.h).

AliveTracks::AliveTracks(const Take& t) : AliveTracks(t, unlabelled_tracks(t)) {}

AliveTracks::AliveTracks(const Take& t, const std::vector<size_t>& tracks) : t_(t) {
  for (const size_t i : tracks)
    if (t.markers.at(i).p.stored()) by_first_.push_back(i);
  std::stable_sort(by_first_.begin(), by_first_.end(), [&](size_t a, size_t b) { return first(a) < first(b); });
}

size_t AliveTracks::first(size_t i) const { return t_.markers[i].p.first_stored(); }

const std::vector<size_t>& AliveTracks::at(size_t f) {
  bool changed = false;
  while (next_ < by_first_.size() && first(by_first_[next_]) <= f) alive_.push_back(by_first_[next_++]), changed = true;
  changed |= std::erase_if(alive_, [&](size_t i) { return t_.markers[i].p.end_stored() <= f; }) > 0;
  if (changed) std::sort(alive_.begin(), alive_.end());
  return alive_;
}

std::vector<std::vector<size_t>> trajectory_jumps(const Take& t, const std::vector<size_t>& tracks, const RigidBodyTrack& body, double min_miss,
                                                   size_t max_gap) {
  std::vector<std::vector<size_t>> out(tracks.size());
  std::vector<size_t> slot(t.markers.size(), SIZE_MAX);  // index into tracks
  for (size_t k = 0; k < tracks.size(); ++k) slot.at(tracks[k]) = k;
  AliveTracks alive(t, tracks);
  auto tracked = [&](size_t f) { return f < body.valid.size() && body.valid[f]; };
  // Body-frame positions of the alive tracks at f - 2, f - 1 and f, frame by frame.
  std::vector<Vec3> now, prev, prev2;
  std::vector<uint8_t> seen_now, seen_prev, seen_prev2;
  now.assign(tracks.size(), Vec3::Zero()), prev = prev2 = now;
  seen_now.assign(tracks.size(), 0), seen_prev = seen_prev2 = seen_now;
  // Across gaps (max_gap > 0): each track's last body-frame position, the frame it was seen in.
  std::vector<Vec3> last(max_gap ? tracks.size() : 0, Vec3::Zero()), last_v = last;  // and its velocity then (m per frame)
  std::vector<size_t> last_f(max_gap ? tracks.size() : 0, SIZE_MAX);
  // A track back after a gap onto the heading of one still hidden: the exchange is judged when
  // that one comes back (two markers hidden together, given back the other way round one after
  // the other). What the first was heading for before its gap is kept for that.
  struct Pending {
    size_t a, b, f;     // slots; the frame a came back
    Vec3 last, last_v;  // a's before its gap
    size_t last_f;
    bool moving;
  };
  std::vector<Pending> pending;
  for (size_t f = 0; f < t.frames; ++f) {
    std::swap(prev2, prev), std::swap(prev, now);
    std::swap(seen_prev2, seen_prev), std::swap(seen_prev, seen_now);
    // Only the alive tracks' flags are read: a track's span is one stretch, so a track coming
    // alive has never had its flags set.
    const auto& live = alive.at(f);
    for (size_t i : live) seen_now[slot[i]] = 0;
    if (!tracked(f)) {
      std::fill(seen_now.begin(), seen_now.end(), 0);
      continue;
    }
    const Pose body_T_world = body.world_T_body[f].inverse();
    for (size_t i : live)
      if (const Vec3& p = t.markers[i].p[f]; finite(p)) now[slot[i]] = body_T_world * p, seen_now[slot[i]] = 1;
    if (max_gap)
      for (size_t i : live) {
        const size_t a = slot[i];
        // Back after a short gap: heading on at its last velocity, or where it was; a marker
        // coming back far from its heading says little alone (the finger changed its speed
        // while unseen), so only an exchange: another track now seen at most a third as far
        // from this one's heading, while this one is at most a third as far from that one's
        // (two markers hidden together and given back the other way round).
        if (!seen_now[a] || seen_prev[a] || last_f[a] == SIZE_MAX || f - last_f[a] - 1 > max_gap) continue;
        auto heading = [&](size_t k, bool moving) { return moving ? Vec3(last[k] + double(f - last_f[k]) * last_v[k]) : last[k]; };
        bool jumped = false;
        for (const bool moving : {true, false}) {
          const Vec3 ha = heading(a, moving);
          const double miss = (now[a] - ha).norm();
          if (miss <= min_miss) continue;
          // Given back by one still hidden before: this one onto its heading then, and it onto
          // this one's now.
          for (const Pending& q : pending) {
            if (q.b != a || q.moving != moving || f - q.f > max_gap) continue;
            const Vec3 hq = moving ? Vec3(q.last + double(f - q.last_f) * q.last_v) : q.last;
            if (3 * (now[a] - hq).norm() <= miss) out[q.a].push_back(q.f), jumped = true;
          }
          for (size_t j : live) {
            const size_t b = slot[j];
            if (b == a || last_f[b] == SIZE_MAX || f - last_f[b] - 1 > max_gap) continue;
            if (!seen_now[b]) {
              // Onto the heading of one hidden since at most max_gap: judged when it is back.
              if (last_f[b] < f && 3 * (now[a] - heading(b, moving)).norm() <= miss) pending.push_back({a, b, f, last[a], last_v[a], last_f[a], moving});
              continue;
            }
            if (3 * (now[b] - ha).norm() > miss) continue;
            const Vec3 hb = heading(b, moving);
            const double miss_b = (now[b] - hb).norm();
            jumped = jumped || (miss_b > min_miss && 3 * (now[a] - hb).norm() <= miss_b);
          }
        }
        if (jumped) out[a].push_back(f);
      }
    if (max_gap) std::erase_if(pending, [&](const Pending& q) { return f - q.f >= max_gap; });
    for (size_t i : live) {
      const size_t a = slot[i];
      if (max_gap && seen_now[a]) last_v[a] = seen_prev[a] ? Vec3(now[a] - prev[a]) : Vec3::Zero(), last[a] = now[a], last_f[a] = f;
      if (!seen_now[a] || !seen_prev[a]) continue;
      // Where it was heading: on at its last velocity, or where it was (a fast finger that
      // stops overshoots the first).
      bool jumped = false;
      for (const Vec3& heading : {seen_prev2[a] ? Vec3(2 * prev[a] - prev2[a]) : prev[a], prev[a]}) {
        const double miss = (now[a] - heading).norm();
        if (miss <= min_miss) continue;
        for (size_t j : live)
          if (const size_t b = slot[j]; b != a && seen_now[b] && 3 * (now[b] - heading).norm() <= miss) jumped = true;
      }
      if (jumped) out[a].push_back(f);
    }
  }
  // A pending exchange adds its first track's frame once the second is back: in order again.
  for (auto& v : out) std::sort(v.begin(), v.end()), v.erase(std::unique(v.begin(), v.end()), v.end());
  return out;
}

std::vector<TrackTakeover> label_takeovers(const Take& t, const std::vector<size_t>& labelled, const std::vector<size_t>& unlabelled,
                                           const RigidBodyTrack& body, double min_miss) {
  std::vector<TrackTakeover> out;
  auto tracked = [&](size_t f) { return f < body.valid.size() && body.valid[f]; };
  // A track's body-frame point at f, if it is seen there and the body tracked.
  auto at = [&](size_t i, size_t f, Vec3& p) {
    if (f >= t.frames || !tracked(f) || !finite(t.markers[i].p[f])) return false;
    p = body.world_T_body[f].inverse() * t.markers[i].p[f];
    return true;
  };
  // Where a track seen at f - 1 was heading at f: on at its last velocity, or staying.
  auto headings = [&](size_t i, size_t f, Vec3 h[2]) {
    Vec3 p1, p2;
    if (f < 1 || !at(i, f - 1, p1)) return 0;
    h[0] = p1;
    if (f >= 2 && at(i, f - 2, p2)) return h[1] = 2 * p1 - p2, 2;
    return 1;
  };
  // Whether `i`'s point at f lands away from its own heading and at most a third as far from
  // `j`'s (j's marker carried on by i).
  auto onto = [&](size_t i, size_t j, size_t f, const Vec3& p) {
    Vec3 hi[2], hj[2];
    const int ni = headings(i, f, hi), nj = headings(j, f, hj);
    for (int a = 0; a < ni; ++a) {
      const double miss = (p - hi[a]).norm();
      if (miss <= min_miss) continue;
      for (int b = 0; b < nj; ++b)
        if (3 * (p - hj[b]).norm() <= miss) return true;
    }
    return false;
  };
  // Where each run of an unlabelled track begins, in frame order (a labelled track taken over
  // is busy until its takeover ends).
  std::vector<std::pair<size_t, size_t>> starts;  // frame, track
  for (const size_t u : unlabelled) {
    const TrackPoints& up = t.markers.at(u).p;
    for (size_t f = up.first_stored(); f < up.end_stored(); ++f)
      if (finite(up[f]) && (f == 0 || !finite(up[f - 1]))) starts.push_back({f, u});
  }
  std::sort(starts.begin(), starts.end());
  std::vector<size_t> busy_until(t.markers.size(), 0);
  for (const auto& [f, u] : starts) {
    Vec3 q;
    if (!at(u, f, q)) continue;
    // The labelled track whose heading the new marker continues best (relative to its miss).
    size_t best = SIZE_MAX;
    double best_ratio = 1.0 / 3;
    for (const size_t l : labelled) {
      Vec3 p, h[2];
      if (busy_until.at(l) > f || !at(l, f, p)) continue;
      const int n = headings(l, f, h);
      for (int a = 0; a < n; ++a) {
        const double miss = (p - h[a]).norm();
        if (miss <= min_miss) continue;
        if (const double r = (q - h[a]).norm() / miss; r <= best_ratio) best_ratio = r, best = l;
      }
    }
    if (best == SIZE_MAX) continue;
    const TrackPoints &up = t.markers[u].p, &lp = t.markers[best].p;
    size_t to = f + 1;
    for (; to < t.frames && finite(up[to]) && finite(lp[to]); ++to) {
      // The two exchanging back while both are seen: the label back on its marker.
      Vec3 p;
      if (at(best, to, p) && onto(best, u, to, p)) break;
    }
    out.push_back({best, u, f, to});
    busy_until[best] = to;
  }
  std::sort(out.begin(), out.end(), [](const TrackTakeover& a, const TrackTakeover& b) { return a.from < b.from || (a.from == b.from && a.track < b.track); });
  return out;
}

}  // namespace ft
