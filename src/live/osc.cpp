// OSC bundles with liblo. The messages of a bundle are created once; each frame rewrites their
// float/int arguments in place (lo_message_get_argv points into the message's own storage),
// and liblo serialises the bundle into a buffer allocated once; one sendto sends it. (liblo's
// own lo_send_bundle allocates per message and per send: 6.7 us a bundle against 2-3 us.)
#include "fingertrack/live/osc.h"

#include <lo/lo.h>
#include <netdb.h>
#include <sys/socket.h>
#include <unistd.h>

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
// liblo's argument pointers are only 4-byte aligned (OSC's own alignment) while lo_arg has
// 8-byte members: write through memcpy rather than through the union.
inline void put_f(lo_arg* a, float v) noexcept { std::memcpy(static_cast<void*>(a), &v, sizeof v); }
inline void put_i(lo_arg* a, int32_t v) noexcept { std::memcpy(static_cast<void*>(a), &v, sizeof v); }

lo_message make(int floats, int ints) {
  lo_message m = lo_message_new();
  for (int i = 0; i < floats; ++i) lo_message_add_float(m, 0.f);
  for (int i = 0; i < ints; ++i) lo_message_add_int32(m, 0);
  return m;
}
}  // namespace

struct OscSender::Impl {
  int fd = -1;
  sockaddr_storage to{};
  socklen_t to_len = 0;
  std::vector<char> wire;
  lo_bundle bundle = nullptr;
  OscFrame frame = OscFrame::Motive;
  std::vector<std::string> paths;  // lo_bundle_add_message keeps the path pointer
  struct HandMsgs {
    lo_message joints, body, confidence, flags;
    std::array<lo_message, kJoints> joint;
  };
  lo_message header = nullptr;
  std::vector<HandMsgs> hands;

  ~Impl() {
    if (bundle) lo_bundle_free_recursive(bundle);  // frees the messages too
    if (fd >= 0) ::close(fd);
  }
};

OscSender::OscSender(const std::string& target, const std::vector<std::string>& hands, OscFrame frame) : impl_(std::make_unique<Impl>()) {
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
  std::memcpy(&m.to, res->ai_addr, res->ai_addrlen);
  m.to_len = static_cast<socklen_t>(res->ai_addrlen);
  m.fd = ::socket(res->ai_family, SOCK_DGRAM, 0);
  freeaddrinfo(res);
  if (m.fd < 0) throw std::runtime_error("OSC: cannot open a UDP socket");
  m.bundle = lo_bundle_new(LO_TT_IMMEDIATE);
  // Paths must outlive the bundle: build them all first (no reallocation afterwards).
  m.paths.push_back("/fingertrack/frame");
  for (const auto& h : hands) {
    for (const char* s : {"joints", "body", "confidence", "flags"}) m.paths.push_back("/fingertrack/" + h + "/" + s);
    for (int j = 0; j < kJoints; ++j) m.paths.push_back("/fingertrack/" + h + "/joint/" + joint_name(j));
  }
  size_t p = 0;
  m.header = lo_message_new();  // i frame, f timestamp, i hands
  lo_message_add_int32(m.header, 0);
  lo_message_add_float(m.header, 0.f);
  lo_message_add_int32(m.header, static_cast<int32_t>(hands.size()));
  lo_bundle_add_message(m.bundle, m.paths[p++].c_str(), m.header);
  for (size_t k = 0; k < hands.size(); ++k) {
    Impl::HandMsgs hm;
    hm.joints = make(3 * kJoints, 0);
    hm.body = make(7, 1);
    hm.confidence = make(kFingers, 0);
    hm.flags = make(0, 1 + kFingers);
    lo_bundle_add_message(m.bundle, m.paths[p++].c_str(), hm.joints);
    lo_bundle_add_message(m.bundle, m.paths[p++].c_str(), hm.body);
    lo_bundle_add_message(m.bundle, m.paths[p++].c_str(), hm.confidence);
    lo_bundle_add_message(m.bundle, m.paths[p++].c_str(), hm.flags);
    for (int j = 0; j < kJoints; ++j) {
      hm.joint[j] = make(3, 0);
      lo_bundle_add_message(m.bundle, m.paths[p++].c_str(), hm.joint[j]);
    }
    m.hands.push_back(hm);
  }
  m.wire.resize(lo_bundle_length(m.bundle));
}

OscSender::~OscSender() = default;

bool OscSender::send(int32_t frame_number, double timestamp, const std::vector<HandState>& hands) {
  auto& m = *impl_;
  const float sx = m.frame == OscFrame::Unity ? -1.f : 1.f;  // Unity: mirror x (left-handed, y up)
  lo_arg** h = lo_message_get_argv(m.header);
  put_i(h[0], frame_number);
  put_f(h[1], static_cast<float>(timestamp));
  for (size_t k = 0; k < m.hands.size() && k < hands.size(); ++k) {
    const auto& hs = hands[k];
    const auto& hm = m.hands[k];
    lo_arg** a = lo_message_get_argv(hm.joints);
    for (int j = 0; j < kJoints; ++j) {
      const Eigen::Vector3f& p = hs.out.joints[j];
      put_f(a[3 * j], sx * p.x());
      put_f(a[3 * j + 1], p.y());
      put_f(a[3 * j + 2], p.z());
      lo_arg** b = lo_message_get_argv(hm.joint[j]);
      put_f(b[0], sx * p.x());
      put_f(b[1], p.y());
      put_f(b[2], p.z());
    }
    lo_arg** b = lo_message_get_argv(hm.body);
    const Pose& w = hs.world_T_body;
    const float v[7] = {sx * float(w.t.x()), float(w.t.y()), float(w.t.z()), float(w.q.x()), sx * float(w.q.y()), sx * float(w.q.z()), float(w.q.w())};
    for (int i = 0; i < 7; ++i) put_f(b[i], v[i]);
    put_i(b[7], hs.body_valid ? 1 : 0);
    lo_arg** c = lo_message_get_argv(hm.confidence);
    for (int i = 0; i < kFingers; ++i) put_f(c[i], hs.out.confidence[i]);
    lo_arg** f = lo_message_get_argv(hm.flags);
    put_i(f[0], static_cast<int32_t>(hs.out.flags));
    for (int i = 0; i < kFingers; ++i) put_i(f[1 + i], static_cast<int32_t>(hs.out.finger_flags[i]));
  }
  size_t len = m.wire.size();
  if (!lo_bundle_serialise(m.bundle, m.wire.data(), &len) ||
      ::sendto(m.fd, m.wire.data(), len, 0, reinterpret_cast<const sockaddr*>(&m.to), m.to_len) != static_cast<ssize_t>(len)) {
    ++errors_;
    return false;
  }
  ++sent_;
  return true;
}

}  // namespace ft::live
