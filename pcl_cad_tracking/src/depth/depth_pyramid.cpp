#include <pcl/cad_tracking/depth/depth_pyramid.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace pcl {
namespace cad_tracking {

namespace {

bool
isValidDepth(float depth_m)
{
  return std::isfinite(depth_m) && depth_m > 0.0f;
}

/** Resizes without touching the contents when the size is already right, so steady-state calls never allocate. */
void
resizeFrame(DepthFrame& frame, int width, int height)
{
  frame.width = width;
  frame.height = height;
  frame.depth_m.resize(static_cast<std::size_t>(width) * static_cast<std::size_t>(height));
}

/** Below this many pixels a level is done on one thread: starting the team would cost more than it saves. */
constexpr int kParallelMinPixels = 20000;

} // namespace

void
downsampleDepth(const DepthFrame& fine, DepthFrame& coarse, float depth_band_m)
{
  if (!(depth_band_m > 0.0f))
    throw std::invalid_argument("downsampleDepth: depth_band_m must be positive");
  if (fine.depth_m.size() != static_cast<std::size_t>(fine.width) * static_cast<std::size_t>(fine.height))
    throw std::invalid_argument("downsampleDepth: frame holds " + std::to_string(fine.depth_m.size()) + " values for " +
                                std::to_string(fine.width) + " x " + std::to_string(fine.height));
  const int width = fine.width / 2;
  const int height = fine.height / 2;
  resizeFrame(coarse, width, height);
  const float nan = std::numeric_limits<float>::quiet_NaN();
#ifdef _OPENMP
#pragma omp parallel for schedule(static) if (width * height > kParallelMinPixels)
#endif
  for (int v = 0; v < height; ++v) {
    const float* const row0 = &fine.depth_m[static_cast<std::size_t>(2 * v) * static_cast<std::size_t>(fine.width)];
    const float* const row1 = row0 + fine.width;
    for (int u = 0; u < width; ++u) {
      const float block[4] = {row0[2 * u], row0[2 * u + 1], row1[2 * u], row1[2 * u + 1]};
      float nearest_m = std::numeric_limits<float>::infinity();
      for (const float depth_m : block)
        if (isValidDepth(depth_m))
          nearest_m = std::min(nearest_m, depth_m);
      if (!std::isfinite(nearest_m)) {
        coarse.at(u, v) = nan;
        continue;
      }
      float sum_m = 0.0f;
      int count = 0;
      for (const float depth_m : block)
        if (isValidDepth(depth_m) && depth_m - nearest_m <= depth_band_m) {
          sum_m += depth_m;
          ++count;
        }
      coarse.at(u, v) = sum_m / static_cast<float>(count);
    }
  }
}

void
backProjectDepth(const DepthFrame& depth, const CameraIntrinsics& intrinsics,
                 pcl::PointCloud<pcl::PointNormal>& points_camera)
{
  if (depth.width != intrinsics.width || depth.height != intrinsics.height)
    throw std::invalid_argument("backProjectDepth: depth frame is " + std::to_string(depth.width) + " x " +
                                std::to_string(depth.height) + " but the intrinsics are for " +
                                std::to_string(intrinsics.width) + " x " + std::to_string(intrinsics.height));
  const std::size_t size = static_cast<std::size_t>(depth.width) * static_cast<std::size_t>(depth.height);
  if (points_camera.size() != size)
    points_camera.resize(size);
  points_camera.width = static_cast<std::uint32_t>(depth.width);
  points_camera.height = static_cast<std::uint32_t>(depth.height);
  points_camera.is_dense = false;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  // Double for the ray so that a principal point such as 319.5 is not rounded before the subtraction.
  const double inv_fx = 1.0 / intrinsics.fx;
  const double inv_fy = 1.0 / intrinsics.fy;
  for (int v = 0; v < depth.height; ++v) {
    const float ray_y = static_cast<float>((v - intrinsics.cy) * inv_fy);
    pcl::PointNormal* const row = &points_camera[static_cast<std::size_t>(v) * static_cast<std::size_t>(depth.width)];
    for (int u = 0; u < depth.width; ++u) {
      const float z = depth.at(u, v);
      pcl::PointNormal& point = row[u];
      if (isValidDepth(z)) {
        point.x = static_cast<float>((u - intrinsics.cx) * inv_fx) * z;
        point.y = ray_y * z;
        point.z = z;
      } else {
        point.x = point.y = point.z = nan;
        point.normal_x = point.normal_y = point.normal_z = nan;
        point.curvature = nan;
      }
    }
  }
}

void
backProjectDepth(const DepthFrame& depth, const CameraIntrinsics& intrinsics, VertexNormalMap& maps)
{
  if (depth.width != intrinsics.width || depth.height != intrinsics.height)
    throw std::invalid_argument("backProjectDepth: depth frame is " + std::to_string(depth.width) + " x " +
                                std::to_string(depth.height) + " but the intrinsics are for " +
                                std::to_string(intrinsics.width) + " x " + std::to_string(intrinsics.height));
  if (maps.width != depth.width || maps.height != depth.height || maps.x_m.size() != maps.size())
    maps.resize(depth.width, depth.height);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  // The same ray arithmetic as the cloud overload, so both give the same floats.
  const double inv_fx = 1.0 / intrinsics.fx;
  const double inv_fy = 1.0 / intrinsics.fy;
  const int width = depth.width;
  const int height = depth.height;
  std::size_t valid = 0;
#ifdef _OPENMP
#pragma omp parallel for schedule(static) reduction(+ : valid) if (width * height > kParallelMinPixels)
#endif
  for (int v = 0; v < height; ++v) {
    const float ray_y = static_cast<float>((v - intrinsics.cy) * inv_fy);
    const std::size_t row = static_cast<std::size_t>(v) * static_cast<std::size_t>(width);
    const float* const z_in = &depth.depth_m[row];
    float* const x = &maps.x_m[row];
    float* const y = &maps.y_m[row];
    float* const z = &maps.z_m[row];
    for (int u = 0; u < width; ++u) {
      const float depth_m = z_in[u];
      if (isValidDepth(depth_m)) {
        x[u] = static_cast<float>((u - intrinsics.cx) * inv_fx) * depth_m;
        y[u] = ray_y * depth_m;
        z[u] = depth_m;
        ++valid;
      } else {
        x[u] = y[u] = z[u] = nan;
      }
    }
  }
  maps.num_valid_points = valid;
}

void
vertexNormalMapToPointCloud(const VertexNormalMap& maps, pcl::PointCloud<pcl::PointNormal>& points_camera)
{
  if (points_camera.size() != maps.size())
    points_camera.resize(maps.size());
  points_camera.width = static_cast<std::uint32_t>(maps.width);
  points_camera.height = static_cast<std::uint32_t>(maps.height);
  points_camera.is_dense = false;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (std::size_t i = 0; i < maps.size(); ++i) {
    pcl::PointNormal& point = points_camera[i];
    point.x = maps.x_m[i];
    point.y = maps.y_m[i];
    point.z = maps.z_m[i];
    point.normal_x = maps.normal_x[i];
    point.normal_y = maps.normal_y[i];
    point.normal_z = maps.normal_z[i];
    point.curvature = nan;
  }
}

void
smoothDepthEdgeAware(const DepthFrame& depth, int radius_px, float max_depth_jump_ratio, DepthFrame& rows,
                     DepthFrame& smoothed)
{
  const int width = depth.width, height = depth.height;
  resizeFrame(rows, width, height);
  resizeFrame(smoothed, width, height);
  const bool parallel = static_cast<std::ptrdiff_t>(width) * height > kParallelMinPixels;
  // A neighbour outside the band of the centre's depth is a different surface and is left out, so that an edge is
  // not blurred into its background. NaN (missing) centres stay NaN; NaN neighbours fail the band test.
  const float* in = depth.depth_m.data();
  float* row_out = rows.depth_m.data();
#ifdef _OPENMP
#pragma omp parallel for schedule(static) if (parallel)
#endif
  for (int v = 0; v < height; ++v) {
    const float* line = in + static_cast<std::ptrdiff_t>(v) * width;
    float* out = row_out + static_cast<std::ptrdiff_t>(v) * width;
    for (int u = 0; u < width; ++u) {
      const float centre_m = line[u];
      const float band_m = max_depth_jump_ratio * centre_m;
      float sum_m = 0.0f;
      int used = 0;
      for (int d = std::max(0, u - radius_px); d <= std::min(width - 1, u + radius_px); ++d)
        if (std::abs(line[d] - centre_m) <= band_m) {
          sum_m += line[d];
          ++used;
        }
      out[u] = used > 0 ? sum_m / static_cast<float>(used) : centre_m;
    }
  }
  // The column pass walks whole rows (contiguous) for each neighbour row of the window, rather than down columns.
  const float* mid = rows.depth_m.data();
  float* out_all = smoothed.depth_m.data();
#ifdef _OPENMP
#pragma omp parallel for schedule(static) if (parallel)
#endif
  for (int v = 0; v < height; ++v) {
    const float* centre_row = mid + static_cast<std::ptrdiff_t>(v) * width;
    float* out = out_all + static_cast<std::ptrdiff_t>(v) * width;
    for (int u = 0; u < width; ++u) {
      const float centre_m = centre_row[u];
      const float band_m = max_depth_jump_ratio * centre_m;
      float sum_m = 0.0f;
      float used = 0.0f;
      for (int d = std::max(0, v - radius_px); d <= std::min(height - 1, v + radius_px); ++d) {
        const float z_m = mid[static_cast<std::ptrdiff_t>(d) * width + u];
        const bool inside = std::abs(z_m - centre_m) <= band_m;
        sum_m += inside ? z_m : 0.0f;
        used += inside ? 1.0f : 0.0f;
      }
      out[u] = used > 0.0f ? sum_m / used : centre_m;
    }
  }
}

void
DepthPyramid::build(const DepthFrame& depth, const CameraIntrinsics& intrinsics, const DepthPyramidOptions& options)
{
  intrinsics.validate("DepthPyramid::build");
  if (depth.width != intrinsics.width || depth.height != intrinsics.height ||
      depth.depth_m.size() != static_cast<std::size_t>(depth.width) * static_cast<std::size_t>(depth.height))
    throw std::invalid_argument("DepthPyramid::build: depth frame is " + std::to_string(depth.width) + " x " +
                                std::to_string(depth.height) + " but the intrinsics are for " +
                                std::to_string(intrinsics.width) + " x " + std::to_string(intrinsics.height));
  if (options.num_levels < 1 || options.num_levels > 16)
    throw std::invalid_argument("DepthPyramid::build: num_levels must be in [1, 16], got " +
                                std::to_string(options.num_levels));
  if ((depth.width >> (options.num_levels - 1)) < 1 || (depth.height >> (options.num_levels - 1)) < 1)
    throw std::invalid_argument("DepthPyramid::build: a " + std::to_string(depth.width) + " x " +
                                std::to_string(depth.height) + " frame has no level " +
                                std::to_string(options.num_levels - 1));
  if (!(options.downsample_depth_band_m > 0.0f))
    throw std::invalid_argument("DepthPyramid::build: downsample_depth_band_m must be positive");
  normal_estimation_.setOptions(options.normals);

  // Growing only: shrinking would free the buffers that a later, deeper pyramid would need again.
  if (levels_.size() < static_cast<std::size_t>(options.num_levels))
    levels_.resize(static_cast<std::size_t>(options.num_levels));
  num_levels_ = options.num_levels;

  for (int l = 0; l < num_levels_; ++l) {
    DepthPyramidLevel& current = levels_[static_cast<std::size_t>(l)];
    current.intrinsics = intrinsics.scaledToLevel(l);
    if (l == 0) {
      resizeFrame(current.depth, depth.width, depth.height);
      // Zero is the sensors' "no reading"; NaN is this project's, and every later stage tests only for NaN.
      const float* const in = depth.depth_m.data();
      float* const out = current.depth.depth_m.data();
      const std::ptrdiff_t size = static_cast<std::ptrdiff_t>(depth.depth_m.size());
#ifdef _OPENMP
#pragma omp parallel for schedule(static) if (size > kParallelMinPixels)
#endif
      for (std::ptrdiff_t i = 0; i < size; ++i)
        out[i] = isValidDepth(in[i]) ? in[i] : std::numeric_limits<float>::quiet_NaN();
    } else {
      downsampleDepth(levels_[static_cast<std::size_t>(l - 1)].depth, current.depth, options.downsample_depth_band_m);
    }
    backProjectDepth(current.depth, current.intrinsics, current.maps);
    const int smoothing_radius_px = static_cast<int>(options.normals.smoothing_radius_px) >> l;
    if (options.normals.method == NormalEstimationMethod::CROSS_PRODUCT && smoothing_radius_px > 0) {
      smoothDepthEdgeAware(current.depth, smoothing_radius_px, options.normals.max_depth_jump_ratio, smoothing_rows_,
                           smoothed_depth_);
      backProjectDepth(smoothed_depth_, current.intrinsics, smoothed_maps_);
      computeCrossProductNormals(smoothed_maps_, options.normals.max_depth_jump_ratio,
                                 options.normals.max_crease_angle_deg);
      std::copy(smoothed_maps_.normal_x.begin(), smoothed_maps_.normal_x.end(), current.maps.normal_x.begin());
      std::copy(smoothed_maps_.normal_y.begin(), smoothed_maps_.normal_y.end(), current.maps.normal_y.begin());
      std::copy(smoothed_maps_.normal_z.begin(), smoothed_maps_.normal_z.end(), current.maps.normal_z.begin());
      if (options.build_point_clouds)
        vertexNormalMapToPointCloud(current.maps, current.points_camera);
      else
        current.points_camera.clear();
    } else if (options.normals.method == NormalEstimationMethod::CROSS_PRODUCT) {
      computeCrossProductNormals(current.maps, options.normals.max_depth_jump_ratio,
                                 options.normals.max_crease_angle_deg);
      if (options.build_point_clouds)
        vertexNormalMapToPointCloud(current.maps, current.points_camera);
      else
        current.points_camera.clear(); // keeps its capacity
    } else {
      // PCL's integral-image estimators need the cloud; their normals (and curvature) are copied back to the maps.
      vertexNormalMapToPointCloud(current.maps, current.points_camera);
      normal_estimation_.compute(current.points_camera, l);
      for (std::size_t i = 0; i < current.maps.size(); ++i) {
        const pcl::PointNormal& point = current.points_camera[i];
        current.maps.normal_x[i] = point.normal_x;
        current.maps.normal_y[i] = point.normal_y;
        current.maps.normal_z[i] = point.normal_z;
      }
    }
  }
}

const DepthPyramidLevel&
DepthPyramid::level(int l) const
{
  if (l < 0 || l >= num_levels_)
    throw std::out_of_range("DepthPyramid::level: level " + std::to_string(l) + " of a pyramid with " +
                            std::to_string(num_levels_) + " levels");
  return levels_[static_cast<std::size_t>(l)];
}

} // namespace cad_tracking
} // namespace pcl
