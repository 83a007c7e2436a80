// Test access to the live service's internals (not installed, not part of the API).
#pragma once
#include <mutex>

#include "fingertrack/live/service.h"

namespace ft::live::testing {

/// Holds the lock that /status, the viewer and the status line take, as a slow reader would:
/// the frame thread must go on meanwhile.
std::unique_lock<std::mutex> hold_status_lock(Service& s);

}  // namespace ft::live::testing
