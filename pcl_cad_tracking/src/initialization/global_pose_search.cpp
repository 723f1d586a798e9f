// GCC 12 reports -Warray-bounds inside Eigen's SSE loads when it inlines PCL's FPFH and RANSAC templates (the false
// positive pcl_cad_benchmark_basin.cpp also silences); our own code is checked with it everywhere else.
#pragma GCC diagnostic ignored "-Warray-bounds"
#include <pcl/cad_tracking/depth/depth_pyramid.h>
#include <pcl/cad_tracking/initialization/global_pose_search.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/tracker/cad_model_tracker.h>

#include "../common/elapsed_time.h"

#include <pcl/features/fpfh_omp.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/sample_consensus_prerejective.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace pcl {
namespace cad_tracking {

namespace {

using Cloud = pcl::PointCloud<pcl::PointNormal>;
using Features = pcl::PointCloud<pcl::FPFHSignature33>;
using Clock = detail::TrackingClock;
using detail::millisecondsSince;

/** Appends the points of `map` that have a point and a normal, mapped by `model_from_camera` (points and normals). */
void
appendPoints(const VertexNormalMap& map, const Eigen::Isometry3f& model_from_camera, Cloud& cloud)
{
  const Eigen::Matrix3f rotation = model_from_camera.linear();
  for (std::size_t i = 0; i < map.size(); ++i) {
    const Eigen::Vector3f p(map.x_m[i], map.y_m[i], map.z_m[i]);
    const Eigen::Vector3f n(map.normal_x[i], map.normal_y[i], map.normal_z[i]);
    if (!p.allFinite() || !n.allFinite())
      continue;
    const Eigen::Vector3f q = model_from_camera * p;
    const Eigen::Vector3f m = rotation * n;
    pcl::PointNormal point;
    point.x = q.x(), point.y = q.y(), point.z = q.z();
    point.normal_x = m.x(), point.normal_y = m.y(), point.normal_z = m.z();
    point.curvature = 0.0f;
    cloud.push_back(point);
  }
}

/** Voxel-grid average (points and normals), normals made unit again; drops voxels whose normals cancelled. */
Cloud::Ptr
voxelize(const Cloud::Ptr& cloud, double voxel_m)
{
  Cloud::Ptr averaged(new Cloud);
  if (cloud->empty())
    return averaged;
  pcl::VoxelGrid<pcl::PointNormal> grid;
  grid.setInputCloud(cloud);
  const float leaf = static_cast<float>(voxel_m);
  grid.setLeafSize(leaf, leaf, leaf);
  grid.setDownsampleAllData(true);
  grid.filter(*averaged);
  Cloud::Ptr kept(new Cloud);
  kept->reserve(averaged->size());
  for (pcl::PointNormal point : *averaged) {
    Eigen::Vector3f n(point.normal_x, point.normal_y, point.normal_z);
    const float length = n.norm();
    if (!(length > 0.5f)) // normals of one voxel disagreeing by more than 120 deg: an edge, no normal
      continue;
    n /= length;
    point.normal_x = n.x(), point.normal_y = n.y(), point.normal_z = n.z();
    kept->push_back(point);
  }
  return kept;
}

/** FPFH of every point of `cloud`; points whose histogram is not finite (no neighbours) are removed from both. */
Features::Ptr
describe(Cloud::Ptr& cloud, double radius_m, int num_threads)
{
  Features::Ptr features(new Features);
  if (cloud->empty())
    return features;
  pcl::FPFHEstimationOMP<pcl::PointNormal, pcl::PointNormal, pcl::FPFHSignature33> estimation;
  estimation.setNumberOfThreads(static_cast<unsigned int>(std::max(0, num_threads)));
  estimation.setInputCloud(cloud);
  estimation.setInputNormals(cloud);
  estimation.setRadiusSearch(radius_m);
  estimation.compute(*features);
  Cloud::Ptr kept_points(new Cloud);
  Features::Ptr kept_features(new Features);
  for (std::size_t i = 0; i < features->size(); ++i) {
    const pcl::FPFHSignature33& feature = (*features)[i];
    bool finite = true;
    float sum = 0.0f;
    for (const float bin : feature.histogram) {
      finite = finite && std::isfinite(bin);
      sum += bin;
    }
    if (!finite || !(sum > 0.0f))
      continue;
    kept_points->push_back((*cloud)[i]);
    kept_features->push_back(feature);
  }
  cloud = kept_points;
  return kept_features;
}

/** Directions on the unit sphere, evenly spread (a Fibonacci lattice). */
std::vector<Eigen::Vector3d>
sphereDirections(int count)
{
  std::vector<Eigen::Vector3d> directions;
  const double golden_angle = M_PI * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < count; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / count;
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    const double phi = golden_angle * i;
    directions.emplace_back(r * std::cos(phi), r * std::sin(phi), z);
  }
  return directions;
}

/** camera_from_model of a camera at `centre + distance * direction` looking at `centre` (x right, y down, z forward). */
Eigen::Isometry3d
lookAt(const Eigen::Vector3d& centre, const Eigen::Vector3d& direction, double distance_m)
{
  const Eigen::Vector3d z = -direction.normalized();
  const Eigen::Vector3d helper = std::abs(z.y()) < 0.9 ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitX();
  const Eigen::Vector3d x = helper.cross(z).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d model_from_camera_rotation;
  model_from_camera_rotation << x, y, z;
  Eigen::Isometry3d model_from_camera = Eigen::Isometry3d::Identity();
  model_from_camera.linear() = model_from_camera_rotation;
  model_from_camera.translation() = centre + distance_m * direction.normalized();
  return model_from_camera.inverse();
}

void
checkOptions(const GlobalPoseSearchOptions& o)
{
  const auto require = [](bool ok, const std::string& what) {
    if (!ok)
      throw std::invalid_argument("GlobalPoseSearch: " + what);
  };
  require(o.voxel_fraction_of_diameter > 0.0 && o.voxel_fraction_of_diameter <= 0.5,
          "voxel_fraction_of_diameter must be in (0, 0.5]");
  require(o.feature_radius_voxels >= 1.0 && o.feature_radius_voxels <= 50.0, "feature_radius_voxels must be in [1, 50]");
  require(o.num_model_views >= 1 && o.num_model_views <= 1000, "num_model_views must be in [1, 1000]");
  require(o.ransac_iterations >= 1 && o.ransac_iterations <= 10000000, "ransac_iterations must be in [1, 1e7]");
  require(o.ransac_samples >= 3 && o.ransac_samples <= 10, "ransac_samples must be in [3, 10]");
  require(o.correspondence_randomness >= 1 && o.correspondence_randomness <= 100,
          "correspondence_randomness must be in [1, 100]");
  require(o.similarity_threshold >= 0.0f && o.similarity_threshold < 1.0f, "similarity_threshold must be in [0, 1)");
  require(o.inlier_distance_voxels > 0.0 && o.inlier_distance_voxels <= 20.0,
          "inlier_distance_voxels must be in (0, 20]");
  require(o.inlier_fraction > 0.0f && o.inlier_fraction <= 1.0f, "inlier_fraction must be in (0, 1]");
  require(o.max_attempts >= 1 && o.max_attempts <= 1000, "max_attempts must be in [1, 1000]");
  require(o.max_time_ms > 0.0, "max_time_ms must be positive");
  require(o.refinement_steps >= 1 && o.refinement_steps <= 100, "refinement_steps must be in [1, 100]");
  require(o.max_last_step_m > 0.0, "max_last_step_m must be positive");
  require(o.depth_agreement_tolerance_m > 0.0, "depth_agreement_tolerance_m must be positive");
  require(o.min_depth_agreement >= 0.0 && o.min_depth_agreement <= 1.0, "min_depth_agreement must be in [0, 1]");
  require(o.silhouette_offset_px >= 1 && o.silhouette_offset_px <= 64, "silhouette_offset_px must be in [1, 64]");
  require(o.silhouette_tolerance_m > 0.0, "silhouette_tolerance_m must be positive");
  require(o.min_silhouette_agreement >= 0.0 && o.min_silhouette_agreement <= 1.0,
          "min_silhouette_agreement must be in [0, 1]");
}

/** Of the pixels where the model rendered at the pose has depth, the fraction where the frame has depth within
 * `tolerance_m` of it: the model's visible surface explained by the frame (missing raw depth counts against). */
double
depthAgreement(const DepthFrame& raw, const DepthFrame& rendered, double tolerance_m)
{
  std::size_t on_model = 0, agree = 0;
  for (std::size_t i = 0; i < rendered.depth_m.size() && i < raw.depth_m.size(); ++i) {
    const float r = raw.depth_m[i], m = rendered.depth_m[i];
    if (!std::isfinite(m))
      continue;
    ++on_model;
    agree += std::isfinite(r) && std::abs(r - m) <= tolerance_m ? 1 : 0;
  }
  return on_model > 0 ? static_cast<double>(agree) / static_cast<double>(on_model) : 0.0;
}

/** Whether the frame shows the render's silhouette: for each rendered pixel next to one without the model (4-
 * neighbours), the raw depth `offset_px` beyond it in that direction either is missing or lies more than
 * `tolerance_m` behind the model's edge (background: the silhouette is real), lies within `tolerance_m` of it (the
 * surface goes on: the silhouette is not in the data), or is nearer (an occluder: no evidence). Returns
 * supported / (supported + contradicted), 0 without evidence. A model pose that a larger surface explains (a cube
 * put into the support plane) has its silhouette contradicted all round; at the true pose only the contact with the
 * support is. */
double
silhouetteAgreement(const DepthFrame& raw, const DepthFrame& rendered, int offset_px, double tolerance_m)
{
  const int width = rendered.width, height = rendered.height;
  std::size_t supported = 0, contradicted = 0;
  const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u) {
      const float edge_m = rendered.depth_m[static_cast<std::size_t>(v) * width + u];
      if (!std::isfinite(edge_m))
        continue;
      for (int k = 0; k < 4; ++k) {
        const int nu = u + du[k], nv = v + dv[k];
        if (nu < 0 || nu >= width || nv < 0 || nv >= height ||
            std::isfinite(rendered.depth_m[static_cast<std::size_t>(nv) * width + nu]))
          continue;
        const int qu = u + offset_px * du[k], qv = v + offset_px * dv[k];
        if (qu < 0 || qu >= width || qv < 0 || qv >= height)
          continue; // the image ends: no evidence
        const float beyond_m = raw.depth_m[static_cast<std::size_t>(qv) * width + qu];
        if (!std::isfinite(beyond_m) || beyond_m > edge_m + tolerance_m)
          ++supported;
        else if (beyond_m >= edge_m - tolerance_m)
          ++contradicted;
      }
    }
  const std::size_t evidence = supported + contradicted;
  return evidence > 0 ? static_cast<double>(supported) / static_cast<double>(evidence) : 0.0;
}

} // namespace

struct GlobalPoseSearch::Impl
{
  Impl(const TriangleMesh& model, const CameraIntrinsics& k, const TrackerOptions& tracker_options,
       const GlobalPoseSearchOptions& o)
      : intrinsics(k)
      , options(o)
      , tracker(model, k, tracker_options)
      , num_threads(tracker_options.num_threads)
  {}

  CameraIntrinsics intrinsics;
  GlobalPoseSearchOptions options;
  CadModelTracker tracker; // refinement and verification
  int num_threads;
  double voxel_m = 0.0;
  Cloud::Ptr model_cloud;
  Features::Ptr model_features;
  DepthPyramidOptions raw_pyramid_options;
  DepthPyramid raw_pyramid;
  DepthFrame rendered; // the model at a refined hypothesis, for the depth agreement
};

GlobalPoseSearch::GlobalPoseSearch(const TriangleMesh& model, const CameraIntrinsics& intrinsics,
                                   const TrackerOptions& tracker_options, const GlobalPoseSearchOptions& options)
{
  checkOptions(options);
  intrinsics.validate("GlobalPoseSearch");
  Eigen::Vector3f min_m, max_m;
  if (model.empty() || !model.bounds(min_m, max_m))
    throw std::invalid_argument("GlobalPoseSearch: the model has no triangles");
  const double diameter_m = (max_m - min_m).cast<double>().norm();
  if (!(diameter_m > 1e-4 && std::isfinite(diameter_m)))
    throw std::invalid_argument("GlobalPoseSearch: the model's extent is degenerate or not finite");
  impl_.reset(new Impl(model, intrinsics, tracker_options, options));
  Impl& s = *impl_;
  s.voxel_m = options.voxel_fraction_of_diameter * diameter_m;

  // The raw frame's points and normals as the tracker makes them (its smoothing), at level 1: the voxel is coarser
  // than a level-1 pixel for any object a camera can track, and level 1 costs a quarter of full resolution.
  s.raw_pyramid_options = DepthPyramidOptions::forRawDepth();
  s.raw_pyramid_options.num_levels = 2;
  s.raw_pyramid_options.normals.smoothing_radius_px = tracker_options.raw_normal_smoothing_px;
  s.raw_pyramid_options.build_point_clouds = false;

  // Offline views: the model alone, from a sphere of directions, at a distance where it fills most of the image.
  const Eigen::Vector3d centre = 0.5 * (min_m + max_m).cast<double>();
  const double radius_m = 0.5 * diameter_m;
  const double half_fov_rad = std::atan(std::min(0.5 * intrinsics.width / intrinsics.fx, 0.5 * intrinsics.height /
                                                                                              intrinsics.fy));
  const double distance_m = std::max(1.1 * radius_m / std::sin(half_fov_rad), radius_m + 0.05);
  DepthRenderer renderer(DepthRendererBackend::SOFTWARE);
  renderer.setModel(model);
  renderer.setIntrinsics(intrinsics);
  DepthPyramidOptions view_options = DepthPyramidOptions::forRenderedDepth();
  view_options.num_levels = 2;
  view_options.build_point_clouds = false;
  DepthPyramid view_pyramid;
  DepthFrame view_depth;
  Cloud::Ptr views(new Cloud);
  for (const Eigen::Vector3d& direction : sphereDirections(options.num_model_views)) {
    const Eigen::Isometry3d camera_from_model = lookAt(centre, direction, distance_m);
    renderer.render(camera_from_model, view_depth);
    view_pyramid.build(view_depth, intrinsics, view_options);
    appendPoints(view_pyramid.level(1).maps, camera_from_model.inverse().cast<float>(), *views);
  }
  s.model_cloud = voxelize(views, s.voxel_m);
  s.model_features = describe(s.model_cloud, options.feature_radius_voxels * s.voxel_m, s.num_threads);
  if (s.model_cloud->size() < 10)
    throw std::invalid_argument("GlobalPoseSearch: the model's views gave only " +
                                std::to_string(s.model_cloud->size()) +
                                " descriptor points; is the model tiny or the camera's image too small?");
}

GlobalPoseSearch::~GlobalPoseSearch() = default;

std::optional<Eigen::Isometry3d>
GlobalPoseSearch::findPose(const DepthFrame& raw_depth)
{
  const GlobalPoseSearchResult result = search(raw_depth);
  return result.found ? std::optional<Eigen::Isometry3d>(result.camera_from_model) : std::nullopt;
}

int
GlobalPoseSearch::modelDescriptorPoints() const
{
  return static_cast<int>(impl_->model_cloud->size());
}

double
GlobalPoseSearch::voxelSizeM() const
{
  return impl_->voxel_m;
}

GlobalPoseSearchResult
GlobalPoseSearch::search(const DepthFrame& raw_depth)
{
  const Clock::time_point start = Clock::now();
  Impl& s = *impl_;
  const GlobalPoseSearchOptions& o = s.options;
  GlobalPoseSearchResult result;
  auto finish = [&](const std::string& reason) {
    result.failure_reason = result.found ? std::string() : reason;
    result.time_ms = millisecondsSince(start);
    return result;
  };
  if (raw_depth.width != s.intrinsics.width || raw_depth.height != s.intrinsics.height)
    return finish("the frame is " + std::to_string(raw_depth.width) + "x" + std::to_string(raw_depth.height) +
                  " but the intrinsics are " + std::to_string(s.intrinsics.width) + "x" +
                  std::to_string(s.intrinsics.height));
  s.raw_pyramid.build(raw_depth, s.intrinsics, s.raw_pyramid_options);
  Cloud::Ptr frame_points(new Cloud);
  appendPoints(s.raw_pyramid.level(1).maps, Eigen::Isometry3f::Identity(), *frame_points);
  if (frame_points->empty())
    return finish("the frame has no valid depth");
  Cloud::Ptr frame_cloud = voxelize(frame_points, s.voxel_m);
  Features::Ptr frame_features = describe(frame_cloud, o.feature_radius_voxels * s.voxel_m, s.num_threads);
  result.frame_descriptor_points = static_cast<int>(frame_cloud->size());
  if (frame_cloud->size() < static_cast<std::size_t>(3 * o.ransac_samples))
    return finish("only " + std::to_string(frame_cloud->size()) + " descriptor points in the frame");

  pcl::SampleConsensusPrerejective<pcl::PointNormal, pcl::PointNormal, pcl::FPFHSignature33> ransac;
  ransac.setInputSource(s.model_cloud);
  ransac.setSourceFeatures(s.model_features);
  ransac.setInputTarget(frame_cloud);
  ransac.setTargetFeatures(frame_features);
  ransac.setMaximumIterations(o.ransac_iterations);
  ransac.setNumberOfSamples(o.ransac_samples);
  ransac.setCorrespondenceRandomness(o.correspondence_randomness);
  ransac.setSimilarityThreshold(o.similarity_threshold);
  ransac.setMaxCorrespondenceDistance(o.inlier_distance_voxels * s.voxel_m);
  ransac.setInlierFraction(o.inlier_fraction);

  std::string reason = "no attempt ran";
  TrackingReport report;
  Cloud aligned;
  for (int attempt = 0; attempt < o.max_attempts; ++attempt) {
    if (attempt > 0 && millisecondsSince(start) > o.max_time_ms) {
      reason += " (gave up after " + std::to_string(attempt) + " attempts: time)";
      break;
    }
    ++result.attempts;
    // PCL's prerejective RANSAC draws with std::rand(): seeded, the same frame gives the same hypotheses.
    std::srand(o.seed + static_cast<unsigned int>(attempt));
    ransac.align(aligned);
    if (!ransac.hasConverged()) {
      reason = "RANSAC found no hypothesis with " + std::to_string(static_cast<int>(100 * o.inlier_fraction)) +
               " % of the model's descriptor points as inliers";
      continue;
    }
    Eigen::Isometry3d hypothesis;
    hypothesis.matrix() = ransac.getFinalTransformation().cast<double>();
    s.tracker.reset(hypothesis);
    Eigen::Isometry3d before = hypothesis;
    bool verified = true;
    for (int step = 0; step < o.refinement_steps && verified; ++step) {
      before = s.tracker.pose();
      s.tracker.track(raw_depth, report);
      verified = report.tracked;
    }
    if (report.model_inlier_ratio > result.model_inlier_ratio) {
      result.model_inlier_ratio = report.model_inlier_ratio;
      result.free_space_violation_ratio = report.free_space_violation_ratio;
    }
    if (!verified) {
      reason = "the refined hypothesis failed verification: " + report.failure_reason;
      continue;
    }
    const double last_step_m = (s.tracker.pose().translation() - before.translation()).norm();
    if (last_step_m > o.max_last_step_m) {
      reason = "the refined hypothesis still moved " + std::to_string(last_step_m * 1e3) + " mm in its last step";
      continue;
    }
    s.tracker.renderer().render(s.tracker.pose(), s.rendered);
    result.depth_agreement = depthAgreement(s.tracker.lastPinholeRawDepth(), s.rendered, o.depth_agreement_tolerance_m);
    if (result.depth_agreement < o.min_depth_agreement) {
      reason = "the refined hypothesis' depth agrees with the frame on only " +
               std::to_string(static_cast<int>(100.0 * result.depth_agreement)) + " % of the pixels (minimum " +
               std::to_string(static_cast<int>(100.0 * o.min_depth_agreement)) + " %)";
      continue;
    }
    result.silhouette_agreement = silhouetteAgreement(s.tracker.lastPinholeRawDepth(), s.rendered,
                                                      o.silhouette_offset_px, o.silhouette_tolerance_m);
    if (result.silhouette_agreement < o.min_silhouette_agreement) {
      reason = "the refined hypothesis' silhouette is in the frame on only " +
               std::to_string(static_cast<int>(100.0 * result.silhouette_agreement)) + " % of its length (minimum " +
               std::to_string(static_cast<int>(100.0 * o.min_silhouette_agreement)) + " %)";
      continue;
    }
    result.found = true;
    result.camera_from_model = s.tracker.pose();
    result.model_inlier_ratio = report.model_inlier_ratio;
    result.free_space_violation_ratio = report.free_space_violation_ratio;
    break;
  }
  return finish(reason);
}

} // namespace cad_tracking
} // namespace pcl
