#include <pcl/cad_tracking/depth/depth_filters.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace pcl {
namespace cad_tracking {

namespace {

void
resizeFrame(DepthFrame& frame, int width, int height)
{
  frame.width = width;
  frame.height = height;
  frame.depth_m.resize(static_cast<std::size_t>(width) * static_cast<std::size_t>(height));
}

void
checkFrame(const DepthFrame& frame, const char* function)
{
  if (frame.width < 0 || frame.height < 0 ||
      frame.depth_m.size() != static_cast<std::size_t>(frame.width) * static_cast<std::size_t>(frame.height))
    throw std::invalid_argument(std::string(function) + ": frame holds " + std::to_string(frame.depth_m.size()) +
                                " values for " + std::to_string(frame.width) + " x " + std::to_string(frame.height));
}

} // namespace

void
bilateralFilterDepth(const DepthFrame& in, DepthFrame& out, float sigma_space_px, float sigma_depth_m, int radius_px)
{
  if (!(sigma_space_px > 0.0f) || !(sigma_depth_m > 0.0f))
    throw std::invalid_argument("bilateralFilterDepth: sigmas must be positive");
  if (radius_px < 0)
    throw std::invalid_argument("bilateralFilterDepth: radius_px must not be negative");
  if (&in == &out)
    throw std::invalid_argument("bilateralFilterDepth: out must not be in (the filter reads unfiltered neighbours)");
  checkFrame(in, "bilateralFilterDepth");
  resizeFrame(out, in.width, in.height);

  // Spatial weights once per call rather than one exp per tap; a 13 x 13 table is small enough for the stack.
  constexpr int max_table_radius_px = 15;
  const int table_side = 2 * radius_px + 1;
  float stack_table[(2 * max_table_radius_px + 1) * (2 * max_table_radius_px + 1)];
  std::vector<float> heap_table;
  float* spatial_weight = stack_table;
  if (radius_px > max_table_radius_px) {
    heap_table.resize(static_cast<std::size_t>(table_side) * static_cast<std::size_t>(table_side));
    spatial_weight = heap_table.data();
  }
  const float inv_two_sigma_space_sq = 1.0f / (2.0f * sigma_space_px * sigma_space_px);
  for (int dv = -radius_px; dv <= radius_px; ++dv)
    for (int du = -radius_px; du <= radius_px; ++du)
      spatial_weight[(dv + radius_px) * table_side + du + radius_px] =
          std::exp(-static_cast<float>(du * du + dv * dv) * inv_two_sigma_space_sq);

  const float inv_two_sigma_depth_sq = 1.0f / (2.0f * sigma_depth_m * sigma_depth_m);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  // Rows are independent (the output is a separate frame), so they run in parallel; each pixel's sums are the same.
#ifdef _OPENMP
#pragma omp parallel for schedule(dynamic, 8)
#endif
  for (int v = 0; v < in.height; ++v) {
    const int v_begin = std::max(0, v - radius_px);
    const int v_end = std::min(in.height - 1, v + radius_px);
    for (int u = 0; u < in.width; ++u) {
      const float centre_m = in.at(u, v);
      if (!std::isfinite(centre_m)) {
        out.at(u, v) = nan;
        continue;
      }
      const int u_begin = std::max(0, u - radius_px);
      const int u_end = std::min(in.width - 1, u + radius_px);
      float weighted_sum_m = 0.0f;
      float weight_sum = 0.0f;
      for (int qv = v_begin; qv <= v_end; ++qv) {
        const float* const in_row = &in.depth_m[static_cast<std::size_t>(qv) * static_cast<std::size_t>(in.width)];
        const float* const weight_row = spatial_weight + (qv - v + radius_px) * table_side + radius_px;
        for (int qu = u_begin; qu <= u_end; ++qu) {
          const float depth_m = in_row[qu];
          if (!std::isfinite(depth_m))
            continue;
          const float difference_m = depth_m - centre_m;
          const float weight = weight_row[qu - u] * std::exp(-difference_m * difference_m * inv_two_sigma_depth_sq);
          weighted_sum_m += weight * depth_m;
          weight_sum += weight;
        }
      }
      // The centre itself has weight 1, so weight_sum >= 1 and the division is safe.
      out.at(u, v) = weighted_sum_m / weight_sum;
    }
  }
}

DepthUndistorter::DepthUndistorter(const CameraIntrinsics& intrinsics)
{
  setIntrinsics(intrinsics);
}

void
DepthUndistorter::setIntrinsics(const CameraIntrinsics& intrinsics)
{
  intrinsics.validate("DepthUndistorter");
  intrinsics_ = intrinsics;
  const int width = intrinsics.width;
  const int height = intrinsics.height;
  source_index_.resize(static_cast<std::size_t>(width) * static_cast<std::size_t>(height));
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u) {
      const Eigen::Vector2d ideal_xy((u - intrinsics.cx) / intrinsics.fx, (v - intrinsics.cy) / intrinsics.fy);
      const Eigen::Vector2d distorted_xy = intrinsics.distortion.distort(ideal_xy);
      // Pixel centres at integers: the raw pixel nearest to x covers [x - 0.5, x + 0.5).
      const double raw_u = std::floor(intrinsics.fx * distorted_xy.x() + intrinsics.cx + 0.5);
      const double raw_v = std::floor(intrinsics.fy * distorted_xy.y() + intrinsics.cy + 0.5);
      std::int32_t index = -1;
      if (raw_u >= 0.0 && raw_u < width && raw_v >= 0.0 && raw_v < height)
        index = static_cast<std::int32_t>(raw_v) * width + static_cast<std::int32_t>(raw_u);
      source_index_[static_cast<std::size_t>(v) * static_cast<std::size_t>(width) + static_cast<std::size_t>(u)] =
          index;
    }
}

void
DepthUndistorter::undistort(const DepthFrame& raw, DepthFrame& undistorted) const
{
  if (source_index_.empty())
    throw std::invalid_argument("DepthUndistorter::undistort: no intrinsics set");
  if (&raw == &undistorted)
    throw std::invalid_argument("DepthUndistorter::undistort: output must not be the input");
  checkFrame(raw, "DepthUndistorter::undistort");
  if (raw.width != intrinsics_.width || raw.height != intrinsics_.height)
    throw std::invalid_argument("DepthUndistorter::undistort: frame is " + std::to_string(raw.width) + " x " +
                                std::to_string(raw.height) + " but the intrinsics are for " +
                                std::to_string(intrinsics_.width) + " x " + std::to_string(intrinsics_.height));
  resizeFrame(undistorted, raw.width, raw.height);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (std::size_t i = 0; i < source_index_.size(); ++i) {
    const std::int32_t source = source_index_[i];
    undistorted.depth_m[i] = source >= 0 ? raw.depth_m[static_cast<std::size_t>(source)] : nan;
  }
}

void
undistortDepth(const DepthFrame& raw, const CameraIntrinsics& intrinsics, DepthFrame& undistorted)
{
  const DepthUndistorter undistorter(intrinsics);
  undistorter.undistort(raw, undistorted);
}

} // namespace cad_tracking
} // namespace pcl
