// A model bundle: a directory with model.json (both networks' weights, normalisation,
// layouts, training configuration, provenance, measured errors) and ONNX files.
#pragma once
#include <optional>
#include <string>

#include "fingertrack/core/geometry.h"
#include "fingertrack/core/labelling.h"
#include "fingertrack/core/mlp.h"
#include "fingertrack/core/topology.h"

namespace ft {

struct ModelBundle {
  LabellerKind labeller_kind = LabellerKind::Assignment;
  MlpWeights labeller;
  MlpWeights pose;
  /// Optional: the 20 joint centres (joint_index order, over the scale) from the same inputs as
  /// the pose estimator; no layers when the bundle predicts skin markers only.
  MlpWeights centres;
  bool has_centres() const { return !centres.layers.empty(); }
  std::string features = "spherical";  ///< (r/scale, azimuth/pi, elevation/(pi/2)) per marker, hand frame, right hand
  double default_scale = 0.15;         ///< hand scale (m) used until a calibration or the take gives one
  std::string info_json = "{}";        ///< training configuration, provenance, measured errors
};

/// Writes dir/model.json (creates dir).
void write_bundle(const std::string& dir, const ModelBundle& b);
/// Reads dir/model.json, checking every field (shapes, finite weights of sane magnitude, known
/// activations); errors name the file and the key.
ModelBundle read_bundle(const std::string& dir);

/// calibration.json from `fingertrack calibrate`: the rigid body's mounting and the hand scale.
struct CalibrationFile {
  Pose hand_T_body;
  double scale = 0;  ///< metres
  std::optional<Side> side;  ///< when the file says
};
/// Reads a calibration file, checking every field (a unit quaternion, a translation within a
/// metre, a plausible scale, a known side); errors name the file and the key.
CalibrationFile read_calibration(const std::string& path);
/// Writes a calibration file read_calibration reads back; extra_json (an object's text) adds
/// fields of the writer's own (source, fit figures, a note). Throws std::runtime_error naming
/// the file when it cannot be written.
void write_calibration(const std::string& path, const CalibrationFile& c, const std::string& extra_json = "{}");

/// The directory of the shipped default model: $FINGERTRACK_MODEL, else an installed copy
/// (PREFIX/share/fingertrack/models/default beside the binary or library that runs), else
/// models/default of the source tree it was built from (compiled in), else ./models/default.
std::string default_model_dir();
/// PREFIX/share/fingertrack of an installed copy (found from the binary or library that runs),
/// or "" when this one is not installed.
std::string installed_data_dir();

}  // namespace ft
