#pragma once

// Pose arithmetic every layer uses: the distance between two poses in the evaluation papers' terms (the
// evaluation reports it against ground truth, the simulator measures a trajectory's speed with it).

#include <Eigen/Geometry>

namespace pcl {
namespace cad_tracking {

/** \brief The camera centre in the model frame, metres: the model point that camera_from_model maps to the camera
 * origin (c = -R^T t). */
Eigen::Vector3d cameraCentreInModel(const Eigen::Isometry3d& camera_from_model);

/** \brief How far an estimated pose is from the ground truth; both poses are camera_from_model.
 *
 * Two translation measures, because the two evaluation protocols this project follows differ:
 * - `translation_m` is ||t_g - t_c|| of the camera_from_model translations, the criterion of Petit et al. (TrakMark
 *   evaluation, Section 4), who compare the [R|t] that ViSP estimates (cMo) directly. It mixes the rotation error in:
 *   a pure rotation error about the camera centre changes t by (R_g R_c^T - I) times the model origin's position.
 * - `camera_position_m` is the distance between the two camera centres in the model frame (c = -R^T t), the "sensor
 *   position" error of Korkalo & Kahn (Section 4.2.1, Table 2, Figure 5) and the one their reset rule tests. */
struct PoseError
{
  double translation_m = 0.0;        ///< ||t_g - t_c|| of camera_from_model, metres
  double camera_position_m = 0.0;    ///< ||c_g - c_c||, camera centres in the model frame, metres
  double rotation_deg = 0.0;         ///< acos((tr(R_g R_c^T) - 1) / 2), degrees in [0, 180]
  double quaternion_angle_deg = 0.0; ///< 2 acos |<q_g, q_c>| of the unit quaternions, degrees in [0, 180]
};

/** \brief Errors of `estimated_camera_from_model` against `ground_truth_camera_from_model`.
 *
 * rotation_deg and quaternion_angle_deg are the same angle by two routes (rotation matrix trace, quaternion inner
 * product); both are evaluated in forms that keep full precision near 0 and 180 degrees, where the textbook acos
 * loses half the digits (acos(1 - e) ~ sqrt(2 e)): the matrix route as atan2(|skew part| / 2, (tr - 1) / 2), the
 * quaternion route as 4 atan2(|q_g - q_c|, |q_g + q_c|) with q_c's sign chosen so that <q_g, q_c> >= 0. Either is
 * mathematically equal to its acos definition clamped to [-1, 1]. The rotation parts are expected to be rotations
 * (orthonormal, det +1) as an Isometry3d holds them. */
PoseError computePoseError(const Eigen::Isometry3d& ground_truth_camera_from_model,
                           const Eigen::Isometry3d& estimated_camera_from_model);

} // namespace cad_tracking
} // namespace pcl
