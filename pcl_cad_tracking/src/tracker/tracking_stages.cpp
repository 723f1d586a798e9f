#include "tracking_stages.h"

#include <pcl/cad_tracking/registration/icp_settings.h>

#include <pcl/registration/correspondence_rejection_median_distance.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <vector>

namespace pcl {
namespace cad_tracking {
namespace detail {

namespace {

using Cloud = pcl::PointCloud<pcl::PointNormal>;

/** Non-owning views of a pyramid's clouds: the pyramid keeps its buffers from frame to frame, and ProjectiveIcp
 * only reads them during align(). */
std::vector<Cloud::ConstPtr>
levelClouds(const DepthPyramid& pyramid)
{
  std::vector<Cloud::ConstPtr> clouds;
  for (int l = 0; l < pyramid.numLevels(); ++l)
    clouds.emplace_back(std::shared_ptr<void>(), &pyramid.level(l).points_camera);
  return clouds;
}

} // namespace

TrackingStages::TrackingStages(const CameraIntrinsics& intrinsics, const TrackerOptions& options, const char* who)
    : options_(options)
{
  intrinsics.validate(who);
  intrinsics_ = intrinsics;
  raw_pyramid_options_.num_levels = static_cast<int>(options.icp.iterations_per_level.size());
  rendered_pyramid_options_.num_levels = raw_pyramid_options_.num_levels;
  if (options.raw_normal_smoothing_px < 0 || options.raw_normal_smoothing_px > 64)
    throw std::invalid_argument(std::string(who) + ": raw_normal_smoothing_px must be in [0, 64], got " +
                                std::to_string(options.raw_normal_smoothing_px));
  if (!(options.max_free_space_violation_ratio >= 0.0 && options.max_free_space_violation_ratio <= 1.0))
    throw std::invalid_argument(std::string(who) + ": max_free_space_violation_ratio must be in [0, 1], got " +
                                std::to_string(options.max_free_space_violation_ratio));
  raw_pyramid_options_.normals.smoothing_radius_px = options.raw_normal_smoothing_px;
  if (raw_pyramid_options_.num_levels < 1)
    throw std::invalid_argument(std::string(who) + ": icp.iterations_per_level must list at least one level");
  // The options' IcpSettings as they are, but for what the pyramid's depth and the back end decide: a one-level
  // pyramid runs max_iterations (IcpSettings' one rule), a shallower pyramid the first window entries, and the modular
  // path (use_fused_path = false) has no windows or point cap, so it runs the paper's plain projective association.
  IcpSettings icp_settings = options.icp;
  if (icp_settings.iterations_per_level.size() == 1)
    icp_settings.max_iterations = icp_settings.iterations_per_level.front();
  if (icp_settings.search_radius_px_per_level.size() > icp_settings.iterations_per_level.size())
    icp_settings.search_radius_px_per_level.resize(icp_settings.iterations_per_level.size());
  if (!options.use_fused_path) {
    icp_settings.search_radius_px_per_level.clear();
    icp_settings.max_source_points = 0;
  }
  icp_settings.validate(who); // names the field out of range
  icp_.setSettings(icp_settings);
  icp_.setTargetIntrinsics(intrinsics);
  icp_.setUseFusedPath(options.use_fused_path);
  // The trackers report a failed frame in TrackingReport; a console line per lost frame would only repeat it.
  icp_.setPrintFailures(false);
  if (options.median_rejection_factor > 0.0) {
    auto median = std::make_shared<pcl::registration::CorrespondenceRejectorMedianDistance>();
    median->setMedianFactor(options.median_rejection_factor);
    icp_.addCorrespondenceRejector(median);
  }
  in_place_ = icp_.fusedPathApplies();
  raw_pyramid_options_.build_point_clouds = !in_place_;
  rendered_pyramid_options_.build_point_clouds = !in_place_;
  if (options.raw_filter.undistort && !intrinsics.distortion.isZero())
    undistorter_.emplace(intrinsics);
}

void
TrackingStages::startReport(const Eigen::Isometry3d& camera_from_model, TrackingReport& report)
{
  report.tracked = false;
  report.state = TrackingState::lost;
  report.failure_reason.clear();
  report.free_space_violation_ratio = 0.0;
  report.model_inlier_ratio = 0.0;
  report.camera_from_model = camera_from_model;
  report.icp.valid = false;
  report.icp.failure_reason.clear();
  report.icp.levels.clear();
  report.icp.last_system_matrix.setZero();
  report.icp.last_system_vector.setZero();
  report.icp.last_constraints = PointToPlaneConstraints();
  report.times = StageTimes();
}

std::string
TrackingStages::sizeMismatch(const DepthFrame& raw_depth) const
{
  if (raw_depth.width != intrinsics_.width || raw_depth.height != intrinsics_.height)
    return "the frame is " + std::to_string(raw_depth.width) + " x " + std::to_string(raw_depth.height) +
           ", the intrinsics " + std::to_string(intrinsics_.width) + " x " + std::to_string(intrinsics_.height);
  // Width and height can be right while the values are not (a frame filled by hand or by a broken reader); the
  // pyramid would then refuse it with a message about sizes that agree.
  const std::size_t pixels = static_cast<std::size_t>(intrinsics_.width) * static_cast<std::size_t>(intrinsics_.height);
  if (raw_depth.depth_m.size() != pixels)
    return "the frame holds " + std::to_string(raw_depth.depth_m.size()) + " depth values, but its size " +
           std::to_string(raw_depth.width) + " x " + std::to_string(raw_depth.height) + " needs " +
           std::to_string(pixels);
  return std::string();
}

std::string
TrackingStages::nonFinitePose(const Eigen::Isometry3d& camera_from_model)
{
  if (camera_from_model.matrix().allFinite())
    return std::string();
  return "the pose to track from (camera_from_model) is not finite; was reset() given a NaN or infinite pose?";
}

const DepthFrame&
TrackingStages::preprocessRawFrame(const DepthFrame& raw_depth, DepthPyramid& pyramid)
{
  const DepthFrame* raw = &raw_depth;
  if (undistorter_) {
    undistorter_->undistort(*raw, undistorted_depth_);
    raw = &undistorted_depth_;
  }
  const DepthFrame& pinhole = *raw;
  if (options_.raw_filter.bilateral) {
    const RawDepthFilterOptions& filter = options_.raw_filter;
    bilateralFilterDepth(*raw, filtered_depth_, filter.bilateral_sigma_space_px, filter.bilateral_sigma_depth_m,
                         filter.bilateral_radius_px);
    raw = &filtered_depth_;
  }
  pyramid.build(*raw, intrinsics_, raw_pyramid_options_);
  return pinhole;
}

Eigen::Isometry3d
TrackingStages::align(const DepthPyramid& source, const DepthPyramid& target, TrackingReport& report)
{
  if (!in_place_ || !icp_.alignPyramidsInPlace(source, target)) {
    icp_.setInputSourcePyramid(levelClouds(source));
    icp_.setInputTargetPyramid(levelClouds(target));
    icp_.align(aligned_);
  }
  report.icp = icp_.getResult();
  Eigen::Isometry3d target_camera_from_source_camera;
  target_camera_from_source_camera.matrix() = icp_.getFinalTransformation().cast<double>();
  return target_camera_from_source_camera;
}

Eigen::Isometry3d
TrackingStages::align(const DepthPyramid& source, const DepthPyramid& target, const PixelOwnership& ownership,
                      TrackingReport& report, const Eigen::Isometry3d& guess_target_camera_from_source_camera)
{
  Eigen::Isometry3d target_camera_from_source_camera = Eigen::Isometry3d::Identity();
  const Eigen::Matrix4f guess = guess_target_camera_from_source_camera.matrix().cast<float>();
  if (!in_place_ || !icp_.alignPyramidsInPlace(source, target, ownership, guess)) {
    report.icp = ProjectiveIcpResult();
    report.icp.failure_reason = "several objects need the fused ICP path (TrackerOptions::use_fused_path)";
    return target_camera_from_source_camera;
  }
  report.icp = icp_.getResult();
  target_camera_from_source_camera.matrix() = icp_.getFinalTransformation().cast<double>();
  return target_camera_from_source_camera;
}

namespace {

/** The free-space test's count on `level`; every rendered pixel when `ids` is null, else only those of `object_id`. */
double
freeSpaceRatio(const DepthPyramid& source, const DepthPyramid& target,
               const Eigen::Isometry3d& target_camera_from_source_camera, int level, double tolerance_m,
               const std::uint16_t* ids, std::uint16_t object_id);

} // namespace

double
TrackingStages::freeSpaceViolationRatio(const DepthPyramid& source, const DepthPyramid& target,
                                        const Eigen::Isometry3d& target_camera_from_source_camera, int level,
                                        double tolerance_m)
{
  return freeSpaceRatio(source, target, target_camera_from_source_camera, level, tolerance_m, nullptr, 0);
}

double
TrackingStages::freeSpaceViolationRatio(const DepthPyramid& source, const DepthPyramid& target,
                                        const Eigen::Isometry3d& target_camera_from_source_camera, int level,
                                        double tolerance_m, std::uint16_t object_id)
{
  level = std::min(level, std::min(source.numLevels(), target.numLevels()) - 1);
  const ObjectIdImage& ids = target.level(level).object_id;
  if (ids.id.size() != target.level(level).maps.size())
    throw std::invalid_argument("TrackingStages::freeSpaceViolationRatio: the target pyramid has no object ids");
  return freeSpaceRatio(source, target, target_camera_from_source_camera, level, tolerance_m, ids.id.data(),
                        object_id);
}

namespace {

double
freeSpaceRatio(const DepthPyramid& source, const DepthPyramid& target,
               const Eigen::Isometry3d& target_camera_from_source_camera, int level, double tolerance_m,
               const std::uint16_t* ids, std::uint16_t object_id)
{
  level = std::min(level, std::min(source.numLevels(), target.numLevels()) - 1);
  const DepthPyramidLevel& raw = source.level(level);
  const DepthPyramidLevel& rendered = target.level(level);
  const CameraIntrinsics& k = rendered.intrinsics;
  const Eigen::Matrix3f rotation = target_camera_from_source_camera.linear().cast<float>();
  const Eigen::Vector3f translation = target_camera_from_source_camera.translation().cast<float>();
  const VertexNormalMap& points = raw.maps;
  const VertexNormalMap& model = rendered.maps;
  const std::ptrdiff_t size = static_cast<std::ptrdiff_t>(points.size());
  const int width = model.width, height = model.height;
  long agreeing = 0, behind = 0;
#ifdef _OPENMP
#pragma omp parallel for schedule(static) reduction(+ : agreeing, behind)
#endif
  for (std::ptrdiff_t i = 0; i < size; ++i) {
    const Eigen::Vector3f p(points.x_m[i], points.y_m[i], points.z_m[i]);
    if (!p.allFinite())
      continue;
    const Eigen::Vector3f q = rotation * p + translation;
    if (!(q.z() > 0.0f))
      continue;
    const Eigen::Vector2d pixel = k.project(q.cast<double>());
    const int u = static_cast<int>(std::floor(pixel.x() + 0.5)); // nearest pixel centre
    const int v = static_cast<int>(std::floor(pixel.y() + 0.5));
    if (u < 0 || v < 0 || u >= width || v >= height)
      continue;
    const std::size_t j = static_cast<std::size_t>(v) * static_cast<std::size_t>(width) + static_cast<std::size_t>(u);
    if (!std::isfinite(model.normal_z[j]) || (ids != nullptr && ids[j] != object_id))
      continue; // background, a depth edge of the model, or another object
    // Along the ray: the rendered point's depth scaled to this ray is close enough at these tolerances.
    const float tolerance = static_cast<float>(tolerance_m) + 0.01f * model.z_m[j];
    const float difference_m = q.z() - model.z_m[j];
    if (difference_m > tolerance)
      ++behind;
    else if (difference_m >= -tolerance)
      ++agreeing;
  }
  return agreeing + behind > 0 ? static_cast<double>(behind) / static_cast<double>(agreeing + behind) : 0.0;
}

} // namespace

double
TrackingStages::finestTargetInlierRatio(const ProjectiveIcpResult& icp)
{
  const ProjectiveIcpLevelReport* finest = icp.levels.empty() ? nullptr : &icp.levels.back();
  // Inliers of a subsampled source stand for source_stride points each.
  return finest && finest->valid_target > 0
             ? static_cast<double>(finest->inliers) * finest->source_stride / finest->valid_target
             : 0.0;
}

std::string
TrackingStages::lowInlierRatioMessage(double inlier_ratio, const char* target) const
{
  return "only " + std::to_string(static_cast<int>(100.0 * inlier_ratio)) + " % of " + target +
         " found a pair (minimum " + std::to_string(static_cast<int>(100.0 * options_.min_model_inlier_ratio)) +
         " %): lost, or converged to a wrong pose";
}

Eigen::Isometry3d
TrackingStages::composeIncrement(const Eigen::Isometry3d& previous_camera_from_current,
                                 const Eigen::Isometry3d& previous_camera_from_model)
{
  Eigen::Isometry3d camera_from_model = previous_camera_from_current.inverse() * previous_camera_from_model;
  camera_from_model.linear() = Eigen::Quaterniond(camera_from_model.linear()).normalized().toRotationMatrix();
  return camera_from_model;
}

} // namespace detail
} // namespace cad_tracking
} // namespace pcl
