// libFuzzer target for the NatNet decoders and the frame sequencer: each input is a datagram,
// decoded as every supported bitstream version. A decoder may reject it (NatNetError) but
// must not crash, hang or read outside the buffer (ASan); what decodes must encode and decode
// again; strings come out valid UTF-8. Seeds: Motive's packets in shared/fixtures/natnet.
#include <cstddef>
#include <cstdint>
#include <span>

#include "fingertrack/live/natnet.h"
#include "fingertrack/live/sequencer.h"
#include "fingertrack/core/utf8.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace ft::live::natnet;
  static const Version versions[] = {{2, 0, 0, 0}, {2, 6, 0, 0}, {2, 9, 0, 0}, {2, 11, 0, 0}, {3, 0, 0, 0}, {3, 1, 0, 0}, {4, 0, 0, 0}, {4, 1, 0, 0}, {4, 2, 0, 0}, {4, 3, 0, 0}, {4, 5, 0, 0}};
  static Frame f;  // reused as the client does
  static FrameSequencer seq(1e7);
  const std::span<const uint8_t> p(data, size);
  for (const Version& v : versions) {
    try {
      decode_frame(p, v, f);
      seq.next(f.frame_number, f.stamp_transmit, f.timestamp);
      for (const auto& ms : f.marker_sets)
        if (!ft::valid_utf8(ms.name)) __builtin_trap();
      std::vector<uint8_t> out;
      encode_frame(f, v, out);  // what decodes must encode
      Frame g;
      decode_frame(out, v, g);
      if (g.frame_number != f.frame_number || g.rigid_bodies.size() != f.rigid_bodies.size()) __builtin_trap();
    } catch (const NatNetError&) {
    }
    try {
      ModelDef m;
      decode_model_def(p, v, m);
      for (const auto& r : m.rigid_bodies)
        if (!ft::valid_utf8(r.name)) __builtin_trap();
    } catch (const NatNetError&) {
    }
  }
  try {
    if (!ft::valid_utf8(decode_server_info(p).app_name)) __builtin_trap();
  } catch (const NatNetError&) {
  }
  try {
    if (!ft::valid_utf8(decode_sender(p).name)) __builtin_trap();
  } catch (const NatNetError&) {
  }
  try {
    if (!ft::valid_utf8(decode_string(p))) __builtin_trap();
  } catch (const NatNetError&) {
  }
  return 0;
}
