// Ghosts and occlusions added to a recorded take, as the simulator makes them: a real capture
// (or any take) under the conditions of a worse lab, to check the tracker on real motion.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "fingertrack/core/take.h"

namespace ft::sim {

/// One exchange of two tracks' markers (swap_at_close_approaches).
struct TrajectorySwap {
  size_t frame = 0;      ///< the first frame each track carries the other's marker
  size_t a = 0, b = 0;   ///< the two markers (indices into the take's markers as given)
  double distance = 0;   ///< how close they passed (m)
};

struct PerturbOptions {
  double ghosts = 0;                ///< ghost markers per second (the simulator's default is 0.3)
  double occlusion = 0;             ///< occlusion bursts per marker per second, of the markers perturbed
  double occlusion_median = 0.04;   ///< median burst length (s)
  /// Where two of the markers perturbed pass closer than this (m), the cameras see one blob:
  /// its centre, the midpoint, an unlabelled track of its own (neither marker's) while they are
  /// that close, both markers unseen. 0: none (the take is then as without this option).
  double merge_within = 0;
  /// Where two of the markers perturbed pass closer than this (m), their trajectories exchange
  /// from there on, labels included (swap_at_close_approaches, after everything else): a capture
  /// system's swap, or a labelling's. 0: none.
  double swap_within = 0;
  /// Both markers unseen for this long (s) around each swap, so that they are carried on the
  /// other way round across a gap (a labeller's mistake as they come back); 0: seen throughout.
  /// The ghosts are made before, so one may be seen in those frames beside its hidden marker.
  double swap_hidden = 0;
  /// With swap_hidden: the second marker of each swap unseen this much longer (s), so that the
  /// two come back one after the other (a reacquired marker given the other's label while that
  /// one is still hidden); 0: back together.
  double swap_stagger = 0;
  /// Share of the ghosts of labelled markers that take their marker's label while they are seen,
  /// the marker itself going on meanwhile on the ghost's unlabelled track (an auto-labeller's
  /// takeover); 0: none, everything else as without it.
  double takeover = 0;
  uint64_t seed = 1;
  int first_id = 900;               ///< first ID of the ghosts' unlabelled tracks ("Unlabeled:<id>")
};

struct PerturbResult {
  Take take;                        ///< the input with the ghosts appended and the bursts hidden
  size_t ghosts = 0;                ///< ghost tracks added
  size_t ghost_frames = 0;          ///< frames in which they are seen, all together
  size_t bursts = 0;                ///< occlusion bursts
  size_t hidden_frames = 0;         ///< frames of the perturbed markers hidden by them (seen before)
  size_t merges = 0;                ///< stretches in which two markers were seen as one
  size_t merged_frames = 0;         ///< their frames, all together
  size_t takeovers = 0;             ///< ghosts that took their marker's label
  std::vector<TrajectorySwap> swaps;  ///< the exchanges made (swap_within), in time order
};

/// A copy of `in` with ghosts near the markers `near` (indices into in.markers): each a
/// reflection 5-40 mm from one of them in a random direction, following it while it is seen,
/// for a lognormal time (median 0.06 s), as `synth` makes them; and with occlusion bursts of
/// those markers (lognormal lengths, `occlusion_median`, at most 1 s); and, if asked, two of them
/// seen as one where they pass close (`merge_within`); and their trajectories exchanged where they
/// pass close (`swap_within`). The same seed gives the same
/// perturbation. Throws std::invalid_argument naming the take for an index out of range.
PerturbResult perturb_take(const Take& in, const std::vector<size_t>& near, const PerturbOptions& opt);

/// A capture system's trajectory swaps, as its trajectories are made: where two of the
/// markers `among` (indices into t.markers) pass close (a local minimum of their distance
/// below `within` m, both seen in the frames around it; at most one per pair and second), the two
/// tracks exchange their markers from that frame on. The positions are unchanged; only which
/// track carries them, except that with `hidden` > 0 both are unseen for that many frames around
/// each swap (centred on it), the second (`b`) `stagger` frames longer. Returns the swaps in time
/// order. Throws std::invalid_argument naming the take for an index out of range.
std::vector<TrajectorySwap> swap_at_close_approaches(Take& t, std::vector<size_t> among, double within, size_t hidden = 0, size_t stagger = 0);

/// The markers named as fingertips (<Finger>_Tip, any case, after a prefix such as "Hand:"), in
/// the take's order: what `perturb` disturbs unless told other markers.
std::vector<size_t> fingertip_markers(const Take& t);

}  // namespace ft::sim
