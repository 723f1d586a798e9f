#include <pcl/cad_tracking/initialization/support_plane.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/ransac.h>
#include <pcl/sample_consensus/sac_model_plane.h>

#include "../common/text_parsing.h"

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace pcl {
namespace cad_tracking {

namespace {

constexpr const char* kWho = "findSupportPlane";

void
checkOptions(const SupportPlaneSearchOptions& options)
{
  if (options.pixel_step < 1 || options.pixel_step > 64)
    throw std::invalid_argument(std::string(kWho) + ": pixel_step must be 1 to 64, not " +
                                std::to_string(options.pixel_step));
  if (!(options.distance_threshold_m > 0.0 && options.distance_threshold_m <= 0.2))
    throw std::invalid_argument(std::string(kWho) + ": distance_threshold_m must be in (0, 0.2] m");
  if (options.max_iterations < 1 || options.max_iterations > 1000000)
    throw std::invalid_argument(std::string(kWho) + ": max_iterations must be 1 to 1000000");
  if (!(options.min_inlier_fraction > 0.0 && options.min_inlier_fraction <= 1.0))
    throw std::invalid_argument(std::string(kWho) + ": min_inlier_fraction must be in (0, 1]");
  if (!(options.max_depth_m > 0.0 && std::isfinite(options.max_depth_m)))
    throw std::invalid_argument(std::string(kWho) + ": max_depth_m must be positive and finite");
}

} // namespace

Eigen::Vector4d
normalizedPlane(const Eigen::Vector4d& plane)
{
  if (!plane.allFinite())
    throw std::invalid_argument("a plane needs four finite numbers A,B,C,D");
  const double normal_length = plane.head<3>().norm();
  if (!(normal_length > 1e-9))
    throw std::invalid_argument("a plane's normal (A,B,C) must not be zero");
  Eigen::Vector4d normalized = plane / normal_length;
  if (normalized[3] < 0.0)
    normalized = -normalized;
  return normalized;
}

Eigen::Vector4d
parsePlaneText(const std::string& text, const std::string& what)
{
  const std::vector<double> values = detail::parseNumberList(text, what);
  if (values.size() != 4)
    throw std::invalid_argument(what + ": expected 4 numbers A,B,C,D (A x + B y + C z + D = 0, camera frame, "
                                       "metres), got " +
                                std::to_string(values.size()));
  try {
    return normalizedPlane(Eigen::Vector4d(values[0], values[1], values[2], values[3]));
  } catch (const std::invalid_argument& error) {
    throw std::invalid_argument(what + ": " + error.what());
  }
}

Eigen::Vector4d
transformPlane(const Eigen::Vector4d& plane_old, const Eigen::Matrix4d& new_from_old)
{
  // A point p_new = R p_old + t lies on the plane iff n . p_old + d = 0, i.e. (R n) . p_new + d - (R n) . t = 0.
  const Eigen::Matrix3d rotation = new_from_old.topLeftCorner<3, 3>();
  const Eigen::Vector3d translation = new_from_old.topRightCorner<3, 1>();
  const Eigen::Vector3d normal = rotation * plane_old.head<3>();
  Eigen::Vector4d plane_new;
  plane_new << normal, plane_old[3] - normal.dot(translation);
  return plane_new;
}

SupportPlaneResult
findSupportPlane(const DepthFrame& depth, const CameraIntrinsics& intrinsics, const ObjectIdImage* explained,
                 const SupportPlaneSearchOptions& options)
{
  intrinsics.validate(std::string(kWho) + " intrinsics");
  checkOptions(options);
  if (depth.width != intrinsics.width || depth.height != intrinsics.height ||
      depth.depth_m.size() != static_cast<std::size_t>(depth.width) * static_cast<std::size_t>(depth.height))
    throw std::invalid_argument(std::string(kWho) + ": the frame is " + std::to_string(depth.width) + " x " +
                                std::to_string(depth.height) + ", the intrinsics " + std::to_string(intrinsics.width) +
                                " x " + std::to_string(intrinsics.height));
  if (explained != nullptr && explained->id.size() != depth.depth_m.size())
    throw std::invalid_argument(std::string(kWho) + ": the explained-pixel image is " +
                                std::to_string(explained->width) + " x " + std::to_string(explained->height) +
                                ", the frame " + std::to_string(depth.width) + " x " + std::to_string(depth.height));

  SupportPlaneResult result;
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  for (int v = 0; v < depth.height; v += options.pixel_step)
    for (int u = 0; u < depth.width; u += options.pixel_step) {
      const std::size_t i = static_cast<std::size_t>(v) * static_cast<std::size_t>(depth.width) +
                            static_cast<std::size_t>(u);
      const float z = depth.depth_m[i];
      if (!(z > 0.0f) || !(z <= options.max_depth_m))
        continue;
      if (explained != nullptr && explained->id[i] != ObjectIdImage::kNone)
        continue;
      cloud->push_back(pcl::PointXYZ(static_cast<float>((u - intrinsics.cx) * z / intrinsics.fx),
                                     static_cast<float>((v - intrinsics.cy) * z / intrinsics.fy), z));
    }
  result.candidate_points = cloud->size();
  if (cloud->size() < 3) {
    result.reason = "fewer than 3 valid depth points to fit a plane to";
    return result;
  }
  // random = false: PCL seeds its sampler with a fixed value, so that a frame always gives the same plane.
  pcl::SampleConsensusModelPlane<pcl::PointXYZ>::Ptr model(
      new pcl::SampleConsensusModelPlane<pcl::PointXYZ>(cloud, false));
  pcl::RandomSampleConsensus<pcl::PointXYZ> ransac(model, options.distance_threshold_m);
  ransac.setMaxIterations(options.max_iterations);
  ransac.setNumberOfThreads(1); // the same plane whatever the machine: the draws are not split between threads
  if (!ransac.computeModel()) {
    result.reason = "RANSAC found no plane among " + std::to_string(cloud->size()) + " points";
    return result;
  }
  pcl::Indices inliers;
  ransac.getInliers(inliers);
  Eigen::VectorXf coefficients, refined;
  ransac.getModelCoefficients(coefficients);
  model->optimizeModelCoefficients(inliers, coefficients, refined);
  if (refined.size() == 4 && refined.allFinite())
    coefficients = refined;
  if (coefficients.size() != 4 || !coefficients.allFinite() || !(coefficients.head<3>().norm() > 0.5f)) {
    result.reason = "RANSAC's plane is degenerate";
    return result;
  }
  const Eigen::Vector4d plane = normalizedPlane(coefficients.cast<double>());
  // Inliers and RMS against the refined plane, which is what the tracker will use.
  double sum_sq = 0.0;
  std::size_t count = 0;
  for (const pcl::PointXYZ& p : cloud->points) {
    const double distance = plane.head<3>().dot(p.getVector3fMap().cast<double>()) + plane[3];
    if (std::abs(distance) <= options.distance_threshold_m) {
      sum_sq += distance * distance;
      ++count;
    }
  }
  result.plane_camera = plane;
  result.inliers = count;
  result.rms_m = count > 0 ? std::sqrt(sum_sq / static_cast<double>(count)) : 0.0;
  const double fraction = static_cast<double>(count) / static_cast<double>(cloud->size());
  if (fraction < options.min_inlier_fraction) {
    result.reason = "the largest plane holds " + std::to_string(static_cast<int>(100.0 * fraction)) +
                    " % of the points, fewer than the " +
                    std::to_string(static_cast<int>(100.0 * options.min_inlier_fraction)) + " % a support plane needs";
    return result;
  }
  result.found = true;
  return result;
}

} // namespace cad_tracking
} // namespace pcl
