#include <pcl/cad_tracking/depth/depth_pyramid.h>
#include <pcl/cad_tracking/tracker/frame_to_frame_tracker.h>

#include "tracking_stages.h"

#include <array>

namespace pcl {
namespace cad_tracking {

struct FrameToFrameTracker::Impl
{
  Impl(const CameraIntrinsics& intrinsics, const TrackerOptions& options)
      : stages(intrinsics, options, "FrameToFrameTracker")
  {}

  DepthPyramid& reference()
  {
    return pyramids[reference_index];
  }

  DepthPyramid& current()
  {
    return pyramids[1 - reference_index];
  }

  detail::TrackingStages stages;
  /** The reference frame's pyramid and the one the current frame is built into; a tracked frame becomes the
   * reference by swapping the roles (an index), so that both keep their buffers and nothing is copied or allocated. */
  std::array<DepthPyramid, 2> pyramids;
  int reference_index = 0;
  bool has_reference = false;
  const DepthFrame* last_pinhole_raw = nullptr; // the caller's frame or the stages' undistorted copy
  Eigen::Isometry3d camera_from_model = Eigen::Isometry3d::Identity();
};

FrameToFrameTracker::FrameToFrameTracker(const CameraIntrinsics& intrinsics, const TrackerOptions& options)
    : impl_(new Impl(intrinsics, options))
{}

FrameToFrameTracker::~FrameToFrameTracker() = default;

std::string
FrameToFrameTracker::method() const
{
  return "frame_to_frame";
}

void
FrameToFrameTracker::reset(const Eigen::Isometry3d& camera_from_model)
{
  impl_->camera_from_model = camera_from_model;
  impl_->has_reference = false;
}

const Eigen::Isometry3d&
FrameToFrameTracker::pose() const
{
  return impl_->camera_from_model;
}

const CameraIntrinsics&
FrameToFrameTracker::intrinsics() const
{
  return impl_->stages.intrinsics();
}

const TrackerOptions&
FrameToFrameTracker::options() const
{
  return impl_->stages.options();
}

const DepthFrame&
FrameToFrameTracker::lastPinholeRawDepth() const
{
  static const DepthFrame none;
  return impl_->last_pinhole_raw != nullptr ? *impl_->last_pinhole_raw : none;
}

bool
FrameToFrameTracker::hasReference() const
{
  return impl_->has_reference;
}

void
FrameToFrameTracker::track(const DepthFrame& raw_depth, TrackingReport& report)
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

  detail::TrackingClock::time_point stage = detail::TrackingClock::now();
  DepthPyramid& current = impl_->current();
  impl_->last_pinhole_raw = &stages.preprocessRawFrame(raw_depth, current);
  report.times.raw_preprocessing_ms = detail::millisecondsSince(stage);
  if (current.level(0).maps.num_valid_points == 0)
    return fail("the frame has no valid depth");

  if (impl_->has_reference) {
    stage = detail::TrackingClock::now();
    const Eigen::Isometry3d previous_camera_from_current = stages.align(current, impl_->reference(), report);
    report.times.pose_update_ms = detail::millisecondsSince(stage);
    if (!report.icp.valid)
      return fail(report.icp.failure_reason);
    const double reference_inlier_ratio = detail::TrackingStages::finestTargetInlierRatio(report.icp);
    if (reference_inlier_ratio < stages.options().min_model_inlier_ratio)
      return fail(stages.lowInlierRatioMessage(reference_inlier_ratio, "the previous frame's points"));
    impl_->camera_from_model =
        detail::TrackingStages::composeIncrement(previous_camera_from_current, impl_->camera_from_model);
  }
  // Tracked (or the first frame since reset()): this frame is the next one's reference.
  impl_->reference_index = 1 - impl_->reference_index;
  impl_->has_reference = true;
  report.camera_from_model = impl_->camera_from_model;
  report.tracked = true;
  report.state = TrackingState::tracking; // no model to judge the coverage of
  report.times.total_ms = detail::millisecondsSince(start);
}

} // namespace cad_tracking
} // namespace pcl
