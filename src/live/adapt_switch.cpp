#include "fingertrack/live/adapt_switch.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "fingertrack/core/stream_time.h"
#include "fingertrack/core/topology.h"
#include "fingertrack/io/bundle.h"
#include "fingertrack/io/json_field.h"

namespace ft::live {

namespace {
// Frames whose fingertips the recording keeps: what `adapt` itself keeps of a take it labels.
constexpr uint32_t kUnsure = kFlagBodyLost | kFlagBodyJump | kFlagTipOccluded | kFlagLowConfidence | kFlagOutOfRange | kFlagNotInitialised |
                             kFlagFromHistory | kFlagAmbiguous;
constexpr double kMaxRate = 1000;  // what Motive streams at most for hands
}  // namespace

struct AdaptSwitch::Hand {
  // The recording: written by the frame thread until `recorded`, read by the worker after it.
  size_t cap = 0, n = 0, sure = 0;
  std::vector<float> tips;  // 15 per frame, NaN where the tracker was not sure
  std::vector<Pose> body;
  std::vector<uint8_t> valid;
  double last_time = kNaN, elapsed = 0;
  std::atomic<bool> recorded{false};
  std::atomic<double> recorded_s{0};
  // The switch.
  std::unique_ptr<Tracker> adapted;  // the worker's: built, then (after the swap) the old tracker to free
  std::atomic<Tracker*> incoming{nullptr};
  std::shared_ptr<JointRefiner> refiner;  // the worker's, published with incoming; after the swap the old one
  std::atomic<bool> swapped{false};
  std::atomic<int64_t> switched_frame{-1};
  bool failed = false;         // the worker's: its adaptation failed, the hand keeps its model
  bool swapped_local = false;  // the frame thread's
  double warm_last = kNaN, warm_elapsed = 0;
  FrameOutput warm_out;
};

AdaptSwitch::AdaptSwitch(AdaptSetup setup, std::vector<Side> sides, TrackerConfig tracker)
    : setup_(std::move(setup)), sides_(std::move(sides)), tracker_(tracker), models_(sides_.size()) {
  if (!(setup_.after_s > 0 && setup_.after_s <= 600)) throw std::invalid_argument("--adapt-after: seconds to record must lie in (0, 600]");
  if (!setup_.run) throw std::invalid_argument("serve: --adapt-after needs a way to run the adaptation");
  if (!(setup_.warm_s >= 0)) throw std::invalid_argument("serve: the adapted tracker's warm-up must not be negative");
  for (size_t k = 0; k < sides_.size(); ++k) {
    auto h = std::make_unique<Hand>();
    h->cap = static_cast<size_t>(std::ceil(setup_.after_s * kMaxRate)) + 1;
    h->tips.assign(15 * h->cap, std::numeric_limits<float>::quiet_NaN());
    h->body.assign(h->cap, Pose{});
    h->valid.assign(h->cap, 0);
    hands_.push_back(std::move(h));
  }
  message_ = "recording";
}

AdaptSwitch::~AdaptSwitch() { stop(); }

void AdaptSwitch::start() {
  if (!thread_.joinable()) thread_ = std::thread([this] { worker(); });
}

void AdaptSwitch::stop() {
  stopping_ = true;
  if (thread_.joinable()) thread_.join();
}

void AdaptSwitch::on_frame(size_t k, const FrameInput& in, int32_t frame, Tracker& current, FrameOutput& out) noexcept {
  std::shared_ptr<JointRefiner> none;  // empty: no allocation
  on_frame(k, in, frame, current, none, out);
}

void AdaptSwitch::on_frame(size_t k, const FrameInput& in, int32_t frame, Tracker& current, std::shared_ptr<JointRefiner>& refiner,
                           FrameOutput& out) noexcept {
  if (k >= hands_.size()) return;
  Hand& h = *hands_[k];
  if (!h.recorded.load(std::memory_order_relaxed)) {
    if (std::isnan(h.last_time) && in.body_valid) h.last_time = in.time;  // from the first frame with the rigid body
    if (!std::isnan(h.last_time)) {
      h.elapsed += stream_step(h.last_time, in.time);  // a jump (a replay looping, a pause) adds nothing
      h.last_time = in.time;
      if (h.n < h.cap) {
        const bool sure = in.body_valid && !(out.flags & kUnsure);
        float* t = h.tips.data() + 15 * h.n;
        bool all = sure;
        for (int f = 0; f < 5; ++f) {
          const int m = out.marker_of_finger[f];
          const bool ok = sure && m >= 0 && m < in.marker_count;
          all = all && ok;
          for (int a = 0; a < 3; ++a) t[3 * f + a] = ok ? in.markers[3 * m + a] : std::numeric_limits<float>::quiet_NaN();
        }
        h.body[h.n] = in.world_T_body;
        h.valid[h.n] = in.body_valid ? 1 : 0;
        h.sure += all ? 1 : 0;
        ++h.n;
      }
      h.recorded_s.store(h.elapsed, std::memory_order_relaxed);
      if (h.elapsed >= setup_.after_s || h.n >= h.cap) h.recorded.store(true, std::memory_order_release);
    }
  }
  if (h.swapped_local) return;
  Tracker* next = h.incoming.load(std::memory_order_acquire);
  if (!next) return;
  next->process(in, h.warm_out);
  if (!std::isnan(h.warm_last)) h.warm_elapsed += stream_step(h.warm_last, in.time);
  h.warm_last = in.time;
  if (h.warm_elapsed >= setup_.warm_s && !(h.warm_out.flags & kFlagNotInitialised)) {
    std::swap(current, *next);  // moves of two handles: *next is now the old tracker, for the worker to free
    refiner.swap(h.refiner);    // two pointers: the old refiner goes back with the old tracker, for the worker to free
    out = h.warm_out;
    h.swapped_local = true;
    h.switched_frame.store(frame, std::memory_order_relaxed);
    h.swapped.store(true, std::memory_order_release);
  }
}

int64_t AdaptSwitch::switched_at(size_t k) const noexcept {
  return k < hands_.size() ? hands_[k]->switched_frame.load(std::memory_order_relaxed) : -1;
}

Take AdaptSwitch::recorded_take(size_t k) const {
  if (k >= hands_.size()) throw std::out_of_range("no hand " + std::to_string(k));
  const Hand& h = *hands_[k];
  if (!h.recorded.load(std::memory_order_acquire)) throw std::logic_error("hand " + std::to_string(k) + " is still being recorded");
  Take t;
  t.frames = h.n;
  t.rate = h.n > 1 && h.elapsed > 0 ? static_cast<double>(h.n - 1) / h.elapsed : 240.0;
  if (const double r = std::round(t.rate); std::abs(t.rate - r) < 0.005 * r) t.rate = r;  // the stream's nominal rate
  t.source = "serve --adapt-after";
  t.meta["hand_side"] = std::string(side_name(sides_[k]));
  for (int f = 0; f < kFingers; ++f) {
    MarkerTrack m{joint_name(joint_index(f, kTipLevel)), true, TrackPoints(h.n)};
    for (size_t i = 0; i < h.n; ++i) {
      const float* p = h.tips.data() + 15 * i + 3 * f;
      if (std::isfinite(p[0])) m.p.set(i, Vec3(p[0], p[1], p[2]));
    }
    t.markers.push_back(std::move(m));
  }
  RigidBodyTrack b;
  b.name = "Hand";
  b.world_T_body.assign(h.body.begin(), h.body.begin() + static_cast<long>(h.n));
  b.valid.assign(h.valid.begin(), h.valid.begin() + static_cast<long>(h.n));
  b.mean_error.assign(h.n, kNaN);
  b.origin = "file";
  t.rigid_bodies.push_back(std::move(b));
  return t;
}

void AdaptSwitch::set_message(const std::string& m, bool error) {
  std::lock_guard lk(mu_);
  message_ = m;
  if (error) error_ = m;
}

void AdaptSwitch::worker() {
  auto log = [this](const std::string& line) {
    set_message(line);
    std::fprintf(stderr, "serve: %s\n", line.c_str());
  };
  const auto cancelled = [this] { return stopping_.load(); };
  auto all = [this](auto pred) {
    for (const auto& h : hands_)
      if (!pred(*h)) return false;
    return true;
  };
  while (!stopping_ && !all([](const Hand& h) { return h.recorded.load(std::memory_order_acquire); }))
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  if (stopping_) return;
  state_ = static_cast<int>(State::Adapting);
  for (size_t k = 0; k < hands_.size() && !stopping_; ++k) {
    Hand& h = *hands_[k];
    state_ = static_cast<int>(State::Adapting);
    const std::string side(side_name(sides_[k]));
    char b[160];
    std::snprintf(b, sizeof b, "adapt: the %s hand recorded (%.1f s, %zu frames, %zu with all five fingertips sure); adapting", side.c_str(),
                  h.elapsed, h.n, h.sure);
    log(b);
    std::string dir;
    try {
      if (h.sure == 0) throw std::runtime_error("no frame of the recording had all five fingertips sure");
      dir = setup_.run(recorded_take(k), sides_[k], k, log, cancelled);
      const auto bundle = read_bundle(dir);
      TrackerConfig tc = tracker_;
      tc.side = sides_[k];
      // adapt's calibration.json: the mounting and the scale of the hand it fitted.
      if (const std::string cal = dir + "/calibration.json"; std::filesystem::exists(cal)) {
        const auto c = read_calibration(cal);
        if (c.side && *c.side != sides_[k]) throw std::runtime_error(cal + ": fitted to a " + std::string(side_name(*c.side)) + " hand, not the " + side + " one");
        tc.hand_T_body = c.hand_T_body;
        if (c.scale > 0) tc.scale = c.scale;
      }
      h.adapted = std::make_unique<Tracker>(TrackerModel::load(bundle), tc);
      if (setup_.refiner) h.refiner = setup_.refiner(dir, sides_[k], tc.hand_T_body);
    } catch (const std::exception& e) {
      if (stopping_) return;
      // This hand serves on with its model; the other hands are still adapted.
      set_message(std::string("adapt: the ") + side + " hand: " + e.what() + "; serving on with the model it had", true);
      std::fprintf(stderr, "serve: adapt: the %s hand: %s; serving on with the model it had\n", side.c_str(), e.what());
      h.failed = true;
      continue;
    }
    {
      std::lock_guard lk(mu_);
      models_[k] = dir;
    }
    state_ = static_cast<int>(State::Warming);
    h.incoming.store(h.adapted.get(), std::memory_order_release);
    std::snprintf(b, sizeof b, "adapt: the %s hand's adapted model runs beside the old one for %.2f s, then takes over", side.c_str(), setup_.warm_s);
    log(b);
  }
  if (stopping_) return;
  while (!stopping_ && !all([](const Hand& h) { return h.failed || h.swapped.load(std::memory_order_acquire); }))
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  std::string done;
  for (size_t k = 0; k < hands_.size(); ++k) {
    Hand& h = *hands_[k];
    if (!h.swapped.load(std::memory_order_acquire)) continue;
    h.incoming.store(nullptr, std::memory_order_relaxed);
    h.adapted.reset();  // the tracker the hand had
    h.refiner.reset();  // and its refiner (if any)
    std::lock_guard lk(mu_);
    done += (done.empty() ? "" : ", ") + std::string(side_name(sides_[k])) + " at frame " + std::to_string(h.switched_frame.load()) + " (" + models_[k] + ")";
  }
  if (stopping_) return;
  if (done.empty()) {
    state_ = static_cast<int>(State::Failed);  // every hand failed: the message says why (the last)
    return;
  }
  state_ = static_cast<int>(State::Switched);
  log("adapt: switched to the adapted model: " + done);
}

std::string AdaptSwitch::status_json() const {
  static const char* names[] = {"recording", "adapting", "warming", "switched", "failed"};
  nlohmann::json j;
  j["after_s"] = setup_.after_s;
  j["state"] = names[state_.load()];
  auto rec = nlohmann::json::array(), sw = nlohmann::json::array();
  for (const auto& h : hands_) {
    rec.push_back(std::round(h->recorded_s.load() * 10) / 10);
    sw.push_back(h->switched_frame.load());
  }
  j["recorded_s"] = rec;
  j["switched_at_frame"] = sw;
  std::lock_guard lk(mu_);
  j["model"] = models_;
  j["message"] = message_;
  if (!error_.empty()) j["error"] = error_;
  return json_dump(j);
}

std::string AdaptSwitch::status_line() const {
  char b[96];
  switch (state()) {
    case State::Recording: {
      double least = setup_.after_s;
      for (const auto& h : hands_) least = std::min(least, h->recorded_s.load());
      std::snprintf(b, sizeof b, "adapt: recording %.1f of %.0f s", least, setup_.after_s);
      return b;
    }
    case State::Adapting: return "adapt: adapting";
    case State::Warming: return "adapt: warming up the adapted model";
    case State::Switched: return "adapt: on the adapted model";
    case State::Failed: return "adapt: failed (the model it had serves on)";
  }
  return "";
}

}  // namespace ft::live
