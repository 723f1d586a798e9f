#pragma once

#include <pcl/cad_tracking/registration/transformation_estimation_point_to_plane_cholesky.h>

#include <pcl/common/point_tests.h>
#include <pcl/console/print.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace pcl {
namespace cad_tracking {

namespace detail {

/** \brief Solves the point-to-plane normal equations A x = b (x = (rx, ry, rz, tx, ty, tz)); shared by
 * TransformationEstimationPointToPlaneCholesky and FusedProjectiveIcp.
 *
 * The conditioning is that of the same system with the rotation taken about the source centroid c (x = P x',
 * P = [I 0; [c]x I], i.e. rows [(s - c) x n, n]) and the rotation columns scaled by the RMS distance L of the points
 * from c: then both diagonal blocks of M = D P^T A P D / N have traces <= 1, and lambda_min(M) / lambda_max(M) does
 * not depend on the frame, the scene's size or its distance. A itself couples a rotation about the far-away camera
 * with the translation, so its own eigenvalues would call a box at 1 m ill-conditioned.
 *
 * Every eigenvalue of M below min_reciprocal_condition * lambda_max(M) marks a direction the pairs do not constrain.
 * Without `hold_unconstrained` any such direction makes the system degenerate (false). With it, the step is the
 * minimum-norm solution in M's coordinates restricted to the constrained eigenvectors, y = sum_i v_i (v_i . g') /
 * lambda_i, and the held directions move by nothing; the system is degenerate only when no direction is constrained.
 * When nothing is held the solution is LDLT's on A either way, so a well-conditioned step is the same bit for bit.
 * \param[in] number_of_pairs N; six unknowns need six (the conditioning test would catch fewer too, this states it)
 * \param[in] sum_source_m, sum_squared_source_norm_m2 sums of the pairs' source points and of their squared norms
 * \param[out] reciprocal_condition lambda_min / lambda_max of M (0 when it could not be computed)
 * \param[out] constraints M's eigen-decomposition, c, L and the number of held directions (0 unless held)
 * \return false for a degenerate or non-finite system (parameters then unspecified) */
inline bool
solvePointToPlaneSystem(const Eigen::Matrix<double, 6, 6>& system_matrix,
                        const Eigen::Matrix<double, 6, 1>& system_vector, std::size_t number_of_pairs,
                        const Eigen::Vector3d& sum_source_m, double sum_squared_source_norm_m2,
                        double min_reciprocal_condition, bool hold_unconstrained,
                        Eigen::Matrix<double, 6, 1>& parameters, double& reciprocal_condition,
                        PointToPlaneConstraints& constraints)
{
  using Matrix6d = Eigen::Matrix<double, 6, 6>;
  using Vector6d = Eigen::Matrix<double, 6, 1>;
  reciprocal_condition = 0.0;
  constraints = PointToPlaneConstraints();
  if (number_of_pairs < 6 || !system_matrix.allFinite() || !system_vector.allFinite())
    return false;
  const double count = static_cast<double>(number_of_pairs);
  const Eigen::Vector3d centroid_m = sum_source_m / count;
  const double spread_m2 = sum_squared_source_norm_m2 / count - centroid_m.squaredNorm();
  if (!(spread_m2 > 0.0))
    return false;
  Matrix6d about_centroid = Matrix6d::Identity();
  about_centroid.bottomLeftCorner<3, 3>() << 0.0, -centroid_m.z(), centroid_m.y(), centroid_m.z(), 0.0, -centroid_m.x(),
      -centroid_m.y(), centroid_m.x(), 0.0;
  Vector6d scale;
  scale << Eigen::Vector3d::Constant(1.0 / std::sqrt(spread_m2)), Eigen::Vector3d::Ones();
  const Matrix6d normalized_matrix =
      scale.asDiagonal() * (about_centroid.transpose() * system_matrix * about_centroid) * scale.asDiagonal() / count;
  const Eigen::SelfAdjointEigenSolver<Matrix6d> eigen_solver(normalized_matrix, Eigen::ComputeEigenvectors);
  if (eigen_solver.info() != Eigen::Success)
    return false;
  const Vector6d& eigenvalues = eigen_solver.eigenvalues(); // ascending
  constraints.eigenvalues = eigenvalues;
  constraints.directions = eigen_solver.eigenvectors();
  constraints.centroid_m = centroid_m;
  constraints.radius_m = std::sqrt(spread_m2);
  reciprocal_condition = eigenvalues(5) > 0.0 ? std::max(0.0, eigenvalues(0)) / eigenvalues(5) : 0.0;
  if (reciprocal_condition >= min_reciprocal_condition && reciprocal_condition > 0.0) {
    const Eigen::LDLT<Matrix6d> ldlt(system_matrix);
    parameters = ldlt.solve(system_vector);
    return ldlt.info() == Eigen::Success && parameters.allFinite();
  }
  if (!hold_unconstrained || !(eigenvalues(5) > 0.0))
    return false;
  int held = 0;
  while (held < 6 && !(eigenvalues(held) >= min_reciprocal_condition * eigenvalues(5) && eigenvalues(held) > 0.0))
    ++held;
  constraints.held_directions = held;
  if (held >= 6)
    return false;
  const Vector6d gradient = scale.asDiagonal() * (about_centroid.transpose() * system_vector) / count;
  Vector6d normalized_step = Vector6d::Zero();
  for (int i = held; i < 6; ++i) {
    const Vector6d direction = eigen_solver.eigenvectors().col(i);
    normalized_step += direction * (direction.dot(gradient) / eigenvalues(i));
  }
  parameters = about_centroid * (scale.asDiagonal() * normalized_step);
  return parameters.allFinite();
}

} // namespace detail

template <typename PointSource, typename PointTarget, typename Scalar>
bool
TransformationEstimationPointToPlaneCholesky<PointSource, PointTarget, Scalar>::sizesDiffer(
    std::size_t source_size, const char* source_what, std::size_t target_size, const char* target_what,
    Matrix4& transformation_matrix) const
{
  if (source_size == target_size)
    return false;
  PCL_ERROR("[pcl::cad_tracking::TransformationEstimationPointToPlaneCholesky::estimateRigidTransformation] %zu %s "
            "but %zu %s.\n",
            source_size, source_what, target_size, target_what);
  resetLastSystem();
  transformation_matrix.setIdentity();
  return true;
}

template <typename PointSource, typename PointTarget, typename Scalar>
void
TransformationEstimationPointToPlaneCholesky<PointSource, PointTarget, Scalar>::estimateRigidTransformation(
    const pcl::PointCloud<PointSource>& cloud_src, const pcl::PointCloud<PointTarget>& cloud_tgt,
    Matrix4& transformation_matrix) const
{
  if (sizesDiffer(cloud_src.size(), "source points", cloud_tgt.size(), "target points", transformation_matrix))
    return;
  pcl::ConstCloudIterator<PointSource> source_it(cloud_src);
  pcl::ConstCloudIterator<PointTarget> target_it(cloud_tgt);
  estimateRigidTransformation(source_it, target_it, transformation_matrix);
}

template <typename PointSource, typename PointTarget, typename Scalar>
void
TransformationEstimationPointToPlaneCholesky<PointSource, PointTarget, Scalar>::estimateRigidTransformation(
    const pcl::PointCloud<PointSource>& cloud_src, const pcl::Indices& indices_src,
    const pcl::PointCloud<PointTarget>& cloud_tgt, Matrix4& transformation_matrix) const
{
  if (sizesDiffer(indices_src.size(), "source indices", cloud_tgt.size(), "target points", transformation_matrix))
    return;
  pcl::ConstCloudIterator<PointSource> source_it(cloud_src, indices_src);
  pcl::ConstCloudIterator<PointTarget> target_it(cloud_tgt);
  estimateRigidTransformation(source_it, target_it, transformation_matrix);
}

template <typename PointSource, typename PointTarget, typename Scalar>
void
TransformationEstimationPointToPlaneCholesky<PointSource, PointTarget, Scalar>::estimateRigidTransformation(
    const pcl::PointCloud<PointSource>& cloud_src, const pcl::Indices& indices_src,
    const pcl::PointCloud<PointTarget>& cloud_tgt, const pcl::Indices& indices_tgt,
    Matrix4& transformation_matrix) const
{
  if (sizesDiffer(indices_src.size(), "source indices", indices_tgt.size(), "target indices", transformation_matrix))
    return;
  pcl::ConstCloudIterator<PointSource> source_it(cloud_src, indices_src);
  pcl::ConstCloudIterator<PointTarget> target_it(cloud_tgt, indices_tgt);
  estimateRigidTransformation(source_it, target_it, transformation_matrix);
}

template <typename PointSource, typename PointTarget, typename Scalar>
void
TransformationEstimationPointToPlaneCholesky<PointSource, PointTarget, Scalar>::estimateRigidTransformation(
    const pcl::PointCloud<PointSource>& cloud_src, const pcl::PointCloud<PointTarget>& cloud_tgt,
    const pcl::Correspondences& correspondences, Matrix4& transformation_matrix) const
{
  pcl::ConstCloudIterator<PointSource> source_it(cloud_src, correspondences, true);
  pcl::ConstCloudIterator<PointTarget> target_it(cloud_tgt, correspondences, false);
  estimateRigidTransformation(source_it, target_it, transformation_matrix);
}

template <typename PointSource, typename PointTarget, typename Scalar>
typename TransformationEstimationPointToPlaneCholesky<PointSource, PointTarget, Scalar>::Matrix4
TransformationEstimationPointToPlaneCholesky<PointSource, PointTarget, Scalar>::transformationFromParameters(
    const Vector6d& parameters)
{
  const Eigen::Matrix3d rotation = (Eigen::AngleAxisd(parameters(2), Eigen::Vector3d::UnitZ()) *
                                    Eigen::AngleAxisd(parameters(1), Eigen::Vector3d::UnitY()) *
                                    Eigen::AngleAxisd(parameters(0), Eigen::Vector3d::UnitX()))
                                       .toRotationMatrix();
  Eigen::Matrix4d transformation = Eigen::Matrix4d::Identity();
  transformation.topLeftCorner<3, 3>() = rotation;
  transformation.topRightCorner<3, 1>() = parameters.tail<3>();
  return transformation.cast<Scalar>();
}

template <typename PointSource, typename PointTarget, typename Scalar>
void
TransformationEstimationPointToPlaneCholesky<PointSource, PointTarget, Scalar>::setMinimumReciprocalConditionNumber(
    double min_reciprocal_condition)
{
  if (!(min_reciprocal_condition >= 0.0 && min_reciprocal_condition <= 1.0))
    throw std::invalid_argument("TransformationEstimationPointToPlaneCholesky::setMinimumReciprocalConditionNumber: "
                                "must be in [0, 1], got " +
                                std::to_string(min_reciprocal_condition));
  min_reciprocal_condition_ = min_reciprocal_condition;
}

template <typename PointSource, typename PointTarget, typename Scalar>
void
TransformationEstimationPointToPlaneCholesky<PointSource, PointTarget, Scalar>::resetLastSystem() const
{
  last_system_matrix_.setZero();
  last_system_vector_.setZero();
  last_parameters_.setZero();
  last_degenerate_ = true;
  last_reciprocal_condition_ = 0.0;
  last_rms_residual_m_ = 0.0;
  last_number_of_pairs_ = 0;
  last_constraints_ = PointToPlaneConstraints();
}

template <typename PointSource, typename PointTarget, typename Scalar>
void
TransformationEstimationPointToPlaneCholesky<PointSource, PointTarget, Scalar>::estimateRigidTransformation(
    pcl::ConstCloudIterator<PointSource>& source_it, pcl::ConstCloudIterator<PointTarget>& target_it,
    Matrix4& transformation_matrix) const
{
  resetLastSystem();
  transformation_matrix.setIdentity();

  Matrix6d system_matrix = Matrix6d::Zero();
  Vector6d system_vector = Vector6d::Zero();
  double sum_squared_residual_m2 = 0.0;
  Eigen::Vector3d sum_source_m = Eigen::Vector3d::Zero();
  double sum_squared_source_norm_m2 = 0.0;
  std::size_t number_of_pairs = 0;
  auto usable = [](const PointSource& source, const PointTarget& target) {
    return pcl::isXYZFinite(source) && pcl::isXYZFinite(target) && std::isfinite(target.normal_x) &&
           std::isfinite(target.normal_y) && std::isfinite(target.normal_z);
  };
  auto residualOf = [](const PointSource& source, const PointTarget& target) {
    return target.getNormalVector3fMap().template cast<double>().dot(
        (target.getVector3fMap() - source.getVector3fMap()).template cast<double>());
  };
  // Tukey's biweight needs the residuals' scale first: one pass for the median absolute residual.
  double tukey_bound_m = std::numeric_limits<double>::infinity();
  if (tukey_weighting_) {
    robust_residuals_m_.clear();
    for (; source_it.isValid() && target_it.isValid(); ++source_it, ++target_it)
      if (usable(*source_it, *target_it))
        robust_residuals_m_.push_back(std::abs(residualOf(*source_it, *target_it)));
    source_it.reset();
    target_it.reset();
    if (!robust_residuals_m_.empty()) {
      const auto middle = robust_residuals_m_.begin() + static_cast<std::ptrdiff_t>(robust_residuals_m_.size() / 2);
      std::nth_element(robust_residuals_m_.begin(), middle, robust_residuals_m_.end());
      const double sigma_m = std::max(1.4826 * *middle, tukey_min_scale_m_);
      tukey_bound_m = 4.685 * sigma_m; // 95 % efficiency for Gaussian residuals
    }
  }
  for (; source_it.isValid() && target_it.isValid(); ++source_it, ++target_it) {
    const PointSource& source = *source_it;
    const PointTarget& target = *target_it;
    if (!usable(source, target))
      continue;
    const Eigen::Vector3d s_m = source.getVector3fMap().template cast<double>();
    const Eigen::Vector3d n = target.getNormalVector3fMap().template cast<double>();
    Vector6d row;
    row << s_m.cross(n), n;
    const double residual_m = residualOf(source, target);
    double weight = 1.0;
    if (tukey_weighting_) {
      const double u = residual_m / tukey_bound_m;
      weight = std::abs(u) < 1.0 ? (1.0 - u * u) * (1.0 - u * u) : 0.0;
    }
    system_matrix.template selfadjointView<Eigen::Upper>().rankUpdate(row, weight);
    system_vector += row * (weight * residual_m);
    sum_squared_residual_m2 += residual_m * residual_m;
    sum_source_m += s_m;
    sum_squared_source_norm_m2 += s_m.squaredNorm();
    ++number_of_pairs;
  }
  system_matrix.template triangularView<Eigen::StrictlyLower>() = system_matrix.transpose();

  last_system_matrix_ = system_matrix;
  last_system_vector_ = system_vector;
  last_number_of_pairs_ = number_of_pairs;
  if (number_of_pairs > 0)
    last_rms_residual_m_ = std::sqrt(sum_squared_residual_m2 / static_cast<double>(number_of_pairs));

  Vector6d parameters;
  if (!detail::solvePointToPlaneSystem(system_matrix, system_vector, number_of_pairs, sum_source_m,
                                       sum_squared_source_norm_m2, min_reciprocal_condition_,
                                       hold_unconstrained_directions_, parameters, last_reciprocal_condition_,
                                       last_constraints_))
    return;
  last_parameters_ = parameters;
  last_degenerate_ = false;
  transformation_matrix = transformationFromParameters(parameters);
}

} // namespace cad_tracking
} // namespace pcl
