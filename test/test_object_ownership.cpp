// Association by ownership (PixelOwnership, FusedProjectiveIcp::setOwnership): a box partly hidden by an 12 x 12 x 2 cm plate
// whose front face is 3 cm in front of it. Aligned alone, the box behind pairs the plate's raw pixels with its own surface behind
// them (within the 50 mm / 20 deg gates) and is pulled towards the camera; aligned as one object of a joint render,
// the plate's pixels are not its sources, and it converges to its true pose. Both rendered with the
// library's software renderer, exact depth, so that every millimetre of error is the association's.
#include <pcl/cad_tracking/depth/depth_pyramid.h>
#include <pcl/cad_tracking/model/mesh_primitives.h>
#include <pcl/cad_tracking/registration/fused_projective_icp.h>
#include <pcl/cad_tracking/registration/pixel_ownership.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>

#include "registration_test_support.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <vector>

using namespace pcl::cad_tracking;
using pcl::cad_tracking::test::perturbation;
using pcl::cad_tracking::test::pyramidClouds;

namespace {

constexpr std::uint16_t kBehind = 0;
constexpr std::uint16_t kFront = 1;

CameraIntrinsics
camera()
{
  return pcl::cad_tracking::test::vgaCamera525();
}

/** The scene: a 30 x 30 x 10 cm box seen obliquely (three faces) 0.8 m away, and an 12 x 12 x 2 cm plate whose front
 * face is 3 cm in front of the box's face towards the camera, hiding part of it. */
struct Scene
{
  TriangleMesh behind = makeBoxMesh(Eigen::Vector3d(-0.15, -0.15, -0.05), Eigen::Vector3d(0.15, 0.15, 0.05));
  TriangleMesh front = makeBoxMesh(Eigen::Vector3d(-0.06, -0.06, -0.01), Eigen::Vector3d(0.06, 0.06, 0.01));
  Eigen::Isometry3d camera_from_behind = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d camera_from_front = Eigen::Isometry3d::Identity();

  Scene()
  {
    camera_from_behind.linear() = (Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitY()) *
                                   Eigen::AngleAxisd(-0.4, Eigen::Vector3d::UnitX()))
                                      .toRotationMatrix();
    camera_from_behind.translation() = Eigen::Vector3d(0.0, 0.0, 0.8);
    // Parallel to the behind box's face towards the camera (its -z face in its own frame), 1 cm off it, so that the
    // plate's front face is 3 cm in front of the box's: a little off centre.
    camera_from_front = camera_from_behind * Eigen::Translation3d(0.03, -0.02, -0.05 - 0.01 - 0.01);
  }
};

/** Both boxes in one depth frame and the id of the nearer surface per pixel (kUnowned where neither), composed from
 * one render per box: what a joint render gives. */
void
renderJointly(DepthRenderer& renderer, const Scene& scene, const Eigen::Isometry3d& camera_from_behind,
              const Eigen::Isometry3d& camera_from_front, DepthFrame& depth, std::vector<std::uint16_t>& ids)
{
  renderer.setModel(scene.behind);
  DepthFrame behind = renderer.render(camera_from_behind);
  renderer.setModel(scene.front);
  const DepthFrame front = renderer.render(camera_from_front);
  depth = behind;
  ids.assign(depth.depth_m.size(), PixelOwnership::kUnowned);
  for (std::size_t i = 0; i < depth.depth_m.size(); ++i) {
    const float b = behind.depth_m[i], f = front.depth_m[i];
    if (std::isfinite(f) && !(b <= f)) {
      depth.depth_m[i] = f;
      ids[i] = kFront;
    } else if (std::isfinite(b)) {
      ids[i] = kBehind;
    }
  }
}

/** The paper's least squares on one full-resolution level (the pull of the wrong pairs is not down-weighted). */
IcpSettings
oneLevel()
{
  IcpSettings settings;
  settings.iterations_per_level = {30};
  settings.max_iterations = 30;
  settings.hold_unconstrained_directions = true;
  return settings;
}

/** camera_from_object after aligning `raw` (camera k) to `rendered` (camera k-1, the object at `guess`). */
Eigen::Isometry3d
corrected(const FusedProjectiveIcp& icp, const Eigen::Isometry3d& guess)
{
  Eigen::Isometry3d previous_camera_from_current;
  previous_camera_from_current.matrix() = icp.getFinalTransformation().cast<double>();
  return previous_camera_from_current.inverse() * guess;
}

class ObjectOwnership : public ::testing::Test
{
protected:
  void SetUp() override
  {
    renderer_.setIntrinsics(k_);
    renderJointly(renderer_, scene_, scene_.camera_from_behind, scene_.camera_from_front, raw_, raw_ids_);
  }

  const CameraIntrinsics k_ = camera();
  Scene scene_;
  DepthRenderer renderer_{DepthRendererBackend::SOFTWARE};
  DepthFrame raw_;
  std::vector<std::uint16_t> raw_ids_;
};

} // namespace

TEST_F(ObjectOwnership, TheObjectBehindIsNotPulledOntoTheOneInFront)
{
  // The scene does what the test needs: the plate hides thousands of the box's pixels, within the gates of its face.
  renderer_.setModel(scene_.behind);
  const DepthFrame behind_alone = renderer_.render(scene_.camera_from_behind);
  std::size_t hidden = 0, within_gate = 0;
  for (std::size_t i = 0; i < raw_ids_.size(); ++i)
    if (raw_ids_[i] == kFront && std::isfinite(behind_alone.depth_m[i])) {
      ++hidden;
      within_gate += behind_alone.depth_m[i] - raw_.depth_m[i] < 0.05f ? 1 : 0;
    }
  ASSERT_GT(hidden, 3000u);
  ASSERT_GT(within_gate, hidden / 2);

  // The box behind starts 6 mm and 1 degree off; the plate is where it is (tracked).
  const Eigen::Isometry3d guess =
      scene_.camera_from_behind * perturbation(Eigen::Vector3d(0.004, -0.003, 0.003), Eigen::Vector3d(1, 1, 0), 1.0);
  const std::vector<pcl::PointCloud<pcl::PointNormal>::ConstPtr> source = pyramidClouds(raw_, k_, false, 1);

  // Alone: the box's render is the target, every raw pixel a source (one object's tracker today).
  const DepthFrame rendered_alone = renderer_.render(guess);
  FusedProjectiveIcp alone;
  alone.setSettings(oneLevel());
  alone.setTargetIntrinsics(k_);
  alone.setInputSourcePyramid(source);
  alone.setInputTargetPyramid(pyramidClouds(rendered_alone, k_, true, 1));
  ASSERT_TRUE(alone.align()) << alone.getResult().failure_reason;
  const double alone_error_mm =
      (corrected(alone, guess).translation() - scene_.camera_from_behind.translation()).norm() * 1e3;

  // Owned: the joint render is the target, and the box aligns on its own pixels.
  DepthFrame rendered_jointly;
  std::vector<std::uint16_t> rendered_ids;
  renderJointly(renderer_, scene_, guess, scene_.camera_from_front, rendered_jointly, rendered_ids);
  FusedProjectiveIcp owned;
  owned.setSettings(oneLevel());
  owned.setTargetIntrinsics(k_);
  owned.setInputSourcePyramid(source);
  owned.setInputTargetPyramid(pyramidClouds(rendered_jointly, k_, true, 1));
  PixelOwnership ownership;
  ownership.target_ids_per_level = {rendered_ids.data()};
  ownership.object_id = kBehind;
  owned.setOwnership(ownership);
  ASSERT_TRUE(owned.align()) << owned.getResult().failure_reason;
  const Eigen::Isometry3d owned_pose = corrected(owned, guess);
  const double owned_error_mm = (owned_pose.translation() - scene_.camera_from_behind.translation()).norm() * 1e3;
  const double owned_rotation_deg =
      pcl::cad_tracking::test::rotationErrorDeg(owned_pose.linear(), scene_.camera_from_behind.linear());

  std::printf("box behind the plate, from 6 mm / 1 deg off: alone %.3f mm, with ownership %.4f mm / %.4f deg\n",
              alone_error_mm, owned_error_mm, owned_rotation_deg);
  EXPECT_GT(alone_error_mm, 3.0); // pulled towards the plate (measured 5.4 mm)
  EXPECT_LT(owned_error_mm, 0.05);
  EXPECT_LT(owned_rotation_deg, 0.01);
  // The report's target counts are the box's own visible pixels (its inlier ratio is of its visible surface).
  std::size_t own_pixels = 0;
  for (std::size_t i = 0; i < rendered_ids.size(); ++i)
    own_pixels += rendered_ids[i] == kBehind && std::isfinite(rendered_jointly.depth_m[i]) ? 1 : 0;
  EXPECT_EQ(owned.getResult().levels.back().valid_target, own_pixels);
}

TEST_F(ObjectOwnership, OneObjectAlignsExactlyAsWithoutOwnership)
{
  // With one object every pixel is its own or nobody's: ownership changes nothing, to the bit.
  renderer_.setModel(scene_.behind);
  const DepthFrame raw = renderer_.render(scene_.camera_from_behind);
  const Eigen::Isometry3d guess =
      scene_.camera_from_behind * perturbation(Eigen::Vector3d(0.01, 0.0, -0.005), Eigen::Vector3d(0, 1, 1), 2.0);
  const DepthFrame rendered = renderer_.render(guess);
  std::vector<std::uint16_t> ids(rendered.depth_m.size(), PixelOwnership::kUnowned);
  for (std::size_t i = 0; i < ids.size(); ++i)
    if (std::isfinite(rendered.depth_m[i]))
      ids[i] = 7;
  FusedProjectiveIcp plain, owned;
  for (FusedProjectiveIcp* icp : {&plain, &owned}) {
    icp->setSettings(oneLevel());
    icp->setTargetIntrinsics(k_);
    icp->setInputSourcePyramid(pyramidClouds(raw, k_, false, 1));
    icp->setInputTargetPyramid(pyramidClouds(rendered, k_, true, 1));
  }
  PixelOwnership ownership;
  ownership.target_ids_per_level = {ids.data()};
  ownership.object_id = 7;
  owned.setOwnership(ownership);
  ASSERT_TRUE(plain.align());
  ASSERT_TRUE(owned.align());
  EXPECT_TRUE(plain.getFinalTransformation() == owned.getFinalTransformation());
  EXPECT_EQ(plain.getResult().levels.back().inliers, owned.getResult().levels.back().inliers);
}

TEST_F(ObjectOwnership, AnObjectWithNoPixelsFailsAndBadOwnershipIsRefused)
{
  DepthFrame rendered;
  std::vector<std::uint16_t> ids;
  renderJointly(renderer_, scene_, scene_.camera_from_behind, scene_.camera_from_front, rendered, ids);
  FusedProjectiveIcp icp;
  icp.setSettings(oneLevel());
  icp.setTargetIntrinsics(k_);
  icp.setInputSourcePyramid(pyramidClouds(raw_, k_, false, 1));
  icp.setInputTargetPyramid(pyramidClouds(rendered, k_, true, 1));
  PixelOwnership ownership;
  ownership.target_ids_per_level = {ids.data()};
  ownership.object_id = 5; // an object that is nowhere in the render: lost, never a pose
  icp.setOwnership(ownership);
  EXPECT_FALSE(icp.align());
  EXPECT_NE(icp.getResult().failure_reason.find("no valid points"), std::string::npos)
      << icp.getResult().failure_reason;
  ownership.target_ids_per_level = {nullptr};
  ownership.object_id = kBehind;
  icp.setOwnership(ownership);
  EXPECT_FALSE(icp.align());
  EXPECT_NE(icp.getResult().failure_reason.find("no object ids"), std::string::npos)
      << icp.getResult().failure_reason;
  ownership.object_id = PixelOwnership::kUnowned;
  EXPECT_THROW(icp.setOwnership(ownership), std::invalid_argument);
  icp.clearOwnership();
  EXPECT_TRUE(icp.align()) << icp.getResult().failure_reason;
}
