// The depth-sensor simulation: each preset's noise against its formula, determinism, the geometry of its artefacts
// (shadow side, range limits, lens), the camera paths, and the TUM-layout output read back by the project's reader.
#include "test_support.h"

#include <pcl/cad_tracking/depth/depth_filters.h>
#include <pcl/cad_tracking/evaluation/pose_errors.h>
#include <pcl/cad_tracking/evaluation/sensor_realism.h>
#include <pcl/cad_tracking/io/depth_sequence.h>
#include <pcl/cad_tracking/model/cad_model_io.h>
#include <pcl/cad_tracking/model/mesh_primitives.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/simulation/benchmark_sequences.h>
#include <pcl/cad_tracking/simulation/depth_sensor_model.h>
#include <pcl/cad_tracking/simulation/simulated_sequence.h>
#include <pcl/cad_tracking/tracker/cad_model_tracker.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>

using namespace pcl::cad_tracking;

namespace {

CameraIntrinsics
vga(double focal_px)
{
  CameraIntrinsics k;
  k.fx = k.fy = focal_px;
  k.cx = 319.5;
  k.cy = 239.5;
  k.width = 640;
  k.height = 480;
  return k;
}

/** A fronto-parallel plane at depth z filling the image, rendered exactly. */
DepthFrame
planeAt(double depth_m, const CameraIntrinsics& intrinsics)
{
  DepthFrame frame(intrinsics.width, intrinsics.height);
  std::fill(frame.depth_m.begin(), frame.depth_m.end(), static_cast<float>(depth_m));
  return frame;
}

/** A plane through (0, 0, z) tilted 30 degrees about the camera's y axis: its true disparity sweeps many quantization
 * steps across the image, as real surfaces do (on a fronto-parallel plane every pixel would sit at the same offset
 * from the disparity grid, and the error statistics would depend on that one offset). */
DepthFrame
tiltedPlaneAt(double depth_m, const CameraIntrinsics& intrinsics, DepthRenderer& renderer)
{
  Eigen::Isometry3d camera_from_plane = Eigen::Isometry3d::Identity();
  camera_from_plane.translation() = Eigen::Vector3d(0.0, 0.0, depth_m);
  camera_from_plane.linear() = Eigen::AngleAxisd(M_PI / 6.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
  renderer.setModel(makePlaneMesh(4.0, 4.0));
  renderer.setIntrinsics(intrinsics);
  return renderer.render(camera_from_plane);
}

struct NoiseCheck
{
  double rms_m = 0.0;          ///< measured RMS of raw - ideal
  double expected_rms_m = 0.0; ///< the model's formula, averaged over the same pixels
  double mean_m = 0.0;         ///< measured bias
  std::size_t count = 0;
};

/** Raw - ideal over the central 80 columns (depth within a few per cent of the centre's) against the model's
 * per-pixel variance: its sigma_z(z, 30 deg) plus the uniform rounding of disparity steps and of the output unit. */
NoiseCheck
checkNoise(const DepthFrame& raw, const DepthFrame& ideal, const DepthSensorModel& model)
{
  NoiseCheck check;
  double sum = 0.0, sum_sq = 0.0, expected_sq = 0.0;
  for (int v = 40; v < 440; ++v)
    for (int u = 280; u < 360; ++u) {
      const double r = raw.at(u, v), i = ideal.at(u, v);
      if (!std::isfinite(r) || !std::isfinite(i))
        continue;
      sum += r - i;
      sum_sq += (r - i) * (r - i);
      const double sigma = model.axialSigmaM(i, M_PI / 6.0);
      const double step = model.quantizationStepM(i);
      const double out_step = model.output_step_m;
      expected_sq += model.disparity_sigma_px > 0.0
                         ? sigma * sigma + step * step / 12.0 + out_step * out_step / 12.0
                         : std::max(sigma * sigma, step * step / 12.0) + out_step * out_step / 12.0;
      ++check.count;
    }
  if (check.count > 0) {
    check.rms_m = std::sqrt(sum_sq / check.count);
    check.expected_rms_m = std::sqrt(expected_sq / check.count);
    check.mean_m = sum / check.count;
  }
  return check;
}

} // namespace

TEST(DepthSensorPresets, NamesRoundTripAndUnknownNamesAreRefused)
{
  for (const DepthSensorPreset preset : allDepthSensorPresets())
    EXPECT_EQ(parseDepthSensorPreset(toString(preset)), preset);
  try {
    parseDepthSensorPreset("kinect");
    FAIL() << "accepted an unknown sensor";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("kinect_v1"), std::string::npos) << error.what();
  }
}

TEST(DepthSensorPresets, KinectAxialNoiseFollowsNguyenOnAPlaneAtEveryDepth)
{
  const DepthSensorModel kinect = depthSensorModel(DepthSensorPreset::kinect_v1);
  const DepthSensorSimulator simulator(kinect, kinect.intrinsics);
  DepthRenderer renderer(DepthRendererBackend::SOFTWARE);
  for (const double z : {0.6, 1.0, 1.5, 2.0, 3.0}) {
    // Nguyen, Izadi & Lovell 2012, the total including quantization.
    EXPECT_NEAR(kinect.axialSigmaM(z), 0.0012 + 0.0019 * (z - 0.4) * (z - 0.4), 1e-12);
    const DepthFrame ideal = tiltedPlaneAt(z, kinect.intrinsics, renderer);
    const NoiseCheck check = checkNoise(simulator.simulate(ideal, 7), ideal, kinect);
    ASSERT_GT(check.count, 25000u) << "z " << z;
    // 30k samples: the RMS estimate scatters by 0.4 %; 5 % leaves room for the disparity grid's residual pattern.
    EXPECT_NEAR(check.rms_m, check.expected_rms_m, 0.05 * check.expected_rms_m) << "z " << z;
    EXPECT_LT(std::abs(check.mean_m), 0.1 * check.expected_rms_m) << "z " << z;
  }
}

TEST(DepthSensorPresets, KinectDepthsLieOnTheEighthPixelDisparityGrid)
{
  const DepthSensorModel kinect = depthSensorModel(DepthSensorPreset::kinect_v1);
  DepthSensorModel no_rounding = kinect;
  no_rounding.output_step_m = 0.0; // see the disparity grid itself, not the 1 mm output unit on top
  const DepthSensorSimulator simulator(no_rounding, kinect.intrinsics);
  const DepthFrame raw = simulator.simulate(planeAt(2.0, kinect.intrinsics), 3);
  const double fb = 580.0 * 0.075;
  int checked = 0;
  for (const float z : raw.depth_m) {
    if (!std::isfinite(z))
      continue;
    const double eighths = fb / z * 8.0;
    ASSERT_NEAR(eighths, std::round(eighths), 1e-3) << z;
    ++checked;
  }
  EXPECT_GT(checked, 250000);
  // At 2 m one disparity step is z^2 / (8 f b) = 11.5 mm: few distinct depths on a plane.
  EXPECT_NEAR(kinect.quantizationStepM(2.0), 4.0 / (8.0 * fb), 1e-12);
}

TEST(DepthSensorPresets, RealSenseAxialNoiseIsQuadraticInDepth)
{
  const DepthSensorModel d435 = depthSensorModel(DepthSensorPreset::realsense_d435);
  DepthSensorModel no_holes = d435;
  no_holes.hole_fraction = 0.0;
  const DepthSensorSimulator simulator(no_holes, d435.intrinsics);
  DepthRenderer renderer(DepthRendererBackend::SOFTWARE);
  for (const double z : {0.5, 1.0, 2.0, 4.0}) {
    EXPECT_NEAR(d435.axialSigmaM(z), z * z * 0.08 / (385.0 * 0.050), 1e-12); // Intel: RMS = z^2 subpixel / (f b)
    const DepthFrame ideal = tiltedPlaneAt(z, d435.intrinsics, renderer);
    const NoiseCheck check = checkNoise(simulator.simulate(ideal, 11), ideal, no_holes);
    ASSERT_GT(check.count, 25000u) << "z " << z;
    EXPECT_NEAR(check.rms_m, check.expected_rms_m, 0.05 * check.expected_rms_m) << "z " << z;
    EXPECT_LT(std::abs(check.mean_m), 0.1 * check.expected_rms_m) << "z " << z;
  }
}

TEST(DepthSensorPresets, Sr300AxialNoiseFollowsItsFormula)
{
  DepthSensorModel sr300 = depthSensorModel(DepthSensorPreset::sr300);
  EXPECT_FALSE(sr300.distortion.isZero()); // castel's lens, which this pixel-by-pixel comparison must leave out
  sr300.distortion = BrownConradyDistortion();
  const DepthSensorSimulator simulator(sr300, sr300.intrinsics);
  DepthRenderer renderer(DepthRendererBackend::SOFTWARE);
  for (const double z : {0.3, 0.5, 0.9}) {
    const DepthFrame ideal = tiltedPlaneAt(z, sr300.intrinsics, renderer);
    const NoiseCheck check = checkNoise(simulator.simulate(ideal, 13), ideal, sr300);
    ASSERT_GT(check.count, 25000u) << "z " << z;
    EXPECT_NEAR(check.rms_m, check.expected_rms_m, 0.05 * check.expected_rms_m) << "z " << z;
  }
}

TEST(DepthSensorPresets, RealSenseHolesCoverTheirFraction)
{
  const DepthSensorModel d435 = depthSensorModel(DepthSensorPreset::realsense_d435);
  const DepthSensorSimulator simulator(d435, d435.intrinsics);
  const DepthFrame raw = simulator.simulate(planeAt(1.0, d435.intrinsics), 5);
  const double lost = 1.0 - static_cast<double>(raw.countValid()) / raw.depth_m.size();
  // Overlapping blobs cover a little less than the fraction of their summed areas.
  EXPECT_GT(lost, 0.6 * d435.hole_fraction);
  EXPECT_LT(lost, 1.2 * d435.hole_fraction);
}

TEST(DepthSensorPresets, SameSeedSameFrameBitForBitOtherSeedOtherFrame)
{
  // A box in front of a wall: every effect (shadows, fattening, lateral noise, flying pixels, holes) acts.
  TriangleMesh scene = makeBoxMesh(Eigen::Vector3d(-0.1, -0.1, 0.7), Eigen::Vector3d(0.1, 0.1, 0.9));
  TriangleMesh wall = makePlaneMesh(2.0, 2.0);
  scene.append(wall, Eigen::Isometry3d(Eigen::Translation3d(0.0, 0.0, 1.5)));
  for (const DepthSensorPreset preset : allDepthSensorPresets()) {
    const DepthSensorModel model = depthSensorModel(preset);
    DepthRenderer renderer(DepthRendererBackend::SOFTWARE);
    renderer.setModel(scene);
    renderer.setIntrinsics(model.intrinsics);
    const DepthFrame ideal = renderer.render(Eigen::Isometry3d::Identity());
    const DepthSensorSimulator simulator(model, model.intrinsics);
    const DepthFrame a = simulator.simulate(ideal, 42), b = simulator.simulate(ideal, 42);
    const DepthFrame c = simulator.simulate(ideal, 43);
    ASSERT_EQ(a.depth_m.size(), b.depth_m.size());
    EXPECT_EQ(0, std::memcmp(a.depth_m.data(), b.depth_m.data(), a.depth_m.size() * sizeof(float))) << toString(preset);
    std::size_t differ = 0;
    for (std::size_t i = 0; i < a.depth_m.size(); ++i)
      differ += (a.depth_m[i] != c.depth_m[i] && !(std::isnan(a.depth_m[i]) && std::isnan(c.depth_m[i]))) ? 1 : 0;
    if (preset == DepthSensorPreset::ideal)
      EXPECT_EQ(differ, 0u);
    else
      EXPECT_GT(differ, a.depth_m.size() / 10) << toString(preset);
  }
}

TEST(DepthSensorPresets, ShadowsFallOnTheSideAwayFromTheProjectorWithTheWidthGeometryGives)
{
  // A vertical bar at 0.8 m in front of a wall at 1.5 m. The projector (Kinect) or second camera (D435) sits at +x,
  // so the wall just left of the bar is hidden from it: an invalid band of f b (1/z_bar - 1/z_wall) pixels there, and
  // none on the right.
  TriangleMesh scene = makeBoxMesh(Eigen::Vector3d(-0.05, -1.0, 0.8), Eigen::Vector3d(0.05, 1.0, 0.85));
  scene.append(makePlaneMesh(3.0, 3.0), Eigen::Isometry3d(Eigen::Translation3d(0.0, 0.0, 1.5)));
  for (const DepthSensorPreset preset : {DepthSensorPreset::kinect_v1, DepthSensorPreset::realsense_d435}) {
    DepthSensorModel model = depthSensorModel(preset);
    model.lateral_sigma_px = 0.0; // measure the shadow's geometry alone
    model.edge_fattening_px = 0;
    model.flying_pixel_probability = 0.0;
    model.hole_fraction = 0.0;
    DepthRenderer renderer(DepthRendererBackend::SOFTWARE);
    renderer.setModel(scene);
    renderer.setIntrinsics(model.intrinsics);
    const DepthFrame ideal = renderer.render(Eigen::Isometry3d::Identity());
    const DepthFrame raw = DepthSensorSimulator(model, model.intrinsics).simulate(ideal, 1);
    const int v = 240;
    int bar_left = -1, bar_right = -1;
    for (int u = 0; u < 640; ++u)
      if (ideal.at(u, v) < 1.0f) {
        if (bar_left < 0)
          bar_left = u;
        bar_right = u;
      }
    ASSERT_GT(bar_left, 0);
    int shadow_left = 0, shadow_right = 0;
    for (int u = bar_left - 1; u >= 0 && !std::isfinite(raw.at(u, v)); --u)
      ++shadow_left;
    for (int u = bar_right + 1; u < 640 && !std::isfinite(raw.at(u, v)); ++u)
      ++shadow_right;
    const double expected_px = model.intrinsics.fx * model.baseline_m * (1.0 / 0.8 - 1.0 / 1.5);
    EXPECT_NEAR(shadow_left, expected_px, 1.5) << toString(preset);
    EXPECT_EQ(shadow_right, 0) << toString(preset);
  }
}

TEST(DepthSensorPresets, NoDataNearerThanTheMinimumRangeNorFartherThanTheMaximum)
{
  const DepthSensorModel kinect = depthSensorModel(DepthSensorPreset::kinect_v1);
  const DepthSensorSimulator simulator(kinect, kinect.intrinsics);
  EXPECT_EQ(simulator.simulate(planeAt(0.35, kinect.intrinsics), 1).countValid(), 0u);
  EXPECT_EQ(simulator.simulate(planeAt(4.5, kinect.intrinsics), 1).countValid(), 0u);
  EXPECT_GT(simulator.simulate(planeAt(0.45, kinect.intrinsics), 1).countValid(), 300000u);
  for (const float z : simulator.simulate(planeAt(0.45, kinect.intrinsics), 1).depth_m)
    if (std::isfinite(z)) {
      ASSERT_GE(z, 0.4f);
    }
}

TEST(DepthSensorPresets, GrazingSurfacesLoseTheirData)
{
  // A plane tilted 75 degrees, 0.8 m ahead: across the image the viewing ray meets it at 45-90 degrees. Kinect loses
  // nothing below 70 degrees, everything beyond 85, and in between a share rising linearly.
  DepthSensorModel kinect = depthSensorModel(DepthSensorPreset::kinect_v1);
  kinect.lateral_sigma_px = 0.0; // the plane's far edge is a silhouette; keep it out of the count
  DepthRenderer renderer(DepthRendererBackend::SOFTWARE);
  renderer.setModel(makePlaneMesh(5.0, 5.0));
  renderer.setIntrinsics(kinect.intrinsics);
  Eigen::Isometry3d camera_from_plane = Eigen::Isometry3d::Identity();
  camera_from_plane.translation() = Eigen::Vector3d(0.0, 0.0, 0.8);
  camera_from_plane.linear() = Eigen::AngleAxisd(75.0 * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Vector3d normal = camera_from_plane.linear().col(2);
  const DepthFrame ideal = renderer.render(camera_from_plane);
  const DepthFrame raw = DepthSensorSimulator(kinect, kinect.intrinsics).simulate(ideal, 2);
  std::size_t had[3] = {0, 0, 0}, lost[3] = {0, 0, 0}; // below 65 deg, 76-79 deg, beyond 86 deg
  for (int v = 5; v < 475; ++v)
    for (int u = 5; u < 635; ++u) {
      const float z = ideal.at(u, v);
      if (!std::isfinite(z) || z < 0.45f || z > 3.8f)
        continue;
      const Eigen::Vector3d ray = kinect.intrinsics.backProject(u, v, 1.0).normalized();
      const double theta_deg = std::acos(std::abs(ray.dot(normal))) * 180.0 / M_PI;
      const int bin = theta_deg < 65.0 ? 0 : (theta_deg > 76.0 && theta_deg < 79.0) ? 1 : theta_deg > 86.0 ? 2 : -1;
      if (bin < 0)
        continue;
      ++had[bin];
      lost[bin] += std::isfinite(raw.at(u, v)) ? 0 : 1;
    }
  ASSERT_GT(had[0], 1000u);
  ASSERT_GT(had[1], 1000u);
  ASSERT_GT(had[2], 1000u);
  EXPECT_LT(static_cast<double>(lost[0]) / had[0], 0.002);
  // 76-79 degrees: 40-60 % of the 70-85 degree ramp.
  EXPECT_NEAR(static_cast<double>(lost[1]) / had[1], 0.5, 0.12);
  EXPECT_GT(static_cast<double>(lost[2]) / had[2], 0.99);
}

TEST(DepthSensorPresets, LensDistortionIsUndoneByTheTrackersUndistorter)
{
  DepthSensorModel model = depthSensorModel(DepthSensorPreset::ideal);
  model.distortion.k1 = -0.12;
  model.distortion.k2 = 0.05;
  model.distortion.p1 = 0.001;
  const CameraIntrinsics pinhole = vga(525.0);
  DepthRenderer renderer(DepthRendererBackend::SOFTWARE);
  renderer.setModel(makeSphereMesh(0.3, 24, 48));
  renderer.setIntrinsics(pinhole);
  const DepthFrame ideal = renderer.render(Eigen::Isometry3d(Eigen::Translation3d(0.1, 0.05, 1.0)));
  const DepthSensorSimulator simulator(model, pinhole);
  EXPECT_EQ(simulator.rawIntrinsics().distortion.k1, -0.12);
  const DepthFrame raw = simulator.simulate(ideal, 1);
  DepthFrame undistorted;
  undistortDepth(raw, simulator.rawIntrinsics(), undistorted);
  // Nearest-pixel resampling both ways: each pixel is off by at most one, so depths agree to a pixel's slope and
  // the silhouette moves by at most a pixel.
  std::size_t both = 0, close = 0, raw_moved = 0;
  for (std::size_t i = 0; i < ideal.depth_m.size(); ++i) {
    if (std::isfinite(ideal.depth_m[i]) && std::isfinite(undistorted.depth_m[i])) {
      ++both;
      close += std::abs(ideal.depth_m[i] - undistorted.depth_m[i]) < 0.005f ? 1 : 0;
    }
    raw_moved += std::isfinite(ideal.depth_m[i]) != std::isfinite(raw.depth_m[i]) ? 1 : 0;
  }
  EXPECT_GT(raw_moved, 1000u); // the distortion did move the sphere in the raw image
  EXPECT_GT(static_cast<double>(close), 0.98 * static_cast<double>(both));
  EXPECT_GT(both, 0.97 * ideal.countValid());
}

TEST(DepthSensorPresets, InvalidParametersAreRefusedWithTheirName)
{
  DepthSensorModel model = depthSensorModel(DepthSensorPreset::kinect_v1);
  model.lateral_sigma_px = -1.0;
  try {
    DepthSensorSimulator(model, model.intrinsics);
    FAIL() << "accepted a negative sigma";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("lateral_sigma_px"), std::string::npos) << error.what();
  }
  CameraIntrinsics absurd = model.intrinsics;
  absurd.fx = -5.0;
  EXPECT_THROW(DepthSensorSimulator(depthSensorModel(DepthSensorPreset::ideal), absurd), std::invalid_argument);
  const DepthSensorSimulator simulator(depthSensorModel(DepthSensorPreset::ideal), vga(500.0));
  EXPECT_THROW(simulator.simulate(DepthFrame(320, 240), 1), std::invalid_argument);
}

TEST(CameraTrajectories, PassThroughTheirKeyframesAndKeepTheMeanSpeed)
{
  std::vector<CameraKeyframe> keys(3);
  keys[0].position_world_m = Eigen::Vector3d(0.0, -1.0, 0.5);
  keys[1].position_world_m = Eigen::Vector3d(0.3, -1.0, 0.5);
  keys[2].position_world_m = Eigen::Vector3d(0.3, -0.7, 0.6);
  for (int k = 0; k < 3; ++k) {
    keys[k].time_s = k;
    keys[k].look_at_world_m = Eigen::Vector3d::Zero();
  }
  const CameraTrajectory path(retimeForMeanSpeed(keys, Eigen::Vector3d::UnitZ(), 0.25), Eigen::Vector3d::UnitZ());
  for (const CameraKeyframe& key : path.keyframes()) {
    const Eigen::Isometry3d world_from_camera = path.cameraFromWorld(key.time_s).inverse();
    EXPECT_LT((world_from_camera.translation() - key.position_world_m).norm(), 1e-9);
    // Optical axis towards the look-at point, image x horizontal (up is z), image y pointing down.
    const Eigen::Vector3d forward = (key.look_at_world_m - key.position_world_m).normalized();
    EXPECT_GT(world_from_camera.linear().col(2).dot(forward), 1.0 - 1e-9);
    EXPECT_NEAR(world_from_camera.linear().col(0).z(), 0.0, 1e-9);
    EXPECT_LT(world_from_camera.linear().col(1).z(), 0.0);
  }
  double length = 0.0;
  const int steps = 3000;
  for (int k = 1; k <= steps; ++k)
    length += (path.cameraFromWorld(path.durationS() * k / steps).inverse().translation() -
               path.cameraFromWorld(path.durationS() * (k - 1) / steps).inverse().translation())
                  .norm();
  EXPECT_NEAR(length / path.durationS(), 0.25, 0.0025);
  EXPECT_THROW(CameraTrajectory({keys[0]}, Eigen::Vector3d::UnitZ()), std::invalid_argument);
}

TEST(CameraTrajectories, OrbitsKeepTheirRadiusAndApproachesReachTheirNearDistance)
{
  const Eigen::Vector3d centre(0.1, 0.2, 0.0), up = Eigen::Vector3d::UnitZ();
  const CameraTrajectory orbit = makeOrbitTrajectory(centre, up, 0.6, 0.3, 0.0, 180.0, 0.3);
  for (int k = 0; k <= 20; ++k) {
    const Eigen::Vector3d p = orbit.cameraFromWorld(orbit.durationS() * k / 20).inverse().translation() - centre;
    EXPECT_NEAR(p.z(), 0.3, 1e-9);
    EXPECT_NEAR(std::hypot(p.x(), p.y()), 0.6, 0.003); // the spline between 15-degree keyframes bulges by < 3 mm
  }
  EXPECT_NEAR(orbit.durationS(), M_PI * 0.6 / 0.3, 0.02);
  const CameraTrajectory sweep =
      makeApproachRetreatTrajectory(centre, Eigen::Vector3d(0.0, -1.0, 0.5), up, 1.0, 0.3, 2, 0.25);
  double nearest = 10.0, farthest = 0.0;
  for (int k = 0; k <= 400; ++k) {
    const double d = (sweep.cameraFromWorld(sweep.durationS() * k / 400).inverse().translation() - centre).norm();
    nearest = std::min(nearest, d);
    farthest = std::max(farthest, d);
  }
  EXPECT_NEAR(nearest, 0.3, 1e-3);
  EXPECT_NEAR(farthest, 1.0, 1e-3);
  EXPECT_THROW(makeApproachRetreatTrajectory(centre, Eigen::Vector3d::UnitY(), up, 0.3, 0.5, 1, 0.2),
               std::invalid_argument);
}

TEST(MeshPrimitives, NewShapesHaveTheirDimensions)
{
  Eigen::Vector3f lo, hi;
  makePyramidMesh(0.08, 0.11).bounds(lo, hi);
  EXPECT_NEAR(hi.z(), 0.11f, 1e-6f);
  EXPECT_NEAR(hi.x(), 0.08f, 1e-6f);
  makeHemisphereMesh(0.1, 8, 16).bounds(lo, hi);
  EXPECT_NEAR(lo.z(), 0.0f, 1e-6f);
  EXPECT_NEAR(hi.z(), 0.1f, 1e-6f);
  makeTorusMesh(0.18, 0.02, 24, 8).bounds(lo, hi);
  EXPECT_NEAR(hi.x(), 0.20f, 1e-6f);
  EXPECT_NEAR(hi.z(), 0.02f, 1e-3f);
  makeCylinderMesh(0.03, 0.2, 12).bounds(lo, hi);
  EXPECT_NEAR(hi.z(), 0.2f, 1e-6f);
  EXPECT_EQ(makeExtrudedProfileMesh({{0.0, 0.0}, {0.1, 0.0}, {0.2, 0.05}}, 0.5).numTriangles(), 4u);
  EXPECT_THROW(makePyramidMesh(0.0, 1.0), std::invalid_argument);
  // A hemisphere seen from straight above: its pole 1 m - r away.
  DepthRenderer renderer(DepthRendererBackend::SOFTWARE);
  renderer.setModel(makeHemisphereMesh(0.1, 24, 48));
  renderer.setIntrinsics(vga(525.0));
  Eigen::Isometry3d camera_from_model = Eigen::Isometry3d::Identity();
  camera_from_model.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  camera_from_model.translation() = Eigen::Vector3d(0.0, 0.0, 1.0);
  const DepthFrame depth = renderer.render(camera_from_model);
  EXPECT_NEAR(depth.at(320, 240), 0.9f, 2e-4f);
}

class SimulatedSequenceTest : public pcl::cad_tracking::test::ScratchDirectoryTest
{
};

TEST_F(SimulatedSequenceTest, TumOutputReadsBackWithTheExactGroundTruthModelAndIntrinsics)
{
  SimulatedSequenceSpec spec = makeBenchmarkSequence("cube", DepthSensorPreset::kinect_v1, 0.05);
  spec.sensor.distortion.k1 = -0.05; // the written calibration must carry it
  ASSERT_GE(spec.num_frames, 5);
  const SimulatedSequenceSummary summary = writeSimulatedSequence(spec, path("cube"));
  EXPECT_EQ(summary.frames, spec.num_frames);
  EXPECT_GT(summary.mean_model_coverage, 0.005);

  const std::unique_ptr<DepthSequence> sequence = openDepthSequence(path("cube"));
  ASSERT_EQ(sequence->size(), spec.num_frames);
  EXPECT_TRUE(sequence->hasGroundTruth());
  const CameraIntrinsics k = sequence->intrinsics();
  EXPECT_EQ(k.fx, spec.intrinsics.fx);
  EXPECT_EQ(k.width, 640);
  EXPECT_NEAR(k.distortion.k1, -0.05, 1e-12);
  ASSERT_EQ(sequence->modelParts().size(), 1u);
  const TriangleMesh model = loadCadModel(sequence->modelParts());
  // The loader renumbers vertices in order of first use; the triangles' corners are what must survive, exactly.
  ASSERT_EQ(model.numTriangles(), spec.scene.model.numTriangles());
  for (std::size_t t = 0; t < model.numTriangles(); ++t)
    for (int corner = 0; corner < 3; ++corner)
      EXPECT_EQ(model.vertices_model_m[static_cast<std::size_t>(model.triangles[t][corner])],
                spec.scene.model.vertices_model_m[static_cast<std::size_t>(spec.scene.model.triangles[t][corner])]);

  const DepthSensorSimulator simulator(spec.sensor, spec.intrinsics);
  for (int i = 0; i < sequence->size(); ++i) {
    const SequenceFrame frame = sequence->frame(i);
    const Eigen::Isometry3d truth = spec.trajectory.cameraFromWorld(i / spec.frame_rate_hz);
    ASSERT_TRUE(frame.ground_truth_camera_from_model);
    const PoseError error = computePoseError(truth, *frame.ground_truth_camera_from_model);
    EXPECT_LT(error.translation_m, 1e-8) << i;
    EXPECT_LT(error.rotation_deg, 1e-5) << i;
    EXPECT_NEAR(frame.timestamp_s, i / 30.0, 1e-6);
    EXPECT_GT(frame.depth.countValid(), 10000u) << i;
  }
  EXPECT_TRUE(sequence->initialCameraFromModel());
  EXPECT_LT(computePoseError(spec.trajectory.cameraFromWorld(0.0), *sequence->initialCameraFromModel()).translation_m,
            1e-8);
}

TEST_F(SimulatedSequenceTest, WrittenDepthIsTheSimulatorsUpToThePngUnit)
{
  SimulatedSequenceSpec spec = makeBenchmarkSequence("seq3.1", DepthSensorPreset::realsense_d435, 0.03);
  spec.num_frames = 2;
  writeSimulatedSequence(spec, path("wall"));
  const std::unique_ptr<DepthSequence> sequence = openDepthSequence(path("wall"));
  DepthRenderer renderer(DepthRendererBackend::SOFTWARE);
  renderer.setModel(spec.scene.staticGeometry());
  renderer.setIntrinsics(spec.intrinsics);
  const DepthSensorSimulator simulator(spec.sensor, spec.intrinsics);
  // Frame 1 again from the ideal render and the seed the writer derives; equal within TUM's 0.2 mm PNG unit.
  const DepthFrame ideal = renderer.render(spec.trajectory.cameraFromWorld(1.0 / 30.0));
  const SequenceFrame frame = sequence->frame(1);
  std::size_t finite = 0, equal = 0;
  for (std::size_t i = 0; i < ideal.depth_m.size(); ++i)
    if (std::isfinite(frame.depth.depth_m[i])) {
      ++finite;
      equal += std::abs(frame.depth.depth_m[i] - ideal.depth_m[i]) < 0.05f ? 1 : 0;
    }
  EXPECT_GT(finite, 50000u);
  EXPECT_GT(static_cast<double>(equal), 0.97 * static_cast<double>(finite));
}

TEST(BenchmarkSequences, EveryNameBuildsForEveryBenchmarkSensorAndUnknownNamesAreRefused)
{
  int frames = 0;
  for (const std::string& name : benchmarkSequenceNames())
    for (const DepthSensorPreset preset : benchmarkSensorPresets()) {
      const SimulatedSequenceSpec spec = makeBenchmarkSequence(name, preset);
      EXPECT_FALSE(spec.scene.model.empty()) << name;
      EXPECT_GT(spec.num_frames, 30) << name;
      EXPECT_EQ(spec.name, name + "_" + toString(preset));
      frames += spec.num_frames;
    }
  EXPECT_LT(frames, 2200); // small enough for CI
  EXPECT_THROW(makeBenchmarkSequence("seq9.9", DepthSensorPreset::kinect_v1), std::invalid_argument);
  const std::vector<SimulatedSequenceSpec> chosen = makeBenchmarkSequences("cube,seq3.1", "ideal,sr300");
  ASSERT_EQ(chosen.size(), 4u);
  EXPECT_EQ(chosen[1].name, "cube_sr300");
  EXPECT_EQ(chosen[2].name, "seq3.1_ideal");
  EXPECT_EQ(makeBenchmarkSequences("all", "benchmark").size(), 18u);
  EXPECT_THROW(makeBenchmarkSequences("seq1.1,seq1.4", "benchmark"), std::invalid_argument);
  EXPECT_THROW(makeBenchmarkSequences("seq1.1", "kinect"), std::invalid_argument);
  EXPECT_THROW(makeBenchmarkSequences("", "benchmark"), std::invalid_argument);
}

/** The point of triangle (a, b, c) nearest to p (Ericson, Real-Time Collision Detection, 5.1.5). */
Eigen::Vector3d
closestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                       const Eigen::Vector3d& c)
{
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0)
    return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3)
    return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0)
    return a + d1 / (d1 - d3) * ab;
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6)
    return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0)
    return a + d2 / (d2 - d6) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0)
    return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  const double denominator = 1.0 / (va + vb + vc);
  return a + ab * (vb * denominator) + ac * (vc * denominator);
}

/** The smallest distance from a vertex of one placed object to a triangle of the other, both ways: the gap between
 * the two surfaces where a corner or a dense mesh comes nearest (edge against edge is not considered), metres. */
double
surfaceGapM(const SceneObject& first, const SceneObject& second)
{
  double gap_m = std::numeric_limits<double>::infinity();
  for (int pass = 0; pass < 2; ++pass) {
    const SceneObject& points = pass == 0 ? first : second;
    const SceneObject& surface = pass == 0 ? second : first;
    for (const Eigen::Vector3f& v : points.mesh_object_m.vertices_model_m) {
      const Eigen::Vector3d p = points.world_from_object * v.cast<double>();
      for (const Eigen::Vector3i& t : surface.mesh_object_m.triangles) {
        auto corner = [&](int i) {
          return Eigen::Vector3d(surface.world_from_object *
                                 surface.mesh_object_m.vertices_model_m[static_cast<std::size_t>(t[i])].cast<double>());
        };
        gap_m = std::min(gap_m, (p - closestPointOnTriangle(p, corner(0), corner(1), corner(2))).norm());
      }
    }
  }
  return gap_m;
}

SimulatedSequenceSpec
twoObjectSpec()
{
  SimulatedSequenceSpec spec;
  spec.name = "two_objects";
  SceneObject crate;
  crate.name = "crate";
  crate.mesh_object_m = makeBoxMesh(Eigen::Vector3d(-0.1, -0.08, 0.0), Eigen::Vector3d(0.1, 0.08, 0.15));
  crate.world_from_object.translation() = Eigen::Vector3d(0.02, 0.12, 0.0);
  crate.world_from_object.linear() = Eigen::AngleAxisd(0.35, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  crate.symmetric = true;
  SceneObject ball;
  ball.name = "ball_2.small-one";
  ball.mesh_object_m = makeSphereMesh(0.05, 12, 24);
  ball.world_from_object.translation() = Eigen::Vector3d(0.06, -0.02, 0.05);
  ball.world_from_object.linear() =
      Eigen::AngleAxisd(-1.1, Eigen::Vector3d(1.0, 2.0, 3.0).normalized()).toRotationMatrix();
  spec.scene.name = "two_objects";
  spec.scene.objects = {crate, ball};
  spec.scene.model = objectsInWorld(spec.scene.objects);
  CameraKeyframe first, second;
  first.position_world_m = Eigen::Vector3d(0.1, -0.6, 0.3);
  first.look_at_world_m = Eigen::Vector3d(0.03, 0.05, 0.06);
  second = first;
  second.time_s = 1.0;
  second.position_world_m = Eigen::Vector3d(-0.1, -0.6, 0.35);
  spec.trajectory = CameraTrajectory({first, second}, Eigen::Vector3d::UnitZ());
  spec.sensor = depthSensorModel(DepthSensorPreset::ideal);
  spec.intrinsics = vga(525.0);
  spec.num_frames = 2;
  return spec;
}

TEST_F(SimulatedSequenceTest, SceneObjectsAreWrittenWithTheirNamesPlacementsMeshesAndDepth)
{
  const SimulatedSequenceSpec spec = twoObjectSpec();
  const SimulatedSequenceSummary summary = writeSimulatedSequence(spec, path("scene"));
  const std::vector<SceneObject>& objects = spec.scene.objects;

  // objects.txt: the two comment lines, then one line per object with its name, file, 16 numbers and symmetry.
  std::ifstream list(path("scene/objects.txt"));
  std::vector<std::string> lines;
  for (std::string line; std::getline(list, line);)
    lines.push_back(line);
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_EQ(lines[0].rfind("# pcl_cad_tracking scene objects: NAME MODEL_FILE then world_from_object as 16 numbers", 0),
            0u);
  EXPECT_EQ(lines[1], "# the world is groundtruth.txt's frame; MODEL_FILE is relative to this folder");
  for (std::size_t k = 0; k < objects.size(); ++k) {
    std::istringstream fields(lines[k + 2]);
    std::string name, model_file;
    fields >> name >> model_file;
    EXPECT_EQ(name, objects[k].name);
    EXPECT_EQ(model_file, "objects/" + objects[k].name + ".ply");
    Eigen::Matrix4d world_from_object;
    for (int row = 0; row < 4; ++row)
      for (int col = 0; col < 4; ++col)
        ASSERT_TRUE(fields >> world_from_object(row, col)) << lines[k + 2];
    EXPECT_LT((world_from_object - objects[k].world_from_object.matrix()).cwiseAbs().maxCoeff(), 1e-12) << name;
    std::string word;
    fields >> word;
    EXPECT_EQ(word, objects[k].symmetric ? "symmetric" : "") << name;
    EXPECT_FALSE(fields >> word) << "nothing after the symmetry: " << lines[k + 2];

    const TriangleMesh written = loadCadModel(path("scene/" + model_file));
    EXPECT_EQ(written.numTriangles(), objects[k].mesh_object_m.numTriangles()) << name;
  }
  std::ifstream about(path("scene/sequence.txt"));
  const std::string about_text((std::istreambuf_iterator<char>(about)), std::istreambuf_iterator<char>());
  EXPECT_NE(about_text.find("objects 2 (objects.txt): crate (12 triangles, symmetric) ball_2.small-one ("),
            std::string::npos)
      << about_text;

  // Frame 0 of the ideal sensor: each object rendered alone at camera_from_world * world_from_object is the written
  // depth wherever it is the nearer of the two, within the PNG's 0.2 mm unit (rounded: 0.1 mm).
  const std::unique_ptr<DepthSequence> sequence = openDepthSequence(path("scene"));
  const DepthFrame written = sequence->frame(0).depth;
  DepthRenderer renderer(DepthRendererBackend::SOFTWARE);
  renderer.setIntrinsics(spec.intrinsics);
  std::vector<DepthFrame> alone;
  for (const SceneObject& object : objects) {
    renderer.setModel(object.mesh_object_m);
    alone.push_back(renderer.render(spec.trajectory.cameraFromWorld(0.0) * object.world_from_object));
  }
  std::size_t hidden_ball_pixels = 0;
  for (std::size_t k = 0; k < objects.size(); ++k) {
    const DepthFrame& other = alone[1 - k];
    std::size_t visible = 0, agreeing = 0, unwritten = 0;
    for (std::size_t i = 0; i < written.depth_m.size(); ++i) {
      const float depth_m = alone[k].depth_m[i];
      if (!std::isfinite(depth_m))
        continue;
      if (other.depth_m[i] < depth_m) {
        hidden_ball_pixels += k == 1 ? 1 : 0;
        continue;
      }
      ++visible;
      if (!std::isfinite(written.depth_m[i]))
        ++unwritten;
      else
        agreeing += std::abs(written.depth_m[i] - depth_m) <= 0.00012f ? 1 : 0;
    }
    EXPECT_GT(visible, 3000u) << objects[k].name;
    EXPECT_EQ(agreeing + unwritten, visible) << objects[k].name;
    EXPECT_LE(unwritten, visible / 500) << objects[k].name;
  }
  EXPECT_EQ(hidden_ball_pixels, 0u) << "the ball is in front of the crate";

  // The visibility figures: the crate partly hidden by the ball in front of it, the ball never.
  ASSERT_EQ(summary.object_visible_fraction.size(), 2u);
  for (const std::vector<double>& fractions : summary.object_visible_fraction)
    ASSERT_EQ(fractions.size(), 2u);
  EXPECT_LT(summary.object_visible_fraction[0][0], 0.95);
  EXPECT_GT(summary.object_visible_fraction[0][0], 0.5);
  EXPECT_GT(summary.object_visible_fraction[1][0], 0.995);

  // A scene without objects written into the same folder leaves no stale list behind.
  SimulatedSequenceSpec single = spec;
  single.scene.objects.clear();
  writeSimulatedSequence(single, path("scene"));
  EXPECT_FALSE(std::filesystem::exists(path("scene/objects.txt")));
}

TEST_F(SimulatedSequenceTest, MalformedSceneObjectsAreRefusedNamingTheObject)
{
  auto refusal = [this](const SimulatedSequenceSpec& spec) {
    try {
      writeSimulatedSequence(spec, path("refused"));
    } catch (const std::invalid_argument& error) {
      return std::string(error.what());
    }
    return std::string("accepted");
  };
  SimulatedSequenceSpec spec = twoObjectSpec();
  spec.scene.objects[1].name = "ball 2";
  spec.scene.model = objectsInWorld(spec.scene.objects);
  EXPECT_NE(refusal(spec).find("object 1 'ball 2': a name must be"), std::string::npos) << refusal(spec);
  spec.scene.objects[1].name = "crate";
  EXPECT_NE(refusal(spec).find("object 1 'crate': the name is already object 0's"), std::string::npos);
  spec = twoObjectSpec();
  spec.scene.objects[0].world_from_object.linear() *= 1.01;
  spec.scene.model = objectsInWorld(spec.scene.objects);
  EXPECT_NE(refusal(spec).find("'crate': world_from_object is not a finite rigid transform"), std::string::npos);
  spec = twoObjectSpec();
  spec.scene.model.append(makeBoxMesh(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones()));
  EXPECT_NE(refusal(spec).find("the model is not the union of the scene's objects"), std::string::npos);
  spec = twoObjectSpec();
  spec.scene.real_object = spec.scene.model;
  EXPECT_NE(refusal(spec).find("cannot also have a real_object"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(path("refused/depth"))) << "refused before anything is written";
}

TEST(BenchmarkScenes, Objects3StandsThreeTouchingObjectsOnTheTable)
{
  const std::vector<std::string> scenes = benchmarkSceneNames();
  ASSERT_EQ(scenes, std::vector<std::string>{"objects3"});
  const std::vector<std::string> sequences = benchmarkSequenceNames();
  EXPECT_EQ(std::find(sequences.begin(), sequences.end(), "objects3"), sequences.end()) << "'all' stays as it was";

  const SimulatedSequenceSpec spec = makeBenchmarkSequence("objects3", DepthSensorPreset::kinect_v1, 0.1);
  EXPECT_EQ(spec.name, "objects3_kinect_v1");
  const std::vector<SceneObject>& objects = spec.scene.objects;
  ASSERT_EQ(objects.size(), 3u);
  EXPECT_EQ(objects[0].name, "bunny");
  EXPECT_EQ(objects[1].name, "castle");
  EXPECT_EQ(objects[2].name, "cube");
  EXPECT_FALSE(objects[0].symmetric);
  EXPECT_FALSE(objects[1].symmetric);
  EXPECT_TRUE(objects[2].symmetric);
  const TriangleMesh union_world_m = objectsInWorld(objects);
  EXPECT_EQ(spec.scene.model.triangles, union_world_m.triangles);
  EXPECT_EQ(spec.scene.model.vertices_model_m, union_world_m.vertices_model_m);
  EXPECT_FALSE(spec.scene.occluders.empty());

  // The table is the unmodelled plane; every object's lowest point lies on it.
  Eigen::Vector3f table_min, table_max;
  ASSERT_TRUE(spec.scene.unmodelled.bounds(table_min, table_max));
  ASSERT_NEAR(table_min.z(), table_max.z(), 1e-9);
  for (const SceneObject& object : objects) {
    double lowest_m = std::numeric_limits<double>::infinity();
    for (const Eigen::Vector3f& v : object.mesh_object_m.vertices_model_m)
      lowest_m = std::min(lowest_m, (object.world_from_object * v.cast<double>()).z());
    EXPECT_NEAR(lowest_m, table_min.z(), 0.002) << object.name;
  }
  // Sizes: the cube 8 cm, the bunny 15 cm tall.
  Eigen::Vector3f lo, hi;
  objects[2].mesh_object_m.bounds(lo, hi);
  EXPECT_NEAR(hi.x() - lo.x(), 0.08f, 1e-6f);
  // The cube stands against the castle, the bunny nearly touches it; none pierces another.
  const double cube_castle_m = surfaceGapM(objects[2], objects[1]);
  const double bunny_castle_m = surfaceGapM(objects[0], objects[1]);
  const double bunny_cube_m = surfaceGapM(objects[0], objects[2]);
  EXPECT_LE(cube_castle_m, 0.005);
  EXPECT_GE(cube_castle_m, 0.001);
  EXPECT_LE(bunny_castle_m, 0.005);
  EXPECT_GE(bunny_castle_m, 0.001);
  EXPECT_GE(bunny_cube_m, 0.001);
  std::printf("gaps: cube-castle %.4f m, bunny-castle %.4f m, bunny-cube %.4f m\n", cube_castle_m, bunny_castle_m,
              bunny_cube_m);

  const std::vector<SimulatedSequenceSpec> both = makeBenchmarkSequences("objects3", "benchmark", 0.1);
  ASSERT_EQ(both.size(), 2u);
  EXPECT_EQ(both[1].name, "objects3_realsense_d435");
  EXPECT_EQ(both[1].num_frames, spec.num_frames) << "one camera path for both sensors";
}

TEST_F(SimulatedSequenceTest, Objects3KeepsEveryObjectInViewAndHidesTheCubeBehindTheTowerAtTheStart)
{
  // The visibility comes from the ideal render, so the ideal sensor gives the figures the noisy ones have.
  const SimulatedSequenceSpec spec = makeBenchmarkSequence("objects3", DepthSensorPreset::ideal, 0.2);
  const SimulatedSequenceSummary summary = writeSimulatedSequence(spec, path("objects3"));
  ASSERT_EQ(summary.object_visible_fraction.size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    const std::vector<double>& visible = summary.object_visible_fraction[k];
    ASSERT_EQ(visible.size(), static_cast<std::size_t>(spec.num_frames));
    const auto mostly_visible = std::count_if(visible.begin(), visible.end(), [](double f) { return f >= 0.3; });
    EXPECT_GE(static_cast<double>(mostly_visible), 0.8 * spec.num_frames) << spec.scene.objects[k].name;
  }
  const double cube_at_start = summary.object_visible_fraction[2].front();
  EXPECT_GT(cube_at_start, 0.1);
  EXPECT_LT(cube_at_start, 0.5) << "the cube starts partly behind the tower";
  EXPECT_LT(*std::min_element(summary.object_visible_fraction[1].begin(), summary.object_visible_fraction[1].end()),
            0.9)
      << "the bunny or the box passes in front of the castle";
  EXPECT_TRUE(std::filesystem::exists(path("objects3/objects/castle.ply")));
}

TEST(SensorRealismStatisticsTest, GroupsPixelsByDepthAndSilhouetteDistanceWithHandComputedValues)
{
  // A 20 x 20 model square at 0.5 m in a 40 x 40 image; the raw frame reads 1.5 mm farther everywhere except a NaN
  // ring at the square's outermost pixels and one coarse outlier inside.
  DepthFrame rendered(40, 40), raw(40, 40);
  for (int v = 10; v < 30; ++v)
    for (int u = 10; u < 30; ++u) {
      rendered.at(u, v) = 0.5f;
      const bool outer = u == 10 || v == 10 || u == 29 || v == 29;
      raw.at(u, v) = outer ? std::numeric_limits<float>::quiet_NaN() : 0.5015f;
    }
  raw.at(20, 20) = 0.6f;
  SensorRealismStatistics stats({0.4, 0.45, 0.55}, 3);
  stats.accumulate(rendered, raw);
  const auto overall = stats.overall();
  EXPECT_EQ(overall.pixels, 400u);
  EXPECT_EQ(overall.invalid, 76u); // the 20 x 20 square's outer ring
  EXPECT_EQ(overall.coarse, 1u);
  EXPECT_NEAR(overall.median_m, 0.0015, 1e-6);
  EXPECT_NEAR(overall.robust_sigma_m, 0.0, 1e-6);
  const auto depth = stats.byDepth();
  ASSERT_EQ(depth.size(), 2u);
  EXPECT_EQ(depth[0].pixels, 0u);
  EXPECT_EQ(depth[1].pixels, 400u);
  const auto rings = stats.bySilhouetteDistance();
  ASSERT_EQ(rings.size(), 4u); // distances 1, 2, 3 and deeper
  EXPECT_EQ(rings[0].pixels, 76u);
  EXPECT_NEAR(rings[0].invalid_ratio, 1.0, 1e-12);
  EXPECT_EQ(rings[1].pixels, 68u); // the 18 x 18 ring
  EXPECT_EQ(rings[2].pixels, 60u);
  EXPECT_EQ(rings[3].pixels, 196u); // the inner 14 x 14
  EXPECT_NEAR(rings[1].invalid_ratio, 0.0, 1e-12);
  const std::vector<double> histogram = stats.residualHistogram(100);
  EXPECT_NEAR(histogram[51], 1.0, 1e-12); // every non-coarse residual is +1.5 mm: the bin [1, 2) mm
  EXPECT_THROW(SensorRealismStatistics({0.5, 0.4}), std::invalid_argument);
  EXPECT_THROW(stats.accumulate(rendered, DepthFrame(10, 10)), std::invalid_argument);
}

TEST(SensorRealismOnCastel, Sr300ModelMatchesTheRealFramesItWasNotFittedOn)
{
  // ViSP's castel frames (real SR300 data nobody here wrote). The sr300 preset's noise, edge band and holes were chosen
  // on the even frames; on the odd ones the interior spread, the silhouette's first rings and the overall invalid
  // ratio must agree within docs/SIMULATION.md's tolerances (sigma 25 %, invalid ratio 5 points).
  const std::unique_ptr<DepthSequence> castel = openDepthSequence("castel");
  const TriangleMesh model = loadCadModel(castel->modelParts());
  DepthSensorModel sr300 = depthSensorModel(DepthSensorPreset::sr300);
  sr300.distortion = castel->intrinsics().distortion;
  const SensorRealismComparison comparison = compareSimulationWithSequence(
      *castel, model, tableUnderModel(model, modelAxisNearestImageUp(*castel->initialCameraFromModel()), 0.5), sr300,
      {0.25, 0.30, 0.35});
  EXPECT_EQ(comparison.tracked_frames, 30);
  const auto real = comparison.real[1].bySilhouetteDistance(), sim = comparison.simulated[1].bySilhouetteDistance();
  for (const std::size_t ring : {std::size_t{0}, std::size_t{1}, std::size_t{2}, real.size() - 1}) {
    EXPECT_NEAR(sim[ring].robust_sigma_m, real[ring].robust_sigma_m, 0.25 * real[ring].robust_sigma_m) << ring;
    EXPECT_NEAR(sim[ring].invalid_ratio, real[ring].invalid_ratio, 0.05) << ring;
  }
  const auto real_all = comparison.real[1].overall(), sim_all = comparison.simulated[1].overall();
  EXPECT_NEAR(sim_all.robust_sigma_m, real_all.robust_sigma_m, 0.25 * real_all.robust_sigma_m);
  EXPECT_NEAR(sim_all.invalid_ratio, real_all.invalid_ratio, 0.05);
  // Not a tautology: the ideal sensor is far from the real one.
  const SensorRealismComparison ideal = compareSimulationWithSequence(
      *castel, model, TriangleMesh(), depthSensorModel(DepthSensorPreset::ideal), {0.25, 0.30, 0.35});
  EXPECT_LT(ideal.simulated[1].overall().robust_sigma_m, 0.25 * real_all.robust_sigma_m);
}

TEST_F(SimulatedSequenceTest, AnIdealSensorSequenceIsTrackedExactly)
{
  // The whole chain (scene, path, writer, TUM reader, tracker) agrees with itself: Target 1 seen by the ideal sensor
  // is tracked to a few micrometres, so the errors on the noisy presets are the sensor's, not the pipeline's.
  SimulatedSequenceSpec spec = makeBenchmarkSequence("seq1.1", DepthSensorPreset::ideal);
  spec.num_frames = 25;
  writeSimulatedSequence(spec, path("ideal"));
  const std::unique_ptr<DepthSequence> sequence = openDepthSequence(path("ideal"));
  const TriangleMesh model = loadCadModel(sequence->modelParts());
  TrackerOptions options;
  options.renderer_backend = DepthRendererBackend::SOFTWARE;
  CadModelTracker tracker(model, sequence->intrinsics(), options);
  tracker.reset(*sequence->initialCameraFromModel());
  double worst_mm = 0.0;
  for (int i = 0; i < sequence->size(); ++i) {
    const SequenceFrame frame = sequence->frame(i);
    const TrackingReport report = tracker.track(frame.depth);
    EXPECT_TRUE(report.tracked) << i << ": " << report.failure_reason;
    worst_mm =
        std::max(worst_mm, computePoseError(*frame.ground_truth_camera_from_model, tracker.pose()).translation_m * 1e3);
  }
  // TUM's 0.2 mm depth unit is the only error the chain adds; measured 0.0074 mm at worst over 132 frames.
  EXPECT_LT(worst_mm, 0.05);
}

TEST_F(SimulatedSequenceTest, OnKinectNoiseSmoothedRawNormalsTrackWithoutTheFilterAndNoWrongPoseIsReportedTracked)
{
  // Target 1's Sequence 1.1 through the Kinect model, first 30 frames: the first paper's setting. The raw normals
  // serve only the 20 deg gate; differentiated as they are, Kinect noise puts 79 % of them beyond 20 deg of the true
  // surface at full resolution and every frame is flagged (pcl_cad_benchmark_raw_normals, docs/ACCURACY.md). Taken
  // from level 1's edge-aware 3 x 3 box average (the default raw_normal_smoothing_px = 2), 98.6 % are within 20 deg
  // and every frame tracks, without the bilateral filter and its cost. Measured: 0.13-0.19 mm mean over the first 80
  // frames.
  SimulatedSequenceSpec spec = makeBenchmarkSequence("seq1.1", DepthSensorPreset::kinect_v1);
  spec.num_frames = 30;
  writeSimulatedSequence(spec, path("kinect"));
  const std::unique_ptr<DepthSequence> sequence = openDepthSequence(path("kinect"));
  const TriangleMesh model = loadCadModel(sequence->modelParts());
  struct Case
  {
    const char* name;
    int smoothing_px;
    bool bilateral;
  };
  for (const Case& run : {Case{"unsmoothed raw normals", 0, false},
                          Case{"defaults", TrackerOptions().raw_normal_smoothing_px, false},
                          Case{"unsmoothed, bilateral filter", 0, true}}) {
    TrackerOptions options;
    options.renderer_backend = DepthRendererBackend::SOFTWARE;
    options.raw_normal_smoothing_px = run.smoothing_px;
    options.raw_filter.bilateral = run.bilateral;
    CadModelTracker tracker(model, sequence->intrinsics(), options);
    tracker.reset(*sequence->initialCameraFromModel());
    int tracked = 0;
    double sum_mm = 0.0;
    for (int i = 0; i < sequence->size(); ++i) {
      const SequenceFrame frame = sequence->frame(i);
      const TrackingReport report = tracker.track(frame.depth);
      const double error_mm =
          computePoseError(*frame.ground_truth_camera_from_model, tracker.pose()).translation_m * 1e3;
      if (report.tracked) {
        ++tracked;
        sum_mm += error_mm;
        EXPECT_LT(error_mm, 5.0) << "frame " << i << " reported tracked while off (" << run.name << ")";
      } else {
        EXPECT_FALSE(report.failure_reason.empty());
      }
    }
    if (run.smoothing_px == 0 && !run.bilateral) {
      EXPECT_LT(tracked, 5) << "the gate failure of unsmoothed raw normals";
    } else {
      EXPECT_EQ(tracked, 30) << run.name;
      EXPECT_LT(sum_mm / std::max(tracked, 1), run.bilateral ? 2.0 : 1.0) << run.name;
    }
  }
}
