// OSC bundles with liblo. liblo builds the bundle once, with every message and argument, and
// serialises it; the byte offset of each message's arguments in that datagram is recorded, and
// each frame only rewrites those big-endian 4-byte arguments and sends the datagram on a
// connected socket. (liblo's lo_send_bundle allocates per message and per send, 6.7 us a
// bundle; re-serialising our messages every frame cost 2-5 us of the 8-10 us a frame takes in
// serve; a connected socket skips the route lookup of every sendto.)
#include "fingertrack/live/osc.h"

#include <lo/lo.h>
#include <arpa/inet.h>
#include <netdb.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "fingertrack/topology.h"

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

lo_message make(int floats, int ints) {
  lo_message m = lo_message_new();
  for (int i = 0; i < floats; ++i) lo_message_add_float(m, 0.f);
  for (int i = 0; i < ints; ++i) lo_message_add_int32(m, 0);
  return m;
}
}  // namespace

struct OscSender::Impl {
  int fd = -1;
  std::vector<char> wire;  // the serialised bundle; frames rewrite its arguments in place
  OscFrame frame = OscFrame::Motive;
  OscPoints points = OscPoints::Centres;
  // Offset in wire of the first argument of each message.
  size_t header = 0;
  struct HandArgs {
    size_t joints, body, confidence, flags;
    std::array<size_t, kJoints> joint;
  };
  std::vector<HandArgs> hands;

  int warm_fd = -1;  // a loopback socket of our own (the target's address family) that warm() sends to
  sockaddr_storage warm_to{};
  socklen_t warm_len = 0;
  ~Impl() {
    if (fd >= 0) ::close(fd);
    if (warm_fd >= 0) ::close(warm_fd);
  }
};

OscSender::OscSender(const std::string& target, const std::vector<std::string>& hands, OscFrame frame, OscPoints points)
    : impl_(std::make_unique<Impl>()) {
  impl_->points = points;
  const auto colon = target.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == target.size())
    throw std::invalid_argument("OSC target '" + target + "': expected HOST:PORT, e.g. 127.0.0.1:9000");
  const std::string host = target.substr(0, colon), port = target.substr(colon + 1);
  for (char c : port)
    if (c < '0' || c > '9') throw std::invalid_argument("OSC target '" + target + "': port '" + port + "' is not a number");
  auto& m = *impl_;
  m.frame = frame;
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

  // The bundle, built and serialised by liblo once. Paths must outlive the bundle.
  std::vector<std::string> paths{"/fingertrack/frame"};
  for (const auto& h : hands) {
    for (const char* s : {"joints", "body", "confidence", "flags"}) paths.push_back("/fingertrack/" + h + "/" + s);
    for (int j = 0; j < kJoints; ++j) paths.push_back("/fingertrack/" + h + "/joint/" + joint_name(j));
  }
  lo_bundle bundle = lo_bundle_new(LO_TT_IMMEDIATE);
  std::vector<std::string> types;  // what each message's type tag must read, to check the walk below
  auto add = [&](lo_message msg) {
    lo_bundle_add_message(bundle, paths[types.size()].c_str(), msg);
    types.push_back(std::string(",") + lo_message_get_types(msg));
  };
  lo_message header = lo_message_new();  // i frame, f timestamp, i hands
  lo_message_add_int32(header, 0);
  lo_message_add_float(header, 0.f);
  lo_message_add_int32(header, static_cast<int32_t>(hands.size()));
  add(header);
  for (size_t k = 0; k < hands.size(); ++k) {
    add(make(3 * kJoints, 0));  // joints
    add(make(7, 1));            // body: position, quaternion, valid
    add(make(kFingers, 0));     // confidence
    add(make(0, 1 + kFingers)); // flags: hand, then per finger
    for (int j = 0; j < kJoints; ++j) add(make(3, 0));
  }
  m.wire.resize(lo_bundle_length(bundle));
  size_t len = m.wire.size();
  const bool ok = lo_bundle_serialise(bundle, m.wire.data(), &len) != nullptr && len == m.wire.size();
  lo_bundle_free_recursive(bundle);  // frees the messages too
  if (!ok) throw std::runtime_error("OSC: liblo could not serialise the bundle");

  // Walk the datagram (OSC 1.0: "#bundle", time tag, then size-prefixed messages of padded
  // path, padded type tag, arguments) and record where each message's arguments start.
  std::vector<size_t> args;
  size_t at = 16;
  for (size_t i = 0; i < types.size(); ++i) {
    if (at + 4 > len) throw std::logic_error("OSC: bundle shorter than its messages");
    const size_t size = get_u32(m.wire, at), msg = at + 4;
    const char* path = m.wire.data() + msg;
    const size_t tt = msg + padded(std::strlen(path));
    if (path != paths[i] || m.wire.data() + tt != types[i]) throw std::logic_error("OSC: unexpected layout of liblo's bundle at message " + paths[i]);
    args.push_back(tt + padded(types[i].size()));
    at = msg + size;
  }
  if (at != len) throw std::logic_error("OSC: bundle longer than its messages");
  size_t i = 0;
  m.header = args[i++];
  for (size_t k = 0; k < hands.size(); ++k) {
    Impl::HandArgs ha;
    ha.joints = args[i++];
    ha.body = args[i++];
    ha.confidence = args[i++];
    ha.flags = args[i++];
    for (int j = 0; j < kJoints; ++j) ha.joint[j] = args[i++];
    m.hands.push_back(ha);
  }
}

OscSender::~OscSender() = default;

void OscSender::warm() noexcept {
  auto& m = *impl_;
  // The same datagram through the same socket to our own port: udp_sendmsg, the loopback
  // device and the receive path run as for a frame (an explicit address on a connected UDP
  // socket is allowed); then drained, so the socket never fills.
  if (::sendto(m.fd, m.wire.data(), m.wire.size(), 0, reinterpret_cast<const sockaddr*>(&m.warm_to), m.warm_len) > 0) bump(warmed_);
  char b[16];
  while (::recv(m.warm_fd, b, sizeof b, MSG_DONTWAIT) > 0) {
  }
}

bool OscSender::send(int32_t frame_number, double timestamp, const std::vector<HandState>& hands) {
  auto& m = *impl_;
  char* w = m.wire.data();
  const float sx = m.frame == OscFrame::Unity ? -1.f : 1.f;  // Unity: mirror x (left-handed, y up)
  put_i(w + m.header, frame_number);
  put_f(w + m.header + 4, static_cast<float>(timestamp));
  for (size_t k = 0; k < m.hands.size() && k < hands.size(); ++k) {
    const auto& hs = hands[k];
    const auto& ha = m.hands[k];
    const bool centres = m.points == OscPoints::Centres && hs.out.has_centres;
    for (int j = 0; j < kJoints; ++j) {
      const Eigen::Vector3f& p = centres ? hs.out.centres[j] : hs.out.joints[j];
      const float v[3] = {sx * p.x(), p.y(), p.z()};
      for (int c = 0; c < 3; ++c) {
        put_f(w + ha.joints + 4 * (3 * j + c), v[c]);
        put_f(w + ha.joint[j] + 4 * c, v[c]);
      }
    }
    const Pose& b = hs.world_T_body;
    const float v[7] = {sx * float(b.t.x()), float(b.t.y()), float(b.t.z()), float(b.q.x()), sx * float(b.q.y()), sx * float(b.q.z()), float(b.q.w())};
    for (int c = 0; c < 7; ++c) put_f(w + ha.body + 4 * c, v[c]);
    put_i(w + ha.body + 28, hs.body_valid ? 1 : 0);
    for (int c = 0; c < kFingers; ++c) put_f(w + ha.confidence + 4 * c, hs.out.confidence[c]);
    put_i(w + ha.flags, static_cast<int32_t>(hs.out.flags));
    for (int c = 0; c < kFingers; ++c) put_i(w + ha.flags + 4 * (1 + c), static_cast<int32_t>(hs.out.finger_flags[c]));
  }
  ssize_t n = ::send(m.fd, w, m.wire.size(), 0);
  // A connected socket reports an earlier datagram's ICMP "port unreachable" (no receiver yet)
  // on the next send, which then did not go out: send it again.
  if (n < 0 && errno == ECONNREFUSED) n = ::send(m.fd, w, m.wire.size(), 0);
  if (n != static_cast<ssize_t>(m.wire.size())) {
    bump(errors_);
    return false;
  }
  bump(sent_);
  return true;
}

}  // namespace ft::live
