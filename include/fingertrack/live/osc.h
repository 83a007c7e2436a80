// OSC output (liblo): each mocap frame as a few bundles under 1,472 bytes, the address scheme
// in docs/osc.md.
#pragma once
#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "fingertrack/core/geometry.h"
#include "fingertrack/runtime/tracker.h"

namespace ft::live {

/// One hand of a frame as it leaves the tracker.
struct HandState {
  Side side = Side::Right;  ///< the OSC address segment: "right" or "left"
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

struct OscConfig {
  std::string target;               ///< "HOST:PORT"
  std::vector<Side> hands;          ///< sides in the order frames carry them
  OscFrame frame = OscFrame::Motive;
  OscPoints points = OscPoints::Centres;
  int every = 1;                    ///< send every Nth frame (1: all); the others are skipped
  /// Largest datagram: 1,472 bytes is what an Ethernet or Wi-Fi MTU of 1,500 carries without
  /// IP fragmentation; a hand's messages are split into bundles by finger to stay under it.
  size_t max_datagram = 1472;
};

class OscSender {
 public:
  /// Throws std::invalid_argument for a malformed target, every < 1 or a max_datagram that
  /// cannot hold one finger's messages.
  explicit OscSender(OscConfig cfg);
  OscSender(const std::string& target, const std::vector<Side>& hands, OscFrame frame = OscFrame::Motive,
            OscPoints points = OscPoints::Centres);
  ~OscSender();
  OscSender(const OscSender&) = delete;
  OscSender& operator=(const OscSender&) = delete;
  /// Sends one frame (every Nth call, see OscConfig::every) as its bundles. The messages are
  /// built once; per frame only their arguments change. Returns false when the socket refused
  /// a datagram (counted in errors()).
  bool send(int32_t frame_number, double timestamp, const std::vector<HandState>& hands);
  /// Sends the first bundle to a loopback socket of the sender's own, and drains it: between
  /// frames of a busy-polling serve, this keeps the kernel's UDP send path in the caches.
  /// Nothing reaches the target; counted in warmed(), not in sent().
  void warm() noexcept;
  /// Bundles (datagrams) per frame and the largest one's size in bytes.
  size_t bundles_per_frame() const;
  size_t largest_bundle() const;
  uint64_t errors() const { return errors_.load(std::memory_order_relaxed); }
  uint64_t warmed() const { return warmed_.load(std::memory_order_relaxed); }
  uint64_t sent() const { return sent_.load(std::memory_order_relaxed); }      ///< bundles sent
  uint64_t frames() const { return frames_.load(std::memory_order_relaxed); }  ///< frames sent
  uint64_t skipped() const { return skipped_.load(std::memory_order_relaxed); }  ///< frames left out by every

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  // Written by the sending thread only, read by the status thread.
  static void bump(std::atomic<uint64_t>& c, uint64_t n = 1) noexcept { c.store(c.load(std::memory_order_relaxed) + n, std::memory_order_relaxed); }
  std::atomic<uint64_t> errors_{0}, sent_{0}, warmed_{0}, frames_{0}, skipped_{0};
};

}  // namespace ft::live
