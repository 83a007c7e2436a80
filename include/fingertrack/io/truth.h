// Ground truth stored beside a simulated take: <file>.truth.json (hand, labels, joint angles,
// options, and the fingerprint of the take it belongs to) and <file>.truth.c3d (joint
// centres, true marker positions, the canonical hand frame), e.g. take.c3d.truth.json.
#pragma once
#include <map>
#include <string>
#include <vector>

#include "fingertrack/core/take.h"

namespace ft {

struct Truth {
  std::string hand_json = "{}";     ///< hand parameters (sim::hand_to_json)
  std::string options_json = "{}";  ///< how the take was made
  std::map<std::string, std::string> labels;  ///< take track -> joint name, "rigid:<marker>" or "ghost"
  Take points;  ///< JC_<joint>, JC_Wrist (joint centres), TM_<joint> (noise-free markers), rigid body "HandFrame"
  std::vector<std::string> dof_names;
  std::vector<std::vector<float>> dof;  ///< joint angles per frame (radians)
};

/// "<take>.truth.json" and "<take>.truth.c3d" for a take path (the whole file name, so takes
/// that differ only in their extension keep truths of their own).
std::string truth_json_path(const std::string& take_path);
std::string truth_c3d_path(const std::string& take_path);
/// Whether a ground truth lies beside the take (read_truth still checks that it is the take's).
bool has_truth(const std::string& take_path);

/// Size and a hash of 16 blocks of 64 KiB spread over the file, "BYTES:HEX".
std::string take_fingerprint(const std::string& take_path);

/// Writes the truth of the take at take_path, which must have been written already: its
/// fingerprint is recorded.
void write_truth(const std::string& take_path, const Truth& t);
/// Reads the truth of a take; throws FormatError when absent, malformed or written for
/// another file (fingerprint or frame count differ). Without with_dof the joint angles are
/// left out (dof stays empty): scoring a long take needs only the labels and the points.
/// Without with_points the positions are left out too (points is the C3D's layout: its names
/// and frame count, checked all the same, no positions): a long take's truth is then read block by block (C3dReader on
/// truth_c3d_path).
Truth read_truth(const std::string& take_path, bool with_dof = true, bool with_points = true);

}  // namespace ft
