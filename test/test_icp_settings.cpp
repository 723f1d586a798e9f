// IcpSettings, the one settings object of ProjectiveIcp and its two back ends, and what a PCL pipeline author meets
// when composing ProjectiveIcp like pcl::IterativeClosestPoint: failures printed through PCL's console, one rule for
// the iteration count of single clouds, the same fitness score through a pcl::Registration pointer, and a one-call
// cloud from a depth image. Scenes: the real Castle-simu CAD model rendered at the dataset's poses (exact ground truth)
// and an analytic plane.
#include <pcl/cad_tracking/depth/depth_pyramid.h>
#include <pcl/cad_tracking/depth/point_normal_cloud.h>
#include <pcl/cad_tracking/io/visp_castle_simu.h>
#include <pcl/cad_tracking/registration/icp_settings.h>
#include <pcl/cad_tracking/registration/projective_icp.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>

#include <pcl/console/print.h>

#include "registration_test_support.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

using namespace pcl::cad_tracking;
using pcl::cad_tracking::test::perturbation;
using pcl::cad_tracking::test::pyramidClouds;
using Cloud = pcl::PointCloud<pcl::PointNormal>;
using Icp = ProjectiveIcp<pcl::PointNormal, pcl::PointNormal>;

namespace {

/** The message of the std::invalid_argument that `f` throws; empty if it throws none. */
template <typename F>
std::string
invalidArgumentMessage(F&& f)
{
  try {
    f();
  } catch (const std::invalid_argument& error) {
    return error.what();
  }
  return std::string();
}

/** What PCL's console printed to stderr while `f` ran at verbosity `level`: PCL_ERROR prints at L_ERROR and above,
 * PCL_WARN at L_WARN and above (PCL's default is L_INFO); the text itself does not say which. */
template <typename F>
std::string
consoleOutputOf(F&& f, pcl::console::VERBOSITY_LEVEL level = pcl::console::L_INFO)
{
  const pcl::console::VERBOSITY_LEVEL verbosity = pcl::console::getVerbosityLevel();
  pcl::console::setVerbosityLevel(level);
  testing::internal::CaptureStderr();
  f();
  const std::string output = testing::internal::GetCapturedStderr();
  pcl::console::setVerbosityLevel(verbosity);
  return output;
}

TEST(IcpSettings, DefaultsAreThePapersAndValidateNamesTheFieldOutOfRange)
{
  const IcpSettings paper;
  EXPECT_EQ(paper.iterations_per_level, (std::vector<int>{10, 5, 4}));
  EXPECT_DOUBLE_EQ(paper.max_distance_m, 0.05);
  EXPECT_DOUBLE_EQ(paper.max_angle_deg, 20.0);
  EXPECT_FALSE(paper.tukey_weighting);
  EXPECT_TRUE(paper.search_radius_px_per_level.empty());
  EXPECT_EQ(paper.max_source_points, 0u);
  EXPECT_FALSE(paper.hold_unconstrained_directions);
  EXPECT_NO_THROW(paper.validate());
  EXPECT_NO_THROW(IcpSettings::forTracking().validate());

  const auto messageFor = [](auto change) {
    IcpSettings settings;
    change(settings);
    return invalidArgumentMessage([&] { settings.validate("who"); });
  };
  EXPECT_NE(messageFor([](IcpSettings& s) { s.max_angle_deg = 181.0; }).find("who: max_angle_deg"), std::string::npos);
  EXPECT_NE(messageFor([](IcpSettings& s) { s.max_angle_deg = std::nan(""); }).find("max_angle_deg"),
            std::string::npos);
  EXPECT_NE(messageFor([](IcpSettings& s) { s.max_distance_m = 0.0; }).find("max_distance_m"), std::string::npos);
  EXPECT_NE(messageFor([](IcpSettings& s) {
              s.iterations_per_level = {3, -1};
            }).find("iterations_per_level"),
            std::string::npos);
  EXPECT_NE(messageFor([](IcpSettings& s) { s.search_radius_px_per_level = {17}; }).find("search_radius_px_per_level"),
            std::string::npos);
  EXPECT_NE(messageFor([](IcpSettings& s) { s.min_reciprocal_condition = 2.0; }).find("min_reciprocal_condition"),
            std::string::npos);
  EXPECT_NE(messageFor([](IcpSettings& s) { s.epsilon_rotation_deg = -1.0; }).find("epsilon_rotation_deg"),
            std::string::npos);
  // A one-entry schedule must say what a single-level run does (the iterations rule).
  EXPECT_NE(messageFor([](IcpSettings& s) { s.iterations_per_level = {20}; }).find("max_iterations"),
            std::string::npos);
}

TEST(IcpSettings, ProjectiveIcpSettersWriteTheOneSettingsObjectAndRefuseOutOfRangeValues)
{
  Icp icp;
  icp.setMaxNormalAngleDeg(25.0);
  icp.setTukeyWeighting(true, 2e-4);
  icp.setSearchRadiusPerLevel({4, 2, 0});
  icp.setMaxCorrespondenceDistance(0.03); // PCL's setter: its member, taken into the settings
  icp.setMaximumIterations(7);
  IcpSettings settings = icp.getSettings();
  EXPECT_DOUBLE_EQ(settings.max_angle_deg, 25.0);
  EXPECT_TRUE(settings.tukey_weighting);
  EXPECT_DOUBLE_EQ(settings.tukey_min_scale_m, 2e-4);
  EXPECT_EQ(settings.search_radius_px_per_level, (std::vector<int>{4, 2, 0}));
  EXPECT_DOUBLE_EQ(settings.max_distance_m, 0.03);
  EXPECT_EQ(settings.max_iterations, 7);

  // Refused values leave everything as it was, and the message names the setter and the field.
  const std::string message = invalidArgumentMessage([&] { icp.setMaxNormalAngleDeg(200.0); });
  EXPECT_NE(message.find("ProjectiveIcp::setMaxNormalAngleDeg"), std::string::npos) << message;
  EXPECT_NE(message.find("max_angle_deg"), std::string::npos) << message;
  EXPECT_THROW(icp.setSearchRadiusPerLevel({IcpSettings::kMaxSearchRadiusPx + 1}), std::invalid_argument);
  EXPECT_THROW(icp.setIterationsPerLevel({-1, 2}), std::invalid_argument);
  EXPECT_DOUBLE_EQ(icp.getSettings().max_angle_deg, 25.0);
  EXPECT_EQ(icp.getSettings().search_radius_px_per_level, (std::vector<int>{4, 2, 0}));
  EXPECT_EQ(icp.getIterationsPerLevel(), (std::vector<int>{10, 5, 4}));

  // setSettings() writes PCL's members too, so that PCL's getters agree with the settings.
  settings = IcpSettings::forTracking();
  settings.max_distance_m = 0.04;
  settings.max_iterations = 12;
  icp.setSettings(settings);
  EXPECT_DOUBLE_EQ(icp.getMaxCorrespondenceDistance(), 0.04);
  EXPECT_EQ(icp.getMaximumIterations(), 12);
  EXPECT_EQ(icp.getSettings().search_radius_px_per_level, (std::vector<int>{10, 2, 0}));
  settings.max_angle_deg = -1.0;
  EXPECT_THROW(icp.setSettings(settings), std::invalid_argument);
  EXPECT_DOUBLE_EQ(icp.getSettings().max_angle_deg, 20.0);
}

class IcpPipeline : public pcl::cad_tracking::test::CastleSimuSuite
{
protected:
  /** Target: frame 20's pose rendered; source: the same view moved by 1 cm and 2 degrees. */
  void SetUp() override
  {
    k_ = dataset_->depthIntrinsics();
    const Eigen::Isometry3d target_pose = dataset_->depthCameraFromModel(20);
    source_ =
        pyramidClouds(renderer_->render(perturbation({0.01, 0.0, 0.0}, {0.0, 1.0, 0.0}, 2.0) * target_pose), k_, true);
    target_ = pyramidClouds(renderer_->render(target_pose), k_, true);
  }

  CameraIntrinsics k_;
  std::vector<Cloud::ConstPtr> source_, target_;
};

TEST_F(IcpPipeline, BothBackEndsReadTheSameSettings)
{
  // The tracker's settings (Tukey at the finer levels, the near-solution threshold, held directions), given once;
  // the windows and the point cap are the fused kernel's only, so they stay off for the comparison.
  IcpSettings settings = IcpSettings::forTracking();
  settings.search_radius_px_per_level.clear();
  settings.max_source_points = 0;
  Icp fused, modular;
  for (Icp* icp : {&fused, &modular}) {
    icp->setSettings(settings);
    icp->setInputSourcePyramid(source_);
    icp->setInputTargetPyramid(target_);
    icp->setTargetIntrinsics(k_);
  }
  modular.setUseFusedPath(false);
  Cloud aligned;
  fused.align(aligned);
  modular.align(aligned);
  ASSERT_TRUE(fused.lastRunWasFused());
  ASSERT_FALSE(modular.lastRunWasFused());
  ASSERT_TRUE(fused.hasConverged()) << fused.getResult().failure_reason;
  ASSERT_TRUE(modular.hasConverged()) << modular.getResult().failure_reason;
  ASSERT_EQ(fused.getResult().levels.size(), modular.getResult().levels.size());
  for (std::size_t i = 0; i < fused.getResult().levels.size(); ++i) {
    EXPECT_EQ(fused.getResult().levels[i].iterations, modular.getResult().levels[i].iterations) << "level " << i;
    EXPECT_EQ(fused.getResult().levels[i].inliers, modular.getResult().levels[i].inliers) << "level " << i;
  }
  // Rounding only (the order of the sums): the same settings, the same pose.
  EXPECT_TRUE(fused.getFinalTransformation().isApprox(modular.getFinalTransformation(), 1e-5f));
  // The modular back end's default components took the settings: changing one setting changes both back ends.
  fused.setMaxNormalAngleDeg(5.0);
  modular.setMaxNormalAngleDeg(5.0);
  fused.align(aligned);
  modular.align(aligned);
  ASSERT_FALSE(fused.getResult().levels.empty());
  EXPECT_EQ(fused.getResult().levels.front().inliers, modular.getResult().levels.front().inliers);
}

TEST_F(IcpPipeline, TheRealTimeEntryReadsTheSettingsOfEachRunNotACopy)
{
  // alignPyramidsInPlace() (the tracker's per-frame call) hands the fused kernel the one settings object: a setter
  // called between two frames, PCL's own included, takes effect on the next without any reconfiguration step.
  const Eigen::Isometry3d target_pose = dataset_->depthCameraFromModel(20);
  DepthPyramid source, target;
  source.build(renderer_->render(perturbation({0.01, 0.0, 0.0}, {0.0, 1.0, 0.0}, 2.0) * target_pose), k_,
               DepthPyramidOptions::forRenderedDepth());
  target.build(renderer_->render(target_pose), k_, DepthPyramidOptions::forRenderedDepth());
  Icp icp;
  icp.setTargetIntrinsics(k_);
  ASSERT_TRUE(icp.alignPyramidsInPlace(source, target));
  ASSERT_TRUE(icp.hasConverged()) << icp.getResult().failure_reason;
  const std::size_t wide_inliers = icp.getResult().levels.front().inliers;
  icp.setMaxCorrespondenceDistance(0.003);
  icp.setPrintFailures(false); // a 3 mm gate on a 1 cm offset may leave a degenerate system: not the point here
  ASSERT_TRUE(icp.alignPyramidsInPlace(source, target));
  ASSERT_FALSE(icp.getResult().levels.empty());
  EXPECT_LT(icp.getResult().levels.front().inliers, wide_inliers / 2);
  icp.setMaxCorrespondenceDistance(0.05);
  icp.setIterationsPerLevel({1, 1, 1});
  ASSERT_TRUE(icp.alignPyramidsInPlace(source, target));
  ASSERT_EQ(icp.getResult().levels.size(), 3u);
  for (const ProjectiveIcpLevelReport& level : icp.getResult().levels)
    EXPECT_EQ(level.iterations, 1) << "level " << level.level;
  EXPECT_TRUE(icp.hasConverged()) << icp.getResult().failure_reason;
}

TEST_F(IcpPipeline, SingleCloudsRunTheOneEntryScheduleAndAMismatchIsRefusedLoudly)
{
  // The rule: single clouds run getMaximumIterations(); setIterationsPerLevel({n}) sets it to n.
  Icp icp;
  icp.setIncrementEpsilons(0.0, 0.0); // every iteration runs
  icp.setInputSource(source_.back());
  icp.setInputTarget(target_.back());
  icp.setTargetIntrinsics(k_.scaledToLevel(2));
  icp.setIterationsPerLevel({20});
  EXPECT_EQ(icp.getMaximumIterations(), 20);
  Cloud aligned;
  icp.align(aligned);
  ASSERT_TRUE(icp.hasConverged()) << icp.getResult().failure_reason;
  ASSERT_EQ(icp.getResult().levels.size(), 1u);
  EXPECT_EQ(icp.getResult().levels.front().iterations, 20);

  // PCL's setter afterwards contradicts the one-entry schedule: refused, with the reason on the console.
  icp.setMaximumIterations(3);
  const std::string output = consoleOutputOf([&] { icp.align(aligned); });
  EXPECT_FALSE(icp.hasConverged());
  EXPECT_NE(icp.getResult().failure_reason.find("max_iterations"), std::string::npos);
  EXPECT_NE(output.find("[pcl::cad_tracking::ProjectiveIcp::align]"), std::string::npos) << output;
  EXPECT_NE(output.find("max_iterations"), std::string::npos) << output;

  // With a pyramid schedule, PCL's maximum is the single-cloud count.
  Icp plain;
  plain.setIncrementEpsilons(0.0, 0.0);
  plain.setInputSource(source_.back());
  plain.setInputTarget(target_.back());
  plain.setTargetIntrinsics(k_.scaledToLevel(2));
  plain.setMaximumIterations(6);
  plain.align(aligned);
  ASSERT_TRUE(plain.hasConverged()) << plain.getResult().failure_reason;
  EXPECT_EQ(plain.getResult().levels.front().iterations, 6);
}

TEST_F(IcpPipeline, FailuresArePrintedThroughPclsConsole)
{
  Cloud aligned;
  // No target intrinsics: PCL_ERROR.
  {
    Icp icp;
    icp.setInputSourcePyramid(source_);
    icp.setInputTargetPyramid(target_);
    const std::string output = consoleOutputOf([&] { icp.align(aligned); }, pcl::console::L_ERROR);
    EXPECT_FALSE(icp.hasConverged());
    EXPECT_NE(output.find("[pcl::cad_tracking::ProjectiveIcp::align] setTargetIntrinsics() was not called"),
              std::string::npos)
        << output;
  }
  // An unorganized target (a pcl::PassThrough or a voxel grid makes one): PCL_ERROR naming the sizes.
  for (const bool fused : {true, false}) {
    SCOPED_TRACE(fused ? "fused path" : "modular path");
    Cloud::Ptr unorganized(new Cloud(*target_.back()));
    unorganized->width = static_cast<std::uint32_t>(unorganized->size());
    unorganized->height = 1;
    Icp icp;
    icp.setUseFusedPath(fused);
    icp.setInputSource(source_.back());
    icp.setInputTarget(unorganized);
    icp.setTargetIntrinsics(k_.scaledToLevel(2));
    const std::string output = consoleOutputOf([&] { icp.align(aligned); }, pcl::console::L_ERROR);
    EXPECT_FALSE(icp.hasConverged());
    EXPECT_NE(output.find("the target must be an organized"), std::string::npos) << output;
  }
  // NaN normals (clouds without normal estimation): the gate rejects every pair; PCL_WARN says why.
  for (const bool fused : {true, false}) {
    SCOPED_TRACE(fused ? "fused path" : "modular path");
    Cloud::Ptr no_normals(new Cloud(*target_.back()));
    for (pcl::PointNormal& point : no_normals->points)
      point.normal_x = point.normal_y = point.normal_z = std::numeric_limits<float>::quiet_NaN();
    Icp icp;
    icp.setUseFusedPath(fused);
    icp.setInputSource(source_.back());
    icp.setInputTarget(no_normals);
    icp.setTargetIntrinsics(k_.scaledToLevel(2));
    // A warning: hidden at L_ERROR, printed at L_WARN.
    EXPECT_EQ(consoleOutputOf([&] { icp.align(aligned); }, pcl::console::L_ERROR), "");
    const std::string output = consoleOutputOf([&] { icp.align(aligned); }, pcl::console::L_WARN);
    EXPECT_FALSE(icp.hasConverged());
    EXPECT_NE(output.find("[pcl::cad_tracking::ProjectiveIcp::align] level 0: only 0 inliers"), std::string::npos)
        << output;
    EXPECT_NE(output.find("valid target points have NaN normals"), std::string::npos) << output;
    // A caller that reports failures itself can silence it.
    icp.setPrintFailures(false);
    EXPECT_EQ(consoleOutputOf([&] { icp.align(aligned); }), "");
    EXPECT_FALSE(icp.hasConverged());
  }
  // A converged run prints nothing.
  Icp icp;
  icp.setInputSourcePyramid(source_);
  icp.setInputTargetPyramid(target_);
  icp.setTargetIntrinsics(k_);
  EXPECT_EQ(consoleOutputOf([&] { icp.align(aligned); }), "");
  EXPECT_TRUE(icp.hasConverged());
}

TEST_F(IcpPipeline, FitnessScoreIsTheSameThroughAPclRegistrationPointer)
{
  // Organized clouds with NaN background, as the library's pyramids and depthFrameToPointNormalCloud() give them:
  // pcl::Registration::getFitnessScore() is not virtual, and generic PCL code holds the registration by base pointer.
  for (const bool fused : {true, false}) {
    SCOPED_TRACE(fused ? "fused path" : "modular path");
    Icp::Ptr icp(new Icp);
    icp->setUseFusedPath(fused);
    icp->setInputSourcePyramid(source_);
    icp->setInputTargetPyramid(target_);
    icp->setTargetIntrinsics(k_);
    pcl::Registration<pcl::PointNormal, pcl::PointNormal>::Ptr base = icp;
    ASSERT_FALSE(source_.front()->is_dense);
    Cloud aligned;
    base->align(aligned);
    ASSERT_TRUE(base->hasConverged());
    const double derived_m2 = icp->getFitnessScore();
    const double through_base_m2 = base->getFitnessScore();
    EXPECT_GT(derived_m2, 0.0);
    EXPECT_LT(derived_m2, 1e-4);
    // The same points, moved the same way, summed in the same order: equal to rounding of the last digit.
    EXPECT_NEAR(through_base_m2, derived_m2, 1e-12 * derived_m2);
    const double within_1mm_m2 = icp->getFitnessScore(1e-6);
    EXPECT_NEAR(base->getFitnessScore(1e-6), within_1mm_m2, 1e-12 * within_1mm_m2);
  }
}

TEST(DepthFrameToPointNormalCloud, PointsAndNormalsOfATiltedPlane)
{
  // The plane n . p = -d with n = (0, sin 30, -cos 30), facing the camera, 1 m away along the optical axis.
  CameraIntrinsics k;
  k.width = 64;
  k.height = 48;
  k.fx = 60.0;
  k.fy = 60.0;
  k.cx = 31.5;
  k.cy = 23.5;
  const double tilt = 30.0 * M_PI / 180.0;
  const Eigen::Vector3d normal(0.0, std::sin(tilt), -std::cos(tilt));
  const double offset_m = std::cos(tilt) * 1.0; // n . (0, 0, 1) = -cos 30, so d = cos 30 puts (0, 0, 1 m) on it
  DepthFrame depth(k.width, k.height);
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u) {
      const Eigen::Vector3d ray((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
      depth.at(u, v) = static_cast<float>(-offset_m / normal.dot(ray));
    }
  depth.at(10, 10) = std::numeric_limits<float>::quiet_NaN(); // a missing pixel
  const Cloud::Ptr cloud = depthFrameToPointNormalCloud(depth, k);
  ASSERT_TRUE(cloud);
  EXPECT_EQ(cloud->width, 64u);
  EXPECT_EQ(cloud->height, 48u);
  EXPECT_FALSE(cloud->is_dense);
  int interior_normals = 0;
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u) {
      const pcl::PointNormal& p = cloud->at(u, v);
      if (u == 10 && v == 10) {
        EXPECT_FALSE(std::isfinite(p.z));
        continue;
      }
      const double z = depth.at(u, v);
      EXPECT_NEAR(p.x, (u - k.cx) / k.fx * z, 1e-6);
      EXPECT_NEAR(p.y, (v - k.cy) / k.fy * z, 1e-6);
      EXPECT_NEAR(p.z, z, 1e-6);
      const bool border = u == 0 || v == 0 || u == k.width - 1 || v == k.height - 1;
      const bool beside_hole = std::abs(u - 10) <= 1 && std::abs(v - 10) <= 1;
      if (border || beside_hole)
        continue;
      ASSERT_TRUE(std::isfinite(p.normal_x)) << u << ", " << v;
      EXPECT_NEAR(p.normal_x, normal.x(), 1e-4) << u << ", " << v;
      EXPECT_NEAR(p.normal_y, normal.y(), 1e-4) << u << ", " << v;
      EXPECT_NEAR(p.normal_z, normal.z(), 1e-4) << u << ", " << v;
      ++interior_normals;
    }
  EXPECT_EQ(interior_normals, 62 * 46 - 9); // all but the border and the 3 x 3 around the hole
  // A frame of another size than the intrinsics is refused.
  EXPECT_THROW(depthFrameToPointNormalCloud(DepthFrame(32, 24), k), std::invalid_argument);
}

} // namespace
