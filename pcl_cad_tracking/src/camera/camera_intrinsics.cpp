#include <pcl/cad_tracking/camera/camera_intrinsics.h>

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace pcl {
namespace cad_tracking {

Eigen::Vector2d
BrownConradyDistortion::distort(const Eigen::Vector2d& undistorted_xy) const
{
  const double x = undistorted_xy.x();
  const double y = undistorted_xy.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  return {x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
          y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y};
}

Eigen::Vector2d
BrownConradyDistortion::undistort(const Eigen::Vector2d& distorted_xy) const
{
  if (isZero())
    return distorted_xy;
  // Fixed-point iteration x <- x + (target - distort(x)); 20 steps reach 1e-12 for |k| r^2 < 0.3.
  Eigen::Vector2d xy = distorted_xy;
  for (int i = 0; i < 20; ++i)
    xy += distorted_xy - distort(xy);
  return xy;
}

void
CameraIntrinsics::validate(const std::string& what) const
{
  validate(what.c_str());
}

void
CameraIntrinsics::validate(const char* what) const
{
  // Checked before any string is built: the per-frame callers must not allocate when all is well.
  const bool valid = std::isfinite(fx) && std::isfinite(fy) && std::isfinite(cx) && std::isfinite(cy) && fx > 0.0 &&
                     fy > 0.0 && width > 0 && height > 0 && width <= 16384 && height <= 16384 && cx >= -width &&
                     cx <= 2.0 * width && cy >= -height && cy <= 2.0 * height && depth_scale_m_per_unit > 0.0 &&
                     std::isfinite(depth_scale_m_per_unit);
  if (valid)
    return;
  std::ostringstream problem;
  const bool finite = std::isfinite(fx) && std::isfinite(fy) && std::isfinite(cx) && std::isfinite(cy);
  if (!finite)
    problem << "focal lengths and principal point must be finite";
  else if (fx <= 0.0 || fy <= 0.0)
    problem << "focal lengths must be positive (fx = " << fx << ", fy = " << fy << ")";
  else if (width <= 0 || height <= 0 || width > 16384 || height > 16384)
    problem << "image size must be between 1 and 16384 pixels per side (got " << width << " x " << height << ")";
  else if (cx < -width || cx > 2.0 * width || cy < -height || cy > 2.0 * height)
    problem << "principal point (" << cx << ", " << cy << ") is far outside the " << width << " x " << height
            << " image";
  else if (!(depth_scale_m_per_unit > 0.0) || !std::isfinite(depth_scale_m_per_unit))
    problem << "depth scale must be positive (got " << depth_scale_m_per_unit << " m per unit)";
  const std::string text = problem.str();
  if (!text.empty())
    throw std::invalid_argument(std::string(what) + ": " + text);
}

CameraIntrinsics
CameraIntrinsics::scaledToLevel(int level) const
{
  if (level < 0 || level > 15)
    throw std::invalid_argument("CameraIntrinsics::scaledToLevel: level must be in [0, 15], got " +
                                std::to_string(level));
  const double scale = 1.0 / static_cast<double>(1 << level);
  CameraIntrinsics scaled = *this;
  scaled.fx = fx * scale;
  scaled.fy = fy * scale;
  scaled.cx = (cx + 0.5) * scale - 0.5;
  scaled.cy = (cy + 0.5) * scale - 0.5;
  scaled.width = width >> level;
  scaled.height = height >> level;
  return scaled;
}

Eigen::Matrix3d
CameraIntrinsics::matrix() const
{
  Eigen::Matrix3d k = Eigen::Matrix3d::Identity();
  k(0, 0) = fx;
  k(1, 1) = fy;
  k(0, 2) = cx;
  k(1, 2) = cy;
  return k;
}

} // namespace cad_tracking
} // namespace pcl
