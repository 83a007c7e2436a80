#include "fingertrack/core/topology.h"

#include <cctype>
#include <stdexcept>

namespace ft {

namespace {
constexpr std::array<std::string_view, kFingers> kFingerNames{"Thumb", "Index", "Middle", "Ring", "Pinky"};
constexpr std::array<std::string_view, kLevels> kThumbLevels{"CMC", "MCP", "IP", "Tip"};
constexpr std::array<std::string_view, kLevels> kFingerLevels{"MCP", "PIP", "DIP", "Tip"};
}  // namespace

std::string_view finger_name(int finger) { return kFingerNames.at(static_cast<size_t>(finger)); }

std::string_view level_name(int finger, int level) {
  return finger == 0 ? kThumbLevels.at(static_cast<size_t>(level)) : kFingerLevels.at(static_cast<size_t>(level));
}

std::string joint_name(int joint) {
  const int f = joint_finger(joint), l = joint_level(joint);
  return std::string(finger_name(f)) + "_" + std::string(level_name(f, l));
}

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(a[i])) != std::tolower(static_cast<unsigned char>(b[i]))) return false;
  return true;
}

std::string_view strip_prefix(std::string_view label) {
  const auto pos = label.rfind(':');
  return pos == std::string_view::npos ? label : label.substr(pos + 1);
}

std::optional<int> joint_from_label(std::string_view label) {
  const auto name = strip_prefix(label);
  for (int j = 0; j < kJoints; ++j)
    if (iequals(name, joint_name(j))) return j;
  // "Little" is the other name of the pinky (Qualisys and clinical usage: little_tip).
  if (name.size() > 7 && iequals(name.substr(0, 7), "little_"))
    for (int l = 0; l < kLevels; ++l)
      if (iequals(name.substr(7), joint_name(joint_index(4, l)).substr(6))) return joint_index(4, l);
  return std::nullopt;
}

std::optional<int> fingertip_from_label(std::string_view label) {
  const auto j = joint_from_label(label);
  if (!j || joint_level(*j) != kTipLevel) return std::nullopt;
  return joint_finger(*j);
}

Layout parse_layout(std::string_view s) {
  if (iequals(s, "train20")) return Layout::Train20;
  if (iequals(s, "live5")) return Layout::Live5;
  throw std::invalid_argument("unknown marker layout '" + std::string(s) + "' (expected train20 or live5)");
}

std::string_view layout_name(Layout l) { return l == Layout::Train20 ? "train20" : "live5"; }

std::vector<int> layout_joints(Layout l) {
  std::vector<int> out;
  for (int j = 0; j < kJoints; ++j)
    if (l == Layout::Train20 || joint_level(j) == kTipLevel) out.push_back(j);
  return out;
}

std::string_view side_name(Side s) noexcept { return s == Side::Left ? "left" : "right"; }

std::optional<Side> side_from_name(std::string_view s) noexcept {
  if (iequals(s, "right")) return Side::Right;
  if (iequals(s, "left")) return Side::Left;
  return std::nullopt;
}

Side parse_side(std::string_view s) {
  if (const auto side = side_from_name(s)) return *side;
  throw std::invalid_argument("unknown hand side '" + std::string(s) + "' (expected right or left)");
}

}  // namespace ft
