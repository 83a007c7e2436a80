// Statistics that describe how a hand moves in a take, for comparing the simulator
// with real captures: fingertip distances to the back of the hand, tip-to-tip
// distances, tip speeds and accelerations.
#pragma once
#include <map>
#include <string>
#include <vector>

#include "fingertrack/core/take.h"

namespace ft {

struct Summary {
  size_t n = 0;
  double mean = 0, sd = 0, p5 = 0, p50 = 0, p95 = 0;
};
/// Summary of a sample (NaNs skipped).
Summary summarize(std::vector<double> v);

struct RealismStats {
  std::vector<std::string> order;       ///< row names in a stable order
  std::map<std::string, Summary> rows;  ///< e.g. "tip_to_dorsal Thumb" (mm), "tip_speed Index" (mm/s)
};

/// Finds the five fingertip markers (Thumb_Tip, …, or thumb_tip/little_tip as in Qualisys
/// files) and the rigid body (its marker centroid stands for the back of the hand).
/// Derivatives use central differences over ±20 ms, so captures at 100 Hz and 240 Hz compare.
/// Throws std::invalid_argument when tips or the rigid body are missing.
RealismStats realism_stats(const Take& take, const std::string& body = "Hand");

}  // namespace ft
