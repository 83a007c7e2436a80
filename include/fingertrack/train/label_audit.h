// A check of a labelled take's own labels before training on them. A capture system (or an
// auto-labeller such as Motive's) may carry a label on with the wrong marker where two markers
// pass close: training pairs with two joints exchanged, which more than doubled a trained
// model's error (docs/experiments.md). The check finds where a label's trajectory jumps onto
// another marker's heading (trajectory_jumps) and, only then, labels the take afresh from
// positions with its labels stripped, so that the frames where the two disagree can be
// relabelled (relabel_disputed) or left out (TakeSource::left_out).
#pragma once
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "fingertrack/core/take.h"
#include "fingertrack/core/topology.h"

namespace ft::train {

/// One frame at which a labelled marker's trajectory jumped (core/alive_tracks.h).
struct LabelJump {
  size_t frame = 0;
  std::string label;
};

/// An observation labelled otherwise afresh.
struct DisputedLabel {
  size_t frame = 0;
  std::string label;   ///< the take's
  std::string afresh;  ///< the fresh labelling's
};

struct LabelAudit {
  size_t markers = 0;             ///< the labelled markers looked at (the rigid bodies' own excepted)
  std::vector<LabelJump> jumps;   ///< in frame order; none: the labels were not looked at further
  bool labelled_afresh = false;   ///< whether the take was labelled afresh (only where there are jumps)
  std::string labeller;           ///< which labelled it afresh: "hand model" or "by reference, frames A-B taken as right"
  size_t reference_frame = 0;     ///< by reference: the frame whose labels seeded it
  size_t observations = 0;        ///< observations of the labelled markers compared (when labelled afresh)
  size_t disputed_observations = 0;  ///< of them, given another marker's label afresh
  /// The frames in which some labelled marker was given another's label afresh, increasing. A
  /// marker the fresh labelling left unlabelled disputes nothing.
  std::vector<size_t> disputed;
  std::vector<DisputedLabel> disputes;  ///< each disputed observation, in frame order
  /// The fresh labelling's points for each marker compared (its index in the take), for relabel_disputed.
  std::vector<std::pair<size_t, TrackPoints>> afresh;
};

/// Audits the labelled markers of a take (any layout; the rigid bodies' own markers excepted).
/// `body`: the rigid body's name (std::invalid_argument naming the take and its bodies when
/// absent). Labelled afresh by the hand model (offline_label.h) when `side` is given and all 20
/// train20 joints are labelled, else by reference (reference_label.h), seeded from a frame of the
/// take before its first jump.
LabelAudit audit_labels(const Take& take, const std::string& body, std::optional<Side> side = std::nullopt);

/// In the audit's disputed frames, every marker compared takes the fresh labelling's point for
/// its label where that point is one of the frame's recorded observations of them, and is unseen
/// otherwise: the recorded observations relabelled there, as they were elsewhere. `audit` must
/// be of this take (std::invalid_argument otherwise).
void relabel_disputed(Take& take, const LabelAudit& audit);

}  // namespace ft::train
