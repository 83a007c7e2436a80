// Labelling by reference: any marker layout, seeded from one labelled frame (a pose the
// labeller then recognises). Each label is followed in the hand's rigid-body frame by
// nearest-neighbour assignment (Hungarian, gated) to its motion-predicted position; a label
// lost in a gap is looked for again around its last position, then its reference position;
// each input track (each piece of it between the frames where it jumped: a capture system's
// swap) finally takes the label most of its frames agree on.
#pragma once
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "fingertrack/core/take.h"
#include "fingertrack/sim/perturb.h"

namespace ft::train {

struct ReferenceLabelOptions {
  std::string body = "Hand";
  double gate = 0.015;        ///< a label's candidate must lie this close to its prediction (m)
  double gate_growth = 0.002; ///< per frame a label is unseen, up to max_gate (m)
  double max_gate = 0.05;     ///< (m)
  double ambiguity = 1.25;    ///< a second candidate within this factor of the best flags the frame
  double min_agreement = 0.8; ///< a track agreeing less than this is labelled frame by frame
};

struct ReferenceLabelResult {
  Take take;                       ///< the labels as labelled markers; everything else kept unlabelled
  std::vector<size_t> unresolved;  ///< frames with an ambiguous or conflicting assignment
  std::map<std::string, std::string> track_label;  ///< input track -> label ("" = none)
};

/// The reference: label -> position in the rigid body's frame (one labelled frame).
using Reference = std::map<std::string, Vec3>;

/// The frame among the first `frames` of a labelled take with the rigid body tracked and the
/// most labelled markers seen (the first of equals; 0 when none shows the body).
size_t best_reference_frame(const Take& take, const std::string& body, size_t frames);

/// The labelled markers of `take` within `radius` of its rigid body at `frame`, in the body
/// frame (markers of the rigid body itself excluded). Throws when the frame lacks the body.
Reference reference_from_frame(const Take& take, size_t frame, const std::string& body, double radius = 0.25);

/// For each label, the label whose distance to it varies least over the labelled take (the
/// marker on the same finger, typically): a label found again after a gap is predicted from
/// its anchor and must keep its usual distance to it. Labels with no anchor seen often enough with them are left out.
struct Anchor {
  std::string label;
  double mean = 0, sd = 0;  ///< distance between the two over the labelled take (m)
};
using Anchors = std::map<std::string, Anchor>;
/// Only frames [first, first + count) of the labelled take are used (a short calibration).
/// `nearness` (sd per distance, 0: none) prefers, of partners about as steady, the nearer: in a
/// short stretch of little motion a marker of another finger may keep its distance as steadily
/// as the finger's own.
Anchors reference_anchors(const Take& labelled, const Reference& ref, size_t first = 0, size_t count = SIZE_MAX, double nearness = 0);

/// Labels the unlabelled tracks of `in` with the reference's labels.
ReferenceLabelResult label_by_reference(const Take& in, const Reference& ref, const ReferenceLabelOptions& opt, const Anchors& anchors = {});

/// The labelled markers as an unlabelled cloud, as Motive delivers one: each visible run
/// becomes a track of its own ("Unlabeled:N"); the rigid body is kept. track_truth receives
/// track name -> the label of the marker it starts with. With swap_within > 0 (m) the
/// trajectories also swap where two markers pass closer than that, as a capture system's do
/// (sim::swap_at_close_approaches, before the runs are cut; `swaps` receives them): a run may
/// then carry another marker after a swap, so score by position against `in`.
Take strip_labels(const Take& in, std::map<std::string, std::string>* track_truth = nullptr, double swap_within = 0,
                  std::vector<sim::TrajectorySwap>* swaps = nullptr);

}  // namespace ft::train
