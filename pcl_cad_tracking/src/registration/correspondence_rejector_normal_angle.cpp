#include <pcl/cad_tracking/registration/correspondence_rejector_normal_angle.h>

#include "normal_angle_test.h"

#include <pcl/conversions.h>
#include <pcl/registration/correspondence_rejection_surface_normal.h>

#include <cmath>
#include <stdexcept>
#include <string>

namespace pcl {
namespace cad_tracking {

namespace {

constexpr double kPi = 3.14159265358979323846;

void
checkAngleDeg(double max_angle_deg, const char* function)
{
  if (!(max_angle_deg >= 0.0 && max_angle_deg <= 180.0))
    throw std::invalid_argument(std::string(function) + ": the angle must be in [0, 180] degrees, got " +
                                std::to_string(max_angle_deg));
}

} // namespace

CorrespondenceRejectorNormalAngle::CorrespondenceRejectorNormalAngle()
{
  rejection_name_ = "CorrespondenceRejectorNormalAngle";
  setMaximumAngleDeg(max_angle_deg_);
}

void
CorrespondenceRejectorNormalAngle::setMaximumAngleDeg(double max_angle_deg)
{
  checkAngleDeg(max_angle_deg, "CorrespondenceRejectorNormalAngle::setMaximumAngleDeg");
  max_angle_deg_ = max_angle_deg;
  min_cosine_ = std::cos(max_angle_deg * kPi / 180.0);
}

void
CorrespondenceRejectorNormalAngle::setSourceNormals(pcl::PCLPointCloud2::ConstPtr cloud2)
{
  pcl::PointCloud<pcl::Normal>::Ptr normals(new pcl::PointCloud<pcl::Normal>);
  pcl::fromPCLPointCloud2(*cloud2, *normals);
  setInputSource<pcl::Normal>(normals);
}

void
CorrespondenceRejectorNormalAngle::setTargetNormals(pcl::PCLPointCloud2::ConstPtr cloud2)
{
  pcl::PointCloud<pcl::Normal>::Ptr normals(new pcl::PointCloud<pcl::Normal>);
  pcl::fromPCLPointCloud2(*cloud2, *normals);
  setInputTarget<pcl::Normal>(normals);
}

void
CorrespondenceRejectorNormalAngle::getRemainingCorrespondences(const pcl::Correspondences& original_correspondences,
                                                               pcl::Correspondences& remaining_correspondences)
{
  // Filtering in place (original and remaining being the same vector) must work, as for PCL's rejectors.
  pcl::Correspondences kept;
  if (!source_normals_ || !target_normals_) {
    PCL_ERROR("[pcl::cad_tracking::%s::getRemainingCorrespondences] Call setInputSource() and setInputTarget() "
              "first; rejecting every pair.\n",
              getClassName().c_str());
    remaining_correspondences.clear();
    return;
  }
  kept.reserve(original_correspondences.size());
  const std::size_t source_size = source_normals_->size();
  const std::size_t target_size = target_normals_->size();
  std::size_t out_of_range = 0;
  // At 180 degrees every valid pair is kept; the inequality could fail by one rounding error.
  const bool keep_all_valid = max_angle_deg_ >= 180.0;
  for (const pcl::Correspondence& pair : original_correspondences) {
    if (pair.index_query < 0 || pair.index_match < 0 || static_cast<std::size_t>(pair.index_query) >= source_size ||
        static_cast<std::size_t>(pair.index_match) >= target_size) {
      ++out_of_range;
      continue;
    }
    const Eigen::Vector3d source_normal =
        source_normals_->normal(static_cast<std::size_t>(pair.index_query)).cast<double>();
    const Eigen::Vector3d target_normal =
        target_normals_->normal(static_cast<std::size_t>(pair.index_match)).cast<double>();
    if (!source_normal.allFinite() || !target_normal.allFinite())
      continue;
    const double squared_length_product = source_normal.squaredNorm() * target_normal.squaredNorm();
    if (!(squared_length_product > 0.0))
      continue;
    if (keep_all_valid || detail::withinNormalAngle(source_normal.dot(target_normal), squared_length_product,
                                                    min_cosine_, min_cosine_ * min_cosine_))
      kept.push_back(pair);
  }
  if (out_of_range > 0)
    PCL_ERROR("[pcl::cad_tracking::%s::getRemainingCorrespondences] %zu pairs index outside the clouds (%zu source, "
              "%zu target points); rejected.\n",
              getClassName().c_str(), out_of_range, source_size, target_size);
  remaining_correspondences.swap(kept);
}

void
setSurfaceNormalRejectorMaximumAngleDeg(pcl::registration::CorrespondenceRejectorSurfaceNormal& rejector,
                                        double max_angle_deg)
{
  checkAngleDeg(max_angle_deg, "setSurfaceNormalRejectorMaximumAngleDeg");
  rejector.setThreshold(std::cos(max_angle_deg * kPi / 180.0));
}

} // namespace cad_tracking
} // namespace pcl
