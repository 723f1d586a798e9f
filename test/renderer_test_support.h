#pragma once

// Shared by the renderer tests: the test camera and the analytic ray caster both backends are checked against, so that
// the backends are held to one definition of the expected image.

#include <pcl/cad_tracking/camera/camera_intrinsics.h>
#include <pcl/cad_tracking/depth/depth_frame.h>
#include <pcl/cad_tracking/model/mesh_primitives.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

namespace pcl {
namespace cad_tracking {
namespace test {

inline CameraIntrinsics
testIntrinsics()
{
  CameraIntrinsics intrinsics;
  intrinsics.fx = 525.0;
  intrinsics.fy = 560.0; // fx != fy on purpose
  intrinsics.cx = 331.3; // off-centre on purpose
  intrinsics.cy = 228.7;
  intrinsics.width = 640;
  intrinsics.height = 480;
  return intrinsics;
}

inline Eigen::Vector3d
pixelRay(const CameraIntrinsics& k, int u, int v)
{
  return {(u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0};
}

/** Analytic depth (z) of the ray through pixel (u, v) hitting the box [min, max] given in the model frame, or nullopt.
 */
inline std::optional<double>
analyticBoxDepth(const CameraIntrinsics& k, const Eigen::Isometry3d& camera_from_model, const Eigen::Vector3d& min_m,
                 const Eigen::Vector3d& max_m, int u, int v)
{
  const Eigen::Isometry3d model_from_camera = camera_from_model.inverse();
  const Eigen::Vector3d origin = model_from_camera.translation();
  const Eigen::Vector3d direction = model_from_camera.linear() * pixelRay(k, u, v); // z-component 1 in camera
  double t_near = -std::numeric_limits<double>::infinity();
  double t_far = std::numeric_limits<double>::infinity();
  for (int axis = 0; axis < 3; ++axis) {
    if (std::abs(direction[axis]) < 1e-15) {
      if (origin[axis] < min_m[axis] || origin[axis] > max_m[axis])
        return std::nullopt;
      continue;
    }
    double t0 = (min_m[axis] - origin[axis]) / direction[axis];
    double t1 = (max_m[axis] - origin[axis]) / direction[axis];
    if (t0 > t1)
      std::swap(t0, t1);
    t_near = std::max(t_near, t0);
    t_far = std::min(t_far, t1);
  }
  if (t_near > t_far || t_near <= 0.0)
    return std::nullopt;
  return t_near; // the ray's camera z grows by 1 per unit t
}

/** Rendered box vs ray casting: depth at pixels whose 3x3 neighbourhood hits the box, and coverage everywhere. */
struct BoxComparison
{
  int interior_checked = 0;      ///< pixels whose 3x3 neighbourhood is on the box
  int missing_interior = 0;      ///< of those, pixels the renderer left empty
  int silhouette_mismatches = 0; ///< coverage differences within 1 px of the analytic silhouette (allowed)
  int far_mismatches = 0;        ///< coverage differences farther from it (a camera-model error)
  double max_error_m = 0.0;      ///< max |rendered - analytic| over the interior pixels
};

inline BoxComparison
compareWithRayCastBox(const CameraIntrinsics& k, const Eigen::Isometry3d& camera_from_model,
                      const Eigen::Vector3d& min_m, const Eigen::Vector3d& max_m, const DepthFrame& depth)
{
  BoxComparison result;
  for (int v = 1; v + 1 < k.height; ++v)
    for (int u = 1; u + 1 < k.width; ++u) {
      const std::optional<double> expected = analyticBoxDepth(k, camera_from_model, min_m, max_m, u, v);
      const bool rendered = std::isfinite(depth.at(u, v));
      bool neighbourhood_hit = true, neighbourhood_miss = true;
      for (int dv = -1; dv <= 1; ++dv)
        for (int du = -1; du <= 1; ++du) {
          const bool hit = analyticBoxDepth(k, camera_from_model, min_m, max_m, u + du, v + dv).has_value();
          neighbourhood_hit = neighbourhood_hit && hit;
          neighbourhood_miss = neighbourhood_miss && !hit;
        }
      if (rendered != expected.has_value()) {
        if (neighbourhood_hit || neighbourhood_miss)
          ++result.far_mismatches;
        else
          ++result.silhouette_mismatches;
      }
      if (!neighbourhood_hit)
        continue;
      ++result.interior_checked;
      if (!rendered) {
        ++result.missing_interior;
        continue;
      }
      // Exact on each face and across creases alike, so no interior pixel is excluded.
      result.max_error_m = std::max(result.max_error_m, std::abs(depth.at(u, v) - *expected));
    }
  return result;
}

/** Shifting the principal point by whole pixels shifts the rendered image by the same pixels, exactly in coverage and
 * to `max_difference_m` in depth (a tilted box at 0.5 m, compared away from the image border). */
inline void
expectPrincipalPointShiftIsAnImageShift(DepthRenderer& renderer, double max_difference_m)
{
  CameraIntrinsics k = testIntrinsics();
  renderer.setModel(makeBoxMesh(Eigen::Vector3d(-0.05, -0.04, -0.03), Eigen::Vector3d(0.05, 0.04, 0.03)));
  Eigen::Isometry3d camera_from_model = Eigen::Isometry3d::Identity();
  camera_from_model.linear() = Eigen::AngleAxisd(0.4, Eigen::Vector3d(0.3, 1.0, 0.2).normalized()).toRotationMatrix();
  camera_from_model.translation() = Eigen::Vector3d(0.0, 0.0, 0.5);
  renderer.setIntrinsics(k);
  const DepthFrame reference = renderer.render(camera_from_model);
  const int shift_u = 17, shift_v = -9;
  k.cx += shift_u;
  k.cy += shift_v;
  renderer.setIntrinsics(k);
  const DepthFrame shifted = renderer.render(camera_from_model);
  int compared = 0, coverage_differences = 0;
  double largest_difference_m = 0.0;
  for (int v = 20; v < k.height - 20; ++v)
    for (int u = 20; u < k.width - 20; ++u) {
      const float a = reference.at(u, v);
      const float b = shifted.at(u + shift_u, v + shift_v);
      if (std::isfinite(a) != std::isfinite(b)) {
        ++coverage_differences;
        continue;
      }
      if (std::isfinite(a)) {
        largest_difference_m = std::max(largest_difference_m, static_cast<double>(std::abs(a - b)));
        ++compared;
      }
    }
  EXPECT_GT(compared, 5000);
  EXPECT_LT(largest_difference_m, max_difference_m);
  EXPECT_EQ(coverage_differences, 0); // an integer shift of the principal point is an exact image shift
}

} // namespace test
} // namespace cad_tracking
} // namespace pcl
