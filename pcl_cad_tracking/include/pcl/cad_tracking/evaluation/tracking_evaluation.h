#pragma once

#include <pcl/cad_tracking/evaluation/object_pose_metrics.h>
#include <pcl/cad_tracking/evaluation/pose_errors.h>
#include <pcl/cad_tracking/evaluation/reprojection_metrics.h>
#include <pcl/cad_tracking/io/depth_sequence.h>
#include <pcl/cad_tracking/registration/projective_icp_result.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/tracker/depth_tracker.h>
#include <pcl/cad_tracking/tracker/tracking_loop.h>

#include <Eigen/Geometry>

#include <array>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace pcl {
namespace cad_tracking {

/** \brief What TrackingEvaluator (and evaluateTracking()) measured on one frame: the columns of pcl_cad_track's
 * frames.csv. */
struct FrameEvaluation
{
  int frame = 0; ///< index in the source (SequenceFrame::index)
  /** The frame's timestamp (for a frame that could not be read, what the reader knows without the file: 0 only where
   * it knows none). */
  double timestamp_s = 0.0;
  /** The tracker's failure reason, or the InputError of a frame that could not be read; empty when it tracked. */
  std::string failure;
  /** The pose was reset to the ground truth after this frame (its error exceeded the reset limits). */
  bool reset = false;
  /** The tracker's state (TrackingReport::state) and coverage (TrackingReport::model_inlier_ratio) on this frame; for
   * a frame relocalized, those of the tracking step from the found pose. */
  TrackingState state = TrackingState::lost;
  double model_inlier_ratio = 0.0;
  /** The loop's relocalization policy found the pose on this frame (LoopFrame::relocalized: an automatic recovery,
   * or the automatic initialization), counted apart from the ground-truth resets. */
  bool relocalized = false;
  /** The tracker had a pose on this frame: false only before an automatic initialization has found one
   * (LoopFrame::has_estimate; such frames have no error, metrics or trajectory line). */
  bool has_estimate = true;
  /** The tracker's pose after this frame, before any reset: what the trajectory file records. */
  Eigen::Isometry3d estimated_camera_from_model = Eigen::Isometry3d::Identity();
  std::optional<Eigen::Isometry3d> ground_truth_camera_from_model; ///< where the sequence has ground truth
  std::optional<PoseError> error; ///< estimate against ground truth, where there is ground truth
  /** Metric B of this frame (model rendered at the estimate against the raw depth, in the renderer's pinhole
   * geometry): median |d| in metres and coarse-outlier ratio; NaN when the frame has no depth (it could not be read).
   */
  double metric_b_median_abs_m = std::numeric_limits<double>::quiet_NaN();
  double metric_b_coarse_outlier_ratio = std::numeric_limits<double>::quiet_NaN();
  /** Metric A's coarse-outlier ratio of this frame (model at the ground truth against model at the estimate); NaN
   * without ground truth or without depth. */
  double metric_a_coarse_outlier_ratio = std::numeric_limits<double>::quiet_NaN();
  /** The finest ICP level's report (inliers, inlier ratio, RMS residual); zeros when ICP did not run on the frame. */
  ProjectiveIcpLevelReport finest_level;
  /** ICP iterations run per level, coarsest first (fewer than asked where a level reached its epsilon); empty when
   * ICP did not run on the frame. */
  std::vector<int> iterations_per_level;
  StageTimes times; ///< the tracker's stage times; zeros when the frame could not be read
  /** Directions the last ICP step held (TrackingReport::icp.last_constraints) and, with ground truth, the error split
   * along them (splitPoseError(), millimetres; NaN without ground truth or without a step). */
  int held_directions = 0;
  double constrained_error_mm = std::numeric_limits<double>::quiet_NaN();
  double held_error_mm = std::numeric_limits<double>::quiet_NaN();
  /** Object-pose errors of the estimate against the ground truth (TrackingEvaluatorOptions::model_points and
   * four_point_reference): ADD and ADD-S in metres, the four-point reprojection error in pixels; NaN without ground
   * truth, without an estimate, or without the option. Measured whether or not the tracker used the frame. */
  double add_m = std::numeric_limits<double>::quiet_NaN();
  double adds_m = std::numeric_limits<double>::quiet_NaN();
  double four_point_error_px = std::numeric_limits<double>::quiet_NaN();
  /** Relative pose error (RPE, relativePoseError() with delta 1) of the motion from the previous frame with ground
   * truth and an estimate to this one: translation in metres, rotation in degrees; NaN on the first such frame. APE
   * per frame is PoseError::camera_position_m and rotation_deg (absolutePoseError()). */
  double rpe_translation_m = std::numeric_limits<double>::quiet_NaN();
  double rpe_rotation_deg = std::numeric_limits<double>::quiet_NaN();

  /** \brief The tracker used this frame (no failure). */
  bool tracked() const
  {
    return failure.empty();
  }
};

/** \brief A whole evaluated run (TrackingEvaluator, evaluateTracking()): per-frame records, the sequence's pooled
 * metric histograms, and the series that summaries (Korkalo & Kahn's Tables 2-5) and plots (Figures 5-7) are made of.
 */
struct TrackingEvaluation
{
  std::string method;                  ///< DepthTracker::method() of the tracker evaluated
  std::vector<FrameEvaluation> frames; ///< one per frame evaluated, in order
  /** Metrics A and B pooled over the frames with ground truth and depth (A), with depth (B): the paper's +-50 mm range
   * (so its coarse outliers), in 1 um bins, fine enough for makeHistogramView() to choose a view from the data. */
  DifferenceHistogram metric_a, metric_b;
  std::vector<int> reset_frames;       ///< frames after which the tracker was reset to the ground truth
  std::vector<int> relocalized_frames; ///< frames on which the relocalization policy found the pose
  std::vector<int> failed_frames;      ///< frames the tracker did not use (FrameEvaluation::failure not empty)
  /** Error series over the frames with ground truth, in frame order (PoseError's measures; mm and degrees, the
   * units of the paper's tables). */
  std::vector<double> translation_error_mm, camera_position_error_mm, rotation_error_deg, quaternion_angle_deg;
  std::vector<double> metric_b_median_abs_mm;  ///< per-frame metric B median |d| over the frames with depth, mm
  std::vector<StageTimes> tracked_frame_times; ///< the stage times of the tracked frames, in order
  /** The tracked frames with ground truth whose last step held directions: their error split along them
   * (FrameEvaluation::constrained_error_mm and held_error_mm), in frame order, mm. */
  std::vector<double> held_frames_constrained_error_mm, held_frames_held_error_mm;
  /** The tracked frames with ground truth, estimate and ground truth paired, for alignTrajectories() (the paper's
   * corrected ground truth). Frames reset to the ground truth are in: their estimate is the tracker's own. */
  std::vector<Eigen::Isometry3d> tracked_estimates, tracked_ground_truths;
  Eigen::Isometry3d final_camera_from_model = Eigen::Isometry3d::Identity(); ///< the tracker's pose at the end
  /** Why a source without a fixed length (a live camera) ended the run: its FrameSource::endReason(); empty when the
   * run ended at the end of a source of known length or at the number of frames asked for. */
  std::string end_of_sequence;

  /** Counts, filled whether or not TrackingEvaluatorOptions::keep_per_frame_records is: frames evaluated, frames
   * the tracker did not use, resets to the ground truth, relocalized frames (and the first, -1 if none), frames per
   * TrackingState (tracking, uncertain, lost), and frames with an estimate. */
  int num_evaluated_frames = 0;
  int num_failed_frames = 0;
  int num_resets = 0;
  int num_relocalized_frames = 0;
  int first_relocalized_frame = -1;
  std::array<int, 3> num_frames_in_state{{0, 0, 0}};
  int num_frames_with_estimate = 0;

  /** ADD and ADD-S accuracy-threshold curves (0 to 10 cm, the exact ratio at 0.1 x the model's diameter) over the
   * frames with ground truth, where TrackingEvaluatorOptions::model_points is given (count 0 otherwise). A frame the
   * tracker did not use, or had no estimate on, is a failure (an infinite error): object-pose benchmarks count a
   * missing pose as wrong, and a pose the tracker flags is one it does not stand by. */
  AccuracyThresholdCurve add_curve, adds_curve;
  /** The four-point criterion over the frames with ground truth (TrackingEvaluatorOptions::four_point_reference):
   * frames measured, and those the tracker used whose error is below the criterion's threshold. */
  int num_four_point_frames = 0;
  int num_four_point_tracked = 0;
};

/** \brief Options of TrackingEvaluator: what it measures and when it resets the tracker to the ground truth. */
struct TrackingEvaluatorOptions
{
  /** Reset the tracker to the ground truth after a frame whose error exceeds the limits below (Korkalo & Kahn,
   * Section 4.1; exceedsResetLimits()), so that one loss does not spoil the statistics of the rest of the sequence. */
  bool resets = true;
  double reset_max_position_m = 0.2;    ///< reset limit on the sensor position error, metres (paper: 20 cm)
  double reset_max_rotation_deg = 10.0; ///< reset limit on the rotation error, degrees (paper: 10 deg)
  /** Called after every frame with its record (e.g. to move a ProgressBar or to log failures); may be empty. */
  std::function<void(const FrameEvaluation&)> on_frame;
  /** Keep every frame's record and the per-frame series in the TrackingEvaluation (frames, the error, metric B,
   * time and held-error series, the tracked pose pairs, the frame lists). false: they stay empty and the run's
   * memory does not grow with its length (a long recording, a live camera): each record reaches on_frame, which can
   * write it out, and the counts and the pooled metric A and B histograms are filled either way. */
  bool keep_per_frame_records = true;
  /** Points sampled on the model for ADD / ADD-S (FrameEvaluation::add_m, adds_m; TrackingEvaluation::add_curve,
   * adds_curve), and the four-point criterion (four_point_error_px); null: not measured. Must outlive the run. */
  const ModelPoints* model_points = nullptr;
  const FourPointReprojection* four_point_reference = nullptr;
};

/** \brief The evaluation of a tracking run in Korkalo & Kahn's terms (Section 4), as an observer of TrackingLoop:
 * pose errors against the ground truth with resets, 3D reprojection metrics A and B, the tracker's stage times, the
 * object-pose and trajectory errors.
 *
 * Per frame: metric B of the model rendered at the estimate (LoopFrame::model_depth, or its own render when the loop
 * renders nothing) against the raw depth in the renderer's pinhole geometry (LoopFrame::pinhole_raw_depth); where the
 * frame was read and has ground truth, the pose error, metric A (it renders the model at the ground truth), and a reset
 * of the tracker to the ground truth, asked of the loop (LoopRequests), when the error exceeds the limits.
 *
 * The renderer is the evaluation's, not the tracker's: a tracker without a model (FrameToFrameTracker) is measured the
 * way the paper measures KinectFusion, with the CAD model rendered at its estimates. For CadModelTracker pass its own
 * renderer() (rendering between frames does not disturb it), and the same one to TrackingLoop::setModelRenderer(). */
class TrackingEvaluator : public TrackingObserver
{
public:
  /** \param[in] model_renderer holds the CAD model and intrinsics of the source's size; must outlive the run */
  TrackingEvaluator(DepthRenderer& model_renderer, const TrackingEvaluatorOptions& options = {});

  /** \throws std::invalid_argument when the renderer's image size is not the source's */
  void onStart(const FrameSource& source, const DepthTracker& tracker) override;
  void onFrame(const LoopFrame& frame, LoopRequests& requests) override;
  void onEnd(const LoopResult& result) override;

  /** \brief The evaluation so far (complete after the run). */
  const TrackingEvaluation& evaluation() const
  {
    return evaluation_;
  }

  /** \brief Moves the evaluation out (after the run). */
  TrackingEvaluation takeEvaluation()
  {
    return std::move(evaluation_);
  }

private:
  DepthRenderer& renderer_;
  TrackingEvaluatorOptions options_;
  TrackingEvaluation evaluation_;
  bool source_has_length_ = true;
  DepthFrame rendered_at_estimate_, rendered_at_truth_;
  /** The last frame with ground truth and a measurable estimate, for the per-frame RPE. */
  std::optional<std::pair<Eigen::Isometry3d, Eigen::Isometry3d>> previous_truth_and_estimate_;
};

/** \brief Options of evaluateTracking(): the evaluation's, and the loop's frame count and relocalization. */
struct TrackingEvaluationOptions : TrackingEvaluatorOptions
{
  int num_frames = -1; ///< frames to evaluate from the first; negative, or more than the source has: all of them
  /** Relocalization without ground truth (e.g. GlobalPoseSearch::findPose): called with a frame on which the tracker
   * is lost (TrackingState::lost, before any ground-truth reset); a pose it returns resets the tracker, which then
   * tracks the frame again from it. Empty: no automatic recovery. Becomes the loop's CallableRelocalization. */
  std::function<std::optional<Eigen::Isometry3d>(const DepthFrame&)> relocalize;
  /** Start lost: frames are relocalized until a pose is found (automatic initialization), and the initial pose given
   * to evaluateTracking() is not used. Needs `relocalize` (RelocalizationTriggers::initialize). */
  bool initialize_by_relocalization = false;
  /** Also relocalize after this many consecutive `uncertain` frames (0: never), with adoptRelocalizedPose()'s rule.
   * Needs `relocalize` (RelocalizationTriggers::after_uncertain_frames). */
  int relocalize_after_uncertain_frames = 0;
};

/** \brief Tracks `source` with `tracker` and evaluates every frame: a TrackingLoop over the source with a
 * TrackingEvaluator as its one observer, `model_renderer` as the loop's renderer, and options.relocalize as its
 * relocalization policy. The tracker is reset to `initial_camera_from_model` first; the source is read from where it
 * stands (a DepthSequence: see the overload below).
 * \throws std::invalid_argument when the renderer's image size is not the source's, or for relocalization options
 *         without `relocalize` */
TrackingEvaluation evaluateTracking(FrameSource& source, DepthTracker& tracker, DepthRenderer& model_renderer,
                                    const Eigen::Isometry3d& initial_camera_from_model,
                                    const TrackingEvaluationOptions& options = TrackingEvaluationOptions());

/** \brief The same over a sequence from its frame 0, with a stream position of its own (the sequence's, next()'s,
 * is left where it is). */
TrackingEvaluation evaluateTracking(const DepthSequence& sequence, DepthTracker& tracker, DepthRenderer& model_renderer,
                                    const Eigen::Isometry3d& initial_camera_from_model,
                                    const TrackingEvaluationOptions& options = TrackingEvaluationOptions());

} // namespace cad_tracking
} // namespace pcl
