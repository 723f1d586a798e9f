#pragma once

#include <pcl/cad_tracking/common/pose_math.h>
#include <pcl/cad_tracking/registration/projective_icp_result.h>

#include <Eigen/Geometry>

#include <cstddef>
#include <vector>

namespace pcl {
namespace cad_tracking {

/** \brief A pose error split into what the frame's geometry constrained and what the tracker held
 * (PointToPlaneConstraints), both as displacement norms in the constraints' coordinates y = (L w, t + w x c): the
 * error motion G E^-1 (estimated camera frame to true camera frame), rotation w about the centroid c measured as arc
 * length at L. A held direction's error is drift the data cannot see; the constrained part is what the tracker
 * answers for. */
struct ConstrainedPoseError
{
  int held_directions = 0;
  double constrained_m = 0.0; ///< |y - V_h V_h^T y|, metres
  double held_m = 0.0;        ///< |V_h V_h^T y|, metres (0 without held directions)
};

/** \brief Splits the error of `estimated_camera_from_model` along the held directions of `constraints` (from the
 * frame's TrackingReport::icp.last_constraints, whose frame is the estimated camera's up to the last increment). */
ConstrainedPoseError splitPoseError(const Eigen::Isometry3d& ground_truth_camera_from_model,
                                    const Eigen::Isometry3d& estimated_camera_from_model,
                                    const PointToPlaneConstraints& constraints);

/** \brief Per-sequence statistics of one error series, as in Korkalo & Kahn's Tables 2-3 ("mean of absolute
 * differences" with its standard deviation as the jitter). Every statistic is of the absolute values, so signed
 * inputs (a per-axis error) and norms are handled alike; the unit is the input's. */
struct ErrorStatistics
{
  double mean_abs = 0.0;    ///< mean of |x|
  double std_dev_abs = 0.0; ///< population standard deviation of |x| about mean_abs (divides by count, not count - 1)
  double median_abs = 0.0;  ///< median of |x| (mean of the two middle values for an even count)
  double max_abs = 0.0;     ///< largest |x|
  std::size_t count = 0;    ///< number of values
};

/** \brief Statistics of `values`. An empty vector gives count 0 and NaN statistics (a sequence where nothing was
 * tracked has no mean error, and 0 would read as perfect). Huge finite values (up to the largest double) give
 * finite statistics: the sums are taken on values scaled below 1, so neither the sum nor the squares overflow.
 * \throws std::invalid_argument naming the index if a value is NaN or infinite: an error that could not be computed
 * must be dealt with (e.g. counted as a reset) by the caller, not silently dropped or allowed to poison the mean. */
ErrorStatistics summarize(const std::vector<double>& values);

/** \brief Korkalo & Kahn's "corrected ground truth" (Section 4.1): the rigid motion (rotation and translation, no
 * scale) that best maps the ground-truth camera positions onto the estimated ones, by Umeyama's least squares
 * (Eigen::umeyama with scaling off).
 *
 * The camera positions are the camera centres in the model frame, c = -R^T t of each camera_from_model. The result
 * `model_corrected_from_model` minimizes sum_i |model_corrected_from_model * c_gt_i - c_est_i|^2; it absorbs a fixed
 * misregistration between the frame the ground truth is measured in (measurement arm, hand-eye calibration) and the
 * CAD model's frame. It is applied to the ground-truth poses, not to the estimates (see correctGroundTruth()):
 *
 *   corrected_camera_from_model_i = ground_truth_camera_from_model_i * model_corrected_from_model.inverse()
 *
 * which moves every ground-truth camera centre to model_corrected_from_model * c_gt_i and rotates its orientation by
 * the same rotation. Frame i of `estimated` pairs with frame i of `ground_truth`; use only the frames the tracker
 * estimated (e.g. leave out the frames at which it was reset to the ground truth, which would bias the fit towards
 * the uncorrected ground truth).
 * \throws std::invalid_argument if the sizes differ, there are fewer than 3 poses, or the ground-truth positions are
 * (nearly) collinear, in which case the rotation about that line is not determined. */
Eigen::Isometry3d alignTrajectories(const std::vector<Eigen::Isometry3d>& estimated,
                                    const std::vector<Eigen::Isometry3d>& ground_truth);

/** \brief Applies alignTrajectories()'s result to ground-truth camera_from_model poses, as documented there. */
std::vector<Eigen::Isometry3d> correctGroundTruth(const std::vector<Eigen::Isometry3d>& ground_truth,
                                                  const Eigen::Isometry3d& model_corrected_from_model);

/** \brief Korkalo & Kahn's reset rule (Section 4.1): the tracker is reset to the ground truth when "the absolute error
 * between the estimated position and the ground truth was more than 20 cm, or if the angle difference was more than
 * 10 degrees".
 *
 * The position is the sensor position, `camera_position_m`: the paper measures "estimated sensor positions" against
 * the ground truth throughout (Section 4.2.1, Table 2, Figure 5), and that is the quantity a person sees drift;
 * translation_m would also grow with a pure rotation error when the model origin is far from the camera. The angle is
 * `rotation_deg`. Limits are exclusive ("more than"); a NaN error (a pose that could not be evaluated) exceeds them.
 * \param[in] max_position_m limit on camera_position_m, metres
 * \param[in] max_rotation_deg limit on rotation_deg, degrees */
bool exceedsResetLimits(const PoseError& error, double max_position_m = 0.2, double max_rotation_deg = 10.0);

} // namespace cad_tracking
} // namespace pcl
