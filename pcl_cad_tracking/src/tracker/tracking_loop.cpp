#include <pcl/cad_tracking/common/pose_math.h>
#include <pcl/cad_tracking/tracker/tracking_loop.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace pcl {
namespace cad_tracking {

namespace {

/** Whether `a` and `b` lie within 20 mm and 5 deg of each other (translation difference of the camera_from_model
 * poses, angle of Ra Rb^T). */
bool
withinAdoptionLimits(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b)
{
  const PoseError difference = computePoseError(a, b);
  return difference.translation_m < 0.02 && difference.rotation_deg < 5.0;
}

/** A report for a frame the tracker was not given: failed, lost, no ICP, no times. */
void
setFailedReport(TrackingReport& report, const std::string& reason)
{
  report = TrackingReport();
  report.failure_reason = reason;
}

} // namespace

CallableRelocalization::CallableRelocalization(FindPose find_pose, const RelocalizationTriggers& triggers)
    : find_pose_(std::move(find_pose))
    , triggers_(triggers)
{
  if (!find_pose_)
    throw std::invalid_argument("CallableRelocalization: the function is empty");
  if (triggers_.after_uncertain_frames < 0)
    throw std::invalid_argument("CallableRelocalization: after_uncertain_frames must be non-negative");
}

bool
adoptRelocalizedPose(DepthTracker& tracker, const DepthFrame& raw_depth, const Eigen::Isometry3d& found,
                     TrackingReport& report)
{
  const Eigen::Isometry3d kept = tracker.pose();
  if (withinAdoptionLimits(kept, found))
    return false; // the tracker's own pose, as good as found
  TrackingReport from_found;
  tracker.reset(found);
  tracker.track(raw_depth, from_found);
  if (!from_found.tracked || from_found.state != TrackingState::tracking) {
    tracker.reset(kept); // the tracker's own pose after this frame, as if the search had not run
    return false;
  }
  report = from_found;
  return true;
}

TrackingLoop::TrackingLoop(FrameSource& source, DepthTracker& tracker)
    : source_(source)
    , tracker_(tracker)
{}

void
TrackingLoop::setRelocalization(RelocalizationPolicy* policy)
{
  relocalization_ = policy;
}

void
TrackingLoop::setModelRenderer(DepthRenderer* renderer)
{
  renderer_ = renderer;
}

void
TrackingLoop::setMaxFrames(int max_frames)
{
  max_frames_ = max_frames;
}

void
TrackingLoop::addObserver(TrackingObserver& observer)
{
  observers_.push_back(&observer);
}

LoopResult
TrackingLoop::run(const Eigen::Isometry3d& initial_camera_from_model)
{
  if (!initial_camera_from_model.matrix().allFinite())
    throw std::invalid_argument("TrackingLoop: initial_camera_from_model is not finite");
  if (renderer_ != nullptr) {
    const CameraIntrinsics intrinsics = source_.intrinsics();
    const CameraIntrinsics& render_intrinsics = renderer_->getIntrinsics();
    if (render_intrinsics.width != intrinsics.width || render_intrinsics.height != intrinsics.height)
      throw std::invalid_argument("TrackingLoop: the model renderer draws " + std::to_string(render_intrinsics.width) +
                                  " x " + std::to_string(render_intrinsics.height) + " images, source " +
                                  source_.name() + " has " + std::to_string(intrinsics.width) + " x " +
                                  std::to_string(intrinsics.height));
  }
  const RelocalizationTriggers triggers =
      relocalization_ != nullptr ? relocalization_->triggers() : RelocalizationTriggers();
  if (triggers.after_uncertain_frames < 0)
    throw std::invalid_argument("TrackingLoop: the relocalization's after_uncertain_frames must be non-negative");

  tracker_.reset(initial_camera_from_model);
  for (TrackingObserver* observer : observers_)
    observer->onStart(source_, tracker_);

  LoopResult result;
  SequenceFrame frame;
  TrackingReport report;  // reused: the tracker then allocates nothing of its own per frame
  DepthFrame model_depth; // the model at the estimate, shared by the observers
  bool initialized = !triggers.initialize;
  int uncertain_run = 0; // consecutive uncertain frames
  while (max_frames_ < 0 || result.num_frames < max_frames_) {
    if (!source_.next(frame)) {
      result.end = LoopEnd::source_ended;
      result.end_reason = source_.endReason();
      break;
    }
    LoopFrame loop_frame;
    loop_frame.frame = &frame;
    loop_frame.report = &report;
    if (!frame.readable()) {
      // An unreadable frame is one failed frame, not the end of the run; the uncertain run is neither broken nor
      // extended by it, as the tracker did not see it.
      setFailedReport(report, frame.read_error);
    } else {
      if (initialized)
        tracker_.track(frame.depth, report);
      else
        setFailedReport(report, "not initialized yet");
      // Lost (or not yet initialized): relocalize on this frame and, from a pose found, track it again.
      if (!report.tracked && relocalization_ != nullptr) {
        const std::string lost_reason = report.failure_reason;
        if (const std::optional<Eigen::Isometry3d> found = relocalization_->findPose(frame.depth)) {
          tracker_.reset(*found);
          tracker_.track(frame.depth, report);
          loop_frame.relocalized = true;
          initialized = true;
        } else {
          report.failure_reason = lost_reason + "; relocalization found no pose";
        }
      }
      uncertain_run = report.tracked && report.state == TrackingState::uncertain ? uncertain_run + 1 : 0;
      if (triggers.after_uncertain_frames > 0 && uncertain_run >= triggers.after_uncertain_frames) {
        uncertain_run = 0; // the next try after as many frames again
        const std::optional<Eigen::Isometry3d> found = relocalization_->findPose(frame.depth);
        if (found && adoptRelocalizedPose(tracker_, frame.depth, *found, report))
          loop_frame.relocalized = true;
      }
    }
    loop_frame.estimated_camera_from_model = tracker_.pose();
    loop_frame.has_estimate = initialized;
    if (frame.readable()) {
      // Where the tracker undistorted the frame, its copy is what the renderer's pinhole geometry matches (a frame
      // that failed may have stopped before the undistortion).
      const bool undistorted = tracker_.options().raw_filter.undistort && report.tracked;
      loop_frame.pinhole_raw_depth = undistorted ? &tracker_.lastPinholeRawDepth() : &frame.depth;
    }
    // One render at the estimate for every observer. A non-finite estimate (which the tracker should never hand out)
    // is not rendered: the renderer refuses it.
    if (renderer_ != nullptr && frame.readable() && !frame.depth.depth_m.empty() && loop_frame.has_estimate &&
        loop_frame.estimated_camera_from_model.matrix().allFinite()) {
      renderer_->render(loop_frame.estimated_camera_from_model, model_depth);
      loop_frame.model_depth = &model_depth;
    }
    LoopRequests requests;
    for (TrackingObserver* observer : observers_)
      observer->onFrame(loop_frame, requests);
    if (requests.reset_camera_from_model)
      tracker_.reset(*requests.reset_camera_from_model);
    ++result.num_frames;
  }
  if (max_frames_ >= 0 && result.num_frames >= max_frames_)
    result.end = LoopEnd::max_frames;
  result.final_camera_from_model = tracker_.pose();
  for (TrackingObserver* observer : observers_)
    observer->onEnd(result);
  return result;
}

} // namespace cad_tracking
} // namespace pcl
