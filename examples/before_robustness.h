#pragma once

// The tracker as it was before the robustness measures, for the benchmarks and tests that compare against it
// (pcl_cad_benchmark_before_robustness, pcl_cad_benchmark_basin, pcl_cad_benchmark_simulated, test_robust_tracking).
// Not library API: no user needs a worse tracker, only the before/after comparisons in docs/ACCURACY.md.

#include <pcl/cad_tracking/tracker/depth_tracker.h>

#include <limits>

namespace pcl {
namespace cad_tracking {
namespace benchmark {

/** \brief Switches off the robustness measures in `options`, leaving the rest as it is: the paper's projective
 * association at every level, raw normals differentiated as they are, Tukey's weighting at every level, every source
 * point, frames with an unconstrained direction dropped as degenerate, no free-space test. */
inline void
disableRobustnessMeasures(TrackerOptions& options)
{
  options.icp.search_radius_px_per_level.assign(options.icp.iterations_per_level.size(), 0);
  options.raw_normal_smoothing_px = 0;
  options.icp.tukey_max_level = std::numeric_limits<int>::max();
  options.icp.max_source_points = 0;
  options.icp.hold_unconstrained_directions = false;
  options.icp.near_min_reciprocal_condition = -1.0;
  options.max_free_space_violation_ratio = 1.0;
}

} // namespace benchmark
} // namespace cad_tracking
} // namespace pcl
