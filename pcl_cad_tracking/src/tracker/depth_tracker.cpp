#include <pcl/cad_tracking/tracker/depth_tracker.h>

namespace pcl {
namespace cad_tracking {

TrackingReport
DepthTracker::track(const DepthFrame& raw_depth)
{
  TrackingReport report;
  track(raw_depth, report);
  return report;
}

} // namespace cad_tracking
} // namespace pcl
