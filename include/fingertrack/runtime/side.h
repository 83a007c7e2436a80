// Which hand a take shows, from the fingertips alone. The tracker runs through the take twice,
// as a right hand and as a left one (mirrored z -> -z into the right hand the model knows);
// per frame, the doubt is how unsure the labeller is of the least sure finger the tracker
// labelled (-log p, capped as in label_filter.h). A hand taken for the wrong side still fits
// on the whole, but its labeller keeps doubting some finger the tracks say it is; the right
// side rarely does. The per-frame differences are averaged over stretches of about a second
// (poses change on that scale, frames within one do not) and the stretches that tell go into
// an exact Wilcoxon signed-rank test: decided only when it is decisive, never a guess.
#pragma once
#include <functional>
#include <string>

#include "fingertrack/io/bundle.h"
#include "fingertrack/runtime/tracker.h"

namespace ft {

struct SideDecision {
  std::optional<Side> side;  ///< nullopt when not decided
  int for_right = 0;       ///< stretches that fit a right hand better
  int for_left = 0;        ///< and a left hand
  double p = 1;            ///< two-sided signed-rank test over those stretches
  double mean_nats = 0;    ///< mean difference per frame (left's doubt minus right's)
  size_t frames = 0;       ///< frames the tracker labelled
  bool decided() const { return side.has_value(); }
  /// "right (21 of 22 stretches that tell fit it better, p = 4e-06; 7200 frames)" or why not decided.
  std::string describe() const;
};

/// Decides from n frames (frame(i) gives frame i, in order, each exactly once per pass; it is
/// called twice per frame). cfg: the tracker's configuration but for the side; stretch_frames:
/// frames per stretch (about a second's worth); a stretch tells when its mean differs by
/// min_nats or more; decided when p < max_p.
SideDecision decide_side(const ModelBundle& bundle, const TrackerConfig& cfg, size_t n, const std::function<FrameInput(size_t)>& frame,
                         size_t stretch_frames, double max_p = 0.005, double min_nats = 0.05);

/// Two-sided p of the exact Wilcoxon signed-rank test of values (zeros left out), ties by mid-ranks.
double signed_rank_p(const std::vector<double>& values);

}  // namespace ft
