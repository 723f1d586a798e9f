#include <pcl/cad_tracking/depth/depth_pyramid.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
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
downsampleDepthWithIds(const DepthFrame& fine, const ObjectIdImage& fine_ids, DepthFrame& coarse,
                       ObjectIdImage& coarse_ids, float depth_band_m)
{
  if (!(depth_band_m > 0.0f))
    throw std::invalid_argument("downsampleDepthWithIds: depth_band_m must be positive");
  if (fine.depth_m.size() != static_cast<std::size_t>(fine.width) * static_cast<std::size_t>(fine.height))
    throw std::invalid_argument("downsampleDepthWithIds: frame holds " + std::to_string(fine.depth_m.size()) +
                                " values for " + std::to_string(fine.width) + " x " + std::to_string(fine.height));
  if (fine_ids.width != fine.width || fine_ids.height != fine.height || fine_ids.id.size() != fine.depth_m.size())
    throw std::invalid_argument("downsampleDepthWithIds: the id image is " + std::to_string(fine_ids.width) + " x " +
                                std::to_string(fine_ids.height) + " but the depth frame " + std::to_string(fine.width) +
                                " x " + std::to_string(fine.height));
  const int width = fine.width / 2;
  const int height = fine.height / 2;
  resizeFrame(coarse, width, height);
  coarse_ids.resize(width, height);
  const float nan = std::numeric_limits<float>::quiet_NaN();
#ifdef _OPENMP
#pragma omp parallel for schedule(static) if (width * height > kParallelMinPixels)
#endif
  for (int v = 0; v < height; ++v) {
    const std::size_t row0 = static_cast<std::size_t>(2 * v) * static_cast<std::size_t>(fine.width);
    const std::size_t row1 = row0 + static_cast<std::size_t>(fine.width);
    for (int u = 0; u < width; ++u) {
      const std::size_t samples[4] = {
          row0 + 2 * static_cast<std::size_t>(u), row0 + 2 * static_cast<std::size_t>(u) + 1,
          row1 + 2 * static_cast<std::size_t>(u), row1 + 2 * static_cast<std::size_t>(u) + 1};
      float nearest_m = std::numeric_limits<float>::infinity();
      std::uint16_t owner = ObjectIdImage::kNone;
      for (const std::size_t i : samples) {
        const float depth_m = fine.depth_m[i];
        if (!isValidDepth(depth_m))
          continue;
        if (depth_m < nearest_m || (depth_m == nearest_m && fine_ids.id[i] < owner)) {
          nearest_m = depth_m;
          owner = fine_ids.id[i];
        }
      }
      if (!std::isfinite(nearest_m)) {
        coarse.at(u, v) = nan;
        coarse_ids.at(u, v) = ObjectIdImage::kNone;
        continue;
      }
      // The same sum in the same order as downsampleDepth(), so that a block of one object gives its float exactly.
      float sum_m = 0.0f;
      int count = 0;
      for (const std::size_t i : samples) {
        const float depth_m = fine.depth_m[i];
        if (isValidDepth(depth_m) && fine_ids.id[i] == owner && depth_m - nearest_m <= depth_band_m) {
          sum_m += depth_m;
          ++count;
        }
      }
      coarse.at(u, v) = sum_m / static_cast<float>(count);
      coarse_ids.at(u, v) = owner;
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

namespace {

/** The box radius of NormalEstimationOptions::smoothing_radius_px at level `l`: r / 2^l, and at least 1 on level 1
 * when full resolution takes its normals from there. */
int
smoothingRadiusAtLevel(int radius_px, int l, bool parent_normals)
{
  const int radius = radius_px >> l;
  return (parent_normals && l == 1) ? std::max(1, radius) : radius;
}

} // namespace

void
smoothDepthEdgeAware(const DepthFrame& depth, int radius_px, float max_depth_jump_ratio, DepthFrame& rows,
                     DepthFrame& smoothed)
{
  const int width = depth.width, height = depth.height;
  resizeFrame(rows, width, height);
  resizeFrame(smoothed, width, height);
  const bool parallel = static_cast<std::ptrdiff_t>(width) * height > kParallelMinPixels;
  // Both passes sum, for a block of pixels at once, one neighbour offset after the other (the offset loop outside, the
  // pixel loop inside, so that the inner loop vectorizes). A neighbour outside the band of the centre's depth is a
  // different surface and is left out, so that an edge is not blurred into its background; NaN neighbours fail the
  // band test, and a NaN (missing) centre stays NaN.
  constexpr int kBlock = 64;
  const auto pass = [&](const float* in, float* out, bool along_rows) {
#ifdef _OPENMP
#pragma omp parallel for schedule(static) if (parallel)
#endif
    for (int v = 0; v < height; ++v) {
      const float* centre = in + static_cast<std::ptrdiff_t>(v) * width;
      float* line_out = out + static_cast<std::ptrdiff_t>(v) * width;
      for (int u0 = 0; u0 < width; u0 += kBlock) {
        const int count = std::min(kBlock, width - u0);
        float sum_m[kBlock], used[kBlock], band_m[kBlock];
        for (int k = 0; k < count; ++k) {
          sum_m[k] = 0.0f;
          used[k] = 0.0f;
          band_m[k] = max_depth_jump_ratio * centre[u0 + k];
        }
        for (int d = -radius_px; d <= radius_px; ++d) {
          if (along_rows) {
            // Neighbours along the row; taps beyond the image's ends are skipped (the box is cut there).
            const int first = std::max(0, -(u0 + d)), last = std::min(count, width - (u0 + d));
            const float* neighbour = centre + u0 + d;
            for (int k = first; k < last; ++k) {
              const bool inside = std::abs(neighbour[k] - centre[u0 + k]) <= band_m[k];
              sum_m[k] += inside ? neighbour[k] : 0.0f;
              used[k] += inside ? 1.0f : 0.0f;
            }
          } else {
            if (v + d < 0 || v + d >= height)
              continue;
            const float* neighbour = in + static_cast<std::ptrdiff_t>(v + d) * width + u0;
            for (int k = 0; k < count; ++k) {
              const bool inside = std::abs(neighbour[k] - centre[u0 + k]) <= band_m[k];
              sum_m[k] += inside ? neighbour[k] : 0.0f;
              used[k] += inside ? 1.0f : 0.0f;
            }
          }
        }
        for (int k = 0; k < count; ++k)
          line_out[u0 + k] = used[k] > 0.0f ? sum_m[k] / used[k] : centre[u0 + k];
      }
    }
  };
  pass(depth.depth_m.data(), rows.depth_m.data(), true);
  pass(rows.depth_m.data(), smoothed.depth_m.data(), false);
}

void
DepthPyramid::build(const DepthFrame& depth, const CameraIntrinsics& intrinsics, const DepthPyramidOptions& options)
{
  build(depth, intrinsics, nullptr, options);
}

void
DepthPyramid::build(const DepthFrame& depth, const CameraIntrinsics& intrinsics, const ObjectIdImage* object_ids,
                    const DepthPyramidOptions& options)
{
  intrinsics.validate("DepthPyramid::build");
  if (depth.width != intrinsics.width || depth.height != intrinsics.height)
    throw std::invalid_argument("DepthPyramid::build: depth frame is " + std::to_string(depth.width) + " x " +
                                std::to_string(depth.height) + " but the intrinsics are for " +
                                std::to_string(intrinsics.width) + " x " + std::to_string(intrinsics.height));
  if (depth.depth_m.size() != static_cast<std::size_t>(depth.width) * static_cast<std::size_t>(depth.height))
    throw std::invalid_argument(
        "DepthPyramid::build: the depth frame holds " + std::to_string(depth.depth_m.size()) +
        " values, but its size " + std::to_string(depth.width) + " x " + std::to_string(depth.height) + " needs " +
        std::to_string(static_cast<std::size_t>(depth.width) * static_cast<std::size_t>(depth.height)));
  if (options.num_levels < 1 || options.num_levels > 16)
    throw std::invalid_argument("DepthPyramid::build: num_levels must be in [1, 16], got " +
                                std::to_string(options.num_levels));
  if ((depth.width >> (options.num_levels - 1)) < 1 || (depth.height >> (options.num_levels - 1)) < 1)
    throw std::invalid_argument("DepthPyramid::build: a " + std::to_string(depth.width) + " x " +
                                std::to_string(depth.height) + " frame has no level " +
                                std::to_string(options.num_levels - 1));
  if (!(options.downsample_depth_band_m > 0.0f))
    throw std::invalid_argument("DepthPyramid::build: downsample_depth_band_m must be positive");
  if (object_ids != nullptr && (object_ids->width != depth.width || object_ids->height != depth.height ||
                                object_ids->id.size() != depth.depth_m.size()))
    throw std::invalid_argument("DepthPyramid::build: the object id image is " + std::to_string(object_ids->width) +
                                " x " + std::to_string(object_ids->height) + " (" +
                                std::to_string(object_ids->id.size()) + " ids) but the depth frame " +
                                std::to_string(depth.width) + " x " + std::to_string(depth.height));
  normal_estimation_.setOptions(options.normals);

  // Growing only: shrinking would free the buffers that a later, deeper pyramid would need again.
  if (levels_.size() < static_cast<std::size_t>(options.num_levels))
    levels_.resize(static_cast<std::size_t>(options.num_levels));
  num_levels_ = options.num_levels;

  // Smoothed raw normals: full resolution takes level 1's (see NormalEstimationOptions::smoothing_radius_px).
  const bool parent_normals = options.normals.method == NormalEstimationMethod::CROSS_PRODUCT &&
                              options.normals.smoothing_radius_px > 0 && num_levels_ > 1;
  // The cross-product levels' PCL clouds, once their normals are final; cleared (capacity kept) when not wanted.
  const auto publishCloud = [&options](DepthPyramidLevel& level) {
    if (options.build_point_clouds)
      vertexNormalMapToPointCloud(level.maps, level.points_camera);
    else
      level.points_camera.clear();
  };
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
      if (object_ids != nullptr) {
        current.object_id.resize(depth.width, depth.height);
        const std::uint16_t* const ids_in = object_ids->id.data();
        std::uint16_t* const ids_out = current.object_id.id.data();
#ifdef _OPENMP
#pragma omp parallel for schedule(static) if (size > kParallelMinPixels)
#endif
        for (std::ptrdiff_t i = 0; i < size; ++i)
          ids_out[i] = isValidDepth(in[i]) ? ids_in[i] : ObjectIdImage::kNone;
      }
    } else if (object_ids != nullptr) {
      const DepthPyramidLevel& finer = levels_[static_cast<std::size_t>(l - 1)];
      downsampleDepthWithIds(finer.depth, finer.object_id, current.depth, current.object_id,
                             options.downsample_depth_band_m);
    } else {
      downsampleDepth(levels_[static_cast<std::size_t>(l - 1)].depth, current.depth, options.downsample_depth_band_m);
    }
    if (object_ids == nullptr) {
      // No ids this time: an empty image (its capacity kept for the next build with ids).
      current.object_id.width = current.object_id.height = 0;
      current.object_id.id.clear();
    }
    backProjectDepth(current.depth, current.intrinsics, current.maps);
    if (options.normals.method == NormalEstimationMethod::CROSS_PRODUCT) {
      if (l == 0 && parent_normals)
        continue; // from level 1's, below
      const int smoothing_radius_px = smoothingRadiusAtLevel(options.normals.smoothing_radius_px, l, parent_normals);
      if (smoothing_radius_px > 0) {
        smoothDepthEdgeAware(current.depth, smoothing_radius_px, options.normals.max_depth_jump_ratio, smoothing_rows_,
                             smoothed_depth_);
        backProjectDepth(smoothed_depth_, current.intrinsics, smoothed_maps_);
        computeCrossProductNormals(smoothed_maps_, options.normals.max_depth_jump_ratio,
                                   options.normals.max_crease_angle_deg);
        std::copy(smoothed_maps_.normal_x.begin(), smoothed_maps_.normal_x.end(), current.maps.normal_x.begin());
        std::copy(smoothed_maps_.normal_y.begin(), smoothed_maps_.normal_y.end(), current.maps.normal_y.begin());
        std::copy(smoothed_maps_.normal_z.begin(), smoothed_maps_.normal_z.end(), current.maps.normal_z.begin());
      } else {
        computeCrossProductNormals(current.maps, options.normals.max_depth_jump_ratio,
                                   options.normals.max_crease_angle_deg);
      }
      publishCloud(current);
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
  if (parent_normals) {
    // Each full-resolution pixel takes the normal of the level-1 pixel whose 2x2 block holds it (NaN where that has
    // none, or where the pixel itself has no point; the odd last column or row has no parent).
    DepthPyramidLevel& fine = levels_[0];
    const VertexNormalMap& coarse = levels_[1].maps;
    VertexNormalMap& maps = fine.maps;
    const int width = maps.width, height = maps.height;
#ifdef _OPENMP
#pragma omp parallel for schedule(static) if (static_cast <std::ptrdiff_t>(width) * height > kParallelMinPixels)
#endif
    for (int v = 0; v < height; ++v)
      for (int u = 0; u < width; ++u) {
        const std::size_t i =
            static_cast<std::size_t>(v) * static_cast<std::size_t>(width) + static_cast<std::size_t>(u);
        const int pu = u / 2, pv = v / 2;
        const bool has_parent = pu < coarse.width && pv < coarse.height && std::isfinite(maps.z_m[i]);
        const std::size_t j = has_parent ? static_cast<std::size_t>(pv) * static_cast<std::size_t>(coarse.width) +
                                               static_cast<std::size_t>(pu)
                                         : 0;
        const float nan = std::numeric_limits<float>::quiet_NaN();
        maps.normal_x[i] = has_parent ? coarse.normal_x[j] : nan;
        maps.normal_y[i] = has_parent ? coarse.normal_y[j] : nan;
        maps.normal_z[i] = has_parent ? coarse.normal_z[j] : nan;
      }
    publishCloud(fine);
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
