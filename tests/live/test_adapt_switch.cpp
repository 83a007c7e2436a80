// serve --adapt-after without the network or a child process: the recording, the hand-over
// to the adapted tracker and a failed adaptation.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <thread>

#include "fingertrack/core/topology.h"
#include "fingertrack/io/bundle.h"
#include "fingertrack/live/adapt_switch.h"
#include "fingertrack/runtime/solve.h"
#include "fingertrack/sim/capture.h"

using namespace ft;
using live::AdaptSwitch;

namespace {
const std::string kModel = std::string(FT_SOURCE_DIR) + "/models/default";

const sim::Synth& take() {
  static const sim::Synth s = [] {
    sim::SynthOptions o;
    o.motion.seconds = 6;
    o.motion.seed = 77;
    o.population.side = Side::Left;
    o.capture.layout = Layout::Live5;
    return sim::synthesize(o);
  }();
  return s;
}

// Runs the take's frames through a tracker and the switch (as serve's frame thread does); the
// worker gets wait_ms of wall time per frame so that it can hand over within the take.
struct Outputs {
  std::vector<FrameOutput> out;
  std::vector<int> on_new_model;  // per frame: 1 when the tracker's model is no longer `old`
};
Outputs run_through(AdaptSwitch& sw, Tracker& tracker, const Take& t, double wait_ms, const TrackerModel* old) {
  TakeCloud cloud(t, t.rigid_bodies[0]);
  Outputs r;
  for (size_t f = 0; f < t.frames; ++f) {
    FrameOutput o;
    const FrameInput in = cloud.at(f);
    tracker.process(in, o);
    sw.on_frame(0, in, static_cast<int32_t>(f), tracker, o);
    r.out.push_back(o);
    r.on_new_model.push_back(tracker.model().get() != old ? 1 : 0);
    if (wait_ms > 0) std::this_thread::sleep_for(std::chrono::duration<double, std::milli>(wait_ms));
  }
  return r;
}
}  // namespace

TEST(AdaptSwitch, RecordsTheSureFingertipsThenHandsOverBetweenTwoFrames) {
  const auto& s = take();
  const Take& t = s.capture.take;
  TrackerConfig cfg;
  cfg.side = Side::Left;
  cfg.scale = take_scale(five_tip_frames(t, t.rigid_bodies[0], Pose{}));  // as a calibration gives it: not estimated online
  const auto bundle = read_bundle(kModel);
  Tracker tracker(bundle, cfg);
  const TrackerModel* old = tracker.model().get();
  live::AdaptSetup setup;
  setup.after_s = 2;
  setup.warm_s = 0.25;
  Take given;
  setup.run = [&](const Take& take, Side side, size_t hand, const std::function<void(const std::string&)>&, const std::function<bool()>&) {
    EXPECT_EQ(side, Side::Left);
    EXPECT_EQ(hand, 0u);
    given = take;
    return kModel;  // "adapted": the same model loaded anew, so that the hand-over can be compared
  };
  AdaptSwitch sw(setup, {Side::Left}, cfg);
  sw.start();
  EXPECT_EQ(sw.state(), AdaptSwitch::State::Recording);
  // 1 ms per frame: the worker loads the model within a few hundred frames of the recording's end.
  const Outputs r = run_through(sw, tracker, t, 1.0, old);
  sw.stop();
  ASSERT_EQ(sw.state(), AdaptSwitch::State::Switched) << sw.status_json();
  const auto at = static_cast<size_t>(sw.switched_at(0));
  ASSERT_GT(at, static_cast<size_t>(2.25 * t.rate));  // recorded 2 s, then warmed 0.25 s at least
  ASSERT_LT(at, t.frames);
  // The old model up to the switch, the adapted one from that frame on.
  for (size_t f = 0; f < t.frames; ++f) ASSERT_EQ(r.on_new_model[f], f >= at ? 1 : 0) << f;
  // Seamless: the adapted tracker, warmed on the frames before, tracks as the old one would have
  // (here the same networks): the same labels and joints, no frame starting afresh.
  Tracker ref(bundle, cfg);
  TakeCloud ref_cloud(t, t.rigid_bodies[0]);
  size_t same = 0, close = 0;
  for (size_t f = 0; f < t.frames; ++f) {
    FrameOutput o;
    ref.process(ref_cloud.at(f), o);
    if (f < at) continue;
    EXPECT_FALSE(r.out[f].flags & kFlagNotInitialised) << f;
    same += o.marker_of_finger == r.out[f].marker_of_finger;
    double d = 0;
    for (int j = 0; j < kJoints; ++j) d = std::max(d, static_cast<double>((o.joints[j] - r.out[f].joints[j]).norm()));
    close += d < 1e-3;
  }
  const size_t after = t.frames - at;
  EXPECT_GE(same, after * 99 / 100) << same << " of " << after;
  EXPECT_GE(close, after * 95 / 100) << close << " of " << after;

  // The recording: 2 s of the five tips the tracker was sure of, labelled, with the rigid body.
  ASSERT_EQ(given.markers.size(), 5u);
  EXPECT_NEAR(static_cast<double>(given.frames), 2 * t.rate, 2);
  EXPECT_DOUBLE_EQ(given.rate, t.rate);
  ASSERT_EQ(given.rigid_bodies.size(), 1u);
  EXPECT_EQ(given.rigid_bodies[0].name, "Hand");
  EXPECT_EQ(given.meta.at("hand_side"), "left");
  TakeCloud cloud(t, t.rigid_bodies[0]);
  size_t sure = 0;
  for (size_t f = 0; f < given.frames; ++f) {
    const FrameInput in = cloud.at(f);
    EXPECT_TRUE(given.rigid_bodies[0].world_T_body[f].t.isApprox(in.world_T_body.t)) << f;
    for (int k = 0; k < kFingers; ++k) {
      EXPECT_EQ(given.markers[k].name, joint_name(joint_index(k, kTipLevel)));
      const Vec3 p = given.markers[k].p[f];
      if (!finite(p)) continue;
      ++sure;
      const int m = r.out[f].marker_of_finger[k];
      ASSERT_GE(m, 0) << f;
      EXPECT_TRUE(p.cast<float>().isApprox(Eigen::Vector3f(in.markers[3 * m], in.markers[3 * m + 1], in.markers[3 * m + 2]))) << f;
    }
  }
  EXPECT_GT(sure, 5 * given.frames * 8 / 10);  // most frames sure
  EXPECT_NE(sw.status_json().find("\"state\":\"switched\""), std::string::npos) << sw.status_json();
}

TEST(AdaptSwitch, AFailedAdaptationKeepsTheModelItHad) {
  const Take& t = take().capture.take;
  TrackerConfig cfg;
  cfg.side = Side::Left;
  Tracker tracker(read_bundle(kModel), cfg);
  const auto* before = tracker.model().get();
  live::AdaptSetup setup;
  setup.after_s = 1;
  setup.run = [](const Take&, Side, size_t, const std::function<void(const std::string&)>&, const std::function<bool()>&) -> std::string {
    throw std::runtime_error("adapt exited with 1: no hand");
  };
  AdaptSwitch sw(setup, {Side::Left}, cfg);
  sw.start();
  run_through(sw, tracker, t, 0.5, before);
  for (int i = 0; i < 100 && sw.state() != AdaptSwitch::State::Failed; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  sw.stop();
  EXPECT_EQ(sw.state(), AdaptSwitch::State::Failed);
  EXPECT_EQ(tracker.model().get(), before);
  EXPECT_NE(sw.status_json().find("adapt exited with 1: no hand"), std::string::npos) << sw.status_json();
  EXPECT_EQ(sw.switched_at(0), -1);
}

// Two hands, the first one's adaptation fails: it keeps its model, the second is still adapted.
TEST(AdaptSwitch, OneHandFailingDoesNotStopTheOther) {
  const Take& t = take().capture.take;
  TrackerConfig cfg;
  cfg.side = Side::Left;
  const auto bundle = read_bundle(kModel);
  Tracker first(bundle, cfg), second(bundle, cfg);
  const auto *first_model = first.model().get(), *second_model = second.model().get();
  live::AdaptSetup setup;
  setup.after_s = 1;
  setup.warm_s = 0.1;
  setup.run = [](const Take&, Side, size_t hand, const std::function<void(const std::string&)>&, const std::function<bool()>&) -> std::string {
    if (hand == 0) throw std::runtime_error("adapt exited with 1: no hand");
    return kModel;
  };
  AdaptSwitch sw(setup, {Side::Left, Side::Left}, cfg);
  sw.start();
  TakeCloud cloud(t, t.rigid_bodies[0]);
  FrameOutput a, b;
  for (size_t f = 0; f < t.frames; ++f) {
    const FrameInput in = cloud.at(f);
    first.process(in, a);
    sw.on_frame(0, in, static_cast<int32_t>(f), first, a);
    second.process(in, b);
    sw.on_frame(1, in, static_cast<int32_t>(f), second, b);
    std::this_thread::sleep_for(std::chrono::microseconds(500));
  }
  for (int i = 0; i < 100 && sw.state() != AdaptSwitch::State::Switched; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  sw.stop();
  EXPECT_EQ(sw.state(), AdaptSwitch::State::Switched) << sw.status_json();
  EXPECT_EQ(first.model().get(), first_model);
  EXPECT_NE(second.model().get(), second_model);
  EXPECT_EQ(sw.switched_at(0), -1);
  EXPECT_GT(sw.switched_at(1), 0);
  EXPECT_NE(sw.status_json().find("adapt exited with 1: no hand"), std::string::npos) << sw.status_json();
}

TEST(AdaptSwitch, StopCancelsARunningAdaptation) {
  TrackerConfig cfg;
  Tracker tracker(read_bundle(kModel), cfg);
  live::AdaptSetup setup;
  setup.after_s = 0.5;
  std::atomic<bool> saw_cancel{false};
  setup.run = [&](const Take&, Side, size_t, const std::function<void(const std::string&)>&, const std::function<bool()>& cancelled) -> std::string {
    while (!cancelled()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    saw_cancel = true;
    throw std::runtime_error("cancelled");
  };
  AdaptSwitch sw(setup, {Side::Right}, cfg);
  sw.start();
  sim::SynthOptions o;
  o.motion.seconds = 2;
  o.capture.layout = Layout::Live5;
  const auto s = sim::synthesize(o);
  run_through(sw, tracker, s.capture.take, 0, tracker.model().get());
  for (int i = 0; i < 100 && sw.state() != AdaptSwitch::State::Adapting; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_EQ(sw.state(), AdaptSwitch::State::Adapting);
  sw.stop();
  EXPECT_TRUE(saw_cancel);
}

TEST(AdaptSwitch, RejectsWhatItCannotDo) {
  live::AdaptSetup setup;
  setup.after_s = 0;
  setup.run = [](const Take&, Side, size_t, const std::function<void(const std::string&)>&, const std::function<bool()>&) { return std::string(); };
  EXPECT_THROW(AdaptSwitch(setup, {Side::Right}, TrackerConfig{}), std::invalid_argument);
  setup.after_s = 601;
  EXPECT_THROW(AdaptSwitch(setup, {Side::Right}, TrackerConfig{}), std::invalid_argument);
  setup.after_s = 10;
  setup.run = nullptr;
  EXPECT_THROW(AdaptSwitch(setup, {Side::Right}, TrackerConfig{}), std::invalid_argument);
}

// The adapted model's refiner (serve: its hand.json) is built on the worker and comes in with the
// adapted tracker, in the same frame; the old one goes back to be freed.
TEST(AdaptSwitch, TheAdaptedModelsRefinerComesInWithItsTracker) {
  struct Noop final : live::JointRefiner {
    void refine(const Pose&, FrameOutput&) noexcept override {}
    void reset() noexcept override {}
  };
  const auto& s = take();
  const Take& t = s.capture.take;
  TrackerConfig cfg;
  cfg.side = Side::Left;
  cfg.scale = take_scale(five_tip_frames(t, t.rigid_bodies[0], Pose{}));
  Tracker tracker(read_bundle(kModel), cfg);
  const TrackerModel* old = tracker.model().get();
  live::AdaptSetup setup;
  setup.after_s = 2;
  setup.warm_s = 0.25;
  setup.run = [](const Take&, Side, size_t, const std::function<void(const std::string&)>&, const std::function<bool()>&) { return kModel; };
  std::string asked;
  std::weak_ptr<live::JointRefiner> made;
  setup.refiner = [&](const std::string& dir, Side side, const Pose&) -> std::shared_ptr<live::JointRefiner> {
    EXPECT_EQ(side, Side::Left);
    asked = dir;
    auto r = std::make_shared<Noop>();
    made = r;
    return r;
  };
  auto before = std::make_shared<Noop>();
  std::weak_ptr<live::JointRefiner> before_weak = before;
  std::shared_ptr<live::JointRefiner> current = std::move(before);
  AdaptSwitch sw(setup, {Side::Left}, cfg);
  sw.start();
  TakeCloud cloud(t, t.rigid_bodies[0]);
  std::vector<int> new_refiner, new_model;
  for (size_t f = 0; f < t.frames; ++f) {
    FrameOutput o;
    const FrameInput in = cloud.at(f);
    tracker.process(in, o);
    sw.on_frame(0, in, static_cast<int32_t>(f), tracker, current, o);
    new_refiner.push_back(current && current == made.lock() ? 1 : 0);
    new_model.push_back(tracker.model().get() != old ? 1 : 0);
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  sw.stop();
  ASSERT_EQ(sw.state(), AdaptSwitch::State::Switched) << sw.status_json();
  EXPECT_EQ(asked, kModel);
  EXPECT_EQ(new_refiner, new_model) << "the refiner changes in the frame the tracker does";
  EXPECT_EQ(new_refiner.back(), 1);
  EXPECT_TRUE(before_weak.expired()) << "the old refiner is freed by the worker";
}
