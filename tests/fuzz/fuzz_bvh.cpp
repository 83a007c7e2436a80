// libFuzzer target: the BVH reader, forward kinematics, the take made of its joints, and the
// file written back and read again. A reader may reject an input with a FormatError naming
// the line; anything else is a finding.
#include "fingertrack/io/bvh.h"
#include "fingertrack/core/error.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static ft::fuzz::MemFile in, out;
  try {
    const ft::Bvh b = ft::read_bvh(in.write(data, size));
    const ft::Take t = ft::bvh_to_take(b, 0.01, in.path());
    t.check_consistent();
    ft::write_bvh(out.path(), b);
    const ft::Bvh c = ft::read_bvh(out.path());
    if (c.joints.size() != b.joints.size() || c.motion.size() != b.motion.size()) __builtin_trap();
  } catch (const ft::FormatError&) {
  }
  return 0;
}
