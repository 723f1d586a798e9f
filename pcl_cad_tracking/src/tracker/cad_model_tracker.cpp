#include <pcl/cad_tracking/depth/depth_pyramid.h>
#include <pcl/cad_tracking/registration/projective_icp.h>
#include <pcl/cad_tracking/registration/transformation_estimation_point_to_plane_cholesky.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/tracker/cad_model_tracker.h>

#include <pcl/registration/correspondence_rejection_median_distance.h>

#include <chrono>
#ifdef _OPENMP
#include <omp.h>
#endif
#include <optional>
#include <stdexcept>

namespace pcl {
namespace cad_tracking {

namespace {

using Cloud = pcl::PointCloud<pcl::PointNormal>;
using Clock = std::chrono::steady_clock;

double
millisecondsSince(Clock::time_point start)
{
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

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

struct CadModelTracker::Impl
{
  explicit Impl(DepthRendererBackend backend)
      : renderer(backend)
  {}

  CameraIntrinsics intrinsics;
  TrackerOptions options;
  DepthRenderer renderer;
  DepthFrame rendered_depth;
  DepthFrame filtered_depth;
  DepthFrame undistorted_depth;
  const DepthFrame* last_pinhole_raw = nullptr; // the caller's frame or undistorted_depth
  std::optional<DepthUndistorter> undistorter;
  DepthPyramid raw_pyramid;
  DepthPyramid rendered_pyramid;
  DepthPyramidOptions raw_pyramid_options = DepthPyramidOptions::forRawDepth();
  DepthPyramidOptions rendered_pyramid_options = DepthPyramidOptions::forRenderedDepth();
  ProjectiveIcp<pcl::PointNormal, pcl::PointNormal> icp;
  Cloud aligned;
  /** icp.fusedPathApplies() for the options: the pyramids are then aligned in place (ProjectiveIcp::
   * alignPyramidsInPlace), skipping pcl::Registration::align()'s copies of the full-resolution source (about 5 ms per
   * frame, docs/PERFORMANCE.md), and the pyramids need no PCL clouds. */
  bool in_place = false;
  Eigen::Isometry3d camera_from_model = Eigen::Isometry3d::Identity();
};

CadModelTracker::CadModelTracker(const TriangleMesh& model, const CameraIntrinsics& intrinsics,
                                 const TrackerOptions& options)
    : impl_(new Impl(options.renderer_backend))
{
  intrinsics.validate("CadModelTracker");
  impl_->intrinsics = intrinsics;
  impl_->options = options;
  impl_->renderer.setIntrinsics(intrinsics);
  impl_->renderer.setModel(model);
  impl_->raw_pyramid_options.num_levels = static_cast<int>(options.iterations_per_level.size());
  impl_->rendered_pyramid_options.num_levels = impl_->raw_pyramid_options.num_levels;
  if (impl_->raw_pyramid_options.num_levels < 1)
    throw std::invalid_argument("CadModelTracker: iterations_per_level must list at least one level");
  impl_->icp.setIterationsPerLevel(options.iterations_per_level);
  impl_->icp.setMaxCorrespondenceDistanceM(options.max_distance_m);
  impl_->icp.setMaxNormalAngleDeg(options.max_angle_deg);
  impl_->icp.setTargetIntrinsics(intrinsics);
  impl_->icp.setUseFusedPath(options.use_fused_path);
  if (options.tukey_weighting) {
    auto estimation =
        std::make_shared<TransformationEstimationPointToPlaneCholesky<pcl::PointNormal, pcl::PointNormal, float>>();
    estimation->setTukeyWeighting(true, options.tukey_min_scale_m);
    impl_->icp.setTransformationEstimation(estimation);
  }
  if (options.median_rejection_factor > 0.0) {
    auto median = std::make_shared<pcl::registration::CorrespondenceRejectorMedianDistance>();
    median->setMedianFactor(options.median_rejection_factor);
    impl_->icp.addCorrespondenceRejector(median);
  }
  impl_->in_place = impl_->icp.fusedPathApplies();
  impl_->raw_pyramid_options.build_point_clouds = !impl_->in_place;
  impl_->rendered_pyramid_options.build_point_clouds = !impl_->in_place;
  if (options.raw_filter.undistort && !intrinsics.distortion.isZero())
    impl_->undistorter.emplace(intrinsics);
}

CadModelTracker::~CadModelTracker() = default;

void
CadModelTracker::reset(const Eigen::Isometry3d& camera_from_model)
{
  impl_->camera_from_model = camera_from_model;
}

const Eigen::Isometry3d&
CadModelTracker::pose() const
{
  return impl_->camera_from_model;
}

const CameraIntrinsics&
CadModelTracker::intrinsics() const
{
  return impl_->intrinsics;
}

const TrackerOptions&
CadModelTracker::options() const
{
  return impl_->options;
}

const DepthFrame&
CadModelTracker::lastPinholeRawDepth() const
{
  static const DepthFrame none;
  return impl_->last_pinhole_raw != nullptr ? *impl_->last_pinhole_raw : none;
}

DepthRenderer&
CadModelTracker::renderer()
{
  return impl_->renderer;
}

TrackingReport
CadModelTracker::track(const DepthFrame& raw_depth)
{
  TrackingReport report;
  track(raw_depth, report);
  return report;
}

void
CadModelTracker::track(const DepthFrame& raw_depth, TrackingReport& report)
{
  const Clock::time_point start = Clock::now();
  // Field by field rather than `report = TrackingReport()`, which would free the strings and vectors it holds.
  report.tracked = false;
  report.failure_reason.clear();
  report.camera_from_model = impl_->camera_from_model;
  report.icp.valid = false;
  report.icp.failure_reason.clear();
  report.icp.levels.clear();
  report.icp.last_system_matrix.setZero();
  report.icp.last_system_vector.setZero();
  report.times = StageTimes();
  auto fail = [&](const std::string& reason) {
    report.tracked = false;
    report.failure_reason = reason;
    report.times.total_ms = millisecondsSince(start);
  };
  if (raw_depth.width != impl_->intrinsics.width || raw_depth.height != impl_->intrinsics.height)
    return fail("the frame is " + std::to_string(raw_depth.width) + " x " + std::to_string(raw_depth.height) +
                ", the intrinsics " + std::to_string(impl_->intrinsics.width) + " x " +
                std::to_string(impl_->intrinsics.height));
#ifdef _OPENMP
  // Restores the caller's OpenMP thread count on every way out of this function.
  struct ThreadCountScope
  {
    int previous = omp_get_max_threads();
    explicit ThreadCountScope(int threads)
    {
      if (threads > 0)
        omp_set_num_threads(threads);
    }
    ~ThreadCountScope()
    {
      omp_set_num_threads(previous);
    }
  } thread_count_scope(impl_->options.num_threads);
#endif

  // The raw frame first: its pyramid counts the valid pixels, so an empty frame costs no rendering.
  Clock::time_point stage = Clock::now();
  const DepthFrame* raw = &raw_depth;
  if (impl_->undistorter) {
    impl_->undistorter->undistort(*raw, impl_->undistorted_depth);
    raw = &impl_->undistorted_depth;
  }
  impl_->last_pinhole_raw = raw;
  if (impl_->options.raw_filter.bilateral) {
    const RawDepthFilterOptions& filter = impl_->options.raw_filter;
    bilateralFilterDepth(*raw, impl_->filtered_depth, filter.bilateral_sigma_space_px, filter.bilateral_sigma_depth_m,
                         filter.bilateral_radius_px);
    raw = &impl_->filtered_depth;
  }
  impl_->raw_pyramid.build(*raw, impl_->intrinsics, impl_->raw_pyramid_options);
  report.times.raw_preprocessing_ms = millisecondsSince(stage);
  if (impl_->raw_pyramid.level(0).maps.num_valid_points == 0)
    return fail("the frame has no valid depth");

  stage = Clock::now();
  impl_->renderer.render(impl_->camera_from_model, impl_->rendered_depth);
  report.times.render_ms = millisecondsSince(stage);

  stage = Clock::now();
  impl_->rendered_pyramid.build(impl_->rendered_depth, impl_->intrinsics, impl_->rendered_pyramid_options);
  report.times.rendered_preprocessing_ms = millisecondsSince(stage);

  stage = Clock::now();
  if (!impl_->in_place || !impl_->icp.alignPyramidsInPlace(impl_->raw_pyramid, impl_->rendered_pyramid)) {
    impl_->icp.setInputSourcePyramid(levelClouds(impl_->raw_pyramid));
    impl_->icp.setInputTargetPyramid(levelClouds(impl_->rendered_pyramid));
    impl_->icp.align(impl_->aligned);
  }
  report.icp = impl_->icp.getResult();
  const Eigen::Matrix4f previous_from_current_f = impl_->icp.getFinalTransformation();
  report.times.pose_update_ms = millisecondsSince(stage);
  if (!report.icp.valid)
    return fail(report.icp.failure_reason);
  const ProjectiveIcpLevelReport* finest = report.icp.levels.empty() ? nullptr : &report.icp.levels.back();
  const double model_inlier_ratio =
      finest && finest->valid_target > 0 ? static_cast<double>(finest->inliers) / finest->valid_target : 0.0;
  if (model_inlier_ratio < impl_->options.min_model_inlier_ratio)
    return fail("only " + std::to_string(static_cast<int>(100.0 * model_inlier_ratio)) +
                " % of the model's visible surface found a pair (minimum " +
                std::to_string(static_cast<int>(100.0 * impl_->options.min_model_inlier_ratio)) +
                " %): lost, or converged to a wrong pose");

  Eigen::Isometry3d previous_camera_from_current;
  previous_camera_from_current.matrix() = previous_from_current_f.cast<double>();
  impl_->camera_from_model = previous_camera_from_current.inverse() * impl_->camera_from_model;
  // Re-orthonormalize: the increment came through float.
  impl_->camera_from_model.linear() =
      Eigen::Quaterniond(impl_->camera_from_model.linear()).normalized().toRotationMatrix();
  report.camera_from_model = impl_->camera_from_model;
  report.tracked = true;
  report.times.total_ms = millisecondsSince(start);
}

} // namespace cad_tracking
} // namespace pcl
