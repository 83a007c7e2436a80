// NatNet packets to and from structs. The layouts follow the NatNet SDK's depacketisation
// samples (PacketClient, NatNetClient.py) version by version; the real Motive packets in
// shared/fixtures/natnet decode and re-encode byte for byte (tests/live/test_natnet.cpp).
#include "fingertrack/live/natnet.h"

#include <bit>
#include <cstring>
#include <sstream>

#include "fingertrack/core/utf8.h"

static_assert(std::endian::native == std::endian::little, "NatNet is little-endian; this code assumes a little-endian host");

namespace ft::live::natnet {

NatNetError::NatNetError(size_t byte, const std::string& what)
    : std::runtime_error("byte " + std::to_string(byte) + ": " + what), byte_(byte) {}

std::string Version::str() const { return std::to_string(major) + "." + std::to_string(minor); }

Version Version::parse(const std::string& s) {
  Version v;
  int ma = -1, mi = -1;
  char dot = 0;
  std::istringstream in(s);
  if (!(in >> ma >> dot >> mi) || dot != '.' || !in.eof() || ma < 0 || ma > 255 || mi < 0 || mi > 255)
    throw std::invalid_argument("NatNet version '" + s + "': expected MAJOR.MINOR, e.g. 3.0 or 4.1");
  v.major = static_cast<uint8_t>(ma);
  v.minor = static_cast<uint8_t>(mi);
  if (!v.supported()) throw std::invalid_argument("NatNet version " + s + " is not supported (2.0 to 4.x)");
  return v;
}

namespace {

// Text from the wire is untrusted: invalid UTF-8 becomes U+FFFD and control characters '?',
// so that names reach JSON writers, logs and terminals as harmless text. Valid names (all of
// Motive's) are left untouched, without a copy.
void clean_text(std::string& s) {
  make_valid_utf8(s);
  for (char& c : s)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '?';
}

// Bounds-checked little-endian reader over one packet.
class Reader {
 public:
  explicit Reader(std::span<const uint8_t> b, size_t pos = 0) : b_(b), pos_(pos) {}
  size_t pos() const { return pos_; }
  size_t left() const { return b_.size() - pos_; }
  void need(size_t n, const char* what) const {
    if (n > left()) throw NatNetError(pos_, std::string("packet ends inside ") + what + " (" + std::to_string(n) + " bytes needed, " + std::to_string(left()) + " left)");
  }
  template <class T>
  T get(const char* what) {
    need(sizeof(T), what);
    T v;
    std::memcpy(&v, b_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  std::array<float, 3> vec3(const char* what) {
    need(12, what);
    std::array<float, 3> v;
    std::memcpy(v.data(), b_.data() + pos_, 12);
    pos_ += 12;
    return v;
  }
  std::array<float, 4> quat(const char* what) {
    need(16, what);
    std::array<float, 4> v;
    std::memcpy(v.data(), b_.data() + pos_, 16);
    pos_ += 16;
    return v;
  }
  // A count followed by elements of at least min_bytes each: a count the packet cannot hold is an error.
  size_t count(const char* what, size_t min_bytes) {
    const size_t at = pos_;
    const int32_t n = get<int32_t>(what);
    if (n < 0) throw NatNetError(at, std::string(what) + " is negative (" + std::to_string(n) + ")");
    if (min_bytes && static_cast<size_t>(n) > left() / min_bytes)
      throw NatNetError(at, std::string(what) + " " + std::to_string(n) + " does not fit in the " + std::to_string(left()) + " bytes left");
    return static_cast<size_t>(n);
  }
  std::string cstring(const char* what, size_t max = 4096) {
    const auto* start = b_.data() + pos_;
    const size_t lim = std::min(left(), max);
    const void* nul = std::memchr(start, 0, lim);
    if (!nul) throw NatNetError(pos_, std::string(what) + ": no terminating NUL within " + std::to_string(lim) + " bytes");
    const size_t n = static_cast<const uint8_t*>(nul) - start;
    std::string s(reinterpret_cast<const char*>(start), n);
    pos_ += n + 1;
    clean_text(s);
    return s;
  }
  void cstring_into(std::string& s, const char* what) {
    const auto* start = b_.data() + pos_;
    const void* nul = std::memchr(start, 0, std::min<size_t>(left(), 4096));
    if (!nul) throw NatNetError(pos_, std::string(what) + ": no terminating NUL");
    const size_t n = static_cast<const uint8_t*>(nul) - start;
    s.assign(reinterpret_cast<const char*>(start), n);
    pos_ += n + 1;
    clean_text(s);
  }
  void skip(size_t n, const char* what) {
    need(n, what);
    pos_ += n;
  }

 private:
  std::span<const uint8_t> b_;
  size_t pos_;
};

class Writer {
 public:
  explicit Writer(std::vector<uint8_t>& o) : o_(o) {}
  template <class T>
  void put(T v) {
    const size_t n = o_.size();
    o_.resize(n + sizeof(T));
    std::memcpy(o_.data() + n, &v, sizeof(T));
  }
  void floats(const float* f, size_t k) {
    const size_t n = o_.size();
    o_.resize(n + 4 * k);
    std::memcpy(o_.data() + n, f, 4 * k);
  }
  void cstring(const std::string& s) {
    o_.insert(o_.end(), s.begin(), s.end());
    o_.push_back(0);
  }
  void fixed_string(const std::string& s, size_t n) {
    const size_t at = o_.size();
    o_.resize(at + n, 0);
    std::memcpy(o_.data() + at, s.data(), std::min(s.size(), n - 1));
  }
  void bytes(const uint8_t* p, size_t n) { o_.insert(o_.end(), p, p + n); }
  size_t size() const { return o_.size(); }
  // 4.1's byte counts are written after the block: reserve now, patch later.
  size_t reserve_i32() {
    put<int32_t>(0);
    return o_.size() - 4;
  }
  void patch_i32(size_t at, int32_t v) { std::memcpy(o_.data() + at, &v, 4); }

 private:
  std::vector<uint8_t>& o_;
};

void begin(std::vector<uint8_t>& out, MessageId id) {
  out.clear();
  Writer w(out);
  w.put<uint16_t>(id);
  w.put<uint16_t>(0);
}
void finish(std::vector<uint8_t>& out) {
  const size_t payload = out.size() - 4;
  if (payload > 65535) throw NatNetError(0, "payload of " + std::to_string(payload) + " bytes exceeds NatNet's 65,535-byte packet limit");
  const uint16_t s = static_cast<uint16_t>(payload);
  std::memcpy(out.data() + 2, &s, 2);
}

// 4.1 puts a byte count after each block's element count.
bool has_byte_counts(const Version& v) { return v.at_least(4, 1); }

// Reads the 4.1 byte count (if any) and returns the end it announces (or 0 when absent).
size_t block_end(Reader& r, const Version& v, const char* what) {
  if (!has_byte_counts(v)) return 0;
  const size_t at = r.pos();
  const int32_t n = r.get<int32_t>(what);
  if (n < 0 || static_cast<size_t>(n) > r.left()) throw NatNetError(at, std::string(what) + " " + std::to_string(n) + " does not fit in the " + std::to_string(r.left()) + " bytes left");
  return r.pos() + static_cast<size_t>(n);
}
void check_block_end(Reader& r, const Version& v, size_t end, const char* what) {
  // A later 4.x may append fields to a block's elements: its byte count says where it ends.
  if (end && v.beyond_known() && r.pos() < end) r.skip(end - r.pos(), what);
  if (end && r.pos() != end)
    throw NatNetError(r.pos(), std::string(what) + " ends at byte " + std::to_string(r.pos()) + " but its byte count says " + std::to_string(end));
}

// One block of a frame: its count, 4.1's byte count, the elements, the byte count checked.
template <class T, class Each>
void read_block(Reader& r, const Version& v, const char* count_what, size_t min_bytes, const char* block_what, std::vector<T>& out, Each&& each) {
  const size_t n = r.count(count_what, min_bytes);
  const size_t end = block_end(r, v, block_what);
  out.resize(n);
  for (auto& x : out) each(x);
  check_block_end(r, v, end, block_what);
}

void read_rigid_body(Reader& r, const Version& v, RigidBody& b) {
  b.id = r.get<int32_t>("rigid body id");
  b.pos = r.vec3("rigid body position");
  b.q_xyzw = r.quat("rigid body orientation");
  b.legacy_markers.clear();
  b.legacy_marker_ids.clear();
  b.legacy_marker_sizes.clear();
  if (!v.at_least(3, 0)) {
    const size_t n = r.count("rigid body marker count", v.at_least(2, 0) ? 20 : 12);
    for (size_t i = 0; i < n; ++i) b.legacy_markers.push_back(r.vec3("rigid body marker"));
    if (v.at_least(2, 0)) {
      for (size_t i = 0; i < n; ++i) b.legacy_marker_ids.push_back(r.get<int32_t>("rigid body marker id"));
      for (size_t i = 0; i < n; ++i) b.legacy_marker_sizes.push_back(r.get<float>("rigid body marker size"));
    }
  }
  b.mean_error = v.at_least(2, 0) ? r.get<float>("rigid body mean error") : 0.f;
  b.params = v.at_least(2, 6) ? r.get<uint16_t>("rigid body params") : 1;
}
void write_rigid_body(Writer& w, const Version& v, const RigidBody& b) {
  w.put(b.id);
  w.floats(b.pos.data(), 3);
  w.floats(b.q_xyzw.data(), 4);
  if (!v.at_least(3, 0)) {
    w.put<int32_t>(static_cast<int32_t>(b.legacy_markers.size()));
    for (const auto& m : b.legacy_markers) w.floats(m.data(), 3);
    if (v.at_least(2, 0)) {
      for (size_t i = 0; i < b.legacy_markers.size(); ++i) w.put<int32_t>(i < b.legacy_marker_ids.size() ? b.legacy_marker_ids[i] : 0);
      for (size_t i = 0; i < b.legacy_markers.size(); ++i) w.put<float>(i < b.legacy_marker_sizes.size() ? b.legacy_marker_sizes[i] : 0.f);
    }
  }
  if (v.at_least(2, 0)) w.put(b.mean_error);
  if (v.at_least(2, 6)) w.put(b.params);
}
size_t rigid_body_min_bytes(const Version& v) {
  return 32 + (v.at_least(3, 0) ? 0 : 4) + (v.at_least(2, 0) ? 4 : 0) + (v.at_least(2, 6) ? 2 : 0);
}

void read_devices(Reader& r, const Version& v, std::vector<AnalogDevice>& out, const char* what) {
  read_block(r, v, what, 8, what, out, [&](AnalogDevice& d) {
    d.id = r.get<int32_t>("device id");
    const size_t nc = r.count("channel count", 4);
    d.channels.resize(nc);
    for (auto& c : d.channels) {
      const size_t nf = r.count("channel sample count", 4);
      c.resize(nf);
      for (auto& x : c) x = r.get<float>("channel sample");
    }
  });
}
void write_devices(Writer& w, const Version& v, const std::vector<AnalogDevice>& in) {
  w.put<int32_t>(static_cast<int32_t>(in.size()));
  const size_t at = has_byte_counts(v) ? w.reserve_i32() : 0;
  const size_t start = w.size();
  for (const auto& d : in) {
    w.put(d.id);
    w.put<int32_t>(static_cast<int32_t>(d.channels.size()));
    for (const auto& c : d.channels) {
      w.put<int32_t>(static_cast<int32_t>(c.size()));
      w.floats(c.data(), c.size());
    }
  }
  if (at) w.patch_i32(at, static_cast<int32_t>(w.size() - start));
}

Reader payload_reader(std::span<const uint8_t> packet, MessageId expect, const char* name) {
  const Header h = read_header(packet);
  if (h.id != expect) throw NatNetError(0, std::string("message id ") + std::to_string(h.id) + " is not " + name + " (" + std::to_string(expect) + ")");
  return Reader(packet.first(4 + h.size), 4);
}

}  // namespace

Header read_header(std::span<const uint8_t> packet) {
  if (packet.size() < 4) throw NatNetError(0, "packet of " + std::to_string(packet.size()) + " bytes is shorter than the 4-byte header");
  Header h;
  std::memcpy(&h.id, packet.data(), 2);
  std::memcpy(&h.size, packet.data() + 2, 2);
  if (packet.size() < 4u + h.size)
    throw NatNetError(2, "header announces " + std::to_string(h.size) + " payload bytes but the packet has " + std::to_string(packet.size() - 4));
  return h;
}

void decode_frame(std::span<const uint8_t> packet, const Version& v, Frame& f) {
  Reader r = payload_reader(packet, kFrameOfData, "NAT_FRAMEOFDATA");
  f.frame_number = r.get<int32_t>("frame number");
  read_block(r, v, "marker set count", 5, "marker set data", f.marker_sets, [&](MarkerSet& ms) {
    r.cstring_into(ms.name, "marker set name");
    const size_t k = r.count("marker set marker count", 12);
    ms.markers.resize(k);
    for (auto& m : ms.markers) m = r.vec3("marker set marker");
  });
  read_block(r, v, "other marker count", 12, "other marker data", f.other_markers, [&](std::array<float, 3>& m) { m = r.vec3("other marker"); });
  read_block(r, v, "rigid body count", rigid_body_min_bytes(v), "rigid body data", f.rigid_bodies, [&](RigidBody& b) { read_rigid_body(r, v, b); });
  f.skeletons.clear();
  if (v.at_least(2, 1))
    read_block(r, v, "skeleton count", 8, "skeleton data", f.skeletons, [&](Skeleton& s) {
      s.id = r.get<int32_t>("skeleton id");
      const size_t nb = r.count("skeleton bone count", rigid_body_min_bytes(v));
      s.bones.resize(nb);
      for (auto& b : s.bones) read_rigid_body(r, v, b);
    });
  f.assets.clear();
  if (v.at_least(4, 1))
    read_block(r, v, "asset count", 12, "asset data", f.assets, [&](Asset& a) {
      a.id = r.get<int32_t>("asset id");
      const size_t nb = r.count("asset rigid body count", 38);
      a.bodies.resize(nb);
      for (auto& b : a.bodies) {
        b.id = r.get<int32_t>("asset rigid body id");
        b.pos = r.vec3("asset rigid body position");
        b.q_xyzw = r.quat("asset rigid body orientation");
        b.mean_error = r.get<float>("asset rigid body error");
        b.params = r.get<int16_t>("asset rigid body params");
      }
      const size_t nm = r.count("asset marker count", 26);
      a.markers.resize(nm);
      for (auto& m : a.markers) {
        m.id = r.get<int32_t>("asset marker id");
        m.pos = r.vec3("asset marker position");
        m.size = r.get<float>("asset marker size");
        m.params = r.get<int16_t>("asset marker params");
        m.residual = r.get<float>("asset marker residual");
      }
    });
  f.labeled_markers.clear();
  if (v.at_least(2, 3)) {
    const size_t per = 20 + (v.at_least(2, 6) ? 2 : 0) + (v.at_least(3, 0) ? 4 : 0);
    read_block(r, v, "labelled marker count", per, "labelled marker data", f.labeled_markers, [&](LabeledMarker& m) {
      m.id = r.get<int32_t>("labelled marker id");
      m.pos = r.vec3("labelled marker position");
      m.size = r.get<float>("labelled marker size");
      m.params = v.at_least(2, 6) ? r.get<uint16_t>("labelled marker params") : 0;
      m.residual = v.at_least(3, 0) ? r.get<float>("labelled marker residual") : 0.f;
    });
  }
  if (v.at_least(2, 9)) read_devices(r, v, f.force_plates, "force plate count");
  else f.force_plates.clear();
  if (v.at_least(2, 11)) read_devices(r, v, f.devices, "device count");
  else f.devices.clear();

  f.timecode = r.get<uint32_t>("timecode");
  f.timecode_sub = r.get<uint32_t>("timecode subframe");
  f.timestamp = v.at_least(2, 7) ? r.get<double>("timestamp") : r.get<float>("timestamp");
  if (v.at_least(3, 0)) {
    f.stamp_mid_exposure = r.get<uint64_t>("mid-exposure stamp");
    f.stamp_data_received = r.get<uint64_t>("data-received stamp");
    f.stamp_transmit = r.get<uint64_t>("transmit stamp");
  }
  if (v.at_least(4, 0)) {
    f.precision_secs = r.get<uint32_t>("precision timestamp seconds");
    f.precision_frac = r.get<uint32_t>("precision timestamp fraction");
  }
  f.params = r.get<int16_t>("frame params");
  // The end-of-data tag (4 bytes) follows in every Motive packet; older servers may omit it.
  if (r.left() >= 4) r.skip(4, "end of data");
}

void encode_frame(const Frame& f, const Version& v, std::vector<uint8_t>& out) {
  begin(out, kFrameOfData);
  Writer w(out);
  const bool bc = has_byte_counts(v);
  auto block = [&](int32_t n, auto&& body) {
    w.put<int32_t>(n);
    const size_t at = bc ? w.reserve_i32() : 0;
    const size_t start = w.size();
    body();
    if (at) w.patch_i32(at, static_cast<int32_t>(w.size() - start));
  };
  w.put(f.frame_number);
  block(static_cast<int32_t>(f.marker_sets.size()), [&] {
    for (const auto& ms : f.marker_sets) {
      w.cstring(ms.name);
      w.put<int32_t>(static_cast<int32_t>(ms.markers.size()));
      for (const auto& m : ms.markers) w.floats(m.data(), 3);
    }
  });
  block(static_cast<int32_t>(f.other_markers.size()), [&] {
    for (const auto& m : f.other_markers) w.floats(m.data(), 3);
  });
  block(static_cast<int32_t>(f.rigid_bodies.size()), [&] {
    for (const auto& b : f.rigid_bodies) write_rigid_body(w, v, b);
  });
  if (v.at_least(2, 1))
    block(static_cast<int32_t>(f.skeletons.size()), [&] {
      for (const auto& s : f.skeletons) {
        w.put(s.id);
        w.put<int32_t>(static_cast<int32_t>(s.bones.size()));
        for (const auto& b : s.bones) write_rigid_body(w, v, b);
      }
    });
  if (v.at_least(4, 1))
    block(static_cast<int32_t>(f.assets.size()), [&] {
      for (const auto& a : f.assets) {
        w.put(a.id);
        w.put<int32_t>(static_cast<int32_t>(a.bodies.size()));
        for (const auto& b : a.bodies) {
          w.put(b.id);
          w.floats(b.pos.data(), 3);
          w.floats(b.q_xyzw.data(), 4);
          w.put(b.mean_error);
          w.put(b.params);
        }
        w.put<int32_t>(static_cast<int32_t>(a.markers.size()));
        for (const auto& m : a.markers) {
          w.put(m.id);
          w.floats(m.pos.data(), 3);
          w.put(m.size);
          w.put(m.params);
          w.put(m.residual);
        }
      }
    });
  if (v.at_least(2, 3))
    block(static_cast<int32_t>(f.labeled_markers.size()), [&] {
      for (const auto& m : f.labeled_markers) {
        w.put(m.id);
        w.floats(m.pos.data(), 3);
        w.put(m.size);
        if (v.at_least(2, 6)) w.put(m.params);
        if (v.at_least(3, 0)) w.put(m.residual);
      }
    });
  if (v.at_least(2, 9)) write_devices(w, v, f.force_plates);
  if (v.at_least(2, 11)) write_devices(w, v, f.devices);
  w.put(f.timecode);
  w.put(f.timecode_sub);
  if (v.at_least(2, 7)) w.put(f.timestamp);
  else w.put(static_cast<float>(f.timestamp));
  if (v.at_least(3, 0)) {
    w.put(f.stamp_mid_exposure);
    w.put(f.stamp_data_received);
    w.put(f.stamp_transmit);
  }
  if (v.at_least(4, 0)) {
    w.put(f.precision_secs);
    w.put(f.precision_frac);
  }
  w.put(f.params);
  w.put<int32_t>(0);  // end of data
  finish(out);
}

namespace {
RigidBodyDesc read_rigid_body_desc(Reader& r, const Version& v) {
  RigidBodyDesc d;
  if (v.at_least(2, 0)) d.name = r.cstring("rigid body name");
  d.id = r.get<int32_t>("rigid body id");
  d.parent_id = r.get<int32_t>("rigid body parent id");
  d.offset = r.vec3("rigid body offset");
  if (v.at_least(4, 2)) d.rotation_xyzw = r.quat("rigid body rotation offset");
  if (v.at_least(3, 0)) {
    const size_t n = r.count("rigid body marker count", 16 + (v.at_least(4, 0) ? 1 : 0));
    d.markers.resize(n);
    for (auto& m : d.markers) m.offset = r.vec3("rigid body marker offset");
    for (auto& m : d.markers) m.active_label = r.get<int32_t>("rigid body marker label");
    if (v.at_least(4, 0))
      for (auto& m : d.markers) m.name = r.cstring("rigid body marker name");
  }
  return d;
}
void write_rigid_body_desc(Writer& w, const Version& v, const RigidBodyDesc& d) {
  if (v.at_least(2, 0)) w.cstring(d.name);
  w.put(d.id);
  w.put(d.parent_id);
  w.floats(d.offset.data(), 3);
  if (v.at_least(4, 2)) w.floats(d.rotation_xyzw.data(), 4);
  if (v.at_least(3, 0)) {
    w.put<int32_t>(static_cast<int32_t>(d.markers.size()));
    for (const auto& m : d.markers) w.floats(m.offset.data(), 3);
    for (const auto& m : d.markers) w.put(m.active_label);
    if (v.at_least(4, 0))
      for (const auto& m : d.markers) w.cstring(m.name);
  }
}
void skip_channel_names(Reader& r) {
  const size_t n = r.count("channel count", 1);
  for (size_t i = 0; i < n; ++i) r.cstring("channel name");
}
}  // namespace

void decode_model_def(std::span<const uint8_t> packet, const Version& v, ModelDef& m) {
  Reader r = payload_reader(packet, kModelDef, "NAT_MODELDEF");
  m = {};
  const size_t n = r.count("dataset count", 4);
  for (size_t i = 0; i < n; ++i) {
    const size_t type_at = r.pos();
    const int32_t type = r.get<int32_t>("dataset type");
    size_t end = 0;
    if (v.at_least(4, 1)) {
      const int32_t bytes = r.get<int32_t>("dataset byte count");
      if (bytes < 0 || static_cast<size_t>(bytes) > r.left()) throw NatNetError(type_at + 4, "dataset byte count " + std::to_string(bytes) + " does not fit in the packet");
      end = r.pos() + static_cast<size_t>(bytes);
    }
    switch (type) {
      case 0: {
        MarkerSetDesc d;
        d.name = r.cstring("marker set name");
        const size_t k = r.count("marker set marker count", 1);
        for (size_t j = 0; j < k; ++j) d.marker_names.push_back(r.cstring("marker name"));
        m.marker_sets.push_back(std::move(d));
        break;
      }
      case 1: m.rigid_bodies.push_back(read_rigid_body_desc(r, v)); break;
      case 2: {
        SkeletonDesc d;
        d.name = r.cstring("skeleton name");
        d.id = r.get<int32_t>("skeleton id");
        const size_t k = r.count("skeleton bone count", 24);
        for (size_t j = 0; j < k; ++j) d.bones.push_back(read_rigid_body_desc(r, v));
        m.skeletons.push_back(std::move(d));
        break;
      }
      case 3:  // force plate
        r.get<int32_t>("force plate id");
        r.cstring("force plate serial");
        r.skip(8 + 12 + 12 * 12 * 4 + 12 * 4 + 8, "force plate geometry");
        skip_channel_names(r);
        ++m.other_datasets;
        break;
      case 4:  // device
        r.get<int32_t>("device id");
        r.cstring("device name");
        r.cstring("device serial");
        r.skip(8, "device types");
        skip_channel_names(r);
        ++m.other_datasets;
        break;
      case 5:  // camera
        r.cstring("camera name");
        r.skip(28, "camera pose");
        ++m.other_datasets;
        break;
      default:
        if (!end) throw NatNetError(type_at, "unknown dataset type " + std::to_string(type));
        r.skip(end - r.pos(), "dataset");  // 4.1 says how long it is (assets and anything newer)
        ++m.other_datasets;
        break;
    }
    if (end && v.beyond_known() && r.pos() < end) r.skip(end - r.pos(), "dataset");  // fields of a later 4.x
    if (end && r.pos() != end) throw NatNetError(r.pos(), "dataset " + std::to_string(i) + " ends at byte " + std::to_string(r.pos()) + " but its byte count says " + std::to_string(end));
  }
}

void encode_model_def(const ModelDef& m, const Version& v, std::vector<uint8_t>& out) {
  begin(out, kModelDef);
  Writer w(out);
  w.put<int32_t>(static_cast<int32_t>(m.rigid_bodies.size() + m.marker_sets.size() + m.skeletons.size()));
  auto dataset = [&](int32_t type, auto&& body) {
    w.put(type);
    const size_t at = v.at_least(4, 1) ? w.reserve_i32() : 0;
    const size_t start = w.size();
    body();
    if (at) w.patch_i32(at, static_cast<int32_t>(w.size() - start));
  };
  // Motive sends the rigid bodies before the marker sets (as in the fixture).
  for (const auto& d : m.rigid_bodies) dataset(1, [&] { write_rigid_body_desc(w, v, d); });
  for (const auto& d : m.marker_sets)
    dataset(0, [&] {
      w.cstring(d.name);
      w.put<int32_t>(static_cast<int32_t>(d.marker_names.size()));
      for (const auto& s : d.marker_names) w.cstring(s);
    });
  for (const auto& d : m.skeletons)
    dataset(2, [&] {
      w.cstring(d.name);
      w.put(d.id);
      w.put<int32_t>(static_cast<int32_t>(d.bones.size()));
      for (const auto& b : d.bones) write_rigid_body_desc(w, v, b);
    });
  finish(out);
}

ServerInfo decode_server_info(std::span<const uint8_t> packet) {
  Reader r = payload_reader(packet, kServerInfo, "NAT_SERVERINFO");
  ServerInfo s;
  r.need(256, "server name");
  {
    // The name field is 256 bytes; Motive leaves old memory after the NUL.
    const auto* p = packet.data() + r.pos();
    const void* nul = std::memchr(p, 0, 256);
    s.app_name.assign(reinterpret_cast<const char*>(p), nul ? static_cast<const uint8_t*>(nul) - p : 256);
    clean_text(s.app_name);
    r.skip(256, "server name");
  }
  for (auto& b : s.app_version) b = r.get<uint8_t>("server version");
  std::array<uint8_t, 4> nv;
  for (auto& b : nv) b = r.get<uint8_t>("NatNet version");
  s.natnet = {nv[0], nv[1], nv[2], nv[3]};
  if (r.left() >= 15) {  // connection info, NatNet 3.0+
    s.clock_frequency = r.get<uint64_t>("clock frequency");
    s.data_port = r.get<uint16_t>("data port");
    s.multicast = r.get<uint8_t>("multicast flag") != 0;
    for (auto& b : s.multicast_address) b = r.get<uint8_t>("multicast address");
  }
  return s;
}

void encode_server_info(const ServerInfo& s, std::vector<uint8_t>& out) {
  begin(out, kServerInfo);
  Writer w(out);
  w.fixed_string(s.app_name, 256);
  w.bytes(s.app_version.data(), 4);
  const uint8_t nv[4] = {s.natnet.major, s.natnet.minor, s.natnet.build, s.natnet.revision};
  w.bytes(nv, 4);
  w.put(s.clock_frequency);
  w.put(s.data_port);
  w.put<uint8_t>(s.multicast ? 1 : 0);
  w.bytes(s.multicast_address.data(), 4);
  finish(out);
}

Sender decode_sender(std::span<const uint8_t> packet) {
  const Header h = read_header(packet);
  if (h.id != kConnect && h.id != kDiscovery) throw NatNetError(0, "message id " + std::to_string(h.id) + " is not NAT_CONNECT or NAT_DISCOVERY");
  Reader r(packet.first(4 + h.size), 4);
  Sender s;
  // Clients differ (the SDK sends 264 bytes, NatNetClient.py 271); take what is there.
  const size_t name_len = std::min<size_t>(r.left(), 256);
  const auto* p = packet.data() + 4;
  const void* nul = std::memchr(p, 0, name_len);
  s.name.assign(reinterpret_cast<const char*>(p), nul ? static_cast<const uint8_t*>(nul) - p : name_len);
  clean_text(s.name);
  r.skip(name_len, "sender name");
  if (r.left() >= 8) {
    for (auto& b : s.app_version) b = r.get<uint8_t>("app version");
    for (auto& b : s.natnet_version) b = r.get<uint8_t>("NatNet version");
  }
  return s;
}

void encode_sender(MessageId id, const Sender& s, std::vector<uint8_t>& out) {
  begin(out, id);
  Writer w(out);
  w.fixed_string(s.name, 256);
  w.bytes(s.app_version.data(), 4);
  w.bytes(s.natnet_version.data(), 4);
  finish(out);
}

std::string decode_string(std::span<const uint8_t> packet) {
  const Header h = read_header(packet);
  const auto* p = packet.data() + 4;
  const void* nul = std::memchr(p, 0, h.size);
  std::string s(reinterpret_cast<const char*>(p), nul ? static_cast<const uint8_t*>(nul) - p : h.size);
  clean_text(s);
  return s;
}

void encode_string(MessageId id, const std::string& s, std::vector<uint8_t>& out) {
  begin(out, id);
  Writer w(out);
  w.cstring(s);
  finish(out);
}

void encode_empty(MessageId id, std::vector<uint8_t>& out) {
  begin(out, id);
  finish(out);
}

void encode_echo(MessageId id, uint64_t client_stamp, uint64_t server_stamp, std::vector<uint8_t>& out) {
  begin(out, id);
  Writer w(out);
  w.put(client_stamp);
  if (id == kEchoResponse) w.put(server_stamp);
  finish(out);
}

}  // namespace ft::live::natnet
