#include <pcl/cad_tracking/evaluation/tracking_evaluation.h>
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

/** A DepthSequence streamed from frame 0 with a position of its own, so that evaluateTracking() on a const sequence
 * reads it as DepthSequence::next() would (readFrame()) without moving the sequence's stream position. */
class SequenceFromStart : public FrameSource
{
public:
  explicit SequenceFromStart(const DepthSequence& sequence)
      : sequence_(sequence)
  {}
  std::string name() const override
  {
    return sequence_.name();
  }
  CameraIntrinsics intrinsics() const override
  {
    return sequence_.intrinsics();
  }
  std::optional<int> length() const override
  {
    return sequence_.size();
  }
  std::optional<Eigen::Isometry3d> initialCameraFromModel() const override
  {
    return sequence_.initialCameraFromModel();
  }
  bool hasGroundTruth() const override
  {
    return sequence_.hasGroundTruth();
  }
  bool next(SequenceFrame& frame) override
  {
    if (index_ >= sequence_.size())
      return false;
    frame = sequence_.readFrame(index_++);
    return true;
  }
  std::string endReason() const override
  {
    return index_ >= sequence_.size() ? "the last of the " + std::to_string(sequence_.size()) + " frames was read"
                                      : std::string();
  }

private:
  const DepthSequence& sequence_;
  int index_ = 0;
};

} // namespace

TrackingEvaluator::TrackingEvaluator(DepthRenderer& model_renderer, const TrackingEvaluatorOptions& options)
    : renderer_(model_renderer)
    , options_(options)
{}

void
TrackingEvaluator::onStart(const FrameSource& source, const DepthTracker& tracker)
{
  const CameraIntrinsics intrinsics = source.intrinsics();
  const CameraIntrinsics& render_intrinsics = renderer_.getIntrinsics();
  if (render_intrinsics.width != intrinsics.width || render_intrinsics.height != intrinsics.height)
    throw std::invalid_argument("TrackingEvaluator: the model renderer draws " +
                                std::to_string(render_intrinsics.width) + " x " +
                                std::to_string(render_intrinsics.height) + " images, source " + source.name() +
                                " has " + std::to_string(intrinsics.width) + " x " + std::to_string(intrinsics.height));
  evaluation_ = TrackingEvaluation();
  previous_truth_and_estimate_.reset();
  if (options_.model_points != nullptr) {
    const double exact_threshold_m = 0.1 * options_.model_points->diameterM(); // BOP's and YCB-Video's 0.1 d
    evaluation_.add_curve = AccuracyThresholdCurve(0.1, exact_threshold_m);
    evaluation_.adds_curve = AccuracyThresholdCurve(0.1, exact_threshold_m);
  }
  evaluation_.metric_a = DifferenceHistogram(kPooledBinWidth_m, kPooledRange_m);
  evaluation_.metric_b = DifferenceHistogram(kPooledBinWidth_m, kPooledRange_m);
  evaluation_.method = tracker.method();
  source_has_length_ = source.length().has_value();
  // A source without a length (a live camera) may run for ever, so the reservation is capped.
  if (options_.keep_per_frame_records)
    evaluation_.frames.reserve(static_cast<std::size_t>(std::min(source.length().value_or(1 << 14), 1 << 14)));
}

void
TrackingEvaluator::onFrame(const LoopFrame& loop_frame, LoopRequests& requests)
{
  const SequenceFrame& frame = *loop_frame.frame;
  const TrackingReport& report = *loop_frame.report;
  const bool keep = options_.keep_per_frame_records;
  FrameEvaluation record;
  record.frame = frame.index;
  record.relocalized = loop_frame.relocalized;
  record.failure = report.failure_reason;
  record.state = report.state;
  record.model_inlier_ratio = report.model_inlier_ratio;
  record.times = report.times;
  if (!report.icp.levels.empty())
    record.finest_level = report.icp.levels.back();
  for (const ProjectiveIcpLevelReport& level : report.icp.levels)
    record.iterations_per_level.push_back(level.iterations);
  record.held_directions = report.icp.last_constraints.held_directions;
  record.timestamp_s = frame.timestamp_s;
  record.estimated_camera_from_model = loop_frame.estimated_camera_from_model;
  record.has_estimate = loop_frame.has_estimate;

  // Before the automatic initialization has found a pose there is no estimate to measure (nor to reset). A
  // non-finite estimate (which the tracker should never hand out) is not measured either: the renderer refuses it,
  // and its errors would poison the series.
  const bool measurable = record.has_estimate && record.estimated_camera_from_model.matrix().allFinite();
  const bool has_depth = frame.readable() && !frame.depth.depth_m.empty() && measurable;
  // The ground truth of a frame the tracker did not see (unreadable) is left out, so that the error series and the
  // resets cover the frames the tracker saw.
  const std::optional<Eigen::Isometry3d> truth_of_frame =
      frame.readable() ? frame.ground_truth_camera_from_model : std::nullopt;
  const DepthFrame* at_estimate = loop_frame.model_depth;
  if (has_depth) {
    if (at_estimate == nullptr) {
      renderer_.render(record.estimated_camera_from_model, rendered_at_estimate_);
      at_estimate = &rendered_at_estimate_;
    }
    const DifferenceHistogram b =
        metricB(*at_estimate, *loop_frame.pinhole_raw_depth, kPooledBinWidth_m, kPooledRange_m);
    evaluation_.metric_b.accumulate(b);
    record.metric_b_median_abs_m = b.median_abs_m;
    record.metric_b_coarse_outlier_ratio = b.coarse_outlier_ratio;
    if (keep)
      evaluation_.metric_b_median_abs_mm.push_back(b.median_abs_m * 1e3);
  }
  if (truth_of_frame && measurable) {
    const Eigen::Isometry3d& truth = *truth_of_frame;
    record.ground_truth_camera_from_model = truth;
    const PoseError error = computePoseError(truth, record.estimated_camera_from_model);
    record.error = error;
    if (report.icp.last_constraints.radius_m > 0.0) {
      const ConstrainedPoseError split =
          splitPoseError(truth, record.estimated_camera_from_model, report.icp.last_constraints);
      record.constrained_error_mm = split.constrained_m * 1e3;
      record.held_error_mm = split.held_m * 1e3;
      if (keep && record.tracked() && record.held_directions > 0) {
        evaluation_.held_frames_constrained_error_mm.push_back(record.constrained_error_mm);
        evaluation_.held_frames_held_error_mm.push_back(record.held_error_mm);
      }
    }
    if (keep && record.tracked()) {
      evaluation_.tracked_estimates.push_back(record.estimated_camera_from_model);
      evaluation_.tracked_ground_truths.push_back(truth);
    }
    if (keep) {
      evaluation_.translation_error_mm.push_back(error.translation_m * 1e3);
      evaluation_.camera_position_error_mm.push_back(error.camera_position_m * 1e3);
      evaluation_.rotation_error_deg.push_back(error.rotation_deg);
      evaluation_.quaternion_angle_deg.push_back(error.quaternion_angle_deg);
    }
    if (has_depth) {
      renderer_.render(truth, rendered_at_truth_);
      const DifferenceHistogram a = metricA(rendered_at_truth_, *at_estimate, kPooledBinWidth_m, kPooledRange_m);
      evaluation_.metric_a.accumulate(a);
      record.metric_a_coarse_outlier_ratio = a.coarse_outlier_ratio;
    }
    if (previous_truth_and_estimate_) {
      const TrajectoryErrorStatistics step =
          relativePoseError({previous_truth_and_estimate_->first, truth},
                            {previous_truth_and_estimate_->second, record.estimated_camera_from_model}, 1);
      record.rpe_translation_m = step.translation_rmse_m;
      record.rpe_rotation_deg = step.rotation_rmse_deg;
    }
    previous_truth_and_estimate_.emplace(truth, record.estimated_camera_from_model);
    if (options_.model_points != nullptr) {
      record.add_m = options_.model_points->add(truth, record.estimated_camera_from_model);
      record.adds_m = options_.model_points->addS(truth, record.estimated_camera_from_model);
    }
    if (options_.four_point_reference != nullptr) {
      record.four_point_error_px = options_.four_point_reference->errorPx(truth, record.estimated_camera_from_model);
      evaluation_.num_four_point_tracked +=
          record.tracked() && record.four_point_error_px < options_.four_point_reference->trackedThresholdPx() ? 1 : 0;
    }
    if (options_.resets && exceedsResetLimits(error, options_.reset_max_position_m, options_.reset_max_rotation_deg)) {
      record.reset = true;
      requests.reset_camera_from_model = truth;
    }
  }
  if (truth_of_frame) {
    // Every frame with ground truth is on the curves: a frame without a usable pose as a failure.
    const bool usable = record.tracked() && std::isfinite(record.add_m);
    if (options_.model_points != nullptr) {
      if (usable && std::isfinite(record.adds_m)) {
        evaluation_.add_curve.add(record.add_m);
        evaluation_.adds_curve.add(record.adds_m);
      } else {
        evaluation_.add_curve.addFailure();
        evaluation_.adds_curve.addFailure();
      }
    }
    evaluation_.num_four_point_frames += options_.four_point_reference != nullptr ? 1 : 0;
  }
  ++evaluation_.num_evaluated_frames;
  ++evaluation_.num_frames_in_state[static_cast<std::size_t>(record.state)];
  evaluation_.num_frames_with_estimate += record.has_estimate ? 1 : 0;
  if (!record.tracked()) {
    ++evaluation_.num_failed_frames;
    if (keep)
      evaluation_.failed_frames.push_back(record.frame);
  }
  if (record.reset) {
    ++evaluation_.num_resets;
    if (keep)
      evaluation_.reset_frames.push_back(record.frame);
  }
  if (record.relocalized) {
    ++evaluation_.num_relocalized_frames;
    if (evaluation_.first_relocalized_frame < 0)
      evaluation_.first_relocalized_frame = record.frame;
    if (keep)
      evaluation_.relocalized_frames.push_back(record.frame);
  }
  if (!keep) {
    if (options_.on_frame)
      options_.on_frame(record);
    return;
  }
  if (record.tracked())
    evaluation_.tracked_frame_times.push_back(record.times);
  evaluation_.frames.push_back(std::move(record));
  if (options_.on_frame)
    options_.on_frame(evaluation_.frames.back());
}

void
TrackingEvaluator::onEnd(const LoopResult& result)
{
  evaluation_.final_camera_from_model = result.final_camera_from_model;
  // Only a source without a length ends a run early for a reason worth saying; a dataset simply ran out.
  if (result.end == LoopEnd::source_ended && !source_has_length_)
    evaluation_.end_of_sequence = result.end_reason;
}

TrackingEvaluation
evaluateTracking(FrameSource& source, DepthTracker& tracker, DepthRenderer& model_renderer,
                 const Eigen::Isometry3d& initial_camera_from_model, const TrackingEvaluationOptions& options)
{
  if (options.initialize_by_relocalization && !options.relocalize)
    throw std::invalid_argument("evaluateTracking: initialize_by_relocalization needs a relocalize function");
  if (options.relocalize_after_uncertain_frames < 0 ||
      (options.relocalize_after_uncertain_frames > 0 && !options.relocalize))
    throw std::invalid_argument("evaluateTracking: relocalize_after_uncertain_frames must be non-negative and needs a "
                                "relocalize function");
  TrackingLoop loop(source, tracker);
  loop.setModelRenderer(&model_renderer);
  if (options.num_frames >= 0)
    loop.setMaxFrames(options.num_frames);
  std::optional<CallableRelocalization> relocalization;
  if (options.relocalize) {
    RelocalizationTriggers triggers;
    triggers.initialize = options.initialize_by_relocalization;
    triggers.after_uncertain_frames = options.relocalize_after_uncertain_frames;
    relocalization.emplace(options.relocalize, triggers);
    loop.setRelocalization(&*relocalization);
  }
  TrackingEvaluator evaluator(model_renderer, options);
  loop.addObserver(evaluator);
  loop.run(initial_camera_from_model);
  return evaluator.takeEvaluation();
}

TrackingEvaluation
evaluateTracking(const DepthSequence& sequence, DepthTracker& tracker, DepthRenderer& model_renderer,
                 const Eigen::Isometry3d& initial_camera_from_model, const TrackingEvaluationOptions& options)
{
  SequenceFromStart from_start(sequence);
  return evaluateTracking(from_start, tracker, model_renderer, initial_camera_from_model, options);
}

} // namespace cad_tracking
} // namespace pcl
