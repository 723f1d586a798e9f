#include <pcl/cad_tracking/evaluation/tracking_evaluation.h>
#include <pcl/cad_tracking/io/end_of_sequence.h>
#include <pcl/cad_tracking/common/input_error.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

namespace pcl {
namespace cad_tracking {

namespace {

// The pooled histograms' binning (TrackingEvaluation::metric_a, metric_b): the paper's +-50 mm, so that their coarse
// outliers are the paper's, in 1 um bins (100,000), fine enough for a plot to regroup sub-millimetre results.
constexpr double kPooledBinWidth_m = 1e-6;
constexpr double kPooledRange_m = 0.05;

} // namespace

bool
adoptRelocalizedPose(DepthTracker& tracker, const DepthFrame& raw_depth, const Eigen::Isometry3d& found,
                     TrackingReport& report)
{
  const Eigen::Isometry3d kept = tracker.pose();
  const PoseError change = computePoseError(kept, found);
  if (change.translation_m < 0.02 && change.rotation_deg < 5.0)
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

TrackingEvaluation
evaluateTracking(const DepthSequence& sequence, DepthTracker& tracker, DepthRenderer& model_renderer,
                 const Eigen::Isometry3d& initial_camera_from_model, const TrackingEvaluationOptions& options)
{
  const CameraIntrinsics intrinsics = sequence.intrinsics();
  const CameraIntrinsics& render_intrinsics = model_renderer.getIntrinsics();
  if (render_intrinsics.width != intrinsics.width || render_intrinsics.height != intrinsics.height)
    throw std::invalid_argument("evaluateTracking: the model renderer draws " +
                                std::to_string(render_intrinsics.width) + " x " +
                                std::to_string(render_intrinsics.height) + " images, sequence " + sequence.name() +
                                " has " + std::to_string(intrinsics.width) + " x " + std::to_string(intrinsics.height));
  const int num_frames = options.num_frames < 0 ? sequence.size() : std::min(options.num_frames, sequence.size());
  if (options.initialize_by_relocalization && !options.relocalize)
    throw std::invalid_argument("evaluateTracking: initialize_by_relocalization needs a relocalize function");
  if (!initial_camera_from_model.matrix().allFinite())
    throw std::invalid_argument("evaluateTracking: initial_camera_from_model is not finite");

  TrackingEvaluation evaluation;
  if (options.model_points != nullptr) {
    const double exact_threshold_m = 0.1 * options.model_points->diameterM(); // BOP's and YCB-Video's 0.1 d
    evaluation.add_curve = AccuracyThresholdCurve(0.1, exact_threshold_m);
    evaluation.adds_curve = AccuracyThresholdCurve(0.1, exact_threshold_m);
  }
  evaluation.metric_a = DifferenceHistogram(kPooledBinWidth_m, kPooledRange_m);
  evaluation.metric_b = DifferenceHistogram(kPooledBinWidth_m, kPooledRange_m);
  evaluation.method = tracker.method();
  const bool keep = options.keep_per_frame_records;
  // A live camera's size() is only an upper bound (it ends with EndOfSequence), so the reservation is capped.
  if (keep)
    evaluation.frames.reserve(static_cast<std::size_t>(std::min(num_frames, 1 << 14)));
  tracker.reset(initial_camera_from_model);
  DepthFrame rendered_at_estimate, rendered_at_truth;
  TrackingReport report; // reused: the tracker then allocates nothing of its own per frame
  if (options.relocalize_after_uncertain_frames < 0 ||
      (options.relocalize_after_uncertain_frames > 0 && !options.relocalize))
    throw std::invalid_argument("evaluateTracking: relocalize_after_uncertain_frames must be non-negative and needs a "
                                "relocalize function");
  bool initialized = !options.initialize_by_relocalization;
  // The last frame with ground truth and a measurable estimate, for the per-frame RPE.
  std::optional<std::pair<Eigen::Isometry3d, Eigen::Isometry3d>> previous_truth_and_estimate;
  int uncertain_run = 0; // consecutive uncertain frames
  for (int i = 0; i < num_frames; ++i) {
    FrameEvaluation record;
    record.frame = i;
    SequenceFrame frame;
    try {
      try {
        frame = sequence.frame(i);
      } catch (const EndOfSequence& end) {
        evaluation.end_of_sequence = end.what();
        break;
      }
      if (initialized) {
        tracker.track(frame.depth, report);
      } else {
        report = TrackingReport();
        report.failure_reason = "not initialized yet";
      }
      // Lost (or not yet initialized): relocalize on this frame and, from a pose found, track it again.
      if (!report.tracked && options.relocalize) {
        const std::string lost_reason = report.failure_reason;
        if (const std::optional<Eigen::Isometry3d> found = options.relocalize(frame.depth)) {
          tracker.reset(*found);
          tracker.track(frame.depth, report);
          record.relocalized = true;
          initialized = true;
        } else {
          report.failure_reason = lost_reason + "; relocalization found no pose";
        }
      }
      uncertain_run = report.tracked && report.state == TrackingState::uncertain ? uncertain_run + 1 : 0;
      if (options.relocalize_after_uncertain_frames > 0 && uncertain_run >= options.relocalize_after_uncertain_frames) {
        uncertain_run = 0; // the next try after as many frames again
        const std::optional<Eigen::Isometry3d> found = options.relocalize(frame.depth);
        if (found && adoptRelocalizedPose(tracker, frame.depth, *found, report))
          record.relocalized = true;
      }
      record.failure = report.failure_reason;
      record.state = report.state;
      record.model_inlier_ratio = report.model_inlier_ratio;
      record.times = report.times;
      if (!report.icp.levels.empty())
        record.finest_level = report.icp.levels.back();
      for (const ProjectiveIcpLevelReport& level : report.icp.levels)
        record.iterations_per_level.push_back(level.iterations);
      record.held_directions = report.icp.last_constraints.held_directions;
    } catch (const InputError& error) {
      // An unreadable frame is one failed frame, not the end of the run.
      record.failure = error.what();
      report.icp.last_constraints = PointToPlaneConstraints(); // no step on this frame
      frame = SequenceFrame();
      frame.index = i;
      // Its timestamp is known without the file (the trajectory keeps it); its ground truth is left out, as for any
      // frame without depth, so that the error series and the resets cover the frames the tracker saw.
      frame.timestamp_s = sequence.frameHeader(i).timestamp_s;
    }
    record.timestamp_s = frame.timestamp_s;
    record.estimated_camera_from_model = tracker.pose();
    record.has_estimate = initialized;

    // Before the automatic initialization has found a pose there is no estimate to measure (nor to reset). A
    // non-finite estimate (which the tracker should never hand out) is not measured either: the renderer refuses it,
    // and its errors would poison the series.
    const bool measurable = record.has_estimate && record.estimated_camera_from_model.matrix().allFinite();
    const bool has_depth = !frame.depth.depth_m.empty() && measurable;
    if (has_depth) {
      model_renderer.render(record.estimated_camera_from_model, rendered_at_estimate);
      // Against the frame in the renderer's pinhole geometry, which is the tracker's undistorted copy when it
      // undistorts (and was given this frame: a frame that failed may have stopped before the undistortion).
      const bool undistorted = tracker.options().raw_filter.undistort && record.tracked();
      const DifferenceHistogram b =
          metricB(rendered_at_estimate, undistorted ? tracker.lastPinholeRawDepth() : frame.depth, kPooledBinWidth_m,
                  kPooledRange_m);
      evaluation.metric_b.accumulate(b);
      record.metric_b_median_abs_m = b.median_abs_m;
      record.metric_b_coarse_outlier_ratio = b.coarse_outlier_ratio;
      if (keep)
        evaluation.metric_b_median_abs_mm.push_back(b.median_abs_m * 1e3);
    }
    if (frame.ground_truth_camera_from_model && measurable) {
      const Eigen::Isometry3d& truth = *frame.ground_truth_camera_from_model;
      record.ground_truth_camera_from_model = truth;
      const PoseError error = computePoseError(truth, record.estimated_camera_from_model);
      record.error = error;
      if (report.icp.last_constraints.radius_m > 0.0) {
        const ConstrainedPoseError split =
            splitPoseError(truth, record.estimated_camera_from_model, report.icp.last_constraints);
        record.constrained_error_mm = split.constrained_m * 1e3;
        record.held_error_mm = split.held_m * 1e3;
        if (keep && record.tracked() && record.held_directions > 0) {
          evaluation.held_frames_constrained_error_mm.push_back(record.constrained_error_mm);
          evaluation.held_frames_held_error_mm.push_back(record.held_error_mm);
        }
      }
      if (keep && record.tracked()) {
        evaluation.tracked_estimates.push_back(record.estimated_camera_from_model);
        evaluation.tracked_ground_truths.push_back(truth);
      }
      if (keep) {
        evaluation.translation_error_mm.push_back(error.translation_m * 1e3);
        evaluation.camera_position_error_mm.push_back(error.camera_position_m * 1e3);
        evaluation.rotation_error_deg.push_back(error.rotation_deg);
        evaluation.quaternion_angle_deg.push_back(error.quaternion_angle_deg);
      }
      if (has_depth) {
        model_renderer.render(truth, rendered_at_truth);
        const DifferenceHistogram a =
            metricA(rendered_at_truth, rendered_at_estimate, kPooledBinWidth_m, kPooledRange_m);
        evaluation.metric_a.accumulate(a);
        record.metric_a_coarse_outlier_ratio = a.coarse_outlier_ratio;
      }
      if (previous_truth_and_estimate) {
        const TrajectoryErrorStatistics step =
            relativePoseError({previous_truth_and_estimate->first, truth},
                              {previous_truth_and_estimate->second, record.estimated_camera_from_model}, 1);
        record.rpe_translation_m = step.translation_rmse_m;
        record.rpe_rotation_deg = step.rotation_rmse_deg;
      }
      previous_truth_and_estimate.emplace(truth, record.estimated_camera_from_model);
      if (options.model_points != nullptr) {
        record.add_m = options.model_points->add(truth, record.estimated_camera_from_model);
        record.adds_m = options.model_points->addS(truth, record.estimated_camera_from_model);
      }
      if (options.four_point_reference != nullptr) {
        record.four_point_error_px = options.four_point_reference->errorPx(truth, record.estimated_camera_from_model);
        evaluation.num_four_point_tracked +=
            record.tracked() && record.four_point_error_px < options.four_point_reference->trackedThresholdPx() ? 1 : 0;
      }
      if (options.resets && exceedsResetLimits(error, options.reset_max_position_m, options.reset_max_rotation_deg)) {
        record.reset = true;
        tracker.reset(truth);
      }
    }
    if (frame.ground_truth_camera_from_model) {
      // Every frame with ground truth is on the curves: a frame without a usable pose as a failure.
      const bool usable = record.tracked() && std::isfinite(record.add_m);
      if (options.model_points != nullptr) {
        if (usable && std::isfinite(record.adds_m)) {
          evaluation.add_curve.add(record.add_m);
          evaluation.adds_curve.add(record.adds_m);
        } else {
          evaluation.add_curve.addFailure();
          evaluation.adds_curve.addFailure();
        }
      }
      evaluation.num_four_point_frames += options.four_point_reference != nullptr ? 1 : 0;
    }
    ++evaluation.num_evaluated_frames;
    ++evaluation.num_frames_in_state[static_cast<std::size_t>(record.state)];
    evaluation.num_frames_with_estimate += record.has_estimate ? 1 : 0;
    if (!record.tracked()) {
      ++evaluation.num_failed_frames;
      if (keep)
        evaluation.failed_frames.push_back(i);
    }
    if (record.reset) {
      ++evaluation.num_resets;
      if (keep)
        evaluation.reset_frames.push_back(i);
    }
    if (record.relocalized) {
      ++evaluation.num_relocalized_frames;
      if (evaluation.first_relocalized_frame < 0)
        evaluation.first_relocalized_frame = i;
      if (keep)
        evaluation.relocalized_frames.push_back(i);
    }
    if (!keep) {
      if (options.on_frame)
        options.on_frame(record);
      continue;
    }
    if (record.tracked())
      evaluation.tracked_frame_times.push_back(record.times);
    evaluation.frames.push_back(std::move(record));
    if (options.on_frame)
      options.on_frame(evaluation.frames.back());
  }
  evaluation.final_camera_from_model = tracker.pose();
  return evaluation;
}

} // namespace cad_tracking
} // namespace pcl
