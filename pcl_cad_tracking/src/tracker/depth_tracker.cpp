#include <pcl/cad_tracking/tracker/depth_tracker.h>

#include <limits>

namespace pcl {
namespace cad_tracking {

void
disableRobustnessMeasures(TrackerOptions& options)
{
  options.search_radius_px_per_level.assign(options.iterations_per_level.size(), 0);
  options.raw_normal_smoothing_px = 0;
  options.tukey_max_level = std::numeric_limits<int>::max();
  options.max_source_points = 0;
  options.hold_unconstrained_directions = false;
  options.near_min_constrained_eigenvalue_ratio = -1.0;
  options.max_free_space_violation_ratio = 1.0;
}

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
