// Decoding the labeller's outputs into a valid one-to-one assignment of the five
// fingertip candidates to the fingers, with a confidence per marker.
#pragma once
#include <array>
#include <string>

namespace ft {

enum class LabellerKind {
  Codes,       ///< the paper's: 5 outputs, one finger code (0.1 … 0.9) per input slot
  Assignment,  ///< ours: 5 x 5 logits (slot-major), softmax over fingers per slot
};
/// The paper's finger codes, the Codes labeller's targets: thumb 0.1, index 0.3, middle 0.5,
/// ring 0.7, pinky 0.9 (the one definition: training, decoding and the tracker use it).
inline constexpr std::array<float, 5> kFingerCodes{0.1f, 0.3f, 0.5f, 0.7f, 0.9f};
LabellerKind parse_labeller_kind(const std::string& s);
std::string labeller_kind_name(LabellerKind k);
/// Number of network outputs of a labeller kind.
constexpr int labeller_outputs(LabellerKind k) { return k == LabellerKind::Codes ? 5 : 25; }

struct Labels {
  std::array<int, 5> finger_of_slot{};  ///< 0 thumb … 4 pinky
  std::array<float, 5> confidence{};    ///< per slot, 0..1
  float min_confidence = 0;
};

/// Codes: cost |output - code|, best permutation; confidence 1 - distance to the assigned
/// code / 0.1 (half the spacing between codes), clamped to [0, 1].
Labels decode_codes(const float* out5) noexcept;
/// -log softmax of each slot's five logits: cost[slot][finger].
void assignment_costs(const float* logits25, std::array<std::array<float, 5>, 5>& cost) noexcept;
/// Assignment: cost -log softmax, best permutation; confidence = the assigned probability.
Labels decode_assignment(const float* logits25) noexcept;
inline Labels decode_labels(LabellerKind k, const float* out) noexcept {
  return k == LabellerKind::Codes ? decode_codes(out) : decode_assignment(out);
}

}  // namespace ft
