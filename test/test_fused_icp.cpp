// FusedProjectiveIcp against ProjectiveIcp with its default components: the same 6x6 system at the first iteration,
// the same final pose and the same report, on Castle-simu pairs rendered with the real CAD model and on a real pair
// (a dataset depth frame against the model rendered at the previous frame's ground-truth pose), least squares and
// Tukey; the same failure reasons on bad input. Times per align() of both paths are printed, not asserted.
#include <pcl/cad_tracking/depth/depth_pyramid.h>
#include <pcl/cad_tracking/io/visp_castle_simu.h>
#include <pcl/cad_tracking/registration/fused_projective_icp.h>
#include <pcl/cad_tracking/registration/projective_icp.h>
#include <pcl/cad_tracking/registration/transformation_estimation_point_to_plane_cholesky.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>

#include "registration_test_support.h"

#include <gtest/gtest.h>

#include <pcl/registration/correspondence_rejection_distance.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <string>
#include <vector>

using namespace pcl::cad_tracking;
using pcl::cad_tracking::test::perturbation;
using pcl::cad_tracking::test::pyramidClouds;
using pcl::cad_tracking::test::rotationErrorDeg;
using Cloud = pcl::PointCloud<pcl::PointNormal>;
using Icp = ProjectiveIcp<pcl::PointNormal, pcl::PointNormal>;
using Estimation = TransformationEstimationPointToPlaneCholesky<pcl::PointNormal, pcl::PointNormal>;

namespace {

/** One source / target pair of pyramids and the target camera. */
struct Pair
{
  std::vector<Cloud::ConstPtr> source;
  std::vector<Cloud::ConstPtr> target;
  CameraIntrinsics intrinsics;
};

/** Both paths configured alike: defaults, optionally Tukey, optionally other iterations or minimum inliers. */
struct Paths
{
  Icp modular; // the modular PCL path, forced: ProjectiveIcp would otherwise delegate to the fused path itself
  FusedProjectiveIcp fused;

  Paths(const Pair& pair, bool tukey, const std::vector<int>& iterations = {10, 5, 4}, std::size_t min_inliers = 30)
  {
    modular.setUseFusedPath(false);
    modular.setInputSourcePyramid(pair.source);
    modular.setInputTargetPyramid(pair.target);
    modular.setTargetIntrinsics(pair.intrinsics);
    modular.setIterationsPerLevel(iterations);
    modular.setMinInliers(min_inliers);
    if (tukey) {
      auto estimation = std::make_shared<Estimation>();
      estimation->setTukeyWeighting(true);
      modular.setTransformationEstimation(estimation);
    }
    fused.setInputSourcePyramid(pair.source);
    fused.setInputTargetPyramid(pair.target);
    fused.setTargetIntrinsics(pair.intrinsics);
    fused.setIterationsPerLevel(iterations);
    fused.setMinInliers(min_inliers);
    fused.setTukeyWeighting(tukey);
  }

  void alignBoth(const Eigen::Matrix4f& guess = Eigen::Matrix4f::Identity())
  {
    Cloud aligned;
    modular.align(aligned, guess);
    fused.align(guess);
  }
};

/** Largest entry difference relative to the largest entry of `expected`. */
template <typename Matrix>
double
relativeDifference(const Matrix& actual, const Matrix& expected)
{
  const double scale = expected.cwiseAbs().maxCoeff();
  return scale > 0.0 ? (actual - expected).cwiseAbs().maxCoeff() / scale : (actual - expected).cwiseAbs().maxCoeff();
}

/** The first iteration's system at the coarsest and at the finest level, then the whole run, must agree. */
void
expectSamePath(const Pair& pair, bool tukey, const std::string& name, const Eigen::Matrix4f& guess)
{
  for (const std::vector<int>& first_iteration : {std::vector<int>{1, 0, 0}, std::vector<int>{0, 0, 1}}) {
    Paths paths(pair, tukey, first_iteration);
    paths.alignBoth(guess);
    const ProjectiveIcpResult& expected = paths.modular.getResult();
    const ProjectiveIcpResult& actual = paths.fused.getResult();
    ASSERT_TRUE(expected.valid) << name << ": " << expected.failure_reason;
    ASSERT_TRUE(actual.valid) << name << ": " << actual.failure_reason;
    ASSERT_EQ(actual.levels.size(), 1u);
    const double matrix_difference = relativeDifference(actual.last_system_matrix, expected.last_system_matrix);
    const double vector_difference = relativeDifference(actual.last_system_vector, expected.last_system_vector);
    EXPECT_LT(matrix_difference, 1e-6) << name;
    EXPECT_LT(vector_difference, 1e-6) << name;
    EXPECT_EQ(actual.levels[0].correspondences, expected.levels[0].correspondences) << name;
    EXPECT_EQ(actual.levels[0].inliers, expected.levels[0].inliers) << name;
    std::printf("%s, first iteration at level %d: %zu pairs, %zu inliers; system relative difference %.2e (A), "
                "%.2e (b)\n",
                name.c_str(), expected.levels[0].level, expected.levels[0].correspondences, expected.levels[0].inliers,
                matrix_difference, vector_difference);
  }

  Paths paths(pair, tukey);
  paths.alignBoth(guess);
  const ProjectiveIcpResult& expected = paths.modular.getResult();
  const ProjectiveIcpResult& actual = paths.fused.getResult();
  ASSERT_TRUE(expected.valid) << name << ": " << expected.failure_reason;
  ASSERT_TRUE(actual.valid) << name << ": " << actual.failure_reason;
  const Eigen::Matrix4d expected_pose = paths.modular.getFinalTransformation().cast<double>();
  const Eigen::Matrix4d actual_pose = paths.fused.getFinalTransformation().cast<double>();
  const double translation_difference_m =
      (actual_pose.topRightCorner<3, 1>() - expected_pose.topRightCorner<3, 1>()).norm();
  const double rotation_difference_deg =
      rotationErrorDeg(actual_pose.topLeftCorner<3, 3>(), expected_pose.topLeftCorner<3, 3>());
  EXPECT_LT(translation_difference_m, 1e-6) << name;
  EXPECT_LT(rotation_difference_deg, 1e-5) << name;
  ASSERT_EQ(actual.levels.size(), expected.levels.size()) << name;
  for (std::size_t l = 0; l < expected.levels.size(); ++l) {
    EXPECT_EQ(actual.levels[l].level, expected.levels[l].level) << name;
    EXPECT_EQ(actual.levels[l].iterations, expected.levels[l].iterations) << name << " level " << l;
    EXPECT_EQ(actual.levels[l].reached_epsilon, expected.levels[l].reached_epsilon) << name << " level " << l;
    EXPECT_EQ(actual.levels[l].valid_source, expected.levels[l].valid_source) << name;
    EXPECT_EQ(actual.levels[l].valid_target, expected.levels[l].valid_target) << name;
    EXPECT_EQ(actual.levels[l].correspondences, expected.levels[l].correspondences) << name << " level " << l;
    EXPECT_EQ(actual.levels[l].inliers, expected.levels[l].inliers) << name << " level " << l;
    EXPECT_DOUBLE_EQ(actual.levels[l].inlier_ratio, expected.levels[l].inlier_ratio) << name;
    EXPECT_NEAR(actual.levels[l].rms_residual_m, expected.levels[l].rms_residual_m,
                1e-9 + 1e-6 * expected.levels[l].rms_residual_m)
        << name;
  }
  EXPECT_LT(relativeDifference(actual.last_system_matrix, expected.last_system_matrix), 1e-6) << name;
  std::printf("%s, whole run: pose difference %.2e m, %.2e deg; iterations %d/%d/%d, inliers %zu/%zu/%zu, final RMS "
              "residual %.3f mm\n",
              name.c_str(), translation_difference_m, rotation_difference_deg, expected.levels[0].iterations,
              expected.levels[1].iterations, expected.levels[2].iterations, expected.levels[0].inliers,
              expected.levels[1].inliers, expected.levels[2].inliers, expected.levels[2].rms_residual_m * 1e3);
}

double
medianMs(const std::function<void()>& run, int repetitions = 5)
{
  std::vector<double> times_ms;
  for (int i = 0; i < repetitions; ++i) {
    const auto start = std::chrono::steady_clock::now();
    run();
    times_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
  }
  std::nth_element(times_ms.begin(), times_ms.begin() + repetitions / 2, times_ms.end());
  return times_ms[static_cast<std::size_t>(repetitions / 2)];
}

void
printTimes(const Pair& pair, bool tukey, const std::string& name)
{
  Paths paths(pair, tukey);
  Cloud aligned;
  const double modular_ms = medianMs([&] { paths.modular.align(aligned); });
  const double fused_ms = medianMs([&] { paths.fused.align(); });
  std::printf("%s: align() median of 5, ProjectiveIcp %.1f ms, FusedProjectiveIcp %.1f ms (%.1fx)\n", name.c_str(),
              modular_ms, fused_ms, modular_ms / fused_ms);
}

class FusedIcpCastle : public pcl::cad_tracking::test::CastleSimuSuite
{
protected:
  /** Target rendered at frame 20's pose, source at delta * that pose, both with the rendered-depth options. */
  static Pair renderedPair(const Eigen::Isometry3d& delta)
  {
    const CameraIntrinsics k = dataset_->depthIntrinsics();
    const Eigen::Isometry3d target_pose = dataset_->depthCameraFromModel(20);
    return {pyramidClouds(renderer_->render(delta * target_pose), k, true),
            pyramidClouds(renderer_->render(target_pose), k, true), k};
  }

  /** The dataset's depth frame `frame` (raw options) against the model rendered at frame - 1's ground truth. */
  static Pair realPair(int frame)
  {
    const CameraIntrinsics k = dataset_->depthIntrinsics();
    return {pyramidClouds(dataset_->loadDepth(frame), k, false),
            pyramidClouds(renderer_->render(dataset_->depthCameraFromModel(frame - 1)), k, true), k};
  }

  static std::vector<Eigen::Isometry3d> perturbations()
  {
    return {perturbation({0.01, 0.0, 0.0}, {0.0, 0.0, 1.0}, 1.0),
            perturbation({0.0, -0.01, 0.005}, {1.0, 0.0, 0.0}, 1.0),
            perturbation({-0.005, 0.005, -0.01}, {1.0, 1.0, 0.0}, 1.0)};
  }

};


} // namespace

TEST_F(FusedIcpCastle, RenderedPairsLeastSquaresMatchProjectiveIcp)
{
  int index = 0;
  for (const Eigen::Isometry3d& delta : perturbations())
    expectSamePath(renderedPair(delta), false, "rendered pair " + std::to_string(index++) + ", least squares",
                   Eigen::Matrix4f::Identity());
}

TEST_F(FusedIcpCastle, RenderedPairsTukeyMatchProjectiveIcp)
{
  int index = 0;
  for (const Eigen::Isometry3d& delta : perturbations())
    expectSamePath(renderedPair(delta), true, "rendered pair " + std::to_string(index++) + ", Tukey",
                   Eigen::Matrix4f::Identity());
}

TEST_F(FusedIcpCastle, RealPairMatchesProjectiveIcp)
{
  // Frame 10 of the real sequence as the source, the model at frame 9's ground truth as the target; the guess is the
  // identity, as a tracker predicting no motion would start.
  const Pair pair = realPair(10);
  expectSamePath(pair, false, "real pair (frame 10 vs model at 9), least squares", Eigen::Matrix4f::Identity());
  expectSamePath(pair, true, "real pair (frame 10 vs model at 9), Tukey", Eigen::Matrix4f::Identity());
}

TEST_F(FusedIcpCastle, FailureReasonsMatchProjectiveIcp)
{
  const Pair good = renderedPair(perturbations().front());
  auto allNan = [](const std::vector<Cloud::ConstPtr>& levels) {
    std::vector<Cloud::ConstPtr> out;
    for (const Cloud::ConstPtr& level : levels) {
      Cloud::Ptr cloud(new Cloud(*level));
      for (pcl::PointNormal& point : cloud->points)
        point.x = point.y = point.z = std::numeric_limits<float>::quiet_NaN();
      cloud->is_dense = false;
      out.push_back(cloud);
    }
    return out;
  };
  auto expectSameFailure = [](Paths& paths, const std::string& name) {
    paths.alignBoth();
    EXPECT_FALSE(paths.modular.getResult().valid) << name;
    EXPECT_FALSE(paths.fused.getResult().valid) << name;
    EXPECT_FALSE(paths.fused.hasConverged()) << name;
    EXPECT_EQ(paths.fused.getResult().failure_reason, paths.modular.getResult().failure_reason) << name;
    EXPECT_EQ(paths.fused.getResult().levels.size(), paths.modular.getResult().levels.size()) << name;
    EXPECT_TRUE(paths.fused.getFinalTransformation().isIdentity()) << name; // the guess
    std::printf("%s: \"%s\"\n", name.c_str(), paths.fused.getResult().failure_reason.c_str());
  };
  {
    Paths paths({allNan(good.source), good.target, good.intrinsics}, false);
    expectSameFailure(paths, "all-NaN source");
  }
  {
    Paths paths({good.source, allNan(good.target), good.intrinsics}, false);
    expectSameFailure(paths, "all-NaN target");
  }
  {
    // Too few inliers: the message carries both the inlier and the pair counts, so they must match exactly.
    Paths paths(good, false, {10, 5, 4}, 1000000000);
    expectSameFailure(paths, "minimum inliers 1e9");
  }
  {
    Paths paths(good, false, {10, 5});
    expectSameFailure(paths, "two iteration counts for three levels");
  }
  {
    Paths paths({good.source, {good.target[0], good.target[1]}, good.intrinsics}, false);
    expectSameFailure(paths, "three source levels, two target levels");
  }
}

TEST_F(FusedIcpCastle, PyramidsReadInPlaceGiveTheCloudsResult)
{
  // The tracker's input (DepthPyramid planes, nothing copied) against ProjectiveIcp's (the same levels as clouds,
  // copied in): the same pose and report, to the bit, least squares and Tukey, on the real pair.
  const CameraIntrinsics k = dataset_->depthIntrinsics();
  DepthPyramid raw, rendered;
  DepthPyramidOptions raw_options = DepthPyramidOptions::forRawDepth(),
                      rendered_options = DepthPyramidOptions::forRenderedDepth();
  raw_options.build_point_clouds = rendered_options.build_point_clouds = false;
  raw.build(dataset_->loadDepth(10), k, raw_options);
  rendered.build(renderer_->render(dataset_->depthCameraFromModel(9)), k, rendered_options);
  const Pair pair = realPair(10);
  for (const bool tukey : {false, true}) {
    FusedProjectiveIcp in_place, copied;
    for (FusedProjectiveIcp* icp : {&in_place, &copied}) {
      icp->setTargetIntrinsics(k);
      icp->setTukeyWeighting(tukey);
    }
    in_place.setInputSourcePyramid(raw);
    in_place.setInputTargetPyramid(rendered);
    copied.setInputSourcePyramid(pair.source);
    copied.setInputTargetPyramid(pair.target);
    ASSERT_TRUE(in_place.align()) << in_place.getResult().failure_reason;
    ASSERT_TRUE(copied.align()) << copied.getResult().failure_reason;
    EXPECT_TRUE(in_place.getFinalTransformation() == copied.getFinalTransformation()) << "tukey " << tukey;
    EXPECT_TRUE(in_place.getResult().last_system_matrix == copied.getResult().last_system_matrix);
    ASSERT_EQ(in_place.getResult().levels.size(), 3u);
    for (std::size_t l = 0; l < 3; ++l) {
      EXPECT_EQ(in_place.getResult().levels[l].iterations, copied.getResult().levels[l].iterations);
      EXPECT_EQ(in_place.getResult().levels[l].inliers, copied.getResult().levels[l].inliers);
      EXPECT_EQ(in_place.getResult().levels[l].valid_source, copied.getResult().levels[l].valid_source);
      EXPECT_EQ(in_place.getResult().levels[l].valid_target, copied.getResult().levels[l].valid_target);
    }
    // Moving the model 2 mm between frames is recovered (the pair is real data: frame 10 against frame 9's pose).
    const Eigen::Matrix4d previous_from_current = in_place.getFinalTransformation().cast<double>();
    const Eigen::Isometry3d estimate =
        Eigen::Isometry3d(previous_from_current).inverse() * dataset_->depthCameraFromModel(9);
    const Eigen::Isometry3d truth = dataset_->depthCameraFromModel(10);
    EXPECT_LT((estimate.translation() - truth.translation()).norm(), tukey ? 2e-4 : 2e-3) << "tukey " << tukey;
    // Running again on the same input gives the same result (every buffer is reused, none is stale).
    const Eigen::Matrix4f first = in_place.getFinalTransformation();
    ASSERT_TRUE(in_place.align());
    EXPECT_TRUE(in_place.getFinalTransformation() == first);
  }
}

TEST_F(FusedIcpCastle, ProjectiveIcpAlignsPyramidsInPlaceOnlyWhenTheFusedPathApplies)
{
  const CameraIntrinsics k = dataset_->depthIntrinsics();
  DepthPyramid raw, rendered;
  raw.build(dataset_->loadDepth(10), k, DepthPyramidOptions::forRawDepth());
  rendered.build(renderer_->render(dataset_->depthCameraFromModel(9)), k, DepthPyramidOptions::forRenderedDepth());
  const Pair pair = realPair(10);

  Icp in_place;
  in_place.setTargetIntrinsics(k);
  ASSERT_TRUE(in_place.fusedPathApplies());
  ASSERT_TRUE(in_place.alignPyramidsInPlace(raw, rendered));
  EXPECT_TRUE(in_place.lastRunWasFused());
  Icp through_align;
  through_align.setTargetIntrinsics(k);
  through_align.setInputSourcePyramid(pair.source);
  through_align.setInputTargetPyramid(pair.target);
  Cloud aligned;
  through_align.align(aligned);
  ASSERT_TRUE(through_align.hasConverged());
  EXPECT_TRUE(in_place.hasConverged());
  EXPECT_TRUE(in_place.getFinalTransformation() == through_align.getFinalTransformation());
  EXPECT_EQ(in_place.getResult().levels.back().inliers, through_align.getResult().levels.back().inliers);

  // Any other component, or the fused path switched off: nothing done, the caller must use align().
  Icp modular;
  modular.setTargetIntrinsics(k);
  modular.setUseFusedPath(false);
  EXPECT_FALSE(modular.fusedPathApplies());
  EXPECT_FALSE(modular.alignPyramidsInPlace(raw, rendered));
  EXPECT_FALSE(modular.lastRunWasFused());
  EXPECT_FALSE(modular.getResult().valid);
  Icp extra_rejector;
  extra_rejector.setTargetIntrinsics(k);
  extra_rejector.addCorrespondenceRejector(std::make_shared<pcl::registration::CorrespondenceRejectorDistance>());
  EXPECT_FALSE(extra_rejector.fusedPathApplies());
  EXPECT_FALSE(extra_rejector.alignPyramidsInPlace(raw, rendered));
  Icp no_intrinsics;
  EXPECT_FALSE(no_intrinsics.fusedPathApplies());
}

TEST_F(FusedIcpCastle, PrintsTimePerAlign)
{
  printTimes(renderedPair(perturbations().front()), false, "rendered pair, least squares");
  printTimes(renderedPair(perturbations().front()), true, "rendered pair, Tukey");
  printTimes(realPair(10), false, "real pair, least squares");
  printTimes(realPair(10), true, "real pair, Tukey");
}
