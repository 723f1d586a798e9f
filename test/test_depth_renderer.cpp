// The VTK offscreen depth renderer against analytic geometry: exact depth, silhouettes, principal point, pose
// convention. Every comparison is against a value computed here from the camera model, not from the renderer.
#include <pcl/cad_tracking/model/mesh_primitives.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>

#include "renderer_test_support.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <limits>
#include <optional>

using namespace pcl::cad_tracking;
using namespace pcl::cad_tracking::test;

namespace {

class DepthRendererTest : public ::testing::Test
{
protected:
  DepthRenderer renderer;
};

} // namespace

TEST_F(DepthRendererTest, TiltedPlaneDepthIsExactAtEveryInteriorPixel)
{
  const CameraIntrinsics k = testIntrinsics();
  renderer.setIntrinsics(k);
  renderer.setModel(makePlaneMesh(0.25, 0.2));
  Eigen::Isometry3d camera_from_model = Eigen::Isometry3d::Identity();
  camera_from_model.linear() = (Eigen::AngleAxisd(25.0 * M_PI / 180.0, Eigen::Vector3d::UnitX()) *
                                Eigen::AngleAxisd(-15.0 * M_PI / 180.0, Eigen::Vector3d::UnitY()))
                                   .toRotationMatrix();
  camera_from_model.translation() = Eigen::Vector3d(0.02, -0.01, 0.75);
  const DepthFrame depth = renderer.render(camera_from_model);
  ASSERT_EQ(depth.width, 640);
  ASSERT_EQ(depth.height, 480);

  const Eigen::Vector3d normal_camera = camera_from_model.linear().col(2);
  const Eigen::Vector3d point_camera = camera_from_model.translation();
  auto inside = [&](int u, int v) {
    const Eigen::Vector3d ray = pixelRay(k, u, v);
    const Eigen::Vector3d hit_model =
        camera_from_model.inverse() * (ray * normal_camera.dot(point_camera) / normal_camera.dot(ray));
    return std::abs(hit_model.x()) <= 0.25 && std::abs(hit_model.y()) <= 0.2;
  };
  int checked = 0;
  double max_error_m = 0.0;
  for (int v = 1; v + 1 < k.height; ++v)
    for (int u = 1; u + 1 < k.width; ++u) {
      bool interior = true;
      for (int dv = -1; dv <= 1; ++dv)
        for (int du = -1; du <= 1; ++du)
          interior = interior && inside(u + du, v + dv);
      if (!interior)
        continue;
      const Eigen::Vector3d ray = pixelRay(k, u, v);
      const double expected_m = normal_camera.dot(point_camera) / normal_camera.dot(ray);
      ASSERT_TRUE(std::isfinite(depth.at(u, v))) << "pixel " << u << "," << v;
      max_error_m = std::max(max_error_m, std::abs(depth.at(u, v) - expected_m));
      ++checked;
    }
  EXPECT_GT(checked, 50000);
  EXPECT_LT(max_error_m, 1e-4);
  std::printf("tilted plane: %d interior pixels, max |depth error| = %.3g mm\n", checked, max_error_m * 1e3);
}

TEST_F(DepthRendererTest, BoxDepthAndSilhouetteMatchRayCasting)
{
  const CameraIntrinsics k = testIntrinsics();
  const Eigen::Vector3d min_m(-0.08, -0.05, -0.06), max_m(0.08, 0.05, 0.06);
  renderer.setIntrinsics(k);
  renderer.setModel(makeBoxMesh(min_m, max_m));
  Eigen::Isometry3d camera_from_model = Eigen::Isometry3d::Identity();
  camera_from_model.linear() = (Eigen::AngleAxisd(0.5, Eigen::Vector3d(1.0, 2.0, 0.5).normalized())).toRotationMatrix();
  camera_from_model.translation() = Eigen::Vector3d(-0.03, 0.02, 0.6);
  const BoxComparison result =
      compareWithRayCastBox(k, camera_from_model, min_m, max_m, renderer.render(camera_from_model));
  EXPECT_GT(result.interior_checked, 10000);
  EXPECT_EQ(result.missing_interior, 0);
  EXPECT_EQ(result.far_mismatches, 0);
  EXPECT_LT(result.max_error_m, 1e-4);
  std::printf("box: %d interior pixels, max error %.3g mm, %d coverage differences all within 1 px of the silhouette\n",
              result.interior_checked, result.max_error_m * 1e3, result.silhouette_mismatches);
}

TEST_F(DepthRendererTest, PrincipalPointShiftMovesTheImageByTheSamePixels)
{
  expectPrincipalPointShiftIsAnImageShift(renderer, 1e-5);
}

TEST_F(DepthRendererTest, NinetyDegreeRotationsPutAMarkerWhereTheCameraModelSays)
{
  const CameraIntrinsics k = testIntrinsics();
  renderer.setIntrinsics(k);
  // A 2 cm cube 10 cm along +x of the model frame: where its image lands tells where the pose maps that point.
  const Eigen::Vector3d marker_model(0.1, 0.0, 0.0), half(0.01, 0.01, 0.01);
  renderer.setModel(makeBoxMesh(marker_model - half, marker_model + half));
  for (int axis = 0; axis < 3; ++axis) {
    Eigen::Isometry3d camera_from_model = Eigen::Isometry3d::Identity();
    camera_from_model.linear() = Eigen::AngleAxisd(M_PI / 2.0, Eigen::Vector3d::Unit(axis)).toRotationMatrix();
    camera_from_model.translation() = Eigen::Vector3d(0.0, 0.0, 0.8);
    const DepthFrame depth = renderer.render(camera_from_model);
    const BoxComparison result =
        compareWithRayCastBox(k, camera_from_model, marker_model - half, marker_model + half, depth);
    EXPECT_GT(result.interior_checked, 50) << "axis " << axis;
    EXPECT_EQ(result.missing_interior, 0) << "axis " << axis;
    EXPECT_EQ(result.far_mismatches, 0) << "axis " << axis;
    EXPECT_LT(result.max_error_m, 1e-4) << "axis " << axis;

    // Independently of the ray caster: the image centroid sits at the marker's projection (to within the half-pixel
    // quantization of a small silhouette and its perspective asymmetry).
    const Eigen::Vector2d expected_px = k.project(camera_from_model * marker_model);
    double sum_u = 0.0, sum_v = 0.0;
    int count = 0;
    for (int v = 0; v < k.height; ++v)
      for (int u = 0; u < k.width; ++u)
        if (std::isfinite(depth.at(u, v))) {
          sum_u += u;
          sum_v += v;
          ++count;
        }
    ASSERT_GT(count, 50) << "axis " << axis;
    EXPECT_NEAR(sum_u / count, expected_px.x(), 0.6) << "axis " << axis;
    EXPECT_NEAR(sum_v / count, expected_px.y(), 0.6) << "axis " << axis;
  }
}

TEST_F(DepthRendererTest, ModelBehindTheCameraGivesAnEmptyFrameNotAnError)
{
  renderer.setIntrinsics(testIntrinsics());
  renderer.setModel(makeBoxMesh(Eigen::Vector3d::Constant(-0.05), Eigen::Vector3d::Constant(0.05)));
  Eigen::Isometry3d behind = Eigen::Isometry3d::Identity();
  behind.translation() = Eigen::Vector3d(0.0, 0.0, -1.0);
  EXPECT_EQ(renderer.render(behind).countValid(), 0u);
  Eigen::Isometry3d aside = Eigen::Isometry3d::Identity();
  aside.translation() = Eigen::Vector3d(5.0, 0.0, 1.0);
  EXPECT_EQ(renderer.render(aside).countValid(), 0u);
}

TEST_F(DepthRendererTest, AbsurdIntrinsicsAndEmptyModelsAreRejectedWithAReason)
{
  CameraIntrinsics k = testIntrinsics();
  k.fx = -1.0;
  EXPECT_THROW(renderer.setIntrinsics(k), std::invalid_argument);
  k = testIntrinsics();
  k.width = 0;
  EXPECT_THROW(renderer.setIntrinsics(k), std::invalid_argument);
  EXPECT_THROW(renderer.setModel(TriangleMesh()), std::invalid_argument);
  renderer.setIntrinsics(testIntrinsics());
  EXPECT_THROW(renderer.render(Eigen::Isometry3d::Identity()), std::logic_error); // no model yet
}
