// NatNet wire protocol (OptiTrack Motive): packets to and from structs, versions 2.0–4.x (4.2 and
// 4.3 as the SDK's published clients read them; a later 4.x by 4.1's byte counts).
// Little-endian, packed. Every packet is [uint16 message id][uint16 payload bytes][payload].
// Quaternions on the wire are x, y, z, w; positions metres. Decoding checks every count and
// length against the packet and throws NatNetError with the byte offset; it never reads past
// the buffer. Every string is decoded as untrusted bytes: invalid UTF-8 becomes U+FFFD and
// control characters '?', so no name from the network can break a JSON writer or a terminal.
#pragma once
#include <array>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace ft::live::natnet {

inline constexpr uint16_t kCommandPort = 1510;
inline constexpr uint16_t kDataPort = 1511;
inline constexpr const char* kMulticastGroup = "239.255.42.99";
inline constexpr size_t kMaxPacket = 65535 + 4;  ///< the size field is 16 bits

enum MessageId : uint16_t {
  kConnect = 0,
  kServerInfo = 1,
  kRequest = 2,
  kResponse = 3,
  kRequestModelDef = 4,
  kModelDef = 5,
  kRequestFrameOfData = 6,
  kFrameOfData = 7,
  kMessageString = 8,
  kDisconnect = 9,
  kKeepAlive = 10,
  kEchoRequest = 12,
  kEchoResponse = 13,
  kDiscovery = 14,
  kUnrecognizedRequest = 100,
};

/// A malformed packet: what() names the byte offset and what was wrong.
class NatNetError : public std::runtime_error {
 public:
  NatNetError(size_t byte, const std::string& what);
  size_t byte() const { return byte_; }

 private:
  size_t byte_;
};

/// NatNet bitstream version (major.minor); ordering compares major then minor.
struct Version {
  uint8_t major = 4, minor = 1, build = 0, revision = 0;
  bool at_least(int ma, int mi) const { return major > ma || (major == ma && minor >= mi); }
  std::string str() const;
  /// "3.0", "4.1", ...; throws std::invalid_argument for anything else or an unsupported version.
  static Version parse(const std::string& s);
  /// 2.0 to any 4.x: what 4.4 and later add is skipped by 4.1's byte counts.
  bool supported() const { return at_least(2, 0) && major <= 4; }
  /// Newer than the newest layout known here (4.3): trailing fields inside a byte-counted
  /// block or dataset are skipped rather than refused.
  bool beyond_known() const { return at_least(4, 4); }
};

struct MarkerSet {
  std::string name;
  std::vector<std::array<float, 3>> markers;
};

struct RigidBody {
  int32_t id = 0;
  std::array<float, 3> pos{};
  std::array<float, 4> q_xyzw{0, 0, 0, 1};
  float mean_error = 0;
  uint16_t params = 1;  ///< bit 0: tracking valid
  bool tracking_valid() const { return params & 1; }
  /// Before NatNet 3.0 the frame carried the body's markers.
  std::vector<std::array<float, 3>> legacy_markers;
  std::vector<int32_t> legacy_marker_ids;
  std::vector<float> legacy_marker_sizes;
};

struct Skeleton {
  int32_t id = 0;
  std::vector<RigidBody> bones;
};

/// A marker in the labelled-marker list. id = model id << 16 | marker id; model id 0 is
/// Motive's "unlabelled" (an ID that breaks at gaps).
struct LabeledMarker {
  int32_t id = 0;
  std::array<float, 3> pos{};
  float size = 0;
  uint16_t params = 0;  ///< bit 0 occluded, 1 point-cloud solved, 2 model solved, 4 unlabelled (Motive 2.x+)
  float residual = 0;   ///< metres
  int model_id() const { return static_cast<uint32_t>(id) >> 16; }
  int marker_id() const { return id & 0xffff; }
};

/// Force plates and devices: per channel, the samples of this mocap frame.
struct AnalogDevice {
  int32_t id = 0;
  std::vector<std::vector<float>> channels;
};

/// Assets (NatNet 4.1): carried so that a 4.1 stream decodes; fingertrack does not use them.
struct Asset {
  int32_t id = 0;
  struct Body {
    int32_t id;
    std::array<float, 3> pos;
    std::array<float, 4> q_xyzw;
    float mean_error;
    int16_t params;
  };
  struct Marker {
    int32_t id;
    std::array<float, 3> pos;
    float size;
    int16_t params;
    float residual;
  };
  std::vector<Body> bodies;
  std::vector<Marker> markers;
};

/// NAT_FRAMEOFDATA.
struct Frame {
  int32_t frame_number = 0;
  std::vector<MarkerSet> marker_sets;
  std::vector<std::array<float, 3>> other_markers;  ///< "unidentified" markers (legacy list)
  std::vector<RigidBody> rigid_bodies;
  std::vector<Skeleton> skeletons;
  std::vector<Asset> assets;
  std::vector<LabeledMarker> labeled_markers;
  std::vector<AnalogDevice> force_plates;
  std::vector<AnalogDevice> devices;
  uint32_t timecode = 0, timecode_sub = 0;
  double timestamp = 0;  ///< seconds since the server started
  uint64_t stamp_mid_exposure = 0, stamp_data_received = 0, stamp_transmit = 0;  ///< server's high-resolution clock
  uint32_t precision_secs = 0, precision_frac = 0;                             ///< 4.0+
  int16_t params = 0;  ///< bit 0 recording, bit 1 tracked models changed
};

/// NAT_SERVERINFO.
struct ServerInfo {
  std::string app_name = "fingertrack replay";
  std::array<uint8_t, 4> app_version{0, 1, 0, 0};
  Version natnet;
  uint64_t clock_frequency = 1000000000;  ///< ticks per second of the high-resolution stamps
  uint16_t data_port = kDataPort;
  bool multicast = true;
  std::array<uint8_t, 4> multicast_address{239, 255, 42, 99};
};

/// NAT_CONNECT / NAT_DISCOVERY: the client's name and versions.
struct Sender {
  std::string name;
  std::array<uint8_t, 4> app_version{};
  std::array<uint8_t, 4> natnet_version{};
};

struct RigidBodyMarkerDesc {
  std::array<float, 3> offset{};
  int32_t active_label = 0;
  std::string name;  ///< 4.0+
};
struct RigidBodyDesc {
  std::string name;
  int32_t id = 0, parent_id = -1;
  std::array<float, 3> offset{};
  std::array<float, 4> rotation_xyzw{0, 0, 0, 1};  ///< 4.2+: the rotation offset (x, y, z, w)
  std::vector<RigidBodyMarkerDesc> markers;  ///< 3.0+
};
struct MarkerSetDesc {
  std::string name;
  std::vector<std::string> marker_names;
};
struct SkeletonDesc {
  std::string name;
  int32_t id = 0;
  std::vector<RigidBodyDesc> bones;
};

/// NAT_MODELDEF: marker sets, rigid bodies and skeletons are kept; force plates, devices,
/// cameras and assets are decoded (so the rest of the packet is reached) and counted.
struct ModelDef {
  std::vector<MarkerSetDesc> marker_sets;
  std::vector<RigidBodyDesc> rigid_bodies;
  std::vector<SkeletonDesc> skeletons;
  int other_datasets = 0;
};

/// Message id and payload size of a packet; throws when it is shorter than its header says.
struct Header {
  uint16_t id;
  uint16_t size;
};
Header read_header(std::span<const uint8_t> packet);

/// Decoders: packet is the whole datagram, header included. Output containers are cleared
/// and refilled, so a caller that reuses them does not allocate once they are large enough.
void decode_frame(std::span<const uint8_t> packet, const Version& v, Frame& out);
void decode_model_def(std::span<const uint8_t> packet, const Version& v, ModelDef& out);
ServerInfo decode_server_info(std::span<const uint8_t> packet);
Sender decode_sender(std::span<const uint8_t> packet);
/// NAT_REQUEST / NAT_RESPONSE / NAT_MESSAGESTRING text (up to the first NUL).
std::string decode_string(std::span<const uint8_t> packet);

/// Encoders: append one whole datagram to out (which is cleared first). Throws NatNetError
/// when the payload would exceed 65,535 bytes.
void encode_frame(const Frame& f, const Version& v, std::vector<uint8_t>& out);
void encode_model_def(const ModelDef& m, const Version& v, std::vector<uint8_t>& out);
void encode_server_info(const ServerInfo& s, std::vector<uint8_t>& out);
void encode_sender(MessageId id, const Sender& s, std::vector<uint8_t>& out);
void encode_string(MessageId id, const std::string& s, std::vector<uint8_t>& out);
/// A packet with an empty payload (keep-alive, model-definition request, ...).
void encode_empty(MessageId id, std::vector<uint8_t>& out);
/// Echo request / response: 8-byte client stamp, and the server's stamp in the response.
void encode_echo(MessageId id, uint64_t client_stamp, uint64_t server_stamp, std::vector<uint8_t>& out);

}  // namespace ft::live::natnet
