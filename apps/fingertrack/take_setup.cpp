#include "take_setup.h"

#include <cmath>
#include <filesystem>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "fingertrack/core/error.h"
#include "fingertrack/io/json_field.h"
#include "fingertrack/runtime/solve.h"
#include "fingertrack/sim/capture.h"

namespace ft::cli {

FoundCalibration find_calibration(const std::string& model_dir, const std::string& given) {
  FoundCalibration c{given, std::nullopt};
  if (c.path.empty() && std::filesystem::exists(model_dir + "/calibration.json")) c.path = model_dir + "/calibration.json";
  if (!c.path.empty()) c.cal = read_calibration(c.path);
  return c;
}

void check_calibration_side(const FoundCalibration& c, const std::string& take_path, Side side, const char* verb) {
  if (c.cal && c.cal->side && *c.cal->side != side)
    throw std::invalid_argument(c.path + ": calibrated on a " + std::string(side_name(*c.cal->side)) + " hand, but " + take_path + " is " + verb +
                                " as a " + std::string(side_name(side)) + " hand");
}

TakeSetup setup_take(const std::string& take_path, const Take& in, const RigidBodyTrack& body, const ModelBundle& bundle,
                     const std::string& model_dir, const std::string& side, const std::string& calibration, double scale, TrackerConfig cfg) {
  TakeSetup s;
  const FoundCalibration found = find_calibration(model_dir, calibration);
  s.calibration_path = found.path;
  s.cal = found.cal;
  if (s.cal) {
    cfg.hand_T_body = s.cal->hand_T_body;
    cfg.scale = s.cal->scale;
  }
  if (scale > 0) cfg.scale = scale;
  if (!(cfg.scale > 0)) cfg.scale = take_scale(five_tip_frames(in, body, cfg.hand_T_body.inverse()));  // a pass over the take, only when no scale is given
  if (side == "auto" || side == "detect") {
    // The take's names, else its fingertips; never a silent guess.
    if (const auto it = in.meta.find("hand_side"); side == "auto" && it != in.meta.end() && (it->second == "left" || it->second == "right")) {
      cfg.side = parse_side(it->second);
      s.side_how = "from the take's names";
    } else if (side == "auto" && s.cal && s.cal->side) {
      // The calibration was made on one hand's rigid body (adapt's says which hand it fitted).
      cfg.side = *s.cal->side;
      s.side_how = "from the calibration " + s.calibration_path;
    } else {
      // The tracker through the take as either hand (side.h).
      const auto d = detect_take_side(in, body, bundle, cfg);
      if (!d.decided()) throw std::invalid_argument(take_path + ": which hand it is was " + d.describe() + ": give --side left or --side right");
      cfg.side = *d.side;
      const size_t name = side_name(*d.side).size();
      s.side_how = "from the fingertips: " + d.describe().substr(name + 2, d.describe().size() - name - 3);
    }
  } else {
    cfg.side = parse_side(side);
  }
  check_calibration_side(found, take_path, cfg.side, "solved");
  if (!std::isfinite(cfg.scale)) cfg.scale = 0;  // the tracker estimates it online
  s.cfg = cfg;
  return s;
}

}  // namespace ft::cli
