// The robustness measures of CadModelTracker (docs/ACCURACY.md, "Robust tracking"), each pinned on the case that
// showed its cause: the 34 mm Castle-simu case (association windows, free-space test), random starts around
// Castle-simu frame 0 (the basin), a cube showing two faces (held directions), the raw-normal smoothing, and the
// subspace solve of the point-to-plane estimation.
#include "../examples/before_robustness.h"

#include <pcl/cad_tracking/depth/depth_pyramid.h>
#include <pcl/cad_tracking/evaluation/pose_errors.h>
#include <pcl/cad_tracking/io/visp_castle_simu.h>
#include <pcl/cad_tracking/model/cad_model_io.h>
#include <pcl/cad_tracking/model/mesh_primitives.h>
#include <pcl/cad_tracking/registration/transformation_estimation_point_to_plane_cholesky.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/simulation/depth_sensor_model.h>
#include <pcl/cad_tracking/tracker/cad_model_tracker.h>

#include "tracker_test_support.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

using namespace pcl::cad_tracking;

namespace {

TrackerOptions
defaults()
{
  return test::softwareRendering();
}

/** The tracker as it was before the robustness issue (disableRobustnessMeasures), software renderer. */
TrackerOptions
beforeRobustness()
{
  TrackerOptions options = defaults();
  benchmark::disableRobustnessMeasures(options);
  return options;
}

class CastleSimuFrameZero : public ::testing::Test
{
protected:
  void SetUp() override
  {
    const CastleSimuDataset dataset;
    model_ = loadCadModel(dataset.modelParts());
    intrinsics_ = dataset.depthIntrinsics();
    truth_ = dataset.depthCameraFromModel(0);
    DepthRenderer renderer(DepthRendererBackend::SOFTWARE);
    renderer.setModel(model_);
    renderer.setIntrinsics(intrinsics_);
    raw_ = renderer.render(truth_);
  }

  /** One tracking step from `start` on the clean frame 0. */
  TrackingReport step(const TrackerOptions& options, const Eigen::Isometry3d& start, PoseError& error) const
  {
    CadModelTracker tracker(model_, intrinsics_, options);
    tracker.reset(start);
    const TrackingReport report = tracker.track(raw_);
    error = computePoseError(truth_, tracker.pose());
    return report;
  }

  TriangleMesh model_;
  CameraIntrinsics intrinsics_;
  Eigen::Isometry3d truth_ = Eigen::Isometry3d::Identity();
  DepthFrame raw_;
};

} // namespace

TEST_F(CastleSimuFrameZero, TheThirtyFourMillimetreCaseConvergesAndIsFlaggedWithoutTheWindows)
{
  // The robustness issue's case: the camera displaced by (10, -5, 8) mm and 2 deg about (0.3, 1, 0.2). With the
  // paper's projective association the 20 deg gate removes every pair that constrains camera-x translation; the step
  // slides 30 mm along x and stays there, reported tracked (docs/ACCURACY.md).
  Eigen::Isometry3d delta = Eigen::Isometry3d::Identity();
  delta.linear() = Eigen::AngleAxisd(2.0 * M_PI / 180.0, Eigen::Vector3d(0.3, 1.0, 0.2).normalized()).toRotationMatrix();
  delta.translation() = Eigen::Vector3d(0.010, -0.005, 0.008);
  const Eigen::Isometry3d start = delta * truth_;

  PoseError before;
  const TrackingReport before_report = step(beforeRobustness(), start, before);
  std::printf("before the robustness issue: tracked %d, %.2f mm, %.3f deg: %s\n", before_report.tracked,
              before.translation_m * 1e3, before.rotation_deg, before_report.failure_reason.c_str());
  EXPECT_FALSE(before_report.tracked) << "the tracker's full-resolution system is flagged degenerate";

  // Holding the unconstrained direction instead lets the slide through: the wrong pose reported as tracked, as the
  // issue measured with ProjectiveIcp alone.
  TrackerOptions held = beforeRobustness();
  held.icp.hold_unconstrained_directions = true;
  PoseError slid;
  const TrackingReport slid_report = step(held, start, slid);
  std::printf("before, holding: tracked %d, %.2f mm, held %d\n", slid_report.tracked, slid.translation_m * 1e3,
              slid_report.icp.last_constraints.held_directions);
  EXPECT_TRUE(slid_report.tracked);
  EXPECT_GT(slid.translation_m, 0.02);

  // The free-space test catches it: the slid silhouette leaves raw points behind the model (measured 6.1 % of the
  // raw points on the model, against at most 3.3 % on the tracked frames of the noisy benchmark sequences). It runs
  // on frames without held directions, so it is shown here with the slide solved in full (no conditioning threshold).
  TrackerOptions checked = beforeRobustness();
  checked.icp.min_reciprocal_condition = 0.0;
  checked.max_free_space_violation_ratio = defaults().max_free_space_violation_ratio;
  PoseError flagged;
  const TrackingReport checked_report = step(checked, start, flagged);
  std::printf("free-space test: tracked %d, %.2f mm, violation ratio %.3f: %s\n", checked_report.tracked,
              flagged.translation_m * 1e3, checked_report.free_space_violation_ratio,
              checked_report.failure_reason.c_str());
  checked.max_free_space_violation_ratio = 1.0;
  PoseError unchecked;
  const TrackingReport unchecked_report = step(checked, start, unchecked);
  std::printf("without it: tracked %d, %.2f mm\n", unchecked_report.tracked, unchecked.translation_m * 1e3);
  EXPECT_TRUE(unchecked_report.tracked);
  EXPECT_GT(unchecked.translation_m, 0.02);
  EXPECT_FALSE(checked_report.tracked);
  EXPECT_GT(checked_report.free_space_violation_ratio, defaults().max_free_space_violation_ratio);
  EXPECT_NE(checked_report.failure_reason.find("behind"), std::string::npos) << checked_report.failure_reason;

  // The defaults converge: the coarse levels' windows pair the tower sides with the tower sides.
  PoseError after;
  const TrackingReport report = step(defaults(), start, after);
  std::printf("defaults: tracked %d, %.4f mm, %.5f deg, violation ratio %.4f\n", report.tracked,
              after.translation_m * 1e3, after.rotation_deg, report.free_space_violation_ratio);
  EXPECT_TRUE(report.tracked) << report.failure_reason;
  EXPECT_LT(after.translation_m, 1e-4);
  EXPECT_LT(after.rotation_deg, 0.01);
  EXPECT_LT(report.free_space_violation_ratio, 0.02);
}

TEST_F(CastleSimuFrameZero, RandomStartsOfThirtyMillimetresAndFiveDegreesConvergeOrAreFlagged)
{
  // 20 random displacements (uniform direction, uniform axis) of 30 mm and 5 deg; pcl_cad_benchmark_basin runs 100
  // per magnitude. Measured: defaults 19 of 20 within 2 mm / 0.5 deg, the last one flagged; before the robustness
  // issue 1 of 20.
  std::mt19937_64 random(11);
  std::normal_distribution<double> gaussian(0.0, 1.0);
  int converged = 0, converged_before = 0, wrong_but_tracked = 0;
  for (int t = 0; t < 20; ++t) {
    const Eigen::Vector3d direction(gaussian(random), gaussian(random), gaussian(random));
    const Eigen::Vector3d axis(gaussian(random), gaussian(random), gaussian(random));
    Eigen::Isometry3d delta = Eigen::Isometry3d::Identity();
    delta.linear() = Eigen::AngleAxisd(5.0 * M_PI / 180.0, axis.normalized()).toRotationMatrix();
    delta.translation() = 0.030 * direction.normalized();
    for (const bool robust : {true, false}) {
      PoseError error;
      const TrackingReport report = step(robust ? defaults() : beforeRobustness(), delta * truth_, error);
      const bool close = error.translation_m < 0.002 && error.rotation_deg < 0.5;
      (robust ? converged : converged_before) += close ? 1 : 0;
      if (robust && report.tracked && !close)
        ++wrong_but_tracked;
    }
  }
  std::printf("30 mm / 5 deg: defaults %d of 20, before %d of 20, wrong but tracked %d\n", converged,
              converged_before, wrong_but_tracked);
  EXPECT_GE(converged, 17);
  EXPECT_EQ(wrong_but_tracked, 0);
  EXPECT_LT(converged_before, converged);
}

/** A 20 cm cube seen from 45 deg in azimuth by a VGA camera with the eye at `eye_height_m` (the cube spans 0-0.2 m in
 * height): below 0.2 m it shows two faces, at 0.2 m its top face is edge-on. Kinect v1 noise, seed 3. */
struct TwoFaceCube
{
  explicit TwoFaceCube(double eye_height_m)
      : mesh(makeBoxMesh(Eigen::Vector3d(-0.1, -0.1, 0.0), Eigen::Vector3d(0.1, 0.1, 0.2)))
  {
    intrinsics.width = 640;
    intrinsics.height = 480;
    intrinsics.fx = intrinsics.fy = 525.0;
    intrinsics.cx = 319.5;
    intrinsics.cy = 239.5;
    const Eigen::Vector3d eye(0.55, 0.55, eye_height_m), target(0.0, 0.0, 0.1), up(0.0, 0.0, 1.0);
    const Eigen::Vector3d z = (target - eye).normalized();
    const Eigen::Vector3d y = (-up + up.dot(z) * z).normalized();
    const Eigen::Vector3d x = y.cross(z);
    truth.linear().row(0) = x.transpose();
    truth.linear().row(1) = y.transpose();
    truth.linear().row(2) = z.transpose();
    truth.translation() = -truth.linear() * eye;
    DepthRenderer renderer(DepthRendererBackend::SOFTWARE);
    renderer.setModel(mesh);
    renderer.setIntrinsics(intrinsics);
    raw = DepthSensorSimulator(depthSensorModel(DepthSensorPreset::kinect_v1), intrinsics)
              .simulate(renderer.render(truth), 3);
  }
  TriangleMesh mesh;
  CameraIntrinsics intrinsics;
  Eigen::Isometry3d truth = Eigen::Isometry3d::Identity();
  DepthFrame raw;
};

TEST(HeldDirections, ACubeShowingTwoFacesHoldsItsEdgeDirectionAndCorrectsTheOthers)
{
  // A 20 cm cube seen from 45 deg at its mid-height shows two faces: nothing in view measures translation along their
  // common (vertical) edge. Started 3 mm off along the edge and 3 mm off across it, a step corrects the second and
  // holds the first at full resolution, and says so; before the robustness issue the frame was dropped as degenerate.
  const TwoFaceCube scene(0.1);
  const TriangleMesh& cube = scene.mesh;
  const CameraIntrinsics& intrinsics = scene.intrinsics;
  const Eigen::Isometry3d& truth = scene.truth;
  const DepthFrame& raw = scene.raw;
  // The model moved by 3 mm up its edge (z) and 3 mm along x, in the model frame.
  const Eigen::Isometry3d start = truth * Eigen::Translation3d(0.003, 0.0, 0.003);

  for (const bool hold : {true, false}) {
    TrackerOptions options = defaults();
    options.icp.hold_unconstrained_directions = hold;
    CadModelTracker tracker(cube, intrinsics, options);
    tracker.reset(start);
    const TrackingReport report = tracker.track(raw);
    const ConstrainedPoseError split = splitPoseError(truth, tracker.pose(), report.icp.last_constraints);
    std::printf("hold %d: tracked %d, held %d, constrained %.3f mm, held %.3f mm, %s\n", hold, report.tracked,
                report.icp.last_constraints.held_directions, split.constrained_m * 1e3, split.held_m * 1e3,
                report.failure_reason.c_str());
    if (!hold) {
      EXPECT_FALSE(report.tracked);
      EXPECT_NE(report.failure_reason.find("degenerate"), std::string::npos) << report.failure_reason;
      continue;
    }
    ASSERT_TRUE(report.tracked) << report.failure_reason;
    ASSERT_EQ(report.icp.last_constraints.held_directions, 1);
    // The held direction is the translation along the vertical edge: its translation part is nearly camera-frame
    // "model z", and it has almost no rotation part.
    const Eigen::Matrix<double, 6, 1> held = report.icp.last_constraints.directions.col(0);
    const Eigen::Vector3d edge_in_camera = truth.linear() * Eigen::Vector3d::UnitZ();
    EXPECT_GT(std::abs(held.tail<3>().dot(edge_in_camera)), 0.95);
    EXPECT_LT(split.constrained_m, 0.001) << "the constrained directions are corrected";
    // Along the held direction the full-resolution step moves nothing, and near the solution the coarse levels hold
    // it too (TrackerOptions::icp.near_min_reciprocal_condition): measured 3.0 mm, the start's (0.74 mm when
    // their blurred silhouette rows were allowed to move it). Never a jump.
    EXPECT_LE(split.held_m, 0.003) << "no worse than the start along the held direction";
  }
}

TEST(HeldDirections, NearTheSolutionAWeaklyConstrainedDirectionIsHeldNotPushedByNoise)
{
  // The two-face cube seen with the camera at the height of its top face: the face is edge-on, the edge direction
  // unconstrained at full resolution (eigenvalue ratio 1e-10) and only weakly constrained at the coarse levels, whose
  // blurred silhouettes give it noise to work with. Started 3 mm off along the edge and 3 mm across it (near the
  // solution: no window), the defaults hold it below 3e-4 of the largest eigenvalue at every level and keep
  // the start's 3 mm along it; with the one threshold of 1e-6 everywhere the coarse levels pushed it to 11 mm
  // (measured). TrackerOptions::icp.near_min_reciprocal_condition.
  const TwoFaceCube scene(0.2);
  const TriangleMesh& cube = scene.mesh;
  const CameraIntrinsics& intrinsics = scene.intrinsics;
  const Eigen::Isometry3d& truth = scene.truth;
  const DepthFrame& raw = scene.raw;
  const Eigen::Isometry3d start = truth * Eigen::Translation3d(0.003, 0.0, 0.003);
  double held_error_m[2] = {0.0, 0.0};
  for (const int near : {0, 1}) {
    TrackerOptions options = defaults();
    if (near == 0)
      options.icp.near_min_reciprocal_condition = -1.0; // 1e-6 everywhere
    CadModelTracker tracker(cube, intrinsics, options);
    tracker.reset(start);
    const TrackingReport report = tracker.track(raw);
    ASSERT_TRUE(report.tracked) << report.failure_reason;
    ASSERT_EQ(report.icp.last_constraints.held_directions, 1);
    const ConstrainedPoseError split = splitPoseError(truth, tracker.pose(), report.icp.last_constraints);
    std::printf("near threshold %s: constrained %.3f mm, held %.3f mm\n", near ? "3e-4" : "off", split.constrained_m * 1e3,
                split.held_m * 1e3);
    EXPECT_LT(split.constrained_m, 0.001);
    held_error_m[near] = split.held_m;
  }
  EXPECT_LE(held_error_m[1], 0.0031) << "held at the start's 3 mm";
  EXPECT_GT(held_error_m[0], 0.005) << "without the near threshold the coarse levels push it (measured 11 mm)";
}

TEST(SubspaceSolve, APlaneHoldsItsThreeInPlaneDirectionsAndSolvesTheOthers)
{
  // Pairs on the plane z = 1 m (target normals (0, 0, -1)), source displaced by 4 mm along the normal and 10 mm in
  // the plane: with holding on, the step moves 4 mm along z and nothing in the plane, and names three held directions.
  pcl::PointCloud<pcl::PointNormal> source, target;
  for (int i = -10; i <= 10; ++i)
    for (int j = -10; j <= 10; ++j) {
      pcl::PointNormal d;
      d.x = 0.02f * i;
      d.y = 0.02f * j;
      d.z = 1.0f;
      d.normal_x = 0.0f;
      d.normal_y = 0.0f;
      d.normal_z = -1.0f;
      pcl::PointNormal s = d;
      s.x += 0.010f;
      s.z += 0.004f;
      source.push_back(s);
      target.push_back(d);
    }
  TransformationEstimationPointToPlaneCholesky<pcl::PointNormal, pcl::PointNormal, float> estimation;
  Eigen::Matrix4f step;
  estimation.estimateRigidTransformation(source, target, step);
  EXPECT_TRUE(estimation.lastSystemWasDegenerate()) << "PCL's all-or-nothing default";
  estimation.setHoldUnconstrainedDirections(true);
  estimation.estimateRigidTransformation(source, target, step);
  ASSERT_FALSE(estimation.lastSystemWasDegenerate());
  EXPECT_EQ(estimation.getLastConstraints().held_directions, 3);
  EXPECT_NEAR(step(2, 3), -0.004, 1e-6);
  EXPECT_NEAR(step(0, 3), 0.0, 1e-6);
  EXPECT_NEAR(step(1, 3), 0.0, 1e-6);
  EXPECT_TRUE((step.topLeftCorner<3, 3>().isIdentity(1e-6)));
}

TEST(RawNormalSmoothing, EdgeAwareBoxKeepsADepthStepAndAveragesNoiseOnEachSide)
{
  // A 10 cm step (foreground 0.9 m, background 1.0 m) with +-1 mm alternating noise: the 5 x 5 average stays on its
  // own side of the step and cancels the noise away from it.
  DepthFrame depth(40, 20);
  for (int v = 0; v < 20; ++v)
    for (int u = 0; u < 40; ++u)
      depth.at(u, v) = (u < 20 ? 0.9f : 1.0f) + (((u + v) % 2) == 0 ? 0.001f : -0.001f);
  depth.at(5, 5) = std::numeric_limits<float>::quiet_NaN();
  DepthFrame rows, smoothed;
  smoothDepthEdgeAware(depth, 2, 0.05f, rows, smoothed);
  EXPECT_TRUE(std::isnan(smoothed.at(5, 5))) << "missing stays missing";
  for (int v = 2; v < 18; ++v) {
    EXPECT_NEAR(smoothed.at(19, v), 0.9f, 0.0011f) << "the last foreground column keeps foreground depth";
    EXPECT_NEAR(smoothed.at(20, v), 1.0f, 0.0011f) << "the first background column keeps background depth";
    EXPECT_NEAR(smoothed.at(10, v), 0.9f, 0.0002f) << "noise averaged: 25 samples of +-1 mm";
    EXPECT_NEAR(smoothed.at(30, v), 1.0f, 0.0002f);
  }
}
