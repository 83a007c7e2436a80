// NatNet client against the replay server over loopback (multicast and unicast, several
// versions), OSC bundles received by liblo, and the whole serve path with /status over HTTP.
#include <gtest/gtest.h>
#include <lo/lo.h>

#include <utility>  // Boost 1.74 Asio uses std::exchange without including it (C++20)
#include <boost/asio.hpp>
#include <algorithm>
#include <arpa/inet.h>
#include <atomic>
#include <chrono>
#include <map>
#include <cstring>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "fingertrack/io/bundle.h"
#include "fingertrack/core/joint_frames.h"
#include "fingertrack/live/natnet_net.h"
#include "fingertrack/live/osc.h"
#include "fingertrack/live/service.h"
#include "live/service_testing.h"
#include "fingertrack/sim/capture.h"
#include "fingertrack/core/topology.h"
#include "test_util.h"

namespace ft {
namespace {

using namespace std::chrono_literals;

Take live5_take(double seconds, Side side, uint64_t seed) {
  sim::SynthOptions o;
  o.motion.seconds = seconds;
  o.motion.seed = seed;
  o.capture.layout = Layout::Live5;
  o.capture.seed = seed;
  o.population.side = side;
  return sim::synthesize(o).capture.take;
}

// Each test its own ports: ctest runs test cases in parallel.
struct Ports {
  uint16_t command, data;
};

// A looping replay on the given ports.
live::natnet::ServerConfig replay_config(Ports p, double rate) {
  live::natnet::ServerConfig sc;
  sc.command_port = p.command;
  sc.data_port = p.data;
  sc.rate = rate;
  sc.loop = true;
  return sc;
}

void stream_and_check(const std::string& version, bool multicast, Ports ports, bool spin = false) {
  live::natnet::ServerConfig sc = replay_config(ports, 500);
  sc.version = live::natnet::Version::parse(version);
  sc.multicast = multicast;
  const Take take = live5_take(1, Side::Right, 3);
  auto stream = std::make_shared<const live::natnet::TakeStream>(std::vector<Take>{take});
  live::natnet::ReplayServer server(sc, stream);
  server.start();

  live::natnet::ClientConfig cc;
  cc.command_port = ports.command;
  cc.data_port = ports.data;
  cc.spin = spin;
  cc.idle_period_us = 500;
  // Without spinning: the multicast cases wake ahead of each frame (the default), the unicast
  // ones sleep until the datagram comes.
  cc.wake_ahead_us = multicast ? 400 : 0;
  live::natnet::Client client(cc);
  std::mutex mu;
  std::vector<live::natnet::Frame> got;
  std::atomic<long> idle{0};
  const auto t0 = live::natnet::Clock::now();
  client.start(
      [&](const live::natnet::Frame& f, live::natnet::Clock::time_point) {
        std::lock_guard lk(mu);
        if (got.size() < 200) got.push_back(f);
      },
      [&] { ++idle; });
  EXPECT_EQ(client.server_info().app_name, "fingertrack replay");
  EXPECT_EQ(client.server_info().natnet.str(), version);
  EXPECT_EQ(client.transport(), multicast ? live::natnet::Transport::Multicast : live::natnet::Transport::Unicast);
  const auto def = client.model_def();
  ASSERT_EQ(def.rigid_bodies.size(), 1u);
  EXPECT_EQ(def.rigid_bodies[0].name, take.rigid_bodies[0].name);
  for (int i = 0; i < 300; ++i) {
    std::this_thread::sleep_for(10ms);
    std::lock_guard lk(mu);
    if (got.size() >= 200) break;
  }
  client.stop();
  const double elapsed_us = std::chrono::duration<double, std::micro>(live::natnet::Clock::now() - t0).count();
  server.stop();
  // The idle callback runs only while polling, at most once per period: all the time when
  // spinning, in the window before each frame when waking ahead (once at its start, then per
  // period), never when sleeping.
  if (spin) {
    EXPECT_GT(idle.load(), 10);
    EXPECT_LE(idle.load(), elapsed_us / cc.idle_period_us + 2);
  } else if (cc.wake_ahead_us > 0) {
    const double windows = static_cast<double>(client.stats().frames + client.missed_windows()) + 2;
    EXPECT_GT(idle.load(), 100);
    EXPECT_LE(idle.load(), windows * (2 * cc.wake_ahead_us / cc.idle_period_us + 1));
    // How many frames find the thread awake is a figure of the machine's load, not of
    // correctness: bench/live_loopback.sh reports it (cpu.cold_frames); here only that it counts frames.
    EXPECT_LE(client.cold_frames(), client.stats().frames);
  } else {
    EXPECT_EQ(idle.load(), 0);
  }
  std::lock_guard lk(mu);
  ASSERT_GE(got.size(), 200u);
  // Frames are consecutive and carry the take: one rigid body and the take's visible tips.
  for (size_t i = 1; i < got.size(); ++i) EXPECT_EQ(got[i].frame_number, got[i - 1].frame_number + 1);
  const auto& f = got.back();
  ASSERT_EQ(f.rigid_bodies.size(), 1u);
  const size_t k = static_cast<size_t>(f.frame_number - 1) % take.frames;
  const Pose& p = take.rigid_bodies[0].world_T_body[k];
  EXPECT_NEAR(f.rigid_bodies[0].pos[0], p.t.x(), 1e-6);
  EXPECT_NEAR(std::abs(f.rigid_bodies[0].q_xyzw[3]), std::abs(p.q.w()), 1e-6);
  size_t visible = 0;
  for (const auto& m : take.markers)
    if (!m.labelled && finite(m.p[k])) ++visible;
  EXPECT_EQ(f.other_markers.size(), visible);
  if (live::natnet::Version::parse(version).at_least(2, 3)) {
    EXPECT_EQ(f.labeled_markers.size(), visible);
  }
  EXPECT_EQ(client.stats().bad_packets, 0u);
}

TEST(LiveNet, MulticastNatNet41) { stream_and_check("4.1", true, {25510, 25511}); }
TEST(LiveNet, MulticastNatNet43) { stream_and_check("4.3", true, {25650, 25651}); }
TEST(LiveNet, UnicastNatNet42) { stream_and_check("4.2", false, {25660, 25661}); }
TEST(LiveNet, MulticastNatNet30) { stream_and_check("3.0", true, {25520, 25521}); }
TEST(LiveNet, UnicastNatNet30) { stream_and_check("3.0", false, {25530, 25531}); }
TEST(LiveNet, UnicastNatNet22) { stream_and_check("2.2", false, {25540, 25541}); }
// Busy-polling receives the same frames and still stops when asked.
TEST(LiveNet, MulticastBusyPolling) { stream_and_check("4.1", true, {25640, 25641}, true); }

TEST(LiveNet, NoServerIsAClearError) {
  live::natnet::ClientConfig cc;
  cc.command_port = 25550;
  cc.data_port = 25551;
  cc.connect_timeout_s = 0.5;
  live::natnet::Client client(cc);
  try {
    client.start([](const live::natnet::Frame&, live::natnet::Clock::time_point) {});
    FAIL() << "connected to nobody";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no NatNet server answered at 127.0.0.1:25550"), std::string::npos) << e.what();
    // With the likely causes: Motive's streaming settings, the addresses, a firewall.
    EXPECT_NE(std::string(e.what()).find("Local Interface"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("firewall drops UDP 25550/25551"), std::string::npos) << e.what();
  }
}

TEST(LiveNet, LocalInterfaceFromTheRoute) {
  EXPECT_EQ(live::natnet::local_address_towards("127.0.0.1"), "127.0.0.1");
  EXPECT_EQ(live::natnet::local_address_towards("127.3.2.1"), "127.0.0.1");
  EXPECT_THROW(live::natnet::local_address_towards("motive.local"), std::runtime_error);
}

// A server of a NatNet this client cannot read (5.0) is named with its version, not a timeout
// that says nothing.
TEST(LiveNet, AnUnsupportedServerVersionIsNamed) {
  boost::asio::io_context io;
  boost::asio::ip::udp::socket server(io, boost::asio::ip::udp::endpoint(boost::asio::ip::make_address_v4("127.0.0.1"), 25670));
  std::thread answer([&] {
    std::array<uint8_t, 2048> buf;
    boost::asio::ip::udp::endpoint from;
    server.receive_from(boost::asio::buffer(buf), from);  // the client's NAT_CONNECT
    live::natnet::ServerInfo si;
    si.app_name = "Motive";
    si.natnet.major = 5;
    si.natnet.minor = 0;
    std::vector<uint8_t> out;
    live::natnet::encode_server_info(si, out);
    server.send_to(boost::asio::buffer(out), from);
  });
  live::natnet::ClientConfig cc;
  cc.command_port = 25670;
  cc.data_port = 25671;
  cc.connect_timeout_s = 0.5;
  live::natnet::Client client(cc);
  try {
    client.start([](const live::natnet::Frame&, live::natnet::Clock::time_point) {});
    FAIL() << "took a NatNet 5.0 server";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("server Motive speaks NatNet 5.0, which is not supported (2.0 to 4.x); in unicast fingertrack asks"), std::string::npos) << e.what();
  }
  answer.join();
}

// A fake Motive of NatNet 5.0 in unicast: answers a connect with its info, a bitstream
// request as told (accept: a 4-byte status 0 and then "Bitstream,4.1" when asked; else
// unrecognised), model definitions, and once switched streams 4.1 frames to the client.
struct FakeNewServer {
  boost::asio::io_context io;
  boost::asio::ip::udp::socket s;
  std::thread th;
  std::atomic<bool> stop{false};
  std::vector<std::string> requests;  // what the client asked, in order (read after join)
  FakeNewServer(uint16_t port, bool accept)
      : s(io, boost::asio::ip::udp::endpoint(boost::asio::ip::make_address_v4("127.0.0.1"), port)) {
    s.non_blocking(true);
    th = std::thread([this, accept] {
      std::array<uint8_t, 4096> buf;
      std::vector<uint8_t> out;
      boost::asio::ip::udp::endpoint from, client;
      live::natnet::Version streams{5, 0, 0, 0};
      int32_t frame = 0;
      auto next = std::chrono::steady_clock::now();
      while (!stop) {
        boost::system::error_code ec;
        const size_t n = s.receive_from(boost::asio::buffer(buf), from, 0, ec);
        if (!ec) {
          const std::span<const uint8_t> pkt(buf.data(), n);
          const auto h = live::natnet::read_header(pkt);
          out.clear();
          if (h.id == live::natnet::kConnect) {
            live::natnet::ServerInfo si;
            si.app_name = "Motive";
            si.natnet = {5, 0, 0, 0};
            si.multicast = false;
            live::natnet::encode_server_info(si, out);
            client = from;
          } else if (h.id == live::natnet::kRequest) {
            const std::string c = live::natnet::decode_string(pkt);
            requests.push_back(c);
            if (!accept) {
              live::natnet::encode_empty(live::natnet::kUnrecognizedRequest, out);
            } else if (c == "Bitstream,4.1") {
              streams = {4, 1, 0, 0};
              const int32_t ok = 0;
              live::natnet::encode_empty(live::natnet::kResponse, out);
              out.resize(8);
              out[2] = 4;
              std::memcpy(out.data() + 4, &ok, 4);
            } else if (c == "Bitstream") {
              live::natnet::encode_string(live::natnet::kResponse, "Bitstream," + streams.str(), out);
            }
          } else if (h.id == live::natnet::kRequestModelDef && streams.major == 4) {
            live::natnet::encode_model_def(live::natnet::ModelDef{}, streams, out);
          }
          if (!out.empty()) s.send_to(boost::asio::buffer(out), from, 0, ec);
        }
        if (streams.major == 4 && client.port() != 0 && std::chrono::steady_clock::now() >= next) {
          live::natnet::Frame f;
          f.frame_number = ++frame;
          f.timestamp = frame / 240.0;
          f.stamp_transmit = static_cast<uint64_t>(frame) * 4166667;
          live::natnet::RigidBody b;
          b.id = 1;
          b.pos = {0.1f, 0.2f, 0.3f};
          f.rigid_bodies.push_back(b);
          live::natnet::encode_frame(f, streams, out);
          s.send_to(boost::asio::buffer(out), client, 0, ec);
          next += 4ms;
        }
        if (ec == boost::asio::error::would_block) std::this_thread::sleep_for(200us);
      }
    });
  }
  void finish() {
    stop = true;
    if (th.joinable()) th.join();
  }
  ~FakeNewServer() { finish(); }
};

// Unicast to a server of a newer NatNet than this client reads: it asks for bitstream 4.1, as
// the SDK's clients do, reads back what the server streams, and tracks its frames.
TEST(LiveNet, ANewerServerIsAskedForBitstream41InUnicast) {
  FakeNewServer server(25672, true);
  live::natnet::ClientConfig cc;
  cc.command_port = 25672;
  cc.data_port = 25673;
  cc.connect_timeout_s = 3;
  live::natnet::Client client(cc);
  std::atomic<int> frames{0};
  std::atomic<float> x{0};
  client.start([&](const live::natnet::Frame& f, live::natnet::Clock::time_point) {
    if (!f.rigid_bodies.empty()) x = f.rigid_bodies[0].pos[0];
    ++frames;
  });
  for (int i = 0; i < 200 && frames < 20; ++i) std::this_thread::sleep_for(10ms);
  EXPECT_GE(frames.load(), 20);
  EXPECT_FLOAT_EQ(x.load(), 0.1f);
  EXPECT_EQ(client.server_info().natnet.str(), "5.0");
  EXPECT_EQ(client.stream_version().str(), "4.1");
  EXPECT_EQ(client.transport(), live::natnet::Transport::Unicast);
  EXPECT_EQ(client.stats().bad_packets, 0u) << client.stats().last_error;
  client.stop();
  server.finish();
  ASSERT_GE(server.requests.size(), 2u);
  EXPECT_EQ(server.requests[0], "Bitstream,4.1");
  EXPECT_EQ(server.requests[1], "Bitstream");
}

// A newer server that does not take the request is named, with what it answered.
TEST(LiveNet, ANewerServerThatRefusesTheBitstreamIsNamed) {
  FakeNewServer server(25674, false);
  live::natnet::ClientConfig cc;
  cc.command_port = 25674;
  cc.data_port = 25675;
  cc.connect_timeout_s = 0.5;
  live::natnet::Client client(cc);
  try {
    client.start([](const live::natnet::Frame&, live::natnet::Clock::time_point) {});
    FAIL() << "took a NatNet 5.0 server that refused the bitstream";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("server Motive speaks NatNet 5.0, which is not supported (2.0 to 4.x), and it refused the request for bitstream 4.1 (unrecognised request)"),
              std::string::npos)
        << e.what();
  }
}

TEST(LiveNet, GarbageOnTheDataPortIsCountedAndSkipped) {
  const live::natnet::ServerConfig sc = replay_config({25560, 25561}, 200);
  live::natnet::ReplayServer server(sc, std::make_shared<const live::natnet::TakeStream>(std::vector<Take>{live5_take(1, Side::Right, 4)}));
  server.start();
  live::natnet::ClientConfig cc;
  cc.command_port = 25560;
  cc.data_port = 25561;
  live::natnet::Client client(cc);
  std::atomic<int> frames{0};
  client.start([&](const live::natnet::Frame&, live::natnet::Clock::time_point) { ++frames; });
  boost::asio::io_context io;
  boost::asio::ip::udp::socket s(io, boost::asio::ip::udp::v4());
  s.set_option(boost::asio::ip::multicast::outbound_interface(boost::asio::ip::make_address_v4("127.0.0.1")));
  const boost::asio::ip::udp::endpoint group(boost::asio::ip::make_address_v4(live::natnet::kMulticastGroup), 25561);
  const std::vector<std::vector<uint8_t>> junk = {{7}, {7, 0, 200, 0, 1, 2}, {7, 0, 8, 0, 1, 0, 0, 0, 0xff, 0xff, 0xff, 0x7f}, std::vector<uint8_t>(3000, 0xab)};
  for (int r = 0; r < 5; ++r)
    for (const auto& j : junk) s.send_to(boost::asio::buffer(j), group);
  std::this_thread::sleep_for(300ms);
  const auto st = client.stats();
  client.stop();
  server.stop();
  EXPECT_GE(st.bad_packets, 20u);
  EXPECT_GT(frames.load(), 20);
  EXPECT_FALSE(st.last_error.empty());
}

// What real clients send, byte for byte: the NatNet SDK's NAT_CONNECT (NatNetLib), its
// model-definition request and echo request (fixtures), and NatNetClient.py's 271-byte connect
// and "Bitstream" commands; the replay answers each as Motive does.
TEST(LiveNet, ReplayAnswersRealClientPackets) {
  FT_REQUIRE_FIXTURE("natnet/connect_packet_v3.bin");
  live::natnet::ServerConfig sc = replay_config({25610, 25611}, 100);
  sc.loop = false;
  sc.version = live::natnet::Version::parse("3.0");
  sc.multicast = false;
  live::natnet::ReplayServer server(sc, std::make_shared<const live::natnet::TakeStream>(std::vector<Take>{live5_take(1, Side::Right, 8)}));
  server.start();
  namespace asio = boost::asio;
  asio::io_context io;
  asio::ip::udp::socket s(io, asio::ip::udp::endpoint(asio::ip::make_address_v4("127.0.0.1"), 0));
  const asio::ip::udp::endpoint srv(asio::ip::make_address_v4("127.0.0.1"), 25610);
  std::array<uint8_t, live::natnet::kMaxPacket> buf;
  // Replies to a request; frames that arrive meanwhile (unicast, to this socket) are skipped.
  auto ask = [&](const std::vector<uint8_t>& req, uint16_t want) {
    if (!req.empty()) s.send_to(asio::buffer(req), srv);
    for (int i = 0; i < 200; ++i) {
      asio::ip::udp::endpoint from;
      const size_t n = s.receive_from(asio::buffer(buf), from);
      const std::vector<uint8_t> p(buf.begin(), buf.begin() + n);
      if (live::natnet::read_header(p).id == want) return p;
    }
    ADD_FAILURE() << "no reply of type " << want;
    return std::vector<uint8_t>{};
  };
  auto fx = [](const std::string& n) {
    const auto b = test::read_bytes(test::fixture("natnet/" + n));
    return std::vector<uint8_t>(b.begin(), b.end());
  };
  const auto info = live::natnet::decode_server_info(ask(fx("connect_packet_v3.bin"), live::natnet::kServerInfo));
  EXPECT_EQ(info.natnet.str(), "3.0");
  EXPECT_FALSE(info.multicast);
  EXPECT_EQ(info.data_port, 25611);
  live::natnet::ModelDef def;
  live::natnet::decode_model_def(ask(fx("requestmodeldef_packet_v3.bin"), live::natnet::kModelDef), info.natnet, def);
  EXPECT_EQ(def.rigid_bodies.size(), 1u);
  const auto echo = ask(fx("echorequest_packet_v3.bin"), live::natnet::kEchoResponse);
  ASSERT_EQ(echo.size(), 20u);
  EXPECT_TRUE(std::equal(echo.begin() + 4, echo.begin() + 12, fx("echorequest_packet_v3.bin").begin() + 4));  // the client's stamp comes back
  // Unicast: having connected, this socket now receives frames.
  live::natnet::Frame f;
  live::natnet::decode_frame(ask({}, live::natnet::kFrameOfData), info.natnet, f);
  EXPECT_EQ(f.rigid_bodies.size(), 1u);
  // NatNetClient.py: "Ping" with the version at bytes 265..268 of a 271-byte payload.
  std::vector<uint8_t> py(4 + 271, 0);
  py[2] = 271 & 0xff;
  py[3] = 271 >> 8;
  std::memcpy(py.data() + 4, "Ping", 4);
  py[4 + 265] = 4;
  py[4 + 266] = 1;
  EXPECT_EQ(live::natnet::decode_server_info(ask(py, live::natnet::kServerInfo)).app_name, "fingertrack replay");
  std::vector<uint8_t> req;
  live::natnet::encode_string(live::natnet::kRequest, "Bitstream", req);
  EXPECT_EQ(live::natnet::decode_string(ask(req, live::natnet::kResponse)), "Bitstream,3.0");
  live::natnet::encode_string(live::natnet::kRequest, "Bitstream,4.1", req);
  EXPECT_EQ(live::natnet::decode_string(ask(req, live::natnet::kResponse)), "OK");
  live::natnet::encode_string(live::natnet::kRequest, "Bitstream", req);
  EXPECT_EQ(live::natnet::decode_string(ask(req, live::natnet::kResponse)), "Bitstream,4.1");
  live::natnet::encode_string(live::natnet::kRequest, "MakeCoffee", req);
  ask(req, live::natnet::kUnrecognizedRequest);
  server.stop();
  EXPECT_EQ(server.stats().bad_requests, 0u);
}

// OSC: a liblo server receives the bundle; every address and value arrives.
struct OscInbox {
  std::mutex mu;
  std::map<std::string, std::vector<float>> floats;
  std::map<std::string, std::vector<int>> ints;
  int bundles = 0;
};
int on_msg(const char* path, const char* types, lo_arg** argv, int argc, lo_message, void* user) {
  auto* in = static_cast<OscInbox*>(user);
  std::lock_guard lk(in->mu);
  auto& f = in->floats[path];
  auto& i = in->ints[path];
  f.clear();
  i.clear();
  for (int k = 0; k < argc; ++k) {  // liblo's argument pointers are 4-byte aligned: copy out
    if (types[k] == 'f') f.push_back(0), std::memcpy(&f.back(), static_cast<const void*>(argv[k]), 4);
    if (types[k] == 'i') i.push_back(0), std::memcpy(&i.back(), static_cast<const void*>(argv[k]), 4);
  }
  return 0;
}
int on_bundle_start(lo_timetag, void* user) {
  auto* in = static_cast<OscInbox*>(user);
  std::lock_guard lk(in->mu);
  ++in->bundles;
  return 0;
}
int on_bundle_end(void*) { return 0; }
// A liblo receiver on port that fills inbox, started (nullptr when the port cannot be had).
lo_server_thread osc_inbox_thread(const char* port, OscInbox& inbox) {
  lo_server_thread st = lo_server_thread_new(port, nullptr);
  if (!st) return nullptr;
  lo_server_thread_add_method(st, nullptr, nullptr, on_msg, &inbox);
  lo_server_add_bundle_handlers(lo_server_thread_get_server(st), on_bundle_start, on_bundle_end, &inbox);
  lo_server_thread_start(st);
  return st;
}

// A hand whose values differ per joint, hand and round, so that a misplaced argument shows.
void fill_hands(std::vector<live::HandState>& hands, int round) {
  for (size_t k = 0; k < hands.size(); ++k) {
    auto& h = hands[k];
    for (int j = 0; j < kJoints; ++j) {
      h.out.joints[j] = Eigen::Vector3f(0.01f * j + k + round, -0.25f * j, 1e-3f * j * j - round);
      h.out.centres[j] = h.out.joints[j] + Eigen::Vector3f(0.001f, 0.002f * j, -0.003f);
    }
    h.out.has_centres = true;
    h.out.confidence = {0.1f * round, 0.2f, 0.3f + k, 0.4f, 0.5f};
    h.out.flags = round == 2 ? kFlagBodyLost | kFlagTipOccluded : 0;
    h.out.finger_flags = {0, static_cast<uint32_t>(round), 0, kFlagTipOccluded, 7};
    h.body_valid = round != 1;
    h.world_T_body = {Quat(Eigen::AngleAxisd(0.3 + round, Vec3(1, 2, 3).normalized())), Vec3(0.1 * round, 1.2, -0.3 - double(k))};
  }
}

TEST(LiveOsc, BundlesCarryEveryJointAndFlag) {
  OscInbox inbox;
  lo_server_thread st = osc_inbox_thread("25570", inbox);
  ASSERT_NE(st, nullptr);
  live::OscSender osc("127.0.0.1:25570", {Side::Right, Side::Left});
  std::vector<live::HandState> hands(2);
  hands[1].side = Side::Left;
  for (int j = 0; j < kJoints; ++j) hands[0].out.joints[j] = Eigen::Vector3f(0.01f * j, 1.0f, -0.5f);
  hands[0].out.confidence = {0.9f, 0.8f, 0.7f, 0.6f, 0.5f};
  hands[0].out.flags = kFlagTipOccluded;
  hands[0].out.finger_flags[2] = kFlagTipOccluded;
  hands[0].body_valid = true;
  hands[0].world_T_body.t = Vec3(0.1, 1.2, 0.3);
  for (int k = 0; k < 3; ++k) ASSERT_TRUE(osc.send(100 + k, 3600.5 + k + 0.25e-6, hands));
  std::this_thread::sleep_for(200ms);
  lo_server_thread_free(st);
  std::lock_guard lk(inbox.mu);
  EXPECT_EQ(inbox.bundles, 3 * static_cast<int>(osc.bundles_per_frame()));
  EXPECT_EQ(osc.frames(), 3u);
  // Timestamp as seconds and microseconds: exact where a float would be off by 0.1 ms.
  EXPECT_EQ(inbox.ints["/fingertrack/frame"], (std::vector<int>{102, 2, 3602, 500000}));
  EXPECT_EQ(inbox.floats["/fingertrack/right/joint/Index_DIP"], (std::vector<float>{0.06f, 1.0f, -0.5f}));
  EXPECT_EQ(inbox.floats["/fingertrack/right/joint/Index_DIP/rot"].size(), 4u);
  EXPECT_EQ(inbox.floats["/fingertrack/right/finger/Ring"], (std::vector<float>{0.6f}));
  EXPECT_EQ(inbox.ints["/fingertrack/right/finger/Middle"], (std::vector<int>{int(kFlagTipOccluded)}));
  EXPECT_EQ(inbox.ints["/fingertrack/right/flags"], (std::vector<int>{int(kFlagTipOccluded)}));
  EXPECT_EQ(inbox.floats["/fingertrack/right/body"], (std::vector<float>{0.1f, 1.2f, 0.3f}));
  EXPECT_EQ(inbox.floats["/fingertrack/right/body/rot"], (std::vector<float>{0, 0, 0, 1}));
  EXPECT_EQ(inbox.floats.count("/fingertrack/left/joint/Pinky_Tip"), 1u);
  EXPECT_EQ(inbox.floats.count("/fingertrack/left/joint/Pinky_Tip/rot"), 1u);
}

// The datagrams serve sends are byte for byte the bundles liblo's own API builds from the
// same values (the sender rewrites arguments in place), in Motive's frame and mirrored for
// Unity as OptiTrack's Unity plugin mirrors (x and the quaternion's x and w negated); every
// datagram fits a 1,500-byte MTU unfragmented.
lo_message osc_floats(std::initializer_list<float> fs, std::initializer_list<int> is = {}) {
  lo_message m = lo_message_new();
  for (float f : fs) lo_message_add_float(m, f);
  for (int i : is) lo_message_add_int32(m, i);
  return m;
}

TEST(LiveOsc, DatagramsAreLibloSerialisationsOfTheFrame) {
  for (const auto frame : {live::OscFrame::Motive, live::OscFrame::Unity}) {
    boost::asio::io_context io;
    boost::asio::ip::udp::socket sock(io, boost::asio::ip::udp::endpoint(boost::asio::ip::make_address("127.0.0.1"), 0));
    live::OscSender osc("127.0.0.1:" + std::to_string(sock.local_endpoint().port()), {Side::Left, Side::Right}, frame);
    const bool unity = frame == live::OscFrame::Unity;
    const float sx = unity ? -1.f : 1.f;
    std::vector<live::HandState> hands(2);
    hands[0].side = Side::Left;
    for (int round = 0; round < 3; ++round) {  // later frames overwrite every argument of earlier ones
      fill_hands(hands, round);
      ASSERT_TRUE(osc.send(1000 + round, 4.25 + round, hands));
    }
    const size_t per_frame = osc.bundles_per_frame();
    EXPECT_EQ(per_frame, 5u);  // the frame and a hand's body, then fingers two and two per bundle
    EXPECT_LE(osc.largest_bundle(), 1472u);
    std::vector<std::vector<char>> got;
    std::vector<char> buf(65536);
    for (size_t i = 0; i < 3 * per_frame; ++i) got.emplace_back(buf.begin(), buf.begin() + sock.receive(boost::asio::buffer(buf)));
    got.erase(got.begin(), got.end() - per_frame);  // the last frame's

    // What liblo serialises for the last frame's values, message by message in the same order.
    std::vector<std::string> paths;
    paths.reserve(256);
    std::vector<std::pair<std::string, lo_message>> msgs;
    auto add = [&](const std::string& path, lo_message m) { msgs.emplace_back(path, m); };
    lo_message header = osc_floats({}, {1002, 2, 6, 250000});
    add("/fingertrack/frame", header);
    lo_message time = lo_message_new();
    lo_message_add_timetag(time, LO_TT_IMMEDIATE);  // the wall clock: compared apart
    add("/fingertrack/time", time);
    auto q4 = [&](float x, float y, float z, float w) { return unity ? osc_floats({-x, y, z, -w}) : osc_floats({x, y, z, w}); };
    for (const auto& h : hands) {
      const std::string base = "/fingertrack/" + std::string(side_name(h.side)) + "/";
      const auto& b = h.world_T_body;
      add(base + "body", osc_floats({sx * float(b.t.x()), float(b.t.y()), float(b.t.z())}));
      add(base + "body/rot", q4(float(b.q.x()), float(b.q.y()), float(b.q.z()), float(b.q.w())));
      add(base + "flags", osc_floats({}, {int(h.out.flags)}));
      const auto rot = bone_rotations(h.out.centres, h.side);
      for (int f = 0; f < kFingers; ++f) {
        add(base + "finger/" + std::string(finger_name(f)), osc_floats({h.out.confidence[f]}, {int(h.out.finger_flags[f])}));
        for (int k = 0; k < kLevels; ++k) {
          const int j = joint_index(f, k);
          const auto& p = h.out.centres[j];  // centres: the model has them
          add(base + "joint/" + joint_name(j), osc_floats({sx * p.x(), p.y(), p.z()}));
          add(base + "joint/" + joint_name(j) + "/rot", q4(rot[j].x(), rot[j].y(), rot[j].z(), rot[j].w()));
        }
      }
    }
    // Split as the sender splits: walk its datagrams' message counts.
    size_t next = 0;
    for (size_t d = 0; d < got.size(); ++d) {
      lo_bundle want = lo_bundle_new(LO_TT_IMMEDIATE);
      size_t at = 16, count = 0;
      while (at < got[d].size()) {
        uint32_t size;
        std::memcpy(&size, got[d].data() + at, 4);
        at += 4 + ntohl(size);
        ++count;
      }
      for (size_t i = 0; i < count; ++i, ++next) {
        ASSERT_LT(next, msgs.size());
        paths.push_back(msgs[next].first);
        lo_bundle_add_message(want, paths.back().c_str(), msgs[next].second);
      }
      std::vector<char> expect(lo_bundle_length(want));
      size_t len = expect.size();
      ASSERT_NE(lo_bundle_serialise(want, expect.data(), &len), nullptr);
      lo_bundle_free_recursive(want);
      if (d == 0) {  // the time tag argument: the wall clock, within a minute of now
        const std::string tpath = "/fingertrack/time";
        const auto it = std::search(got[d].begin(), got[d].end(), tpath.begin(), tpath.end());
        ASSERT_NE(it, got[d].end());
        const size_t targ = static_cast<size_t>(it - got[d].begin()) + 20 + 4;  // padded path (20), ",t\0\0"
        uint32_t secs;
        std::memcpy(&secs, got[d].data() + targ, 4);
        const double unix_now = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
        EXPECT_NEAR(double(ntohl(secs)) - 2208988800.0, unix_now, 60.0);
        std::copy(expect.begin() + static_cast<long>(targ), expect.begin() + static_cast<long>(targ) + 8, got[d].begin() + static_cast<long>(targ));
      }
      EXPECT_TRUE(got[d] == expect) << "datagram " << d << " differs from liblo's serialisation (frame " << int(frame) << ")";
      EXPECT_LE(got[d].size(), 1472u);
    }
    EXPECT_EQ(next, msgs.size()) << "messages left over";
    EXPECT_EQ(osc.sent(), 3 * per_frame);
    EXPECT_EQ(osc.errors(), 0u);
  }
}

// A receiver as Unity users write one: OscJack's parser (keijiro/OscJack, OscPacketParser and
// OscDataHandle) ported line by line. It knows the tags i, f, s and b only, skips a bundle's time tag,
// and binds at most 4 floats (Vector4) per address. Every message must read there as it was sent.
struct OscJackStyleReceiver {
  std::map<std::string, std::vector<float>> values;  // GetElementAsFloat of every element
  static int read_int(const std::vector<uint8_t>& b, size_t o) { return (b[o] << 24) + (b[o + 1] << 16) + (b[o + 2] << 8) + b[o + 3]; }
  static float read_float(const std::vector<uint8_t>& b, size_t o) {
    const uint32_t u = (uint32_t(b[o]) << 24) | (uint32_t(b[o + 1]) << 16) | (uint32_t(b[o + 2]) << 8) | b[o + 3];
    float f;
    std::memcpy(&f, &u, 4);
    return f;
  }
  static size_t align4(size_t n) { return (n + 3) & ~size_t(3); }
  static size_t string_size(const std::vector<uint8_t>& b, size_t o) {
    size_t n = 0;
    while (b[o + n] != 0) ++n;
    return align4(o + n + 1) - o;
  }
  void scan(const std::vector<uint8_t>& b, size_t offset, size_t length) {
    const size_t next = offset + length;
    const std::string address(reinterpret_cast<const char*>(b.data() + offset));
    offset += align4(address.size() + 1);
    if (address == "#bundle") {
      offset += 8;
      while (offset < next) {
        const size_t n = static_cast<size_t>(read_int(b, offset));
        offset += 4;
        scan(b, offset, n);
        offset += n;
      }
      return;
    }
    std::vector<char> tags;
    ++offset;  // ','
    while (true) {
      const char t = static_cast<char>(b[offset]);
      if (t != 'i' && t != 'f' && t != 's' && t != 'b') break;
      tags.push_back(t);
      ++offset;
    }
    offset += string_size(b, offset);
    auto& v = values[address];
    v.clear();
    for (char t : tags) {
      if (t == 'f') v.push_back(read_float(b, offset));
      else if (t == 'i') v.push_back(static_cast<float>(read_int(b, offset)));
      if (t == 'i' || t == 'f') offset += 4;
      else if (t == 's') offset += string_size(b, offset);
      else offset += 4 + static_cast<size_t>(read_int(b, offset));
    }
  }
};

TEST(LiveOsc, AnOscJackStyleReceiverReadsEveryMessage) {
  boost::asio::io_context io;
  boost::asio::ip::udp::socket sock(io, boost::asio::ip::udp::endpoint(boost::asio::ip::make_address("127.0.0.1"), 0));
  live::OscSender osc("127.0.0.1:" + std::to_string(sock.local_endpoint().port()), {Side::Right, Side::Left}, live::OscFrame::Unity);
  std::vector<live::HandState> hands(2);
  hands[1].side = Side::Left;
  fill_hands(hands, 2);
  ASSERT_TRUE(osc.send(77, 12.5, hands));
  OscJackStyleReceiver rx;
  std::vector<uint8_t> buf(65536);
  for (size_t d = 0; d < osc.bundles_per_frame(); ++d) {
    const size_t n = sock.receive(boost::asio::buffer(buf));
    rx.scan(std::vector<uint8_t>(buf.begin(), buf.begin() + static_cast<long>(n)), 0, n);
  }
  size_t bound = 0;
  for (const auto& [address, v] : rx.values) {
    if (address == "/fingertrack/time") continue;  // a 't' time tag: OscJack sees no element, and reads on
    EXPECT_GE(v.size(), 1u) << address;
    EXPECT_LE(v.size(), 4u) << address << ": more than a Vector4 binds";
    ++bound;
  }
  EXPECT_EQ(bound, 1u + 2 * (3 + kFingers + 2 * kJoints));
  EXPECT_EQ(rx.values["/fingertrack/frame"], (std::vector<float>{77, 2, 12, 500000}));
  const auto& p = hands[1].out.centres[joint_index(1, 3)];
  EXPECT_EQ(rx.values["/fingertrack/left/joint/Index_Tip"], (std::vector<float>{-p.x(), p.y(), p.z()}));
  const auto rot = bone_rotations(hands[1].out.centres, Side::Left);
  const auto& q = rot[joint_index(1, 3)];
  EXPECT_EQ(rx.values["/fingertrack/left/joint/Index_Tip/rot"], (std::vector<float>{-q.x(), q.y(), q.z(), -q.w()}));
  EXPECT_EQ(rx.values["/fingertrack/right/finger/Ring"], (std::vector<float>{0.4f, float(kFlagTipOccluded)}));
}

// --osc-every N: the first of every N frames goes out, the others are counted as skipped.
TEST(LiveOsc, EveryNthFrameIsSent) {
  boost::asio::io_context io;
  boost::asio::ip::udp::socket sock(io, boost::asio::ip::udp::endpoint(boost::asio::ip::make_address("127.0.0.1"), 0));
  live::OscConfig cfg;
  cfg.target = "127.0.0.1:" + std::to_string(sock.local_endpoint().port());
  cfg.hands = {Side::Right};
  cfg.every = 4;
  live::OscSender osc(cfg);
  std::vector<live::HandState> hands(1);
  for (int k = 0; k < 10; ++k) ASSERT_TRUE(osc.send(k, k / 240.0, hands));
  EXPECT_EQ(osc.frames(), 3u);  // frames 0, 4, 8
  EXPECT_EQ(osc.skipped(), 7u);
  std::vector<uint8_t> buf(65536);
  std::vector<int> numbers;
  boost::system::error_code ec;
  while (sock.available(ec) > 0) {
    const size_t n = sock.receive(boost::asio::buffer(buf));
    OscJackStyleReceiver rx;
    rx.scan(std::vector<uint8_t>(buf.begin(), buf.begin() + static_cast<long>(n)), 0, n);
    if (rx.values.count("/fingertrack/frame")) numbers.push_back(static_cast<int>(rx.values["/fingertrack/frame"][0]));
  }
  EXPECT_EQ(numbers, (std::vector<int>{0, 4, 8}));
  EXPECT_THROW(live::OscSender(live::OscConfig{cfg.target, {Side::Right}, live::OscFrame::Motive, live::OscPoints::Centres, 0}), std::invalid_argument);
  live::OscConfig tiny = cfg;
  tiny.max_datagram = 400;  // less than a finger's messages
  EXPECT_THROW(live::OscSender{tiny}, std::invalid_argument);
}

// warm() exercises the send path without sending anything to the target, over IPv4 and IPv6
// (where the machine has ::1).
TEST(LiveOsc, WarmSendsNothingToTheTarget) {
  for (const std::string host : {"127.0.0.1", "::1"}) {
    boost::asio::io_context io;
    boost::asio::ip::udp::socket sock(io);
    boost::system::error_code ec;
    sock.open(host == "::1" ? boost::asio::ip::udp::v6() : boost::asio::ip::udp::v4(), ec);
    if (!ec) sock.bind(boost::asio::ip::udp::endpoint(boost::asio::ip::make_address(host), 0), ec);
    if (ec && host == "::1") {
      std::printf("no IPv6 loopback here (%s): IPv4 only\n", ec.message().c_str());
      continue;
    }
    ASSERT_FALSE(ec) << ec.message();
    live::OscSender osc(host + ":" + std::to_string(sock.local_endpoint().port()), {Side::Right});
    std::vector<live::HandState> hands(1);
    for (int k = 0; k < 1000; ++k) osc.warm();  // more than a socket buffer holds: it is drained
    EXPECT_EQ(osc.warmed(), 1000u) << host;
    EXPECT_EQ(osc.sent(), 0u);
    EXPECT_EQ(sock.available(ec), 0u) << host;
    ASSERT_TRUE(osc.send(7, 0.5, hands)) << host;
    std::vector<char> got(65536);
    for (size_t d = 0; d < osc.bundles_per_frame(); ++d) EXPECT_GT(sock.receive(boost::asio::buffer(got)), 16u);
    EXPECT_EQ(sock.available(ec), 0u) << host;  // exactly the frame's bundles
    EXPECT_EQ(osc.errors(), 0u) << host;
  }
}

// Nobody listens yet (a game engine not started): the connected socket's "port unreachable" is
// no error, and bundles arrive once a receiver binds the port.
TEST(LiveOsc, ReceiverStartedLaterGetsBundles) {
  uint16_t port;
  {
    boost::asio::io_context io;
    boost::asio::ip::udp::socket probe(io, boost::asio::ip::udp::endpoint(boost::asio::ip::make_address("127.0.0.1"), 0));
    port = probe.local_endpoint().port();
  }
  live::OscSender osc("127.0.0.1:" + std::to_string(port), {Side::Right});
  std::vector<live::HandState> hands(1);
  for (int k = 0; k < 5; ++k) EXPECT_TRUE(osc.send(k, k / 240.0, hands)) << "send " << k;
  boost::asio::io_context io;
  boost::asio::ip::udp::socket sock(io, boost::asio::ip::udp::endpoint(boost::asio::ip::make_address("127.0.0.1"), port));
  EXPECT_TRUE(osc.send(5, 5 / 240.0, hands));
  std::vector<char> got(65536);
  EXPECT_GT(sock.receive(boost::asio::buffer(got)), 0u);
  EXPECT_EQ(osc.errors(), 0u);
}

TEST(LiveOsc, BadTargetsAreRefused) {
  EXPECT_THROW(live::OscSender("localhost", {Side::Right}), std::invalid_argument);
  EXPECT_THROW(live::OscSender("localhost:90x", {Side::Right}), std::invalid_argument);
}

std::string http_get(uint16_t port, const std::string& path) {
  boost::asio::io_context io;
  boost::asio::ip::tcp::socket s(io);
  s.connect({boost::asio::ip::make_address("127.0.0.1"), port});
  const std::string req = "GET " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n";
  boost::asio::write(s, boost::asio::buffer(req));
  std::string out;
  boost::system::error_code ec;
  char buf[4096];
  for (;;) {
    const size_t n = s.read_some(boost::asio::buffer(buf), ec);
    out.append(buf, n);
    if (ec) break;
  }
  return out;
}

// The whole serve path: replay -> NatNet -> trackers (two hands) -> OSC, with /status.
// serve's configuration for a replay on these ports, sending OSC to osc.
live::ServiceConfig service_config(int command_port, int data_port, const std::string& osc, std::vector<live::HandSetup> hands) {
  live::ServiceConfig cfg;
  cfg.natnet.command_port = static_cast<uint16_t>(command_port);
  cfg.natnet.data_port = static_cast<uint16_t>(data_port);
  cfg.hands = std::move(hands);
  cfg.osc = osc;
  return cfg;
}

// A replay of two hands' 2-s takes at 480 Hz, started: a right hand (rigid body "Hand") and a
// left one ("HandL"), takes of seeds seed and seed + 1.
std::unique_ptr<live::natnet::ReplayServer> two_hands_replay(uint16_t command_port, uint16_t data_port, uint64_t seed) {
  Take right = live5_take(2, Side::Right, seed), left = live5_take(2, Side::Left, seed + 1);
  left.rigid_bodies[0].name = "HandL";
  auto server = std::make_unique<live::natnet::ReplayServer>(replay_config({command_port, data_port}, 480),
                                                             std::make_shared<const live::natnet::TakeStream>(std::vector<Take>{right, left}));
  server->start();
  return server;
}

TEST(LiveService, TwoHandsFromReplayToOscAndStatus) {
  auto replay = two_hands_replay(25580, 25581, 5);
  auto& server = *replay;
  OscInbox inbox;
  lo_server_thread st = osc_inbox_thread("25582", inbox);
  ASSERT_NE(st, nullptr);

  live::ServiceConfig cfg = service_config(25580, 25581, "127.0.0.1:25582", {{Side::Right, ""}, {Side::Left, "HandL"}});
  cfg.http_port = 0;
  cfg.web_root = std::string(FT_SOURCE_DIR) + "/web";
  live::Service svc(cfg, read_bundle(std::string(FT_SOURCE_DIR) + "/models/default"));
  svc.start();
  std::this_thread::sleep_for(1500ms);
  const std::string http = http_get(svc.http_port(), "/status");
  const std::string missing = http_get(svc.http_port(), "/nope");
  svc.stop();
  // After stop(): while running, a frame may be in flight (counted in, not yet out).
  const auto status = nlohmann::json::parse(svc.status_json());
  server.stop();
  lo_server_thread_free(st);

  EXPECT_GT(status["frames_in"].get<int>(), 300);
  EXPECT_EQ(status["frames_out"], status["frames_in"]);
  EXPECT_EQ(status["dropped"], 0);
  EXPECT_GT(status["latency_us"]["p99"].get<double>(), 0.0);
  ASSERT_EQ(status["hands"].size(), 2u);
  EXPECT_EQ(status["hands"][0]["rigid_body"], 1);
  EXPECT_EQ(status["hands"][1]["rigid_body"], 2);
  EXPECT_EQ(status["server"]["app"], "fingertrack replay");
  for (const auto& h : status["hands"]) {  // how well each hand holds together, once a second
    ASSERT_TRUE(h.contains("bones_percent") && h.contains("bones_seconds") && h.contains("bones_hold_together")) << h.dump();
    if (h["bones_seconds"].get<int>() > 0) {
      EXPECT_LT(h["bones_percent"].get<double>(), 10.0) << h.dump();
    }
    EXPECT_TRUE(h["bones_hold_together"].get<bool>());
  }
  EXPECT_NE(http.find("200 OK"), std::string::npos);
  EXPECT_NE(http.find("\"frames_in\""), std::string::npos);
  EXPECT_NE(missing.find("404"), std::string::npos);
  std::lock_guard lk(inbox.mu);
  EXPECT_GT(inbox.bundles, 300);
  // Both hands tracked: the tips in OSC sit within a hand's reach of their rigid body.
  for (const char* side : {"right", "left"}) {
    const std::string base = std::string("/fingertrack/") + side + "/";
    const auto& b = inbox.floats[base + "body"];
    ASSERT_EQ(b.size(), 3u) << side;
    for (int t = 0; t < kFingers; ++t) {
      const auto& j = inbox.floats[base + "joint/" + joint_name(joint_index(t, kTipLevel))];
      ASSERT_EQ(j.size(), 3u) << side << " finger " << t;
      const double d = std::hypot(j[0] - b[0], j[1] - b[1], j[2] - b[2]);
      EXPECT_LT(d, 0.25) << side << " finger " << t;
    }
  }
}

// A hand's refiner (serve's kinematic fit of an adapted model) has the last word on its joints:
// OSC carries what it made of every solved frame; a hand without one gets the tracker's.
TEST(LiveService, ARefinerHasTheLastWordOnItsHandsJoints) {
  struct Marking final : live::JointRefiner {
    std::atomic<int> refined{0}, resets{0};
    void refine(const Pose& world_T_body, FrameOutput& out) noexcept override {
      for (int j = 0; j < kJoints; ++j)
        out.joints[j] = out.centres[j] = (world_T_body * Vec3(0.5, 0.25, 0.125 + 0.01 * j)).cast<float>();
      ++refined;
    }
    void reset() noexcept override { ++resets; }
  };
  auto replay = two_hands_replay(25690, 25691, 7);
  auto& server = *replay;
  OscInbox inbox;
  lo_server_thread st = osc_inbox_thread("25692", inbox);
  ASSERT_NE(st, nullptr);
  auto marking = std::make_shared<Marking>();
  live::ServiceConfig cfg = service_config(25690, 25691, "127.0.0.1:25692", {{Side::Right, "", marking}, {Side::Left, "HandL"}});
  live::Service svc(cfg, read_bundle(std::string(FT_SOURCE_DIR) + "/models/default"));
  svc.start();
  std::this_thread::sleep_for(1500ms);
  svc.stop();
  const auto status = nlohmann::json::parse(svc.status_json());
  server.stop();
  lo_server_thread_free(st);
  EXPECT_GT(marking->refined.load(), 300);
  EXPECT_LE(marking->refined.load() + marking->resets.load(), status["frames_out"].get<int>());
  std::lock_guard lk(inbox.mu);
  ASSERT_GT(inbox.bundles, 300);
  // The last bundle's joints: the right hand's where its refiner put them, relative to its body.
  const auto& b = inbox.floats["/fingertrack/right/body"];
  ASSERT_EQ(b.size(), 3u);
  for (int j = 0; j < kJoints; ++j) {
    const auto& r = inbox.floats["/fingertrack/right/joint/" + joint_name(j)];
    const auto& l = inbox.floats["/fingertrack/left/joint/" + joint_name(j)];
    ASSERT_EQ(r.size(), 3u) << joint_name(j);
    ASSERT_EQ(l.size(), 3u) << joint_name(j);
    const double d = std::hypot(r[0] - b[0], r[1] - b[1], r[2] - b[2]);
    EXPECT_NEAR(d, std::sqrt(0.5 * 0.5 + 0.25 * 0.25 + std::pow(0.125 + 0.01 * j, 2)), 1e-4) << joint_name(j);
    const auto& lb = inbox.floats["/fingertrack/left/body"];
    EXPECT_LT(std::hypot(l[0] - lb[0], l[1] - lb[1], l[2] - lb[2]), 0.25) << "the left hand's own joints: " << joint_name(j);
  }
}

// A reader that holds the status lock (a slow /status, the viewer) never holds up the frame
// thread: OSC goes on meanwhile, and what it measured goes in once the lock is free.
TEST(LiveService, TheFrameThreadNeverWaitsForAReaderOfTheStatus) {
  const live::natnet::ServerConfig sc = replay_config({25583, 25584}, 480);
  live::natnet::ReplayServer server(sc, std::make_shared<const live::natnet::TakeStream>(std::vector<Take>{live5_take(3, Side::Right, 5)}));
  server.start();
  OscInbox inbox;
  lo_server_thread st = osc_inbox_thread("25585", inbox);
  ASSERT_NE(st, nullptr);
  live::ServiceConfig cfg = service_config(25583, 25584, "127.0.0.1:25585", {{Side::Right, ""}});
  cfg.osc_max_bytes = 4096;  // one bundle per frame: bundles count frames
  cfg.http_port = -1;
  live::Service svc(cfg, read_bundle(std::string(FT_SOURCE_DIR) + "/models/default"));
  svc.start();
  std::this_thread::sleep_for(300ms);
  int before = 0, during = 0;
  {
    auto lk = live::testing::hold_status_lock(svc);
    {
      std::lock_guard il(inbox.mu);
      before = inbox.bundles;
    }
    std::this_thread::sleep_for(600ms);  // 288 frames at 480 Hz
    std::lock_guard il(inbox.mu);
    during = inbox.bundles - before;
  }
  std::this_thread::sleep_for(100ms);
  svc.stop();
  const auto status = nlohmann::json::parse(svc.status_json());
  server.stop();
  lo_server_thread_free(st);
  EXPECT_GT(during, 100) << "the frame thread stopped while the status lock was held";
  EXPECT_EQ(status["frames_out"], status["frames_in"]);
  EXPECT_EQ(status["latency_unrecorded"], 0);
  EXPECT_EQ(status["latency_us"]["count"].get<uint64_t>(), status["frames_out"].get<uint64_t>());
}

TEST(LiveService, Histogram) {
  live::LatencyHistogram h;
  for (int i = 1; i <= 100; ++i) h.add(i - 0.5);
  EXPECT_DOUBLE_EQ(h.percentile(0.5), 50);
  EXPECT_DOUBLE_EQ(h.percentile(0.99), 99);
  h.add(1e6);
  EXPECT_DOUBLE_EQ(h.percentile(1.0), 1e6);
}

}  // namespace
}  // namespace ft
