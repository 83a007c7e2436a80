// Hand topology and marker layouts (SPEC §3): five fingers, four points each.
#pragma once
#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace ft {

inline constexpr int kFingers = 5;
inline constexpr int kLevels = 4;   ///< thumb CMC/MCP/IP/Tip, fingers MCP/PIP/DIP/Tip
inline constexpr int kJoints = kFingers * kLevels;
inline constexpr int kTipLevel = 3;

enum class Finger : int { Thumb = 0, Index, Middle, Ring, Pinky };

/// Which hand: the one encoding of the side in the project. A left hand is a right one mirrored
/// through the hand frame's z = 0 (SPEC §4). Files and the command line say "right"/"left", the C
/// API int left_hand (0/1); both are converted where they come in.
enum class Side : unsigned char { Right, Left };
/// "right" or "left".
std::string_view side_name(Side s) noexcept;
/// Parses "right"/"left" (case-insensitive); throws std::invalid_argument otherwise.
Side parse_side(std::string_view s);
/// "right"/"left" (case-insensitive) as a side; nullopt for anything else.
std::optional<Side> side_from_name(std::string_view s) noexcept;

/// Index 0..19 of a joint: finger-major, proximal to distal.
constexpr int joint_index(int finger, int level) { return finger * kLevels + level; }
constexpr int joint_finger(int joint) { return joint / kLevels; }
constexpr int joint_level(int joint) { return joint % kLevels; }

/// "Thumb", "Index", ...
std::string_view finger_name(int finger);
/// "CMC"/"MCP"/"IP"/"Tip" for the thumb, "MCP"/"PIP"/"DIP"/"Tip" for the others.
std::string_view level_name(int finger, int level);
/// "<Finger>_<Joint>", e.g. "Index_PIP".
std::string joint_name(int joint);

/// Case-insensitive comparison.
bool iequals(std::string_view a, std::string_view b);
/// The part of a label after its last ':' (Motive's asset prefix "Hand:Index_PIP").
std::string_view strip_prefix(std::string_view label);
/// Joint index for a label such as "hand:index_pip"; nullopt when it names no joint.
std::optional<int> joint_from_label(std::string_view label);
/// The finger whose tip a label names ("Index_Tip", "hand:little_tip"); nullopt for any other label.
std::optional<int> fingertip_from_label(std::string_view label);

enum class Layout { Train20, Live5 };
/// Parses "train20" / "live5"; throws std::invalid_argument otherwise.
Layout parse_layout(std::string_view s);
std::string_view layout_name(Layout l);
/// The joints a layout puts markers on.
std::vector<int> layout_joints(Layout l);

}  // namespace ft
