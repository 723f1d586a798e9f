#pragma once

#include <Eigen/Core>

#include <string>

namespace pcl {
namespace cad_tracking {

/** \brief Brown-Conrady lens distortion, OpenCV's ordering and meaning (k1, k2, p1, p2, k3).
 *
 * The coefficients map undistorted normalized coordinates (x, y) to distorted ones:
 * r^2 = x^2 + y^2, x_d = x (1 + k1 r^2 + k2 r^4 + k3 r^6) + 2 p1 x y + p2 (r^2 + 2 x^2), and
 * y_d = y (1 + k1 r^2 + k2 r^4 + k3 r^6) + p1 (r^2 + 2 y^2) + 2 p2 x y.
 */
struct BrownConradyDistortion
{
  double k1 = 0.0;
  double k2 = 0.0;
  double p1 = 0.0;
  double p2 = 0.0;
  double k3 = 0.0;

  /** \brief True when every coefficient is exactly zero. */
  bool isZero() const
  {
    return k1 == 0.0 && k2 == 0.0 && p1 == 0.0 && p2 == 0.0 && k3 == 0.0;
  }

  /** \brief Applies the model to undistorted normalized coordinates. */
  Eigen::Vector2d distort(const Eigen::Vector2d& undistorted_xy) const;

  /** \brief Inverts distort() by fixed-point iteration (converges for the mild distortion of depth sensors). */
  Eigen::Vector2d undistort(const Eigen::Vector2d& distorted_xy) const;
};

/** \brief Pinhole intrinsics of a depth camera.
 *
 * Pixel-centre convention (used by the renderer, back-projection and every reader in this project): the centre of
 * pixel column u lies at image coordinate x = u, the centre of row v at y = v (OpenCV, ROS `camera_info`). The pixel
 * (u, v) therefore looks along the camera-frame ray ((u - cx) / fx, (v - cy) / fy, 1), with x right, y down and z
 * forward. Calibrations made in the convention where pixel centres sit at +0.5 (OpenGL, some renderers) convert with
 * cx_ours = cx_theirs - 0.5, cy_ours = cy_theirs - 0.5.
 */
struct CameraIntrinsics
{
  double fx = 0.0; ///< focal length along x, in pixels
  double fy = 0.0; ///< focal length along y, in pixels
  double cx = 0.0; ///< principal point column, in pixels (pixel centre at integer x)
  double cy = 0.0; ///< principal point row, in pixels (pixel centre at integer y)
  int width = 0;   ///< image width, in pixels
  int height = 0;  ///< image height, in pixels
  BrownConradyDistortion distortion;
  double depth_scale_m_per_unit = 0.001; ///< metres per raw depth unit of the sensor's integer depth images

  /** \brief Throws std::invalid_argument naming the problem when the intrinsics cannot describe a camera
   * (non-positive or non-finite focal lengths, empty or huge images, principal point far outside the image).
   * \param[in] what context for the message, e.g. the file the intrinsics came from */
  void validate(const char* what = "camera intrinsics") const;
  void validate(const std::string& what) const;

  /** \brief The intrinsics of pyramid level `level` (0 = full resolution), whose pixels each cover 2^level x 2^level
   * full-resolution pixels. With pixel centres at integers, a level-l pixel u_l covers full-resolution columns
   * [2^l u_l, 2^l u_l + 2^l - 1], whose centre is 2^l u_l + (2^l - 1) / 2; hence
   * cx_l = (cx + 0.5) / 2^l - 0.5 and fx_l = fx / 2^l. Width and height are divided by 2^l, rounding down. */
  CameraIntrinsics scaledToLevel(int level) const;

  /** \brief 3x3 camera matrix K. */
  Eigen::Matrix3d matrix() const;

  /** \brief Projects a camera-frame point (metres, z forward) to image coordinates, ignoring distortion. */
  Eigen::Vector2d project(const Eigen::Vector3d& point_camera_m) const
  {
    return {fx * point_camera_m.x() / point_camera_m.z() + cx, fy * point_camera_m.y() / point_camera_m.z() + cy};
  }

  /** \brief Back-projects pixel coordinates with a depth along the optical axis (metres) to a camera-frame point. */
  Eigen::Vector3d backProject(double u, double v, double depth_m) const
  {
    return {(u - cx) / fx * depth_m, (v - cy) / fy * depth_m, depth_m};
  }
};

} // namespace cad_tracking
} // namespace pcl
