#pragma once

// Shared by the benchmark programs: what they print about the machine and how they summarize timings.

#include <pcl/cad_tracking/camera/camera_intrinsics.h>
#include <pcl/cad_tracking/simulation/depth_sensor_model.h>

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

/** The names of every sensor preset, for checking a -sensor list ("ideal", "kinect_v1", ...). */
inline std::vector<std::string>
sensorPresetNames()
{
  std::vector<std::string> names;
  for (const DepthSensorPreset preset : allDepthSensorPresets())
    names.push_back(toString(preset));
  return names;
}

/** "a,b,,c" -> {"a", "b", "c"}: a -sequences list. */
inline std::vector<std::string>
splitCommaList(const std::string& list)
{
  std::vector<std::string> items;
  for (std::size_t begin = 0; begin <= list.size();) {
    const std::size_t end = std::min(list.find(',', begin), list.size());
    if (end > begin)
      items.push_back(list.substr(begin, end - begin));
    begin = end + 1;
  }
  return items;
}

} // namespace benchmark
} // namespace cad_tracking
} // namespace pcl
