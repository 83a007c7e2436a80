// UTF-8 checks for text that arrives from the network or from files (names in NatNet packets,
// C3D labels): such bytes are untrusted, and a JSON writer or a terminal must never see an
// invalid sequence. Header-only, so that the NatNet decoder can be built and fuzzed alone.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace ft {

/// Length of the valid UTF-8 sequence starting at s[i] (1-4), or 0 when it is not one
/// (RFC 3629: no overlong forms, no surrogates, nothing above U+10FFFF).
inline size_t utf8_sequence(std::string_view s, size_t i) noexcept {
  const auto b = [&](size_t k) { return static_cast<uint8_t>(s[k]); };
  const uint8_t c = b(i);
  if (c < 0x80) return 1;
  size_t n;
  uint8_t lo = 0x80, hi = 0xBF;  // the allowed range of the second byte
  if (c >= 0xC2 && c <= 0xDF) n = 2;
  else if (c >= 0xE0 && c <= 0xEF) {
    n = 3;
    if (c == 0xE0) lo = 0xA0;
    if (c == 0xED) hi = 0x9F;
  } else if (c >= 0xF0 && c <= 0xF4) {
    n = 4;
    if (c == 0xF0) lo = 0x90;
    if (c == 0xF4) hi = 0x8F;
  } else {
    return 0;
  }
  if (i + n > s.size()) return 0;
  if (b(i + 1) < lo || b(i + 1) > hi) return 0;
  for (size_t k = 2; k < n; ++k)
    if (b(i + k) < 0x80 || b(i + k) > 0xBF) return 0;
  return n;
}

/// Whether s is valid UTF-8.
inline bool valid_utf8(std::string_view s) noexcept {
  for (size_t i = 0; i < s.size();) {
    const size_t n = utf8_sequence(s, i);
    if (!n) return false;
    i += n;
  }
  return true;
}

/// s with every byte that does not start a valid sequence replaced by U+FFFD; valid input is
/// left as it is (and not copied).
inline void make_valid_utf8(std::string& s) {
  if (valid_utf8(s)) return;
  std::string out;
  out.reserve(s.size() + 8);
  for (size_t i = 0; i < s.size();) {
    const size_t n = utf8_sequence(s, i);
    if (n) {
      out.append(s, i, n);
      i += n;
    } else {
      out += "\xEF\xBF\xBD";
      ++i;
    }
  }
  s.swap(out);
}

}  // namespace ft
