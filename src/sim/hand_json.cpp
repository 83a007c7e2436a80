// hand.json / truth.json's hand: the kinematic hand's parameters as JSON and back. Beside the
// hand model (ft_hand), so that the C API and the Python module read an adapted model's hand
// without the simulator.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "fingertrack/core/error.h"
#include "fingertrack/io/json_field.h"
#include "fingertrack/sim/hand_model.h"

namespace ft::sim {

std::string hand_to_json(const HandParams& h) {
  nlohmann::json j;
  auto v3 = [](const Vec3& v) { return std::vector<double>{v.x(), v.y(), v.z()}; };
  j["hand_length_m"] = h.hand_length;
  j["side"] = side_name(h.side);
  j["group"] = h.group;
  j["wrist"] = v3(h.wrist);
  for (int f = 0; f < kFingers; ++f) {
    auto& fj = j["fingers"][std::string(finger_name(f))];
    fj["base"] = v3(h.base[f]);
    fj["segments_m"] = h.seg[f];
    fj["splay_rad"] = h.splay[f];
    fj["skin_m"] = h.skin[f];
  }
  j["thumb_rest_rad"] = {h.thumb_yaw, h.thumb_pitch, h.thumb_roll};
  j["opposition"] = h.opposition;
  j["marker_radius_m"] = h.marker_radius;
  j["hand_T_body"] = {{"q_xyzw", {h.hand_T_body.q.x(), h.hand_T_body.q.y(), h.hand_T_body.q.z(), h.hand_T_body.q.w()}},
                      {"t", v3(h.hand_T_body.t)}};
  for (const auto& m : h.body_markers) j["body_markers"].push_back({{"name", m.name}, {"p_body", v3(m.p_body)}});
  return j.dump(1);
}

HandParams hand_from_json(const std::string& text) {
  const auto j = nlohmann::json::parse(text);
  auto v3 = [](const nlohmann::json& a) { return Vec3(a.at(0).get<double>(), a.at(1).get<double>(), a.at(2).get<double>()); };
  HandParams h;
  h.hand_length = j.at("hand_length_m");
  h.side = parse_side(j.at("side").get<std::string>());
  h.group = j.at("group");
  h.wrist = v3(j.at("wrist"));
  for (int f = 0; f < kFingers; ++f) {
    const auto& fj = j.at("fingers").at(std::string(finger_name(f)));
    h.base[f] = v3(fj.at("base"));
    h.seg[f] = fj.at("segments_m");
    h.splay[f] = fj.at("splay_rad");
    h.skin[f] = fj.at("skin_m");
  }
  const auto tr = j.at("thumb_rest_rad");
  h.thumb_yaw = tr.at(0);
  h.thumb_pitch = tr.at(1);
  h.thumb_roll = tr.at(2);
  h.opposition = j.at("opposition");
  h.marker_radius = j.at("marker_radius_m");
  const auto& q = j.at("hand_T_body").at("q_xyzw");
  h.hand_T_body.q = quat_from_xyzw(q.at(0), q.at(1), q.at(2), q.at(3));
  h.hand_T_body.t = v3(j.at("hand_T_body").at("t"));
  h.body_markers.clear();
  for (const auto& m : j.at("body_markers")) h.body_markers.push_back({m.at("name"), v3(m.at("p_body"))});
  return h;
}

HandParams read_hand_json(const std::string& path) {
  const nlohmann::json doc = read_json_file(path, "a hand description");
  // hand.json of adapt ("hand" inside), a simulated take's truth.json ("hand"), or the hand itself.
  const nlohmann::json& h = doc.is_object() && doc.contains("hand") ? doc["hand"] : doc;
  try {
    return hand_from_json(h.dump());
  } catch (const std::exception& e) {
    throw FormatError(path, "hand", std::string("not a hand description: ") + e.what());
  }
}

std::optional<HandParams> adapted_hand(const std::string& model_dir, const std::string& mode, const std::string& calibration_used, Side side,
                                       const FitRuleWords& w) {
  const std::string hand_path = model_dir + "/hand.json";
  if (mode == "off" || (mode == "auto" && !std::filesystem::exists(hand_path))) return std::nullopt;
  if (!std::filesystem::exists(hand_path))
    throw std::invalid_argument(hand_path + ": " + w.option + " on needs the hand 'fingertrack adapt' fitted, and " + model_dir + " has none");
  const std::string own = model_dir + "/calibration.json";
  std::error_code ec;
  if (calibration_used.empty() || !std::filesystem::equivalent(calibration_used, own, ec))
    throw std::invalid_argument(hand_path + ": the fitted hand lives in the frame of " + own + ", but " + w.solved_with + " " +
                                (calibration_used.empty() ? std::string("no calibration") : calibration_used) +
                                ": use the model's own calibration, or " + w.option + " off");
  HandParams hand = read_hand_json(hand_path);
  if (hand.side != side)
    throw std::invalid_argument(hand_path + ": fitted on a " + std::string(side_name(hand.side)) + " hand, " + w.taken_for + " " +
                                std::string(side_name(side)) + " one (" + w.side_hint + w.option + " off)");
  return hand;
}

}  // namespace ft::sim
