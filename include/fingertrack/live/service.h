// fingertrack serve: NatNet frames in, one tracker per hand, OSC and the browser hand out,
// with latency, drop and memory figures for the status endpoint and the terminal.
#pragma once
#include <array>
#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "fingertrack/io/bundle.h"
#include "fingertrack/live/natnet_net.h"
#include "fingertrack/live/osc.h"
#include "fingertrack/runtime/tracker.h"

namespace ft::live {

/// Latency histogram with 1 µs buckets up to 20 ms (one overflow bucket). Adding is O(1)
/// and allocation-free; percentiles are exact to the microsecond.
class LatencyHistogram {
 public:
  static constexpr int kBuckets = 20000;
  void add(double us) noexcept;
  double percentile(double p) const;  ///< p in [0, 1]; 0 when empty
  double max_us() const { return max_; }
  uint64_t count() const { return n_; }
  void clear();

 private:
  std::array<uint64_t, kBuckets + 1> b_{};
  uint64_t n_ = 0;
  double max_ = 0;
};

/// What the frame thread does to a hand's output after its tracker: serve fits an adapted
/// model's joints onto the person's hand with one (sim::KinematicFit, given by the CLI so that
/// live does not depend on the simulator). Called on the frame thread only: noexcept and
/// allocation-free.
class JointRefiner {
 public:
  virtual ~JointRefiner() = default;
  /// out: the tracker's output of a frame it solved (world); world_T_body: the hand's rigid
  /// body then (the refiner knows its own mounting).
  virtual void refine(const Pose& world_T_body, FrameOutput& out) noexcept = 0;
  /// Forgets the last frame (the tracker solved none).
  virtual void reset() noexcept = 0;
};

struct HandSetup {
  Side side = Side::Right;
  std::string rigid_body;      ///< name or numeric id; empty: the i-th rigid body of the stream
  std::shared_ptr<JointRefiner> refiner = nullptr;  ///< optional: the joints fitted onto the person's hand
};

/// serve --adapt-after: each hand's first seconds, recorded live, go to `fingertrack adapt`
/// (which the CLI runs as a process of its own: no LibTorch here), and the hand's tracker moves
/// to the adapted model between two frames, after running beside the old one for warm_s.
struct AdaptSetup {
  double after_s = 0;  ///< > 0: record this many seconds of each hand, from its first frame with the rigid body
  double warm_s = 0.5; ///< the adapted tracker runs beside the old one this long before it takes over
  /// Adapts one hand on its recorded take (the fingertips the live tracker was sure of,
  /// labelled <Finger>_Tip, and the rigid body "Hand"); returns the adapted model's directory,
  /// throws with the reason. Called on a thread of its own, one hand after another; log takes
  /// lines for the terminal; cancelled() turns true when the service stops.
  std::function<std::string(const Take& take, Side side, size_t hand, const std::function<void(const std::string&)>& log,
                            const std::function<bool()>& cancelled)>
      run;
  /// Optional: the refiner of an adapted model (its hand.json), built on the worker thread beside
  /// the adapted tracker and swapped in with it; hand_T_body: the mounting that tracker got (the
  /// model's calibration.json). Returning null (or none given): the networks' joints.
  std::function<std::shared_ptr<JointRefiner>(const std::string& model_dir, Side side, const Pose& hand_T_body)> refiner;
};

struct ServiceConfig {
  bool use_natnet = true;  ///< false: only the web server (viewing a solved take)
  live::natnet::ClientConfig natnet;
  std::vector<HandSetup> hands{HandSetup{}};
  TrackerConfig tracker;  ///< mounting, scale, smoothing; side comes from the hand
  /// > 0: labels with this fixed lag (s): each frame goes out that much later, labelled with
  /// what the frames after it said (LaggedTracker); 0: live labels, no lag.
  double label_lag_s = 0;
  std::string osc;        ///< HOST:PORT; empty: no OSC
  OscFrame osc_frame = OscFrame::Motive;
  OscPoints osc_points = OscPoints::Centres;  ///< centres where the model has them
  int osc_every = 1;      ///< OSC: every Nth frame
  size_t osc_max_bytes = 1472;  ///< OSC: largest datagram
  std::string http_bind = "127.0.0.1";
  int http_port = 8080;  ///< < 0: no web server; 0: any free port
  std::string web_root;  ///< directory with index.html and dist/
  double web_rate = 60;  ///< frames per second pushed to browsers
  std::string solved_json;  ///< a solved take for the viewer's scrubber (see solved_take_json)
  std::vector<std::string> allow_origins;  ///< origins besides the server's own whose pages may open the WebSocket
  AdaptSetup adapt;  ///< serve --adapt-after (off unless adapt.after_s > 0)
};

/// Counters and figures of a running service; status_json() renders them.
struct ServiceStatus {
  uint64_t frames_in = 0, frames_out = 0, bad_packets = 0, missing_frames = 0;
  uint64_t dropped = 0;  ///< frames of the stream not tracked: missing + stale (see ClientStats)
  double uptime_s = 0, rate_hz = 0, rss_mb = 0;
  double p50_us = 0, p99_us = 0, max_us = 0;
};

class Service;
namespace testing {
std::unique_lock<std::mutex> hold_status_lock(Service& s);  // src/live/service_testing.h
}

class Service {
 public:
  Service(ServiceConfig cfg, const ModelBundle& bundle);
  ~Service();
  Service(const Service&) = delete;
  Service& operator=(const Service&) = delete;
  /// Connects to the NatNet server and starts the outputs; throws when any of them cannot start.
  void start();
  void stop();
  /// Everything /status serves, as one JSON object.
  std::string status_json() const;
  /// The one-line summary printed every second.
  std::string status_line();
  ServiceStatus status() const;
  uint16_t http_port() const;
  /// The NatNet thread's affinity/priority outcome ("" when none was asked for).
  std::string thread_setup() const;

 private:
  friend std::unique_lock<std::mutex> testing::hold_status_lock(Service& s);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// A solved take (20 joints labelled, e.g. from `fingertrack solve`) as the viewer's JSON:
/// {name, side, rate, frames: [[20 x [x,y,z]] | null], body: [[x,y,z,qx,qy,qz,qw] | null]},
/// decimated to at most max_rate frames per second. Throws when no joint is labelled.
std::string solved_take_json(const Take& take, const std::string& name, double max_rate = 60);

/// Resident set size of this process in MiB (/proc/self/statm).
double resident_mb();

}  // namespace ft::live
