#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>

#include "fingertrack/core/error.h"
#include "fingertrack/io/formats.h"
#include "fingertrack/sim/capture.h"
#include "test_util.h"

using namespace ft;
using ft::test::expect_error;

namespace {
Take small_take() {
  sim::SynthOptions o;
  o.motion.seconds = 1;
  o.motion.seed = 5;
  o.capture.occlusion = 2.0;  // plenty of gaps
  o.capture.ghosts = 3.0;
  return sim::synthesize(o).capture.take;
}

// 25 MB of frames (13,000 frames of 120 markers), occlusions everywhere: more than three of the
// reader's 8 MB chunks.
Take larger_than_a_chunk() {
  Take t;
  t.frames = 13000;
  t.rate = 1000;
  for (int i = 0; i < 120; ++i) {
    MarkerTrack m{"Unlabeled:" + std::to_string(i), false, TrackPoints(t.frames)};
    for (size_t f = 0; f < t.frames; ++f)
      m.p.set(f, (f + i) % 7 == 0 ? nan_vec() : Vec3(0.001 * i, 1 + 1e-4 * static_cast<double>(f), -0.5));
    t.markers.push_back(std::move(m));
  }
  return t;
}
}  // namespace

TEST(C3d, ReadsTheRealFixture) {
  FT_REQUIRE_FIXTURE("c3d/my-motion.c3d");
  const Take t = read_c3d(ft::test::fixture("c3d/my-motion.c3d"));
  EXPECT_EQ(t.markers.size(), 26u);
  EXPECT_EQ(t.frames, 450u);
  EXPECT_DOUBLE_EQ(t.rate, 50.0);
  EXPECT_EQ(t.meta.at("units"), "mm");
  EXPECT_NE(t.format.find("integer"), std::string::npos);
  EXPECT_EQ(t.markers[0].name, "RFT1");
  EXPECT_EQ(t.markers[25].name, "pv4");
  // Integer storage at scale 0.0833 mm: positions are plausible lab coordinates in metres.
  size_t seen = 0;
  for (const auto& m : t.markers)
    for (const auto& p : m.p)
      if (finite(p)) {
        ++seen;
        EXPECT_LT(p.norm(), 5.0);
      }
  EXPECT_GT(seen, 26u * 450u * 9 / 10);
  // Points flagged invalid (negative residual) come back as occluded, not as zeros.
  EXPECT_LT(t.markers[3].visible_frames(), 450u);
}

TEST(C3d, FixtureSurvivesOurWriteAndRead) {
  FT_REQUIRE_FIXTURE("c3d/my-motion.c3d");
  const auto dir = ft::test::temp_dir();
  const Take a = read_c3d(ft::test::fixture("c3d/my-motion.c3d"));
  write_c3d(dir + "/copy.c3d", a);
  const Take b = read_c3d(dir + "/copy.c3d");
  ft::test::expect_same_markers(a, b, 1e-6);
  EXPECT_DOUBLE_EQ(b.rate, 50.0);
}

TEST(C3d, RoundTripKeepsMarkersOcclusionsAndRigidBody) {
  const auto dir = ft::test::temp_dir();
  const Take a = small_take();
  write_c3d(dir + "/t.c3d", a);
  const Take b = read_c3d(dir + "/t.c3d");
  ft::test::expect_same_markers(a, b, 1e-6);
  ASSERT_EQ(b.rigid_bodies.size(), 1u);
  const auto& ra = a.rigid_bodies[0];
  const auto& rb = b.rigid_bodies[0];
  EXPECT_EQ(rb.name, "Hand");
  ASSERT_EQ(rb.definition.size(), ra.definition.size());
  for (size_t k = 0; k < ra.definition.size(); ++k) {
    EXPECT_EQ(rb.definition[k].name, ra.definition[k].name);
    EXPECT_LT((rb.definition[k].p_body - ra.definition[k].p_body).norm(), 1e-7);
  }
  for (size_t f = 0; f < a.frames; ++f) {
    ASSERT_EQ(ra.valid[f], rb.valid[f]) << f;
    if (!ra.valid[f]) continue;
    EXPECT_LT((ra.world_T_body[f].t - rb.world_T_body[f].t).norm(), 1e-6);
    EXPECT_LT(ra.world_T_body[f].q.angularDistance(rb.world_T_body[f].q), 1e-5);
  }
  EXPECT_EQ(b.meta.at("layout"), "train20");
}

TEST(C3d, IntegerAndBigEndianStorageReadBack) {
  const auto dir = ft::test::temp_dir();
  const Take a = small_take();
  C3dWriteOptions mips;
  mips.big_endian = true;
  write_c3d(dir + "/mips.c3d", a, mips);
  const Take b = read_c3d(dir + "/mips.c3d");
  EXPECT_NE(b.format.find("MIPS"), std::string::npos);
  ft::test::expect_same_markers(a, b, 1e-6);
  C3dWriteOptions integer;
  integer.integer = true;
  integer.integer_scale_mm = 0.1;
  write_c3d(dir + "/int.c3d", a, integer);
  const Take c = read_c3d(dir + "/int.c3d");
  EXPECT_NE(c.format.find("integer"), std::string::npos);
  ft::test::expect_same_markers(a, c, 0.05e-3 * std::sqrt(3.0) + 1e-9);  // quantised to 0.1 mm
  integer.big_endian = true;
  write_c3d(dir + "/int_mips.c3d", a, integer);
  ft::test::expect_same_markers(c, read_c3d(dir + "/int_mips.c3d"), 1e-9);
}

TEST(C3d, IntegerStorageRefusesPointsOutOfRange) {
  const auto dir = ft::test::temp_dir();
  Take a = small_take();
  a.markers[0].p.set(0, Vec3(4.0, 0, 0));  // 4 m does not fit 16 bits at 0.1 mm
  C3dWriteOptions integer;
  integer.integer = true;
  expect_error([&] { write_c3d(dir + "/x.c3d", a, integer); }, {"does not fit integer storage"});
}

TEST(C3d, CorruptedMagicByteIsNamed) {
  const auto dir = ft::test::temp_dir();
  write_c3d(dir + "/t.c3d", small_take());
  auto bytes = ft::test::read_bytes(dir + "/t.c3d");
  bytes[1] = 0x51;
  ft::test::write_bytes(dir + "/bad.c3d", bytes);
  expect_error([&] { read_c3d(dir + "/bad.c3d"); }, {"bad.c3d", "byte 1", "not a C3D file"});
}

TEST(C3d, CorruptedProcessorByteIsNamed) {
  const auto dir = ft::test::temp_dir();
  write_c3d(dir + "/t.c3d", small_take());
  auto bytes = ft::test::read_bytes(dir + "/t.c3d");
  bytes[512 + 3] = 99;
  ft::test::write_bytes(dir + "/bad.c3d", bytes);
  expect_error([&] { read_c3d(dir + "/bad.c3d"); }, {"byte 515", "processor type 99"});
}

TEST(C3d, TruncatedDataIsAnErrorNotAShortTake) {
  const auto dir = ft::test::temp_dir();
  write_c3d(dir + "/t.c3d", small_take());
  auto bytes = ft::test::read_bytes(dir + "/t.c3d");
  bytes.resize(bytes.size() - 3000);
  ft::test::write_bytes(dir + "/cut.c3d", bytes);
  expect_error([&] { read_c3d(dir + "/cut.c3d"); }, {"cut.c3d", "truncated"});
  bytes.resize(300);
  ft::test::write_bytes(dir + "/tiny.c3d", bytes);
  expect_error([&] { read_c3d(dir + "/tiny.c3d"); }, {"shorter than the 512-byte C3D header"});
}

TEST(C3d, WrongUnitsAreRefused) {
  const auto dir = ft::test::temp_dir();
  write_c3d(dir + "/t.c3d", small_take());
  auto bytes = ft::test::read_bytes(dir + "/t.c3d");
  // Find the UNITS parameter's value "mm" and make it "in".
  const std::string key = "UNITS", unit = "mm";
  auto it = std::search(bytes.begin(), bytes.end(), key.begin(), key.end());
  ASSERT_NE(it, bytes.end());
  auto mm = std::search(it, bytes.end(), unit.begin(), unit.end());
  ASSERT_NE(mm, bytes.end());
  mm[0] = 'i', mm[1] = 'n';
  ft::test::write_bytes(dir + "/in.c3d", bytes);
  expect_error([&] { read_c3d(dir + "/in.c3d"); }, {"POINT:UNITS is 'in'"});
}

// Found by libFuzzer: 63 dimensions of up to 255 overflowed the element count, and the
// string reader walked past the bytes it had (tests/fuzz/regressions/c3d/).
TEST(C3d, TooManyParameterDimensionsAreNamed) {
  const auto dir = ft::test::temp_dir();
  write_c3d(dir + "/t.c3d", small_take());
  auto bytes = ft::test::read_bytes(dir + "/t.c3d");
  const std::string key = "LABELS";
  auto it = std::search(bytes.begin() + 512, bytes.end(), key.begin(), key.end());
  ASSERT_NE(it, bytes.end());
  // name, 2-byte offset to the next parameter, type, then the dimension count.
  const size_t nd_at = static_cast<size_t>(it - bytes.begin()) + key.size() + 3;
  ASSERT_EQ(static_cast<int8_t>(bytes[nd_at - 1]), -1);  // LABELS is text
  bytes[nd_at] = 63;
  ft::test::write_bytes(dir + "/dims.c3d", bytes);
  expect_error([&] { read_c3d(dir + "/dims.c3d"); },
               {"dims.c3d", "byte " + std::to_string(nd_at), "63 dimensions, at most 7"});
}

TEST(C3d, GarbageEverywhereNeverCrashes) {
  // Flip each byte of the parameter section in turn: every outcome is a take or a FormatError.
  const auto dir = ft::test::temp_dir();
  Take a = small_take();
  a.frames = 5;
  for (auto& m : a.markers) m.p.resize(5);
  for (auto& r : a.rigid_bodies) r.world_T_body.resize(5), r.valid.resize(5), r.mean_error.resize(5);
  write_c3d(dir + "/t.c3d", a);
  const auto bytes = ft::test::read_bytes(dir + "/t.c3d");
  int errors = 0;
  for (size_t i = 0; i < std::min<size_t>(bytes.size(), 2048); i += 3) {
    auto b = bytes;
    b[i] = static_cast<char>(b[i] ^ 0x5a);
    ft::test::write_bytes(dir + "/f.c3d", b);
    try {
      read_c3d(dir + "/f.c3d");
    } catch (const FormatError&) {
      ++errors;
    }
  }
  EXPECT_GT(errors, 0);
}

TEST(C3d, MoreThan255PointsKeepTheirLabels) {
  const auto dir = ft::test::temp_dir();
  Take t;
  t.frames = 3;
  t.rate = 100;
  for (int i = 0; i < 700; ++i) t.markers.push_back({"Unlabeled:" + std::to_string(i), false, std::vector<Vec3>(3, Vec3(0.001 * i, 1, 0))});
  write_c3d(dir + "/many.c3d", t);
  const Take r = read_c3d(dir + "/many.c3d");
  ASSERT_EQ(r.markers.size(), 700u);
  EXPECT_EQ(r.markers[699].name, "Unlabeled:699");
  EXPECT_EQ(r.markers[300].name, "Unlabeled:300");
  ft::test::expect_same_markers(t, r, 1e-6);
}

// A long Motive-style cloud has thousands of tracks: their labels and descriptions fill more
// parameter blocks than the header's one-byte count can say (255 x 512 bytes). Nothing after
// them may be lost: the rigid body and the meta come last.
TEST(C3d, ParametersBeyond255BlocksKeepTheRigidBodyAndTheMeta) {
  const auto dir = ft::test::temp_dir();
  Take t = small_take();
  ASSERT_FALSE(t.rigid_bodies.empty());
  for (int i = 0; i < 6000; ++i) {
    MarkerTrack m{"Unlabeled:" + std::to_string(100000 + i), false, TrackPoints(t.frames)};
    m.p.set(static_cast<size_t>(i) % t.frames, Vec3(0.001 * (i % 100), 1, 0));
    t.markers.push_back(std::move(m));
  }
  t.meta["take_name"] = "long cloud";
  write_c3d(dir + "/cloud.c3d", t);
  const auto bytes = ft::test::read_bytes(dir + "/cloud.c3d");
  const size_t data_start_block = static_cast<uint8_t>(bytes[16]) | static_cast<size_t>(static_cast<uint8_t>(bytes[17])) << 8;
  ASSERT_GT(data_start_block - 2, 255u);  // the parameter section really is that long
  const Take r = read_c3d(dir + "/cloud.c3d");
  ASSERT_EQ(r.markers.size(), t.markers.size());
  EXPECT_EQ(r.markers.back().name, t.markers.back().name);
  ASSERT_EQ(r.rigid_bodies.size(), t.rigid_bodies.size());
  EXPECT_EQ(r.rigid_bodies[0].name, t.rigid_bodies[0].name);
  EXPECT_EQ(r.rigid_bodies[0].valid_frames(), t.rigid_bodies[0].valid_frames());
  EXPECT_EQ(r.meta.at("take_name"), "long cloud");
  ft::test::expect_same_markers(t, r, 1e-6);
}

TEST(C3d, TakesLargerThanOneReadChunkRoundTrip) {
  // The reader streams the data section in ~8 MB chunks: 25 MB of frames cross three chunk
  // boundaries, with occlusions everywhere; a cut in the last chunk names its byte.
  const auto dir = ft::test::temp_dir();
  const Take t = larger_than_a_chunk();
  write_c3d(dir + "/big.c3d", t);
  const Take r = read_c3d(dir + "/big.c3d");
  ASSERT_EQ(r.frames, t.frames);
  ft::test::expect_same_markers(t, r, 1e-6);
  auto bytes = ft::test::read_bytes(dir + "/big.c3d");
  bytes.resize(bytes.size() - 4096);
  ft::test::write_bytes(dir + "/cut.c3d", bytes);
  expect_error([&] { read_c3d(dir + "/cut.c3d"); }, {"cut.c3d", "truncated", "byte " + std::to_string(bytes.size())});
}

TEST(C3d, MoreThan65535FramesFromTrialLongFramesOrFloatFrames) {
  // 70,000 frames overflow the header's 16-bit frame numbers. Readers find the count in
  // TRIAL:ACTUAL_*_FIELD, POINT:LONG_FRAMES or a floating-point POINT:FRAMES: the file written
  // has all three, and each is read when the ones before it are renamed away.
  const auto dir = ft::test::temp_dir();
  Take t;
  t.frames = 70000;
  t.rate = 1000;
  MarkerTrack m{"Unlabeled:1", false, TrackPoints(t.frames)};
  for (size_t f = 0; f < t.frames; ++f) m.p.set(f, Vec3(1e-5 * static_cast<double>(f), 1, 0));
  t.markers.push_back(std::move(m));
  write_c3d(dir + "/long.c3d", t);
  auto bytes = ft::test::read_bytes(dir + "/long.c3d");
  auto rename = [&](const std::string& from, const std::string& to) {
    const std::string all(bytes.begin(), bytes.begin() + std::min<size_t>(bytes.size(), 8192));
    const size_t at = all.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    std::memcpy(bytes.data() + at, to.data(), to.size());
  };
  for (int step = 0; step < 3; ++step) {
    if (step == 1) rename("TRIAL", "TRIAX");
    if (step == 2) rename("LONG_FRAMES", "LONG_FRAMEZ");
    ft::test::write_bytes(dir + "/v.c3d", bytes);
    const Take r = read_c3d(dir + "/v.c3d");
    ASSERT_EQ(r.frames, t.frames) << "step " << step;
    EXPECT_NEAR(r.markers[0].p[69999].x(), t.markers[0].p[69999].x(), 1e-6);
  }
}

TEST(C3d, ScreenAxesSayYIsUpAndSurviveARoundTrip) {
  const auto dir = ft::test::temp_dir();
  Take t = small_take();
  write_c3d(dir + "/a.c3d", t);
  const Take a = read_c3d(dir + "/a.c3d");
  EXPECT_EQ(a.meta.at("c3d.X_SCREEN"), "+X");
  EXPECT_EQ(a.meta.at("c3d.Y_SCREEN"), "+Y");  // Motive's world: y up
  // A take from a z-up system keeps its axes when written back.
  t.meta["c3d.Y_SCREEN"] = "+Z";
  write_c3d(dir + "/b.c3d", t);
  EXPECT_EQ(read_c3d(dir + "/b.c3d").meta.at("c3d.Y_SCREEN"), "+Z");
}

// A Motive-style cloud: a marker seen for a moment of a long take. Read back, each track holds
// only its visible span (take.h), in C3D and in Motive CSV alike, and every frame reads the same.
TEST(SparseTracks, ReadersStoreOnlyTheSpanAMarkerWasSeen) {
  Take t;
  t.rate = 240;
  t.frames = 20000;
  MarkerTrack a{"Unlabeled:1", false, TrackPoints(t.frames)};
  MarkerTrack b{"Unlabeled:2", false, TrackPoints(t.frames)};
  for (size_t f = 100; f < 200; ++f) a.p.set(f, Vec3(0.001 * static_cast<double>(f), 1, 0));
  a.p.set(150, nan_vec());  // a gap inside the span is kept as NaN
  for (size_t f = 19990; f < 20000; ++f) b.p.set(f, Vec3(0, 1, 0.001 * static_cast<double>(f)));
  t.markers = {a, b};
  const std::string dir = ft::test::temp_dir();
  for (const std::string ext : {".c3d", ".csv"}) {
    const std::string path = dir + "/sparse" + ext;
    write_take(path, t);
    const Take r = read_take(path);
    ASSERT_EQ(r.frames, t.frames) << ext;
    ASSERT_EQ(r.markers.size(), 2u) << ext;
    const auto& ra = r.markers[0].p;
    const auto& rb = r.markers[1].p;
    EXPECT_EQ(ra.first_stored(), 100u) << ext;
    EXPECT_EQ(ra.stored(), 100u) << ext;
    EXPECT_EQ(rb.first_stored(), 19990u) << ext;
    EXPECT_EQ(rb.stored(), 10u) << ext;
    for (size_t f = 0; f < t.frames; ++f) {
      ASSERT_EQ(finite(ra[f]), finite(a.p[f])) << ext << " frame " << f;
      ASSERT_EQ(finite(rb[f]), finite(b.p[f])) << ext << " frame " << f;
      if (finite(a.p[f])) {
        ASSERT_LT((ra[f] - a.p[f]).norm(), 1e-6) << ext << " frame " << f;
      }
      if (finite(b.p[f])) {
        ASSERT_LT((rb[f] - b.p[f]).norm(), 1e-6) << ext << " frame " << f;
      }
    }
  }
}

namespace {
// The take's layout for a writer: names and the rest, no positions.
Take layout_of(const Take& a) {
  Take l = a;
  for (auto& m : l.markers) m.p = TrackPoints(a.frames);
  return l;
}
}  // namespace

// Written block by block as the frames come, a take is the file written whole, byte for byte,
// and it takes its name only when complete.
TEST(TakeWriter, BlocksAsTheyComeEqualTheWholeTake) {
  const auto dir = ft::test::temp_dir();
  const Take a = small_take();
  ASSERT_FALSE(a.rigid_bodies.empty());
  for (const std::string ext : {"c3d", "csv"}) {
    write_take(dir + "/whole." + ext, a);
    const Take layout = layout_of(a);
    const std::string path = dir + "/blocks." + ext;
    auto w = open_take_writer(path, layout);
    size_t f = 0, step = 1;
    while (f < a.frames) {
      const size_t n = std::min(step, a.frames - f);
      w->write(n, points_of(a));
      f += n;
      step = step * 3 + 1;  // 1, 4, 13, 40, 121: uneven blocks, some across the writer's own
    }
    EXPECT_FALSE(std::filesystem::exists(path)) << ext;
    EXPECT_TRUE(std::filesystem::exists(path + ".part")) << ext;
    w->close();
    EXPECT_FALSE(std::filesystem::exists(path + ".part")) << ext;
    EXPECT_EQ(ft::test::read_bytes(path), ft::test::read_bytes(dir + "/whole." + ext)) << ext;
  }
}

// A writer that fails or is given up half way leaves no half file, and an earlier file of that
// name as it was.
TEST(TakeWriter, AnUnfinishedTakeLeavesNoFileAndKeepsTheOldOne) {
  const auto dir = ft::test::temp_dir();
  const Take a = small_take();
  const Take layout = layout_of(a);
  for (const std::string ext : {"c3d", "csv"}) {
    const std::string path = dir + "/t." + ext;
    write_take(path, a);
    const auto before = ft::test::read_bytes(path);
    {
      auto w = open_take_writer(path, layout);
      w->write(10, points_of(a));
      expect_error([&] { w->close(); }, {"t." + ext, "10 of the " + std::to_string(a.frames) + " frames declared were written"});
      expect_error([&] { w->write(a.frames, points_of(a)); }, {"t." + ext, "more than the " + std::to_string(a.frames) + " declared"});
    }
    { open_take_writer(path, layout)->write(3, points_of(a)); }  // destroyed unfinished
    EXPECT_EQ(ft::test::read_bytes(path), before) << ext;
    EXPECT_FALSE(std::filesystem::exists(path + ".part")) << ext;
  }
  expect_error([&] { open_take_writer(dir + "/t.trc", layout); }, {"t.trc", "cannot write this format"});
  expect_error([&] { open_take_writer(dir + "/no/such/dir/t.c3d", layout); }, {"t.c3d", "cannot create file"});
}

// The reader gives any block of any points, across its 8 MB reads, as read_c3d gives them,
// and the layout alone without reading a frame.
TEST(C3dReader, AnyBlockOfAnyPointsAsReadC3dReadsThem) {
  const auto dir = ft::test::temp_dir();
  const Take t = larger_than_a_chunk();
  write_c3d(dir + "/big.c3d", t);
  const Take whole = read_c3d(dir + "/big.c3d");
  C3dReader r(dir + "/big.c3d");
  ASSERT_LT(r.chunk_frames(), t.frames / 2);  // the blocks below cross the reader's chunks
  ASSERT_EQ(r.layout().frames, t.frames);
  ASSERT_EQ(r.layout().markers.size(), 120u);
  EXPECT_EQ(r.layout().markers[7].name, "Unlabeled:7");
  EXPECT_EQ(r.layout().markers[7].p.stored(), 0u);
  const std::vector<size_t> points{5, 0, 119, 5};
  for (const auto& [f0, n] : {std::pair<size_t, size_t>{4000, 5000}, {0, 100}, {12990, 10}, {100, 1}, {0, 13000}}) {
    std::vector<Vec3> got(points.size() * n);
    r.read(f0, n, points, got.data());
    for (size_t k = 0; k < points.size(); ++k)
      for (size_t f = f0; f < f0 + n; ++f) {
        const Vec3& want = whole.markers[points[k]].p[f];
        const Vec3& g = got[k * n + (f - f0)];
        ASSERT_EQ(finite(want), finite(g)) << points[k] << " " << f;
        if (finite(want)) {
          ASSERT_EQ(want, g) << points[k] << " " << f;
        }
      }
  }
  Vec3 one;
  const std::vector<size_t> p0{0}, p120{120};
  EXPECT_THROW(r.read(12999, 2, p0, &one), std::out_of_range);
  EXPECT_THROW(r.read(0, 1, p120, &one), std::out_of_range);
}
