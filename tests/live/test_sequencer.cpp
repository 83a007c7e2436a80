// Frame sequencing: duplicates, gaps, loops, scrubbing back, restarts and forged numbers.
#include <gtest/gtest.h>

#include <random>

#include "fingertrack/live/sequencer.h"

namespace ft::live::natnet {
namespace {

// A server at 240 Hz with a 10 MHz stamp clock (Motive's QueryPerformanceCounter rate).
struct Server {
  int32_t number = 1000;
  uint64_t stamp = 5'000'000'000;
  double t = 100;
  void step() { ++number, stamp += 41'667, t += 1 / 240.0; }
};

int delivered(FrameSequencer& s, Server& srv, int n) {
  int k = 0;
  for (int i = 0; i < n; ++i, srv.step()) k += s.next(srv.number, srv.stamp, srv.t) == FrameVerdict::Deliver;
  return k;
}

TEST(Sequencer, ConsecutiveFramesAllPass) {
  FrameSequencer s(1e7);
  Server srv;
  EXPECT_EQ(delivered(s, srv, 1000), 1000);
  EXPECT_EQ(s.stats().missing, 0u);
  EXPECT_EQ(s.stats().resyncs, 0u);
}

TEST(Sequencer, SameFrameTwiceIsADuplicate) {
  FrameSequencer s(1e7);
  EXPECT_EQ(s.next(7, 100, 1.0), FrameVerdict::Deliver);
  EXPECT_EQ(s.next(7, 100, 1.0), FrameVerdict::Duplicate);  // by multicast and unicast
  EXPECT_EQ(s.next(8, 200, 1.1), FrameVerdict::Deliver);
  EXPECT_EQ(s.next(7, 100, 1.0), FrameVerdict::Duplicate);  // late copy
  EXPECT_EQ(s.stats().duplicates, 2u);
}

TEST(Sequencer, GapsAreCountedOnceTheStreamGoesOn) {
  FrameSequencer s(1e7);
  Server srv;
  delivered(s, srv, 10);
  for (int i = 0; i < 5; ++i) srv.step();  // five frames lost
  EXPECT_EQ(delivered(s, srv, 1), 1);
  EXPECT_EQ(s.stats().missing, 0u);  // not yet confirmed
  EXPECT_EQ(delivered(s, srv, 1), 1);
  EXPECT_EQ(s.stats().missing, 5u);
}

// Motive looping a take: the numbers start again, the server's clock goes on. Nothing is lost.
TEST(Sequencer, TakeLoopingIsFollowedAtOnce) {
  FrameSequencer s(1e7);
  Server srv;
  int got = 0;
  for (int pass = 0; pass < 3; ++pass) {
    srv.number = 1;
    got += delivered(s, srv, 300);
  }
  EXPECT_EQ(got, 900);
  EXPECT_EQ(s.stats().resyncs, 2u);
  EXPECT_EQ(s.stats().missing, 0u);
}

// Scrubbing back by fewer frames than any window.
TEST(Sequencer, ScrubbingBackIsFollowedAtOnce) {
  FrameSequencer s(1e7);
  Server srv;
  delivered(s, srv, 600);
  srv.number -= 500;
  EXPECT_EQ(delivered(s, srv, 100), 100);
  EXPECT_EQ(s.stats().stale, 0u);
}

// A restart: numbers and stamps both start again. Confirmed after kConfirm frames.
TEST(Sequencer, RestartIsFollowedWithinAFewFrames) {
  FrameSequencer s(1e7);
  Server srv;
  delivered(s, srv, 500);
  Server again;
  again.number = 1, again.stamp = 1000, again.t = 0;
  EXPECT_EQ(delivered(s, again, 100), 100 - (FrameSequencer::kConfirm - 1));
  EXPECT_EQ(s.stats().resyncs, 1u);
  EXPECT_EQ(s.stats().stale, static_cast<uint64_t>(FrameSequencer::kConfirm - 1));
}

// Frames forged ~990 numbers ahead with a stamp an hour ahead: at most a frame or two of them
// pass, the real stream is followed again within kConfirm frames, and no gap is counted.
TEST(Sequencer, ForgedFramesAheadDoNotStopTracking) {
  FrameSequencer s(1e7);
  Server srv;
  delivered(s, srv, 100);
  Server fake = srv;
  fake.number += 990;
  fake.stamp += 36'000'000'000ull;  // an hour ahead
  delivered(s, fake, 4);
  const int real = delivered(s, srv, 240);
  EXPECT_GE(real, 240 - FrameSequencer::kConfirm);
  EXPECT_EQ(s.stats().missing, 0u);  // the forged jump's gap was never confirmed
}

// A flood of frames with random numbers and stamps: the real stream keeps going, and the
// counters stay bounded by what the real stream did.
TEST(Sequencer, RandomFloodDoesNotPoisonTheCounters) {
  FrameSequencer s(1e7);
  Server srv;
  std::mt19937_64 rng(3);
  int real = 0;
  for (int i = 0; i < 2400; ++i) {
    for (int k = 0; k < 20; ++k) s.next(static_cast<int32_t>(rng()), rng(), std::uniform_real_distribution<double>(-1e9, 1e9)(rng));
    real += delivered(s, srv, 1);
  }
  EXPECT_GE(real, 2350);
  EXPECT_LT(s.stats().missing, 2000u);
}

// Servers before NatNet 3.0 send no stamps: the timestamp stands in.
TEST(Sequencer, WithoutStampsTheTimestampDecides) {
  FrameSequencer s(0);
  int got = 0;
  for (int pass = 0; pass < 2; ++pass)
    for (int i = 0; i < 100; ++i) got += s.next(i, 0, pass + i / 100.0) == FrameVerdict::Deliver;
  EXPECT_EQ(got, 200);
}

}  // namespace
}  // namespace ft::live::natnet
