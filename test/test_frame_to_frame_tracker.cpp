// The frame-to-frame baseline (FrameToFrameTracker, the first paper's KinectFusion role) against the model-based
// tracker on ViSP's Castle-simu, through the library's evaluation loop (evaluateTracking()), and that loop itself:
// records, resets, metrics, unreadable frames. Every run uses the software renderer (no display); the noisy-depth test,
// bilateral-filtered, takes about 3 s on the 2-core development machine, each other test under 1.5 s.
#include <pcl/cad_tracking/evaluation/pose_errors.h>
#include <pcl/cad_tracking/evaluation/tracking_evaluation.h>
#include <pcl/cad_tracking/io/depth_sequence.h>
#include <pcl/cad_tracking/common/input_error.h>
#include <pcl/cad_tracking/model/cad_model_io.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/tracker/cad_model_tracker.h>
#include <pcl/cad_tracking/tracker/frame_to_frame_tracker.h>

#include "tracker_test_support.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <utility>
#include <vector>

using namespace pcl::cad_tracking;

namespace {

using test::softwareRendering;

/** Another sequence's frames, changed by loadFrame() in the subclasses below. */
class SequenceWrapper : public DepthSequence
{
public:
  explicit SequenceWrapper(std::unique_ptr<DepthSequence> wrapped)
      : wrapped_(std::move(wrapped))
  {}

  std::string name() const override
  {
    return wrapped_->name();
  }
  int size() const override
  {
    return wrapped_->size();
  }
  CameraIntrinsics intrinsics() const override
  {
    return wrapped_->intrinsics();
  }
  std::optional<Eigen::Isometry3d> initialCameraFromModel() const override
  {
    return wrapped_->initialCameraFromModel();
  }
  bool hasGroundTruth() const override
  {
    return wrapped_->hasGroundTruth();
  }
  std::vector<CadModelPart> modelParts() const override
  {
    return wrapped_->modelParts();
  }

protected:
  SequenceFrame loadFrame(int index) const override
  {
    return wrapped_->frame(index);
  }

private:
  std::unique_ptr<DepthSequence> wrapped_;
};

/** Gaussian noise added along the optical axis, sigma(z) = 1.2 mm + 1.9 mm (z - 0.4 m)^2 / m^2 (Nguyen et al. 2012's
 * axial noise of the Kinect v1, the first paper's sensor). Each frame's noise is seeded by its index, so a frame reads
 * the same whenever it is loaded. Castle-simu itself is exact rendered depth, on which frame-to-frame alignment
 * hardly drifts at all (see the tests below). */
class NoisySequence : public SequenceWrapper
{
public:
  using SequenceWrapper::SequenceWrapper;

protected:
  SequenceFrame loadFrame(int index) const override
  {
    SequenceFrame frame = SequenceWrapper::loadFrame(index);
    std::mt19937 generator(static_cast<std::mt19937::result_type>(index + 1));
    std::normal_distribution<float> unit_normal(0.0f, 1.0f);
    for (float& depth_m : frame.depth.depth_m)
      if (std::isfinite(depth_m))
        depth_m += (0.0012f + 0.0019f * (depth_m - 0.4f) * (depth_m - 0.4f)) * unit_normal(generator);
    return frame;
  }
};

/** Frame `unreadable` raises an InputError, as a missing or corrupt file does. */
class SequenceWithUnreadableFrame : public SequenceWrapper
{
public:
  SequenceWithUnreadableFrame(std::unique_ptr<DepthSequence> wrapped, int unreadable)
      : SequenceWrapper(std::move(wrapped))
      , unreadable_(unreadable)
  {}

protected:
  SequenceFrame loadFrame(int index) const override
  {
    if (index == unreadable_)
      throw InputError("frame_" + std::to_string(index) + ".bin", 0, "unreadable for the test");
    return SequenceWrapper::loadFrame(index);
  }

private:
  int unreadable_;
};

/** Castle-simu, its model and a software renderer of the model for the metrics, once per suite. */
class CastleSimuEvaluation : public ::testing::Test
{
protected:
  static void SetUpTestSuite()
  {
    sequence_ = openCastleSimuSequence().release();
    model_ = new TriangleMesh(loadCadModel(sequence_->modelParts()));
    renderer_ = new DepthRenderer(DepthRendererBackend::SOFTWARE);
    renderer_->setModel(*model_);
    renderer_->setIntrinsics(sequence_->intrinsics());
  }
  static void TearDownTestSuite()
  {
    delete renderer_;
    delete model_;
    delete sequence_;
    renderer_ = nullptr;
    model_ = nullptr;
    sequence_ = nullptr;
  }

  /** evaluateTracking() with the model-based tracker (its own renderer serves the metrics) or the baseline. */
  static TrackingEvaluation evaluate(const DepthSequence& sequence, const std::string& method,
                                     const Eigen::Isometry3d& initial_pose,
                                     const TrackingEvaluationOptions& options = TrackingEvaluationOptions(),
                                     const TrackerOptions& tracker_options = softwareRendering())
  {
    if (method == "model") {
      CadModelTracker tracker(*model_, sequence.intrinsics(), tracker_options);
      return evaluateTracking(sequence, tracker, tracker.renderer(), initial_pose, options);
    }
    FrameToFrameTracker tracker(sequence.intrinsics(), tracker_options);
    return evaluateTracking(sequence, tracker, *renderer_, initial_pose, options);
  }

  static double medianTotalMs(const TrackingEvaluation& evaluation)
  {
    std::vector<double> total_ms;
    for (const StageTimes& times : evaluation.tracked_frame_times)
      total_ms.push_back(times.total_ms);
    return summarize(total_ms).median_abs;
  }

  static void print(const char* what, const TrackingEvaluation& evaluation)
  {
    const ErrorStatistics translation = summarize(evaluation.translation_error_mm);
    const ErrorStatistics position = summarize(evaluation.camera_position_error_mm);
    std::printf("%-34s %-14s translation mean %.4f max %.4f final %.4f mm; camera position mean %.4f max %.4f final "
                "%.4f mm; median %.1f ms per frame\n",
                what, evaluation.method.c_str(), translation.mean_abs, translation.max_abs,
                evaluation.translation_error_mm.back(), position.mean_abs, position.max_abs,
                evaluation.camera_position_error_mm.back(), medianTotalMs(evaluation));
  }

  static inline DepthSequence* sequence_ = nullptr;
  static inline TriangleMesh* model_ = nullptr;
  static inline DepthRenderer* renderer_ = nullptr;
};

} // namespace

TEST_F(CastleSimuEvaluation, OnNoisyDepthTheBaselineDriftsAndTheModelBasedTrackerDoesNot)
{
  // Both tracked from frame 0's ground truth through all 40 frames with Kinect-like noise: the baseline's error is
  // small after one frame and grows as the increments' errors add up; the model-based tracker's stays at its level.
  const NoisySequence noisy(openCastleSimuSequence());
  const Eigen::Isometry3d start = *noisy.initialCameraFromModel();
  // KinectFusion's bilateral filter on the raw depth: without it, per-pixel noise of a millimetre at 0.8 mm pixel
  // spacing turns most full-resolution normals past the 20 deg gate and both trackers lose the frames.
  TrackerOptions filtered = softwareRendering();
  filtered.raw_filter.bilateral = true;
  const TrackingEvaluation model = evaluate(noisy, "model", start, TrackingEvaluationOptions(), filtered);
  const TrackingEvaluation baseline = evaluate(noisy, "frame_to_frame", start, TrackingEvaluationOptions(), filtered);
  print("Castle-simu + Kinect v1 noise:", model);
  print("Castle-simu + Kinect v1 noise:", baseline);
  for (const TrackingEvaluation* run : {&model, &baseline}) {
    EXPECT_EQ(run->frames.size(), 40u) << run->method;
    EXPECT_TRUE(run->failed_frames.empty()) << run->method;
    EXPECT_TRUE(run->reset_frames.empty()) << run->method;
  }
  // Measured (camera position error): model-based mean 0.12 mm, max 0.28 mm, final 0.16 mm; baseline 0.076 mm after
  // frame 1, mean 0.81 mm, final 1.43 mm. Over three other noise seeds: model-based mean 0.13-0.14, max 0.30-0.33,
  // final 0.16-0.28 mm; baseline 0.24 mm after frame 1 at worst, mean 0.84-0.92, final 1.50-1.63 mm.
  const ErrorStatistics model_position = summarize(model.camera_position_error_mm);
  const ErrorStatistics baseline_position = summarize(baseline.camera_position_error_mm);
  EXPECT_LT(model_position.mean_abs, 0.25);
  EXPECT_LT(model_position.max_abs, 0.5);
  EXPECT_LT(baseline.camera_position_error_mm[1], 0.4);
  EXPECT_GT(baseline.camera_position_error_mm.back(), 4.0 * model.camera_position_error_mm.back());
  EXPECT_GT(baseline_position.mean_abs, 3.0 * model_position.mean_abs);
  EXPECT_LT(baseline_position.max_abs, 3.0) << "drift, not a loss";
}

TEST_F(CastleSimuEvaluation, OnExactDepthTheBaselineStaysAsCloseAsTheIncompleteModelIsBiased)
{
  // Castle-simu is rendered depth without noise: aligning a frame to the previous one is then almost exact, and the
  // baseline stays within a tenth of a millimetre, as close as the model-based tracker, which carries the bias of a
  // model that lacks a fifth of the scene (0.03 mm mean; docs/ACCURACY.md).
  const Eigen::Isometry3d start = *sequence_->initialCameraFromModel();
  const TrackingEvaluation model = evaluate(*sequence_, "model", start);
  const TrackingEvaluation baseline = evaluate(*sequence_, "frame_to_frame", start);
  print("Castle-simu (exact depth):", model);
  print("Castle-simu (exact depth):", baseline);
  EXPECT_TRUE(baseline.failed_frames.empty());
  EXPECT_TRUE(baseline.reset_frames.empty());
  EXPECT_LT(summarize(model.translation_error_mm).mean_abs, 0.1);
  const std::vector<double>& position_mm = baseline.camera_position_error_mm;
  ASSERT_EQ(position_mm.size(), 40u);
  EXPECT_EQ(position_mm[0], 0.0) << "frame 0 is the reference, at the initial pose";
  EXPECT_LT(position_mm[1], 0.05) << "measured 0.038 mm: the reference's smoothed raw normals, not exact ones";
  double first_mm = 0.0, last_mm = 0.0;
  for (int k = 0; k < 5; ++k) {
    first_mm += position_mm[1 + k] / 5.0;
    last_mm += position_mm[35 + k] / 5.0;
  }
  // Without noise there is too little to drift on: measured 0.05-0.07 mm over frames 1-5 and over 35-39 (with the
  // coarse levels' association windows and least squares and the smoothed raw normals, which are the baseline's
  // point-to-plane normals; before them 0.01 and 0.05 mm). The drift the baseline shows on Kinect noise is the test
  // above.
  EXPECT_LT(first_mm, 0.1);
  EXPECT_LT(last_mm, 0.1);
}

TEST_F(CastleSimuEvaluation, BaselineReferenceAfterResetAndAfterAFailedFrame)
{
  FrameToFrameTracker tracker(sequence_->intrinsics(), softwareRendering());
  EXPECT_EQ(tracker.method(), "frame_to_frame");
  const Eigen::Isometry3d start = *sequence_->initialCameraFromModel();
  tracker.reset(start);
  EXPECT_FALSE(tracker.hasReference());

  // The first frame only becomes the reference.
  TrackingReport report;
  tracker.track(sequence_->frame(0).depth, report);
  EXPECT_TRUE(report.tracked) << report.failure_reason;
  EXPECT_TRUE(report.icp.levels.empty());
  EXPECT_TRUE(tracker.hasReference());
  EXPECT_TRUE(tracker.pose().isApprox(start));
  EXPECT_TRUE(report.camera_from_model.isApprox(start));

  // Unusable frames fail, keep the pose and keep the reference.
  tracker.track(DepthFrame(640, 480), report);
  EXPECT_FALSE(report.tracked);
  EXPECT_NE(report.failure_reason.find("no valid depth"), std::string::npos) << report.failure_reason;
  tracker.track(DepthFrame(320, 240), report);
  EXPECT_FALSE(report.tracked);
  EXPECT_NE(report.failure_reason.find("320 x 240"), std::string::npos) << report.failure_reason;
  EXPECT_TRUE(tracker.pose().isApprox(start));

  // So frame 2 is aligned to frame 0 across the gap, and lands on its ground truth.
  const SequenceFrame frame_2 = sequence_->frame(2);
  tracker.track(frame_2.depth, report);
  ASSERT_TRUE(report.tracked) << report.failure_reason;
  EXPECT_EQ(report.icp.levels.size(), 3u);
  EXPECT_GT(report.times.pose_update_ms, 0.0);
  EXPECT_EQ(report.times.render_ms, 0.0);
  EXPECT_LT(computePoseError(*frame_2.ground_truth_camera_from_model, tracker.pose()).camera_position_m, 2e-5);

  // A reset forgets the reference: the next frame is stored at the reset pose.
  const Eigen::Isometry3d truth_3 = *sequence_->frame(3).ground_truth_camera_from_model;
  tracker.reset(truth_3);
  EXPECT_FALSE(tracker.hasReference());
  tracker.track(sequence_->frame(3).depth, report);
  EXPECT_TRUE(report.tracked);
  EXPECT_TRUE(report.icp.levels.empty());
  EXPECT_TRUE(tracker.pose().isApprox(truth_3));
  const SequenceFrame frame_4 = sequence_->frame(4);
  tracker.track(frame_4.depth, report);
  EXPECT_TRUE(report.tracked) << report.failure_reason;
  // One exact frame pair: 23 micrometres (measured; the reference's normals are the raw frame's, smoothed).
  EXPECT_LT(computePoseError(*frame_4.ground_truth_camera_from_model, tracker.pose()).camera_position_m, 5e-5);
}

TEST_F(CastleSimuEvaluation, BaselineFusedAndModularPathsAgree)
{
  // The baseline runs the same ICP as the model-based tracker; on raw targets too, its fused path must match PCL's
  // modular one.
  TrackerOptions modular_options = softwareRendering();
  modular_options.use_fused_path = false;
  FrameToFrameTracker fused(sequence_->intrinsics(), softwareRendering());
  FrameToFrameTracker modular(sequence_->intrinsics(), modular_options);
  const Eigen::Isometry3d start = *sequence_->initialCameraFromModel();
  fused.reset(start);
  modular.reset(start);
  for (int i = 0; i < 4; ++i) {
    const DepthFrame depth = sequence_->frame(i).depth;
    const TrackingReport fused_report = fused.track(depth);
    const TrackingReport modular_report = modular.track(depth);
    ASSERT_TRUE(fused_report.tracked && modular_report.tracked) << i;
    const PoseError difference = computePoseError(modular.pose(), fused.pose());
    EXPECT_LT(difference.translation_m, 1e-6) << i;
    EXPECT_LT(difference.rotation_deg, 1e-4) << i;
  }
}

TEST_F(CastleSimuEvaluation, EvaluationRecordsEveryFrameResetsAFarPoseAndMeasuresMetrics)
{
  // Started 30 cm off, both trackers exceed the 20 cm limit on frame 0 and are reset to its ground truth: the
  // model-based tracker finds no overlap there, the baseline takes frame 0 as its reference at the wrong pose.
  const Eigen::Isometry3d truth_0 = *sequence_->frame(0).ground_truth_camera_from_model;
  Eigen::Isometry3d far_off = truth_0;
  far_off.translation().x() += 0.3;
  TrackingEvaluationOptions options;
  options.num_frames = 8;
  int callbacks = 0;
  options.on_frame = [&](const FrameEvaluation& record) { EXPECT_EQ(record.frame, callbacks++); };
  for (const std::string method : {"model", "frame_to_frame"}) {
    callbacks = 0;
    const TrackingEvaluation run = evaluate(*sequence_, method, far_off, options);
    EXPECT_EQ(run.method, method);
    ASSERT_EQ(run.frames.size(), 8u) << method;
    EXPECT_EQ(callbacks, 8) << method;
    EXPECT_EQ(run.reset_frames, std::vector<int>{0}) << method;
    EXPECT_TRUE(run.frames[0].reset) << method;
    EXPECT_GT(run.frames[0].error->camera_position_m, 0.2) << method;
    EXPECT_EQ(run.frames[0].tracked(), method == "frame_to_frame") << run.frames[0].failure;
    for (std::size_t i = 1; i < run.frames.size(); ++i) {
      const FrameEvaluation& record = run.frames[i];
      EXPECT_TRUE(record.tracked()) << method << " frame " << i << ": " << record.failure;
      EXPECT_FALSE(record.reset) << method << " frame " << i;
      ASSERT_TRUE(record.error.has_value());
      // After the reset, within the first frame's motion of the truth (the baseline keeps that offset).
      EXPECT_LT(record.error->camera_position_m, 0.005) << method << " frame " << i;
      EXPECT_TRUE(std::isfinite(record.metric_b_median_abs_m));
      EXPECT_TRUE(std::isfinite(record.metric_a_coarse_outlier_ratio));
      // The baseline's frame 1 follows its reset: it only becomes the reference, without ICP.
      const bool new_reference = method == "frame_to_frame" && i == 1;
      EXPECT_EQ(record.finest_level.inliers > 10000u, !new_reference) << method << " frame " << i;
      EXPECT_GT(record.times.total_ms, 0.0);
    }
    EXPECT_EQ(run.translation_error_mm.size(), 8u);
    EXPECT_EQ(run.metric_b_median_abs_mm.size(), 8u);
    EXPECT_GT(run.metric_a.pixels, 0u);
    EXPECT_GT(run.metric_b.pixels, 0u);
    EXPECT_EQ(run.tracked_frame_times.size(), 8u - run.failed_frames.size());
    EXPECT_EQ(run.tracked_estimates.size(), run.tracked_frame_times.size());
    EXPECT_TRUE(run.final_camera_from_model.isApprox(run.frames.back().estimated_camera_from_model));
  }

  // Without resets the far pose stays in the record.
  options.resets = false;
  options.on_frame = nullptr;
  const TrackingEvaluation no_reset = evaluate(*sequence_, "frame_to_frame", far_off, options);
  EXPECT_TRUE(no_reset.reset_frames.empty());
  EXPECT_GT(no_reset.frames.back().error->camera_position_m, 0.2);
}

TEST_F(CastleSimuEvaluation, ObjectPoseMetricsCountEveryGroundTruthFrameAndStreamingKeepsTheSameCounts)
{
  // Issue 15's metrics inside the evaluation loop, and keep_per_frame_records = false (issue 14) giving the same counts.
  // The first frame starts 5 m behind the camera, where the model is out of view: a lost frame, a failure on the ADD
  // curves, then reset to the ground truth (the paper's rule) and tracked.
  const ModelPoints points(*model_, 1000, 3);
  const FourPointReprojection four_points(*model_, sequence_->intrinsics());
  TrackingEvaluationOptions options;
  options.num_frames = 6;
  options.model_points = &points;
  options.four_point_reference = &four_points;
  Eigen::Isometry3d behind = *sequence_->initialCameraFromModel();
  behind.translation().z() -= 5.0;
  const TrackingEvaluation kept = evaluate(*sequence_, "model", behind, options);
  ASSERT_EQ(kept.frames.size(), 6u);
  EXPECT_FALSE(kept.frames[0].tracked());
  int untracked = 0;
  for (const FrameEvaluation& record : kept.frames) {
    ASSERT_TRUE(record.ground_truth_camera_from_model);
    untracked += record.tracked() ? 0 : 1;
    // The record's values are the metrics' own for its poses.
    EXPECT_DOUBLE_EQ(record.add_m, points.add(*record.ground_truth_camera_from_model, record.estimated_camera_from_model));
    EXPECT_DOUBLE_EQ(record.adds_m,
                     points.addS(*record.ground_truth_camera_from_model, record.estimated_camera_from_model));
    EXPECT_LE(record.adds_m, record.add_m + 1e-9);
    if (record.tracked()) {
      EXPECT_LT(record.add_m, 0.002) << "frame " << record.frame; // tracked from the ground truth on exact depth
      EXPECT_LT(record.four_point_error_px, 1.0) << "frame " << record.frame;
    }
  }
  EXPECT_EQ(untracked, 1);
  EXPECT_EQ(kept.add_curve.count(), 6u);
  EXPECT_EQ(kept.add_curve.failureCount(), 1u);
  EXPECT_EQ(kept.adds_curve.failureCount(), 1u);
  EXPECT_NEAR(kept.add_curve.ratioBelowExactThreshold(), 5.0 / 6.0, 1e-12); // 0.1 d is 39 mm here
  EXPECT_GT(kept.add_curve.auc(), 0.8);                                     // 5 frames near 1, one failure at 0
  EXPECT_LT(kept.add_curve.auc(), 5.0 / 6.0 + 1e-12);
  EXPECT_EQ(kept.num_four_point_frames, 6);
  EXPECT_EQ(kept.num_four_point_tracked, 5);

  options.keep_per_frame_records = false;
  int records_seen = 0;
  options.on_frame = [&](const FrameEvaluation&) { ++records_seen; };
  const TrackingEvaluation streamed = evaluate(*sequence_, "model", behind, options);
  EXPECT_EQ(records_seen, 6);
  EXPECT_TRUE(streamed.frames.empty());
  EXPECT_TRUE(streamed.translation_error_mm.empty());
  EXPECT_TRUE(streamed.failed_frames.empty());
  EXPECT_EQ(streamed.num_evaluated_frames, 6);
  EXPECT_EQ(streamed.num_failed_frames, kept.num_failed_frames);
  EXPECT_EQ(streamed.num_resets, kept.num_resets);
  EXPECT_EQ(kept.num_resets, static_cast<int>(kept.reset_frames.size()));
  EXPECT_EQ(streamed.num_frames_in_state, kept.num_frames_in_state);
  EXPECT_EQ(streamed.add_curve.failureCount(), kept.add_curve.failureCount());
  EXPECT_DOUBLE_EQ(streamed.add_curve.auc(), kept.add_curve.auc());
  EXPECT_EQ(streamed.metric_a.pixels, kept.metric_a.pixels);
}

TEST_F(CastleSimuEvaluation, AnUnreadableFrameIsOneFailedFrame)
{
  const SequenceWithUnreadableFrame sequence(openCastleSimuSequence(), 2);
  TrackingEvaluationOptions options;
  options.num_frames = 5;
  const TrackingEvaluation run = evaluate(sequence, "model", *sequence.initialCameraFromModel(), options);
  ASSERT_EQ(run.frames.size(), 5u);
  EXPECT_EQ(run.failed_frames, std::vector<int>{2});
  const FrameEvaluation& unreadable = run.frames[2];
  EXPECT_NE(unreadable.failure.find("frame_2.bin"), std::string::npos) << unreadable.failure;
  EXPECT_FALSE(unreadable.error.has_value());
  EXPECT_TRUE(std::isnan(unreadable.metric_b_median_abs_m));
  EXPECT_EQ(unreadable.times.total_ms, 0.0);
  EXPECT_EQ(unreadable.finest_level.inliers, 0u);
  EXPECT_TRUE(unreadable.iterations_per_level.empty());
  EXPECT_TRUE(run.frames[3].tracked()) << run.frames[3].failure;
  // Iterations per level, coarsest first, within the schedule {10, 5, 4}; Castle-simu's steps reach the epsilon
  // before the schedule ends at level 0 (measured 2-3 iterations there).
  const std::vector<int>& iterations = run.frames[3].iterations_per_level;
  ASSERT_EQ(iterations.size(), 3u);
  const std::vector<int> schedule = TrackerOptions().icp.iterations_per_level;
  for (std::size_t l = 0; l < 3; ++l) {
    EXPECT_GE(iterations[l], 1) << "level index " << l;
    EXPECT_LE(iterations[l], schedule[l]) << "level index " << l;
  }
  EXPECT_LT(iterations[2], schedule[2]);
  EXPECT_EQ(run.translation_error_mm.size(), 4u);
  EXPECT_EQ(run.metric_b_median_abs_mm.size(), 4u);

  // A renderer of another image size cannot measure the sequence.
  DepthRenderer small(DepthRendererBackend::SOFTWARE);
  small.setModel(*model_);
  small.setIntrinsics(sequence_->intrinsics().scaledToLevel(1));
  FrameToFrameTracker tracker(sequence_->intrinsics(), softwareRendering());
  EXPECT_THROW(evaluateTracking(*sequence_, tracker, small, *sequence_->initialCameraFromModel()),
               std::invalid_argument);
}
