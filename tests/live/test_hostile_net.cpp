// The probes of an attacker on the lab network against serve: path traversal and large
// downloads over HTTP, foreign origins and oversized frames over WebSocket, too many
// connections, a datagram that once aborted serve, foreign senders, and Motive's real frames
// renumbered as a looping, scrubbed, restarted or spoofed stream.
#include <gtest/gtest.h>

#include <utility>  // Boost 1.74 Asio uses std::exchange without including it (C++20)
#include <boost/asio.hpp>
#include <boost/beast.hpp>
#include <boost/beast/websocket.hpp>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <random>
#include <nlohmann/json.hpp>
#include <thread>

#include "fingertrack/io/bundle.h"
#include "fingertrack/live/natnet_net.h"
#include "fingertrack/live/sequencer.h"
#include "fingertrack/live/service.h"
#include "fingertrack/live/web.h"
#include "fingertrack/sim/capture.h"
#include "fingertrack/core/utf8.h"
#include "test_util.h"

namespace ft {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using udp = asio::ip::udp;
using namespace std::chrono_literals;

// A request sent byte for byte as written (no client-side normalisation), the whole reply back.
std::string raw_http(uint16_t port, const std::string& target, const std::string& host = "127.0.0.1", const std::string& method = "GET") {
  asio::io_context io;
  tcp::socket s(io);
  s.connect({asio::ip::make_address("127.0.0.1"), port});
  const std::string req = method + " " + target + " HTTP/1.1\r\nHost: " + host + "\r\nConnection: close\r\n\r\n";
  asio::write(s, asio::buffer(req));
  std::string out;
  boost::system::error_code ec;
  char buf[4096];
  for (;;) {
    const size_t n = s.read_some(asio::buffer(buf), ec);
    out.append(buf, n);
    if (ec) break;
  }
  return out;
}
int status_of(const std::string& reply) { return reply.size() > 12 ? std::stoi(reply.substr(9, 3)) : 0; }

// A web root as a source checkout has it: the built viewer beside sources and npm files, and a
// symbolic link that points out of it.
struct WebRoot {
  std::string dir = test::temp_dir() + "/web";
  WebRoot() {
    std::filesystem::create_directories(dir + "/dist");
    std::filesystem::create_directories(dir + "/node_modules/three");
    std::filesystem::create_directories(dir + "/src");
    test::write_text(dir + "/index.html", "<html>viewer</html>");
    test::write_text(dir + "/dist/app.js", "console.log('viewer')");
    test::write_text(dir + "/package.json", "{\"name\": \"secret\"}");
    test::write_text(dir + "/node_modules/three/package.json", "{}");
    test::write_text(dir + "/src/main.js", "source");
    test::write_text(dir + "/dist/.hidden", "hidden");
    std::filesystem::create_symlink("/etc/passwd", dir + "/dist/passwd.js");
  }
};

struct Web {
  live::WebServer server;
  explicit Web(live::WebConfig cfg) : server(std::move(cfg), [] { return std::string("{\"ok\":true}"); }, "{\"type\":\"hello\"}") { server.start(); }
  uint16_t port() const { return server.port(); }
};
live::WebConfig web_config(const std::string& root) {
  live::WebConfig c;
  c.port = 0;
  c.root = root;
  return c;
}

TEST(HostileHttp, OnlyTheBuiltViewerIsServed) {
  WebRoot root;
  Web web(web_config(root.dir));
  const uint16_t p = web.port();
  EXPECT_EQ(status_of(raw_http(p, "/")), 200);
  EXPECT_NE(raw_http(p, "/index.html").find("<html>viewer</html>"), std::string::npos);
  EXPECT_NE(raw_http(p, "/dist/app.js").find("console.log('viewer')"), std::string::npos);
  EXPECT_NE(raw_http(p, "/dist/app.js?v=3").find("console.log"), std::string::npos);
  // Every traversal form: absolute, dotted, encoded, backslashed, absolute-form, NUL.
  for (const std::string t :
       {"//etc/passwd", "/../../etc/passwd", "/dist/../../../etc/passwd", "/%2e%2e/%2e%2e/etc/passwd", "/dist/..%2f..%2fetc/passwd",
        "/%2fetc%2fpasswd", "/dist\\..\\..\\etc\\passwd", "/..\\..\\etc\\passwd", "http://127.0.0.1/etc/passwd", "/dist//app.js",
        "/./index.html", "/dist/%00", "//proc/self/environ", "/dist/.hidden", "/.git/config"}) {
    const std::string r = raw_http(p, t);
    EXPECT_TRUE(status_of(r) == 400 || status_of(r) == 404) << t << " -> " << r.substr(0, 40);
    EXPECT_EQ(r.find("root:"), std::string::npos) << t;
  }
  // Sources, npm files and a link out of the root are not the viewer.
  for (const std::string t : {"/package.json", "/node_modules/three/package.json", "/src/main.js", "/dist/passwd.js"}) {
    const std::string r = raw_http(p, t);
    EXPECT_EQ(status_of(r), 404) << t;
    EXPECT_EQ(r.find("secret"), std::string::npos) << t;
    EXPECT_EQ(r.find("root:"), std::string::npos) << t;
  }
  EXPECT_EQ(status_of(raw_http(p, "/index.html", "127.0.0.1", "POST")), 405);
  const std::string head = raw_http(p, "/dist/app.js", "127.0.0.1", "HEAD");
  EXPECT_EQ(status_of(head), 200);
  EXPECT_NE(head.find("Content-Length: 21"), std::string::npos);
  EXPECT_GT(web.server.stats().refused_requests, 10u);
}

// A page on another domain whose name now resolves to us (DNS rebinding) reads nothing.
TEST(HostileHttp, ForeignHostNamesAreRefused) {
  WebRoot root;
  auto cfg = web_config(root.dir);
  cfg.allow_origins = {"http://viewer.lab.example:3000"};
  Web web(cfg);
  const uint16_t p = web.port();
  EXPECT_EQ(status_of(raw_http(p, "/status", "evil.example:" + std::to_string(p))), 421);
  EXPECT_EQ(status_of(raw_http(p, "/index.html", "evil.example")), 421);
  for (const std::string& host : std::vector<std::string>{"127.0.0.1:" + std::to_string(p), "localhost:" + std::to_string(p), "[::1]:" + std::to_string(p),
                                                          "10.1.2.3", "viewer.lab.example:3000"})
    EXPECT_EQ(status_of(raw_http(p, "/status", host)), 200) << host;
  live::WebConfig bad;
  bad.allow_origins = {"evil.example"};
  EXPECT_THROW(live::WebServer(bad, [] { return std::string(); }, ""), std::invalid_argument);
}

double rss_mb() { return live::resident_mb(); }

// Large files are streamed: four stalled downloads of 64 MB cost no memory, and /status answers.
TEST(HostileHttp, DownloadsAreStreamedAndNeverHoldUpStatus) {
  WebRoot root;
  {
    std::ofstream big(root.dir + "/dist/big.js", std::ios::binary);
    const std::string mb(1 << 20, 'x');
    for (int i = 0; i < 64; ++i) big << mb;
  }
  Web web(web_config(root.dir));
  const double before = rss_mb();
  asio::io_context io;
  std::vector<tcp::socket> slow;
  for (int k = 0; k < 4; ++k) {
    slow.emplace_back(io);
    slow.back().connect({asio::ip::make_address("127.0.0.1"), web.port()});
    asio::write(slow.back(), asio::buffer(std::string("GET /dist/big.js HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")));
    char buf[65536];
    asio::read(slow.back(), asio::buffer(buf));  // then stop reading: a slow client
  }
  std::this_thread::sleep_for(300ms);
  const auto t0 = std::chrono::steady_clock::now();
  const std::string st = raw_http(web.port(), "/status");
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  const double grown = rss_mb() - before;
  EXPECT_EQ(status_of(st), 200);
  EXPECT_LT(ms, 1000) << "/status took " << ms << " ms during the downloads";
  EXPECT_LT(grown, 32) << "RSS grew " << grown << " MB with four 64 MB downloads open";
}

// WebSocket handshakes: the viewer's own page, clients without Origin, allowed origins pass;
// other origins and "null" are refused.
// The status of a WebSocket handshake, read off the wire (Beast 1.74 leaves its response
// empty when the server declines).
int ws_handshake(uint16_t port, const std::string& origin, const std::string& host = "127.0.0.1") {
  asio::io_context io;
  tcp::socket s(io);
  s.connect({asio::ip::make_address("127.0.0.1"), port});
  std::string req = "GET /ws HTTP/1.1\r\nHost: " + host + ":" + std::to_string(port) +
                    "\r\nUpgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n";
  if (!origin.empty()) req += "Origin: " + origin + "\r\n";
  asio::write(s, asio::buffer(req + "\r\n"));
  asio::streambuf buf;
  boost::system::error_code ec;
  asio::read_until(s, buf, "\r\n", ec);
  std::string line((std::istreambuf_iterator<char>(&buf)), std::istreambuf_iterator<char>());
  return status_of(line);
}

TEST(HostileWebSocket, OnlyPagesOfThisServerMayConnect) {
  WebRoot root;
  auto cfg = web_config(root.dir);
  cfg.allow_origins = {"http://lab-pc:3000"};
  Web web(cfg);
  const uint16_t p = web.port();
  const std::string self = "http://127.0.0.1:" + std::to_string(p);
  EXPECT_EQ(ws_handshake(p, self), 101);
  EXPECT_EQ(ws_handshake(p, "http://localhost:" + std::to_string(p), "localhost"), 101);
  EXPECT_EQ(ws_handshake(p, ""), 101);  // not a browser
  EXPECT_EQ(ws_handshake(p, "http://lab-pc:3000/"), 101);
  EXPECT_EQ(ws_handshake(p, "http://evil.example"), 403);
  EXPECT_EQ(ws_handshake(p, "null"), 403);
  EXPECT_EQ(ws_handshake(p, "http://127.0.0.1:9999"), 403);  // another server on this machine
  EXPECT_EQ(ws_handshake(p, "http://evil.example:" + std::to_string(p), "evil.example"), 421);  // rebinding
  EXPECT_EQ(web.server.stats().refused_origins, 3u);
}

// 60 clients each start a 16 MB frame: each is closed with 1009 at the frame header, and the
// memory stays where it was.
TEST(HostileWebSocket, OversizedMessagesAreClosedBeforeTheyAreRead) {
  WebRoot root;
  auto cfg = web_config(root.dir);
  cfg.max_connections = 128;
  cfg.max_viewers = 64;
  Web web(cfg);
  const double before = rss_mb();
  asio::io_context io;
  std::vector<std::unique_ptr<websocket::stream<tcp::socket>>> clients;
  for (int k = 0; k < 60; ++k) {
    auto ws = std::make_unique<websocket::stream<tcp::socket>>(io);
    ws->next_layer().connect({asio::ip::make_address("127.0.0.1"), web.port()});
    ws->handshake("127.0.0.1", "/ws");
    // A masked binary frame announcing 16 MB, then 64 KB of it, written past the stream's framing.
    std::vector<uint8_t> frame = {0x82, 0xFF, 0, 0, 0, 0, 0x01, 0, 0, 0, 1, 2, 3, 4};
    frame.resize(frame.size() + 65536, 0x55);
    boost::system::error_code ec;
    asio::write(ws->next_layer(), asio::buffer(frame), ec);
    clients.push_back(std::move(ws));
  }
  int closed_too_big = 0;
  for (auto& ws : clients) {
    beast::flat_buffer b;
    beast::error_code ec;
    for (int i = 0; i < 4 && !ec; ++i) ws->read(b, ec);  // the hello, then the close
    // The server's close frame says 1009; our reply to it may find the socket gone already.
    if (ec && ws->reason().code == websocket::close_code::too_big) ++closed_too_big;
  }
  EXPECT_EQ(closed_too_big, 60);
  // Beast sends the close frame before the read completes with message_too_big, so a client
  // can see its close a moment before the server counts it (59 of 60 seen once in a clean
  // clone's run): wait for the count, up to 2 s.
  for (int i = 0; i < 200 && web.server.stats().oversized_messages < 60u; ++i) std::this_thread::sleep_for(10ms);
  EXPECT_EQ(web.server.stats().oversized_messages, 60u);
  const double grown = rss_mb() - before;
  EXPECT_LT(grown, 40) << "RSS grew " << grown << " MB";
  clients.clear();
  std::this_thread::sleep_for(200ms);
  EXPECT_EQ(web.server.viewers(), 0u);
}

TEST(HostileHttp, ConnectionsBeyondTheLimitAreClosed) {
  WebRoot root;
  auto cfg = web_config(root.dir);
  cfg.max_connections = 8;
  Web web(cfg);
  asio::io_context io;
  std::vector<tcp::socket> idle;
  for (int k = 0; k < 12; ++k) {
    idle.emplace_back(io);
    idle.back().connect({asio::ip::make_address("127.0.0.1"), web.port()});
  }
  std::this_thread::sleep_for(200ms);
  int closed = 0;
  for (auto& s : idle) {
    s.non_blocking(true);
    char c;
    boost::system::error_code ec;
    s.read_some(asio::buffer(&c, 1), ec);
    closed += ec == asio::error::eof || ec == asio::error::connection_reset;
  }
  EXPECT_EQ(closed, 4);
  EXPECT_EQ(web.server.stats().refused_connections, 4u);
  idle.clear();
  std::this_thread::sleep_for(200ms);
  EXPECT_EQ(status_of(raw_http(web.port(), "/status")), 200);  // slots come back
}

// ---------------------------------------------------------------------------------------------
// NatNet

std::vector<uint8_t> fixture_packet(const std::string& name) {
  const auto b = test::read_bytes(test::fixture("natnet/" + name));
  return {b.begin(), b.end()};
}

// A Motive stand-in for the test: answers NAT_CONNECT with Motive's real NAT_SERVERINFO (or a
// mangled one) and model-definition requests with Motive's real NAT_MODELDEF, and sends
// Motive's real frame, renumbered, from a data socket of its own to the client (unicast).
class FakeMotive {
 public:
  explicit FakeMotive(uint16_t port, std::vector<uint8_t> info = fixture_packet("serverinfo_packet_v3.bin"))
      : cmd_(io_, udp::endpoint(asio::ip::make_address_v4("127.0.0.1"), port)),
        data_(io_, udp::endpoint(asio::ip::make_address_v4("127.0.0.1"), 0)),
        info_(std::move(info)),
        def_(fixture_packet("modeldef_packet_v3.bin")) {
    live::natnet::decode_frame(fixture_packet("mocapframe_packet_v3.bin"), v3_, frame_);
    thread_ = std::thread([this] { serve(); });
  }
  ~FakeMotive() {
    stopping_ = true;
    // A blocking receive is not woken by a close from another thread: send it a datagram.
    boost::system::error_code ec;
    data_.send_to(asio::buffer("", 1), cmd_.local_endpoint(), 0, ec);
    thread_.join();
  }
  /// Sends the real frame with this number, transmit stamp and timestamp.
  void frame(int32_t number, uint64_t stamp, double t) {
    live::natnet::Frame f = frame_;
    f.frame_number = number;
    f.stamp_transmit = stamp;
    f.timestamp = t;
    std::vector<uint8_t> pkt;
    live::natnet::encode_frame(f, v3_, pkt);
    std::unique_lock lk(mu_);
    cv_.wait_for(lk, 5s, [&] { return have_client_; });
    data_.send_to(asio::buffer(pkt), client_);
    lk.unlock();
    std::this_thread::sleep_for(100us);  // a paced stream: no receive-buffer overruns
  }
  static constexpr double kClock = 3312787;  // ticks per second in the fixture's server info

 private:
  void serve() {
    std::array<uint8_t, live::natnet::kMaxPacket> buf;
    while (!stopping_) {
      udp::endpoint from;
      boost::system::error_code ec;
      const size_t n = cmd_.receive_from(asio::buffer(buf), from, 0, ec);
      if (ec) return;
      if (n < 4) continue;
      const uint16_t id = buf[0] | buf[1] << 8;
      if (id == live::natnet::kConnect) {
        cmd_.send_to(asio::buffer(info_), from, 0, ec);
        std::lock_guard lk(mu_);
        client_ = from;
        have_client_ = true;
        cv_.notify_all();
      } else if (id == live::natnet::kRequestModelDef) {
        cmd_.send_to(asio::buffer(def_), from, 0, ec);
      }
    }
  }
  asio::io_context io_;
  udp::socket cmd_, data_;
  std::vector<uint8_t> info_, def_;
  live::natnet::Version v3_{3, 0, 0, 0};
  live::natnet::Frame frame_;
  std::thread thread_;
  std::atomic<bool> stopping_{false};
  std::mutex mu_;
  std::condition_variable cv_;
  udp::endpoint client_;
  bool have_client_ = false;
};

struct Counted {
  live::natnet::Client client;
  std::atomic<int> frames{0};
  explicit Counted(uint16_t port) : client(config(port)) {
    client.start([this](const live::natnet::Frame&, live::natnet::Clock::time_point) { ++frames; });
  }
  static live::natnet::ClientConfig config(uint16_t port) {
    live::natnet::ClientConfig cc;
    cc.command_port = port;
    cc.transport = live::natnet::Transport::Unicast;
    cc.connect_timeout_s = 3;
    return cc;
  }
  int settle() {
    std::this_thread::sleep_for(150ms);
    return frames.load();
  }
};

// The server's clock at 240 Hz, in the fixture's ticks.
uint64_t ticks(int frame) { return 1'000'000'000ull + static_cast<uint64_t>(frame * FakeMotive::kClock / 240); }

TEST(HostileNatNet, RealFramesOfALoopingTakeAreAllTracked) {
  FT_REQUIRE_FIXTURE("natnet/mocapframe_packet_v3.bin");
  FakeMotive motive(25700);
  Counted c(25700);
  int k = 0;
  for (int pass = 0; pass < 3; ++pass)
    for (int n = 1; n <= 200; ++n, ++k) motive.frame(n, ticks(k), k / 240.0);
  EXPECT_EQ(c.settle(), 600);
  const auto st = c.client.stats();
  EXPECT_EQ(st.resyncs, 2u);
  EXPECT_EQ(st.missing_frames, 0u);
  EXPECT_EQ(st.stale_frames, 0u);
}

TEST(HostileNatNet, ScrubbingBackAndRestartingAreFollowed) {
  FT_REQUIRE_FIXTURE("natnet/mocapframe_packet_v3.bin");
  FakeMotive motive(25710);
  Counted c(25710);
  int k = 0;
  for (int n = 1000; n < 1600; ++n, ++k) motive.frame(n, ticks(k), k / 240.0);
  for (int n = 1100; n < 1300; ++n, ++k) motive.frame(n, ticks(k), k / 240.0);  // scrubbed back by 500
  EXPECT_EQ(c.settle(), 800);
  // Motive restarted: numbers and clock from the start.
  for (int n = 1; n <= 200; ++n) motive.frame(n, ticks(n), n / 240.0);
  EXPECT_EQ(c.settle(), 800 + 200 - (live::natnet::FrameSequencer::kConfirm - 1));
  EXPECT_EQ(c.client.stats().missing_frames, 0u);
}

// Four spoofed frames ~990 ahead used to stop tracking for 12 s.
TEST(HostileNatNet, SpoofedFrameNumbersDoNotStopTracking) {
  FT_REQUIRE_FIXTURE("natnet/mocapframe_packet_v3.bin");
  FakeMotive motive(25720);
  Counted c(25720);
  int k = 0;
  for (; k < 100; ++k) motive.frame(5000 + k, ticks(k), k / 240.0);
  for (int s = 0; s < 4; ++s) motive.frame(5000 + 990 + s, ticks(k) + 3600 * static_cast<uint64_t>(FakeMotive::kClock), 3600);
  const int before = c.settle();
  for (int i = 0; i < 300; ++i, ++k) motive.frame(5000 + k, ticks(k), k / 240.0);
  EXPECT_GE(c.settle() - before, 300 - live::natnet::FrameSequencer::kConfirm);
  EXPECT_EQ(c.client.stats().missing_frames, 0u);
}

// One NAT_SERVERINFO whose application name is not UTF-8 aborted serve (nlohmann threw in
// /status). Now the name is cleaned when decoded, and every JSON writer replaces bad bytes.
TEST(HostileNatNet, ServerNameThatIsNotUtf8IsShownCleaned) {
  FT_REQUIRE_FIXTURE("natnet/serverinfo_packet_v3.bin");
  auto info = fixture_packet("serverinfo_packet_v3.bin");
  const uint8_t bad[] = {'M', 0xff, 0xfe, 0xc3, 0x28, 0x1b, '[', '3', '1', 'm', 0x80};
  std::copy(std::begin(bad), std::end(bad), info.begin() + 4);
  FakeMotive motive(25730, info);
  live::ServiceConfig cfg;
  cfg.natnet.command_port = 25730;
  cfg.natnet.transport = live::natnet::Transport::Unicast;
  cfg.http_port = 0;
  cfg.web_root = std::string(FT_SOURCE_DIR) + "/web";
  live::Service svc(cfg, read_bundle(std::string(FT_SOURCE_DIR) + "/models/default"));
  svc.start();
  for (int k = 0; k < 50; ++k) motive.frame(k + 1, ticks(k), k / 240.0);
  std::this_thread::sleep_for(150ms);
  const std::string http = raw_http(svc.http_port(), "/status");
  const auto status = nlohmann::json::parse(svc.status_json());
  svc.stop();
  EXPECT_EQ(status_of(http), 200);
  const std::string app = status["server"]["app"];
  EXPECT_TRUE(valid_utf8(app));
  EXPECT_NE(app.find("\xEF\xBF\xBD"), std::string::npos);  // U+FFFD where the bytes were
  EXPECT_EQ(app.find('\x1b'), std::string::npos);          // no terminal escape
  EXPECT_EQ(status["frames_out"], 50);
}

Take live5(uint64_t seed) {
  sim::SynthOptions o;
  o.motion.seconds = 1;
  o.motion.seed = seed;
  o.capture.layout = Layout::Live5;
  o.capture.seed = seed;
  return sim::synthesize(o).capture.take;
}

// Datagrams on the data port that are not frames (the info above, junk), from another
// address, or sent to the port rather than the group: none reaches the tracker or the counters
// of the stream, and the stream goes on.
TEST(HostileNatNet, DataPortTakesFramesOfTheServerOnly) {
  FT_REQUIRE_FIXTURE("natnet/serverinfo_packet_v3.bin");
  live::natnet::ServerConfig sc;
  sc.command_port = 25740;
  sc.data_port = 25741;
  sc.rate = 240;
  sc.loop = true;
  live::natnet::ReplayServer replay(sc, std::make_shared<const live::natnet::TakeStream>(std::vector<Take>{live5(4)}));
  replay.start();
  live::ServiceConfig cfg;
  cfg.natnet.command_port = 25740;
  cfg.natnet.data_port = 25741;
  cfg.http_port = -1;
  live::Service svc(cfg, read_bundle(std::string(FT_SOURCE_DIR) + "/models/default"));
  svc.start();
  asio::io_context io;
  const udp::endpoint group(asio::ip::make_address_v4(live::natnet::kMulticastGroup), 25741);
  udp::socket local(io, udp::endpoint(asio::ip::make_address_v4("127.0.0.1"), 0));
  local.set_option(asio::ip::multicast::outbound_interface(asio::ip::make_address_v4("127.0.0.1")));
  // Another host: 127.0.0.2 is this machine too, yet not the server's address.
  udp::socket other(io, udp::endpoint(asio::ip::make_address_v4("127.0.0.2"), 0));
  other.set_option(asio::ip::multicast::outbound_interface(asio::ip::make_address_v4("127.0.0.1")));
  // The probe that aborted serve: Motive's server info with a name that is not UTF-8.
  auto info = fixture_packet("serverinfo_packet_v3.bin");
  info[4] = 0xff, info[5] = 0xfe, info[6] = 0xc3;
  live::natnet::Frame f;
  live::natnet::decode_frame(fixture_packet("mocapframe_packet_v3.bin"), {3, 0, 0, 0}, f);
  f.frame_number = 2'000'000'000;
  std::vector<uint8_t> forged;
  live::natnet::encode_frame(f, {4, 1, 0, 0}, forged);
  std::this_thread::sleep_for(200ms);
  for (int k = 0; k < 20; ++k) {
    local.send_to(asio::buffer(info), group);   // from the server's address, but not a frame
    other.send_to(asio::buffer(forged), group);  // a frame, from elsewhere
    local.send_to(asio::buffer(forged), udp::endpoint(asio::ip::make_address_v4("127.0.0.1"), 25741));  // to the port, not the group
    std::this_thread::sleep_for(5ms);
  }
  std::this_thread::sleep_for(300ms);
  const auto status = nlohmann::json::parse(svc.status_json());
  svc.stop();
  replay.stop();
  EXPECT_EQ(status["bad_packets"], 20);
  EXPECT_EQ(status["foreign_packets"], 20);
  EXPECT_EQ(status["last_foreign_address"], "127.0.0.2");
  EXPECT_EQ(status["dropped"], 0);
  EXPECT_EQ(status["resyncs"], 0);
  EXPECT_GT(status["frames_out"].get<int>(), 100);
  EXPECT_EQ(status["server"]["natnet"], "4.1");  // the info on the data port changed nothing
}

// Two seconds of random datagrams on the data port (a flood killed serve within 2 s, and left
// its counters at millions): serve goes on tracking and its counters stay those of the stream.
TEST(HostileNatNet, RandomFloodOnTheDataPort) {
  live::natnet::ServerConfig sc;
  sc.command_port = 25750;
  sc.data_port = 25751;
  sc.rate = 240;
  sc.loop = true;
  live::natnet::ReplayServer replay(sc, std::make_shared<const live::natnet::TakeStream>(std::vector<Take>{live5(6)}));
  replay.start();
  live::ServiceConfig cfg;
  cfg.natnet.command_port = 25750;
  cfg.natnet.data_port = 25751;
  cfg.http_port = 0;
  cfg.web_root = std::string(FT_SOURCE_DIR) + "/web";
  live::Service svc(cfg, read_bundle(std::string(FT_SOURCE_DIR) + "/models/default"));
  svc.start();
  asio::io_context io;
  udp::socket s(io, udp::endpoint(asio::ip::make_address_v4("127.0.0.1"), 0));
  s.set_option(asio::ip::multicast::outbound_interface(asio::ip::make_address_v4("127.0.0.1")));
  const udp::endpoint group(asio::ip::make_address_v4(live::natnet::kMulticastGroup), 25751);
  std::mt19937_64 rng(5);
  std::vector<uint8_t> junk;
  uint64_t sent = 0;
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < 2s) {
    junk.resize(rng() % 1500);
    for (auto& b : junk) b = static_cast<uint8_t>(rng());
    if (junk.size() >= 4 && rng() % 2) {  // half of them with a plausible header: a frame of the right size
      junk[0] = live::natnet::kFrameOfData, junk[1] = 0;
      const uint16_t n = static_cast<uint16_t>(junk.size() - 4);
      std::memcpy(&junk[2], &n, 2);
    }
    boost::system::error_code ec;
    s.send_to(asio::buffer(junk), group, 0, ec);
    if (++sent % 64 == 0) std::this_thread::sleep_for(1ms);
  }
  std::this_thread::sleep_for(300ms);
  const std::string http = raw_http(svc.http_port(), "/status");
  const auto status = nlohmann::json::parse(svc.status_json());
  svc.stop();
  replay.stop();
  EXPECT_EQ(status_of(http), 200);
  EXPECT_GT(sent, 10000u);
  EXPECT_GT(status["bad_packets"].get<uint64_t>(), sent / 2);
  EXPECT_GT(status["frames_out"].get<int>(), 400);  // 240 Hz went on
  EXPECT_LT(status["missing_frames"].get<uint64_t>(), 50u);
  EXPECT_LT(status["dropped"].get<uint64_t>(), 50u);
}

}  // namespace
}  // namespace ft
