#include <pcl/cad_tracking/depth/depth_pyramid.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/tracker/cad_model_tracker.h>

#include "tracking_stages.h"

namespace pcl {
namespace cad_tracking {

struct CadModelTracker::Impl
{
  Impl(const CameraIntrinsics& intrinsics, const TrackerOptions& options)
      : renderer(options.renderer_backend)
      , stages(intrinsics, options, "CadModelTracker")
  {}

  DepthRenderer renderer;
  detail::TrackingStages stages;
  DepthFrame rendered_depth;
  const DepthFrame* last_pinhole_raw = nullptr; // the caller's frame or the stages' undistorted copy
  DepthPyramid raw_pyramid;
  DepthPyramid rendered_pyramid;
  Eigen::Isometry3d camera_from_model = Eigen::Isometry3d::Identity();
};

CadModelTracker::CadModelTracker(const TriangleMesh& model, const CameraIntrinsics& intrinsics,
                                 const TrackerOptions& options)
    : impl_(new Impl(intrinsics, options))
{
  impl_->renderer.setIntrinsics(intrinsics);
  impl_->renderer.setModel(model);
}

CadModelTracker::~CadModelTracker() = default;

std::string
CadModelTracker::method() const
{
  return "model";
}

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
  return impl_->stages.intrinsics();
}

const TrackerOptions&
CadModelTracker::options() const
{
  return impl_->stages.options();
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

void
CadModelTracker::track(const DepthFrame& raw_depth, TrackingReport& report)
{
  const detail::TrackingClock::time_point start = detail::TrackingClock::now();
  detail::TrackingStages& stages = impl_->stages;
  detail::TrackingStages::startReport(impl_->camera_from_model, report);
  auto fail = [&](const std::string& reason) {
    report.tracked = false; // and TrackingState::lost, as startReport() left it
    report.failure_reason = reason;
    report.times.total_ms = detail::millisecondsSince(start);
  };
  if (const std::string mismatch = stages.sizeMismatch(raw_depth); !mismatch.empty())
    return fail(mismatch);
  if (const std::string bad_pose = detail::TrackingStages::nonFinitePose(impl_->camera_from_model); !bad_pose.empty())
    return fail(bad_pose);
  const detail::ThreadCountScope thread_count_scope(stages.options().num_threads);

  // The raw frame first: its pyramid counts the valid pixels, so an empty frame costs no rendering.
  detail::TrackingClock::time_point stage = detail::TrackingClock::now();
  impl_->last_pinhole_raw = &stages.preprocessRawFrame(raw_depth, impl_->raw_pyramid);
  report.times.raw_preprocessing_ms = detail::millisecondsSince(stage);
  if (impl_->raw_pyramid.level(0).maps.num_valid_points == 0)
    return fail("the frame has no valid depth");

  stage = detail::TrackingClock::now();
  impl_->renderer.render(impl_->camera_from_model, impl_->rendered_depth);
  report.times.render_ms = detail::millisecondsSince(stage);

  stage = detail::TrackingClock::now();
  impl_->rendered_pyramid.build(impl_->rendered_depth, stages.intrinsics(), stages.renderedPyramidOptions());
  report.times.rendered_preprocessing_ms = detail::millisecondsSince(stage);

  stage = detail::TrackingClock::now();
  const Eigen::Isometry3d previous_camera_from_current =
      stages.align(impl_->raw_pyramid, impl_->rendered_pyramid, report);
  report.times.pose_update_ms = detail::millisecondsSince(stage);
  if (!report.icp.valid)
    return fail(report.icp.failure_reason);
  const double model_inlier_ratio = detail::TrackingStages::finestTargetInlierRatio(report.icp);
  report.model_inlier_ratio = model_inlier_ratio;
  if (model_inlier_ratio < stages.options().min_model_inlier_ratio)
    return fail(stages.lowInlierRatioMessage(model_inlier_ratio, "the model's visible surface"));

  // Not with held directions: the pose then drifts along them by design (nothing in view measures them), and the
  // silhouette's drift would flag every such frame of a two-face cube.
  if (stages.options().max_free_space_violation_ratio < 1.0 && report.icp.last_constraints.held_directions == 0) {
    stage = detail::TrackingClock::now();
    report.free_space_violation_ratio = detail::TrackingStages::freeSpaceViolationRatio(
        impl_->raw_pyramid, impl_->rendered_pyramid, previous_camera_from_current,
        stages.options().free_space_check_level, stages.options().free_space_tolerance_m);
    report.times.pose_update_ms += detail::millisecondsSince(stage);
    if (report.free_space_violation_ratio > stages.options().max_free_space_violation_ratio)
      return fail("converged, but " + std::to_string(static_cast<int>(100.0 * report.free_space_violation_ratio)) +
                  " % of the raw points on the model lie behind its surface (maximum " +
                  std::to_string(static_cast<int>(100.0 * stages.options().max_free_space_violation_ratio)) +
                  " %): a wrong pose");
  }
  impl_->camera_from_model =
      detail::TrackingStages::composeIncrement(previous_camera_from_current, impl_->camera_from_model);
  report.camera_from_model = impl_->camera_from_model;
  report.tracked = true;
  report.state = model_inlier_ratio >= stages.options().min_confident_inlier_ratio &&
                         report.icp.last_constraints.held_directions == 0
                     ? TrackingState::tracking
                     : TrackingState::uncertain;
  report.times.total_ms = detail::millisecondsSince(start);
}

} // namespace cad_tracking
} // namespace pcl
