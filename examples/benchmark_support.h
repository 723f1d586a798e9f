#pragma once

// Shared by the benchmark programs: what they print about the machine and how they summarize timings.

#include <pcl/cad_tracking/camera/camera_intrinsics.h>
#include <pcl/cad_tracking/tracker/depth_tracker.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <string>
#include <vector>

namespace pcl {
namespace cad_tracking {
namespace benchmark {

/** The CPU's model name as /proc/cpuinfo gives it, for labelling absolute times. */
inline std::string
cpuModel()
{
  std::ifstream cpuinfo("/proc/cpuinfo");
  std::string line;
  while (std::getline(cpuinfo, line))
    if (line.rfind("model name", 0) == 0)
      return line.substr(line.find(':') + 2);
  return "unknown CPU";
}

/** The 640 x 480 camera the benchmarks render with: a Kinect-like 525 px focal length, centred principal point. */
inline CameraIntrinsics
vgaIntrinsics()
{
  CameraIntrinsics intrinsics;
  intrinsics.fx = intrinsics.fy = 525.0;
  intrinsics.cx = 319.5;
  intrinsics.cy = 239.5;
  intrinsics.width = 640;
  intrinsics.height = 480;
  return intrinsics;
}

/** Nearest-rank percentile (fraction in [0, 1]); NaN for no values. */
inline double
percentile(std::vector<double> values, double fraction)
{
  if (values.empty())
    return std::nan("");
  std::sort(values.begin(), values.end());
  const std::size_t index = static_cast<std::size_t>(fraction * static_cast<double>(values.size() - 1) + 0.5);
  return values[std::min(index, values.size() - 1)];
}

/** The tracker as it was before the robustness issue, for before/after rows: the paper's projective association at
 * every level, raw normals differentiated as they are, Tukey's weighting at every level, every source point, frames
 * with an unconstrained direction dropped as degenerate, and no free-space test. */
inline void
configureBeforeRobustness(TrackerOptions& options)
{
  options.search_radius_px_per_level.assign(options.iterations_per_level.size(), 0);
  options.raw_normal_smoothing_px = 0;
  options.tukey_max_level = 1000;
  options.max_source_points = 0;
  options.hold_unconstrained_directions = false;
  options.max_free_space_violation_ratio = 1.0;
}

} // namespace benchmark
} // namespace cad_tracking
} // namespace pcl
