// GlobalPoseSearch (automatic initialization from no prior) on real data: castel's first SR300 frame against ViSP's
// initial pose, and frames that hold nothing to find. What it does not yet do (most Castle-simu and simulated starts;
// docs/ACCURACY.md "Automatic initialization") is measured by pcl_cad_benchmark_init, not asserted here.
#include <pcl/cad_tracking/evaluation/pose_errors.h>
#include <pcl/cad_tracking/initialization/global_pose_search.h>
#include <pcl/cad_tracking/io/depth_sequence.h>
#include <pcl/cad_tracking/model/cad_model_io.h>
#include <pcl/cad_tracking/tracker/cad_model_tracker.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

using namespace pcl::cad_tracking;

namespace {

TrackerOptions
softwareRendering()
{
  TrackerOptions options;
  options.renderer_backend = DepthRendererBackend::SOFTWARE;
  return options;
}

} // namespace

TEST(GlobalPoseSearch, FindsCastelFrameZeroWithoutAPriorWhereViSPStarts)
{
  const std::unique_ptr<DepthSequence> castel = openDepthSequence("castel");
  const TriangleMesh model = loadCadModel(castel->modelParts());
  GlobalPoseSearch search(model, castel->intrinsics(), softwareRendering());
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

TEST(GlobalPoseSearch, FramesWithNothingToFindAreNotFoundAndSayWhy)
{
  const std::unique_ptr<DepthSequence> castel = openDepthSequence("castel");
  const TriangleMesh model = loadCadModel(castel->modelParts());
  const CameraIntrinsics k = castel->intrinsics();
  GlobalPoseSearch search(model, k, softwareRendering());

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
  options.min_depth_agreement = 1.5;
  EXPECT_THROW(GlobalPoseSearch(model, castel->intrinsics(), softwareRendering(), options), std::invalid_argument);
  EXPECT_THROW(GlobalPoseSearch(TriangleMesh(), castel->intrinsics(), softwareRendering()), std::invalid_argument);
}
