// The pieces of serve's per-frame path: NatNet decode, the two trackers, the OSC bundle.
// The end-to-end figure (datagram read to OSC sent, over loopback) is bench/live_loopback.sh.
#include <benchmark/benchmark.h>

#include <utility>  // Boost 1.74 Asio needs it in C++20
#include <boost/asio.hpp>
#include <fstream>

#include "fingertrack/live/natnet.h"
#include "fingertrack/live/osc.h"
#include "fingertrack/core/topology.h"

namespace {

std::vector<uint8_t> fixture_frame() {
  std::ifstream in(std::string(FT_FIXTURES) + "/natnet/mocapframe_packet_v3.bin", std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void BM_DecodeMotiveFrame(benchmark::State& st) {
  const auto p = fixture_frame();
  if (p.empty()) return st.SkipWithError("fixture natnet/mocapframe_packet_v3.bin missing");
  ft::live::natnet::Frame f;
  for (auto _ : st) {
    ft::live::natnet::decode_frame(p, {3, 0, 0, 0}, f);
    benchmark::DoNotOptimize(f.frame_number);
  }
}
BENCHMARK(BM_DecodeMotiveFrame);

// One frame's OSC bundles to a UDP socket on loopback that nobody reads but the kernel; args:
// hands, largest datagram (1472: unfragmented on a 1,500-byte MTU; 4096: OscJack's buffer).
void BM_OscBundle(benchmark::State& st) {
  boost::asio::io_context io;
  boost::asio::ip::udp::socket sink(io, boost::asio::ip::udp::endpoint(boost::asio::ip::make_address("127.0.0.1"), 0));
  sink.set_option(boost::asio::socket_base::receive_buffer_size(8 << 20));
  const auto port = std::to_string(sink.local_endpoint().port());
  std::vector<ft::Side> sides = {ft::Side::Right, ft::Side::Left};
  sides.resize(st.range(0));
  ft::live::OscConfig cfg{"127.0.0.1:" + port, sides};
  cfg.max_datagram = static_cast<size_t>(st.range(1));
  ft::live::OscSender osc(cfg);
  std::vector<ft::live::HandState> hands(sides.size());
  std::array<char, 65536> buf;
  int32_t n = 0;
  for (auto _ : st) {
    ++n;
    osc.send(n, n / 240.0, hands);
    if (n % 512 == 0) {  // drain the socket now and then, outside the timing
      st.PauseTiming();
      boost::system::error_code ec;
      while (sink.available(ec) > 0) sink.receive(boost::asio::buffer(buf), 0, ec);
      st.ResumeTiming();
    }
  }
  st.counters["errors"] = static_cast<double>(osc.errors());
  st.counters["bundles"] = static_cast<double>(osc.bundles_per_frame());
}
BENCHMARK(BM_OscBundle)->Args({1, 1472})->Args({2, 1472})->Args({1, 4096})->Args({2, 4096});

}  // namespace
