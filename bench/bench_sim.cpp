// Simulator and file throughput. Run: build/release/bench/bench_sim
#include <benchmark/benchmark.h>

#include <filesystem>

#include "fingertrack/io/formats.h"
#include "fingertrack/sim/capture.h"
#include "fingertrack/sim/kinematic_fit.h"
#include "fingertrack/sim/motion.h"

using namespace ft;

// The target: 60 s of train20 at 240 Hz in under a second.
static void BM_Synth60sTrain20(benchmark::State& state) {
  sim::SynthOptions o;
  o.motion.seconds = 60;
  o.motion.rate = 240;
  uint64_t seed = 1;
  for (auto _ : state) {
    o.motion.seed = seed++;
    auto s = sim::synthesize(o);
    benchmark::DoNotOptimize(s.capture.take.markers.data());
  }
  state.counters["frames/s"] = benchmark::Counter(14400.0 * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Synth60sTrain20)->Unit(benchmark::kMillisecond)->MinTime(3.0);

static void BM_Synth60sLive5(benchmark::State& state) {
  sim::SynthOptions o;
  o.capture.layout = Layout::Live5;
  uint64_t seed = 1;
  for (auto _ : state) {
    o.motion.seed = seed++;
    auto s = sim::synthesize(o);
    benchmark::DoNotOptimize(s.capture.take.markers.data());
  }
}
BENCHMARK(BM_Synth60sLive5)->Unit(benchmark::kMillisecond)->MinTime(2.0);

static void BM_ForwardKinematicsAndMarkers(benchmark::State& state) {
  const auto h = sim::nominal_hand(0.19);
  sim::Dof q{};
  for (int i = 0; i < sim::kDof; ++i) q[i] = 0.3;
  sim::HandState st;
  std::array<Vec3, kJoints> mk;
  for (auto _ : state) {
    sim::forward_kinematics(h, q, st);
    sim::skin_markers(h, st, {}, mk);
    benchmark::DoNotOptimize(mk.data());
  }
}
BENCHMARK(BM_ForwardKinematicsAndMarkers);

// solve's kinematic fit onto an adapted model's hand, one frame (five fingers), consecutive
// frames of a simulated motion at 240 Hz with the predicted joints 3 mm off (warm-started as in solve).
static void BM_KinematicFitFrame(benchmark::State& state) {
  std::mt19937_64 rng(5);
  const auto h = sim::sample_hand(rng);
  sim::MotionOptions mo;
  mo.seconds = 10;
  const auto motion = sim::generate_motion(h, mo);
  std::normal_distribution<double> n(0, 0.0017);
  std::vector<std::array<Vec3, kJoints>> in(motion.q.size());
  for (size_t i = 0; i < in.size(); ++i)
    for (int f = 0; f < kFingers; ++f) {
      std::array<Vec3, kLevels> c, m;
      sim::finger_points(h, motion.q[i], f, c, m);
      for (int k = 0; k < kLevels; ++k) in[i][joint_index(f, k)] = m[k] + (k == kTipLevel ? Vec3::Zero() : Vec3(n(rng), n(rng), n(rng)));
    }
  sim::KinematicFit fit(h);
  std::array<Vec3, kJoints> om, oc;
  size_t i = 0;
  for (auto _ : state) {
    fit.fit(in[i], om, oc);
    benchmark::DoNotOptimize(om.data());
    if (++i == in.size()) i = 0;
  }
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_KinematicFitFrame)->Unit(benchmark::kMicrosecond);

static void BM_C3dWriteRead60s(benchmark::State& state) {
  sim::SynthOptions o;
  const auto s = sim::synthesize(o);
  const auto path = (std::filesystem::temp_directory_path() / "fingertrack-bench.c3d").string();
  for (auto _ : state) {
    write_c3d(path, s.capture.take);
    auto t = read_c3d(path);
    benchmark::DoNotOptimize(t.frames);
  }
  std::filesystem::remove(path);
}
BENCHMARK(BM_C3dWriteRead60s)->Unit(benchmark::kMillisecond);
