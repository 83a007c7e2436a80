// libFuzzer target: the calibration reader. What it accepts must be a rotation (a unit
// quaternion), a finite translation and a positive scale. A reader may reject an input with a
// FormatError naming the key; anything else is a finding.
#include <cmath>

#include "fingertrack/io/bundle.h"
#include "fingertrack/core/error.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static ft::fuzz::MemFile in;
  try {
    const ft::CalibrationFile c = ft::read_calibration(in.write(data, size));
    if (std::abs(c.hand_T_body.q.norm() - 1) > 1e-9 || !std::isfinite(c.hand_T_body.t.norm()) || !(c.scale > 0)) __builtin_trap();
  } catch (const ft::FormatError&) {
  }
  return 0;
}
