// ProjectiveIcp against pcl::Registration's contract: what a PCL user sets or reads means what it means in PCL.
// Scenes are the real Castle-simu CAD model rendered at the dataset's poses by our renderer (exact ground truth) and
// planes seen by a narrow camera (every pair's distance known); the reference values come from PCL's own classes.
#include <pcl/cad_tracking/initialization/global_pose_search.h>
#include <pcl/cad_tracking/io/depth_sequence.h>
#include <pcl/cad_tracking/io/visp_castle_simu.h>
#include <pcl/cad_tracking/model/mesh_primitives.h>
#include <pcl/cad_tracking/registration/fused_projective_icp.h>
#include <pcl/cad_tracking/registration/projective_icp.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/renderer/offscreen_display.h>
#include <pcl/cad_tracking/tracker/cad_model_tracker.h>
#include <pcl/cad_tracking/tracker/frame_to_frame_tracker.h>

#include <pcl/common/transforms.h>
#include <pcl/console/print.h>

#include "registration_test_support.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <type_traits>

using namespace pcl::cad_tracking;
using pcl::cad_tracking::test::perturbation;
using pcl::cad_tracking::test::pyramidClouds;
using Cloud = pcl::PointCloud<pcl::PointNormal>;
using Icp = ProjectiveIcp<pcl::PointNormal, pcl::PointNormal>;

namespace {

class PclContract : public pcl::cad_tracking::test::CastleSimuSuite
{
protected:
  /** Target: frame 20's pose rendered; source: the same view moved by 1 cm and 2 degrees. */
  void SetUp() override
  {
    k_ = dataset_->depthIntrinsics();
    const Eigen::Isometry3d target_pose = dataset_->depthCameraFromModel(20);
    source_ = pyramidClouds(renderer_->render(perturbation({0.01, 0.0, 0.0}, {0.0, 1.0, 0.0}, 2.0) * target_pose), k_,
                            true);
    target_ = pyramidClouds(renderer_->render(target_pose), k_, true);
  }

  void configure(Icp& icp) const
  {
    icp.setInputSourcePyramid(source_);
    icp.setInputTargetPyramid(target_);
    icp.setTargetIntrinsics(k_);
  }

  int iterationsOf(Icp& icp) const
  {
    configure(icp);
    Cloud aligned;
    icp.align(aligned);
    EXPECT_TRUE(icp.hasConverged()) << icp.getResult().failure_reason;
    int iterations = 0;
    for (const ProjectiveIcpLevelReport& level : icp.getResult().levels)
      iterations += level.iterations;
    return iterations;
  }

  CameraIntrinsics k_;
  std::vector<Cloud::ConstPtr> source_, target_;
};

/** Mean squared nearest-neighbour distance by brute force, the definition pcl::Registration::getFitnessScore uses. */
double
bruteForceFitness(const Cloud& source, const Cloud& target, const Eigen::Matrix4f& target_from_source)
{
  Cloud moved;
  pcl::transformPointCloud(source, moved, target_from_source);
  double sum_m2 = 0.0;
  std::size_t count = 0;
  for (const auto& p : moved.points) {
    if (!pcl::isFinite(p))
      continue;
    double best_m2 = std::numeric_limits<double>::infinity();
    for (const auto& q : target.points)
      if (pcl::isFinite(q))
        best_m2 = std::min(best_m2, static_cast<double>((p.getVector3fMap() - q.getVector3fMap()).squaredNorm()));
    sum_m2 += best_m2;
    ++count;
  }
  return sum_m2 / static_cast<double>(count);
}

} // namespace

TEST_F(PclContract, FitnessScoreIsPclsMeanSquaredNearestDistanceAndSkipsNaN)
{
  // The coarsest level (160 x 120) keeps the brute-force reference fast; it has NaN background on both sides.
  Icp icp;
  icp.setInputSource(source_.back());
  icp.setInputTarget(target_.back());
  icp.setTargetIntrinsics(k_.scaledToLevel(2));
  icp.setMaximumIterations(3);
  Cloud aligned;
  icp.align(aligned);
  ASSERT_TRUE(icp.hasConverged()) << icp.getResult().failure_reason;
  std::size_t nan_source = 0, nan_target = 0;
  for (const auto& p : source_.back()->points)
    nan_source += pcl::isFinite(p) ? 0 : 1;
  for (const auto& p : target_.back()->points)
    nan_target += pcl::isFinite(p) ? 0 : 1;
  ASSERT_GT(nan_source, 1000u);
  ASSERT_GT(nan_target, 1000u);

  const double expected_m2 = bruteForceFitness(*source_.back(), *target_.back(), icp.getFinalTransformation());
  const double fitness_m2 = icp.getFitnessScore();
  EXPECT_GT(fitness_m2, 0.0); // a 160 x 120 view of a moved scene never matches point for point
  EXPECT_LT(fitness_m2, 1e-4);
  EXPECT_NEAR(fitness_m2, expected_m2, 1e-6 * expected_m2 + 1e-12);
  // max_range is PCL's: pairs beyond it (squared metres) are left out, and none left gives max().
  EXPECT_LE(icp.getFitnessScore(0.25 * fitness_m2), fitness_m2);
  EXPECT_EQ(icp.getFitnessScore(-1.0), std::numeric_limits<double>::max());
}

TEST_F(PclContract, FitnessScoreWithNothingToScoreIsMaxNotACrash)
{
  Icp icp;
  const Cloud::Ptr nothing(new Cloud(k_.width / 4, k_.height / 4, pcl::PointNormal()));
  for (auto& p : nothing->points)
    p.x = p.y = p.z = std::numeric_limits<float>::quiet_NaN();
  icp.setInputSource(source_.back());
  icp.setInputTarget(nothing);
  icp.setTargetIntrinsics(k_.scaledToLevel(2));
  Cloud aligned;
  icp.align(aligned);
  EXPECT_FALSE(icp.hasConverged());
  EXPECT_EQ(icp.getFitnessScore(), std::numeric_limits<double>::max());
  EXPECT_EQ(Icp().getFitnessScore(), std::numeric_limits<double>::max()); // never aligned
}

TEST_F(PclContract, ThroughPclsBaseClassTheFitnessScoreIsRealOnDenseSources)
{
  // Generic PCL code holds a pcl::Registration; the target reaches the search tree, so the score is not 0.
  Cloud::Ptr dense_source(new Cloud);
  for (const auto& p : source_.back()->points)
    if (pcl::isFinite(p))
      dense_source->push_back(p);
  Icp icp;
  icp.setInputSource(dense_source);
  icp.setInputTarget(target_.back());
  icp.setTargetIntrinsics(k_.scaledToLevel(2));
  icp.setMaximumIterations(3);
  pcl::Registration<pcl::PointNormal, pcl::PointNormal>& base = icp;
  Cloud aligned;
  base.align(aligned);
  ASSERT_TRUE(base.hasConverged());
  const double fitness_m2 = icp.getFitnessScore();
  EXPECT_GT(fitness_m2, 0.0);
  EXPECT_LT(fitness_m2, 1e-4);
  EXPECT_NEAR(base.getFitnessScore(), fitness_m2, 1e-6 * fitness_m2); // PCL moves the points in float
}

TEST_F(PclContract, TransformationEpsilonsArePclsAndStopLevelsEarlyOnBothPaths)
{
  for (const bool fused : {true, false}) {
    SCOPED_TRACE(fused ? "fused path" : "modular path");
    Icp tight;
    tight.setUseFusedPath(fused);
    const int tight_iterations = iterationsOf(tight);
    EXPECT_EQ(tight.lastRunWasFused(), fused);
    EXPECT_DOUBLE_EQ(tight.getTransformationEpsilon(), 1e-12); // setIncrementEpsilons(1e-6 m, ...) in PCL's units
    EXPECT_NEAR(tight.getTransformationRotationEpsilon(), std::cos(1e-5 * M_PI / 180.0), 1e-15);

    // 1 mm and 0.5 degrees, in PCL's units: squared metres and a cosine.
    Icp loose;
    loose.setUseFusedPath(fused);
    loose.setTransformationEpsilon(1e-6);
    loose.setTransformationRotationEpsilon(std::cos(0.5 * M_PI / 180.0));
    const int loose_iterations = iterationsOf(loose);
    EXPECT_LT(loose_iterations, tight_iterations);
    for (const ProjectiveIcpLevelReport& level : loose.getResult().levels)
      EXPECT_TRUE(level.reached_epsilon || level.iterations == 0) << "level " << level.level;

    // PCL's rule for a rotation epsilon that is not positive: 1 - transformation epsilon (here cos ~ 0.81 degrees).
    Icp derived;
    derived.setUseFusedPath(fused);
    derived.setTransformationEpsilon(1e-4);
    derived.setTransformationRotationEpsilon(0.0);
    EXPECT_LE(iterationsOf(derived), loose_iterations);

    // The same thresholds in metres and degrees give the same run as PCL's units.
    Icp in_units;
    in_units.setUseFusedPath(fused);
    in_units.setIncrementEpsilons(1e-3, 0.5);
    EXPECT_EQ(iterationsOf(in_units), loose_iterations);
    EXPECT_TRUE(in_units.getFinalTransformation().isApprox(loose.getFinalTransformation(), 1e-6f));
  }
  EXPECT_THROW(Icp().setIncrementEpsilons(-1.0, 0.1), std::invalid_argument);
  EXPECT_THROW(Icp().setIncrementEpsilons(1e-6, 200.0), std::invalid_argument);
  EXPECT_THROW(Icp().setIncrementEpsilons(std::nan(""), 0.1), std::invalid_argument);
}

TEST_F(PclContract, EuclideanFitnessEpsilonStopsALevelWhenTheResidualSettles)
{
  for (const bool fused : {true, false}) {
    SCOPED_TRACE(fused ? "fused path" : "modular path");
    // With the increment epsilons at zero every level runs its 10, 5 and 4 iterations.
    Icp plain;
    plain.setUseFusedPath(fused);
    plain.setIncrementEpsilons(0.0, 0.0);
    const int plain_iterations = iterationsOf(plain);
    EXPECT_EQ(plain_iterations, 19);
    Icp settled;
    settled.setUseFusedPath(fused);
    settled.setIncrementEpsilons(0.0, 0.0);
    settled.setEuclideanFitnessEpsilon(0.5); // stop once the mean squared residual changes by under 50 %
    const int settled_iterations = iterationsOf(settled);
    EXPECT_LT(settled_iterations, plain_iterations);
    EXPECT_GE(settled_iterations, 2 * 3); // a level needs two iterations to compare
    for (const ProjectiveIcpLevelReport& level : settled.getResult().levels)
      EXPECT_TRUE(level.reached_epsilon) << "level " << level.level;
    // Stopping early still lands on the model: 1 cm and 2 degrees are recovered to within a millimetre.
    const Eigen::Matrix4f expected =
        perturbation({0.01, 0.0, 0.0}, {0.0, 1.0, 0.0}, 2.0).inverse().matrix().cast<float>();
    EXPECT_LT((settled.getFinalTransformation().topRightCorner<3, 1>() - expected.topRightCorner<3, 1>()).norm(),
              1e-3f);
  }
}

TEST_F(PclContract, SetMaxCorrespondenceDistanceIsTheDistanceGateAndKeepsTheFusedPath)
{
  // A 3 mm gate on a 1 cm, 2 degree offset rejects most first-iteration pairs at the coarsest level.
  Icp wide, narrow;
  EXPECT_DOUBLE_EQ(wide.getMaxCorrespondenceDistance(), 0.05); // the paper's 50 mm
  narrow.setMaxCorrespondenceDistance(0.003);
  EXPECT_DOUBLE_EQ(narrow.getMaxCorrespondenceDistance(), 0.003);
  iterationsOf(wide);
  configure(narrow);
  Cloud aligned;
  narrow.align(aligned);
  EXPECT_TRUE(narrow.lastRunWasFused());
  ASSERT_FALSE(narrow.getResult().levels.empty());
  ASSERT_FALSE(wide.getResult().levels.empty());
  EXPECT_LT(narrow.getResult().levels.front().inliers, wide.getResult().levels.front().inliers / 2);

  // Both paths honour it alike.
  Icp narrow_modular;
  narrow_modular.setUseFusedPath(false);
  narrow_modular.setMaxCorrespondenceDistance(0.003);
  configure(narrow_modular);
  narrow_modular.align(aligned);
  ASSERT_EQ(narrow_modular.getResult().levels.size(), narrow.getResult().levels.size());
  EXPECT_EQ(narrow_modular.getResult().levels.front().inliers, narrow.getResult().levels.front().inliers);

  // Without a distance rejector, PCL's distance cuts the estimation instead, as in pcl::IterativeClosestPoint.
  Icp no_rejectors;
  no_rejectors.clearCorrespondenceRejectors();
  no_rejectors.setMaxCorrespondenceDistance(0.003);
  configure(no_rejectors);
  no_rejectors.align(aligned);
  EXPECT_FALSE(no_rejectors.lastRunWasFused());
  ASSERT_FALSE(no_rejectors.getResult().levels.empty());
  // Its pairs are those within 3 mm (the narrow run's inliers also passed the 20 degree gate).
  EXPECT_LT(no_rejectors.getResult().levels.front().correspondences,
            wide.getResult().levels.front().correspondences / 2);
  EXPECT_GE(no_rejectors.getResult().levels.front().correspondences, narrow.getResult().levels.front().inliers);
}

TEST_F(PclContract, PclsOtherNormalPointTypesAreCompiledIntoTheLibrary)
{
  // Linking this test without PCL_NO_PRECOMPILE is the check that the instantiations exist; the run checks they work.
  using IntensityCloud = pcl::PointCloud<pcl::PointXYZINormal>;
  auto convert = [](const std::vector<Cloud::ConstPtr>& levels) {
    std::vector<IntensityCloud::ConstPtr> converted;
    for (const auto& level : levels) {
      IntensityCloud::Ptr out(new IntensityCloud(level->width, level->height));
      for (std::size_t i = 0; i < level->size(); ++i) {
        (*out)[i].getVector3fMap() = (*level)[i].getVector3fMap();
        (*out)[i].getNormalVector3fMap() = (*level)[i].getNormalVector3fMap();
        (*out)[i].intensity = 1.0f;
      }
      converted.push_back(out);
    }
    return converted;
  };
  ProjectiveIcp<pcl::PointXYZINormal, pcl::PointXYZINormal> intensity;
  intensity.setInputSourcePyramid(convert(source_));
  intensity.setInputTargetPyramid(convert(target_));
  intensity.setTargetIntrinsics(k_);
  IntensityCloud aligned;
  intensity.align(aligned);
  ASSERT_TRUE(intensity.hasConverged()) << intensity.getResult().failure_reason;
  EXPECT_FALSE(intensity.lastRunWasFused());
  Icp reference;
  iterationsOf(reference);
  EXPECT_TRUE(intensity.getFinalTransformation().isApprox(reference.getFinalTransformation(), 1e-4f));

  ProjectiveIcp<pcl::PointXYZRGBNormal, pcl::PointXYZRGBNormal> colour;
  EXPECT_EQ(colour.getClassName(), "ProjectiveIcp");
}

TEST(PclContractMessages, AMissingInputIsNamedWithTheRealNamespace)
{
  Icp icp;
  Cloud aligned;
  const pcl::console::VERBOSITY_LEVEL verbosity = pcl::console::getVerbosityLevel();
  pcl::console::setVerbosityLevel(pcl::console::L_ERROR);
  testing::internal::CaptureStderr();
  icp.align(aligned);
  const std::string printed = testing::internal::GetCapturedStderr();
  pcl::console::setVerbosityLevel(verbosity);
  EXPECT_NE(printed.find("[pcl::cad_tracking::ProjectiveIcp::align] No input source"), std::string::npos) << printed;
  EXPECT_EQ(printed.find("pcl::registration::"), std::string::npos) << printed;
  EXPECT_FALSE(icp.hasConverged());
  EXPECT_EQ(icp.getResult().failure_reason, "no input source was given");
}

TEST(PclContractAliases, ClassesHavePclStylePointerAliases)
{
  static_assert(std::is_same<Icp::Ptr, pcl::shared_ptr<Icp>>::value, "");
  static_assert(std::is_same<Icp::ConstPtr, pcl::shared_ptr<const Icp>>::value, "");
  static_assert(std::is_same<DepthRenderer::Ptr, pcl::shared_ptr<DepthRenderer>>::value, "");
  static_assert(std::is_same<DepthRenderer::ConstPtr, pcl::shared_ptr<const DepthRenderer>>::value, "");
  static_assert(std::is_same<OffscreenDisplay::ConstPtr, pcl::shared_ptr<const OffscreenDisplay>>::value, "");
  static_assert(std::is_same<DepthTracker::Ptr, pcl::shared_ptr<DepthTracker>>::value, "");
  static_assert(std::is_same<CadModelTracker::Ptr, pcl::shared_ptr<CadModelTracker>>::value, "");
  static_assert(std::is_same<CadModelTracker::ConstPtr, pcl::shared_ptr<const CadModelTracker>>::value, "");
  static_assert(std::is_same<FrameToFrameTracker::Ptr, pcl::shared_ptr<FrameToFrameTracker>>::value, "");
  static_assert(std::is_same<GlobalPoseSearch::Ptr, pcl::shared_ptr<GlobalPoseSearch>>::value, "");
  static_assert(std::is_same<FusedProjectiveIcp::ConstPtr, pcl::shared_ptr<const FusedProjectiveIcp>>::value, "");
  static_assert(std::is_same<DepthSequence::Ptr, pcl::shared_ptr<DepthSequence>>::value, "");
  // A tracker held the PCL way is a tracker.
  const CadModelTracker::Ptr tracker(new CadModelTracker(makePlaneMesh(0.5, 0.5), [] {
    CameraIntrinsics k;
    k.fx = k.fy = 100.0;
    k.cx = 31.5;
    k.cy = 23.5;
    k.width = 64;
    k.height = 48;
    return k;
  }()));
  const DepthTracker::ConstPtr as_base = tracker;
  EXPECT_NE(as_base, nullptr);
}
