#pragma once

// What ProjectiveIcp's two back ends (its modular PCL components and FusedProjectiveIcp) share word for word: the
// coarse-to-fine driver, the per-level iteration loop (counting, failing, composing, convergence), the input checks
// and their messages. A back end supplies only one iteration's association and 6x6 solve; one copy of the rest, so
// that both report the same failures and take the same convergence decisions (test_fused_icp compares them).

#include <pcl/cad_tracking/camera/camera_intrinsics.h>
#include <pcl/cad_tracking/registration/icp_settings.h>
#include <pcl/cad_tracking/registration/projective_icp_result.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>

namespace pcl {
namespace cad_tracking {
namespace detail {

inline const char*
missingIntrinsicsMessage()
{
  return "setTargetIntrinsics() was not called";
}

/** \brief The run-level checks, in order; an empty string when the run can start. */
inline std::string
checkIcpInputs(bool has_intrinsics, std::size_t source_levels, std::size_t target_levels,
               std::size_t iteration_counts)
{
  if (!has_intrinsics)
    return missingIntrinsicsMessage();
  if (source_levels != target_levels)
    return "the source pyramid has " + std::to_string(source_levels) + " levels, the target pyramid " +
           std::to_string(target_levels);
  if (iteration_counts != source_levels)
    return "setIterationsPerLevel() lists " + std::to_string(iteration_counts) + " levels, the pyramids have " +
           std::to_string(source_levels);
  if (source_levels == 0)
    return "no source and target pyramids were given";
  return std::string();
}

/** \brief The level checks on sizes and valid points, in order; an empty string when the level can run. */
inline std::string
checkIcpLevel(const CameraIntrinsics& level_intrinsics, bool target_organized, std::size_t target_width,
              std::size_t target_height, std::size_t valid_source, std::size_t valid_target)
{
  if (!target_organized || target_width != static_cast<std::size_t>(level_intrinsics.width) ||
      target_height != static_cast<std::size_t>(level_intrinsics.height))
    return "the target must be an organized " + std::to_string(level_intrinsics.width) + " x " +
           std::to_string(level_intrinsics.height) + " cloud (the target intrinsics at this level), got " +
           std::to_string(target_width) + " x " + std::to_string(target_height);
  if (valid_source == 0)
    return "the source has no valid points";
  if (valid_target == 0)
    return "the target has no valid points (is the model in view?)";
  return std::string();
}

/** \brief The one coarse-to-fine loop of both back ends: checks the pyramids against the iteration schedule, then
 * runs `align_level(level, iterations, estimate)` (returning false, with its reason written, when that level failed)
 * from the coarsest level to level 0, skipping levels with zero iterations.
 *
 * The schedule's one rule: pyramids of several levels run settings.iterations_per_level (coarsest first, one count
 * per level); a single source and target cloud runs settings.max_iterations (what pcl::Registration's
 * setMaximumIterations() sets). Returns false with `failure_reason` set when the inputs do not fit. */
template <typename Matrix4, typename AlignLevel>
bool
alignCoarseToFine(const IcpSettings& settings, std::size_t source_levels, std::size_t target_levels, Matrix4& estimate,
                  std::string& failure_reason, AlignLevel&& align_level)
{
  const bool single_level = source_levels == 1 && target_levels == 1;
  const int* const iterations = single_level ? &settings.max_iterations : settings.iterations_per_level.data();
  const std::size_t num_iteration_counts = single_level ? 1 : settings.iterations_per_level.size();
  const std::string input_problem = checkIcpInputs(true, source_levels, target_levels, num_iteration_counts);
  if (!input_problem.empty()) {
    failure_reason = input_problem;
    return false;
  }
  const int num_levels = static_cast<int>(source_levels);
  for (int i = 0; i < num_levels; ++i) {
    const int level = num_levels - 1 - i; // coarsest first
    if (iterations[i] == 0)
      continue;
    if (!align_level(level, iterations[i], estimate))
      return false;
  }
  return true;
}

/** \brief A level's failure as the report states it: "level L: reason". */
inline std::string
levelFailureMessage(int level, const std::string& reason)
{
  return "level " + std::to_string(level) + ": " + reason;
}

inline std::string
tooFewInliersMessage(std::size_t inliers, std::size_t pairs, std::size_t min_inliers)
{
  return "only " + std::to_string(inliers) + " inliers of " + std::to_string(pairs) + " pairs (minimum " +
         std::to_string(min_inliers) + "); no overlap with the model?";
}

inline const char*
degenerateSystemMessage()
{
  return "the point-to-plane system is degenerate: the visible geometry does not constrain all six degrees of "
         "freedom";
}

inline const char*
nonFiniteIncrementMessage()
{
  return "the transformation estimation returned a non-finite increment";
}

/** \brief estimate = increment * estimate, with the rotation made exactly orthonormal again (however many increments
 * are composed); returns whether the increment was below both epsilons (the level has converged). */
template <typename Scalar>
bool
composeIncrement(const Eigen::Matrix<Scalar, 4, 4>& increment, Eigen::Matrix<Scalar, 4, 4>& estimate,
                 double epsilon_translation_m, double epsilon_rotation_deg)
{
  estimate = increment * estimate;
  const Eigen::Matrix<Scalar, 3, 3> rotation =
      Eigen::Quaternion<Scalar>(Eigen::Matrix<Scalar, 3, 3>(estimate.template topLeftCorner<3, 3>()))
          .normalized()
          .toRotationMatrix();
  estimate.template topLeftCorner<3, 3>() = rotation;
  const double increment_translation_m = increment.template topRightCorner<3, 1>().norm();
  const double cos_angle = std::min(
      1.0, std::max(-1.0, (static_cast<double>(increment.template topLeftCorner<3, 3>().trace()) - 1.0) / 2.0));
  const double increment_rotation_deg = std::acos(cos_angle) * 180.0 / 3.14159265358979323846;
  return increment_translation_m < epsilon_translation_m && increment_rotation_deg < epsilon_rotation_deg;
}

/** \brief PCL's relative-MSE convergence (DefaultConvergenceCriteria, setEuclideanFitnessEpsilon()): whether the mean
 * squared residual changed by less than `relative_epsilon` of the previous iteration's. Off for a non-positive
 * epsilon and on a level's first iteration (`previous_mse_m2` < 0). */
inline bool
relativeMseConverged(double previous_mse_m2, double mse_m2, double relative_epsilon)
{
  if (!(relative_epsilon > 0.0) || previous_mse_m2 < 0.0)
    return false;
  if (previous_mse_m2 == 0.0)
    return mse_m2 == 0.0;
  return std::abs(mse_m2 - previous_mse_m2) / previous_mse_m2 < relative_epsilon;
}

/** \brief What one iteration of a level ended with, as a back end's step tells iterateLevel(). */
enum class LevelIterationOutcome
{
  increment,       ///< the step wrote an increment (and the report's pairs and residual) to compose
  redo,            ///< the step is dropped and the iteration run again with other association settings (not counted)
  too_few_inliers, ///< fewer inliers than settings.min_inliers: the level fails
  degenerate       ///< the 6x6 system does not constrain all six directions: the level fails
};

/** \brief The one per-level loop of both back ends: up to `iterations` times, runs `step(estimate, report, increment)`
 * (one association and solve at the current estimate, which fills report.correspondences, inliers, inlier_ratio,
 * rms_residual_m and held_directions), then fails the level with the shared message, or composes the increment and
 * stops once the increment is below both epsilons or the relative-MSE criterion holds. A step that returns `redo` must
 * do so at most once per level (FusedProjectiveIcp's window probe), so that the loop ends. Returns false, with
 * `failure_reason` set, when the level failed; report.iterations counts the composed increments either way. */
template <typename Scalar, typename Step>
bool
iterateLevel(const IcpSettings& settings, int iterations, ProjectiveIcpLevelReport& report,
             Eigen::Matrix<Scalar, 4, 4>& estimate, std::string& failure_reason, Step&& step)
{
  Eigen::Matrix<Scalar, 4, 4> increment = Eigen::Matrix<Scalar, 4, 4>::Identity();
  double previous_mse_m2 = -1.0; // of the last iteration that composed its increment
  for (int iteration = 0; iteration < iterations;) {
    switch (step(estimate, report, increment)) {
    case LevelIterationOutcome::redo:
      continue;
    case LevelIterationOutcome::too_few_inliers:
      failure_reason = tooFewInliersMessage(report.inliers, report.correspondences, settings.min_inliers);
      return false;
    case LevelIterationOutcome::degenerate:
      failure_reason = degenerateSystemMessage();
      return false;
    case LevelIterationOutcome::increment:
      break;
    }
    if (!increment.allFinite()) {
      failure_reason = nonFiniteIncrementMessage();
      return false;
    }
    const double mse_m2 = report.rms_residual_m * report.rms_residual_m;
    const bool converged =
        composeIncrement<Scalar>(increment, estimate, settings.epsilon_translation_m, settings.epsilon_rotation_deg) ||
        relativeMseConverged(previous_mse_m2, mse_m2, settings.relative_mse_epsilon);
    previous_mse_m2 = mse_m2;
    ++report.iterations;
    ++iteration;
    if (converged) {
      report.reached_epsilon = true;
      break;
    }
  }
  return true;
}

} // namespace detail
} // namespace cad_tracking
} // namespace pcl
