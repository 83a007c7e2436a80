#include "fingertrack/sim/perturb.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <stdexcept>

#include "fingertrack/core/topology.h"
#include "sim/artefact_model.h"

namespace ft::sim {

std::vector<size_t> fingertip_markers(const Take& t) {
  std::vector<size_t> out;
  for (size_t i = 0; i < t.markers.size(); ++i)
    if (fingertip_from_label(t.markers[i].name)) out.push_back(i);
  return out;
}

PerturbResult perturb_take(const Take& in, const std::vector<size_t>& near, const PerturbOptions& opt) {
  for (size_t i : near)
    if (i >= in.markers.size())
      throw std::invalid_argument((in.source.empty() ? std::string("take") : in.source) + ": no marker " + std::to_string(i) + " to perturb (it has " +
                                  std::to_string(in.markers.size()) + ")");
  if (!(opt.ghosts >= 0) || !(opt.occlusion >= 0) || !(opt.occlusion_median > 0) || !(opt.merge_within >= 0) || !(opt.swap_within >= 0) ||
      !(opt.takeover >= 0 && opt.takeover <= 1) || !(opt.swap_hidden >= 0) || !(opt.swap_stagger >= 0))
    throw std::invalid_argument("perturb: ghosts and occlusion rates, the merge and swap distances and the swaps' hidden times must be >= 0, the median burst > 0 "
                                "and the takeover share within 0-1");
  PerturbResult r{in, 0, 0, 0, 0, 0, 0, 0, {}};
  Take& t = r.take;
  const size_t n = t.frames;
  if (n == 0 || near.empty() || !(t.rate > 0)) return r;
  const double dt = 1.0 / t.rate;
  std::mt19937_64 rng(opt.seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> n01(0, 1);

  // Occlusions first, so that a ghost follows what is still seen of its marker. A marker already
  // hidden in a frame stays so; only frames it was seen in count as hidden by a burst.
  std::lognormal_distribution<double> burst(std::log(opt.occlusion_median), artefact_model::kBurstSigma);
  for (size_t i : near) {
    MarkerTrack& m = t.markers[i];
    size_t left = 0;
    for (size_t f = 0; f < n; ++f) {
      if (left == 0 && u(rng) < opt.occlusion * dt) {
        left = artefact_model::burst_frames(rng, burst, t.rate);
        ++r.bursts;
      }
      if (left == 0) continue;
      --left;
      if (finite(m.p[f])) m.p.set(f, nan_vec()), ++r.hidden_frames;
    }
  }

  // Unlabelled IDs after every one the take has, so that none is taken twice.
  int next_id = opt.first_id;
  for (const auto& m : in.markers) {
    const auto name = strip_prefix(m.name);
    int id = 0;
    if (std::from_chars(name.data(), name.data() + name.size(), id).ec == std::errc{}) next_id = std::max(next_id, id + 1);
  }

  // Merges, after the occlusions and before the ghosts (which reflect what is seen): two markers
  // closer than merge_within are one blob to the cameras, reconstructed at its centre, which is
  // neither marker: a track of its own while it lasts, both markers unseen.
  if (opt.merge_within > 0) {
    std::vector<MarkerTrack> blobs;
    for (size_t x = 0; x < near.size(); ++x)
      for (size_t y = x + 1; y < near.size(); ++y) {
        if (near[x] == near[y]) continue;
        TrackPoints &a = t.markers[near[x]].p, &b = t.markers[near[y]].p;
        auto close = [&](size_t f) { return finite(a[f]) && finite(b[f]) && (a[f] - b[f]).norm() < opt.merge_within; };
        for (size_t f = 0; f < n;) {
          if (!close(f)) {
            ++f;
            continue;
          }
          MarkerTrack blob{"Unlabeled:" + std::to_string(next_id++), false, TrackPoints(n)};
          for (; f < n && close(f); ++f, ++r.merged_frames) {
            blob.p.set(f, 0.5 * (a[f] + b[f]));
            a.set(f, nan_vec()), b.set(f, nan_vec());
          }
          blobs.push_back(std::move(blob));
          ++r.merges;
        }
      }
    for (auto& m : blobs) t.markers.push_back(std::move(m));
  }

  // The simulator's reflections (artefact_model.h); each follows its marker and ends where the
  // marker is no longer seen.
  std::lognormal_distribution<double> life(std::log(artefact_model::kMedianLife), artefact_model::kLifeSigma);
  struct Made {
    size_t ghost, anchor, from, frames;
  };
  std::vector<Made> made;  // each ghost: its track, its marker, the frames it is seen
  for (size_t f = 0; f < n; ++f) {
    if (u(rng) >= opt.ghosts * dt) continue;
    const size_t anchor = near[static_cast<size_t>(u(rng) * static_cast<double>(near.size())) % near.size()];
    const auto [offset, len] = artefact_model::draw(rng, u, n01, life, t.rate);
    const TrackPoints& a = t.markers[anchor].p;
    MarkerTrack g{"Unlabeled:" + std::to_string(next_id), false, TrackPoints(n)};
    size_t seen = 0;
    for (size_t k = f; k < std::min(n, f + len) && finite(a[k]); ++k) g.p.set(k, a[k] + offset), ++seen;
    if (seen == 0) continue;  // its marker not seen in that frame: nothing to reflect
    ++next_id;
    ++r.ghosts;
    r.ghost_frames += seen;
    made.push_back({t.markers.size(), anchor, f, seen});
    t.markers.push_back(std::move(g));
  }
  // Takeovers: a labelled marker's label carried on with its ghost while the ghost is seen, the
  // marker itself on the ghost's unlabelled track meanwhile (an auto-labeller's mistake). Drawn
  // from a generator of their own, so that everything else is as without them.
  if (opt.takeover > 0) {
    std::mt19937_64 pick(opt.seed ^ 0x74616b656f766572ULL);
    std::vector<size_t> busy(t.markers.size(), 0);  // per marker: the frame its last takeover ended
    for (const Made& g : made) {
      // One ghost at a time takes a label (ghosts in frame order, so only the earlier counts).
      if (u(pick) >= opt.takeover || !t.markers[g.anchor].labelled || g.from < busy[g.anchor]) continue;
      busy[g.anchor] = g.from + g.frames;
      TrackPoints &own = t.markers[g.anchor].p, &ghost = t.markers[g.ghost].p;
      for (size_t k = g.from; k < g.from + g.frames; ++k) {
        const Vec3 p = own[k];
        own.set(k, ghost[k]), ghost.set(k, p);
      }
      ++r.takeovers;
    }
  }
  // Last, as a capture system makes its trajectories from what it sees (the ghosts above follow
  // their markers, not the tracks that carry them).
  if (opt.swap_within > 0)
    r.swaps = swap_at_close_approaches(t, near, opt.swap_within, static_cast<size_t>(std::lround(opt.swap_hidden * t.rate)),
                                       opt.swap_hidden > 0 ? static_cast<size_t>(std::lround(opt.swap_stagger * t.rate)) : 0);
  t.check_consistent();
  return r;
}

std::vector<TrajectorySwap> swap_at_close_approaches(Take& t, std::vector<size_t> among, double within, size_t hidden, size_t stagger) {
  std::sort(among.begin(), among.end());
  among.erase(std::unique(among.begin(), among.end()), among.end());
  for (size_t i : among)
    if (i >= t.markers.size())
      throw std::invalid_argument((t.source.empty() ? std::string("take") : t.source) + ": no marker " + std::to_string(i) + " to swap (it has " +
                                  std::to_string(t.markers.size()) + ")");
  std::vector<TrajectorySwap> ev;
  const size_t apart = static_cast<size_t>(std::max(1.0, t.rate));
  // The closest approaches of each pair of markers, in the take as recorded.
  std::vector<double> dist(t.frames);  // the pair's distance per frame (infinite where either is unseen)
  for (size_t x = 0; x < among.size(); ++x)
    for (size_t y = x + 1; y < among.size(); ++y) {
      const TrackPoints &p = t.markers[among[x]].p, &q = t.markers[among[y]].p;
      for (size_t f = 0; f < t.frames; ++f)
        dist[f] = finite(p[f]) && finite(q[f]) ? (p[f] - q[f]).norm() : std::numeric_limits<double>::infinity();
      size_t last = 0;
      bool any = false;
      for (size_t f = 1; f + 1 < t.frames; ++f) {
        const double d = dist[f];
        if (d < within && d <= dist[f - 1] && d <= dist[f + 1] && std::isfinite(dist[f - 1]) && std::isfinite(dist[f + 1]) && (!any || f - last >= apart)) {
          ev.push_back({f, among[x], among[y], d});
          last = f, any = true;
        }
      }
    }
  std::stable_sort(ev.begin(), ev.end(), [](const TrajectorySwap& u, const TrajectorySwap& v) { return u.frame < v.frame; });
  // Each swap exchanges the tracks that carry the two markers at that moment (earlier swaps
  // may have moved them); one pass in frame order writes every track anew.
  std::vector<TrackPoints> recorded;
  for (size_t i : among) recorded.push_back(std::move(t.markers[i].p)), t.markers[i].p = TrackPoints(t.frames);
  std::vector<size_t> slot(t.markers.size(), SIZE_MAX), holder(among.size());  // marker -> its place in among; place -> track
  for (size_t k = 0; k < among.size(); ++k) slot[among[k]] = k, holder[k] = among[k];
  // Both markers unseen around the moment they exchange (the cameras lost them as they touched),
  // whichever tracks carry them then; the second back `stagger` frames after the first.
  for (const auto& x : ev)
    if (hidden > 0)
      for (size_t f = x.frame - std::min(x.frame, hidden / 2); f < std::min(t.frames, x.frame + (hidden + 1) / 2 + stagger); ++f) {
        if (f < x.frame + (hidden + 1) / 2) recorded[slot[x.a]].set(f, nan_vec());
        recorded[slot[x.b]].set(f, nan_vec());
      }
  size_t e = 0;
  for (size_t f = 0; f < t.frames; ++f) {
    for (; e < ev.size() && ev[e].frame == f; ++e) std::swap(holder[slot[ev[e].a]], holder[slot[ev[e].b]]);
    for (size_t k = 0; k < among.size(); ++k)
      if (const Vec3& p = recorded[k][f]; finite(p)) t.markers[holder[k]].p.set(f, p);
  }
  t.check_consistent();
  return ev;
}

}  // namespace ft::sim
