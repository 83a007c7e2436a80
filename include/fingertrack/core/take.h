// A take: markers and rigid bodies over frames at a fixed rate. Lengths in metres.
#pragma once
#include <cstddef>
#include <cstdint>
#include <iterator>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "fingertrack/core/geometry.h"

namespace ft {

/// A marker's positions over a take's frames, stored only from its first to its last visible
/// frame. A Motive-style cloud gives every re-acquired marker a track of its own: stored densely,
/// a 10-minute take of 1,567 such tracks held 5.4 GB, almost all of it NaN. Reading a frame
/// outside the stored span gives NaN; writes go through set() so that a read never stores.
class TrackPoints {
 public:
  class const_iterator {
   public:
    using value_type = Vec3;
    using difference_type = std::ptrdiff_t;
    using reference = const Vec3&;
    using pointer = const Vec3*;
    using iterator_category = std::forward_iterator_tag;
    const_iterator() = default;
    const_iterator(const TrackPoints* t, size_t f) : t_(t), f_(f) {}
    reference operator*() const { return (*t_)[f_]; }
    const_iterator& operator++() { return ++f_, *this; }
    const_iterator operator++(int) { auto c = *this; ++f_; return c; }
    bool operator==(const const_iterator& o) const { return f_ == o.f_; }

   private:
    const TrackPoints* t_ = nullptr;
    size_t f_ = 0;
  };

  TrackPoints() = default;
  /// frames frames, none visible.
  explicit TrackPoints(size_t frames) : size_(frames) {}
  /// From one position per frame (NaN where not seen); only the visible span is kept.
  TrackPoints(const std::vector<Vec3>& dense);  // NOLINT: a dense vector is a track

  /// Number of frames (visible or not).
  size_t size() const noexcept { return size_; }
  bool empty() const noexcept { return size_ == 0; }
  /// Position at frame f; NaN where the marker was not seen (and for f ≥ size()).
  const Vec3& operator[](size_t f) const noexcept {
    const size_t k = f - first_;  // wraps for f < first_
    return k < data_.size() ? data_[k] : missing();
  }
  /// Sets frame f (< size()); a NaN outside the stored span stores nothing.
  void set(size_t f, const Vec3& p);
  /// Appends one frame.
  void push_back(const Vec3& p) { set(size_++, p); }
  /// Makes the track frames long; frames added are not visible.
  void resize(size_t frames);
  /// First stored frame, size() when nothing was ever seen.
  size_t first_stored() const noexcept { return data_.empty() ? size_ : first_; }
  /// One past the last stored frame, 0 when nothing was ever seen.
  size_t end_stored() const noexcept { return data_.empty() ? 0 : first_ + data_.size(); }
  /// Positions held in memory (the span from the first to the last visible frame).
  size_t stored() const noexcept { return data_.size(); }
  /// Frees the room grown beyond the stored span (after reading a take).
  void shrink_to_fit() { data_.shrink_to_fit(); }
  /// Room for frames positions: a reader that knows the take's length appends without regrowing.
  void reserve(size_t frames) { data_.reserve(frames); }
  /// One position per frame.
  std::vector<Vec3> dense() const;
  const_iterator begin() const { return {this, 0}; }
  const_iterator end() const { return {this, size_}; }

 private:
  static const Vec3& missing() noexcept;
  size_t size_ = 0;
  size_t first_ = 0;
  std::vector<Vec3> data_;
};

/// Counts a marker's visible frames and gaps (runs of occluded frames between visible ones)
/// from its frames in order, for readers that see a take a block at a time.
struct GapCounter {
  size_t visible = 0, gaps = 0;
  bool seen = false, in_gap = false;
  /// The next frame: visible or not.
  void add(bool v) noexcept {
    if (v) {
      if (seen && in_gap) ++gaps;
      seen = true, in_gap = false, ++visible;
    } else {
      in_gap = true;
    }
  }
};

/// One marker trajectory. An unlabelled marker (Motive's "Unlabeled:N") is a track
/// of its own for as long as the system keeps its ID.
struct MarkerTrack {
  std::string name;
  bool labelled = true;
  TrackPoints p;  ///< world coordinates in metres; NaN where occluded

  size_t visible_frames() const;
  /// Number of runs of occluded frames that lie between visible frames.
  size_t gap_count() const;
};

/// One marker of a rigid body's definition.
struct BodyMarker {
  std::string name;
  Vec3 p_body;  ///< position in the rigid body's frame, metres
};

/// A rigid body's pose over the take.
struct RigidBodyTrack {
  std::string name;
  int id = 1;
  std::vector<Pose> world_T_body;
  std::vector<uint8_t> valid;       ///< 1 where tracked
  std::vector<double> mean_error;   ///< RMS marker residual per frame (m); NaN when unknown
  std::vector<BodyMarker> definition;
  std::string origin;  ///< where the pose came from: "file" or "fit:<markers>"

  size_t valid_frames() const;
};

struct Take {
  double rate = 240.0;  ///< frames per second
  size_t frames = 0;
  double start_time = 0.0;  ///< seconds of frame 0
  std::vector<MarkerTrack> markers;
  std::vector<RigidBodyTrack> rigid_bodies;
  std::map<std::string, std::string> meta;  ///< format-specific facts kept for the user
  std::string source;                       ///< file it came from, if any
  std::string format;                       ///< e.g. "c3d", "motive-csv 1.21"

  /// Index of the marker whose label (after its prefix, case-insensitive) is name.
  std::optional<size_t> find_marker(std::string_view name) const;
  std::optional<size_t> find_rigid_body(std::string_view name) const;
  /// The rigid body's index; throws std::invalid_argument naming the take's file when it has none of that name.
  size_t rigid_body_index(std::string_view name) const;
  /// Throws std::logic_error when a track's length disagrees with frames.
  void check_consistent() const;
  /// A take of this one's rate, frames, start time and meta, without markers or rigid bodies
  /// (nor source and format): what an output made from it starts as.
  Take empty_like() const;
};

}  // namespace ft
