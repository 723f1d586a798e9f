// GlobalPoseSearch (automatic initialization from no prior) on real data, castel's first SR300 frame against ViSP's
// initial pose; on frames rendered from random poses with exact ground truth; on frames that hold nothing to find.
// The states and the recovery of evaluateTracking: lost on a blank frame and a model out of view, a wrong start
// detected and corrected. The simulated sequences' rates (docs/ACCURACY.md "Automatic initialization") are measured
// by pcl_cad_benchmark_init, not asserted here.
#include <pcl/cad_tracking/evaluation/pose_errors.h>
#include <pcl/cad_tracking/evaluation/tracking_evaluation.h>
#include <pcl/cad_tracking/initialization/global_pose_search.h>
#include <pcl/cad_tracking/io/depth_sequence.h>
#include <pcl/cad_tracking/model/cad_model_io.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/tracker/cad_model_tracker.h>

#include "tracker_test_support.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <random>
#include <stdexcept>
#include <vector>

using namespace pcl::cad_tracking;

namespace {

using test::softwareRendering;

/** The defaults without the time budget: the attempts (seeded) alone decide, so that a loaded machine (ctest -j2)
 * gives the same result. */
GlobalPoseSearchOptions untimed()
{
  GlobalPoseSearchOptions options;
  options.max_time_ms = 1e9;
  return options;
}

} // namespace

TEST(GlobalPoseSearch, FindsCastelFrameZeroWithoutAPriorWhereViSPStarts)
{
  const std::unique_ptr<DepthSequence> castel = openDepthSequence("castel");
  const TriangleMesh model = loadCadModel(castel->modelParts());
  GlobalPoseSearch search(model, castel->intrinsics(), softwareRendering(), untimed());
  EXPECT_GT(search.modelDescriptorPoints(), 100);
  const GlobalPoseSearchResult result = search.search(castel->frame(0).depth);
  ASSERT_TRUE(result.found) << result.failure_reason;
  // ViSP's initial pose is a hand-given start, not ground truth: the reference is where the tracker itself converges on
  // this frame from that start (measured: the search ends 4.05 mm / 1.57 deg from ViSP's start, after 3 attempts).
  CadModelTracker tracker(model, castel->intrinsics(), softwareRendering());
  tracker.reset(*castel->initialCameraFromModel());
  for (int step = 0; step < GlobalPoseSearchOptions().refinement_steps; ++step)
    ASSERT_TRUE(tracker.track(castel->frame(0).depth).tracked);
  const PoseError from_tracked = computePoseError(tracker.pose(), result.camera_from_model);
  const PoseError from_visp = computePoseError(*castel->initialCameraFromModel(), result.camera_from_model);
  std::printf("castel frame 0: %.3f mm / %.4f deg from the tracker's pose from ViSP's start, %.2f mm / %.3f deg from "
              "that start; %d attempt(s), %.0f ms, depth agreement %.2f\n",
              from_tracked.translation_m * 1e3, from_tracked.rotation_deg, from_visp.translation_m * 1e3,
              from_visp.rotation_deg, result.attempts, result.time_ms, result.depth_agreement);
  EXPECT_LT(from_tracked.translation_m, 0.001);
  EXPECT_LT(from_tracked.rotation_deg, 0.1);
  EXPECT_LT(from_visp.translation_m, 0.01);
  EXPECT_LT(from_visp.rotation_deg, 3.0);
  EXPECT_GE(result.depth_agreement, GlobalPoseSearchOptions().min_depth_agreement);
  EXPECT_TRUE(result.failure_reason.empty());
}

TEST(GlobalPoseSearch, FindsTheCastleRenderedFromRandomPosesAndReportsNoWrongOne)
{
  // Castle-simu's model and camera; the castle turned about its centre by up to 60 deg about a random axis from the
  // dataset's first pose, rendered exactly (the software renderer): every start has exact ground truth.
  const std::unique_ptr<DepthSequence> castle = openDepthSequence("castle-simu");
  const TriangleMesh model = loadCadModel(castle->modelParts());
  const CameraIntrinsics k = castle->intrinsics();
  Eigen::Vector3f min_m, max_m;
  ASSERT_TRUE(model.bounds(min_m, max_m));
  const Eigen::Vector3d centre = 0.5 * (min_m + max_m).cast<double>();
  const Eigen::Isometry3d first = *castle->initialCameraFromModel();
  DepthRenderer renderer(DepthRendererBackend::SOFTWARE);
  renderer.setModel(model);
  renderer.setIntrinsics(k);
  GlobalPoseSearch search(model, k, softwareRendering(), untimed());
  std::mt19937 random(7);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  const int starts = 12;
  int found_right = 0, found_wrong = 0;
  for (int i = 0; i < starts; ++i) {
    Eigen::Vector3d axis(uniform(random), uniform(random), uniform(random));
    axis.normalize();
    const double angle_rad = 60.0 * M_PI / 180.0 * std::abs(uniform(random));
    const Eigen::Isometry3d turn =
        Eigen::Translation3d(centre) * Eigen::AngleAxisd(angle_rad, axis) * Eigen::Translation3d(-centre);
    const Eigen::Isometry3d truth = first * turn;
    const GlobalPoseSearchResult result = search.search(renderer.render(truth));
    if (!result.found)
      continue;
    const PoseError error = computePoseError(truth, result.camera_from_model);
    const bool right = error.translation_m < 0.005 && error.rotation_deg < 2.0;
    // A pose whose render is the truth's (a symmetry of the model seen from there) is as right as depth can tell.
    const DepthFrame at_truth = renderer.render(truth), at_found = renderer.render(result.camera_from_model);
    std::size_t either = 0, differ = 0;
    for (std::size_t p = 0; p < at_truth.depth_m.size(); ++p) {
      const bool a = std::isfinite(at_truth.depth_m[p]), b = std::isfinite(at_found.depth_m[p]);
      either += a || b;
      differ += (a != b) || (a && b && std::abs(at_truth.depth_m[p] - at_found.depth_m[p]) > 0.005f);
    }
    const double disagreement = either > 0 ? static_cast<double>(differ) / static_cast<double>(either) : 1.0;
    const bool equivalent = !right && disagreement < 0.02;
    found_right += right || equivalent ? 1 : 0;
    found_wrong += right || equivalent ? 0 : 1;
    if (!right)
      std::printf("start %d: verified %.1f mm / %.2f deg off, renders disagree on %.1f %% of the pixels\n", i,
                  error.translation_m * 1e3, error.rotation_deg, 100.0 * disagreement);
  }
  std::printf("castle rendered from %d random poses: %d found within 5 mm / 2 deg or a symmetric equivalent, %d "
              "wrong\n",
              starts, found_right, found_wrong);
  // Measured: 8 of 12 right, 4 not found, none wrong (with every view's seeds given their share of the sparse ICP;
  // before, one start was verified 120 deg off, the renders disagreeing on 62 % of the pixels).
  EXPECT_GE(found_right, 8);
  EXPECT_EQ(found_wrong, 0);
}

TEST(GlobalPoseSearch, FramesWithNothingToFindAreNotFoundAndSayWhy)
{
  const std::unique_ptr<DepthSequence> castel = openDepthSequence("castel");
  const TriangleMesh model = loadCadModel(castel->modelParts());
  const CameraIntrinsics k = castel->intrinsics();
  GlobalPoseSearchOptions few_attempts = untimed();
  few_attempts.max_attempts = 4; // nothing to find: more attempts find nothing more, slowly
  GlobalPoseSearch search(model, k, softwareRendering(), few_attempts);

  DepthFrame blank(k.width, k.height);
  std::fill(blank.depth_m.begin(), blank.depth_m.end(), std::numeric_limits<float>::quiet_NaN());
  const GlobalPoseSearchResult nothing = search.search(blank);
  EXPECT_FALSE(nothing.found);
  EXPECT_NE(nothing.failure_reason.find("no valid depth"), std::string::npos) << nothing.failure_reason;

  // A wall 1 m away: descriptors, but of a plane; nothing there may be verified as the castle.
  DepthFrame wall(k.width, k.height);
  std::fill(wall.depth_m.begin(), wall.depth_m.end(), 1.0f);
  const GlobalPoseSearchResult plane = search.search(wall);
  EXPECT_FALSE(plane.found);
  EXPECT_FALSE(plane.failure_reason.empty());

  DepthFrame small(k.width / 2, k.height / 2);
  const GlobalPoseSearchResult wrong_size = search.search(small);
  EXPECT_FALSE(wrong_size.found);
  EXPECT_NE(wrong_size.failure_reason.find("intrinsics"), std::string::npos) << wrong_size.failure_reason;
}

TEST(GlobalPoseSearch, RefusesOptionsOutOfRangeAndAnEmptyModel)
{
  const std::unique_ptr<DepthSequence> castel = openDepthSequence("castel");
  const TriangleMesh model = loadCadModel(castel->modelParts());
  GlobalPoseSearchOptions options;
  options.voxel_fraction_of_diameter = 0.0;
  EXPECT_THROW(GlobalPoseSearch(model, castel->intrinsics(), softwareRendering(), options), std::invalid_argument);
  options = GlobalPoseSearchOptions();
  options.ransac_samples = 2;
  EXPECT_THROW(GlobalPoseSearch(model, castel->intrinsics(), softwareRendering(), options), std::invalid_argument);
  options = GlobalPoseSearchOptions();
  options.template_rolls = 0;
  EXPECT_THROW(GlobalPoseSearch(model, castel->intrinsics(), softwareRendering(), options), std::invalid_argument);
  options = GlobalPoseSearchOptions();
  options.template_prescore_points = options.template_points + 1;
  EXPECT_THROW(GlobalPoseSearch(model, castel->intrinsics(), softwareRendering(), options), std::invalid_argument);
  options = GlobalPoseSearchOptions();
  options.min_depth_agreement = 1.5;
  EXPECT_THROW(GlobalPoseSearch(model, castel->intrinsics(), softwareRendering(), options), std::invalid_argument);
  EXPECT_THROW(GlobalPoseSearch(TriangleMesh(), castel->intrinsics(), softwareRendering()), std::invalid_argument);
}

TEST(TrackingStates, TrackingOnARightPoseLostOnABlankFrameAndOnAModelOutOfView)
{
  const std::unique_ptr<DepthSequence> castel = openDepthSequence("castel");
  const TriangleMesh model = loadCadModel(castel->modelParts());
  CadModelTracker tracker(model, castel->intrinsics(), softwareRendering());
  const DepthFrame frame = castel->frame(0).depth;
  tracker.reset(*castel->initialCameraFromModel());
  const TrackingReport right = tracker.track(frame);
  EXPECT_EQ(right.state, TrackingState::tracking) << right.failure_reason;
  // Measured 0.64-0.67 over castel's 30 frames (the default threshold is 0.6).
  EXPECT_GT(right.model_inlier_ratio, TrackerOptions().min_confident_inlier_ratio);
  EXPECT_STREQ(trackingStateName(right.state), "tracking");

  DepthFrame blank(frame.width, frame.height);
  const TrackingReport nothing = tracker.track(blank);
  EXPECT_EQ(nothing.state, TrackingState::lost);
  EXPECT_FALSE(nothing.tracked);

  Eigen::Isometry3d aside = Eigen::Isometry3d::Identity();
  aside.translation() = Eigen::Vector3d(2.0, 0.0, 0.0); // the model 2 m to the side of the camera's view
  tracker.reset(aside * *castel->initialCameraFromModel());
  const TrackingReport out_of_view = tracker.track(frame);
  EXPECT_EQ(out_of_view.state, TrackingState::lost);
  EXPECT_STREQ(trackingStateName(out_of_view.state), "lost");
}

namespace {

/** castel through evaluateTracking() with GlobalPoseSearch as the relocalization. */
TrackingEvaluation
castelWithRelocalization(const Eigen::Isometry3d& start, bool initialize_by_relocalization)
{
  const std::unique_ptr<DepthSequence> castel = openDepthSequence("castel");
  const TriangleMesh model = loadCadModel(castel->modelParts());
  CadModelTracker tracker(model, castel->intrinsics(), softwareRendering());
  GlobalPoseSearch search(model, castel->intrinsics(), softwareRendering(), untimed());
  TrackingEvaluationOptions options;
  options.relocalize = [&search](const DepthFrame& depth) { return search.findPose(depth); };
  options.initialize_by_relocalization = initialize_by_relocalization;
  return evaluateTracking(*castel, tracker, tracker.renderer(), start, options);
}

} // namespace

TEST(TrackingStates, CastelInitializesItselfAndRecoversFromA20cmJumpToTheSamePose)
{
  const std::unique_ptr<DepthSequence> castel = openDepthSequence("castel");
  const Eigen::Isometry3d visp_start = *castel->initialCameraFromModel();
  // The reference: castel tracked from ViSP's initial pose, without relocalization.
  const TriangleMesh model = loadCadModel(castel->modelParts());
  CadModelTracker reference_tracker(model, castel->intrinsics(), softwareRendering());
  const TrackingEvaluation reference =
      evaluateTracking(*castel, reference_tracker, reference_tracker.renderer(), visp_start);
  ASSERT_TRUE(reference.failed_frames.empty());

  // From nothing: frame 0 is relocalized, then all 30 frames track to the reference's final pose.
  const TrackingEvaluation automatic = castelWithRelocalization(Eigen::Isometry3d::Identity(), true);
  EXPECT_EQ(automatic.relocalized_frames, std::vector<int>{0});
  EXPECT_TRUE(automatic.failed_frames.empty());
  ASSERT_EQ(automatic.frames.size(), 30u);
  EXPECT_TRUE(automatic.frames[0].relocalized);
  EXPECT_TRUE(automatic.frames[0].has_estimate);
  EXPECT_LT(computePoseError(reference.final_camera_from_model, automatic.final_camera_from_model).translation_m,
            1e-4);

  // A deliberately wrong start, 20 cm off (or a camera that jumped): frame 0 is detected as lost, relocalized and
  // tracked, and so is the rest.
  Eigen::Isometry3d jump = Eigen::Isometry3d::Identity();
  jump.translation() = Eigen::Vector3d(0.2, 0.0, 0.0);
  const TrackingEvaluation recovered = castelWithRelocalization(jump * visp_start, false);
  EXPECT_EQ(recovered.relocalized_frames, std::vector<int>{0});
  EXPECT_TRUE(recovered.failed_frames.empty());
  EXPECT_EQ(recovered.frames[0].state, TrackingState::tracking);
  EXPECT_LT(computePoseError(reference.final_camera_from_model, recovered.final_camera_from_model).translation_m,
            1e-4);
}

TEST(TrackingStates, AJumpInTheMiddleOfCastelIsLostThenFoundAndTrackingResumes)
{
  // castel frame by frame; before frame 15 the tracker's pose is thrown 20 cm sideways (a camera that jumped between
  // two frames): that frame is lost, GlobalPoseSearch finds the pose on it, and the rest tracks to the final pose of
  // the run without the jump.
  const std::unique_ptr<DepthSequence> castel = openDepthSequence("castel");
  const TriangleMesh model = loadCadModel(castel->modelParts());
  CadModelTracker reference(model, castel->intrinsics(), softwareRendering());
  CadModelTracker tracker(model, castel->intrinsics(), softwareRendering());
  GlobalPoseSearch search(model, castel->intrinsics(), softwareRendering(), untimed());
  reference.reset(*castel->initialCameraFromModel());
  tracker.reset(*castel->initialCameraFromModel());
  int lost_frames = 0, found_frames = 0;
  for (int i = 0; i < castel->size(); ++i) {
    const DepthFrame depth = castel->frame(i).depth;
    ASSERT_TRUE(reference.track(depth).tracked);
    if (i == 15) {
      Eigen::Isometry3d jump = Eigen::Isometry3d::Identity();
      jump.translation() = Eigen::Vector3d(0.2, 0.0, 0.0);
      tracker.reset(jump * tracker.pose());
    }
    TrackingReport report = tracker.track(depth);
    if (report.state == TrackingState::lost) {
      ++lost_frames;
      const std::optional<Eigen::Isometry3d> found = search.findPose(depth);
      ASSERT_TRUE(found.has_value()) << "frame " << i;
      ++found_frames;
      tracker.reset(*found);
      report = tracker.track(depth);
    }
    EXPECT_EQ(report.state, TrackingState::tracking) << "frame " << i << ": " << report.failure_reason;
  }
  EXPECT_EQ(lost_frames, 1); // frame 15 only
  EXPECT_EQ(found_frames, 1);
  EXPECT_LT(computePoseError(reference.pose(), tracker.pose()).translation_m, 1e-4);
}

TEST(TrackingStates, AutomaticInitializationNeedsARelocalization)
{
  const std::unique_ptr<DepthSequence> castel = openDepthSequence("castel");
  const TriangleMesh model = loadCadModel(castel->modelParts());
  CadModelTracker tracker(model, castel->intrinsics(), softwareRendering());
  TrackingEvaluationOptions options;
  options.initialize_by_relocalization = true;
  EXPECT_THROW(evaluateTracking(*castel, tracker, tracker.renderer(), Eigen::Isometry3d::Identity(), options),
               std::invalid_argument);
  options.initialize_by_relocalization = false;
  options.relocalize_after_uncertain_frames = 5; // also needs the relocalization
  EXPECT_THROW(evaluateTracking(*castel, tracker, tracker.renderer(), Eigen::Isometry3d::Identity(), options),
               std::invalid_argument);
}
