// ProjectiveIcp: the coarse-to-fine projective point-to-plane ICP as a pcl::Registration. Ground truth comes from
// rendering the real Castle-simu CAD model at known poses with our renderer; thresholds are checked on planes whose
// geometry makes every pair's distance and angle known.
#include <pcl/cad_tracking/depth/depth_filters.h>
#include <pcl/cad_tracking/depth/depth_pyramid.h>
#include <pcl/cad_tracking/io/visp_castle_simu.h>
#include <pcl/cad_tracking/model/mesh_primitives.h>
#include <pcl/cad_tracking/registration/correspondence_estimation_projective.h>
#include <pcl/cad_tracking/registration/projective_icp.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>

#include <pcl/registration/correspondence_estimation_organized_projection.h>
#include <pcl/registration/correspondence_rejection_median_distance.h>

#include "registration_test_support.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <random>

using namespace pcl::cad_tracking;
using pcl::cad_tracking::test::perturbation;
using pcl::cad_tracking::test::pyramidClouds;
using pcl::cad_tracking::test::rotationErrorDeg;
using Cloud = pcl::PointCloud<pcl::PointNormal>;
using Icp = ProjectiveIcp<pcl::PointNormal, pcl::PointNormal>;

namespace {

/** The Castle-simu scene: the real CAD model, the dataset's intrinsics and a ground-truth pose as the target. */
class CastleScene : public pcl::cad_tracking::test::CastleSimuSuite
{
protected:
  /** Renders the target at the dataset's frame-20 pose and the source at `delta` * that pose, optionally with
   * Gaussian depth noise, aligns, and returns the recovered camera_target_from_camera_source. */
  Eigen::Isometry3d align(const Eigen::Isometry3d& delta, double noise_sigma_m, Icp& icp, unsigned seed = 1,
                          bool bilateral = false)
  {
    const CameraIntrinsics k = dataset_->depthIntrinsics();
    const Eigen::Isometry3d target_pose = dataset_->depthCameraFromModel(20);
    DepthFrame target_depth = renderer_->render(target_pose);
    DepthFrame source_depth = renderer_->render(delta * target_pose);
    if (noise_sigma_m > 0.0) {
      std::mt19937 generator(seed);
      std::normal_distribution<float> noise(0.0f, static_cast<float>(noise_sigma_m));
      for (float& z : source_depth.depth_m)
        if (std::isfinite(z))
          z += noise(generator);
    }
    if (bilateral) {
      const RawDepthFilterOptions filter; // KinectFusion's parameters
      DepthFrame filtered;
      bilateralFilterDepth(source_depth, filtered, filter.bilateral_sigma_space_px, filter.bilateral_sigma_depth_m,
                           filter.bilateral_radius_px);
      source_depth = filtered;
    }
    icp.setInputSourcePyramid(pyramidClouds(source_depth, k, noise_sigma_m == 0.0));
    icp.setInputTargetPyramid(pyramidClouds(target_depth, k, true));
    icp.setTargetIntrinsics(k);
    Cloud aligned;
    icp.align(aligned);
    Eigen::Isometry3d result;
    result.matrix() = icp.getFinalTransformation().cast<double>();
    return result;
  }

  /** 1-3 cm and 1-5 degrees in several directions, each rotation about the centroid of the visible model (as when
   * the camera circles the object). Projective ICP pairs only points that the motion moved less than the 50 mm gate,
   * so its basin is bounded by how far the model moves in the image, not by the translation or angle alone; the
   * test checks that every case stays inside it. */
  static std::vector<Eigen::Isometry3d> perturbations()
  {
    const CameraIntrinsics k = dataset_->depthIntrinsics();
    const DepthFrame target_depth = renderer_->render(dataset_->depthCameraFromModel(20));
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    int count = 0;
    for (int v = 0; v < k.height; ++v)
      for (int u = 0; u < k.width; ++u)
        if (std::isfinite(target_depth.at(u, v))) {
          centroid += k.backProject(u, v, target_depth.at(u, v));
          ++count;
        }
    centroid /= count;
    auto pivoted = [&](const Eigen::Vector3d& translation_m, const Eigen::Vector3d& axis, double angle_deg) {
      return Eigen::Translation3d(translation_m + centroid) * perturbation(Eigen::Vector3d::Zero(), axis, angle_deg) *
             Eigen::Translation3d(-centroid);
    };
    return {pivoted({0.01, 0.0, 0.0}, {0.0, 0.0, 1.0}, 1.0), pivoted({0.0, -0.02, 0.01}, {1.0, 0.0, 0.0}, 3.0),
            pivoted({-0.01, 0.01, -0.01}, {1.0, 1.0, 0.0}, 2.0), pivoted({0.01, 0.01, 0.0}, {0.0, 1.0, 0.3}, 5.0),
            pivoted({0.0, 0.0, -0.03}, {-0.5, 0.2, 1.0}, 4.0)};
  }

  /** Largest distance a visible model point moves in the target camera's frame under `delta`, metres. */
  static double largestDisplacementM(const Eigen::Isometry3d& delta)
  {
    const CameraIntrinsics k = dataset_->depthIntrinsics();
    const DepthFrame target_depth = renderer_->render(dataset_->depthCameraFromModel(20));
    double largest_m = 0.0;
    for (int v = 0; v < k.height; ++v)
      for (int u = 0; u < k.width; ++u)
        if (std::isfinite(target_depth.at(u, v))) {
          const Eigen::Vector3d p = k.backProject(u, v, target_depth.at(u, v));
          largest_m = std::max(largest_m, (delta * p - p).norm());
        }
    return largest_m;
  }

};


/** A camera so narrow (fx = 5000 px on 160 x 120) that every ray is within 0.013 % of the optical axis: a pair's
 * distance between two fronto-parallel planes is then their separation to within 7 micrometres. */
CameraIntrinsics
narrowCamera()
{
  CameraIntrinsics k;
  k.fx = k.fy = 5000.0;
  k.cx = 79.5;
  k.cy = 59.5;
  k.width = 160;
  k.height = 120;
  return k;
}

/** Plane clouds seen by narrowCamera(): the target plane at 1 m, the source plane at `source_depth_m` tilted by
 * `source_tilt_deg` about the optical-axis point (1 m), with normals flipped when `flip_source_normals`; runs one
 * iteration and returns the number of source points that have a normal (the most pairs there can be). */
std::size_t
planePair(double source_depth_m, double source_tilt_deg, bool flip_source_normals, Icp& icp)
{
  const CameraIntrinsics k = narrowCamera();
  DepthRenderer renderer;
  renderer.setIntrinsics(k);
  renderer.setModel(makePlaneMesh(0.5, 0.5));
  Eigen::Isometry3d target_pose = Eigen::Isometry3d::Identity();
  target_pose.translation() = Eigen::Vector3d(0.0, 0.0, 1.0);
  Eigen::Isometry3d source_pose = Eigen::Isometry3d::Identity();
  source_pose.linear() = Eigen::AngleAxisd(source_tilt_deg * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
  source_pose.translation() = Eigen::Vector3d(0.0, 0.0, source_depth_m);
  std::vector<Cloud::ConstPtr> source = pyramidClouds(renderer.render(source_pose), k, true, 1);
  if (flip_source_normals) {
    Cloud::Ptr flipped(new Cloud(*source.front()));
    for (auto& point : flipped->points)
      point.getNormalVector3fMap() *= -1.0f;
    source.front() = flipped;
  }
  icp.setInputSourcePyramid(source);
  icp.setInputTargetPyramid(pyramidClouds(renderer.render(target_pose), k, true, 1));
  icp.setTargetIntrinsics(k);
  icp.setMaximumIterations(1);
  icp.setIterationsPerLevel({1});
  Cloud aligned;
  icp.align(aligned);
  std::size_t with_normal = 0;
  for (const auto& point : source.front()->points)
    with_normal += std::isfinite(point.z) && std::isfinite(point.normal_z) ? 1 : 0;
  return with_normal;
}

} // namespace

TEST_F(CastleScene, RecoversKnownPerturbationsExactlyWithoutNoise)
{
  for (const Eigen::Isometry3d& delta : perturbations()) {
    const double displacement_m = largestDisplacementM(delta);
    ASSERT_LT(displacement_m, 0.05);
    Icp icp;
    const Eigen::Isometry3d recovered = align(delta, 0.0, icp);
    ASSERT_TRUE(icp.hasConverged()) << icp.getResult().failure_reason;
    const Eigen::Isometry3d expected = delta.inverse(); // maps source-camera points into the target camera
    const double translation_error_m = (recovered.translation() - expected.translation()).norm();
    const double rotation_error_deg = rotationErrorDeg(recovered.linear(), expected.linear());
    EXPECT_LT(translation_error_m, 1e-4) << "delta t " << delta.translation().transpose();
    EXPECT_LT(rotation_error_deg, 0.01) << "delta t " << delta.translation().transpose();
    ASSERT_EQ(icp.getResult().levels.size(), 3u);
    EXPECT_EQ(icp.getResult().levels.front().level, 2); // coarsest first
    EXPECT_TRUE(icp.lastRunWasFused());                 // default components: the fused path
    std::printf("perturbation %.1f deg (moves the model by up to %.0f mm): error %.4f mm, %.5f deg, "
                "iterations %d/%d/%d, inliers %zu/%zu/%zu\n",
                rotationErrorDeg(delta.linear(), Eigen::Matrix3d::Identity()), displacement_m * 1e3,
                translation_error_m * 1e3, rotation_error_deg, icp.getResult().levels[0].iterations,
                icp.getResult().levels[1].iterations, icp.getResult().levels[2].iterations,
                icp.getResult().levels[0].inliers, icp.getResult().levels[1].inliers,
                icp.getResult().levels[2].inliers);
  }
}

TEST_F(CastleScene, RecoversKnownPerturbationsWithTwoMillimetreDepthNoise)
{
  // The raw frame goes through the optional bilateral filter (KinectFusion's parameters), as a noisy sensor's would:
  // unfiltered, 2 mm of noise on one-pixel differences leaves so few source normals within 20 degrees of the model's
  // that the errors grow to 0.6-1.4 mm and 0.08-0.22 deg (measured on these five cases).
  unsigned seed = 7;
  for (const Eigen::Isometry3d& delta : perturbations()) {
    Icp icp;
    const Eigen::Isometry3d recovered = align(delta, 0.002, icp, seed++, true);
    ASSERT_TRUE(icp.hasConverged()) << icp.getResult().failure_reason;
    const Eigen::Isometry3d expected = delta.inverse();
    const double translation_error_m = (recovered.translation() - expected.translation()).norm();
    const double rotation_error_deg = rotationErrorDeg(recovered.linear(), expected.linear());
    EXPECT_LT(translation_error_m, 1e-3);
    EXPECT_LT(rotation_error_deg, 0.1);
    EXPECT_GT(icp.getResult().levels.back().rms_residual_m, 1e-4); // the filtered noise is seen in the residual
    std::printf("with 2 mm noise: %.1f deg (moves the model by up to %.0f mm) -> error %.3f mm, %.4f deg, RMS residual "
                "%.2f mm, inliers "
                "%zu/%zu/%zu of %zu/%zu/%zu\n",
                rotationErrorDeg(delta.linear(), Eigen::Matrix3d::Identity()), largestDisplacementM(delta) * 1e3,
                translation_error_m * 1e3, rotation_error_deg, icp.getResult().levels.back().rms_residual_m * 1e3,
                icp.getResult().levels[0].inliers, icp.getResult().levels[1].inliers, icp.getResult().levels[2].inliers,
                icp.getResult().levels[0].valid_source, icp.getResult().levels[1].valid_source,
                icp.getResult().levels[2].valid_source);
  }
}

TEST_F(CastleScene, AWrongMinimumShowsInTheInlierRatio)
{
  // Inside the 50 mm gate is not always inside the basin: this 27 mm / 2 degree case, moving the model by at most
  // 30 mm, slides into a minimum 31 mm off. It is pinned here because the inlier ratio tells it apart, which a
  // tracker can use to flag such frames: about 0.46 here against 0.84-0.90 for the converging cases above.
  const std::vector<Eigen::Isometry3d> good = perturbations();
  const Eigen::Isometry3d bad = Eigen::Translation3d(-0.005, 0.0, -0.01) * good[2];
  Icp icp;
  const Eigen::Isometry3d recovered = align(bad, 0.0, icp);
  const double error_m = (recovered.translation() - bad.inverse().translation()).norm();
  ASSERT_TRUE(icp.hasConverged());
  EXPECT_GT(error_m, 0.01);
  EXPECT_LT(icp.getResult().levels.back().inlier_ratio, 0.6);
  Icp good_icp;
  align(good[2], 0.0, good_icp);
  EXPECT_GT(good_icp.getResult().levels.back().inlier_ratio, 0.8);
  std::printf("wrong minimum: error %.1f mm, inlier ratio %.2f (a converging case: %.2f)\n", error_m * 1e3,
              icp.getResult().levels.back().inlier_ratio, good_icp.getResult().levels.back().inlier_ratio);
}

TEST_F(CastleScene, OneIterationPerLevelAlsoWorks)
{
  Icp icp;
  icp.setIterationsPerLevel({1, 1, 1});
  const Eigen::Isometry3d delta = perturbation({0.005, -0.003, 0.002}, {0.2, 1.0, 0.0}, 1.0);
  const Eigen::Isometry3d recovered = align(delta, 0.0, icp);
  ASSERT_TRUE(icp.hasConverged()) << icp.getResult().failure_reason;
  for (const ProjectiveIcpLevelReport& level : icp.getResult().levels)
    EXPECT_EQ(level.iterations, 1);
  // Three Gauss-Newton steps from 6 mm / 1 deg: much closer, not exact.
  EXPECT_LT((recovered.translation() - delta.inverse().translation()).norm(), 1e-3);
  EXPECT_LT(rotationErrorDeg(recovered.linear(), delta.inverse().linear()), 0.1);
}

// A plane constrains only three of the six degrees of freedom, so these runs end flagged as degenerate; what they
// check is which pairs the rejectors let through, reported before the solve.
TEST(ProjectiveIcpThresholds, DistanceThresholdMeansFiftyMillimetres)
{
  Icp kept, rejected;
  const std::size_t possible_pairs = planePair(1.049, 0.0, false, kept);
  planePair(1.051, 0.0, false, rejected);
  ASSERT_EQ(kept.getResult().levels.size(), 1u);
  EXPECT_GT(possible_pairs, 18000u);
  EXPECT_EQ(kept.getResult().levels[0].inliers, possible_pairs); // every pixel with a normal pairs at 49 mm
  EXPECT_NE(kept.getResult().failure_reason.find("degenerate"), std::string::npos) << kept.getResult().failure_reason;
  ASSERT_EQ(rejected.getResult().levels.size(), 1u);
  EXPECT_GT(rejected.getResult().levels[0].correspondences, 18000u); // paired, then rejected for the distance
  EXPECT_EQ(rejected.getResult().levels[0].inliers, 0u);
  EXPECT_NE(rejected.getResult().failure_reason.find("inliers"), std::string::npos);
}

TEST(ProjectiveIcpThresholds, AngleThresholdMeansTwentyDegreesAndAntiParallelIsRejected)
{
  Icp kept, rejected, anti_parallel;
  const std::size_t with_normal = planePair(1.0, 19.0, false, kept);
  planePair(1.0, 21.0, false, rejected);
  const std::size_t possible_pairs = planePair(1.0, 0.0, true, anti_parallel);
  ASSERT_EQ(kept.getResult().levels.size(), 1u);
  // Within the narrow view the 19 degree plane stays within 50 mm of the target: every pair whose source point has a
  // normal (all but the image border) is kept.
  EXPECT_GT(with_normal, 18000u);
  EXPECT_EQ(kept.getResult().levels[0].inliers, with_normal);
  ASSERT_EQ(rejected.getResult().levels.size(), 1u);
  EXPECT_GT(rejected.getResult().levels[0].correspondences, 1000u); // paired, then rejected for the angle
  EXPECT_EQ(rejected.getResult().levels[0].inliers, 0u);
  ASSERT_EQ(anti_parallel.getResult().levels.size(), 1u);
  EXPECT_GE(anti_parallel.getResult().levels[0].correspondences, possible_pairs);
  EXPECT_EQ(anti_parallel.getResult().levels[0].inliers, 0u);
}

TEST(ProjectiveIcpThresholds, ThresholdsAreOptions)
{
  Icp wider;
  wider.setMaxCorrespondenceDistance(0.06);
  const std::size_t possible_pairs = planePair(1.051, 0.0, false, wider);
  ASSERT_EQ(wider.getResult().levels.size(), 1u);
  EXPECT_EQ(wider.getResult().levels[0].inliers, possible_pairs);
  Icp wider_angle;
  wider_angle.setMaxNormalAngleDeg(25.0);
  planePair(1.0, 21.0, false, wider_angle);
  ASSERT_EQ(wider_angle.getResult().levels.size(), 1u);
  EXPECT_GT(wider_angle.getResult().levels[0].inliers, 1000u);
}

TEST_F(CastleScene, AUserRejectorChangesTheResultTheWayItShould)
{
  // The source sees an object the model does not have (a box in front of the castle): its pixels pair with model
  // pixels behind it and bias the estimate unless rejected. A median-distance rejector drops the far pairs.
  const CameraIntrinsics k = dataset_->depthIntrinsics();
  const Eigen::Isometry3d target_pose = dataset_->depthCameraFromModel(20);
  const Eigen::Isometry3d delta = perturbation({0.004, 0.0, -0.003}, {0.0, 1.0, 0.0}, 0.5);
  DepthFrame target_depth = renderer_->render(target_pose);
  DepthFrame source_depth = renderer_->render(delta * target_pose);
  int occluded = 0;
  for (int v = 200; v < 300; ++v)
    for (int u = 280; u < 380; ++u)
      if (std::isfinite(source_depth.at(u, v))) {
        source_depth.at(u, v) -= 0.03f; // 3 cm in front of the model: within the 50 mm gate
        ++occluded;
      }
  ASSERT_GT(occluded, 5000);

  auto run = [&](Icp& icp) {
    icp.setInputSourcePyramid(pyramidClouds(source_depth, k, true));
    icp.setInputTargetPyramid(pyramidClouds(target_depth, k, true));
    icp.setTargetIntrinsics(k);
    Cloud aligned;
    icp.align(aligned);
    Eigen::Isometry3d result;
    result.matrix() = icp.getFinalTransformation().cast<double>();
    return (result.translation() - delta.inverse().translation()).norm();
  };
  Icp plain;
  const double plain_error_m = run(plain);
  Icp with_median;
  auto median = std::make_shared<pcl::registration::CorrespondenceRejectorMedianDistance>();
  median->setMedianFactor(3.0);
  with_median.addCorrespondenceRejector(median);
  const double median_error_m = run(with_median);
  ASSERT_TRUE(plain.hasConverged());
  ASSERT_TRUE(with_median.hasConverged());
  EXPECT_LT(with_median.getResult().levels.back().inliers, plain.getResult().levels.back().inliers);
  EXPECT_GT(plain_error_m, 2e-3);                 // the occluder drags the plain estimate by millimetres
  EXPECT_LT(median_error_m, 0.5 * plain_error_m); // the extra rejector removes most of that
  std::printf("occluder: translation error %.2f mm with the default rejectors, %.2f mm with a median rejector "
              "added (%zu vs %zu inliers)\n",
              plain_error_m * 1e3, median_error_m * 1e3, plain.getResult().levels.back().inliers,
              with_median.getResult().levels.back().inliers);
}

TEST_F(CastleScene, PclsStockOrganizedProjectionGivesTheSamePoseWhereItsDefectsDoNotMatter)
{
  // PCL's class truncates pixel coordinates (a half-pixel shift of the pairing) and stores plain distances. Inside
  // ProjectiveIcp the distance rejector is then fed the clouds and recomputes the distances itself, so only the
  // shift remains, and on the castle's planes it does not move point-to-plane pairs off their planes: both agree.
  const Eigen::Isometry3d delta = perturbation({0.0008, -0.0005, 0.0003}, {1.0, 0.5, 0.2}, 0.1);
  Icp ours;
  const Eigen::Isometry3d ours_result = align(delta, 0.0, ours);
  Icp stock;
  stock.setCorrespondenceEstimation(
      std::make_shared<
          pcl::registration::CorrespondenceEstimationOrganizedProjection<pcl::PointNormal, pcl::PointNormal>>());
  const Eigen::Isometry3d stock_result = align(delta, 0.0, stock);
  ASSERT_TRUE(ours.hasConverged()) << ours.getResult().failure_reason;
  ASSERT_TRUE(stock.hasConverged()) << stock.getResult().failure_reason;
  EXPECT_FALSE(stock.lastRunWasFused()); // a replaced component: the modular path
  EXPECT_LT((ours_result.translation() - stock_result.translation()).norm(), 1e-4);
  EXPECT_LT(rotationErrorDeg(ours_result.linear(), stock_result.linear()), 0.01);
  EXPECT_LT((ours_result.translation() - delta.inverse().translation()).norm(), 1e-4);
}

TEST(ProjectiveIcpBadInput, EmptyOrDisjointInputGivesAFlaggedFailureAndTheGuessBack)
{
  const CameraIntrinsics k = narrowCamera();
  DepthRenderer renderer;
  renderer.setIntrinsics(k);
  renderer.setModel(makePlaneMesh(0.5, 0.5));
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(0.0, 0.0, 1.0);
  const std::vector<Cloud::ConstPtr> plane = pyramidClouds(renderer.render(pose), k, true);
  const std::vector<Cloud::ConstPtr> nothing = pyramidClouds(DepthFrame(k.width, k.height), k, true);
  Eigen::Isometry3d aside = pose;
  aside.translation().x() = 3.0; // the model is out of view
  const std::vector<Cloud::ConstPtr> out_of_view = pyramidClouds(renderer.render(aside), k, true);
  Eigen::Matrix4f guess = Eigen::Matrix4f::Identity();
  guess(0, 3) = 0.001f;

  struct Case
  {
    const char* name;
    std::vector<Cloud::ConstPtr> source, target;
    const char* reason;
  };
  const std::vector<Case> cases = {{"all-NaN source", nothing, plane, "source has no valid points"},
                                   {"all-NaN target", plane, nothing, "target has no valid points"},
                                   {"target not in view", plane, out_of_view, "target has no valid points"}};
  for (const Case& c : cases) {
    Icp icp;
    icp.setInputSourcePyramid(c.source);
    icp.setInputTargetPyramid(c.target);
    icp.setTargetIntrinsics(k);
    Cloud aligned;
    icp.align(aligned, guess);
    EXPECT_FALSE(icp.hasConverged()) << c.name;
    EXPECT_NE(icp.getResult().failure_reason.find(c.reason), std::string::npos)
        << c.name << ": " << icp.getResult().failure_reason;
    EXPECT_TRUE(icp.getFinalTransformation().isApprox(guess)) << c.name;
    EXPECT_TRUE(icp.getFinalTransformation().allFinite()) << c.name;
  }

  // Zero overlap: the source plane lies entirely beside the target's view once transformed by the guess.
  Icp disjoint;
  disjoint.setInputSourcePyramid(plane);
  disjoint.setInputTargetPyramid(plane);
  disjoint.setTargetIntrinsics(k);
  Eigen::Matrix4f far_guess = Eigen::Matrix4f::Identity();
  far_guess(0, 3) = 1.0f;
  Cloud aligned;
  disjoint.align(aligned, far_guess);
  EXPECT_FALSE(disjoint.hasConverged());
  EXPECT_NE(disjoint.getResult().failure_reason.find("inliers"), std::string::npos)
      << disjoint.getResult().failure_reason;
  EXPECT_TRUE(disjoint.getFinalTransformation().isApprox(far_guess));

  // A plane alone does not constrain in-plane motion: flagged as degenerate, not a silently wrong pose.
  Icp planar;
  planar.setInputSourcePyramid(plane);
  planar.setInputTargetPyramid(plane);
  planar.setTargetIntrinsics(k);
  planar.align(aligned, guess);
  EXPECT_FALSE(planar.hasConverged());
  EXPECT_NE(planar.getResult().failure_reason.find("degenerate"), std::string::npos)
      << planar.getResult().failure_reason;

  // Mismatched sizes and a missing camera are reported, not crashed on.
  Icp no_intrinsics;
  no_intrinsics.setInputSourcePyramid(plane);
  no_intrinsics.setInputTargetPyramid(plane);
  no_intrinsics.align(aligned);
  EXPECT_FALSE(no_intrinsics.hasConverged());
  EXPECT_NE(no_intrinsics.getResult().failure_reason.find("setTargetIntrinsics"), std::string::npos);
}

TEST_F(CastleScene, GoldenSystemOfAFixedRenderedPair)
{
  // The 6x6 normal equations of the first coarse iteration for a fixed rendered pair, against values stored in
  // test/data/golden/ (rerun with PCL_CAD_TRACKING_REGENERATE_GOLDEN=1 to rewrite them after an intended change).
  // Tolerance: 1e-6 of the largest entry, far above float rounding in the accumulation and far below any change of
  // association, rejection or linearization.
  Icp icp;
  icp.setIterationsPerLevel({1, 0, 0});
  align(perturbation({0.01, -0.005, 0.004}, {0.3, 1.0, -0.2}, 2.0), 0.0, icp);
  ASSERT_TRUE(icp.hasConverged()) << icp.getResult().failure_reason;
  const Eigen::Matrix<double, 6, 6> a = icp.getResult().last_system_matrix;
  const Eigen::Matrix<double, 6, 1> b = icp.getResult().last_system_vector;
  const std::string path = std::string(PCL_CAD_TRACKING_TEST_DATA_DIR) + "/golden/projective_icp_system.txt";
  const char* regenerate = std::getenv("PCL_CAD_TRACKING_REGENERATE_GOLDEN");
  if (regenerate != nullptr && std::string(regenerate) == "1") {
    std::ofstream file(path);
    file.precision(17);
    file << "# ProjectiveIcp golden system: Castle-simu frame 20, level 2, first iteration; 6x6 A then 6 b\n";
    for (int r = 0; r < 6; ++r)
      for (int c = 0; c < 6; ++c)
        file << a(r, c) << (c == 5 ? '\n' : ' ');
    for (int r = 0; r < 6; ++r)
      file << b(r) << (r == 5 ? '\n' : ' ');
    GTEST_SKIP() << "regenerated " << path;
  }
  std::ifstream file(path);
  ASSERT_TRUE(file) << "missing " << path;
  std::string header;
  std::getline(file, header);
  Eigen::Matrix<double, 6, 6> golden_a;
  Eigen::Matrix<double, 6, 1> golden_b;
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 6; ++c)
      file >> golden_a(r, c);
  for (int r = 0; r < 6; ++r)
    file >> golden_b(r);
  ASSERT_TRUE(file) << "truncated " << path;
  EXPECT_LT((a - golden_a).cwiseAbs().maxCoeff(), 1e-6 * golden_a.cwiseAbs().maxCoeff()) << a << "\nvs\n" << golden_a;
  EXPECT_LT((b - golden_b).cwiseAbs().maxCoeff(), 1e-6 * golden_b.cwiseAbs().maxCoeff()) << b << "\nvs\n" << golden_b;
  EXPECT_GT(golden_a.ldlt().vectorD().minCoeff(), 0.0); // positive definite: the castle constrains all six DOF
}
