// A check of a labelled take's own labels before training on them. A capture system (or an
// auto-labeller such as Motive's) may carry a label on with the wrong marker where two markers
// pass close: training pairs with two joints exchanged, which more than doubled a trained
// model's error (docs/experiments.md). The check finds where a label's trajectory jumps onto
// another marker's heading (trajectory_jumps) and, only then, labels the take afresh from
// positions with its labels stripped, so that the frames where the two disagree can be
// relabelled (relabel_disputed) or left out (TakeSource::left_out). It also finds where a
// label was carried on with a marker beside its own (a reflection) while its own marker went on
// unlabelled (label_takeovers): those frames are disputed too, and relabelling gives the label
// its marker's observations back there.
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
  std::string afresh;  ///< the fresh labelling's; of a takeover, the unlabelled track that carried the label's marker
  bool takeover = false;
};

/// Frames [from, to) in which a label was carried on with another marker while its own went on
/// as an unlabelled track (core/alive_tracks.h, label_takeovers).
struct LabelTakeover {
  size_t from = 0, to = 0;
  std::string label;  ///< the take's
  std::string by;     ///< the unlabelled track that carried the label's marker meanwhile
  size_t track = 0, other = 0;  ///< their indices in the take
};

struct LabelAudit {
  size_t markers = 0;             ///< the labelled markers looked at (the rigid bodies' own excepted)
  std::vector<LabelJump> jumps;   ///< in frame order; none: the take was not labelled afresh
  std::vector<LabelTakeover> takeovers;  ///< in frame order
  bool labelled_afresh = false;   ///< whether the take was labelled afresh (only where there are jumps)
  std::string labeller;           ///< which labelled it afresh: "hand model" or "by reference, frames A-B taken as right"
  size_t reference_frame = 0;     ///< by reference: the frame whose labels seeded it
  /// Observations of the labelled markers looked at: those compared when labelled afresh, else
  /// all of them (0 when neither a jump nor a takeover was found).
  size_t observations = 0;
  size_t disputed_observations = 0;  ///< of them, given another marker's label afresh or taken over
  /// The frames in which some labelled marker was given another's label afresh or was taken
  /// over, increasing. A marker the fresh labelling left unlabelled disputes nothing.
  std::vector<size_t> disputed;
  /// Each disputed observation, in frame order.
  std::vector<DisputedLabel> disputes;
  /// The fresh labelling's points for each marker compared (its index in the take), for relabel_disputed.
  std::vector<std::pair<size_t, TrackPoints>> afresh;
};

/// Audits the labelled markers of a take (any layout; the rigid bodies' own markers excepted).
/// `body`: the rigid body's name (std::invalid_argument naming the take and its bodies when
/// absent). Labelled afresh by the hand model (offline_label.h) when `side` is given and all 20
/// train20 joints are labelled, else by reference (reference_label.h), seeded from a frame of the
/// take before its first jump; takeovers are given back before the jumps are looked for.
LabelAudit audit_labels(const Take& take, const std::string& body, std::optional<Side> side = std::nullopt);

/// An audit's disputes against the labels as they were made: `as_made` is the take the audited
/// one was perturbed from (the recording or simulated take before sim::perturb_take or
/// `fingertrack perturb`: its ghosts are unlabelled and do not count, so the same perturbation
/// without swaps or takeovers serves too). An observation is wrong where a labelled marker
/// looked at (the rigid bodies' own excepted) holds a point more than 0.01 mm from the
/// same-named marker's there, or one where that marker is unseen.
struct LabelAuditScore {
  size_t wrong_frames = 0, wrong_observations = 0;      ///< frames with a wrong observation; the wrong observations
  size_t found_frames = 0, found_observations = 0;      ///< of them, disputed (a frame: any disputed observation in it)
  size_t needless_frames = 0, needless_observations = 0;  ///< disputed but right (a frame: with no wrong observation)
};
/// Scores `audit` (of `audited`) against `as_made`: std::invalid_argument naming the takes where
/// their frames differ or a label looked at is not in `as_made`.
LabelAuditScore score_label_audit(const Take& audited, const Take& as_made, const LabelAudit& audit, const std::string& body);
/// Gives each takeover's frames back (the label and the unlabelled track exchange their points
/// there), then, in the frames the fresh labelling disputed, every marker compared takes the
/// fresh labelling's point for its label where that point is one of the frame's recorded
/// observations of them, and is unseen otherwise: the recorded observations relabelled there,
/// as they were elsewhere. `audit` must be of this take (std::invalid_argument otherwise).
void relabel_disputed(Take& take, const LabelAudit& audit);

}  // namespace ft::train
