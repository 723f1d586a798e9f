#pragma once

// Shared by the tests that run the trackers.

#include <pcl/cad_tracking/tracker/depth_tracker.h>

namespace pcl {
namespace cad_tracking {
namespace test {

/** The tracker's defaults with the software renderer: the same depth as VTK's, without a display. */
inline TrackerOptions
softwareRendering()
{
  TrackerOptions options;
  options.renderer_backend = DepthRendererBackend::SOFTWARE;
  return options;
}

} // namespace test
} // namespace cad_tracking
} // namespace pcl
