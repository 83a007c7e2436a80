// NatNet client and replay server on Boost.Asio UDP sockets.
//
// Transport as Motive does it: the client sends NAT_CONNECT from its command socket to the
// server's command port (1510); the server answers there with NAT_SERVERINFO. In multicast
// mode frames go to the group (239.255.42.99:1511) and every client on the machine may join;
// in unicast mode frames go to the address the client's command socket sent from, for as
// long as it sends keep-alives (this is how NatNetClient.py and the SDK samples receive them).
#include "fingertrack/live/natnet_net.h"

#include <utility>  // Boost 1.74 Asio uses std::exchange without including it (C++20)
#include <boost/asio.hpp>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <map>
#include <mutex>
#include <pthread.h>
#include <sched.h>
#include <thread>

#include <atomic>
#include <sys/prctl.h>
#include <time.h>

#include "fingertrack/live/sequencer.h"
#include "fingertrack/core/topology.h"

namespace ft::live::natnet {

namespace asio = boost::asio;
using udp = asio::ip::udp;

Transport parse_transport(const std::string& s) {
  if (s == "auto") return Transport::Auto;
  if (s == "multicast") return Transport::Multicast;
  if (s == "unicast") return Transport::Unicast;
  throw std::invalid_argument("transport '" + s + "': expected auto, multicast or unicast");
}

namespace {
asio::ip::address_v4 v4(const std::string& s, const char* what) {
  boost::system::error_code ec;
  const auto a = asio::ip::make_address_v4(s, ec);
  if (ec) throw std::invalid_argument(std::string(what) + " '" + s + "' is not an IPv4 address");
  return a;
}
// What a server of a newer NatNet than this client reads is asked to stream (unicast only).
constexpr Version kAskedBitstream{4, 1, 0, 0};
uint64_t now_ns() { return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count(); }
}  // namespace

// ---------------------------------------------------------------------------------------------
// Client

struct Client::Impl {
  ClientConfig cfg;
  asio::io_context io;
  udp::socket cmd{io};
  udp::socket data{io};
  udp::endpoint server_ep, cmd_from, data_from;
  asio::ip::address server_addr;  // datagrams from anywhere else are not the server's
  asio::steady_timer timer{io};
  asio::steady_timer wake{io};  // the wake-ahead loop's alarm
  std::array<uint8_t, kMaxPacket> cmd_buf{}, data_buf{};
  std::thread thread;
  FrameCallback cb;
  IdleCallback idle;
  Frame frame;  // reused: no allocation per frame once its vectors are large enough
  std::vector<uint8_t> out;

  mutable std::mutex mu;
  std::condition_variable cv;
  bool have_info = false;
  ServerInfo info;
  ModelDef def;
  ClientStats st;
  Transport transport = Transport::Auto;
  Version version{3, 0, 0, 0};  // guarded by mu; the bitstream the frames are decoded with
  // A server of a NatNet this client cannot read (5.x) is asked, in unicast, for bitstream 4.1
  // as the SDK's clients ask ("Bitstream,4.1", then "Bitstream" to read back what it streams).
  enum class Ask { None, Set, Query, Refused } ask = Ask::None;
  ServerInfo asked_info;  // the server's info while the request is pending
  std::string refusal;    // why the server's bitstream could not be used, for the timeout
  FrameSequencer sequencer;
  std::string thread_setup;
  // The wake-ahead schedule (client thread only): the frames' period and when the next is due.
  Clock::time_point last_arrival{}, due{};
  double period_s = 0, last_ts = 0, offset_s = 0;
  bool have_offset = false;
  bool sleeping = false;  // in the wake-ahead loop's sleep: a frame now finds the thread cold
  std::atomic<uint64_t> missed{0}, cold{0};

  // Affinity and real-time priority for the thread that runs the per-frame path.
  void setup_thread() {
    std::string what;
    if (cfg.cpu >= 0) {
      cpu_set_t set;
      CPU_ZERO(&set);
      CPU_SET(cfg.cpu, &set);
      const int rc = pthread_setaffinity_np(pthread_self(), sizeof set, &set);
      what += rc == 0 ? "pinned to core " + std::to_string(cfg.cpu) : "could not pin to core " + std::to_string(cfg.cpu) + " (" + std::strerror(rc) + ")";
    }
    if (cfg.realtime) {
      sched_param p{};
      p.sched_priority = 20;
      const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p);
      what += std::string(what.empty() ? "" : ", ") + (rc == 0 ? "SCHED_FIFO priority 20" : std::string("SCHED_FIFO refused (") + std::strerror(rc) + ")");
    }
    if (cfg.spin) what += std::string(what.empty() ? "" : ", ") + "busy-polling";
    else if (cfg.wake_ahead_us > 0) {
      // Timers of this thread fire within 1 µs of when asked (Linux's default slack is 50 µs).
      prctl(PR_SET_TIMERSLACK, 1000UL, 0, 0, 0);
      what += std::string(what.empty() ? "" : ", ") + "sleeping, polling from " + std::to_string(static_cast<int>(cfg.wake_ahead_us)) + " us before each frame is due";
    }
    std::lock_guard lk(mu);
    thread_setup = what;
  }

  void send(MessageId id) {
    if (id == kConnect) {
      Sender s{"fingertrack", {0, 1, 0, 0}, {4, 1, 0, 0}};
      encode_sender(kConnect, s, out);
    } else {
      encode_empty(id, out);
    }
    boost::system::error_code ec;
    cmd.send_to(asio::buffer(out), server_ep, 0, ec);
  }

  // When the next frame is due, for the wake-ahead window: on the sender's clock (the frames'
  // timestamps) mapped to ours by the smallest delay seen (a frame read late, because this
  // thread was asleep or busy, must not push the schedule late); from arrivals where the
  // timestamps say nothing (NatNet before 2.7 sends a float, or a take without time).
  void schedule(Clock::time_point t) {
    const double at = std::chrono::duration<double>(t.time_since_epoch()).count(), ts = frame.timestamp;
    const double dts = ts - last_ts;
    last_ts = ts;
    if (dts > 2e-4 && dts < 0.1) {
      period_s = period_s > 0 ? 0.95 * period_s + 0.05 * dts : dts;
      // The delay may rise slowly (1 µs a frame: clocks drift) and falls at once.
      offset_s = have_offset ? std::min(at - ts, offset_s + 1e-6) : at - ts;
      have_offset = true;
      due = Clock::time_point(std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(ts + period_s + offset_s)));
    } else {
      if (last_arrival != Clock::time_point{}) {
        const double dt = std::chrono::duration<double>(t - last_arrival).count();
        if (dt > 2e-4 && dt < 0.1) period_s = period_s > 0 ? 0.95 * period_s + 0.05 * dt : dt;
      }
      have_offset = false;
      if (period_s > 0) due = t + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(period_s));
    }
    last_arrival = t;
    if (sleeping) cold.store(cold.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
  }

  void send_request(const std::string& command) {
    encode_string(kRequest, command, out);
    boost::system::error_code ec;
    cmd.send_to(asio::buffer(out), server_ep, 0, ec);
  }

  // The server's info, or its answer to a bitstream request, makes the stream readable.
  void accept_server(ServerInfo si, const Version& stream) {
    info = std::move(si);
    version = stream;
    sequencer.set_clock(version.at_least(3, 0) ? static_cast<double>(info.clock_frequency) : 0);
    if (transport == Transport::Auto) transport = info.multicast && ask == Ask::None ? Transport::Multicast : Transport::Unicast;
    have_info = true;
    cv.notify_all();
  }

  // Answers to the bitstream request (command port, server's address checked by handle()).
  void on_bitstream_answer(std::span<const uint8_t> pkt, const Header& h) {
    const std::string base = "server " + asked_info.app_name + " speaks NatNet " + asked_info.natnet.str() + ", which is not supported (2.0 to 4.x)";
    if (h.id == kUnrecognizedRequest) {
      ask = Ask::Refused;
      refusal = base + ", and it refused the request for bitstream " + kAskedBitstream.str() + " (unrecognised request)";
      return;
    }
    if (ask == Ask::Set) {
      // Motive answers a command with a 4-byte status (0: done) or a string.
      if (h.size == 4) {
        int32_t status;
        std::memcpy(&status, pkt.data() + 4, 4);
        if (status != 0) {
          ask = Ask::Refused;
          refusal = base + ", and it refused the request for bitstream " + kAskedBitstream.str() + " (status " + std::to_string(status) + ")";
          return;
        }
      }
      ask = Ask::Query;
      send_request("Bitstream");
      return;
    }
    const std::string answer = decode_string(pkt);
    Version now{0, 0, 0, 0};
    if (answer.rfind("Bitstream,", 0) == 0) {
      try {
        now = Version::parse(answer.substr(10));
      } catch (const std::invalid_argument&) {
      }
    }
    if (!now.supported()) {
      ask = Ask::Refused;
      refusal = base + "; asked for bitstream " + kAskedBitstream.str() + ", it answered '" + answer.substr(0, 60) + "'";
      return;
    }
    accept_server(asked_info, now);
  }

  enum class Socket { Command, Data };

  // One datagram: from the server (its address, any port: Motive sends frames from its data
  // socket and answers from its command socket), of a kind this socket may carry.
  void handle(const uint8_t* p, size_t n, Clock::time_point t, const udp::endpoint& from, Socket on) {
    bool deliver = false;
    {
      std::lock_guard lk(mu);
      ++st.packets;
      if (from.address() != server_addr) {
        ++st.foreign_packets;
        if (st.last_foreign != from.address().to_string()) st.last_foreign = from.address().to_string();
        return;
      }
      try {
        const std::span<const uint8_t> pkt(p, n);
        const Header h = read_header(pkt);
        // The data port carries frames only (a server's info there would change the version);
        // replies come from the server's command port, frames may come from any of its ports.
        if (on == Socket::Data && h.id != kFrameOfData) throw NatNetError(0, "message id " + std::to_string(h.id) + " on the data port, which carries only frames");
        if (h.id != kFrameOfData && from != server_ep)
          throw NatNetError(0, "message id " + std::to_string(h.id) + " from port " + std::to_string(from.port()) + ", not the server's command port " +
                                   std::to_string(server_ep.port()));
        switch (h.id) {
          case kServerInfo: {
            ServerInfo si = decode_server_info(pkt);
            if (have_info) break;  // an answer to a repeated connect: nothing new
            if (!si.natnet.supported()) {
              const std::string base = "server " + si.app_name + " speaks NatNet " + si.natnet.str() + ", which is not supported (2.0 to 4.x)";
              const bool unicast = transport == Transport::Unicast || (transport == Transport::Auto && !si.multicast);
              if (!unicast)
                throw NatNetError(264, base + "; in unicast fingertrack asks such a server for bitstream " + kAskedBitstream.str() +
                                           ": set Motive's Transmission Type to Unicast (or --transport unicast)");
              if (ask == Ask::Refused) throw NatNetError(264, refusal);
              // Asked again on every repeated connect until it answers (a datagram may be lost).
              asked_info = std::move(si);
              ask = Ask::Set;
              refusal = base + ", and it did not answer the request for bitstream " + kAskedBitstream.str();
              send_request("Bitstream," + kAskedBitstream.str());
              break;
            }
            const Version stream = si.natnet;  // read before si is moved from
            accept_server(std::move(si), stream);
            break;
          }
          case kModelDef:
            decode_model_def(pkt, version, def);
            ++st.model_defs;
            cv.notify_all();
            break;
          case kFrameOfData: {
            if (!have_info) break;  // cannot decode before the version is known
            decode_frame(pkt, version, frame);
            const FrameVerdict v = sequencer.next(frame.frame_number, frame.stamp_transmit, frame.timestamp);
            const auto& ss = sequencer.stats();
            st.missing_frames = ss.missing;
            st.duplicate_frames = ss.duplicates;
            st.stale_frames = ss.stale;
            st.resyncs = ss.resyncs;
            if (v != FrameVerdict::Deliver) break;
            ++st.frames;
            if (frame.params & 2) send(kRequestModelDef);  // tracked models changed
            deliver = true;
            break;
          }
          case kResponse:
          case kUnrecognizedRequest:
            if (!have_info && (ask == Ask::Set || ask == Ask::Query)) on_bitstream_answer(pkt, h);
            break;
          case kMessageString:
          case kEchoResponse:
            break;
          default:
            throw NatNetError(0, "unexpected message id " + std::to_string(h.id));
        }
      } catch (const std::exception& e) {
        ++st.bad_packets;
        // Named with the server's version: a layout this client reads otherwise shows here.
        st.last_error = have_info ? "NatNet " + version.str() + " (" + info.app_name + "): " + e.what() : std::string(e.what());
      }
    }
    if (deliver) schedule(t);
    // The frame is only touched on this thread; the callback runs without the lock.
    if (deliver && cb) cb(frame, t);
  }

  void recv_cmd() {
    cmd.async_receive_from(asio::buffer(cmd_buf), cmd_from, [this](boost::system::error_code ec, size_t n) {
      // Closed by stop(): a completion queued before the close must not re-arm a receive on the
      // closed socket, which would fail at once, forever (a busy loop that stop() never joined).
      if (ec == asio::error::operation_aborted || !cmd.is_open()) return;
      if (!ec) handle(cmd_buf.data(), n, Clock::now(), cmd_from, Socket::Command);
      recv_cmd();
    });
  }
  void recv_data() {
    data.async_receive_from(asio::buffer(data_buf), data_from, [this](boost::system::error_code ec, size_t n) {
      if (ec == asio::error::operation_aborted || !data.is_open()) return;  // as recv_cmd
      if (!ec) handle(data_buf.data(), n, Clock::now(), data_from, Socket::Data);
      recv_data();
    });
  }
  void tick() {
    timer.expires_after(std::chrono::milliseconds(static_cast<int>(cfg.keepalive_s * 1000)));
    timer.async_wait([this](boost::system::error_code ec) {
      // A wait that completed before stop() cancelled it still runs: closed sockets say stop,
      // or the re-armed timer would keep io.run() and stop()'s join waiting for ever.
      if (ec || !cmd.is_open()) return;
      bool info_known, unicast;
      {
        std::lock_guard lk(mu);
        info_known = have_info;
        unicast = transport == Transport::Unicast;
      }
      if (!info_known) send(kConnect);
      else if (unicast) send(kKeepAlive);
      tick();
    });
  }
};

std::string local_address_towards(const std::string& host) {
  boost::system::error_code ec;
  const auto addr = asio::ip::make_address_v4(host, ec);
  if (ec) throw std::runtime_error("NatNet server '" + host + "' is not an IPv4 address");
  if (addr.is_loopback()) return "127.0.0.1";
  asio::io_context io;
  udp::socket s(io);
  s.open(udp::v4(), ec);
  if (!ec) s.connect(udp::endpoint(addr, kCommandPort), ec);  // UDP: chooses the route, sends nothing
  if (ec) throw std::runtime_error("no route to the NatNet server " + host + ": " + ec.message() + " (give --local)");
  return s.local_endpoint().address().to_string();
}

std::vector<DiscoveredServer> discover(const DiscoverConfig& cfg) {
  asio::io_context io;
  udp::socket s(io);
  boost::system::error_code ec;
  const auto local = asio::ip::make_address_v4(cfg.local, ec);
  if (ec) throw std::runtime_error("local interface '" + cfg.local + "' is not an IPv4 address");
  const auto to = asio::ip::make_address_v4(cfg.broadcast, ec);
  if (ec) throw std::runtime_error("broadcast address '" + cfg.broadcast + "' is not an IPv4 address");
  s.open(udp::v4());
  s.set_option(asio::socket_base::broadcast(true));
  s.bind(udp::endpoint(local, 0), ec);
  if (ec) throw std::runtime_error("cannot bind to " + cfg.local + ": " + ec.message());
  Sender me;
  me.name = "fingertrack discover";
  me.natnet_version = {4, 3, 0, 0};
  std::vector<uint8_t> out;
  encode_sender(kDiscovery, me, out);
  s.send_to(asio::buffer(out), udp::endpoint(to, cfg.command_port), 0, ec);
  if (ec) throw std::runtime_error("cannot send a discovery to " + cfg.broadcast + ":" + std::to_string(cfg.command_port) + ": " + ec.message());
  s.non_blocking(true);
  std::vector<DiscoveredServer> found;
  std::vector<uint8_t> buf(kMaxPacket);
  const auto until = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(cfg.wait_s));
  while (Clock::now() < until) {
    udp::endpoint from;
    const size_t n = s.receive_from(asio::buffer(buf), from, 0, ec);
    if (ec == asio::error::would_block) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
      continue;
    }
    if (ec) break;
    try {
      DiscoveredServer d{from.address().to_string(), from.port(), decode_server_info(std::span<const uint8_t>(buf.data(), n))};
      bool seen = false;
      for (const auto& e : found) seen = seen || (e.address == d.address && e.command_port == d.command_port);
      if (!seen) found.push_back(std::move(d));
    } catch (const NatNetError&) {
      // not a server's info: someone else's datagram
    }
  }
  return found;
}

Client::Client(ClientConfig cfg) : impl_(std::make_unique<Impl>()) { impl_->cfg = std::move(cfg); }
Client::~Client() { stop(); }

void Client::start(FrameCallback cb, IdleCallback idle) {
  auto& m = *impl_;
  m.cb = std::move(cb);
  m.idle = std::move(idle);
  m.transport = m.cfg.transport;
  if (m.cfg.local.empty()) m.cfg.local = local_address_towards(m.cfg.server);
  const auto local = v4(m.cfg.local, "local interface");
  m.server_ep = udp::endpoint(v4(m.cfg.server, "NatNet server"), m.cfg.command_port);
  m.server_addr = m.server_ep.address();
  m.cmd.open(udp::v4());
  m.cmd.set_option(asio::socket_base::receive_buffer_size(4 << 20));
  m.cmd.bind(udp::endpoint(local, 0));
  if (m.cfg.transport != Transport::Unicast) {
    // Several clients on one machine may listen to the group: share the port.
    m.data.open(udp::v4());
    m.data.set_option(asio::socket_base::reuse_address(true));
    m.data.set_option(asio::socket_base::receive_buffer_size(4 << 20));
    boost::system::error_code ec;
    // Bound to the group, not to every address: unicast datagrams sent to this port from
    // anywhere never reach the socket; the group is joined on the local interface only.
    const auto group = v4(m.cfg.multicast_group, "multicast group");
    if (!group.is_multicast()) throw std::invalid_argument("multicast group '" + m.cfg.multicast_group + "' is not a multicast address");
    m.data.bind(udp::endpoint(group, m.cfg.data_port), ec);
    if (ec) throw std::runtime_error("cannot bind the NatNet data port " + m.cfg.multicast_group + ":" + std::to_string(m.cfg.data_port) + ": " + ec.message());
    m.data.set_option(asio::ip::multicast::join_group(group, local), ec);
    if (ec) throw std::runtime_error("cannot join multicast group " + m.cfg.multicast_group + " on " + m.cfg.local + ": " + ec.message());
    m.recv_data();
  }
  m.recv_cmd();
  m.send(kConnect);
  m.tick();
  m.thread = std::thread([&m] {
    m.setup_thread();
    if (m.cfg.spin) {
      const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double, std::micro>(m.cfg.idle_period_us));
      auto next_idle = Clock::now();
      while (!m.io.stopped()) {  // stops by itself once stop() has closed the sockets
        if (m.io.poll() > 0 || !m.idle) continue;
        if (const auto now = Clock::now(); now >= next_idle) {
          m.idle();
          next_idle = now + period;
        }
      }
    } else if (m.cfg.wake_ahead_us > 0) {
      // Sleep until shortly before the next frame is due, then poll (with warm-ups) until it
      // comes: the caches and the CPU are awake when it does.
      const auto ahead = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double, std::micro>(m.cfg.wake_ahead_us));
      const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double, std::micro>(m.cfg.idle_period_us));
      Clock::time_point next_idle{}, armed{};
      while (!m.io.stopped() && m.cmd.is_open()) {  // stop() closes the sockets on this thread
        const auto now = Clock::now();
        if (m.due == Clock::time_point{} || now + ahead < m.due) {
          next_idle = {};  // a warm-up first thing in the next window
          m.sleeping = true;
          // Datagrams already waiting (a burst) are handled at once, without touching the alarm.
          if (m.io.poll() > 0) {
            m.sleeping = false;
            continue;
          }
          // The alarm: a timer (timerfd: to the microsecond) rather than run_one_for, whose epoll
          // timeout is rounded up to whole milliseconds (a window opened up to 1 ms late is
          // missed); set again only when the frame's time moved.
          const auto at = m.due == Clock::time_point{} ? now + std::chrono::milliseconds(50) : m.due - ahead;
          if (at != armed) {
            m.wake.expires_at(at);
            m.wake.async_wait([](boost::system::error_code) {});
            armed = at;
          }
          m.io.run_one();
          m.sleeping = false;
          continue;
        }
        if (m.io.poll() > 0) continue;
        if (now > m.due + ahead) {  // no frame: back to sleeping until a datagram comes
          m.due = {};
          m.missed.store(m.missed.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
          continue;
        }
        if (m.idle && m.cfg.idle_period_us > 0 && now >= next_idle) {
          m.idle();
          next_idle = now + period;
        }
      }
    } else {
      m.io.run();
    }
  });
  std::unique_lock lk(m.mu);
  if (!m.cv.wait_for(lk, std::chrono::duration<double>(m.cfg.connect_timeout_s), [&] { return m.have_info; })) {
    // Say why it may be: what did come, else the usual causes.
    std::string why;
    if (!m.refusal.empty()) why = "; " + m.refusal;
    else if (m.st.bad_packets > 0) why = "; its answers could not be used: " + m.st.last_error;
    else if (m.st.foreign_packets > 0) why = "; packets came from " + m.st.last_foreign + " instead (is --server that machine's address?)";
    else
      why = "; check that Motive streams (Streaming pane: Broadcast Frame Data on, Local Interface the address this machine reaches), "
            "that --server is that address and --local this machine's address on that network, and that no firewall drops UDP " +
            std::to_string(m.cfg.command_port) + "/" + std::to_string(m.cfg.data_port);
    lk.unlock();
    stop();
    throw std::runtime_error("no NatNet server answered at " + m.cfg.server + ":" + std::to_string(m.cfg.command_port) + " within " +
                             std::to_string(static_cast<int>(m.cfg.connect_timeout_s)) + " s (local interface " + m.cfg.local + ")" + why);
  }
  lk.unlock();
  asio::post(m.io, [&m] { m.send(kRequestModelDef); });
  lk.lock();
  m.cv.wait_for(lk, std::chrono::seconds(2), [&] { return m.st.model_defs > 0; });
}

void Client::stop() {
  auto& m = *impl_;
  if (!m.thread.joinable()) return;
  asio::post(m.io, [&m] {
    if (m.transport == Transport::Unicast) m.send(kDisconnect);
    m.timer.cancel();
    m.wake.cancel();
    boost::system::error_code ec;
    m.cmd.close(ec);
    m.data.close(ec);
  });
  m.thread.join();
  m.io.stop();
}

ServerInfo Client::server_info() const {
  std::lock_guard lk(impl_->mu);
  return impl_->info;
}
ModelDef Client::model_def() const {
  std::lock_guard lk(impl_->mu);
  return impl_->def;
}
ClientStats Client::stats() const {
  std::lock_guard lk(impl_->mu);
  return impl_->st;
}
std::string Client::thread_setup() const {
  std::lock_guard lk(impl_->mu);
  return impl_->thread_setup;
}
double Client::thread_cpu_seconds() const {
  auto& m = *impl_;
  if (!m.thread.joinable()) return 0;
  clockid_t id;
  timespec ts{};
  if (pthread_getcpuclockid(const_cast<std::thread&>(m.thread).native_handle(), &id) != 0 || clock_gettime(id, &ts) != 0) return 0;
  return static_cast<double>(ts.tv_sec) + ts.tv_nsec * 1e-9;
}
uint64_t Client::missed_windows() const { return impl_->missed.load(std::memory_order_relaxed); }
uint64_t Client::cold_frames() const { return impl_->cold.load(std::memory_order_relaxed); }

Version Client::stream_version() const {
  std::lock_guard lk(impl_->mu);
  return impl_->version;
}
Transport Client::transport() const {
  std::lock_guard lk(impl_->mu);
  return impl_->transport;
}

// ---------------------------------------------------------------------------------------------
// Take -> NatNet frames

TakeStream::TakeStream(std::vector<Take> takes) : takes_(std::move(takes)) {
  if (takes_.empty()) throw std::invalid_argument("replay: no take");
  frames_ = takes_[0].frames;
  rate_ = takes_[0].rate;
  int32_t next_body = 1, next_unlabelled = 50000;  // Motive numbers unlabelled markers high
  MarkerSetDesc all{"all", {}};
  for (size_t k = 0; k < takes_.size(); ++k) {
    auto& t = takes_[k];
    t.check_consistent();
    frames_ = std::min(frames_, t.frames);
    if (std::abs(t.rate - rate_) > 1e-6)
      throw std::invalid_argument(t.source + ": rate " + std::to_string(t.rate) + " Hz differs from the first take's " + std::to_string(rate_) + " Hz");
    for (auto& b : t.rigid_bodies) {
      RigidBodyDesc d;
      d.name = b.name;
      d.id = b.id = next_body++;
      for (const auto& m : b.definition) {
        RigidBodyMarkerDesc md;
        md.offset = {float(m.p_body.x()), float(m.p_body.y()), float(m.p_body.z())};
        md.name = m.name;
        d.markers.push_back(md);
      }
      def_.rigid_bodies.push_back(std::move(d));
    }
    std::vector<int32_t> ids;
    for (const auto& m : t.markers) {
      ids.push_back(m.labelled ? 0 : next_unlabelled++);
      if (m.labelled) all.marker_names.push_back(m.name);
    }
    unlabelled_ids_.push_back(std::move(ids));
  }
  if (!all.marker_names.empty()) def_.marker_sets.push_back(std::move(all));
}

void TakeStream::fill(size_t i, Frame& f) const {
  f.marker_sets.clear();
  f.other_markers.clear();
  f.rigid_bodies.clear();
  f.labeled_markers.clear();
  f.skeletons.clear();
  f.assets.clear();
  f.force_plates.clear();
  f.devices.clear();
  MarkerSet* all = nullptr;
  if (!def_.marker_sets.empty()) {
    f.marker_sets.resize(1);
    all = &f.marker_sets[0];
    all->name = "all";
    all->markers.clear();
  }
  for (size_t k = 0; k < takes_.size(); ++k) {
    const auto& t = takes_[k];
    for (const auto& b : t.rigid_bodies) {
      RigidBody rb;
      rb.id = b.id;
      const Pose& p = b.world_T_body[i];
      rb.pos = {float(p.t.x()), float(p.t.y()), float(p.t.z())};
      rb.q_xyzw = {float(p.q.x()), float(p.q.y()), float(p.q.z()), float(p.q.w())};
      const double err = b.mean_error.empty() ? 0.0 : b.mean_error[i];
      rb.mean_error = std::isfinite(err) ? float(err) : 0.f;
      rb.params = b.valid[i] ? 1 : 0;
      f.rigid_bodies.push_back(rb);
    }
    for (size_t m = 0; m < t.markers.size(); ++m) {
      const auto& tr = t.markers[m];
      const Vec3& p = tr.p[i];
      if (tr.labelled) {
        // A marker set keeps its slots; Motive sends occluded ones as zeros.
        all->markers.push_back(finite(p) ? std::array<float, 3>{float(p.x()), float(p.y()), float(p.z())} : std::array<float, 3>{0, 0, 0});
        continue;
      }
      if (!finite(p)) continue;
      const std::array<float, 3> x{float(p.x()), float(p.y()), float(p.z())};
      f.other_markers.push_back(x);
      LabeledMarker lm;
      lm.id = unlabelled_ids_[k][m];  // model id 0: unlabelled
      lm.pos = x;
      lm.size = 0.004f;
      lm.params = 0x10;  // unlabelled
      f.labeled_markers.push_back(lm);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Replay server

struct ReplayServer::Impl {
  ServerConfig cfg;
  std::shared_ptr<const TakeStream> stream;
  asio::io_context io;
  udp::socket cmd{io};
  udp::socket data{io};
  udp::endpoint from, group;
  std::array<uint8_t, kMaxPacket> buf{};
  std::vector<uint8_t> out;  // command replies (io thread)
  std::thread io_thread, pace_thread;
  std::atomic<bool> stopping{false}, done{false};

  mutable std::mutex mu;  // guards what follows
  std::map<udp::endpoint, Clock::time_point> clients;
  Version version;
  ServerStats st;
  Frame last;
  bool have_last = false;
  std::vector<uint8_t> last_packet;

  void reply(const std::vector<uint8_t>& p) {
    boost::system::error_code ec;
    cmd.send_to(asio::buffer(p), from, 0, ec);
  }

  ServerInfo info() const {
    ServerInfo s;
    s.app_name = cfg.app_name;
    s.natnet = version;
    s.data_port = cfg.data_port;
    s.multicast = cfg.multicast;
    const auto g = asio::ip::make_address_v4(cfg.multicast_group).to_bytes();
    std::copy(g.begin(), g.end(), s.multicast_address.begin());
    return s;
  }

  void handle(size_t n) {
    std::lock_guard lk(mu);
    ++st.requests;
    try {
      const std::span<const uint8_t> pkt(buf.data(), n);
      const Header h = read_header(pkt);
      switch (h.id) {
        case kConnect:
        case kDiscovery:
          decode_sender(pkt);
          if (h.id == kConnect && !cfg.multicast) clients[from] = Clock::now();
          encode_server_info(info(), out);
          reply(out);
          break;
        case kKeepAlive:
          if (!cfg.multicast) clients[from] = Clock::now();
          break;
        case kDisconnect:
          clients.erase(from);
          break;
        case kRequestModelDef:
          encode_model_def(stream->model_def(), version, out);
          reply(out);
          break;
        case kRequestFrameOfData:
          if (have_last) {
            encode_frame(last, version, out);
            reply(out);
          }
          break;
        case kEchoRequest: {
          if (h.size < 8) throw NatNetError(4, "echo request shorter than its 8-byte stamp");
          uint64_t stamp;
          std::memcpy(&stamp, buf.data() + 4, 8);
          encode_echo(kEchoResponse, stamp, now_ns(), out);
          reply(out);
          break;
        }
        case kRequest: {
          const std::string c = decode_string(pkt);
          std::string answer;
          if (c == "Bitstream") {
            answer = "Bitstream," + version.str();
          } else if (c.rfind("Bitstream,", 0) == 0) {
            version = Version::parse(c.substr(10));  // throws on nonsense: counted as bad
            answer = "OK";
          } else if (c.rfind("TimelinePlay", 0) == 0 || c.rfind("TimelineStop", 0) == 0 || c.rfind("SetPlaybackCurrentFrame", 0) == 0) {
            answer = "OK";  // the replay runs on its own; accepted so SDK samples proceed
          } else {
            encode_empty(kUnrecognizedRequest, out);
            reply(out);
            break;
          }
          encode_string(kResponse, answer, out);
          reply(out);
          break;
        }
        default:
          throw NatNetError(0, "unexpected message id " + std::to_string(h.id));
      }
    } catch (const std::exception&) {
      ++st.bad_requests;
    }
  }

  void recv() {
    cmd.async_receive_from(asio::buffer(buf), from, [this](boost::system::error_code ec, size_t n) {
      if (ec == asio::error::operation_aborted || !cmd.is_open()) return;  // closed by stop(): no re-arming
      if (!ec) handle(n);
      recv();
    });
  }

  void pace() {
    const double rate = cfg.rate > 0 ? cfg.rate : stream->rate();
    const auto period = std::chrono::duration<double>(1.0 / rate);
    const auto t0 = Clock::now();
    Frame f;
    std::vector<uint8_t> pkt;
    int32_t number = 0;
    // Frames on the camera clock, as Motive sends them: sleep until shortly before each is due
    // (timer slack 1 µs), then wait the rest out on the CPU; a sleep alone wakes this thread
    // tens to hundreds of microseconds late on a loaded or virtual machine.
    prctl(PR_SET_TIMERSLACK, 1000UL, 0, 0, 0);
    const auto spin_for = std::chrono::microseconds(200);
    for (uint64_t k = 0; !stopping; ++k) {
      size_t i = k % stream->frames();
      if (!cfg.loop && k >= stream->frames()) break;
      const auto due = t0 + std::chrono::duration_cast<Clock::duration>(period * static_cast<double>(k));
      std::this_thread::sleep_until(due - spin_for);
      while (Clock::now() < due && !stopping) {
      }
      stream->fill(i, f);
      f.frame_number = ++number;
      f.timestamp = static_cast<double>(k) / rate;
      const uint64_t ns = now_ns();
      f.stamp_mid_exposure = f.stamp_data_received = f.stamp_transmit = ns;
      std::lock_guard lk(mu);
      const double late = std::chrono::duration<double, std::milli>(Clock::now() - due).count();
      st.late_ms_max = std::max(st.late_ms_max, late);
      try {
        encode_frame(f, version, pkt);
      } catch (const NatNetError&) {
        continue;  // a frame too large for NatNet: skipped (Motive would fragment it)
      }
      boost::system::error_code ec;
      if (cfg.multicast) data.send_to(asio::buffer(pkt), group, 0, ec);
      const auto now = Clock::now();
      for (auto it = clients.begin(); it != clients.end();) {
        if (now - it->second > std::chrono::duration<double>(cfg.unicast_timeout_s)) {
          it = clients.erase(it);
          continue;
        }
        data.send_to(asio::buffer(pkt), it->first, 0, ec);
        ++it;
      }
      st.clients = clients.size();
      ++st.frames_sent;
      last = f;
      have_last = true;
    }
    done = true;
  }
};

ReplayServer::ReplayServer(ServerConfig cfg, std::shared_ptr<const TakeStream> stream) : impl_(std::make_unique<Impl>()) {
  impl_->cfg = std::move(cfg);
  impl_->stream = std::move(stream);
  impl_->version = impl_->cfg.version;
  if (!impl_->version.supported()) throw std::invalid_argument("NatNet version " + impl_->version.str() + " is not supported");
  if (impl_->stream->frames() == 0) throw std::invalid_argument("replay: the take has no frames");
}
ReplayServer::~ReplayServer() { stop(); }

void ReplayServer::start() {
  auto& m = *impl_;
  const auto bind = v4(m.cfg.bind, "bind address");
  m.cmd.open(udp::v4());
  boost::system::error_code ec;
  m.cmd.bind(udp::endpoint(bind, m.cfg.command_port), ec);
  if (ec) throw std::runtime_error("cannot bind the NatNet command port " + m.cfg.bind + ":" + std::to_string(m.cfg.command_port) + ": " + ec.message());
  m.data.open(udp::v4());
  m.data.set_option(asio::socket_base::send_buffer_size(4 << 20));
  m.data.bind(udp::endpoint(bind, 0), ec);
  if (ec) throw std::runtime_error("cannot bind a data socket on " + m.cfg.bind + ": " + ec.message());
  m.group = udp::endpoint(v4(m.cfg.multicast_group, "multicast group"), m.cfg.data_port);
  if (m.cfg.multicast) {
    if (!bind.is_unspecified()) m.data.set_option(asio::ip::multicast::outbound_interface(bind));
    m.data.set_option(asio::ip::multicast::enable_loopback(true));
    m.data.set_option(asio::ip::multicast::hops(1));
  }
  m.recv();
  m.io_thread = std::thread([&m] { m.io.run(); });
  m.pace_thread = std::thread([&m] { m.pace(); });
}

void ReplayServer::stop() {
  auto& m = *impl_;
  m.stopping = true;
  if (m.pace_thread.joinable()) m.pace_thread.join();
  if (m.io_thread.joinable()) {
    asio::post(m.io, [&m] {
      boost::system::error_code ec;
      m.cmd.close(ec);
    });
    m.io_thread.join();
  }
}

bool ReplayServer::finished() const { return impl_->done; }
ServerStats ReplayServer::stats() const {
  std::lock_guard lk(impl_->mu);
  return impl_->st;
}

}  // namespace ft::live::natnet
