#include <pcl/cad_tracking/tracker/depth_tracker.h>

#include <limits>

namespace pcl {
namespace cad_tracking {

const char*
trackingStateName(TrackingState state)
{
  switch (state) {
  case TrackingState::tracking:
    return "tracking";
  case TrackingState::uncertain:
    return "uncertain";
  case TrackingState::lost:
    return "lost";
  }
  return "lost";
}

TrackingReport
DepthTracker::track(const DepthFrame& raw_depth)
{
  TrackingReport report;
  track(raw_depth, report);
  return report;
}

} // namespace cad_tracking
} // namespace pcl
