#include <pcl/cad_tracking/evaluation/pose_errors.h>

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace pcl {
namespace cad_tracking {

ConstrainedPoseError
splitPoseError(const Eigen::Isometry3d& ground_truth_camera_from_model,
               const Eigen::Isometry3d& estimated_camera_from_model, const PointToPlaneConstraints& constraints)
{
  const Eigen::Isometry3d error = ground_truth_camera_from_model * estimated_camera_from_model.inverse();
  const Eigen::AngleAxisd angle_axis(error.linear());
  const Eigen::Vector3d rotation = angle_axis.angle() * angle_axis.axis();
  Eigen::Matrix<double, 6, 1> y;
  y << constraints.radius_m * rotation, error.translation() + rotation.cross(constraints.centroid_m);
  ConstrainedPoseError split;
  split.held_directions = std::max(0, std::min(6, constraints.held_directions));
  Eigen::Matrix<double, 6, 1> held = Eigen::Matrix<double, 6, 1>::Zero();
  for (int i = 0; i < split.held_directions; ++i) {
    const Eigen::Matrix<double, 6, 1> direction = constraints.directions.col(i);
    held += direction * direction.dot(y);
  }
  split.held_m = held.norm();
  split.constrained_m = (y - held).norm();
  return split;
}

ErrorStatistics
summarize(const std::vector<double>& values)
{
  ErrorStatistics statistics;
  statistics.count = values.size();
  if (values.empty()) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    statistics.mean_abs = statistics.std_dev_abs = statistics.median_abs = statistics.max_abs = nan;
    return statistics;
  }
  std::vector<double> magnitudes(values.size());
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i]))
      throw std::invalid_argument("summarize: value " + std::to_string(i) + " is not finite");
    magnitudes[i] = std::abs(values[i]);
  }
  const double count = static_cast<double>(magnitudes.size());
  // The sums run on magnitudes scaled by a power of two that brings the largest below 1, so that neither the sum nor
  // the squares overflow for huge finite values (1e300 mm squared is infinite, and so was the deviation); scaling by
  // a power of two is exact, so ordinary values give the same bits as unscaled sums.
  const double largest = *std::max_element(magnitudes.begin(), magnitudes.end());
  const int exponent = largest > 0.0 ? std::ilogb(largest) + 1 : 0;
  double sum = 0.0;
  for (const double magnitude : magnitudes)
    sum += std::scalbn(magnitude, -exponent);
  const double scaled_mean = sum / count;
  statistics.mean_abs = std::scalbn(scaled_mean, exponent);
  // Two passes (mean first, then squared deviations) rather than E[x^2] - E[x]^2, which cancels badly when the jitter
  // is small compared with the mean.
  double sum_squared_deviations = 0.0;
  for (const double magnitude : magnitudes) {
    const double deviation = std::scalbn(magnitude, -exponent) - scaled_mean;
    sum_squared_deviations += deviation * deviation;
  }
  statistics.std_dev_abs = std::scalbn(std::sqrt(sum_squared_deviations / count), exponent);

  const std::size_t middle = magnitudes.size() / 2;
  std::nth_element(magnitudes.begin(), magnitudes.begin() + static_cast<std::ptrdiff_t>(middle), magnitudes.end());
  statistics.median_abs = magnitudes[middle];
  if (magnitudes.size() % 2 == 0)
    statistics.median_abs =
        0.5 * (statistics.median_abs +
               *std::max_element(magnitudes.begin(), magnitudes.begin() + static_cast<std::ptrdiff_t>(middle)));
  statistics.max_abs = *std::max_element(magnitudes.begin(), magnitudes.end());
  return statistics;
}

Eigen::Isometry3d
alignTrajectories(const std::vector<Eigen::Isometry3d>& estimated, const std::vector<Eigen::Isometry3d>& ground_truth)
{
  if (estimated.size() != ground_truth.size())
    throw std::invalid_argument("alignTrajectories: " + std::to_string(estimated.size()) + " estimated poses but " +
                                std::to_string(ground_truth.size()) + " ground-truth poses");
  if (estimated.size() < 3)
    throw std::invalid_argument("alignTrajectories: needs at least 3 poses, got " + std::to_string(estimated.size()));

  const Eigen::Index count = static_cast<Eigen::Index>(estimated.size());
  Eigen::Matrix3Xd ground_truth_positions_m(3, count);
  Eigen::Matrix3Xd estimated_positions_m(3, count);
  for (Eigen::Index i = 0; i < count; ++i) {
    ground_truth_positions_m.col(i) = cameraCentreInModel(ground_truth[static_cast<std::size_t>(i)]);
    estimated_positions_m.col(i) = cameraCentreInModel(estimated[static_cast<std::size_t>(i)]);
  }

  // Umeyama's rotation is unique only when the cross-covariance of the centred positions has rank >= 2; with rank 1
  // (either trajectory on a line) any rotation about that line fits equally well and the SVD would pick one at random.
  const Eigen::Matrix3Xd ground_truth_centred =
      ground_truth_positions_m.colwise() - ground_truth_positions_m.rowwise().mean();
  const Eigen::Matrix3Xd estimated_centred = estimated_positions_m.colwise() - estimated_positions_m.rowwise().mean();
  const Eigen::Matrix3d cross_covariance = estimated_centred * ground_truth_centred.transpose();
  const Eigen::Vector3d singular_values = Eigen::JacobiSVD<Eigen::Matrix3d>(cross_covariance).singularValues();
  if (!(singular_values(1) > 1e-9 * singular_values(0)))
    throw std::invalid_argument("alignTrajectories: the camera positions are (nearly) collinear or all equal; the "
                                "rotation about their line is not determined");

  Eigen::Isometry3d model_corrected_from_model = Eigen::Isometry3d::Identity();
  model_corrected_from_model.matrix() = Eigen::umeyama(ground_truth_positions_m, estimated_positions_m, false);
  return model_corrected_from_model;
}

std::vector<Eigen::Isometry3d>
correctGroundTruth(const std::vector<Eigen::Isometry3d>& ground_truth,
                   const Eigen::Isometry3d& model_corrected_from_model)
{
  const Eigen::Isometry3d model_from_model_corrected = model_corrected_from_model.inverse();
  std::vector<Eigen::Isometry3d> corrected;
  corrected.reserve(ground_truth.size());
  for (const Eigen::Isometry3d& camera_from_model : ground_truth)
    corrected.push_back(camera_from_model * model_from_model_corrected);
  return corrected;
}

bool
exceedsResetLimits(const PoseError& error, double max_position_m, double max_rotation_deg)
{
  // Written as !(within) so that NaN errors count as exceeding.
  return !(error.camera_position_m <= max_position_m) || !(error.rotation_deg <= max_rotation_deg);
}

} // namespace cad_tracking
} // namespace pcl
