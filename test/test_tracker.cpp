// CadModelTracker on real data: ViSP's Castle-simu (exact ground truth) and castel (real Intel SR300 frames), plus the
// frames a tracker must survive: no depth, wrong size, the model out of view.
#include <pcl/cad_tracking/evaluation/pose_errors.h>
#include <pcl/cad_tracking/evaluation/reprojection_metrics.h>
#include <pcl/cad_tracking/io/depth_sequence.h>
#include <pcl/cad_tracking/io/pose_io.h>
#include <pcl/cad_tracking/model/cad_model_io.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/tracker/cad_model_tracker.h>

#include <gtest/gtest.h>

#include <cstdio>

using namespace pcl::cad_tracking;

namespace {

struct RunSummary
{
  int frames = 0;
  int failures = 0;
  int resets = 0;
  ErrorStatistics translation_mm, rotation_deg;
  double max_metric_b_median_mm = 0.0;
  Eigen::Isometry3d final_pose = Eigen::Isometry3d::Identity();
};

/** Tracks a whole sequence the way pcl_cad_track does (resets beyond 20 cm / 10 deg when there is ground truth). */
RunSummary
trackSequence(const DepthSequence& sequence, const std::vector<CadModelPart>& parts,
              const TrackerOptions& options = TrackerOptions())
{
  CadModelTracker tracker(loadCadModel(parts), sequence.intrinsics(), options);
  tracker.reset(*sequence.initialCameraFromModel());
  RunSummary summary;
  std::vector<double> translation_mm, rotation_deg;
  DepthFrame rendered;
  for (int i = 0; i < sequence.size(); ++i) {
    const SequenceFrame frame = sequence.frame(i);
    const TrackingReport report = tracker.track(frame.depth);
    ++summary.frames;
    summary.failures += report.tracked ? 0 : 1;
    tracker.renderer().render(tracker.pose(), rendered);
    summary.max_metric_b_median_mm =
        std::max(summary.max_metric_b_median_mm, metricB(rendered, frame.depth).median_abs_m * 1e3);
    if (frame.ground_truth_camera_from_model) {
      const PoseError error = computePoseError(*frame.ground_truth_camera_from_model, tracker.pose());
      translation_mm.push_back(error.translation_m * 1e3);
      rotation_deg.push_back(error.rotation_deg);
      if (exceedsResetLimits(error)) {
        ++summary.resets;
        tracker.reset(*frame.ground_truth_camera_from_model);
      }
    }
  }
  if (!translation_mm.empty()) {
    summary.translation_mm = summarize(translation_mm);
    summary.rotation_deg = summarize(rotation_deg);
  }
  summary.final_pose = tracker.pose();
  return summary;
}

std::vector<CadModelPart>
castleSimuVrmlAndCube(const DepthSequence& sequence)
{
  std::vector<CadModelPart> parts = sequence.modelParts();
  parts.front().path = CastleSimuDataset::defaultRoot() + "/Models/chateau.wrl";
  return parts;
}

} // namespace

TEST(TrackerOnCastleSimu, DefaultOptionsMeetTheAccuracyTargets)
{
  // The dataset's own model (.cao castle + cube), default options. Targets (the tracker issue): 0 resets, mean
  // <= 0.4 mm and 0.08 deg, max <= 1.0 mm and 0.2 deg; ViSP 3.5's dense depth tracker measured 0.80 mm / 0.14 deg
  // mean, 1.14 mm / 0.25 deg max on these frames. Measured here: mean 0.030 mm / 0.0049 deg, max 0.054 mm / 0.011 deg.
  const std::unique_ptr<DepthSequence> sequence = openCastleSimuSequence();
  const RunSummary run = trackSequence(*sequence, sequence->modelParts());
  EXPECT_EQ(run.frames, 40);
  EXPECT_EQ(run.failures, 0);
  EXPECT_EQ(run.resets, 0);
  EXPECT_LE(run.translation_mm.mean_abs, 0.4);
  EXPECT_LE(run.rotation_deg.mean_abs, 0.08);
  EXPECT_LE(run.translation_mm.max_abs, 1.0);
  EXPECT_LE(run.rotation_deg.max_abs, 0.2);
  // Tighter, at the measured values with a margin, so that a regression shows long before the targets do.
  EXPECT_LT(run.translation_mm.mean_abs, 0.06);
  EXPECT_LT(run.rotation_deg.mean_abs, 0.01);
  std::printf("Castle-simu, .cao + cube, defaults: translation mean %.4f max %.4f mm, rotation mean %.5f max %.5f "
              "deg\n",
              run.translation_mm.mean_abs, run.translation_mm.max_abs, run.rotation_deg.mean_abs,
              run.rotation_deg.max_abs);

  // One ICP iteration per level: the paper found it almost as good. Measured 0.18 mm / 0.078 deg mean.
  TrackerOptions one_each;
  one_each.icp.iterations_per_level = {1, 1, 1};
  const RunSummary quick = trackSequence(*sequence, sequence->modelParts(), one_each);
  EXPECT_EQ(quick.failures, 0);
  EXPECT_EQ(quick.resets, 0);
  EXPECT_LT(quick.translation_mm.mean_abs, 0.3);
  EXPECT_LT(quick.rotation_deg.mean_abs, 0.12);
  std::printf("Castle-simu, .cao + cube, {1,1,1}: translation mean %.4f max %.4f mm, rotation mean %.5f max %.5f deg\n",
              quick.translation_mm.mean_abs, quick.translation_mm.max_abs, quick.rotation_deg.mean_abs,
              quick.rotation_deg.max_abs);
}

TEST(TrackerOnCastleSimu, ThePapersLeastSquaresIsBiasedByWhatTheModelLacks)
{
  // Plain least squares, as in the paper: measured mean 0.58 mm / 0.28 deg, max 1.47 mm / 0.66 deg. The error grows
  // from frame 12 as the gate and slope in front of the tower, which the .cao lacks, fill more of the view and pair
  // with the modelled surfaces behind them within the 50 mm / 20 deg gates (docs/ACCURACY.md).
  const std::unique_ptr<DepthSequence> sequence = openCastleSimuSequence();
  TrackerOptions least_squares;
  least_squares.icp.tukey_weighting = false;
  const RunSummary run = trackSequence(*sequence, sequence->modelParts(), least_squares);
  EXPECT_EQ(run.failures, 0);
  EXPECT_EQ(run.resets, 0);
  EXPECT_GT(run.translation_mm.mean_abs, 0.3);
  EXPECT_LT(run.translation_mm.mean_abs, 0.7);
  EXPECT_LT(run.translation_mm.max_abs, 1.7);
  std::printf("Castle-simu, .cao + cube, least squares: translation mean %.3f max %.3f mm, rotation mean %.4f max "
              "%.4f deg\n",
              run.translation_mm.mean_abs, run.translation_mm.max_abs, run.rotation_deg.mean_abs,
              run.rotation_deg.max_abs);
}

TEST(TrackerOnCastleSimu, CompleteSceneModelTracksToHundredthsOfAMillimetre)
{
  // The scene the frames were rendered from (chateau.wrl + cube), defaults.
  const std::unique_ptr<DepthSequence> sequence = openCastleSimuSequence();
  const RunSummary run = trackSequence(*sequence, castleSimuVrmlAndCube(*sequence));
  EXPECT_EQ(run.failures, 0);
  EXPECT_EQ(run.resets, 0);
  EXPECT_LT(run.translation_mm.mean_abs, 0.05);
  EXPECT_LT(run.translation_mm.max_abs, 0.1);
  EXPECT_LT(run.rotation_deg.mean_abs, 0.005);
  EXPECT_LT(run.rotation_deg.max_abs, 0.01);
  std::printf("Castle-simu, .wrl + cube: mean %.4f mm / %.5f deg, max %.4f mm / %.5f deg\n",
              run.translation_mm.mean_abs, run.rotation_deg.mean_abs, run.translation_mm.max_abs,
              run.rotation_deg.max_abs);
}

TEST(TrackerOnCastel, RealFramesTrackToTheEndCloseToVisp)
{
  const std::unique_ptr<DepthSequence> sequence = openVispCastelSequence();
  const RunSummary run = trackSequence(*sequence, sequence->modelParts());
  EXPECT_EQ(run.frames, 30);
  EXPECT_EQ(run.failures, 0);
  EXPECT_LE(run.max_metric_b_median_mm, 3.0); // measured 0.99 mm at worst
  // Consistency, not ground truth: where ViSP 3.5's dense depth tracker ends frame 29 from the same start.
  const Eigen::Isometry3d visp =
      parsePoseText("0.06099 0.09478 0.32944 -2.75485 0.03672 -0.16973", "ViSP's final castel pose");
  const PoseError difference = computePoseError(visp, run.final_pose);
  EXPECT_LT(difference.translation_m, 0.005);
  EXPECT_LT(difference.rotation_deg, 1.0);
  std::printf("castel: worst per-frame metric B median %.3f mm; final pose %.2f mm / %.3f deg from ViSP's\n",
              run.max_metric_b_median_mm, difference.translation_m * 1e3, difference.rotation_deg);
}

TEST(TrackerFailures, UnusableFramesAreFlaggedAndTrackingContinues)
{
  const std::unique_ptr<DepthSequence> sequence = openCastleSimuSequence();
  CadModelTracker tracker(loadCadModel(sequence->modelParts()), sequence->intrinsics());
  const Eigen::Isometry3d start = *sequence->initialCameraFromModel();
  tracker.reset(start);

  const DepthFrame no_depth(640, 480);
  TrackingReport report = tracker.track(no_depth);
  EXPECT_FALSE(report.tracked);
  EXPECT_NE(report.failure_reason.find("no valid depth"), std::string::npos) << report.failure_reason;
  EXPECT_TRUE(tracker.pose().isApprox(start));

  const DepthFrame wrong_size(320, 240);
  report = tracker.track(wrong_size);
  EXPECT_FALSE(report.tracked);
  EXPECT_NE(report.failure_reason.find("320 x 240"), std::string::npos) << report.failure_reason;

  // The model out of view: the tracker's pose looks away from it, so nothing is rendered.
  Eigen::Isometry3d away = start;
  away.translation().z() -= 5.0; // the model 5 m behind the camera
  tracker.reset(away);
  report = tracker.track(sequence->frame(0).depth);
  EXPECT_FALSE(report.tracked);
  EXPECT_NE(report.failure_reason.find("model in view"), std::string::npos) << report.failure_reason;
  EXPECT_TRUE(tracker.pose().isApprox(away));
  EXPECT_TRUE(tracker.pose().matrix().allFinite());

  // Back in view, the next frame tracks again.
  tracker.reset(start);
  report = tracker.track(sequence->frame(1).depth);
  EXPECT_TRUE(report.tracked) << report.failure_reason;
  const PoseError error = computePoseError(*sequence->frame(1).ground_truth_camera_from_model, tracker.pose());
  EXPECT_LT(error.translation_m, 1e-3);
  EXPECT_GT(report.times.total_ms, 0.0);
  EXPECT_GT(report.times.render_ms, 0.0);
}
