#pragma once

// Stage timing for the library's reports (tracker stages, renderer timing, global pose search). Private to the library.

#include <chrono>

namespace pcl {
namespace cad_tracking {
namespace detail {

using TrackingClock = std::chrono::steady_clock;

/** Milliseconds of wall time since `start`. */
inline double
millisecondsSince(TrackingClock::time_point start)
{
  return std::chrono::duration<double, std::milli>(TrackingClock::now() - start).count();
}

} // namespace detail
} // namespace cad_tracking
} // namespace pcl
