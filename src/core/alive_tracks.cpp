#include "fingertrack/core/alive_tracks.h"

#include <algorithm>

namespace ft {

// The stored span of a track holds every frame it was seen in (take.h).
namespace {
std::vector<size_t> unlabelled_tracks(const Take& t) {
  std::vector<size_t> v;
  for (size_t i = 0; i < t.markers.size(); ++i)
    if (!t.markers[i].labelled) v.push_back(i);
  return v;
}
}  // namespace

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

}  // namespace ft
