// The serve loop. The NatNet client's thread runs the whole per-frame path (decode, trackers,
// OSC); browsers get a snapshot at web_rate from a thread of their own, so JSON and
// WebSocket writes never sit between a frame's arrival and its OSC bundle.
#include "fingertrack/live/service.h"

#include "live/service_testing.h"

#include <sys/resource.h>

#include "fingertrack/live/adapt_switch.h"
#include "fingertrack/runtime/lagged_tracker.h"
#include "fingertrack/runtime/side.h"

#include <array>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>
#include <unistd.h>

#include "fingertrack/io/json_field.h"
#include "fingertrack/live/web.h"
#include "fingertrack/core/topology.h"

namespace ft::live {

namespace {
constexpr int kMaxMarkers = 256;
nlohmann::json flags_json(uint32_t f) {
  auto j = nlohmann::json::array();
  for (int b = 0; b < kTrackerFlags; ++b)
    if (f & (1u << b)) j.push_back(tracker_flag_name(b));
  return j;
}
double r4(double x) { return std::round(x * 1e4) / 1e4; }  // 0.1 mm is plenty for a viewer
}  // namespace

void LatencyHistogram::add(double us) noexcept {
  const int b = us < 0 ? 0 : us >= kBuckets ? kBuckets : static_cast<int>(us);
  ++b_[b];
  ++n_;
  if (us > max_) max_ = us;
}
double LatencyHistogram::percentile(double p) const {
  if (!n_) return 0;
  const uint64_t rank = static_cast<uint64_t>(std::ceil(p * static_cast<double>(n_)));
  uint64_t c = 0;
  for (int i = 0; i <= kBuckets; ++i) {
    c += b_[i];
    if (c >= std::max<uint64_t>(rank, 1)) return i == kBuckets ? max_ : i + 1.0;  // upper edge of the bucket
  }
  return max_;
}
void LatencyHistogram::clear() {
  b_.fill(0);
  n_ = 0;
  max_ = 0;
}

std::string solved_take_json(const Take& take, const std::string& name, double max_rate) {
  std::array<int, kJoints> track;
  track.fill(-1);
  int found = 0;
  for (size_t i = 0; i < take.markers.size(); ++i)
    if (const auto j = joint_from_label(take.markers[i].name); j && track[*j] < 0) track[*j] = static_cast<int>(i), ++found;
  if (found == 0) throw std::invalid_argument((take.source.empty() ? name : take.source) + ": no marker is labelled with a joint name (solve the take first)");
  const size_t step = std::max<size_t>(1, static_cast<size_t>(std::llround(take.rate / max_rate)));
  nlohmann::json j;
  j["name"] = name;
  const auto side = take.meta.find("hand_side");
  j["side"] = side != take.meta.end() ? side->second : "right";
  j["rate"] = take.rate / static_cast<double>(step);
  auto frames = nlohmann::json::array(), bodies = nlohmann::json::array();
  for (size_t f = 0; f < take.frames; f += step) {
    auto js = nlohmann::json::array();
    bool any = false;
    for (int k = 0; k < kJoints; ++k) {
      const Vec3 p = track[k] >= 0 ? take.markers[track[k]].p[f] : nan_vec();
      if (finite(p)) {
        js.push_back({r4(p.x()), r4(p.y()), r4(p.z())});
        any = true;
      } else {
        js.push_back({0, 0, 0});
      }
    }
    frames.push_back(any ? js : nlohmann::json(nullptr));
    if (!take.rigid_bodies.empty() && take.rigid_bodies[0].valid[f]) {
      const Pose& p = take.rigid_bodies[0].world_T_body[f];
      bodies.push_back({r4(p.t.x()), r4(p.t.y()), r4(p.t.z()), p.q.x(), p.q.y(), p.q.z(), p.q.w()});
    } else {
      bodies.push_back(nullptr);
    }
  }
  j["frames"] = frames;
  j["body"] = bodies;
  return json_dump(j);
}

double resident_mb() {
  std::ifstream in("/proc/self/statm");
  long pages = 0, rss = 0;
  in >> pages >> rss;
  return static_cast<double>(rss) * static_cast<double>(sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
}


struct Service::Impl {
  ServiceConfig cfg;
  std::vector<Tracker> trackers;         // label_lag_s == 0
  std::vector<LaggedTracker> lagged;     // label_lag_s > 0
  std::vector<HandState> hands;
  std::vector<int32_t> body_id;  // -1: not resolved yet
  std::vector<float> markers;
  live::natnet::Client client;
  std::unique_ptr<OscSender> osc;
  std::unique_ptr<WebServer> web;
  std::thread web_thread;
  std::atomic<bool> stopping{false};
  live::natnet::Clock::time_point started = live::natnet::Clock::now(), window_start = started;
  std::atomic<bool> from_replay{false};  // read by the frame thread outside the lock
  std::unique_ptr<AdaptSwitch> adapt;    // serve --adapt-after
  // How well each hand holds together (side.h): the frame thread's, and its latest median.
  std::vector<LiveBoneSpread> bones;
  struct BoneFigure {
    double spread = kNaN;
    int seconds = 0;  // stretches behind it (at most 30)
  };
  std::vector<BoneFigure> bones_now;

  mutable std::mutex mu;  // guards what follows
  LatencyHistogram all, window, network;
  uint64_t frames_out = 0, window_frames = 0;
  std::vector<HandState> snap_hands;
  std::vector<BoneFigure> snap_bones;
  std::vector<float> snap_markers;
  int32_t snap_frame = 0;
  double snap_time = 0;
  uint64_t snap_seq = 0;

  bool has_centres = false;

  // The frame thread's figures not yet in the histograms (it found the lock taken); only the
  // frame thread touches them, or stop() once it has ended.
  static constexpr size_t kPending = 4096;
  std::array<std::pair<double, double>, kPending> pending{};  // latency, network (NaN: unknown) in µs
  size_t pending_n = 0;
  uint64_t pending_lost = 0;  // frames whose latency could not be kept (lock held over 4,096 frames)
  uint64_t latency_unrecorded = 0;  // under mu: what pending_lost added up to
  /// Moves the pending figures into the histograms; mu must be held.
  void flush_pending() {
    for (size_t i = 0; i < pending_n; ++i) {
      all.add(pending[i].first);
      window.add(pending[i].first);
      if (!std::isnan(pending[i].second)) network.add(pending[i].second);
    }
    frames_out += pending_n + pending_lost;
    window_frames += pending_n + pending_lost;
    latency_unrecorded += pending_lost;
    pending_n = 0;
    pending_lost = 0;
  }

  Impl(ServiceConfig c, const ModelBundle& bundle) : cfg(std::move(c)), client(cfg.natnet), has_centres(bundle.has_centres()) {
    if (cfg.hands.empty()) throw std::invalid_argument("serve: no hand to track");
    const auto model = TrackerModel::load(bundle);  // one model, every hand's tracker on it
    for (const auto& h : cfg.hands) {
      TrackerConfig tc = cfg.tracker;
      tc.side = h.side;
      // Up to 1000 Hz for the lag's buffer (what Motive streams at most for hands).
      if (cfg.label_lag_s > 0) lagged.emplace_back(model, tc, cfg.label_lag_s, static_cast<int>(std::ceil(cfg.label_lag_s * 1000)) + 1, kMaxMarkers);
      else trackers.emplace_back(model, tc);
      HandState hs;
      hs.side = h.side;
      hands.push_back(hs);
    }
    if (cfg.adapt.after_s > 0) {
      if (cfg.label_lag_s > 0) throw std::invalid_argument("serve: --adapt-after and --label-lag together are not supported: choose one");
      std::vector<Side> sides;
      for (const auto& h : cfg.hands) sides.push_back(h.side);
      adapt = std::make_unique<AdaptSwitch>(cfg.adapt, sides, cfg.tracker);
    }
    body_id.assign(cfg.hands.size(), -1);
    bones.resize(cfg.hands.size());
    bones_now.assign(cfg.hands.size(), BoneFigure{});
    snap_bones = bones_now;
    markers.reserve(3 * kMaxMarkers);
    snap_markers.reserve(3 * kMaxMarkers);
    snap_hands = hands;
  }

  void resolve_bodies(const live::natnet::Frame& f) {
    const auto def = client.model_def();
    std::vector<int32_t> taken;
    for (size_t k = 0; k < cfg.hands.size(); ++k) {
      if (body_id[k] >= 0) continue;
      const std::string& want = cfg.hands[k].rigid_body;
      if (!want.empty()) {
        for (const auto& d : def.rigid_bodies)
          if (d.name == want || std::to_string(d.id) == want) body_id[k] = d.id;
        if (body_id[k] < 0)
          for (const auto& b : f.rigid_bodies)
            if (std::to_string(b.id) == want) body_id[k] = b.id;
      } else {
        // The k-th rigid body of the stream (model definitions first, else the frame's order).
        std::vector<int32_t> ids;
        for (const auto& d : def.rigid_bodies) ids.push_back(d.id);
        if (ids.empty())
          for (const auto& b : f.rigid_bodies) ids.push_back(b.id);
        if (k < ids.size()) body_id[k] = ids[k];
      }
    }
  }

  bool is_body(int id) const {
    for (int32_t b : body_id)
      if (b == id) return true;
    return false;
  }

  // The per-frame path, on the NatNet client's thread.
  void on_frame(const live::natnet::Frame& f, live::natnet::Clock::time_point received) {
    for (int32_t b : body_id)
      if (b < 0) {
        resolve_bodies(f);
        break;
      }
    markers.clear();
    // Unlabelled markers: model id 0 in the labelled list (or any model that is not one of
    // our rigid bodies); servers before 2.3 only have the legacy list.
    if (!f.labeled_markers.empty()) {
      for (const auto& m : f.labeled_markers) {
        if (m.model_id() != 0 && is_body(m.model_id())) continue;
        if (markers.size() >= 3 * kMaxMarkers) break;
        markers.insert(markers.end(), m.pos.begin(), m.pos.end());
      }
    } else {
      for (const auto& m : f.other_markers) {
        if (markers.size() >= 3 * kMaxMarkers) break;
        markers.insert(markers.end(), m.begin(), m.end());
      }
    }
    bool due = true;
    int32_t out_frame = f.frame_number;
    double out_time = f.timestamp;
    for (size_t k = 0; k < hands.size(); ++k) {
      HandState& h = hands[k];
      const live::natnet::RigidBody* rb = nullptr;
      for (const auto& b : f.rigid_bodies)
        if (b.id == body_id[k]) rb = &b;
      h.body_valid = rb && rb->tracking_valid();
      if (h.body_valid) {
        const Quat q = quat_from_xyzw(rb->q_xyzw[0], rb->q_xyzw[1], rb->q_xyzw[2], rb->q_xyzw[3]);
        if (q.norm() > 0.5 && std::isfinite(q.norm())) h.world_T_body = {q.normalized(), Vec3(rb->pos[0], rb->pos[1], rb->pos[2])};
        else h.body_valid = false;
      }
      const FrameInput in{f.timestamp, h.body_valid, h.world_T_body, markers.data(), static_cast<int>(markers.size() / 3)};
      if (lagged.empty()) {
        trackers[k].process(in, h.out);
        if (adapt) adapt->on_frame(k, in, f.frame_number, trackers[k], cfg.hands[k].refiner, h.out);
      } else {
        // The frame given out is the one the lag ago, with its rigid body, number and time.
        due = lagged[k].process(in, f.frame_number, h.out);
        if (due) {
          h.body_valid = lagged[k].lagged_body_valid();
          h.world_T_body = lagged[k].lagged_world_T_body();
          out_frame = static_cast<int32_t>(lagged[k].lagged_tag());
          out_time = lagged[k].lagged_time();
        }
      }
    }
    if (!due) return;  // still filling the lag
    for (size_t k = 0; k < hands.size(); ++k)
      if (bones[k].add(hands[k].out, out_time)) bones_now[k].spread = bones[k].median(&bones_now[k].seconds);  // once a second
    // The joints onto the person's hand, after the bones' check (which is of the networks' joints).
    for (size_t k = 0; k < hands.size(); ++k)
      if (JointRefiner* r = cfg.hands[k].refiner.get()) {
        if (hands[k].out.flags & kFlagNotInitialised) r->reset();
        else r->refine(hands[k].world_T_body, hands[k].out);
      }
    if (osc) osc->send(out_frame, out_time, hands);
    const auto sent = live::natnet::Clock::now();
    const double us = std::chrono::duration<double, std::micro>(sent - received).count();
    double net = kNaN;
    if (from_replay && f.stamp_transmit)  // the replay stamps frames with the machine's monotonic clock (ours)
      net = (static_cast<double>(std::chrono::duration_cast<std::chrono::nanoseconds>(received.time_since_epoch()).count()) -
             static_cast<double>(f.stamp_transmit)) / 1e3;
    // The frame thread never waits for the threads that read these (/status, the viewer, the
    // status line): while one holds the lock, the frame's figures wait here and go in with the
    // next frame that finds it free (the snapshot is simply the next frame's).
    if (pending_n < kPending) pending[pending_n++] = {us, net};
    else ++pending_lost;
    std::unique_lock lk(mu, std::try_to_lock);
    if (!lk.owns_lock()) return;
    flush_pending();
    // The snapshot other threads read (status, browsers): copies of fixed-size state.
    for (size_t k = 0; k < hands.size(); ++k) {
      snap_hands[k].body_valid = hands[k].body_valid;
      snap_hands[k].world_T_body = hands[k].world_T_body;
      snap_hands[k].out = hands[k].out;
    }
    std::copy(bones_now.begin(), bones_now.end(), snap_bones.begin());
    if (web) {
      if (lagged.empty()) snap_markers.assign(markers.begin(), markers.end());
      else snap_markers.assign(lagged[0].lagged_markers(), lagged[0].lagged_markers() + 3 * lagged[0].lagged_marker_count());
      snap_frame = out_frame;
      snap_time = out_time;
      ++snap_seq;
    }
  }

  // What the joint outputs (OSC, the viewer) carry.
  std::string points_name() const { return has_centres && cfg.osc_points == OscPoints::Centres ? "centres" : "markers"; }

  std::string hello() const {
    nlohmann::json j;
    j["type"] = "hello";
    auto names = nlohmann::json::array();
    for (int i = 0; i < kJoints; ++i) names.push_back(joint_name(i));
    j["joints"] = names;
    auto bones = nlohmann::json::array();
    for (int fi = 0; fi < kFingers; ++fi)
      for (int l = 0; l + 1 < kLevels; ++l) bones.push_back({joint_index(fi, l), joint_index(fi, l + 1)});
    // The palm: thumb base to the index MCP, and the MCPs across the knuckles.
    for (int fi = 0; fi + 1 < kFingers; ++fi) bones.push_back({joint_index(fi, 0), joint_index(fi + 1, 0)});
    j["bones"] = bones;
    auto fingers = nlohmann::json::array();
    for (int fi = 0; fi < kFingers; ++fi) fingers.push_back(std::string(finger_name(fi)));
    j["fingers"] = fingers;
    auto sides = nlohmann::json::array();
    for (const auto& h : cfg.hands) sides.push_back(side_name(h.side));
    j["hands"] = sides;
    j["points"] = points_name();
    j["version"] = "0.1.0";
    return json_dump(j);
  }

  void publish_loop() {
    uint64_t seen = 0;
    int tick = 0;
    std::vector<HandState> hs;
    std::vector<float> mk;
    const auto period = std::chrono::duration<double>(1.0 / std::max(1.0, cfg.web_rate));
    auto next = live::natnet::Clock::now();
    while (!stopping) {
      next += std::chrono::duration_cast<live::natnet::Clock::duration>(period);
      std::this_thread::sleep_until(next);
      try {
        publish_once(seen, tick, hs, mk);
      } catch (const std::exception& e) {
        // A thread that throws ends the process: log and go on with the next frame.
        std::fprintf(stderr, "serve: viewer update failed: %s\n", e.what());
      }
    }
  }

  void publish_once(uint64_t& seen, int& tick, std::vector<HandState>& hs, std::vector<float>& mk) {
    int32_t frame;
    double t;
    {
      std::lock_guard lk(mu);
      if (snap_seq == seen) return;
      seen = snap_seq;
      hs = snap_hands;
      mk = snap_markers;
      frame = snap_frame;
      t = snap_time;
    }
    nlohmann::json j;
    j["type"] = "frame";
    j["frame"] = frame;
    j["t"] = t;
    auto ha = nlohmann::json::array();
    for (const auto& h : hs) {
      nlohmann::json o;
      o["side"] = side_name(h.side);
      o["body"] = {{"p", {r4(h.world_T_body.t.x()), r4(h.world_T_body.t.y()), r4(h.world_T_body.t.z())}},
                   {"q", {h.world_T_body.q.x(), h.world_T_body.q.y(), h.world_T_body.q.z(), h.world_T_body.q.w()}},
                   {"valid", h.body_valid}};
      auto js = nlohmann::json::array();
      const bool centres = h.out.has_centres && cfg.osc_points == OscPoints::Centres;
      for (const auto& p : centres ? h.out.centres : h.out.joints) js.push_back({r4(p.x()), r4(p.y()), r4(p.z())});
      o["joints"] = js;
      o["confidence"] = h.out.confidence;
      o["flags"] = flags_json(h.out.flags);
      o["finger_flags"] = h.out.finger_flags;
      o["marker_of_finger"] = h.out.marker_of_finger;
      ha.push_back(o);
    }
    j["hands"] = ha;
    auto ma = nlohmann::json::array();
    for (size_t i = 0; i + 2 < mk.size(); i += 3) ma.push_back({r4(mk[i]), r4(mk[i + 1]), r4(mk[i + 2])});
    j["markers"] = ma;
    if (tick++ % 15 == 0) j["status"] = nlohmann::json::parse(status_json());
    web->publish(json_dump(j));
  }

  std::string status_json() const {
    const auto cs = client.stats();
    nlohmann::json j;
    std::lock_guard lk(mu);
    j["frames_in"] = cs.frames;
    j["frames_out"] = frames_out;
    j["latency_unrecorded"] = latency_unrecorded;  // frames out whose latency was not kept (the lock held over 4,096 frames)
    j["label_lag_ms"] = cfg.label_lag_s * 1000;
    // Dropped: frames of the server's stream that were not tracked (lost on the way, or out of
    // sequence); garbage and foreign datagrams are not frames of the stream and count apart.
    j["dropped"] = cs.missing_frames + cs.stale_frames;
    j["missing_frames"] = cs.missing_frames;
    j["stale_frames"] = cs.stale_frames;
    j["duplicate_frames"] = cs.duplicate_frames;
    j["resyncs"] = cs.resyncs;
    j["bad_packets"] = cs.bad_packets;
    j["foreign_packets"] = cs.foreign_packets;
    if (!cs.last_error.empty()) j["last_packet_error"] = cs.last_error;
    if (!cs.last_foreign.empty()) j["last_foreign_address"] = cs.last_foreign;
    const double up = std::chrono::duration<double>(live::natnet::Clock::now() - started).count();
    j["uptime_s"] = up;
    const double win = std::chrono::duration<double>(live::natnet::Clock::now() - window_start).count();
    j["rate_hz"] = win > 0 ? static_cast<double>(window_frames) / win : 0.0;
    j["latency_us"] = {{"what", "NatNet datagram read to OSC bundle sent"}, {"count", all.count()}, {"p50", all.percentile(0.5)},
                       {"p90", all.percentile(0.9)}, {"p99", all.percentile(0.99)}, {"p999", all.percentile(0.999)}, {"max", all.max_us()}};
    j["latency_window_us"] = {{"p50", window.percentile(0.5)}, {"p99", window.percentile(0.99)}, {"max", window.max_us()}};
    if (network.count())
      j["network_latency_us"] = {{"what", "replay's transmit stamp to datagram read"}, {"p50", network.percentile(0.5)}, {"p99", network.percentile(0.99)}, {"max", network.max_us()}};
    auto ha = nlohmann::json::array();
    for (size_t k = 0; k < hands.size(); ++k) {
      const auto& h = snap_hands[k];
      nlohmann::json o = {{"side", side_name(cfg.hands[k].side)}, {"rigid_body", body_id[k]}, {"confidence", h.out.confidence}, {"flags", flags_json(h.out.flags)}};
      // The median over the last 30 s of how much the bone lengths vary (side.h); a hand that
      // does not hold together over 10 s or more says the hand frame is probably off (the mounting).
      const auto& bf = snap_bones[k];
      o["bones_percent"] = std::isfinite(bf.spread) ? nlohmann::json(std::round(1000 * bf.spread) / 10) : nlohmann::json(nullptr);
      o["bones_seconds"] = bf.seconds;
      o["bones_hold_together"] = bones_hold_together(bf.spread, static_cast<size_t>(bf.seconds));
      ha.push_back(o);
    }
    j["hands"] = ha;
    if (osc)
      j["osc"] = {{"target", cfg.osc},
                  {"frames_sent", osc->frames()},
                  {"bundles_sent", osc->sent()},
                  {"frames_skipped", osc->skipped()},
                  {"every", cfg.osc_every},
                  {"bundles_per_frame", osc->bundles_per_frame()},
                  {"largest_bundle_bytes", osc->largest_bundle()},
                  {"errors", osc->errors()},
                  {"warm_sends", osc->warmed()},
                  {"points", points_name()}};
    j["viewers"] = web ? web->viewers() : 0;
    if (web) {
      const auto ws = web->stats();
      j["web"] = {{"requests", ws.requests},           {"connections", ws.connections},          {"refused_connections", ws.refused_connections},
                  {"refused_requests", ws.refused_requests}, {"refused_origins", ws.refused_origins}, {"oversized_messages", ws.oversized_messages}};
    }
    if (adapt) j["adapt"] = nlohmann::json::parse(adapt->status_json());
    j["rss_mb"] = resident_mb();
    const auto si = client.server_info();
    if (const auto ts = client.thread_setup(); !ts.empty()) j["thread"] = ts;
    // CPU: the frame thread's (what --spin keeps at 100 %) and the whole process's, over the uptime.
    {
      rusage ru{};
      getrusage(RUSAGE_SELF, &ru);
      const double proc = static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) + (ru.ru_utime.tv_usec + ru.ru_stime.tv_usec) * 1e-6;
      const double thr = client.thread_cpu_seconds();
      j["cpu"] = {{"frame_thread_s", thr}, {"frame_thread_percent", up > 0 ? 100 * thr / up : 0.0}, {"process_s", proc}, {"process_percent", up > 0 ? 100 * proc / up : 0.0},
                  {"mode", cfg.natnet.spin ? "spin" : cfg.natnet.wake_ahead_us > 0 ? "wake-ahead" : "sleep"}, {"missed_windows", client.missed_windows()}, {"cold_frames", client.cold_frames()}};
    }
    j["server"] = {{"app", si.app_name}, {"natnet", si.natnet.str()}, {"bitstream", client.stream_version().str()}, {"transport", client.transport() == live::natnet::Transport::Unicast ? "unicast" : "multicast"},
                   {"address", cfg.natnet.server}};
    return json_dump(j);
  }
};

Service::Service(ServiceConfig cfg, const ModelBundle& bundle) : impl_(std::make_unique<Impl>(std::move(cfg), bundle)) {}
Service::~Service() { stop(); }

void Service::start() {
  auto& m = *impl_;
  if (!m.cfg.osc.empty()) {
    std::vector<Side> sides;
    for (const auto& h : m.cfg.hands) sides.push_back(h.side);
    m.osc = std::make_unique<OscSender>(OscConfig{m.cfg.osc, sides, m.cfg.osc_frame, m.cfg.osc_points, m.cfg.osc_every, m.cfg.osc_max_bytes});
  }
  if (m.cfg.http_port >= 0) {
    WebConfig wc;
    wc.bind = m.cfg.http_bind;
    wc.port = static_cast<uint16_t>(m.cfg.http_port);
    wc.root = m.cfg.web_root;
    wc.solved = m.cfg.solved_json;
    wc.allow_origins = m.cfg.allow_origins;
    m.web = std::make_unique<WebServer>(wc, [&m] { return m.status_json(); }, m.hello());
    m.web->start();
  }
  if (m.cfg.use_natnet) {
    // While busy-polling, keep the networks and the kernel's UDP send path in the caches
    // between frames (Tracker::warm, OscSender::warm).
    live::natnet::IdleCallback warm;
    if ((m.cfg.natnet.spin || m.cfg.natnet.wake_ahead_us > 0) && m.cfg.natnet.idle_period_us > 0)
      warm = [&m] {
        for (const auto& t : m.trackers) t.warm();
        for (const auto& t : m.lagged) t.warm();
        if (m.osc) m.osc->warm();
      };
    m.client.start([&m](const live::natnet::Frame& f, live::natnet::Clock::time_point t) { m.on_frame(f, t); }, std::move(warm));
    if (m.adapt) m.adapt->start();
    {
      // Frames already flow: the frame thread reads this under the lock (ThreadSanitizer).
      const bool replay = m.client.server_info().app_name == "fingertrack replay";
      std::lock_guard lk(m.mu);
      m.from_replay = replay;
    }
  }
  {
    std::lock_guard lk(m.mu);  // the web server's threads read them in status_json
    m.started = m.window_start = live::natnet::Clock::now();
  }
  if (m.web) m.web_thread = std::thread([&m] { m.publish_loop(); });
}

void Service::stop() {
  auto& m = *impl_;
  m.stopping = true;
  m.client.stop();  // the frame thread has ended: what it kept aside goes in now
  if (m.adapt) m.adapt->stop();  // a running adaptation is cancelled
  {
    std::lock_guard lk(m.mu);
    m.flush_pending();
  }
  if (m.web_thread.joinable()) m.web_thread.join();
  if (m.web) m.web->stop();
}

std::string Service::status_json() const { return impl_->status_json(); }

std::unique_lock<std::mutex> testing::hold_status_lock(Service& s) { return std::unique_lock(s.impl_->mu); }

ServiceStatus Service::status() const {
  auto& m = *impl_;
  const auto cs = m.client.stats();
  ServiceStatus s;
  std::lock_guard lk(m.mu);
  s.frames_in = cs.frames;
  s.frames_out = m.frames_out;
  s.bad_packets = cs.bad_packets;
  s.missing_frames = cs.missing_frames;
  s.dropped = cs.missing_frames + cs.stale_frames;
  s.uptime_s = std::chrono::duration<double>(live::natnet::Clock::now() - m.started).count();
  s.p50_us = m.all.percentile(0.5);
  s.p99_us = m.all.percentile(0.99);
  s.max_us = m.all.max_us();
  s.rss_mb = resident_mb();
  return s;
}

std::string Service::status_line() {
  auto& m = *impl_;
  const auto cs = m.client.stats();
  char line[768];
  std::string conf;
  {
    std::lock_guard lk(m.mu);
    const double win = std::chrono::duration<double>(live::natnet::Clock::now() - m.window_start).count();
    for (size_t k = 0; k < m.hands.size(); ++k) {
      const auto& h = m.snap_hands[k];
      char b[160];
      char bn[48] = "";
      if (const auto& bf = m.snap_bones[k]; std::isfinite(bf.spread))
        std::snprintf(bn, sizeof bn, " bones %.1f %%%s", 100 * bf.spread, bones_hold_together(bf.spread, static_cast<size_t>(bf.seconds)) ? "" : " (mounting?)");
      std::snprintf(b, sizeof b, " | %s conf %.2f %.2f %.2f %.2f %.2f%s%s", side_name(m.cfg.hands[k].side).data(), h.out.confidence[0], h.out.confidence[1],
                    h.out.confidence[2], h.out.confidence[3], h.out.confidence[4], bn, h.out.flags & kFlagBodyLost ? " body lost" : "");
      conf += b;
    }
    std::snprintf(line, sizeof line, "frames in %llu out %llu dropped %llu | %.0f Hz | latency p50 %.0f us p99 %.0f us max %.0f us%s | rss %.1f MB",
                  static_cast<unsigned long long>(cs.frames), static_cast<unsigned long long>(m.frames_out),
                  static_cast<unsigned long long>(cs.missing_frames + cs.stale_frames), win > 0 ? m.window_frames / win : 0.0,
                  m.window.percentile(0.5), m.window.percentile(0.99), m.window.max_us(), conf.c_str(), resident_mb());
    if (m.adapt) std::snprintf(line + std::strlen(line), sizeof line - std::strlen(line), " | %s", m.adapt->status_line().c_str());
    m.window.clear();
    m.window_frames = 0;
    m.window_start = live::natnet::Clock::now();
  }
  return line;
}

std::string Service::thread_setup() const { return impl_->client.thread_setup(); }

uint16_t Service::http_port() const { return impl_->web ? impl_->web->port() : 0; }

}  // namespace ft::live
