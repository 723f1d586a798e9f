#pragma once

// Shared by the registration and fused-path tests: pyramids as the clouds ProjectiveIcp takes, known perturbations,
// and a rotation error that float results do not blur.

#include <pcl/cad_tracking/depth/depth_pyramid.h>
#include <pcl/cad_tracking/io/visp_castle_simu.h>
#include <pcl/cad_tracking/model/cad_model_io.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <vector>

namespace pcl {
namespace cad_tracking {
namespace test {

using PointNormalCloud = pcl::PointCloud<pcl::PointNormal>;

/** camera_from_object at `translation_m`, turned by `yaw_rad` about the camera's y axis after `pitch_rad` about x: the
 * placements of the scenes the tests render themselves. */
inline Eigen::Isometry3d
yawPitchPose(const Eigen::Vector3d& translation_m, double yaw_rad, double pitch_rad)
{
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = (Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitY()) *
                   Eigen::AngleAxisd(pitch_rad, Eigen::Vector3d::UnitX()))
                      .toRotationMatrix();
  pose.translation() = translation_m;
  return pose;
}

/** The distance between two poses' translations, millimetres. */
inline double
translationErrorMm(const Eigen::Isometry3d& estimate, const Eigen::Isometry3d& truth)
{
  return (estimate.translation() - truth.translation()).norm() * 1e3;
}

/** A 640 x 480 pinhole camera with f = 525 px and the principal point at the image centre (the Kinect-like camera of
 * the scenes the tests render themselves). */
inline CameraIntrinsics
vgaCamera525()
{
  CameraIntrinsics k;
  k.fx = k.fy = 525.0;
  k.cx = 319.5;
  k.cy = 239.5;
  k.width = 640;
  k.height = 480;
  return k;
}

/** Angle between two rotations, in degrees. Through quaternions, not acos of the trace: the registration's result
 * is float, and acos((tr - 1) / 2) turns float rounding of 1e-7 in the trace into 0.02 degrees. */
inline double
rotationErrorDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b)
{
  const Eigen::Quaterniond qa(a), qb(b);
  return Eigen::AngleAxisd(qa.normalized() * qb.normalized().conjugate()).angle() * 180.0 / M_PI;
}

/** The pyramid's clouds (copies); `rendered` selects the options for exact rendered depth (the target) over raw. */
inline std::vector<PointNormalCloud::ConstPtr>
pyramidClouds(const DepthFrame& depth, const CameraIntrinsics& k, bool rendered, int num_levels = 3)
{
  DepthPyramid pyramid;
  DepthPyramidOptions options = rendered ? DepthPyramidOptions::forRenderedDepth() : DepthPyramidOptions::forRawDepth();
  options.num_levels = num_levels;
  pyramid.build(depth, k, options);
  std::vector<PointNormalCloud::ConstPtr> clouds;
  for (int l = 0; l < pyramid.numLevels(); ++l)
    clouds.push_back(PointNormalCloud::ConstPtr(new PointNormalCloud(pyramid.level(l).points_camera)));
  return clouds;
}

/** The rigid motion rotating by `angle_deg` about `axis` (through the origin), then translating. */
inline Eigen::Isometry3d
perturbation(const Eigen::Vector3d& translation_m, const Eigen::Vector3d& axis, double angle_deg)
{
  Eigen::Isometry3d delta = Eigen::Isometry3d::Identity();
  delta.linear() = Eigen::AngleAxisd(angle_deg * M_PI / 180.0, axis.normalized()).toRotationMatrix();
  delta.translation() = translation_m;
  return delta;
}

/** A test suite on the Castle-simu dataset with a VTK renderer holding its CAD model and depth intrinsics, both made
 * once per suite (loading the model and starting the renderer cost more than most tests). */
class CastleSimuSuite : public ::testing::Test
{
protected:
  static void SetUpTestSuite()
  {
    dataset_ = new CastleSimuDataset(std::string(PCL_CAD_TRACKING_VISP_DATA_DIR) + "/mbt-depth/Castle-simu");
    renderer_ = new DepthRenderer();
    renderer_->setModel(loadCadModel(dataset_->modelParts()));
    renderer_->setIntrinsics(dataset_->depthIntrinsics());
  }
  static void TearDownTestSuite()
  {
    delete renderer_;
    delete dataset_;
    renderer_ = nullptr;
    dataset_ = nullptr;
  }

  static inline CastleSimuDataset* dataset_ = nullptr;
  static inline DepthRenderer* renderer_ = nullptr;
};

} // namespace test
} // namespace cad_tracking
} // namespace pcl
