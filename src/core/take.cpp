#include "fingertrack/take.h"

#include <cstdint>
#include <stdexcept>
#if defined(__linux__)
#if defined(__linux__)
#include <sys/mman.h>
#endif
#endif

#include "fingertrack/topology.h"

namespace ft {

void MarkerTrack::reserve(size_t frames) {
  p.reserve(frames);
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  // Only the whole 2 MB pages inside the buffer; a hint, ignored where THP is off.
  constexpr uintptr_t k2M = uintptr_t{2} << 20;
  const uintptr_t a = (reinterpret_cast<uintptr_t>(p.data()) + k2M - 1) & ~(k2M - 1);
  const uintptr_t e = (reinterpret_cast<uintptr_t>(p.data()) + p.capacity() * sizeof(Vec3)) & ~(k2M - 1);
  if (e > a) madvise(reinterpret_cast<void*>(a), e - a, MADV_HUGEPAGE);
#endif
}

size_t MarkerTrack::visible_frames() const {
  size_t n = 0;
  for (const auto& v : p) n += finite(v);
  return n;
}

size_t MarkerTrack::gap_count() const {
  size_t gaps = 0;
  bool seen = false, in_gap = false;
  for (const auto& v : p) {
    if (finite(v)) {
      if (seen && in_gap) ++gaps;
      seen = true;
      in_gap = false;
    } else {
      in_gap = true;
    }
  }
  return gaps;
}

size_t RigidBodyTrack::valid_frames() const {
  size_t n = 0;
  for (auto v : valid) n += v != 0;
  return n;
}

std::optional<size_t> Take::find_marker(std::string_view name) const {
  for (size_t i = 0; i < markers.size(); ++i)
    if (iequals(strip_prefix(markers[i].name), strip_prefix(name))) return i;
  return std::nullopt;
}

std::optional<size_t> Take::find_rigid_body(std::string_view name) const {
  for (size_t i = 0; i < rigid_bodies.size(); ++i)
    if (iequals(rigid_bodies[i].name, name)) return i;
  return std::nullopt;
}

void Take::check_consistent() const {
  for (const auto& m : markers)
    if (m.p.size() != frames)
      throw std::logic_error("marker '" + m.name + "' has " + std::to_string(m.p.size()) + " frames, take has " +
                             std::to_string(frames));
  for (const auto& r : rigid_bodies)
    if (r.world_T_body.size() != frames || r.valid.size() != frames || r.mean_error.size() != frames)
      throw std::logic_error("rigid body '" + r.name + "' has tracks of the wrong length");
}

}  // namespace ft
