// libFuzzer target: the Motive CSV reader (1.21-1.24), then what it read written as 1.23 and
// read again. A reader may reject an input with a FormatError naming the line; anything else
// is a finding.
#include "fingertrack/core/error.h"
#include "fingertrack/io/formats.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static ft::fuzz::MemFile in, out;
  try {
    const ft::Take t = ft::read_motive_csv(in.write(data, size));
    t.check_consistent();
    ft::write_motive_csv(out.path(), t);
    const ft::Take u = ft::read_motive_csv(out.path());
    if (u.frames != t.frames) __builtin_trap();
  } catch (const ft::FormatError&) {
  }
  return 0;
}
