// libFuzzer target for the NatNet decoders: any bytes, any supported version. A decoder may
// reject the input (NatNetError) but must not crash, hang or read outside the buffer (ASan).
// Built by the "fuzz" preset (clang); scripts/fuzz runs it. Seeds: shared/fixtures/natnet.
#include <cstddef>
#include <cstdint>
#include <span>

#include "fingertrack/live/natnet.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace ft::natnet;
  if (size < 1) return 0;
  // The first byte picks the version; the rest is the packet.
  static const Version versions[] = {{2, 0, 0, 0}, {2, 6, 0, 0}, {2, 9, 0, 0}, {2, 11, 0, 0}, {3, 0, 0, 0}, {3, 1, 0, 0}, {4, 0, 0, 0}, {4, 1, 0, 0}};
  const Version& v = versions[data[0] % 8];
  const std::span<const uint8_t> p(data + 1, size - 1);
  static Frame f;  // reused as the client does
  ModelDef m;
  try {
    decode_frame(p, v, f);
    std::vector<uint8_t> out;
    encode_frame(f, v, out);  // what decodes must encode
    Frame g;
    decode_frame(out, v, g);
  } catch (const NatNetError&) {
  }
  try {
    decode_model_def(p, v, m);
  } catch (const NatNetError&) {
  }
  try {
    decode_server_info(p);
  } catch (const NatNetError&) {
  }
  try {
    decode_sender(p);
  } catch (const NatNetError&) {
  }
  try {
    decode_string(p);
  } catch (const NatNetError&) {
  }
  return 0;
}
