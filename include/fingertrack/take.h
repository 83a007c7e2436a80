// A take: markers and rigid bodies over frames at a fixed rate. Lengths in metres.
#pragma once
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "fingertrack/geometry.h"

namespace ft {

/// One marker trajectory. An unlabelled marker (Motive's "Unlabeled:N") is a track
/// of its own for as long as the system keeps its ID.
struct MarkerTrack {
  std::string name;
  bool labelled = true;
  std::vector<Vec3> p;  ///< world coordinates in metres; NaN where occluded

  size_t visible_frames() const;
  /// Reserves room for a track of frames positions. A long one goes on transparent huge pages
  /// where the kernel offers them: a 10-minute take of 1,500 tracks is 5 GB, and with 4 KB pages
  /// reading it spent more time in page faults and TLB misses than in decoding.
  void reserve(size_t frames);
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
  /// Throws std::logic_error when a track's length disagrees with frames.
  void check_consistent() const;
};

}  // namespace ft
