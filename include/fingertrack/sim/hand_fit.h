// Fitting one person's hand model to five labelled fingertips and the rigid body alone.
//
// The unknowns are a small set of the simulator's hand parameters (hand length, each finger's
// length, palm length and knuckle spacing, knuckle positions, splay, the thumb's base, rest
// direction and opposition) and the rigid body's mounting, each with the population's prior
// (sample_hand); and the joint angles of every frame used. The fit is a maximum a posteriori
// estimate by Levenberg-Marquardt over all of them together (the frames' angles eliminated by
// their Schur complement), with a robust (Cauchy) loss on the tips so that a mislabelled frame
// cannot pull it, and a faint preference for straight joints that breaks the ties of a finger's
// redundant angles: a finger too long would have to bend to reach its tip in the frames where
// it is straight, one too short cannot reach it at all, so the straight and spread poses fix
// each finger's length. What the tips cannot tell (the split of a finger's length between its
// phalanges, the soft tissue under the markers) is left at the population's mean and not
// fitted; a fitted parameter the take did not constrain keeps about its prior uncertainty,
// and the fit says so (HandFit::Param::constrained).
#pragma once
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "fingertrack/core/geometry.h"
#include "fingertrack/sim/hand_model.h"
#include "fingertrack/core/topology.h"

namespace ft::sim {

struct HandFitOptions {
  int frames = 240;          ///< frames used: half spread over the take, half its most distinct poses
  int iterations = 40;       ///< Levenberg-Marquardt iterations at most
  double tip_sigma = 0.0015; ///< expected tip residual (m): noise, skin sliding, model error
  double cauchy = 3.0;       ///< residuals beyond this many sigmas count less and less (Cauchy)
  /// Weights (per rad^2) of the preferences that break the ties of redundant angles: the
  /// thumb's MCP and IP near straight, a finger's DIP near 2/3 of its PIP.
  double thumb_weight = 0.3, dip_weight = 0.3;
  /// Weight of a finger's preference for a straight PIP. With the DIP coupled a finger has no
  /// redundant angle, so this only decides its length: a longer finger reaches the same tips
  /// bent a little more, and nothing else stops it. Too strong, it pulls every finger short
  /// (3-4 mm on one motion at 0.3); off, the fingers come out long (2.4 mm on others); 0.1 kept
  /// both within about a millimetre (measured on exact tips; docs/adapt.md).
  double pip_weight = 0.1;
  /// Prior on the rigid body's mounting error, around the calibration given: a rotation of the
  /// whole hand is nearly the same to the tips as flexing every knuckle, so it is not left free.
  double mount_sd_m = 0.002, mount_sd_rad = 0.035;
  /// Radius of the markers (m): the lab's choice, given, not fitted. How far a marker sits off
  /// the bone is not told by the tips (on simulated takes with 12 mm markers the fit's residual
  /// was lowest with 4-8 mm markers assumed, not 12); taken wrong, it moves every finger
  /// (docs/adapt.md, "Larger markers").
  double marker_radius = 0.002;
};

struct HandFit {
  /// One fitted parameter: its value and standard deviation before (the population) and after.
  struct Param {
    std::string name, unit;  ///< e.g. "hand_length", "m"
    double prior_mean = 0, prior_sd = 0;
    double value = 0, sd = 0;
    /// The take narrowed it to less than half the prior's spread; otherwise it stays near the
    /// prior (and the simulated hands around the fit keep the population's spread of it).
    bool constrained = false;
  };
  std::vector<Param> params;   ///< in the order of the parameter vector
  /// What a user measures, derived from the parameters (their uncertainty propagated): each
  /// finger's length (sum of its segments), the hand length, the knuckle span (index to little
  /// MCP) and the thumb base's distance from the middle knuckle, in metres. Hand length and
  /// finger factors trade off against each other, so a finger's length can be well known while
  /// neither parameter alone is.
  std::vector<Param> measures;
  std::vector<double> theta;   ///< the parameter vector (internal units: log factors, metres, radians)
  std::vector<double> cov;     ///< its posterior covariance, row-major, n x n
  HandParams hand;             ///< the fitted hand (right-hand description, side as given)
  /// The rigid body's mounting error found: p_fitted_hand = correction * p_given_hand (the
  /// hand frame the tips were given in, a left hand mirrored into a right one).
  Pose correction;
  double rms_m = 0;            ///< tip residual, rms over the frames used (m)
  double median_m = 0;         ///< its median
  size_t frames_used = 0, frames_given = 0;
  int iterations = 0;
  double seconds = 0;
};

/// Fits a hand to fingertips given per frame in finger order, in the hand frame of the take's
/// calibration (identity: the rigid body's frame), as measured (a left hand not mirrored).
/// Throws std::invalid_argument with fewer than 30 frames.
HandFit fit_hand(const std::vector<std::array<Vec3, 5>>& tips_hand, Side side, const HandFitOptions& opt = {});

/// The hand of a parameter vector (as fit_hand's, same side and prior).
HandParams hand_of_theta(const HandFit& fit, const std::vector<double>& theta);

/// The tip markers (nail markers, hand frame, as measured: mirrored for a left hand) of a hand
/// in a pose, skin sliding left out.
std::array<Vec3, 5> tip_markers(const HandParams& h, const Dof& q);

/// hand.json: the fitted hand (hand_to_json's fields), every parameter with its prior and
/// posterior, which ones the take constrained, the mounting correction and the residuals.
std::string hand_fit_to_json(const HandFit& fit);

}  // namespace ft::sim
