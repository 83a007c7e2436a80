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
/// on the other way round (a labelled take's labels exchanged across an occlusion), back in the
/// same frame or one after the other (the first onto the heading of the other, still hidden;
/// then the other, within max_gap frames of both, onto the first's heading from before its gap).
std::vector<std::vector<size_t>> trajectory_jumps(const Take& t, const std::vector<size_t>& tracks, const RigidBodyTrack& body, double min_miss = 0.005,
                                                   size_t max_gap = 0);

/// A labelled track that carried on with a marker beside its own (a reflection, a stray marker)
/// while its own went on as an unlabelled track (an auto-labeller's takeover): in frames
/// [from, to) `track`'s points are `other`'s marker's and the other way round.
struct TrackTakeover {
  size_t track = 0, other = 0;  ///< indices into t.markers
  size_t from = 0, to = 0;
};

/// The takeovers of `labelled` tracks by markers of the `unlabelled` ones (indices into
/// t.markers), by frame. One begins at a frame f where a labelled track's step jumps, as in
/// trajectory_jumps (more than `min_miss` from its heading), while an unlabelled track seen at f
/// but not at f - 1 lies at most a third as far from that heading: its own marker on a new
/// track. It lasts while both are seen, until the labelled track steps back onto the unlabelled
/// one's heading (the label given back); each unlabelled run takes over at most one track.
/// Positions in the rigid body's frame; no takeover begins where `body` is not tracked.
std::vector<TrackTakeover> label_takeovers(const Take& t, const std::vector<size_t>& labelled, const std::vector<size_t>& unlabelled,
                                           const RigidBodyTrack& body, double min_miss = 0.005);

}  // namespace ft
