// The tracks of a take alive around each frame, for passes in frame order over long clouds.
#pragma once
#include <cstddef>
#include <vector>

#include "fingertrack/core/take.h"

namespace ft {

/// The indices of the take's unlabelled tracks (its marker cloud), in the file's order.
std::vector<size_t> unlabelled_tracks(const Take& t);

/// The unlabelled tracks visible around each frame, visited in frame order. Motive-style
/// clouds give every re-acquired marker a track of its own (thousands in a long take), each
/// visible for a while: looking at only the live ones keeps a frame's cost independent of the
/// take's length. The take must outlive it.
class AliveTracks {
 public:
  explicit AliveTracks(const Take& t);
  /// Only the tracks listed (indices into t.markers, labelled or not), in increasing order.
  AliveTracks(const Take& t, const std::vector<size_t>& tracks);
  /// Tracks with frame f inside their stored span, in the file's order; f must not decrease.
  const std::vector<size_t>& at(size_t f);

 private:
  size_t first(size_t i) const;
  const Take& t_;
  std::vector<size_t> by_first_, alive_;
  size_t next_ = 0;
};

/// Where a capture system's trajectory probably jumped from one marker to another: two tracks
/// that exchanged their markers where the markers passed close (a swap), or a track taken over
/// by a marker beside it while its own went on as a new track. For each of `tracks` (indices,
/// each once, into t.markers), the frames f, increasing, at which its step from f - 1 lands more than
/// `min_miss` (m) from where it was heading (on at constant velocity, or staying where it was)
/// while another of the tracks is seen at f at most a third as far from there. Positions are
/// taken in the rigid body's frame (the hand's own motion left out); frames where `body` is not
/// tracked are never such frames. The labellers follow a track only between these frames.
/// With `max_gap` > 0 also a track seen again after at most that many frames unseen, its heading
/// where it was last seen (in the rigid body's frame): two markers hidden together and carried
/// on the other way round (a labelled take's labels exchanged across an occlusion).
std::vector<std::vector<size_t>> trajectory_jumps(const Take& t, const std::vector<size_t>& tracks, const RigidBodyTrack& body, double min_miss = 0.005,
                                                   size_t max_gap = 0);

}  // namespace ft
