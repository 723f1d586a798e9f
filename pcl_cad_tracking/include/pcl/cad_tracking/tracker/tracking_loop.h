#pragma once

#include <pcl/cad_tracking/depth/depth_frame.h>
#include <pcl/cad_tracking/depth/frame_source.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/tracker/depth_tracker.h>
#include <pcl/cad_tracking/tracker/relocalization_policy.h>

#include <Eigen/Geometry>

#include <optional>
#include <string>
#include <vector>

namespace pcl {
namespace cad_tracking {

/** \brief What TrackingLoop hands its observers for one frame: the frame as read, the tracker's report, the pose, and
 * the model rendered at that pose. Everything refers to the loop's own buffers and is valid during onFrame() only. */
struct LoopFrame
{
  /** The frame as the source gave it (read once per frame); depth empty and read_error set when it was unreadable. */
  const SequenceFrame* frame = nullptr;
  /** The tracking step's report: for a frame relocalized, that of the step from the found pose; for an unreadable
   * frame (or one before the automatic initialization) a failed report whose failure_reason says why. */
  const TrackingReport* report = nullptr;
  /** The tracker's pose after this frame, before any reset an observer asks for. */
  Eigen::Isometry3d estimated_camera_from_model = Eigen::Isometry3d::Identity();
  /** The tracker had a pose on this frame: false only before an automatic initialization
   * (RelocalizationTriggers::initialize) has found one. */
  bool has_estimate = true;
  /** The relocalization policy found the pose on this frame (a recovery, or the automatic initialization). */
  bool relocalized = false;
  /** The model rendered at estimated_camera_from_model by the loop's renderer (TrackingLoop::setModelRenderer()),
   * once for all observers; null without a renderer, for a frame without depth or estimate, or a non-finite pose. */
  const DepthFrame* model_depth = nullptr;
  /** The frame's depth in the renderer's pinhole geometry, what model_depth compares with: the tracker's undistorted
   * copy when TrackerOptions::raw_filter.undistort is set and the frame was tracked, else frame->depth; null for a
   * frame without depth. */
  const DepthFrame* pinhole_raw_depth = nullptr;

  /** \brief The tracker used this frame. */
  bool tracked() const
  {
    return report != nullptr && report->tracked;
  }
};

/** \brief What an observer may ask of the loop after a frame. */
struct LoopRequests
{
  /** Reset the tracker to this pose before the next frame (e.g. the evaluation's reset to the ground truth). When
   * several observers ask, the last one's pose is taken. */
  std::optional<Eigen::Isometry3d> reset_camera_from_model;
};

/** \brief Why TrackingLoop::run() ended. */
enum class LoopEnd {
  source_ended, ///< FrameSource::next() returned false (FrameSource::endReason() says why)
  max_frames    ///< TrackingLoop::setMaxFrames() frames were processed
};

/** \brief What TrackingLoop::run() did. */
struct LoopResult
{
  int num_frames = 0; ///< frames read from the source and handed to the observers
  LoopEnd end = LoopEnd::source_ended;
  std::string end_reason; ///< FrameSource::endReason() when end is source_ended, else empty
  Eigen::Isometry3d final_camera_from_model = Eigen::Isometry3d::Identity(); ///< the tracker's pose at the end
};

/** \brief Something that watches a run of TrackingLoop: an evaluation (TrackingEvaluator, evaluation/), a writer of
 * overlay images or a viewer (visualization/), a progress display. Observers are called in the order they were added.
 * An exception thrown by an observer ends the run and leaves run(). */
class TrackingObserver
{
public:
  virtual ~TrackingObserver() = default;

  /** \brief Before the first frame, after the tracker was reset to the initial pose.
   * \throws whatever makes the run impossible for this observer (e.g. a renderer of another image size) */
  virtual void onStart(const FrameSource& source, const DepthTracker& tracker)
  {
    (void)source;
    (void)tracker;
  }

  /** \brief After each frame was tracked (and relocalized where the policy said so). */
  virtual void onFrame(const LoopFrame& frame, LoopRequests& requests) = 0;

  /** \brief After the last frame. */
  virtual void onEnd(const LoopResult& result)
  {
    (void)result;
  }
};

/** \brief The tracking loop: source -> track -> (relocalize) -> observers, frame after frame (the shape of M3T's
 * Tracker, ExecuteTrackingStep, and of PCL's one loop with parts).
 *
 * Per frame: read it once from the FrameSource; track it (a frame that cannot be read is a failed frame and the run
 * goes on); where the tracker is lost, or a RelocalizationPolicy trigger holds, ask the policy for a pose and track
 * the frame again from it; render the model at the resulting pose once with the loop's renderer (when one is set);
 * hand all of it to each observer; apply a reset an observer asked for. A TrackingReport is reused from frame to frame
 * so that the tracker allocates nothing of its own per frame.
 *
 * The loop knows nothing of ground truth, metrics or windows: those are observers. Not thread-safe; the source,
 * tracker, renderer, policy and observers must outlive run(). */
class TrackingLoop
{
public:
  TrackingLoop(FrameSource& source, DepthTracker& tracker);

  /** \brief The relocalization policy, or nullptr (the default) for none: a lost frame then stays lost. */
  void setRelocalization(RelocalizationPolicy* policy);

  /** \brief The renderer that draws the model at each frame's estimate for the observers (LoopFrame::model_depth),
   * of the source's image size; nullptr (the default): no render. For CadModelTracker pass its own renderer()
   * (rendering between frames does not disturb it). */
  void setModelRenderer(DepthRenderer* renderer);

  /** \brief Processes at most `max_frames` frames; negative (the default): until the source ends. */
  void setMaxFrames(int max_frames);

  /** \brief Adds an observer (not owned), called after those added before it. */
  void addObserver(TrackingObserver& observer);

  /** \brief Resets the tracker to `initial_camera_from_model` and runs to the end of the source or max frames.
   * \throws std::invalid_argument for a non-finite initial pose, a renderer of another image size than the source's,
   *         or a policy with a negative RelocalizationTriggers::after_uncertain_frames
   * \throws whatever the source, the tracker or an observer throws */
  LoopResult run(const Eigen::Isometry3d& initial_camera_from_model);

private:
  FrameSource& source_;
  DepthTracker& tracker_;
  RelocalizationPolicy* relocalization_ = nullptr;
  DepthRenderer* renderer_ = nullptr;
  int max_frames_ = -1;
  std::vector<TrackingObserver*> observers_;
};

} // namespace cad_tracking
} // namespace pcl
