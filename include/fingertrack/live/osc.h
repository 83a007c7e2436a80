// OSC output (liblo): one bundle per mocap frame, addresses documented in docs/live.md.
#pragma once
#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "fingertrack/geometry.h"
#include "fingertrack/tracker.h"

namespace ft::live {

/// One hand of a frame as it leaves the tracker.
struct HandState {
  std::string side = "right";  ///< "right" or "left": the OSC address segment
  bool body_valid = false;
  Pose world_T_body;
  FrameOutput out;
};

enum class OscFrame { Motive, Unity };
/// Which points the joint messages carry: joint centres where the model predicts them (what a
/// skeleton is driven with), else and with Markers the skin markers.
enum class OscPoints { Centres, Markers };
/// "motive" (right-handed, y up, as streamed) or "unity" (left-handed: x mirrored).
OscFrame parse_osc_frame(const std::string& s);

class OscSender {
 public:
  /// target "HOST:PORT"; hands are the sides in the order frames will carry them.
  /// Throws std::invalid_argument for a malformed target.
  OscSender(const std::string& target, const std::vector<std::string>& hands, OscFrame frame = OscFrame::Motive,
            OscPoints points = OscPoints::Centres);
  ~OscSender();
  OscSender(const OscSender&) = delete;
  OscSender& operator=(const OscSender&) = delete;
  /// Sends one bundle. The messages are built once; per frame only their arguments change.
  /// Returns false when the socket refused the datagram (counted in errors()).
  bool send(int32_t frame_number, double timestamp, const std::vector<HandState>& hands);
  /// Sends the last bundle to a loopback socket of the sender's own, and drains it: between
  /// frames of a busy-polling serve, this keeps the kernel's UDP send path in the caches.
  /// Nothing reaches the target; counted in warmed(), not in sent().
  void warm() noexcept;
  uint64_t errors() const { return errors_.load(std::memory_order_relaxed); }
  uint64_t warmed() const { return warmed_.load(std::memory_order_relaxed); }
  uint64_t sent() const { return sent_.load(std::memory_order_relaxed); }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  // Written by the sending thread only, read by the status thread.
  static void bump(std::atomic<uint64_t>& c) noexcept { c.store(c.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed); }
  std::atomic<uint64_t> errors_{0}, sent_{0}, warmed_{0};
};

}  // namespace ft::live
