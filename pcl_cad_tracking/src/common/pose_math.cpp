#include <pcl/cad_tracking/common/pose_math.h>

#include <cmath>

namespace pcl {
namespace cad_tracking {

namespace {

constexpr double kDegreesPerRadian = 57.295779513082320876798; // 180 / pi

} // namespace

Eigen::Vector3d
cameraCentreInModel(const Eigen::Isometry3d& camera_from_model)
{
  return -camera_from_model.linear().transpose() * camera_from_model.translation();
}

PoseError
computePoseError(const Eigen::Isometry3d& ground_truth_camera_from_model,
                 const Eigen::Isometry3d& estimated_camera_from_model)
{
  PoseError error;
  // stableNorm(), not norm(): norm() squares the components first, so a difference of 1e155 m or more (a pose
  // given with a 1e300 m translation) came out infinite, and summarize() then refused the whole series.
  error.translation_m =
      (ground_truth_camera_from_model.translation() - estimated_camera_from_model.translation()).stableNorm();
  error.camera_position_m =
      (cameraCentreInModel(ground_truth_camera_from_model) - cameraCentreInModel(estimated_camera_from_model))
          .stableNorm();

  // R_d = R_g R_c^T rotates by the error angle theta: tr(R_d) = 1 + 2 cos(theta) and its skew part is
  // sin(theta) [axis]_x. atan2 of the two is acos((tr - 1) / 2) without acos's loss of precision near 0 and pi.
  const Eigen::Matrix3d difference =
      ground_truth_camera_from_model.linear() * estimated_camera_from_model.linear().transpose();
  const double cos_angle = 0.5 * (difference.trace() - 1.0);
  const Eigen::Vector3d sin_axis(difference(2, 1) - difference(1, 2), difference(0, 2) - difference(2, 0),
                                 difference(1, 0) - difference(0, 1));
  error.rotation_deg = std::atan2(0.5 * sin_axis.norm(), cos_angle) * kDegreesPerRadian;

  // Unit quaternions q and -q are the same rotation; flipping q_c onto q_g's hemisphere makes <q_g, q_c> =
  // cos(theta / 2) >= 0. Then |q_g - q_c| = 2 sin(theta / 4) and |q_g + q_c| = 2 cos(theta / 4), so theta =
  // 4 atan2(|q_g - q_c|, |q_g + q_c|) = 2 acos |<q_g, q_c>|, again without acos's cancellation.
  const Eigen::Vector4d q_g = Eigen::Quaterniond(ground_truth_camera_from_model.linear()).normalized().coeffs();
  Eigen::Vector4d q_c = Eigen::Quaterniond(estimated_camera_from_model.linear()).normalized().coeffs();
  if (q_g.dot(q_c) < 0.0)
    q_c = -q_c;
  error.quaternion_angle_deg = 4.0 * std::atan2((q_g - q_c).norm(), (q_g + q_c).norm()) * kDegreesPerRadian;
  return error;
}

} // namespace cad_tracking
} // namespace pcl
