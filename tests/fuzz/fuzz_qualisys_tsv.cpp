// libFuzzer target: the Qualisys TSV reader through read_take, which also solves the rigid
// body from the hand_* markers. A reader may reject an input with a FormatError naming the line;
// anything else is a finding.
#include "fingertrack/core/error.h"
#include "fingertrack/io/formats.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static ft::fuzz::MemDir dir;
  try {
    // By extension, through read_take: the rigid-body solve from the markers runs too.
    const ft::Take t = ft::read_take(dir.write("take.tsv", data, size) + "/take.tsv");
    t.check_consistent();
  } catch (const ft::FormatError&) {
  }
  return 0;
}
