// libFuzzer target: the C3D reader, then what it read written back and read again. A reader
// may reject an input with a FormatError naming the byte; anything else is a finding.
#include "fingertrack/core/error.h"
#include "fingertrack/io/formats.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static ft::fuzz::MemFile in, out;
  try {
    const ft::Take t = ft::read_c3d(in.write(data, size));
    t.check_consistent();
    // What reads must write, and read back with the same shape.
    ft::write_c3d(out.path(), t);
    const ft::Take u = ft::read_c3d(out.path());
    if (u.frames != t.frames || u.markers.size() != t.markers.size()) __builtin_trap();
  } catch (const ft::FormatError&) {
  }
  return 0;
}
