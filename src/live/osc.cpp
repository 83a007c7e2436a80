// OSC bundles with liblo. liblo builds the bundles once, with every message and argument, and
// serialises them; the byte offset of each message's arguments in those datagrams is recorded,
// and each frame only rewrites those big-endian arguments and sends the datagrams on a
// connected socket. (liblo's lo_send_bundle allocates per message and per send, 6.7 us a
// bundle; re-serialising our messages every frame cost 2-5 us of the 8-10 us a frame takes in
// serve; a connected socket skips the route lookup of every sendto.)
#include "fingertrack/live/osc.h"

#include <lo/lo.h>
#include <arpa/inet.h>
#include <netdb.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "fingertrack/core/joint_frames.h"
#include "fingertrack/core/topology.h"

namespace ft::live {

OscFrame parse_osc_frame(const std::string& s) {
  if (s == "motive") return OscFrame::Motive;
  if (s == "unity") return OscFrame::Unity;
  throw std::invalid_argument("OSC frame '" + s + "': expected motive or unity");
}

namespace {
// Writes one OSC argument (int32 or float32, big-endian) at a recorded offset.
inline void put_u32(char* p, uint32_t v) noexcept {
  const uint32_t be = htonl(v);
  std::memcpy(p, &be, sizeof be);
}
inline void put_f(char* p, float v) noexcept {
  uint32_t u;
  std::memcpy(&u, &v, sizeof u);
  put_u32(p, u);
}
inline void put_i(char* p, int32_t v) noexcept { put_u32(p, static_cast<uint32_t>(v)); }

uint32_t get_u32(const std::vector<char>& w, size_t at) {
  uint32_t be;
  std::memcpy(&be, w.data() + at, sizeof be);
  return ntohl(be);
}
size_t padded(size_t n) { return (n + 4) & ~size_t(3); }  // a string and its NUL, to a multiple of 4

// One message of the scheme: its address and argument types (OSC type tags without the ',').
struct Msg {
  std::string path, types;
  size_t size() const {  // as an element of a bundle: size prefix, padded path and tags, arguments
    size_t args = 0;
    for (char c : types) args += c == 't' ? 8 : 4;
    return 4 + padded(path.size()) + padded(types.size() + 1) + args;
  }
};

// OSC time tag (NTP: seconds since 1900 and a 32-bit fraction) of the wall clock now.
inline void put_timetag_now(char* p) noexcept {
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
  const uint64_t secs = static_cast<uint64_t>(ns / 1000000000) + 2208988800ull;
  const uint64_t frac = (static_cast<uint64_t>(ns % 1000000000) << 32) / 1000000000ull;
  put_u32(p, static_cast<uint32_t>(secs));
  put_u32(p + 4, static_cast<uint32_t>(frac));
}
}  // namespace

struct OscSender::Impl {
  OscConfig cfg;
  int fd = -1;
  std::vector<Msg> msgs;
  std::vector<std::vector<char>> wires;  // the serialised bundles; frames rewrite their arguments in place
  struct Slot {
    size_t wire, at;  // which bundle, offset of the message's first argument in it
  };
  std::vector<Slot> slot;  // per message
  size_t frame_msg = 0, time_msg = 0;
  struct HandMsgs {
    Side side = Side::Right;
    size_t body = 0, body_rot = 0, flags = 0;
    std::array<size_t, kFingers> finger{};
    std::array<size_t, kJoints> pos{}, rot{};
  };
  std::vector<HandMsgs> hands;
  uint64_t calls = 0;
  // All bundles of a frame go out in one sendmmsg() (one system call, not one per bundle).
  std::vector<iovec> iov;
  std::vector<mmsghdr> mm;

  int warm_fd = -1;  // a loopback socket of our own (the target's address family) that warm() sends to
  sockaddr_storage warm_to{};
  socklen_t warm_len = 0;
  ~Impl() {
    if (fd >= 0) ::close(fd);
    if (warm_fd >= 0) ::close(warm_fd);
  }
  char* arg(size_t msg) noexcept { return wires[slot[msg].wire].data() + slot[msg].at; }
  size_t add(std::string path, std::string types) {
    msgs.push_back({std::move(path), std::move(types)});
    return msgs.size() - 1;
  }
};

OscSender::OscSender(const std::string& target, const std::vector<Side>& hands, OscFrame frame, OscPoints points)
    : OscSender(OscConfig{target, hands, frame, points}) {}

OscSender::OscSender(OscConfig cfg) : impl_(std::make_unique<Impl>()) {
  auto& m = *impl_;
  const std::string target = cfg.target;
  if (cfg.every < 1) throw std::invalid_argument("OSC: send every " + std::to_string(cfg.every) + " frames: expected 1 or more");
  const auto colon = target.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == target.size())
    throw std::invalid_argument("OSC target '" + target + "': expected HOST:PORT, e.g. 127.0.0.1:9000");
  const std::string host = target.substr(0, colon), port = target.substr(colon + 1);
  for (char c : port)
    if (c < '0' || c > '9') throw std::invalid_argument("OSC target '" + target + "': port '" + port + "' is not a number");
  m.cfg = std::move(cfg);

  // The scheme (docs/osc.md), in groups that stay in one bundle: the frame, then per hand its
  // body and flags, then per finger its confidence, flags and joints.
  std::vector<std::vector<size_t>> groups;
  m.frame_msg = m.add("/fingertrack/frame", "iiii");  // frame, hands, timestamp s, µs
  m.time_msg = m.add("/fingertrack/time", "t");       // wall clock when sent
  groups.push_back({m.frame_msg, m.time_msg});
  for (const auto& h : m.cfg.hands) {
    Impl::HandMsgs hm;
    hm.side = h;
    const std::string base = "/fingertrack/" + std::string(side_name(h)) + "/";
    hm.body = m.add(base + "body", "fff");
    hm.body_rot = m.add(base + "body/rot", "ffff");
    hm.flags = m.add(base + "flags", "i");
    groups.push_back({hm.body, hm.body_rot, hm.flags});
    for (int f = 0; f < kFingers; ++f) {
      hm.finger[f] = m.add(base + "finger/" + std::string(finger_name(f)), "fi");
      std::vector<size_t> g{hm.finger[f]};
      for (int k = 0; k < kLevels; ++k) {
        const int j = joint_index(f, k);
        hm.pos[j] = m.add(base + "joint/" + joint_name(j), "fff");
        hm.rot[j] = m.add(base + "joint/" + joint_name(j) + "/rot", "ffff");
        g.push_back(hm.pos[j]);
        g.push_back(hm.rot[j]);
      }
      groups.push_back(std::move(g));
    }
    m.hands.push_back(hm);
  }
  // Groups packed in order into bundles of at most max_datagram bytes ("#bundle", time tag).
  std::vector<std::vector<size_t>> bundles;
  size_t fill = 0;
  for (const auto& g : groups) {
    size_t bytes = 0;
    for (size_t i : g) bytes += m.msgs[i].size();
    if (16 + bytes > m.cfg.max_datagram)
      throw std::invalid_argument("OSC: datagrams of at most " + std::to_string(m.cfg.max_datagram) + " bytes cannot hold " + m.msgs[g[0]].path + " and its messages (" +
                                  std::to_string(16 + bytes) + " bytes)");
    if (bundles.empty() || fill + bytes > m.cfg.max_datagram) bundles.emplace_back(), fill = 16;
    bundles.back().insert(bundles.back().end(), g.begin(), g.end());
    fill += bytes;
  }

  addrinfo hints{}, *res = nullptr;
  hints.ai_socktype = SOCK_DGRAM;
  if (getaddrinfo(host.c_str(), port.c_str(), &hints, &res) != 0 || !res) throw std::invalid_argument("OSC target '" + target + "': cannot resolve " + host);
  const int family = res->ai_family;
  m.fd = ::socket(family, SOCK_DGRAM, 0);
  // A connected UDP socket sends without a route lookup per datagram; connect() only records
  // the destination, so it succeeds whether or not anything listens there yet.
  const int rc = m.fd < 0 ? -1 : ::connect(m.fd, res->ai_addr, res->ai_addrlen);
  freeaddrinfo(res);
  if (m.fd < 0) throw std::runtime_error("OSC: cannot open a UDP socket");
  if (rc != 0) throw std::runtime_error("OSC target '" + target + "': " + std::strerror(errno));
  if (family == AF_INET6) {
    auto& a = reinterpret_cast<sockaddr_in6&>(m.warm_to);
    a.sin6_family = AF_INET6;
    a.sin6_addr = in6addr_loopback;
    m.warm_len = sizeof a;
  } else {
    auto& a = reinterpret_cast<sockaddr_in&>(m.warm_to);
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    m.warm_len = sizeof a;
  }
  m.warm_fd = ::socket(family, SOCK_DGRAM | SOCK_NONBLOCK, 0);
  if (m.warm_fd < 0 || ::bind(m.warm_fd, reinterpret_cast<const sockaddr*>(&m.warm_to), m.warm_len) != 0 ||
      ::getsockname(m.warm_fd, reinterpret_cast<sockaddr*>(&m.warm_to), &m.warm_len) != 0)
    throw std::runtime_error(std::string("OSC: cannot open a loopback socket for warm(): ") + std::strerror(errno));

  // Each bundle built and serialised by liblo once; then walked (OSC 1.0: "#bundle", time tag,
  // size-prefixed messages of padded path, padded type tag, arguments) to record where each
  // message's arguments start.
  m.slot.resize(m.msgs.size());
  for (size_t b = 0; b < bundles.size(); ++b) {
    lo_bundle bundle = lo_bundle_new(LO_TT_IMMEDIATE);
    for (size_t i : bundles[b]) {
      lo_message msg = lo_message_new();
      for (char c : m.msgs[i].types) {
        if (c == 'i') lo_message_add_int32(msg, 0);
        else if (c == 'f') lo_message_add_float(msg, 0.f);
        else lo_message_add_timetag(msg, LO_TT_IMMEDIATE);
      }
      lo_bundle_add_message(bundle, m.msgs[i].path.c_str(), msg);  // the path must outlive the bundle: msgs does
    }
    std::vector<char> wire(lo_bundle_length(bundle));
    size_t len = wire.size();
    const bool ok = lo_bundle_serialise(bundle, wire.data(), &len) != nullptr && len == wire.size();
    lo_bundle_free_recursive(bundle);  // frees the messages too
    if (!ok) throw std::runtime_error("OSC: liblo could not serialise a bundle");
    size_t at = 16;
    for (size_t i : bundles[b]) {
      if (at + 4 > len) throw std::logic_error("OSC: bundle shorter than its messages");
      const size_t size = get_u32(wire, at), msg = at + 4;
      const char* path = wire.data() + msg;
      const size_t tt = msg + padded(std::strlen(path));
      if (path != m.msgs[i].path || wire.data() + tt != "," + m.msgs[i].types)
        throw std::logic_error("OSC: unexpected layout of liblo's bundle at message " + m.msgs[i].path);
      m.slot[i] = {b, tt + padded(m.msgs[i].types.size() + 1)};
      at = msg + size;
    }
    if (at != len) throw std::logic_error("OSC: bundle longer than its messages");
    m.wires.push_back(std::move(wire));
  }
  m.iov.resize(m.wires.size());
  m.mm.resize(m.wires.size());
  for (size_t b = 0; b < m.wires.size(); ++b) {
    m.iov[b] = {m.wires[b].data(), m.wires[b].size()};
    m.mm[b] = {};
    m.mm[b].msg_hdr.msg_iov = &m.iov[b];
    m.mm[b].msg_hdr.msg_iovlen = 1;
  }
}

OscSender::~OscSender() = default;

size_t OscSender::bundles_per_frame() const { return impl_->wires.size(); }
size_t OscSender::largest_bundle() const {
  size_t n = 0;
  for (const auto& w : impl_->wires) n = std::max(n, w.size());
  return n;
}

void OscSender::warm() noexcept {
  auto& m = *impl_;
  // The first bundle through the same socket to our own port: udp_sendmsg, the loopback
  // device and the receive path run as for a frame (an explicit address on a connected UDP
  // socket is allowed); then drained, so the socket never fills.
  const auto& w = m.wires.front();
  if (::sendto(m.fd, w.data(), w.size(), 0, reinterpret_cast<const sockaddr*>(&m.warm_to), m.warm_len) > 0) bump(warmed_);
  char b[16];
  while (::recv(m.warm_fd, b, sizeof b, MSG_DONTWAIT) > 0) {
  }
}

bool OscSender::send(int32_t frame_number, double timestamp, const std::vector<HandState>& hands) {
  auto& m = *impl_;
  if (m.calls++ % static_cast<uint64_t>(m.cfg.every) != 0) {
    bump(skipped_);
    return true;
  }
  // Unity: x mirrored (left-handed, y up), rotations as OptiTrack's Unity plugin gives them
  // (-qx, qy, qz, -qw): the same rotation as the mirror (qx, -qy, -qz, qw), the same numbers
  // as the plugin.
  const bool unity = m.cfg.frame == OscFrame::Unity;
  const float sx = unity ? -1.f : 1.f;
  auto put_q = [unity](char* p, float x, float y, float z, float w) noexcept {
    const float v[4] = {unity ? -x : x, y, z, unity ? -w : w};
    for (int c = 0; c < 4; ++c) put_f(p + 4 * c, v[c]);
  };
  {
    char* a = m.arg(m.frame_msg);
    put_i(a, frame_number);
    put_i(a + 4, static_cast<int32_t>(m.hands.size()));
    // Motive's timestamp as whole seconds and microseconds: exact for 68 years of uptime,
    // where a float32 loses a 240 Hz frame after ~10 hours.
    int64_t us = std::isfinite(timestamp) && timestamp > 0 && timestamp < 2e9 ? static_cast<int64_t>(std::llround(timestamp * 1e6)) : 0;
    put_i(a + 8, static_cast<int32_t>(us / 1000000));
    put_i(a + 12, static_cast<int32_t>(us % 1000000));
    put_timetag_now(m.arg(m.time_msg));
  }
  for (size_t k = 0; k < m.hands.size() && k < hands.size(); ++k) {
    const auto& hs = hands[k];
    const auto& hm = m.hands[k];
    const Pose& b = hs.world_T_body;
    char* a = m.arg(hm.body);
    put_f(a, sx * float(b.t.x())), put_f(a + 4, float(b.t.y())), put_f(a + 8, float(b.t.z()));
    put_q(m.arg(hm.body_rot), float(b.q.x()), float(b.q.y()), float(b.q.z()), float(b.q.w()));
    put_i(m.arg(hm.flags), static_cast<int32_t>(hs.out.flags));
    for (int f = 0; f < kFingers; ++f) {
      char* fa = m.arg(hm.finger[f]);
      put_f(fa, hs.out.confidence[f]);
      put_i(fa + 4, static_cast<int32_t>(hs.out.finger_flags[f]));
    }
    const bool centres = m.cfg.points == OscPoints::Centres && hs.out.has_centres;
    const auto& pts = centres ? hs.out.centres : hs.out.joints;
    const auto rot = bone_rotations(pts, hm.side);
    for (int j = 0; j < kJoints; ++j) {
      char* pa = m.arg(hm.pos[j]);
      put_f(pa, sx * pts[j].x()), put_f(pa + 4, pts[j].y()), put_f(pa + 8, pts[j].z());
      put_q(m.arg(hm.rot[j]), rot[j].x(), rot[j].y(), rot[j].z(), rot[j].w());
    }
  }
  const unsigned total = static_cast<unsigned>(m.mm.size());
  unsigned done = 0;
  bool retried = false;
  while (done < total) {
    const int n = ::sendmmsg(m.fd, m.mm.data() + done, total - done, 0);
    if (n > 0) {
      done += static_cast<unsigned>(n);
      continue;
    }
    // A connected socket reports an earlier datagram's ICMP "port unreachable" (no receiver
    // yet) on the next send, which then did not go out: send it again, once.
    if (n < 0 && errno == ECONNREFUSED && !retried) {
      retried = true;
      continue;
    }
    break;
  }
  bump(sent_, done);
  if (done < total) {
    bump(errors_, total - done);
    return false;
  }
  bump(frames_);
  return true;
}

}  // namespace ft::live
