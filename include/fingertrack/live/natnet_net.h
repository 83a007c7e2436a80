// NatNet over UDP: a client that talks to Motive as the SDK does, and a server that streams
// a take as Motive would (fingertrack replay). Both run their sockets on a thread of their own.
#pragma once
#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "fingertrack/live/natnet.h"
#include "fingertrack/core/take.h"

namespace ft::live::natnet {

using Clock = std::chrono::steady_clock;

enum class Transport { Auto, Multicast, Unicast };
/// "auto", "multicast" or "unicast"; throws std::invalid_argument otherwise.
Transport parse_transport(const std::string& s);

struct ClientConfig {
  std::string server = "127.0.0.1";  ///< Motive's address (command port)
  /// Interface of the command socket and of the multicast membership; empty: the address this
  /// machine reaches the server from (local_address_towards), 127.0.0.1 for a local server.
  std::string local;
  // Only datagrams from the server's address are read; the data socket is bound to the group.
  std::string multicast_group = kMulticastGroup;
  uint16_t command_port = kCommandPort, data_port = kDataPort;
  Transport transport = Transport::Auto;  ///< auto: whatever the server's info says
  double connect_timeout_s = 5;
  double keepalive_s = 1;  ///< unicast keep-alive period
  int cpu = -1;            ///< pin the receiving thread (which runs the per-frame path) to this core
  bool realtime = false;   ///< run that thread SCHED_FIFO (needs root or CAP_SYS_NICE)
  /// Busy-poll the sockets instead of sleeping in epoll: no wake-up per frame and a core kept
  /// warm between frames, for the lowest and steadiest latency; costs that core at 100 %.
  bool spin = false;
  /// While spinning, the idle callback (Client::start) runs when no datagram is waiting, at
  /// most once per this period (0: never): a frame that arrives meanwhile waits for it.
  double idle_period_us = 100;
  /// Without spin: sleep until this long before the next frame is due (from the period of the
  /// frames so far), then poll with the idle callback's warm-ups until it comes: the latency of
  /// spinning for a fraction of its CPU. A frame that does not come within that long past its
  /// time ends the window (sleep until the next datagram). 0: sleep in epoll until a datagram
  /// wakes the thread.
  double wake_ahead_us = 400;
};

struct ClientStats {
  uint64_t packets = 0;          ///< datagrams received
  uint64_t frames = 0;           ///< frames decoded and handed on
  uint64_t bad_packets = 0;      ///< from the server but truncated, oversized, garbled or on the wrong port: counted and skipped
  uint64_t foreign_packets = 0;  ///< from another address than the server's: ignored unread
  uint64_t missing_frames = 0;   ///< frames skipped in the server's numbering (lost on the network); see FrameSequencer
  uint64_t duplicate_frames = 0; ///< the same frame again (e.g. by multicast and unicast)
  uint64_t stale_frames = 0;     ///< out of sequence and not confirmed (late, or forged): not handed on
  uint64_t resyncs = 0;          ///< new frame numberings followed (take looped or scrubbed, server restarted)
  uint64_t model_defs = 0;
  std::string last_error;        ///< of the last bad packet
  std::string last_foreign;      ///< address of the last foreign datagram
};

/// Called on the client's thread for every new frame, with the time its datagram was read.
using FrameCallback = std::function<void(const Frame&, Clock::time_point received)>;
/// Called on the client's thread between frames while it polls (ClientConfig::spin, or the
/// wake-ahead window).
using IdleCallback = std::function<void()>;

/// The local address the routing table would send datagrams to host from (a UDP socket
/// connected, nothing sent); throws std::runtime_error naming host when there is no route.
std::string local_address_towards(const std::string& host);

/// A server that answered a discovery broadcast.
struct DiscoveredServer {
  std::string address;  ///< where the answer came from
  uint16_t command_port = 0;
  ServerInfo info;
};
struct DiscoverConfig {
  std::string broadcast = "255.255.255.255";  ///< where NAT_DISCOVERY goes (a subnet's broadcast, or one host)
  std::string local = "0.0.0.0";              ///< the interface it goes out of
  uint16_t command_port = kCommandPort;
  double wait_s = 2;                          ///< how long answers are collected
};
/// Sends NAT_DISCOVERY (as the SDK's clients do) and lists the servers that answer with their
/// info; answers that do not decode are left out. Throws std::runtime_error when it cannot send.
std::vector<DiscoveredServer> discover(const DiscoverConfig& cfg);

class Client {
 public:
  explicit Client(ClientConfig cfg);
  ~Client();
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  /// Connects (NAT_CONNECT, server info, model definitions) and starts streaming to cb;
  /// idle, when given, runs between frames while spinning (see ClientConfig::idle_period_us).
  /// Throws std::runtime_error when no server answers within connect_timeout_s.
  void start(FrameCallback cb, IdleCallback idle = {});
  void stop();
  ServerInfo server_info() const;
  ModelDef model_def() const;
  ClientStats stats() const;
  /// Transport in use after the handshake.
  Transport transport() const;
  /// The bitstream frames are decoded with: the server's NatNet, or 4.1 when a server of a
  /// newer one was asked for it in unicast (server_info().natnet stays what the server speaks).
  Version stream_version() const;
  /// What became of the cpu/realtime requests ("" when none was made), e.g. a refusal.
  std::string thread_setup() const;
  /// CPU time the receiving thread (the per-frame path) has used, in seconds.
  double thread_cpu_seconds() const;
  /// Wake-ahead windows (ClientConfig::wake_ahead_us) that ended without a frame, and frames
  /// that came while the thread slept (before their window).
  uint64_t missed_windows() const;
  uint64_t cold_frames() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// A take as a NatNet stream: rigid bodies, unlabelled markers (model id 0, in the legacy
/// "other markers" and the labelled-marker list, as Motive sends them), labelled markers in
/// a marker set "all". Several takes (one per hand) play side by side.
class TakeStream {
 public:
  explicit TakeStream(std::vector<Take> takes);
  size_t frames() const { return frames_; }
  double rate() const { return rate_; }
  const ModelDef& model_def() const { return def_; }
  /// Frame i of the take (i < frames()); frame numbers and timestamps are set by the server.
  void fill(size_t i, Frame& f) const;

 private:
  std::vector<Take> takes_;
  std::vector<std::vector<int32_t>> unlabelled_ids_;  // per take, per marker track: Motive-style id
  ModelDef def_;
  size_t frames_ = 0;
  double rate_ = 240;
};

struct ServerConfig {
  std::string bind = "127.0.0.1";  ///< address of the command socket and the multicast interface
  std::string multicast_group = kMulticastGroup;
  uint16_t command_port = kCommandPort, data_port = kDataPort;
  bool multicast = true;  ///< else unicast to each client that connected and keeps alive
  Version version;        ///< bitstream version (clients may change it with "Bitstream,X.Y")
  double rate = 0;        ///< frames per second; 0: the take's
  bool loop = false;
  double unicast_timeout_s = 10;
  std::string app_name = "fingertrack replay";  ///< what the server info says it is (at most 255 bytes)
};

struct ServerStats {
  uint64_t frames_sent = 0, requests = 0, bad_requests = 0, clients = 0;
  double late_ms_max = 0;  ///< worst lateness of a frame against its schedule
};

/// fingertrack replay: serves NatNet on the command port and streams frames at the rate.
class ReplayServer {
 public:
  ReplayServer(ServerConfig cfg, std::shared_ptr<const TakeStream> stream);
  ~ReplayServer();
  ReplayServer(const ReplayServer&) = delete;
  ReplayServer& operator=(const ReplayServer&) = delete;
  /// Binds the sockets (throws with the address when that fails) and starts streaming.
  void start();
  void stop();
  /// True once a non-looping take has been sent to the end.
  bool finished() const;
  ServerStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ft::live::natnet
