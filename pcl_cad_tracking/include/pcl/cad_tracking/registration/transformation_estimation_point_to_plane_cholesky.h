#pragma once

#include <pcl/cad_tracking/registration/projective_icp_result.h>

#include <pcl/cloud_iterator.h>
#include <pcl/memory.h>
#include <pcl/registration/transformation_estimation.h>

#include <Eigen/Core>

#include <cstddef>
#include <vector>

namespace pcl {
namespace cad_tracking {

/** \brief One linearized point-to-plane step (Korkalo & Kahn 2016, Eq. 1-3; KinectFusion): the rigid motion T that
 * minimises sum_i ((R s_i + t - d_i) . n_i)^2 with the TARGET normals n_i, R linearized for small rotations.
 *
 * With x = (alpha, beta, gamma, tx, ty, tz) (radians about the x, y, z axes; metres), each pair contributes the row
 * a_i = [s_i x n_i, n_i] and the residual b_i = n_i . (d_i - s_i); the normal equations A x = g with
 * A = sum a_i a_i^T and g = sum a_i b_i are accumulated in double (upper triangle by rank-1 updates, then mirrored)
 * and solved by Eigen's LDLT (a pivoted Cholesky). The rotation is then built EXACTLY from the angles as
 * R = Rz(gamma) Ry(beta) Rx(alpha) (orthonormal to rounding; the parameterisation of KinectFusion and of
 * pcl::registration::TransformationEstimationPointToPlaneLLS, so steps are comparable with theirs).
 *
 * Degeneracy: the system is flagged degenerate, and identity is returned, when fewer than 6 pairs are usable, when A
 * or g is not finite, or when its reciprocal condition number (lastReciprocalConditionNumber()) is below
 * setMinimumReciprocalConditionNumber() (default 1e-6). That number is lambda_min / lambda_max of the system
 * re-expressed in dimensionless, frame-independent form: rotation about the centroid c of the source points (rows
 * [(s - c) x n, n]; same solution, different coordinates), rotation columns divided by the RMS distance L of the
 * points from c (rotation measured as arc length at L), divided by the number of pairs, so that both 3x3 diagonal
 * blocks have traces <= 1. It is 0 up to rounding (~1e-16) for a direction the geometry leaves free (a plane: the two
 * in-plane translations and the rotation about its normal; two planes: the translation along their intersection), and
 * 0.26 for three equal orthogonal faces of a box, independently of the box's size and distance. The raw A is not used
 * for this test because it couples a rotation about the distant camera with the translation: its own eigenvalue ratio
 * would call a box at 1 m ill-conditioned. The default 1e-6 catches exact degeneracy with rendered (noise-free) target
 * normals, as in the paper; with noisy normals an unconstrained direction gets an eigenvalue of the order of the
 * squared normal noise (radians^2), so a caller who wants to catch those sets a larger threshold. The estimate is never
 * NaN. With setHoldUnconstrainedDirections(true) such a system is solved in the subspace its pairs constrain instead
 * (the unconstrained directions get zero increment; getLastConstraints() names them), which is how the tracker keeps
 * following a cube that shows two faces or a plane in the directions they do measure.
 *
 * Replaces pcl::registration::TransformationEstimationPointToPlaneLLS (PCL 1.13), which accumulates a hand-unrolled
 * A with float cross products, solves with A.inverse() without any conditioning check (for a plane: NaN when it is
 * axis-aligned, a rotation of tens of degrees when it is tilted; see the tests) and reports nothing about the system it
 * solved. The system, its conditioning, the RMS residual and the number of pairs of the last call are available here
 * (getLastSystemMatrix() etc.); they are kept in mutable members because PCL's interface is const, so one object must
 * not be used by two threads at once.
 *
 * \tparam PointSource a point type with x, y, z (metres); the source as moved by the current estimate
 * \tparam PointTarget a point type with x, y, z (metres) and normal_x, normal_y, normal_z (unit length; a pair's
 *         weight scales with |n|^2)
 * \tparam Scalar scalar type of the returned transformation */
template <typename PointSource, typename PointTarget, typename Scalar = float>
class TransformationEstimationPointToPlaneCholesky
    : public pcl::registration::TransformationEstimation<PointSource, PointTarget, Scalar>
{
public:
  using Base = pcl::registration::TransformationEstimation<PointSource, PointTarget, Scalar>;
  using Ptr = shared_ptr<TransformationEstimationPointToPlaneCholesky<PointSource, PointTarget, Scalar>>;
  using ConstPtr = shared_ptr<const TransformationEstimationPointToPlaneCholesky<PointSource, PointTarget, Scalar>>;
  using Matrix4 = typename Base::Matrix4;
  using Matrix6d = Eigen::Matrix<double, 6, 6>;
  using Vector6d = Eigen::Matrix<double, 6, 1>;

  TransformationEstimationPointToPlaneCholesky() = default;

  /** \brief Pairs cloud_src[i] with cloud_tgt[i].
   * \param[in] cloud_src source points, metres
   * \param[in] cloud_tgt target points with normals, metres, same size as cloud_src
   * \param[out] transformation_matrix the motion T with T * source ~ target (identity if degenerate or if the sizes
   *             differ) */
  void estimateRigidTransformation(const pcl::PointCloud<PointSource>& cloud_src,
                                   const pcl::PointCloud<PointTarget>& cloud_tgt,
                                   Matrix4& transformation_matrix) const override;

  /** \brief Pairs cloud_src[indices_src[i]] with cloud_tgt[i].
   * \param[in] cloud_src source points, metres
   * \param[in] indices_src source indices, as many as cloud_tgt has points
   * \param[in] cloud_tgt target points with normals, metres
   * \param[out] transformation_matrix as in the cloud-to-cloud overload */
  void estimateRigidTransformation(const pcl::PointCloud<PointSource>& cloud_src, const pcl::Indices& indices_src,
                                   const pcl::PointCloud<PointTarget>& cloud_tgt,
                                   Matrix4& transformation_matrix) const override;

  /** \brief Pairs cloud_src[indices_src[i]] with cloud_tgt[indices_tgt[i]].
   * \param[in] cloud_src source points, metres
   * \param[in] indices_src source indices
   * \param[in] cloud_tgt target points with normals, metres
   * \param[in] indices_tgt target indices, as many as indices_src
   * \param[out] transformation_matrix as in the cloud-to-cloud overload */
  void estimateRigidTransformation(const pcl::PointCloud<PointSource>& cloud_src, const pcl::Indices& indices_src,
                                   const pcl::PointCloud<PointTarget>& cloud_tgt, const pcl::Indices& indices_tgt,
                                   Matrix4& transformation_matrix) const override;

  /** \brief Pairs cloud_src[c.index_query] with cloud_tgt[c.index_match] for each correspondence c (its distance is
   * not used).
   * \param[in] cloud_src source points, metres
   * \param[in] cloud_tgt target points with normals, metres
   * \param[in] correspondences the pairs
   * \param[out] transformation_matrix as in the cloud-to-cloud overload */
  void estimateRigidTransformation(const pcl::PointCloud<PointSource>& cloud_src,
                                   const pcl::PointCloud<PointTarget>& cloud_tgt,
                                   const pcl::Correspondences& correspondences,
                                   Matrix4& transformation_matrix) const override;

  /** \brief The rigid transformation of the parameters x = (alpha, beta, gamma, tx, ty, tz):
   * R = Rz(gamma) Ry(beta) Rx(alpha), exactly orthonormal, and t = (tx, ty, tz).
   * \param[in] parameters angles in radians, translation in metres */
  static Matrix4 transformationFromParameters(const Vector6d& parameters);

  /** \brief Below this reciprocal condition number (see the class documentation) the estimate is flagged degenerate
   * and identity is returned (see the class documentation).
   * \param[in] min_reciprocal_condition dimensionless, in [0, 1] (default 1e-6; 0 still rejects an exactly
   *            singular system)
   * \throws std::invalid_argument outside [0, 1] or NaN */
  void setMinimumReciprocalConditionNumber(double min_reciprocal_condition);

  double getMinimumReciprocalConditionNumber() const
  {
    return min_reciprocal_condition_;
  }

  /** \brief Instead of flagging a system with unconstrained directions (eigenvalue below the minimum reciprocal
   * condition number times the largest) degenerate, solve in the constrained subspace and leave the unconstrained
   * directions at zero increment (detail::solvePointToPlaneSystem(); getLastConstraints() says which). Off by default,
   * PCL's all-or-nothing behaviour; the tracker turns it on. */
  void setHoldUnconstrainedDirections(bool hold)
  {
    hold_unconstrained_directions_ = hold;
  }

  bool getHoldUnconstrainedDirections() const
  {
    return hold_unconstrained_directions_;
  }

  /** \brief The eigen-decomposition of the last call's dimensionless system and its held directions. */
  const PointToPlaneConstraints& getLastConstraints() const
  {
    return last_constraints_;
  }

  /** \brief A of the last call: the full symmetric 6x6 sum of a_i a_i^T (rotation rows in m^2 and m, translation
   * rows unitless); zero before the first call. */
  const Matrix6d& getLastSystemMatrix() const
  {
    return last_system_matrix_;
  }

  /** \brief g of the last call: sum of a_i b_i (rotation entries in m^2, translation entries in m). */
  const Vector6d& getLastSystemVector() const
  {
    return last_system_vector_;
  }

  /** \brief x of the last call (radians, metres); zero when the system was degenerate. */
  const Vector6d& getLastParameters() const
  {
    return last_parameters_;
  }

  /** \brief Whether the last call found the system degenerate and returned identity. */
  bool lastSystemWasDegenerate() const
  {
    return last_degenerate_;
  }

  /** \brief The dimensionless reciprocal condition number of the last call's system, in [0, 1] (see the class
   * documentation); 0 when it could not be computed (fewer than 6 pairs, all source points equal). */
  double lastReciprocalConditionNumber() const
  {
    return last_reciprocal_condition_;
  }

  /** \brief RMS of the point-to-plane residuals n . (d - s) of the last call, BEFORE the update, metres; 0 when no
   * pair was usable. */
  double lastRmsResidual() const
  {
    return last_rms_residual_m_;
  }

  /** \brief Pairs used by the last call: those with finite source and target points and a finite target normal. */
  std::size_t lastNumberOfPairs() const
  {
    return last_number_of_pairs_;
  }

  /** \brief Weights each pair with Tukey's biweight of its point-to-plane residual (off by default: the paper's
   * least squares). The scale is 1.4826 times the median absolute residual of the pairs, at least `min_scale_m`
   * metres, and pairs beyond 4.685 scales get no weight: surfaces that the model lacks, lying in front of modelled
   * ones within the rejection gates, then stop pulling the pose. The floor keeps exact synthetic data, whose median
   * residual is micrometres, from down-weighting the millimetre residuals of the first iterations. */
  void setTukeyWeighting(bool enabled, double min_scale_m = 1e-4)
  {
    tukey_weighting_ = enabled;
    tukey_min_scale_m_ = min_scale_m;
  }

  bool getTukeyWeighting() const
  {
    return tukey_weighting_;
  }

  /** \brief The floor of Tukey's residual scale, metres. */
  double getTukeyMinScaleM() const
  {
    return tukey_min_scale_m_;
  }

protected:
  /** \brief Accumulates, checks and solves the system over the pairs the two iterators walk in step. */
  void estimateRigidTransformation(pcl::ConstCloudIterator<PointSource>& source_it,
                                   pcl::ConstCloudIterator<PointTarget>& target_it,
                                   Matrix4& transformation_matrix) const;

  /** \brief Flags the last call degenerate with an empty system (used when the inputs do not match). */
  void resetLastSystem() const;

private:
  /** Logs and resets when the two sides of a pair list differ in size; true then. */
  bool sizesDiffer(std::size_t source_size, const char* source_what, std::size_t target_size, const char* target_what,
                   Matrix4& transformation_matrix) const;

  bool tukey_weighting_ = false;
  double tukey_min_scale_m_ = 1e-4;
  mutable std::vector<double> robust_residuals_m_; // reused between calls
  double min_reciprocal_condition_ = 1e-6;
  bool hold_unconstrained_directions_ = false;

  mutable Matrix6d last_system_matrix_ = Matrix6d::Zero();
  mutable Vector6d last_system_vector_ = Vector6d::Zero();
  mutable Vector6d last_parameters_ = Vector6d::Zero();
  mutable bool last_degenerate_ = true;
  mutable double last_reciprocal_condition_ = 0.0;
  mutable double last_rms_residual_m_ = 0.0;
  mutable std::size_t last_number_of_pairs_ = 0;
  mutable PointToPlaneConstraints last_constraints_;
};

} // namespace cad_tracking
} // namespace pcl

#ifdef PCL_NO_PRECOMPILE
#include <pcl/cad_tracking/registration/impl/transformation_estimation_point_to_plane_cholesky.hpp>
#endif
