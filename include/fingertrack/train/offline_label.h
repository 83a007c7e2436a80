// Offline labelling of 20-marker takes (paper §3.2): the unlabelled cloud is fitted, frame
// by frame, with the kinematic hand model (nearest-neighbour assignment plus motion
// prediction through the previous frame's pose), seeded from the key poses it recognises;
// each marker track (each piece of it between the frames where it jumped: a capture system's
// swap, core/alive_tracks.h) then takes the label most of its frames agree on.
#pragma once
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "fingertrack/core/take.h"
#include "fingertrack/core/topology.h"

namespace ft::train {

struct LabelOptions {
  std::string body = "Hand";
  Side side = Side::Right;
  double gate = 0.02;          ///< a marker farther than this from every model marker stays unlabelled (m)
  double reseed_rms = 0.008;   ///< re-seed when the fit is worse than this (m)
  double min_agreement = 0.8;  ///< a piece of a track whose frames agree less than this is labelled frame by frame
  /// Called every 1,024 frames of each fitting pass with the frame reached (a long take's
  /// progress on the terminal); may be empty.
  std::function<void(size_t frame)> on_frame;
};

struct LabelResult {
  Take take;                         ///< labelled train20 markers; what could not be labelled stays unlabelled
  std::vector<size_t> unresolved;    ///< frames flagged: conflicts or a poor fit
  double hand_length = 0;            ///< the model's fitted hand length (m)
  size_t seeds = 0;                  ///< times the tracker (re)started from a recognised pose
  std::map<std::string, std::string> track_label;  ///< input track -> label given ("" = none)
};

/// Labels a take whose hand markers arrive unlabelled. Throws std::invalid_argument without a rigid body.
LabelResult label_take(const Take& in, const LabelOptions& opt);

}  // namespace ft::train
