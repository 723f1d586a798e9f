#pragma once

// The outcome of a ProjectiveIcp run, without PCL's registration headers, so that the tracker's header stays cheap.

#include <Eigen/Core>

#include <cstddef>
#include <string>
#include <vector>

namespace pcl {
namespace cad_tracking {

/** \brief Which directions of a point-to-plane step the pairs constrained (detail::solvePointToPlaneSystem()).
 *
 * The coordinates are the dimensionless system's: a motion is y = (L rx, L ry, L rz, tx, ty, tz), the rotation taken
 * about the source centroid c and measured as arc length at L, the RMS distance of the source points from c, so that
 * all six entries are metres of displacement. Eigenvalues are those of that system divided by the number of pairs
 * (each in [0, 1]: the mean squared residual change per squared metre of motion along the direction). A direction whose
 * eigenvalue is below the minimum reciprocal condition number times the largest is unconstrained: with
 * hold_unconstrained_directions the step leaves it at zero (the motion prior) instead of flagging the system
 * degenerate (Zhang, Kaess and Singh 2016, "On degeneracy of optimization-based state estimation problems"). */
struct PointToPlaneConstraints
{
  int held_directions = 0; ///< unconstrained directions held at zero increment: the first columns of `directions`
  Eigen::Matrix<double, 6, 1> eigenvalues = Eigen::Matrix<double, 6, 1>::Zero(); ///< ascending
  Eigen::Matrix<double, 6, 6> directions = Eigen::Matrix<double, 6, 6>::Zero();   ///< unit eigenvectors, columns
  Eigen::Vector3d centroid_m = Eigen::Vector3d::Zero(); ///< c, in the frame the step was estimated in, metres
  double radius_m = 0.0;                                ///< L, metres
};

/** \brief What one pyramid level of ProjectiveIcp did. */
struct ProjectiveIcpLevelReport
{
  int level = 0;                   ///< pyramid level, 0 = full resolution
  int iterations = 0;              ///< ICP iterations run at this level
  bool reached_epsilon = false;    ///< the last increment fell below both epsilons before the iteration limit
  std::size_t valid_source = 0;    ///< finite source points at this level (after source_stride's subsampling)
  int source_stride = 1;           ///< every source_stride-th valid point was used (FusedProjectiveIcp::setMaxSourcePoints)
  std::size_t valid_target = 0;    ///< finite target points at this level (the model's visible surface)
  std::size_t correspondences = 0; ///< pairs found by the correspondence estimation in the last iteration
  std::size_t inliers = 0;         ///< pairs left after every rejector in the last iteration
  double inlier_ratio = 0.0;       ///< inliers / valid_source in the last iteration
  double rms_residual_m = 0.0;     ///< RMS point-to-plane residual of the inliers before the last update, metres
  int held_directions = 0;         ///< directions the last iteration held (PointToPlaneConstraints)
};

/** \brief The outcome of one ProjectiveIcp::align() call. */
struct ProjectiveIcpResult
{
  bool valid = false;                           ///< every level found enough inliers and a well-conditioned system
  std::string failure_reason;                   ///< empty when valid; otherwise why the estimate was not updated
  std::vector<ProjectiveIcpLevelReport> levels; ///< in the order run, coarsest first
  /** The 6x6 normal equations A x = b of the last iteration, x = (rx, ry, rz, tx, ty, tz) in radians and metres,
   * accumulated in double over the inliers; zero when the transformation estimation is not the point-to-plane
   * Cholesky one. Its eigenvalues reveal directions the geometry does not constrain. */
  Eigen::Matrix<double, 6, 6> last_system_matrix = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> last_system_vector = Eigen::Matrix<double, 6, 1>::Zero();
  /** What the last iteration's system constrained (zero eigenvalues when the estimation is not the point-to-plane
   * Cholesky one). */
  PointToPlaneConstraints last_constraints;
};

} // namespace cad_tracking
} // namespace pcl
