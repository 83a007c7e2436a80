// NatNet wire format: the real Motive packets decode to what SPEC §5 says and re-encode
// byte for byte; every version round-trips; damaged packets give errors, never crashes.
#include <gtest/gtest.h>

#include <random>

#include "fingertrack/live/natnet.h"
#include "test_util.h"

namespace ft::live::natnet {
namespace {

std::vector<uint8_t> packet(const std::string& name) {
  const auto b = test::read_bytes(test::fixture("natnet/" + name));
  return {b.begin(), b.end()};
}
const Version v30{3, 0, 0, 0};

TEST(NatNet, MotiveFrameDecodesAsSpecSays) {
  FT_REQUIRE_FIXTURE("natnet/mocapframe_packet_v3.bin");
  const auto p = packet("mocapframe_packet_v3.bin");
  Frame f;
  decode_frame(p, v30, f);
  EXPECT_EQ(f.frame_number, 162734);
  EXPECT_EQ(f.marker_sets.size(), 0u);
  EXPECT_EQ(f.other_markers.size(), 5u);
  ASSERT_EQ(f.rigid_bodies.size(), 1u);
  const auto& b = f.rigid_bodies[0];
  EXPECT_EQ(b.id, 2);
  EXPECT_NEAR(b.q_xyzw[0], -0.0546, 1e-4);
  EXPECT_NEAR(b.q_xyzw[1], 0.5099, 1e-4);
  EXPECT_NEAR(b.q_xyzw[2], 0.0437, 1e-4);
  EXPECT_NEAR(b.q_xyzw[3], -0.8574, 1e-4);
  EXPECT_TRUE(b.tracking_valid());
  EXPECT_EQ(f.labeled_markers.size(), 6u);
  EXPECT_EQ(f.labeled_markers[0].model_id(), 2);
  EXPECT_EQ(f.labeled_markers[0].marker_id(), 1);
  EXPECT_EQ(f.labeled_markers[5].model_id(), 0);  // an unlabelled marker
  EXPECT_GT(f.timestamp, 1000.0);
  std::vector<uint8_t> again;
  encode_frame(f, v30, again);
  EXPECT_EQ(again, p);  // byte for byte
}

TEST(NatNet, OccludedFrameWithMarkerSetsRoundTrips) {
  FT_REQUIRE_FIXTURE("natnet/mocapframe_packet_occluded_v3.bin");
  const auto p = packet("mocapframe_packet_occluded_v3.bin");
  Frame f;
  decode_frame(p, v30, f);
  ASSERT_EQ(f.marker_sets.size(), 2u);
  EXPECT_EQ(f.marker_sets[0].name, "FakeTree");
  EXPECT_EQ(f.marker_sets[1].name, "all");
  EXPECT_EQ(f.marker_sets[0].markers.size(), 5u);
  ASSERT_EQ(f.rigid_bodies.size(), 1u);
  EXPECT_EQ(f.rigid_bodies[0].id, 7);
  std::vector<uint8_t> again;
  encode_frame(f, v30, again);
  EXPECT_EQ(again, p);
}

TEST(NatNet, ModelDefServerInfoAndCommands) {
  FT_REQUIRE_FIXTURE("natnet/modeldef_packet_v3.bin");
  ModelDef m;
  const auto p = packet("modeldef_packet_v3.bin");
  decode_model_def(p, v30, m);
  ASSERT_EQ(m.rigid_bodies.size(), 1u);
  EXPECT_EQ(m.rigid_bodies[0].name, "RaceQuad");
  EXPECT_EQ(m.rigid_bodies[0].id, 2);
  EXPECT_EQ(m.rigid_bodies[0].parent_id, -1);
  EXPECT_EQ(m.rigid_bodies[0].markers.size(), 5u);
  ASSERT_EQ(m.marker_sets.size(), 2u);
  EXPECT_EQ(m.marker_sets[0].name, "RaceQuad");
  EXPECT_EQ(m.marker_sets[0].marker_names[4], "Marker5");
  EXPECT_EQ(m.marker_sets[1].marker_names[0], "RaceQuad_1");
  std::vector<uint8_t> again;
  encode_model_def(m, v30, again);
  EXPECT_EQ(again, p);

  const ServerInfo s = decode_server_info(packet("serverinfo_packet_v3.bin"));
  EXPECT_EQ(s.app_name, "Motive");
  EXPECT_EQ(s.app_version[0], 2);
  EXPECT_EQ(s.app_version[1], 1);
  EXPECT_EQ(s.natnet.major, 3);
  EXPECT_EQ(s.natnet.minor, 0);
  EXPECT_EQ(s.data_port, 1511);
  EXPECT_TRUE(s.multicast);
  EXPECT_EQ(s.multicast_address, (std::array<uint8_t, 4>{239, 255, 42, 99}));

  const Sender c = decode_sender(packet("connect_packet_v3.bin"));
  EXPECT_EQ(c.name, "NatNetLib");
  EXPECT_EQ(c.natnet_version[0], 3);
  std::vector<uint8_t> out;
  encode_sender(kConnect, c, out);
  EXPECT_EQ(out, packet("connect_packet_v3.bin"));
  EXPECT_EQ(decode_sender(packet("discovery_packet_v3.bin")).name, "NatNetLib");
  encode_empty(kRequestModelDef, out);
  EXPECT_EQ(out, packet("requestmodeldef_packet_v3.bin"));
  const auto echo = packet("echoresponse_packet_v3.bin");
  EXPECT_EQ(read_header(echo).id, kEchoResponse);
  EXPECT_EQ(read_header(packet("echorequest_packet_v3.bin")).size, 8);
}

Frame sample_frame() {
  Frame f;
  f.frame_number = 42;
  f.marker_sets = {{"all", {{0.1f, 0.2f, 0.3f}, {0, 0, 0}}}};
  f.other_markers = {{1, 2, 3}, {4, 5, 6}};
  RigidBody b;
  b.id = 3;
  b.pos = {0.5f, 1.5f, -0.25f};
  b.q_xyzw = {0, 0.6f, 0, 0.8f};
  b.mean_error = 0.0002f;
  b.params = 0;  // not tracked
  b.legacy_markers = {{1, 1, 1}};
  b.legacy_marker_ids = {7};
  b.legacy_marker_sizes = {0.01f};
  f.rigid_bodies = {b};
  f.skeletons = {{9, {b}}};
  Asset a;
  a.id = 5;
  a.bodies = {{1, {0, 0, 0}, {0, 0, 0, 1}, 0.f, 1}};
  a.markers = {{2, {1, 2, 3}, 0.01f, 0, 0.f}};
  f.assets = {a};
  f.labeled_markers = {{50001, {0.1f, 0.2f, 0.3f}, 0.004f, 0x10, 0.0001f}};
  f.force_plates = {{1, {{1.f, 2.f}, {3.f}}}};
  f.devices = {{2, {{4.f}}}};
  f.timecode = 7;
  f.timestamp = 12.5;
  f.stamp_transmit = 123456789;
  f.precision_secs = 3;
  f.params = 1;
  return f;
}

class NatNetVersions : public ::testing::TestWithParam<const char*> {};

TEST_P(NatNetVersions, FrameAndModelDefRoundTrip) {
  const Version v = Version::parse(GetParam());
  Frame f = sample_frame();
  if (v.at_least(3, 0)) {  // 3.0 moved the body's markers into the description
    for (auto* b : {&f.rigid_bodies[0], &f.skeletons[0].bones[0]}) {
      b->legacy_markers.clear();
      b->legacy_marker_ids.clear();
      b->legacy_marker_sizes.clear();
    }
  }
  std::vector<uint8_t> p, p2;
  encode_frame(f, v, p);
  Frame g;
  decode_frame(p, v, g);
  encode_frame(g, v, p2);
  EXPECT_EQ(p, p2);
  EXPECT_EQ(g.frame_number, 42);
  EXPECT_EQ(g.rigid_bodies.at(0).id, 3);
  EXPECT_FLOAT_EQ(g.rigid_bodies[0].q_xyzw[1], 0.6f);
  EXPECT_EQ(g.other_markers.size(), 2u);
  EXPECT_EQ(g.labeled_markers.size(), v.at_least(2, 3) ? 1u : 0u);
  EXPECT_EQ(g.assets.size(), v.at_least(4, 1) ? 1u : 0u);
  EXPECT_DOUBLE_EQ(g.timestamp, 12.5);
  if (v.at_least(2, 6)) {
    EXPECT_FALSE(g.rigid_bodies[0].tracking_valid());
  }

  ModelDef m;
  m.rigid_bodies = {{"Hand", 1, -1, {0, 0, 0}, {0, 0.6f, 0, 0.8f}, {{{0.01f, 0, 0}, 0, "Hand1"}, {{0, 0.01f, 0}, 0, "Hand2"}}}};
  m.marker_sets = {{"all", {"a", "b"}}};
  m.skeletons = {{"Skel", 4, {m.rigid_bodies[0]}}};
  encode_model_def(m, v, p);
  ModelDef n;
  decode_model_def(p, v, n);
  ASSERT_EQ(n.rigid_bodies.size(), 1u);
  EXPECT_EQ(n.rigid_bodies[0].name, "Hand");
  EXPECT_EQ(n.rigid_bodies[0].markers.size(), v.at_least(3, 0) ? 2u : 0u);
  if (v.at_least(4, 0)) {
    EXPECT_EQ(n.rigid_bodies[0].markers[1].name, "Hand2");
  }
  // 4.2 added the rotation offset; before, it reads as the identity.
  EXPECT_FLOAT_EQ(n.rigid_bodies[0].rotation_xyzw[1], v.at_least(4, 2) ? 0.6f : 0.f);
  EXPECT_FLOAT_EQ(n.rigid_bodies[0].rotation_xyzw[3], v.at_least(4, 2) ? 0.8f : 1.f);
  EXPECT_FLOAT_EQ(n.skeletons.at(0).bones.at(0).rotation_xyzw[1], v.at_least(4, 2) ? 0.6f : 0.f);
  std::vector<uint8_t> p3;
  encode_model_def(n, v, p3);
  EXPECT_EQ(p, p3);
  EXPECT_EQ(n.marker_sets.at(0).marker_names.at(1), "b");
  EXPECT_EQ(n.skeletons.at(0).bones.size(), 1u);
}

INSTANTIATE_TEST_SUITE_P(All, NatNetVersions, ::testing::Values("2.0", "2.6", "2.9", "2.11", "3.0", "3.1", "4.0", "4.1", "4.2", "4.3", "4.7"));

TEST(NatNet, VersionsSupportedAreTwoToAnyFour) {
  EXPECT_NO_THROW(Version::parse("4.3"));
  EXPECT_NO_THROW(Version::parse("4.9"));
  EXPECT_THROW(Version::parse("5.0"), std::invalid_argument);
  EXPECT_THROW(Version::parse("1.9"), std::invalid_argument);
  EXPECT_FALSE(Version::parse("4.3").beyond_known());
  EXPECT_TRUE(Version::parse("4.4").beyond_known());
}

// A later 4.x may append fields to what a block or dataset holds; its byte counts say where
// each ends, so this decoder skips what it does not know. 4.3 and before stay strict.
TEST(NatNet, LaterFourXFieldsAreSkippedByTheirByteCounts) {
  const Version v43 = Version::parse("4.3"), v45 = Version::parse("4.5");
  ModelDef m;
  m.rigid_bodies = {{"Hand", 1, -1, {0.1f, 0, 0}, {0, 0, 0, 1}, {{{0.01f, 0, 0}, 0, "Hand1"}}}};
  m.marker_sets = {{"all", {"a", "b"}}};
  std::vector<uint8_t> p;
  encode_model_def(m, v43, p);
  // Insert 6 unknown bytes at the end of the first dataset (the rigid body) and grow its byte
  // count and the packet's size to match, as a 4.5 server that added a field would.
  const size_t count_at = 4 + 4 + 4;  // header, dataset count, type
  int32_t bytes;
  std::memcpy(&bytes, p.data() + count_at, 4);
  const size_t end = count_at + 4 + static_cast<size_t>(bytes);
  p.insert(p.begin() + static_cast<long>(end), {1, 2, 3, 4, 5, 6});
  bytes += 6;
  std::memcpy(p.data() + count_at, &bytes, 4);
  const uint16_t size = static_cast<uint16_t>(p.size() - 4);
  std::memcpy(p.data() + 2, &size, 2);
  ModelDef n;
  decode_model_def(p, v45, n);
  ASSERT_EQ(n.rigid_bodies.size(), 1u);
  EXPECT_EQ(n.rigid_bodies[0].markers.at(0).name, "Hand1");
  EXPECT_EQ(n.marker_sets.at(0).marker_names.at(1), "b");
  try {
    decode_model_def(p, v43, n);
    FAIL() << "4.3 took a dataset longer than its layout";
  } catch (const NatNetError& e) {
    EXPECT_NE(std::string(e.what()).find("byte count"), std::string::npos) << e.what();
  }
  // The same in a frame's block: two unknown bytes after the marker sets.
  Frame f = sample_frame();
  encode_frame(f, v43, p);
  // Frame number (4), marker set count (4), marker set byte count (4), then the sets.
  std::memcpy(&bytes, p.data() + 4 + 8, 4);
  p.insert(p.begin() + static_cast<long>(4 + 12 + bytes), {9, 9});
  bytes += 2;
  std::memcpy(p.data() + 4 + 8, &bytes, 4);
  const uint16_t fsize = static_cast<uint16_t>(p.size() - 4);
  std::memcpy(p.data() + 2, &fsize, 2);
  Frame g;
  decode_frame(p, v45, g);
  EXPECT_EQ(g.frame_number, 42);
  EXPECT_EQ(g.rigid_bodies.at(0).id, 3);
  EXPECT_THROW(decode_frame(p, v43, g), NatNetError);
}

TEST(NatNet, ByteCountsOf41AreChecked) {
  const Version v41 = Version::parse("4.1");
  std::vector<uint8_t> p;
  encode_frame(sample_frame(), v41, p);
  Frame f;
  decode_frame(p, v41, f);
  // The marker-set byte count sits after the frame number (4) and the set count (4).
  auto bad = p;
  bad[4 + 8] ^= 0x01;
  try {
    decode_frame(bad, v41, f);
    FAIL() << "a wrong byte count was accepted";
  } catch (const NatNetError& e) {
    EXPECT_NE(std::string(e.what()).find("byte"), std::string::npos) << e.what();
  }
}

TEST(NatNet, DamagedPacketsGiveErrorsWithOffsets) {
  FT_REQUIRE_FIXTURE("natnet/mocapframe_packet_v3.bin");
  const auto p = packet("mocapframe_packet_v3.bin");
  Frame f;
  // Truncated.
  for (size_t n : {0, 3, 4, 20, 100, 300}) {
    std::vector<uint8_t> t(p.begin(), p.begin() + n);
    if (n >= 4) {  // keep the header consistent so the body's own checks fire
      const uint16_t s = static_cast<uint16_t>(n - 4);
      std::memcpy(t.data() + 2, &s, 2);
    }
    EXPECT_THROW(decode_frame(t, v30, f), NatNetError) << n;
  }
  // Header longer than the datagram.
  auto longer = p;
  longer.resize(200);
  try {
    decode_frame(longer, v30, f);
    FAIL();
  } catch (const NatNetError& e) {
    EXPECT_EQ(e.byte(), 2u);
    EXPECT_NE(std::string(e.what()).find("announces 332 payload bytes"), std::string::npos) << e.what();
  }
  // A count the packet cannot hold.
  auto big = p;
  const int32_t n = 1 << 28;
  std::memcpy(big.data() + 12, &n, 4);  // other marker count
  try {
    decode_frame(big, v30, f);
    FAIL();
  } catch (const NatNetError& e) {
    EXPECT_EQ(e.byte(), 12u);
    EXPECT_NE(std::string(e.what()).find("other marker count"), std::string::npos) << e.what();
  }
  // Wrong message.
  EXPECT_THROW(decode_frame(packet("modeldef_packet_v3.bin"), v30, f), NatNetError);
  // Oversized on encode.
  Frame huge;
  huge.other_markers.resize(6000);
  std::vector<uint8_t> out;
  EXPECT_THROW(encode_frame(huge, v30, out), NatNetError);
}

// Random damage to every fixture under every version: errors are fine, crashes and
// reads past the buffer are not (the sanitizer build checks the latter).
TEST(NatNet, RandomDamageNeverCrashes) {
  FT_REQUIRE_FIXTURE("natnet/mocapframe_packet_v3.bin");
  std::mt19937 rng(7);
  const char* names[] = {"mocapframe_packet_v3.bin", "mocapframe_packet_occluded_v3.bin", "modeldef_packet_v3.bin", "serverinfo_packet_v3.bin",
                         "connect_packet_v3.bin"};
  const Version versions[] = {Version::parse("2.0"), Version::parse("2.11"), v30, Version::parse("4.1")};
  size_t decoded = 0, rejected = 0;
  Frame f;
  ModelDef m;
  for (int it = 0; it < 20000; ++it) {
    auto p = packet(names[it % 5]);
    const int flips = 1 + static_cast<int>(rng() % 4);
    for (int k = 0; k < flips; ++k) p[rng() % p.size()] = static_cast<uint8_t>(rng());
    if (rng() % 4 == 0) p.resize(rng() % p.size());
    const Version& v = versions[rng() % 4];
    try {
      decode_frame(p, v, f);
      ++decoded;
    } catch (const NatNetError&) {
      ++rejected;
    }
    try {
      decode_model_def(p, v, m);
    } catch (const NatNetError&) {
    }
    try {
      decode_server_info(p);
      decode_sender(p);
    } catch (const NatNetError&) {
    }
  }
  EXPECT_GT(rejected, 1000u);
  EXPECT_GT(decoded + rejected, 19999u);
}

}  // namespace
}  // namespace ft::live::natnet
