// The real-time tracker against LibTorch on the same networks.
// Run: build/release/bench/bench_runtime --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <thread>

#include "fingertrack/core/assignment.h"
#include "fingertrack/io/bundle.h"
#include "fingertrack/core/features.h"
#include "fingertrack/core/label_filter.h"
#include "fingertrack/core/labelling.h"
#include "fingertrack/sim/capture.h"
#include "fingertrack/runtime/tracker.h"
#include "fingertrack/train/trainer.h"

using namespace ft;

namespace {
const ModelBundle& model() {
  static const ModelBundle b = read_bundle(std::string(FT_SOURCE_DIR) + "/models/default");
  return b;
}

struct Frames {
  std::vector<std::vector<float>> markers;
  std::vector<Pose> body;
  std::vector<std::array<Eigen::Vector3f, 5>> tips_hand;
  /// Frame i (modulo the take) as the tracker gets it, at 240 Hz.
  FrameInput input(size_t i) const {
    const size_t k = i % markers.size();
    return FrameInput{static_cast<double>(k) / 240.0, true, body[k], markers[k].data(), static_cast<int>(markers[k].size() / 3)};
  }
};

const Frames& frames() {
  static const Frames fr = [] {
    sim::SynthOptions o;
    o.motion.seconds = 10;
    o.population.side = Side::Right;
    o.capture.layout = Layout::Live5;
    const auto s = sim::synthesize(o);
    Frames f;
    const auto& t = s.capture.take;
    const auto& truth = s.capture.truth.points;
    for (size_t i = 0; i < t.frames; ++i) {
      std::vector<float> m;
      for (const auto& mk : t.markers)
        if (!mk.labelled && finite(mk.p[i])) m.insert(m.end(), {float(mk.p[i].x()), float(mk.p[i].y()), float(mk.p[i].z())});
      f.markers.push_back(m);
      f.body.push_back(t.rigid_bodies[0].world_T_body[i]);
      std::array<Eigen::Vector3f, 5> tips;
      const Pose h = s.motion.world_T_hand[i].inverse();
      for (int k = 0; k < 5; ++k) tips[k] = (h * truth.markers[*truth.find_marker("TM_" + joint_name(joint_index(k, 3)))].p[i]).cast<float>();
      f.tips_hand.push_back(tips);
    }
    return f;
  }();
  return fr;
}
// A tracker's configuration with the labeller in `orders` orders (TrackerConfig::labeller_orders).
TrackerConfig with_orders(int64_t orders) {
  TrackerConfig cfg;
  cfg.labeller_orders = static_cast<int>(orders);
  return cfg;
}
}  // namespace

// The figure: labeller + pose estimator + assignment for one hand and one frame. Arg:
// the labeller's orders (1 the default, the network once; 5 with --labeller-orders 5).
static void BM_NetworksAndAssignment(benchmark::State& state) {
  const Tracker tr(model(), with_orders(state.range(0)));
  const auto& f = frames();
  const float scale = static_cast<float>(model().default_scale);
  size_t i = 0;
  std::array<Eigen::Vector3f, 15> joints;
  Labels l;
  for (auto _ : state) {
    tr.networks(f.tips_hand[i++ % f.tips_hand.size()], scale, l, joints);
    benchmark::DoNotOptimize(joints.data());
  }
}
BENCHMARK(BM_NetworksAndAssignment)->Arg(1)->Arg(5);

// Where the time of BM_NetworksAndAssignment goes: each network alone, run back to back so that
// its weights (labeller 45 KB, pose estimator 49 KB) stay in the 48 KB L1 data cache; together
// (94 KB) every frame reads them from L2. The sum of the two is what the pair would cost from L1.
static void BM_LabellerAlone(benchmark::State& state) {
  const Tracker tr(model(), TrackerConfig{});
  const auto& f = frames();
  const float scale = static_cast<float>(model().default_scale);
  size_t i = 0;
  float out[25];
  for (auto _ : state) {
    tr.labeller_only(f.tips_hand[i++ % f.tips_hand.size()], scale, out);
    benchmark::DoNotOptimize(out);
  }
}
BENCHMARK(BM_LabellerAlone);

static void BM_PoseAlone(benchmark::State& state) {
  const Tracker tr(model(), TrackerConfig{});
  const auto& f = frames();
  const float scale = static_cast<float>(model().default_scale);
  size_t i = 0;
  std::array<Eigen::Vector3f, 15> joints;
  for (auto _ : state) {
    tr.pose_only(f.tips_hand[i++ % f.tips_hand.size()], scale, joints);
    benchmark::DoNotOptimize(joints.data());
  }
}
BENCHMARK(BM_PoseAlone);

// The whole per-frame pipeline: hand frame, candidates, history, networks, back to the world.
// First arg 1: with the One Euro filter (--smooth); second: the labeller's orders. The joint
// centres run when the model has them.
static void BM_TrackerProcessFrame(benchmark::State& state) {
  TrackerConfig cfg = with_orders(state.range(1));
  cfg.smoothing = state.range(0) != 0;
  Tracker tr(model(), cfg);
  state.SetLabel(model().has_centres() ? "with joint centres" : "no joint centres in the model");
  const auto& f = frames();
  FrameOutput out;
  size_t i = 0;
  for (auto _ : state) {
    const FrameInput in = f.input(i++);
    tr.process(in, out);
    benchmark::DoNotOptimize(out.joints.data());
  }
}
BENCHMARK(BM_TrackerProcessFrame)->Args({0, 1})->Args({1, 1})->Args({0, 5});

// The same frames up to the labels only (Tracker::process_labels): what the first pass of
// whole-take labels, the lead of serve --label-lag and the side test run per frame.
static void BM_TrackerLabelsOnly(benchmark::State& state) {
  Tracker tr(model(), with_orders(state.range(0)));
  const auto& f = frames();
  FrameOutput out;
  size_t i = 0;
  for (auto _ : state) {
    const FrameInput in = f.input(i++);
    tr.process_labels(in, out);
    benchmark::DoNotOptimize(out.marker_of_finger.data());
  }
}
BENCHMARK(BM_TrackerLabelsOnly)->Arg(1)->Arg(5);

// The label filter alone on the steps the tracker gave for those frames: Arg 0 without the
// misled state (misled_cost 0, the filter until 2026-12-18), Arg 1 the default with it.
static void BM_LabelFilterUpdate(benchmark::State& state) {
  static const std::vector<LabelStep> steps = [] {
    Tracker tr(model(), TrackerConfig{});
    const auto& f = frames();
    FrameOutput out;
    std::vector<LabelStep> v;
    for (size_t i = 0; i < 4096; ++i) {
      tr.process_labels(f.input(i), out);
      v.push_back(tr.last_label_step());
    }
    return v;
  }();
  LabelModel m;
  if (state.range(0) == 0) m.misled_cost = 0;
  LabelFilter filter(m);
  size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(filter.update(steps[i++ % steps.size()]));
}
BENCHMARK(BM_LabelFilterUpdate)->Arg(0)->Arg(1);

// LibTorch's forward of the same two networks, one frame at a time (batch 1).
static void BM_LibTorchForwardBatch1(benchmark::State& state) {
  train::set_torch_threads(1);
  const auto& f = frames();
  const train::TorchNet labeller(model().labeller), pose(model().pose);  // built once, like the tracker
  Eigen::MatrixXf x(15, 1);
  size_t i = 0;
  for (auto _ : state) {
    const auto& tips = f.tips_hand[i++ % f.tips_hand.size()];
    for (int k = 0; k < 5; ++k) marker_to_features(tips[k].cast<double>(), model().default_scale, x.data() + 3 * k);
    auto a = labeller.forward(x);
    auto b = pose.forward(x);
    benchmark::DoNotOptimize(a.data());
    benchmark::DoNotOptimize(b.data());
  }
}
BENCHMARK(BM_LibTorchForwardBatch1);

// The batched networks on one core: time per frame of 64-frame calls. Arg: the labeller's orders.
static void BM_NetworksBatch64(benchmark::State& state) {
  const auto& f = frames();
  const Tracker tr(model(), with_orders(state.range(0)));
  const float scale = static_cast<float>(model().default_scale);
  constexpr int kChunk = 64;
  std::vector<std::array<Eigen::Vector3f, 5>> in(kChunk);
  std::vector<Labels> l(kChunk);
  std::vector<std::array<Eigen::Vector3f, 15>> joints(kChunk);
  size_t i = 0;
  for (auto _ : state) {
    for (int k = 0; k < kChunk; ++k) in[k] = f.tips_hand[(i + k) % f.tips_hand.size()];
    i += kChunk;
    tr.networks_batch(in.data(), kChunk, scale, l.data(), joints.data());
    benchmark::DoNotOptimize(joints.data());
  }
  state.counters["ns_per_frame"] = benchmark::Counter(static_cast<double>(state.iterations()) * kChunk, benchmark::Counter::kIsRate | benchmark::Counter::kInvert) ;
  state.SetLabel(Tracker::batch_instruction_set());
}
BENCHMARK(BM_NetworksBatch64)->Arg(1)->Arg(5);

// Frames per second with one tracker per core: body(tracker, thread, frames) runs on each.
template <class Body>
static void run_on_all_cores(benchmark::State& state, size_t per_thread, Body&& body) {
  const unsigned threads = std::max(1u, std::thread::hardware_concurrency());
  for (auto _ : state) {
    std::vector<std::thread> pool;
    for (unsigned t = 0; t < threads; ++t)
      pool.emplace_back([&, t] {
        const Tracker tr(model(), with_orders(state.range(0)));
        body(tr, t, per_thread);
      });
    for (auto& th : pool) th.join();
  }
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(threads * per_thread) * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["threads"] = threads;
}

// Batch solving, networks alone: frames per second on all cores (one tracker per thread),
// 64 frames per call as matrix products (Tracker::networks_batch).
static void BM_BatchNetworksAllCores(benchmark::State& state) {
  const auto& f = frames();
  const float scale = static_cast<float>(model().default_scale);
  run_on_all_cores(state, 256000, [&](const Tracker& tr, unsigned t, size_t n) {
    constexpr int kChunk = 64;
    std::vector<std::array<Eigen::Vector3f, 5>> in(kChunk);
    std::vector<Labels> l(kChunk);
    std::vector<std::array<Eigen::Vector3f, 15>> joints(kChunk);
    for (size_t i = 0; i < n; i += kChunk) {
      for (int k = 0; k < kChunk; ++k) in[k] = f.tips_hand[(i + k + t * 7919) % f.tips_hand.size()];
      tr.networks_batch(in.data(), kChunk, scale, l.data(), joints.data());
      benchmark::DoNotOptimize(joints.data());
    }
  });
  state.SetLabel(Tracker::batch_instruction_set());
}
BENCHMARK(BM_BatchNetworksAllCores)->Arg(1)->Arg(5)->Unit(benchmark::kMillisecond)->UseRealTime();

// The same, one frame per call (Tracker::networks), for comparison.
static void BM_OneAtATimeNetworksAllCores(benchmark::State& state) {
  const auto& f = frames();
  const float scale = static_cast<float>(model().default_scale);
  run_on_all_cores(state, 200000, [&](const Tracker& tr, unsigned t, size_t n) {
    std::array<Eigen::Vector3f, 15> joints;
    Labels l;
    for (size_t i = 0; i < n; ++i) {
      tr.networks(f.tips_hand[(i + t * 7919) % f.tips_hand.size()], scale, l, joints);
      benchmark::DoNotOptimize(joints.data());
    }
  });
}
BENCHMARK(BM_OneAtATimeNetworksAllCores)->Arg(1)->Arg(5)->Unit(benchmark::kMillisecond)->UseRealTime();

// Occlusion: the index tip hidden for 0.5 s out of every 1.5 s; error over the hidden frames
// against the error of the same frames tracked unoccluded (simulated take, ground truth).
static void BM_OcclusionError(benchmark::State& state) {
  sim::SynthOptions o;
  o.motion.seconds = 60;
  o.motion.seed = 77;
  o.population.side = Side::Right;  // a right hand (the tracker is told the side)
  o.capture.layout = Layout::Live5;
  o.capture.occlusion = 0;
  o.capture.ghosts = 0;
  const auto s = sim::synthesize(o);
  const auto& t = s.capture.take;
  const auto& truth = s.capture.truth.points;
  const auto& tip = truth.markers[*truth.find_marker("TM_Index_Tip")];
  const auto& pj = predicted_joints();
  auto hidden = [](size_t f) { return f >= 360 && (f % 360) >= 240; };
  double e_clean = 0, e_hidden = 0;
  size_t n = 0;
  for (auto _ : state) {
    e_clean = e_hidden = 0;
    n = 0;
    for (int pass = 0; pass < 2; ++pass) {
      Tracker tr(model(), TrackerConfig{});
      FrameOutput out;
      std::vector<float> buf;
      for (size_t f = 0; f < t.frames; ++f) {
        buf.clear();
        for (const auto& m : t.markers) {
          if (m.labelled || !finite(m.p[f])) continue;
          if (pass == 1 && hidden(f) && (m.p[f] - tip.p[f]).norm() < 0.01) continue;
          buf.insert(buf.end(), {float(m.p[f].x()), float(m.p[f].y()), float(m.p[f].z())});
        }
        FrameInput in{f / t.rate, true, t.rigid_bodies[0].world_T_body[f], buf.data(), static_cast<int>(buf.size() / 3)};
        tr.process(in, out);
        if (!hidden(f)) continue;
        double e = 0;
        for (int k = 0; k < 15; ++k)
          e += (out.joints[pj[k]].cast<double>() - truth.markers[*truth.find_marker("TM_" + joint_name(pj[k]))].p[f]).norm();
        (pass == 0 ? e_clean : e_hidden) += e / 15;
        n += pass == 0;
      }
    }
  }
  state.counters["unoccluded_mm"] = e_clean / n * 1000;
  state.counters["hidden_mm"] = e_hidden / n * 1000;
  state.counters["ratio"] = e_hidden / e_clean;
}
BENCHMARK(BM_OcclusionError)->Unit(benchmark::kMillisecond)->Iterations(1);
