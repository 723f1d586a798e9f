// Depth preprocessing (paper Section 3.3): the depth pyramid and its intrinsics, normals, the optional raw-depth
// filters. Surfaces come from the renderer or are written here with known geometry, and every expected value is
// computed here from that geometry, not from the code under test.
#include <pcl/cad_tracking/depth/depth_filters.h>
#include <pcl/cad_tracking/depth/depth_pyramid.h>
#include <pcl/cad_tracking/depth/normal_estimation.h>
#include <pcl/cad_tracking/model/mesh_primitives.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>

#include <pcl/filters/fast_bilateral.h>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <vector>

using namespace pcl::cad_tracking;

namespace {

const float kNaN = std::numeric_limits<float>::quiet_NaN();

CameraIntrinsics
vgaIntrinsics()
{
  CameraIntrinsics intrinsics;
  intrinsics.fx = intrinsics.fy = 525.0;
  intrinsics.cx = 319.5;
  intrinsics.cy = 239.5;
  intrinsics.width = 640;
  intrinsics.height = 480;
  return intrinsics;
}

/** fx != fy and an off-centre principal point, so that a convention error in either axis shows. */
CameraIntrinsics
skewedIntrinsics()
{
  CameraIntrinsics intrinsics = vgaIntrinsics();
  intrinsics.fy = 560.0;
  intrinsics.cx = 331.3;
  intrinsics.cy = 228.7;
  return intrinsics;
}

double
angleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b)
{
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
}

double
percentile(std::vector<double> values, double fraction)
{
  if (values.empty())
    return std::nan("");
  std::sort(values.begin(), values.end());
  return values[static_cast<std::size_t>(fraction * static_cast<double>(values.size() - 1) + 0.5)];
}

/** True when every pixel within `margin_px` (Chebyshev) of (u, v) is inside the image and has a depth. */
bool
farFromInvalid(const DepthFrame& depth, int u, int v, int margin_px)
{
  if (u < margin_px || v < margin_px || u + margin_px >= depth.width || v + margin_px >= depth.height)
    return false;
  for (int dv = -margin_px; dv <= margin_px; ++dv)
    for (int du = -margin_px; du <= margin_px; ++du)
      if (!std::isfinite(depth.at(u + du, v + dv)))
        return false;
  return true;
}

/** d(raw pixel) / d(ideal pixel) of the lens distortion at ideal pixel (u, v), by central differences. */
Eigen::Matrix2d
distortionJacobianPx(const CameraIntrinsics& k, double u, double v)
{
  const auto raw_px = [&k](double iu, double iv) {
    const Eigen::Vector2d xy = k.distortion.distort(Eigen::Vector2d((iu - k.cx) / k.fx, (iv - k.cy) / k.fy));
    return Eigen::Vector2d(k.fx * xy.x() + k.cx, k.fy * xy.y() + k.cy);
  };
  const double step_px = 1e-3;
  Eigen::Matrix2d jacobian;
  jacobian.col(0) = (raw_px(u + step_px, v) - raw_px(u - step_px, v)) / (2.0 * step_px);
  jacobian.col(1) = (raw_px(u, v + step_px) - raw_px(u, v - step_px)) / (2.0 * step_px);
  return jacobian;
}

/** True when no pixel within `margin_px` (Chebyshev) of (u, v) has a depth. */
bool
farFromValid(const DepthFrame& depth, int u, int v, int margin_px)
{
  for (int dv = -margin_px; dv <= margin_px; ++dv)
    for (int du = -margin_px; du <= margin_px; ++du) {
      const int nu = u + du, nv = v + dv;
      if (nu >= 0 && nv >= 0 && nu < depth.width && nv < depth.height && std::isfinite(depth.at(nu, nv)))
        return false;
    }
  return true;
}

/** A plane in the camera frame: n . p = offset_m, n the unit normal facing the camera (offset < 0). */
struct CameraPlane
{
  Eigen::Vector3d normal;
  double offset_m;

  double distanceM(const Eigen::Vector3d& point_camera) const
  {
    return std::abs(normal.dot(point_camera) - offset_m);
  }
  /** Depth (z) where the ray through normalized image coordinates (x, y) meets the plane. */
  double depthAlongRay(const Eigen::Vector2d& xy) const
  {
    return offset_m / normal.dot(Eigen::Vector3d(xy.x(), xy.y(), 1.0));
  }
};

CameraPlane
planeOf(const Eigen::Isometry3d& camera_from_plane)
{
  Eigen::Vector3d normal = camera_from_plane.linear().col(2);
  double offset_m = normal.dot(camera_from_plane.translation());
  if (offset_m > 0.0) {
    normal = -normal;
    offset_m = -offset_m;
  }
  return {normal, offset_m};
}

Eigen::Isometry3d
tiltedPose(double about_x_deg, double about_y_deg, double distance_m)
{
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = (Eigen::AngleAxisd(about_x_deg * M_PI / 180.0, Eigen::Vector3d::UnitX()) *
                   Eigen::AngleAxisd(about_y_deg * M_PI / 180.0, Eigen::Vector3d::UnitY()))
                      .toRotationMatrix();
  pose.translation() = Eigen::Vector3d(0.01, -0.02, distance_m);
  return pose;
}

/** Angular errors of the normals of `cloud` against `true_normal` over the pixels >= 3 px from any invalid one. */
struct NormalErrors
{
  std::vector<double> errors_deg;
  std::size_t evaluated = 0;
  std::size_t missing = 0; ///< evaluated pixels without a normal

  double maxDeg() const
  {
    return errors_deg.empty() ? std::nan("") : *std::max_element(errors_deg.begin(), errors_deg.end());
  }
  double p99Deg() const
  {
    return percentile(errors_deg, 0.99);
  }
};

NormalErrors
normalErrors(const DepthFrame& depth, const pcl::PointCloud<pcl::PointNormal>& cloud,
             const std::function<Eigen::Vector3d(const Eigen::Vector3d&)>& true_normal)
{
  NormalErrors result;
  for (int v = 0; v < depth.height; ++v)
    for (int u = 0; u < depth.width; ++u) {
      if (!farFromInvalid(depth, u, v, 3))
        continue;
      ++result.evaluated;
      const pcl::PointNormal& point = cloud.at(u, v);
      if (!std::isfinite(point.normal_x)) {
        ++result.missing;
        continue;
      }
      result.errors_deg.push_back(
          angleDeg(point.getNormalVector3fMap().cast<double>(), true_normal(point.getVector3fMap().cast<double>())));
    }
  return result;
}

/** Largest angle between a facet's normal and the sphere's radial direction at the facet's vertices: the worst
 * difference between a rendered (flat-faceted) sphere's true normal and the analytic sphere normal. */
double
maxFacetErrorDeg(const TriangleMesh& mesh)
{
  double max_deg = 0.0;
  for (const Eigen::Vector3i& triangle : mesh.triangles) {
    const Eigen::Vector3d a = mesh.vertices_model_m[triangle[0]].cast<double>();
    const Eigen::Vector3d b = mesh.vertices_model_m[triangle[1]].cast<double>();
    const Eigen::Vector3d c = mesh.vertices_model_m[triangle[2]].cast<double>();
    Eigen::Vector3d normal = (b - a).cross(c - a).normalized();
    if (normal.dot(a) < 0.0)
      normal = -normal;
    for (const Eigen::Vector3d& vertex : {a, b, c})
      max_deg = std::max(max_deg, angleDeg(normal, vertex));
  }
  return max_deg;
}

/** A synthetic frame: background at `background_m`, a disc of radius `radius_px` around (cu, cv) at `foreground_m`. */
DepthFrame
discOnBackground(int width, int height, double cu, double cv, double radius_px, float foreground_m, float background_m)
{
  DepthFrame depth(width, height);
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u)
      depth.at(u, v) = std::hypot(u - cu, v - cv) <= radius_px ? foreground_m : background_m;
  return depth;
}

} // namespace

// ---------------------------------------------------------------------------------------------------------- pyramid

TEST(DepthPyramid, LevelSizesAndIntrinsicsHalvePerLevel)
{
  const CameraIntrinsics k = skewedIntrinsics();
  DepthFrame depth(640, 480);
  std::fill(depth.depth_m.begin(), depth.depth_m.end(), 1.0f);
  DepthPyramid pyramid;
  pyramid.build(depth, k, DepthPyramidOptions());
  ASSERT_EQ(pyramid.numLevels(), 3);
  const int expected_sizes[3][2] = {{640, 480}, {320, 240}, {160, 120}};
  for (int l = 0; l < 3; ++l) {
    const DepthPyramidLevel& level = pyramid.level(l);
    EXPECT_EQ(level.depth.width, expected_sizes[l][0]);
    EXPECT_EQ(level.depth.height, expected_sizes[l][1]);
    EXPECT_EQ(level.intrinsics.width, expected_sizes[l][0]);
    EXPECT_EQ(level.intrinsics.height, expected_sizes[l][1]);
    EXPECT_EQ(level.points_camera.width, static_cast<std::uint32_t>(expected_sizes[l][0]));
    EXPECT_EQ(level.points_camera.height, static_cast<std::uint32_t>(expected_sizes[l][1]));
    EXPECT_EQ(level.points_camera.size(), static_cast<std::size_t>(expected_sizes[l][0] * expected_sizes[l][1]));
    // Written out rather than taken from scaledToLevel(): a level-l pixel's centre is 2^l u + (2^l - 1) / 2.
    const double scale = std::pow(2.0, l);
    EXPECT_DOUBLE_EQ(level.intrinsics.fx, 525.0 / scale);
    EXPECT_DOUBLE_EQ(level.intrinsics.fy, 560.0 / scale);
    EXPECT_DOUBLE_EQ(level.intrinsics.cx, (331.3 - (scale - 1.0) / 2.0) / scale);
    EXPECT_DOUBLE_EQ(level.intrinsics.cy, (228.7 - (scale - 1.0) / 2.0) / scale);
    // A constant depth stays constant at every level.
    EXPECT_EQ(level.depth.countValid(), level.depth.depth_m.size());
    for (const float depth_m : level.depth.depth_m)
      ASSERT_FLOAT_EQ(depth_m, 1.0f);
  }
  EXPECT_THROW(pyramid.level(3), std::out_of_range);
  EXPECT_THROW(pyramid.level(-1), std::out_of_range);
}

TEST(DepthPyramid, RejectsMismatchedSizesAndImpossibleLevels)
{
  const CameraIntrinsics k = vgaIntrinsics();
  DepthPyramid pyramid;
  EXPECT_THROW(pyramid.build(DepthFrame(320, 240), k, DepthPyramidOptions()), std::invalid_argument);
  DepthPyramidOptions options;
  options.num_levels = 0;
  EXPECT_THROW(pyramid.build(DepthFrame(640, 480), k, options), std::invalid_argument);
  options.num_levels = 10; // 640 >> 9 = 1 but 480 >> 9 = 0
  EXPECT_THROW(pyramid.build(DepthFrame(640, 480), k, options), std::invalid_argument);
  options.num_levels = 3;
  options.downsample_depth_band_m = 0.0f;
  EXPECT_THROW(pyramid.build(DepthFrame(640, 480), k, options), std::invalid_argument);
}

TEST(DepthPyramid, RenderedTiltedPlaneStaysOnThePlaneAtEveryLevel)
{
  const CameraIntrinsics k = skewedIntrinsics();
  DepthRenderer renderer;
  renderer.setIntrinsics(k);
  renderer.setModel(makePlaneMesh(0.4, 0.3));
  const Eigen::Isometry3d camera_from_plane = tiltedPose(40.0, -45.0, 1.0);
  const CameraPlane plane = planeOf(camera_from_plane);
  const DepthFrame depth = renderer.render(camera_from_plane);

  DepthPyramid pyramid;
  pyramid.build(depth, k, DepthPyramidOptions());
  for (int l = 0; l < pyramid.numLevels(); ++l) {
    const DepthPyramidLevel& level = pyramid.level(l);
    const int block = 1 << l;
    // Points of the pixels whose whole full-resolution footprint is on the plane. A partly covered block puts the
    // mean depth of its covered part on the ray through the block centre, which is off the plane by design.
    double max_distance_m = 0.0, max_distance_wrong_cx_m = 0.0;
    int checked = 0;
    // The convention scaledToLevel() must not use: cx / 2^l, which shifts the image by (2^l - 1) / 2^(l+1) pixels.
    const double wrong_cx = k.cx / block, wrong_cy = k.cy / block;
    for (int v = 0; v < level.depth.height; ++v)
      for (int u = 0; u < level.depth.width; ++u) {
        bool covered = true;
        for (int fv = 0; fv < block && covered; ++fv)
          for (int fu = 0; fu < block && covered; ++fu)
            covered = std::isfinite(depth.at(block * u + fu, block * v + fv));
        const pcl::PointNormal& point = level.points_camera.at(u, v);
        if (!covered)
          continue;
        ASSERT_TRUE(std::isfinite(point.z)) << "level " << l << " pixel " << u << "," << v;
        ++checked;
        max_distance_m = std::max(max_distance_m, plane.distanceM(point.getVector3fMap().cast<double>()));
        const double z = level.depth.at(u, v);
        const Eigen::Vector3d wrong((u - wrong_cx) / level.intrinsics.fx * z, (v - wrong_cy) / level.intrinsics.fy * z,
                                    z);
        max_distance_wrong_cx_m = std::max(max_distance_wrong_cx_m, plane.distanceM(wrong));
      }
    EXPECT_GT(checked, 80000 >> (2 * l)) << "level " << l;
    EXPECT_LT(max_distance_m, 0.5e-3) << "level " << l;
    RecordProperty("level" + std::to_string(l) + "_max_distance_mm", std::to_string(max_distance_m * 1000.0));
    RecordProperty("level" + std::to_string(l) + "_wrong_cx_max_distance_mm",
                   std::to_string(max_distance_wrong_cx_m * 1000.0));
    // The check is sharp enough to see the half-pixel error of the other convention.
    if (l > 0) {
      EXPECT_GT(max_distance_wrong_cx_m, 0.5e-3) << "level " << l;
    }

    // Normals at every level: within 1 deg of the plane's, away from the silhouette.
    const NormalErrors errors =
        normalErrors(level.depth, level.points_camera, [&](const Eigen::Vector3d&) { return plane.normal; });
    EXPECT_GT(errors.evaluated, 5000u >> (2 * l)) << "level " << l;
    EXPECT_EQ(errors.missing, 0u) << "level " << l;
    EXPECT_LT(errors.maxDeg(), 1.0) << "level " << l;
    RecordProperty("level" + std::to_string(l) + "_normal_max_error_deg", std::to_string(errors.maxDeg()));
  }
}

TEST(DepthPyramid, DepthStepIsNotAveragedAcross)
{
  // Odd centre and radius so that many 2x2 blocks at every level straddle the edge.
  const DepthFrame depth = discOnBackground(640, 480, 301.3, 227.8, 101.7, 0.5f, 1.0f);
  DepthPyramid pyramid;
  pyramid.build(depth, vgaIntrinsics(), DepthPyramidOptions());
  for (int l = 1; l < pyramid.numLevels(); ++l) {
    const DepthPyramidLevel& level = pyramid.level(l);
    const int block = 1 << l;
    int in_between = 0, straddling = 0;
    for (int v = 0; v < level.depth.height; ++v)
      for (int u = 0; u < level.depth.width; ++u) {
        const float depth_m = level.depth.at(u, v);
        ASSERT_TRUE(std::isfinite(depth_m));
        in_between += (depth_m > 0.55f && depth_m < 0.95f) ? 1 : 0;
        // The nearest depth is the reference: a block touching the foreground is foreground, exactly.
        bool any_foreground = false, any_background = false;
        for (int fv = 0; fv < block; ++fv)
          for (int fu = 0; fu < block; ++fu) {
            const bool foreground = depth.at(block * u + fu, block * v + fv) < 0.75f;
            any_foreground = any_foreground || foreground;
            any_background = any_background || !foreground;
          }
        straddling += (any_foreground && any_background) ? 1 : 0;
        EXPECT_FLOAT_EQ(depth_m, any_foreground ? 0.5f : 1.0f) << "level " << l << " pixel " << u << "," << v;
      }
    EXPECT_EQ(in_between, 0) << "level " << l;
    EXPECT_GT(straddling, 100) << "level " << l; // the edge was really exercised
  }
}

TEST(DepthPyramid, AllNaNFrameGivesAllNaNLevelsWithEveryEstimator)
{
  const DepthFrame depth(640, 480); // all NaN
  for (const NormalEstimationMethod method :
       {NormalEstimationMethod::CROSS_PRODUCT, NormalEstimationMethod::INTEGRAL_IMAGE_COVARIANCE,
        NormalEstimationMethod::INTEGRAL_IMAGE_AVERAGE_3D_GRADIENT}) {
    DepthPyramidOptions options;
    options.normals.method = method;
    DepthPyramid pyramid;
    ASSERT_NO_THROW(pyramid.build(depth, vgaIntrinsics(), options)) << toString(method);
    for (int l = 0; l < pyramid.numLevels(); ++l) {
      const DepthPyramidLevel& level = pyramid.level(l);
      EXPECT_EQ(level.depth.countValid(), 0u) << toString(method) << " level " << l;
      for (const pcl::PointNormal& point : level.points_camera) {
        ASSERT_FALSE(std::isfinite(point.z)) << toString(method);
        ASSERT_FALSE(std::isfinite(point.normal_x)) << toString(method);
      }
    }
  }
}

TEST(DepthPyramid, IsolatedMissingPixelIsIgnoredNotPropagated)
{
  DepthFrame depth(640, 480);
  std::fill(depth.depth_m.begin(), depth.depth_m.end(), 0.8f);
  depth.at(101, 77) = kNaN;
  depth.at(300, 200) = 0.0f; // sensors' "no reading"
  DepthPyramid pyramid;
  pyramid.build(depth, vgaIntrinsics(), DepthPyramidOptions());

  const DepthPyramidLevel& full = pyramid.level(0);
  EXPECT_EQ(full.depth.countValid(), 640u * 480u - 2u);
  EXPECT_TRUE(std::isnan(full.depth.at(300, 200))); // zero became NaN, the project's only "missing"
  // At full resolution only the missing pixels and their four neighbours lack a normal (and the image border).
  for (const auto& missing : {std::pair<int, int>{101, 77}, std::pair<int, int>{300, 200}}) {
    const int mu = missing.first, mv = missing.second;
    EXPECT_FALSE(std::isfinite(full.points_camera.at(mu, mv).z));
    for (const auto& offset : {std::pair<int, int>{-1, 0}, {1, 0}, {0, -1}, {0, 1}})
      EXPECT_FALSE(std::isfinite(full.points_camera.at(mu + offset.first, mv + offset.second).normal_x));
    for (const auto& offset : {std::pair<int, int>{-1, -1}, {1, 1}, {2, 0}, {0, -2}})
      EXPECT_TRUE(std::isfinite(full.points_camera.at(mu + offset.first, mv + offset.second).normal_x));
  }
  // Coarser levels average the remaining pixels of the block: no hole, no change of depth.
  for (int l = 1; l < pyramid.numLevels(); ++l) {
    const DepthPyramidLevel& level = pyramid.level(l);
    EXPECT_EQ(level.depth.countValid(), level.depth.depth_m.size()) << "level " << l;
    for (const float depth_m : level.depth.depth_m)
      ASSERT_FLOAT_EQ(depth_m, 0.8f) << "level " << l;
  }
}

TEST(DepthPyramid, BuildReusesItsBuffersWhenTheSizeRepeats)
{
  const CameraIntrinsics k = vgaIntrinsics();
  DepthFrame depth = discOnBackground(640, 480, 320.0, 240.0, 80.0, 0.6f, 0.9f);
  DepthPyramid pyramid;
  pyramid.build(depth, k, DepthPyramidOptions());
  std::vector<const void*> buffers;
  for (int l = 0; l < pyramid.numLevels(); ++l) {
    buffers.push_back(pyramid.level(l).depth.depth_m.data());
    buffers.push_back(pyramid.level(l).points_camera.data());
  }
  depth.at(320, 240) = 0.61f;
  pyramid.build(depth, k, DepthPyramidOptions());
  for (int l = 0; l < pyramid.numLevels(); ++l) {
    EXPECT_EQ(buffers[2 * l], pyramid.level(l).depth.depth_m.data()) << "level " << l;
    EXPECT_EQ(buffers[2 * l + 1], pyramid.level(l).points_camera.data()) << "level " << l;
  }
  EXPECT_FLOAT_EQ(pyramid.level(0).depth.at(320, 240), 0.61f);

  // A different size is rebuilt correctly, and the old size again after it.
  const CameraIntrinsics small = k.scaledToLevel(1);
  pyramid.build(DepthFrame(320, 240), small, DepthPyramidOptions());
  EXPECT_EQ(pyramid.level(2).depth.width, 80);
  EXPECT_EQ(pyramid.level(2).depth.countValid(), 0u);
  pyramid.build(depth, k, DepthPyramidOptions());
  EXPECT_EQ(pyramid.level(2).depth.width, 160);
  EXPECT_FLOAT_EQ(pyramid.level(2).depth.at(80, 60), (15.0f * 0.6f + 0.61f) / 16.0f); // the changed pixel's block
}

TEST(DepthPyramid, MapsAndCloudsHoldTheSameFloatsAndCloudsAreOptional)
{
  // A tilted plane and a disc in front of it: valid, missing and edge pixels, normals and no normals at every level.
  const CameraIntrinsics k = vgaIntrinsics();
  DepthFrame depth = discOnBackground(640, 480, 300.0, 200.0, 90.0, 0.6f, 0.9f);
  for (int v = 0; v < depth.height; ++v)
    for (int u = 0; u < depth.width; ++u)
      if (depth.at(u, v) > 0.8f)
        depth.at(u, v) = 0.9f + 0.0004f * static_cast<float>(u); // a slope behind the disc
  for (int u = 0; u < 40; ++u)
    depth.at(u, 100) = 0.0f; // a run of missing pixels
  auto same = [](float a, float b) { return (std::isnan(a) && std::isnan(b)) || a == b; };
  for (const DepthPyramidOptions& base :
       {DepthPyramidOptions::forRawDepth(), DepthPyramidOptions::forRenderedDepth()}) {
    DepthPyramid with_clouds, maps_only;
    DepthPyramidOptions options = base;
    with_clouds.build(depth, k, options);
    options.build_point_clouds = false;
    maps_only.build(depth, k, options);
    for (int l = 0; l < with_clouds.numLevels(); ++l) {
      const VertexNormalMap& maps = with_clouds.level(l).maps;
      const pcl::PointCloud<pcl::PointNormal>& cloud = with_clouds.level(l).points_camera;
      ASSERT_EQ(cloud.size(), maps.size()) << "level " << l;
      EXPECT_EQ(static_cast<int>(cloud.width), maps.width);
      EXPECT_EQ(static_cast<int>(cloud.height), maps.height);
      EXPECT_TRUE(maps_only.level(l).points_camera.empty()) << "level " << l;
      std::size_t mismatches = 0, valid = 0, with_normal = 0;
      for (std::size_t i = 0; i < maps.size(); ++i) {
        const pcl::PointNormal& point = cloud[i];
        const VertexNormalMap& other = maps_only.level(l).maps;
        mismatches += same(point.x, maps.x_m[i]) && same(point.y, maps.y_m[i]) && same(point.z, maps.z_m[i]) &&
                              same(point.normal_x, maps.normal_x[i]) && same(point.normal_y, maps.normal_y[i]) &&
                              same(point.normal_z, maps.normal_z[i]) && same(other.x_m[i], maps.x_m[i]) &&
                              same(other.z_m[i], maps.z_m[i]) && same(other.normal_x[i], maps.normal_x[i]) &&
                              same(other.normal_z[i], maps.normal_z[i])
                          ? 0
                          : 1;
        valid += std::isfinite(maps.z_m[i]) ? 1 : 0;
        with_normal += std::isfinite(maps.normal_z[i]) ? 1 : 0;
      }
      EXPECT_EQ(mismatches, 0u) << "level " << l;
      EXPECT_EQ(maps.num_valid_points, valid) << "level " << l;
      EXPECT_EQ(maps_only.level(l).maps.num_valid_points, valid) << "level " << l;
      EXPECT_GT(with_normal, valid / 2) << "level " << l;
      EXPECT_LT(with_normal, valid) << "level " << l; // edges and the missing run have none
    }
  }

  // The map overload of the cross product gives the cloud overload's floats.
  DepthPyramid pyramid;
  pyramid.build(depth, k, DepthPyramidOptions::forRenderedDepth());
  VertexNormalMap maps = pyramid.level(0).maps;
  pcl::PointCloud<pcl::PointNormal> cloud = pyramid.level(0).points_camera;
  computeCrossProductNormals(maps, 0.05f, 10.0f);
  computeCrossProductNormals(cloud, 0.05f, 10.0f);
  std::size_t mismatches = 0;
  for (std::size_t i = 0; i < maps.size(); ++i)
    mismatches += same(cloud[i].normal_x, maps.normal_x[i]) && same(cloud[i].normal_y, maps.normal_y[i]) &&
                          same(cloud[i].normal_z, maps.normal_z[i])
                      ? 0
                      : 1;
  EXPECT_EQ(mismatches, 0u);
  maps.normal_y.pop_back();
  EXPECT_THROW(computeCrossProductNormals(maps, 0.05f), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------------------- normals

class NormalAccuracy : public ::testing::Test
{
protected:
  void SetUp() override
  {
    renderer.setIntrinsics(vgaIntrinsics());
  }

  NormalErrors estimateOnPlane(NormalEstimationMethod method)
  {
    renderer.setModel(makePlaneMesh(0.3, 0.25));
    Eigen::Isometry3d camera_from_plane = Eigen::Isometry3d::Identity();
    camera_from_plane.linear() =
        Eigen::AngleAxisd(30.0 * M_PI / 180.0, Eigen::Vector3d(1.0, 1.0, 0.0).normalized()).toRotationMatrix();
    camera_from_plane.translation() = Eigen::Vector3d(0.0, 0.0, 0.8);
    const CameraPlane plane = planeOf(camera_from_plane);
    return estimate(renderer.render(camera_from_plane), method, [&](const Eigen::Vector3d&) { return plane.normal; });
  }

  NormalErrors estimateOnSphere(NormalEstimationMethod method)
  {
    // 720 x 1440 rather than 180 x 360: the facets of the coarser mesh differ from the sphere by up to 0.7 deg.
    const TriangleMesh sphere = makeSphereMesh(0.15, 720, 1440);
    facet_error_deg = maxFacetErrorDeg(sphere);
    renderer.setModel(sphere);
    const Eigen::Vector3d centre_camera(0.0, 0.0, 0.5);
    Eigen::Isometry3d camera_from_sphere = Eigen::Isometry3d::Identity();
    camera_from_sphere.translation() = centre_camera;
    return estimate(renderer.render(camera_from_sphere), method, [&](const Eigen::Vector3d& point_camera) {
      return Eigen::Vector3d((point_camera - centre_camera).normalized());
    });
  }

  NormalErrors estimate(const DepthFrame& depth, NormalEstimationMethod method,
                        const std::function<Eigen::Vector3d(const Eigen::Vector3d&)>& true_normal)
  {
    backProjectDepth(depth, vgaIntrinsics(), cloud);
    OrganizedNormalEstimation estimation;
    NormalEstimationOptions options;
    options.method = method;
    estimation.setOptions(options);
    estimation.compute(cloud);
    const NormalErrors errors = normalErrors(depth, cloud, true_normal);
    RecordProperty(std::string(toString(method)) + " max_error_deg", std::to_string(errors.maxDeg()));
    RecordProperty(std::string(toString(method)) + " p99_error_deg", std::to_string(errors.p99Deg()));
    return errors;
  }

  DepthRenderer renderer;
  pcl::PointCloud<pcl::PointNormal> cloud;
  double facet_error_deg = 0.0;
};

TEST_F(NormalAccuracy, DefaultIsCrossProduct)
{
  EXPECT_EQ(NormalEstimationOptions().method, NormalEstimationMethod::CROSS_PRODUCT);
  EXPECT_EQ(DepthPyramidOptions().normals.method, NormalEstimationMethod::CROSS_PRODUCT);
}

TEST_F(NormalAccuracy, CrossProductWithinOneDegreeOnRenderedTiltedPlane)
{
  const NormalErrors errors = estimateOnPlane(NormalEstimationMethod::CROSS_PRODUCT);
  EXPECT_GT(errors.evaluated, 100000u);
  EXPECT_EQ(errors.missing, 0u); // every pixel 3 px inside the surface has a normal
  EXPECT_LT(errors.maxDeg(), 1.0);
  EXPECT_LT(errors.p99Deg(), 1.0);
  EXPECT_LT(errors.maxDeg(), 0.05); // measured 0.002 deg: exact depth gives exact plane normals
}

TEST_F(NormalAccuracy, CrossProductWithinOneDegreeOnRenderedSphere)
{
  const NormalErrors errors = estimateOnSphere(NormalEstimationMethod::CROSS_PRODUCT);
  RecordProperty("facet_error_deg", std::to_string(facet_error_deg));
  EXPECT_LT(facet_error_deg, 0.2); // the reference is the analytic sphere, so the mesh must be that close to it
  EXPECT_GT(errors.evaluated, 75000u);
  EXPECT_EQ(errors.missing, 0u);
  EXPECT_LT(errors.maxDeg(), 1.0);
  EXPECT_LT(errors.p99Deg(), 1.0);
  EXPECT_LT(errors.maxDeg(), 0.3); // measured 0.15 deg, of which up to 0.18 can be facets
}

TEST_F(NormalAccuracy, IntegralImageAverage3DGradientWithinOneDegreeOnRenderedTiltedPlane)
{
  const NormalErrors errors = estimateOnPlane(NormalEstimationMethod::INTEGRAL_IMAGE_AVERAGE_3D_GRADIENT);
  EXPECT_GT(errors.evaluated, 100000u);
  EXPECT_EQ(errors.missing, 0u);
  EXPECT_LT(errors.maxDeg(), 1.0);
  EXPECT_LT(errors.p99Deg(), 1.0);
}

// The integral-image methods miss the 1 deg bound on the sphere (measured max 1.45 and 1.56 deg, p99 1.04 and 1.17 deg,
// all within about 12 px of the rim, where the window averages normals that turn quickly at grazing view; 0.3 to 0.4
// deg inside), and the covariance method also on the plane (max 1.95 deg near the edges, float cancellation in PCL's
// covariance of small windows). This test pins the measured values so that a regression shows; it is not a target.
TEST_F(NormalAccuracy, IntegralImageMethodsOnRenderedSphereAsMeasured)
{
  for (const NormalEstimationMethod method : {NormalEstimationMethod::INTEGRAL_IMAGE_COVARIANCE,
                                              NormalEstimationMethod::INTEGRAL_IMAGE_AVERAGE_3D_GRADIENT}) {
    const NormalErrors errors = estimateOnSphere(method);
    EXPECT_GT(errors.evaluated, 75000u) << toString(method);
    EXPECT_LT(errors.maxDeg(), 2.0) << toString(method);
    EXPECT_LT(errors.p99Deg(), 1.5) << toString(method);
  }
}

TEST_F(NormalAccuracy, EveryMethodGivesUnitNormalsFacingTheCameraAndNaNWithoutDepth)
{
  for (const NormalEstimationMethod method :
       {NormalEstimationMethod::CROSS_PRODUCT, NormalEstimationMethod::INTEGRAL_IMAGE_COVARIANCE,
        NormalEstimationMethod::INTEGRAL_IMAGE_AVERAGE_3D_GRADIENT}) {
    estimateOnSphere(method);
    std::size_t with_normal = 0;
    for (const pcl::PointNormal& point : cloud) {
      if (!std::isfinite(point.z)) {
        ASSERT_FALSE(std::isfinite(point.normal_x)) << toString(method);
        continue;
      }
      if (!std::isfinite(point.normal_x))
        continue;
      ++with_normal;
      ASSERT_NEAR(point.getNormalVector3fMap().norm(), 1.0f, 1e-5f) << toString(method);
      ASSERT_LT(point.getNormalVector3fMap().dot(point.getVector3fMap()), 0.0f) << toString(method);
    }
    EXPECT_GT(with_normal, 80000u) << toString(method);
  }
}

TEST(NormalEstimation, NoNormalsAcrossASilhouette)
{
  // Foreground disc at 0.5 m on a background at 1.0 m: a jump of 100 % of the depth.
  const DepthFrame depth = discOnBackground(640, 480, 320.4, 239.6, 90.3, 0.5f, 1.0f);
  for (const NormalEstimationMethod method :
       {NormalEstimationMethod::CROSS_PRODUCT, NormalEstimationMethod::INTEGRAL_IMAGE_COVARIANCE,
        NormalEstimationMethod::INTEGRAL_IMAGE_AVERAGE_3D_GRADIENT}) {
    DepthPyramidOptions options;
    options.normals.method = method;
    DepthPyramid pyramid;
    pyramid.build(depth, vgaIntrinsics(), options);
    for (int l = 0; l < pyramid.numLevels(); ++l) {
      const DepthPyramidLevel& level = pyramid.level(l);
      int next_to_jump = 0, produced_next_to_jump = 0, away_without_normal = 0;
      for (int v = 1; v + 1 < level.depth.height; ++v)
        for (int u = 1; u + 1 < level.depth.width; ++u) {
          const float centre_m = level.depth.at(u, v);
          bool adjacent = false;
          for (const auto& offset : {std::pair<int, int>{-1, 0}, {1, 0}, {0, -1}, {0, 1}})
            adjacent = adjacent || std::abs(level.depth.at(u + offset.first, v + offset.second) - centre_m) > 0.1f;
          const bool has_normal = std::isfinite(level.points_camera.at(u, v).normal_x);
          if (adjacent) {
            ++next_to_jump;
            produced_next_to_jump += has_normal ? 1 : 0;
          }
          // Not over-eager: the cross product keeps every pixel 2 px from the edge and the image border.
          if (method == NormalEstimationMethod::CROSS_PRODUCT && !has_normal && farFromInvalid(level.depth, u, v, 1)) {
            bool near_jump = false;
            for (int dv = -1; dv <= 1; ++dv)
              for (int du = -1; du <= 1; ++du)
                near_jump = near_jump || std::abs(level.depth.at(u + du, v + dv) - centre_m) > 0.1f;
            away_without_normal += near_jump ? 0 : 1;
          }
        }
      EXPECT_GT(next_to_jump, 100) << toString(method) << " level " << l;
      EXPECT_EQ(produced_next_to_jump, 0) << toString(method) << " level " << l;
      EXPECT_EQ(away_without_normal, 0) << toString(method) << " level " << l;
    }
  }
}

TEST(NormalEstimation, NoNormalOnEitherSideOfACrease)
{
  // A rendered box seen across one vertical edge: the pixels whose central differences straddle the crease get no
  // normal, their neighbours one pixel further keep exact ones.
  DepthRenderer renderer;
  const CameraIntrinsics k = vgaIntrinsics();
  renderer.setIntrinsics(k);
  renderer.setModel(makeBoxMesh(Eigen::Vector3d(-0.1, -0.1, -0.1), Eigen::Vector3d(0.1, 0.1, 0.1)));
  Eigen::Isometry3d camera_from_box = Eigen::Isometry3d::Identity();
  camera_from_box.linear() = Eigen::AngleAxisd(M_PI / 4.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
  camera_from_box.translation() = Eigen::Vector3d(0.0, 0.0, 0.8);
  pcl::PointCloud<pcl::PointNormal> cloud;
  backProjectDepth(renderer.render(camera_from_box), k, cloud);
  computeCrossProductNormals(cloud, NormalEstimationOptions().max_depth_jump_ratio,
                             DepthPyramidOptions::forRenderedDepth().normals.max_crease_angle_deg);
  // The vertical edge nearest to the camera projects to the principal point column.
  const int v = static_cast<int>(k.cy);
  const int edge_u = static_cast<int>(std::lround(k.cx));
  int cut = 0;
  for (int u = edge_u - 3; u <= edge_u + 3; ++u)
    cut += std::isfinite(cloud.at(u, v).normal_x) ? 0 : 1;
  EXPECT_GE(cut, 1);
  EXPECT_LE(cut, 3);
  for (const int u : {edge_u - 5, edge_u + 5}) {
    const Eigen::Vector3f n = cloud.at(u, v).getNormalVector3fMap();
    ASSERT_TRUE(n.allFinite()) << u;
    // Faces of the box rotated by 45 deg about y: normals (-+sin 45, 0, -cos 45) in the camera frame.
    EXPECT_NEAR(std::abs(n.x()), std::sqrt(0.5f), 1e-3f);
    EXPECT_NEAR(n.z(), -std::sqrt(0.5f), 1e-3f);
  }
}

TEST(NormalEstimation, DepthJumpThresholdScalesWithDepth)
{
  // Two flat half-planes 4 cm apart: a silhouette at 0.5 m (8 % of the depth), a 4 % step at 1 m. With the default
  // ratio of 5 % the first is cut and the second is a (steep) surface.
  for (const float near_m : {0.5f, 1.0f}) {
    DepthFrame depth(80, 60);
    for (int v = 0; v < 60; ++v)
      for (int u = 0; u < 80; ++u)
        depth.at(u, v) = u < 32 ? near_m : near_m + 0.04f;
    pcl::PointCloud<pcl::PointNormal> cloud;
    CameraIntrinsics k = vgaIntrinsics().scaledToLevel(3);
    backProjectDepth(depth, k, cloud);
    computeCrossProductNormals(cloud, NormalEstimationOptions().max_depth_jump_ratio); // no crease test by default
    const bool left_cut = !std::isfinite(cloud.at(31, 30).normal_x);
    const bool right_cut = !std::isfinite(cloud.at(32, 30).normal_x);
    EXPECT_EQ(left_cut, near_m == 0.5f) << "step at " << near_m << " m";
    EXPECT_EQ(right_cut, near_m == 0.5f) << "step at " << near_m << " m";
    EXPECT_TRUE(std::isfinite(cloud.at(20, 30).normal_x));
  }
}

// ---------------------------------------------------------------------------------------------------------- filters

class RawDepthFilters : public ::testing::Test
{
protected:
  void SetUp() override
  {
    renderer.setIntrinsics(vgaIntrinsics());
    renderer.setModel(makePlaneMesh(0.3, 0.25));
    camera_from_plane = tiltedPose(25.0, 20.0, 0.8);
    ideal = renderer.render(camera_from_plane);
  }

  DepthRenderer renderer;
  Eigen::Isometry3d camera_from_plane;
  DepthFrame ideal;
};

TEST_F(RawDepthFilters, BilateralKeepsNaNExactlyAndReducesNoise)
{
  std::mt19937 generator(42);
  std::normal_distribution<float> noise(0.0f, 0.002f);
  std::uniform_real_distribution<float> uniform(0.0f, 1.0f);
  DepthFrame noisy = ideal;
  for (float& depth_m : noisy.depth_m)
    if (std::isfinite(depth_m))
      depth_m = uniform(generator) < 0.03f ? kNaN : depth_m + noise(generator); // 3 % holes, as in raw frames
  DepthFrame filtered;
  const int radius_px = 5;
  bilateralFilterDepth(noisy, filtered, 3.0f, 0.01f, radius_px);
  ASSERT_EQ(filtered.width, noisy.width);
  ASSERT_EQ(filtered.height, noisy.height);

  int nan_changed = 0;
  double sum_sq_before = 0.0, sum_sq_after = 0.0;
  int compared = 0;
  for (int v = 0; v < noisy.height; ++v)
    for (int u = 0; u < noisy.width; ++u) {
      nan_changed += std::isfinite(noisy.at(u, v)) != std::isfinite(filtered.at(u, v)) ? 1 : 0;
      // Away from the plane's silhouette, where a window sees only the plane (holes inside it are fine).
      if (!std::isfinite(noisy.at(u, v)) || !farFromInvalid(ideal, u, v, radius_px))
        continue;
      ++compared;
      sum_sq_before += std::pow(noisy.at(u, v) - ideal.at(u, v), 2);
      sum_sq_after += std::pow(filtered.at(u, v) - ideal.at(u, v), 2);
    }
  EXPECT_EQ(nan_changed, 0);
  ASSERT_GT(compared, 100000);
  const double std_before_m = std::sqrt(sum_sq_before / compared);
  const double std_after_m = std::sqrt(sum_sq_after / compared);
  EXPECT_NEAR(std_before_m, 0.002, 0.0001);
  // A Gaussian of sigma 3 px over 11 x 11 averages about 50 independent samples (factor 7); the depth weights,
  // near 1 for 2 mm noise against 10 mm, barely reduce that. Measured factor: 6.8.
  EXPECT_GT(std_before_m / std_after_m, 6.0);
  RecordProperty("bilateral_noise_reduction_factor", std::to_string(std_before_m / std_after_m));
}

TEST_F(RawDepthFilters, BilateralKeepsADepthStepSharp)
{
  const DepthFrame step = discOnBackground(160, 120, 80.3, 60.2, 30.5, 0.5f, 1.0f);
  DepthFrame filtered;
  bilateralFilterDepth(step, filtered, 4.5f, 0.03f, 6); // KinectFusion's parameters
  for (std::size_t i = 0; i < step.depth_m.size(); ++i)
    ASSERT_NEAR(filtered.depth_m[i], step.depth_m[i], 1e-5f) << "pixel " << i;
  DepthFrame same = step;
  EXPECT_THROW(bilateralFilterDepth(same, same, 1.0f, 0.01f, 2), std::invalid_argument);
}

// Documents why the filter above is not pcl::FastBilateralFilter: PCL replaces missing depths by the frame's maximum,
// filters them in, and returns them as finite depths.
TEST_F(RawDepthFilters, PclFastBilateralFilterDoesNotPreserveNaN)
{
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>(64, 48));
  for (int v = 0; v < 48; ++v)
    for (int u = 0; u < 64; ++u) {
      pcl::PointXYZ& point = cloud->at(u, v);
      point.x = (u - 32) * 0.002f;
      point.y = (v - 24) * 0.002f;
      point.z = (u / 8 + v / 8) % 3 == 0 ? kNaN : 1.0f + 0.01f * static_cast<float>(u % 5);
    }
  pcl::FastBilateralFilter<pcl::PointXYZ> filter;
  filter.setInputCloud(cloud);
  filter.setSigmaS(3.0f);
  filter.setSigmaR(0.01f);
  pcl::PointCloud<pcl::PointXYZ> output;
  filter.filter(output);
  int nan_in = 0, nan_kept = 0;
  for (std::size_t i = 0; i < cloud->size(); ++i)
    if (!std::isfinite((*cloud)[i].z)) {
      ++nan_in;
      nan_kept += std::isfinite(output[i].z) ? 0 : 1;
    }
  ASSERT_GT(nan_in, 100);
  EXPECT_LT(nan_kept, nan_in); // measured: none of 1024 kept; if PCL ever keeps them all, reconsider using it
  RecordProperty("nan_in", nan_in);
  RecordProperty("nan_kept", nan_kept);
}

TEST_F(RawDepthFilters, UndistortionRecoversTheIdealRender)
{
  CameraIntrinsics k = vgaIntrinsics();
  k.distortion.k1 = -0.15; // of the order of a Kinect v1 IR camera: about 25 px of barrel at the corners
  k.distortion.k2 = 0.05;
  k.distortion.p1 = 0.001;
  k.distortion.p2 = -0.0015;
  // A plane large enough to reach the corners, where the distortion is largest.
  const double half_x_m = 0.45, half_y_m = 0.35;
  renderer.setModel(makePlaneMesh(half_x_m, half_y_m));
  const DepthFrame ideal_large = renderer.render(camera_from_plane);
  const CameraPlane plane = planeOf(camera_from_plane);
  const Eigen::Isometry3d plane_from_camera = camera_from_plane.inverse();

  // What the distorted camera delivers: raw pixel (u, v) saw the ideal ray undistort(x_d). Computed analytically so
  // that the raw frame has no resampling error of its own.
  DepthFrame raw(k.width, k.height);
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u) {
      const Eigen::Vector2d ideal_xy = k.distortion.undistort(Eigen::Vector2d((u - k.cx) / k.fx, (v - k.cy) / k.fy));
      const double z = plane.depthAlongRay(ideal_xy);
      const Eigen::Vector3d on_plane = plane_from_camera * Eigen::Vector3d(ideal_xy.x() * z, ideal_xy.y() * z, z);
      if (std::abs(on_plane.x()) <= half_x_m && std::abs(on_plane.y()) <= half_y_m)
        raw.at(u, v) = static_cast<float>(z);
    }

  DepthUndistorter undistorter(k);
  DepthFrame undistorted;
  undistorter.undistort(raw, undistorted);
  std::vector<double> errors_m, errors_without_m;
  int coverage_far_from_edge_differs = 0, beyond_half_pixel = 0;
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u) {
      const bool inside = farFromInvalid(ideal_large, u, v, 2);
      const bool outside = farFromValid(ideal_large, u, v, 2);
      const float got_m = undistorted.at(u, v);
      if ((inside && !std::isfinite(got_m)) || (outside && std::isfinite(got_m)))
        ++coverage_far_from_edge_differs;
      if (!inside || !std::isfinite(got_m))
        continue;
      const double error_m = std::abs(got_m - ideal_large.at(u, v));
      errors_m.push_back(error_m);
      if (std::isfinite(raw.at(u, v)))
        errors_without_m.push_back(std::abs(raw.at(u, v) - ideal_large.at(u, v)));
      // Nearest neighbour: the sample comes from at most half a raw pixel away along each raw axis. Mapped back into
      // the ideal image by the inverse Jacobian of the distortion (which magnifies in the corners, where the barrel
      // compresses), that bounds the error by the depth gradient; 5 % and 2 um of slack for the curvature and the
      // float depths.
      const Eigen::Vector2d gradient_m_per_px(0.5 * (ideal_large.at(u + 1, v) - ideal_large.at(u - 1, v)),
                                              0.5 * (ideal_large.at(u, v + 1) - ideal_large.at(u, v - 1)));
      const Eigen::Matrix2d raw_from_ideal = distortionJacobianPx(k, u, v);
      const Eigen::RowVector2d error_per_raw_px = gradient_m_per_px.transpose() * raw_from_ideal.inverse();
      const double bound_m = 0.5 * (std::abs(error_per_raw_px.x()) + std::abs(error_per_raw_px.y()));
      beyond_half_pixel += error_m > 1.05 * bound_m + 2e-6 ? 1 : 0;
    }
  ASSERT_GT(errors_m.size(), 200000u);
  EXPECT_EQ(coverage_far_from_edge_differs, 0);
  EXPECT_EQ(beyond_half_pixel, 0);
  // Measured: median 0.16 mm (the plane's depth changes by about 0.6 mm per pixel, and half a pixel of rounding
  // in each axis leaves a quarter of that typically); without undistortion the median is 1.4 mm and the corners are
  // off by centimetres.
  const double median_m = percentile(errors_m, 0.5);
  EXPECT_LT(median_m, 0.25e-3);
  EXPECT_GT(percentile(errors_without_m, 0.5), 4.0 * median_m);
  RecordProperty("undistortion_median_error_mm", std::to_string(median_m * 1000.0));
  RecordProperty("no_undistortion_median_error_mm", std::to_string(percentile(errors_without_m, 0.5) * 1000.0));
}

TEST_F(RawDepthFilters, ZeroDistortionIsTheIdentity)
{
  DepthFrame with_holes = ideal;
  with_holes.at(300, 200) = kNaN;
  DepthFrame undistorted;
  undistortDepth(with_holes, vgaIntrinsics(), undistorted);
  ASSERT_EQ(undistorted.depth_m.size(), with_holes.depth_m.size());
  for (std::size_t i = 0; i < with_holes.depth_m.size(); ++i) {
    const float expected = with_holes.depth_m[i];
    if (std::isnan(expected))
      ASSERT_TRUE(std::isnan(undistorted.depth_m[i])) << "pixel " << i;
    else
      ASSERT_EQ(undistorted.depth_m[i], expected) << "pixel " << i;
  }
  DepthUndistorter not_set;
  EXPECT_THROW(not_set.undistort(with_holes, undistorted), std::invalid_argument);
  EXPECT_THROW(DepthUndistorter(vgaIntrinsics()).undistort(DepthFrame(320, 240), undistorted), std::invalid_argument);
}
