#include "fingertrack/core/take.h"

#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "fingertrack/core/topology.h"

namespace ft {

const Vec3& TrackPoints::missing() noexcept {
  static const Vec3 m = nan_vec();
  return m;
}

TrackPoints::TrackPoints(const std::vector<Vec3>& dense) : size_(dense.size()) {
  size_t a = 0, b = dense.size();
  while (a < b && !finite(dense[a])) ++a;
  while (b > a && !finite(dense[b - 1])) --b;
  first_ = a;
  data_.assign(dense.begin() + static_cast<std::ptrdiff_t>(a), dense.begin() + static_cast<std::ptrdiff_t>(b));
}

void TrackPoints::set(size_t f, const Vec3& p) {
  if (f >= size_) throw std::out_of_range("TrackPoints::set: frame " + std::to_string(f) + " of " + std::to_string(size_));
  const size_t k = f - first_;
  if (k < data_.size()) {
    data_[k] = p;
    return;
  }
  if (!finite(p)) return;  // outside the span: already NaN
  if (data_.empty()) {
    first_ = f;
    data_.push_back(p);
  } else if (f >= first_ + data_.size()) {
    data_.resize(f - first_, nan_vec());
    data_.push_back(p);
  } else {  // before the span: rare (tracks are written in frame order)
    data_.insert(data_.begin(), first_ - f, nan_vec());
    first_ = f;
    data_[0] = p;
  }
}

void TrackPoints::resize(size_t frames) {
  if (frames < size_) {
    if (frames <= first_) data_.clear(), first_ = 0;
    else if (first_ + data_.size() > frames) data_.resize(frames - first_);
  }
  size_ = frames;
}

std::vector<Vec3> TrackPoints::dense() const {
  std::vector<Vec3> d(size_, nan_vec());
  std::copy(data_.begin(), data_.end(), d.begin() + static_cast<std::ptrdiff_t>(first_));
  return d;
}

size_t MarkerTrack::visible_frames() const {
  size_t n = 0;
  for (size_t f = p.first_stored(); f < p.end_stored(); ++f) n += finite(p[f]);
  return n;
}

size_t MarkerTrack::gap_count() const {
  GapCounter c;
  for (size_t f = p.first_stored(); f < p.end_stored(); ++f) c.add(finite(p[f]));
  return c.gaps;
}

size_t RigidBodyTrack::valid_frames() const {
  size_t n = 0;
  for (auto v : valid) n += v != 0;
  return n;
}

std::optional<size_t> Take::find_marker(std::string_view name) const {
  for (size_t i = 0; i < markers.size(); ++i)
    if (iequals(strip_prefix(markers[i].name), strip_prefix(name))) return i;
  return std::nullopt;
}

std::optional<size_t> Take::find_rigid_body(std::string_view name) const {
  for (size_t i = 0; i < rigid_bodies.size(); ++i)
    if (iequals(rigid_bodies[i].name, name)) return i;
  return std::nullopt;
}

size_t Take::rigid_body_index(std::string_view name) const {
  if (const auto i = find_rigid_body(name)) return *i;
  std::string have;
  for (const auto& b : rigid_bodies) have += (have.empty() ? "'" : ", '") + b.name + "'";
  throw std::invalid_argument((source.empty() ? std::string("take") : source) + ": no rigid body '" + std::string(name) + "' (" +
                              (have.empty() ? std::string("the take has none, nor three hand_* markers to fit one to")
                                            : "the take's rigid bodies: " + have + "; choose the hand's with --rigid-body") +
                              ")");
}

void Take::check_consistent() const {
  for (const auto& m : markers)
    if (m.p.size() != frames)
      throw std::logic_error("marker '" + m.name + "' has " + std::to_string(m.p.size()) + " frames, take has " +
                             std::to_string(frames));
  for (const auto& r : rigid_bodies)
    if (r.world_T_body.size() != frames || r.valid.size() != frames || r.mean_error.size() != frames)
      throw std::logic_error("rigid body '" + r.name + "' has tracks of the wrong length");
}

Take Take::empty_like() const {
  Take t;
  t.rate = rate;
  t.frames = frames;
  t.start_time = start_time;
  t.meta = meta;
  return t;
}

}  // namespace ft
