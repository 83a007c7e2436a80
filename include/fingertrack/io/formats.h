// Recording formats: C3D, Motive CSV 1.21-1.23, Qualisys TSV, BVH.
#pragma once
#include <string>
#include <vector>

#include "fingertrack/core/take.h"

namespace ft {

struct ReadOptions {
  std::string rigid_body_name = "Hand";
  /// Markers to solve the rigid body from when the file stores no pose. Empty: the
  /// markers named "hand_*" (case-insensitive) when there are three or more.
  std::vector<std::string> rigid_body_markers;
  double bvh_unit_m = 0.01;  ///< BVH stores no unit; centimetres unless told
};

/// The extension of a path's file name, lower case, without the dot ("c3d"; "" when none).
std::string file_extension(const std::string& path);
/// Reads any supported file, chosen by extension (.c3d .csv .tsv .bvh) or content.
Take read_take(const std::string& path, const ReadOptions& opt = {});
/// Writes .c3d or .csv (Motive 1.23) by extension.
void write_take(const std::string& path, const Take& take);

Take read_c3d(const std::string& path);

struct C3dWriteOptions {
  bool big_endian = false;          ///< MIPS byte order (processor type 86) instead of Intel
  bool integer = false;             ///< 16-bit integer storage instead of float
  double integer_scale_mm = 0.1;    ///< mm per integer unit (0.1 mm covers +-3.2 m)
};
/// Writes points in mm (float, Intel order unless told), rigid bodies in a FINGERTRACK parameter group.
void write_c3d(const std::string& path, const Take& take);
void write_c3d(const std::string& path, const Take& take, const C3dWriteOptions& opt);

Take read_motive_csv(const std::string& path);
void write_motive_csv(const std::string& path, const Take& take);

Take read_qualisys_tsv(const std::string& path);

}  // namespace ft
