#pragma once

#include <pcl/cad_tracking/camera/camera_intrinsics.h>
#include <pcl/cad_tracking/registration/icp_settings.h>
#include <pcl/cad_tracking/registration/pixel_ownership.h>
#include <pcl/cad_tracking/registration/projective_icp_result.h>

#include <memory>

#include <pcl/registration/registration.h>
#include <pcl/search/kdtree.h>

#include <Eigen/Core>

#include <limits>
#include <string>
#include <vector>

namespace pcl {
namespace cad_tracking {

class DepthPyramid;
class FusedProjectiveIcp;

/** \brief Coarse-to-fine projective-association point-to-plane ICP (Korkalo & Kahn 2016, Section 3.4, after
 * KinectFusion) as a pcl::Registration.
 *
 * The source is the raw depth frame's organized cloud with normals, in the raw camera's frame; the target is the
 * rendered model's organized cloud with normals, seen by a camera with known intrinsics. Per iteration the source is
 * transformed by the current estimate, each point is projected with the target camera's intrinsics and paired with
 * the target pixel nearest to the projection (see CorrespondenceEstimationProjective), pairs are filtered by the
 * rejectors (by default: farther than 50 mm, or normals more than 20 degrees apart), and the linearized point-to-plane
 * system is solved by Cholesky (TransformationEstimationPointToPlaneCholesky); the increment is composed onto the
 * estimate. getFinalTransformation() maps source points into the target cloud's frame.
 *
 * Every component is a PCL interface and can be replaced (setCorrespondenceEstimation, addCorrespondenceRejector /
 * clearCorrespondenceRejectors, setTransformationEstimation); with the defaults every threshold means exactly what its
 * name says.
 *
 * PCL's settings keep their meaning (the tests pin each):
 * - setMaxCorrespondenceDistance() (metres; default 0.05, the paper's 50 mm) is the distance gate: it sets the
 *   default CorrespondenceRejectorDistance, and without one it is the correspondence estimation's cut-off.
 * - setTransformationEpsilon() (squared metres) and setTransformationRotationEpsilon() (the cosine of the angle)
 *   stop a level when an increment is below both, with PCL's rule (a rotation epsilon <= 0 means 1 -
 *   transformation epsilon); setIncrementEpsilons() sets the same two in metres and degrees (defaults 1e-6 m,
 *   1e-5 deg). setEuclideanFitnessEpsilon() stops a level when the mean squared point-to-plane residual of the
 *   inliers changes by less than that fraction between two iterations (PCL's relative MSE; off by default).
 *   Both paths read these the same way.
 * - getFitnessScore() is PCL's: the mean squared distance from the aligned source points to their nearest target
 *   points, NaN points skipped on both sides (see its documentation).
 *
 * Pyramids: setInputSourcePyramid / setInputTargetPyramid take one cloud per level (0 = full resolution, each level
 * half the size of the one before, see DepthPyramid); setInputSource / setInputTarget alone give a single level.
 * The iterations per level run coarsest first ({10, 5, 4} by default). One rule for the count: pyramids run
 * getIterationsPerLevel(), a single source and target cloud runs getMaximumIterations() (PCL's setting, which
 * setIterationsPerLevel() with a single entry sets as well).
 *
 * Settings: every setting is stored once, in one IcpSettings (getSettings(), setSettings(); each setter here writes
 * one of its fields and IcpSettings documents what it does and why its default). Both back ends read that object
 * during a run: FusedProjectiveIcp by reference, and the modular path through the default components, which it
 * configures from it. PCL's own settings stay where pcl::Registration keeps them (its setters are not virtual:
 * setMaximumIterations, setMaxCorrespondenceDistance, setTransformationEpsilon, setTransformationRotationEpsilon,
 * setEuclideanFitnessEpsilon), and a run takes them from there into its settings. A component you set yourself keeps
 * its own settings, and the run then takes the modular back end.
 *
 * Failures: align() leaves hasConverged() false and says why in getResult().failure_reason; it also prints the
 * reason through PCL's console, as pcl::Registration does: PCL_ERROR for inputs that cannot be aligned (no target
 * intrinsics, an unorganized or wrongly sized target, a pyramid mismatch, no valid points), PCL_WARN for a run that
 * started but failed (too few inliers, with a hint when the clouds' normals are NaN; a degenerate system).
 * setPrintFailures(false) silences it for a caller that reports failures itself (the trackers).
 *
 * \tparam PointSource, PointTarget point types with x, y, z and normal_x, normal_y, normal_z. Compiled into the library
 *   for pcl::PointNormal, pcl::PointXYZINormal and pcl::PointXYZRGBNormal, source and target of the same type, Scalar
 *   float (PCL_CAD_TRACKING_POINT_NORMAL_TYPES); other types need PCL_NO_PRECOMPILE. Only pcl::PointNormal takes the
 *   fused path. */
template <typename PointSource, typename PointTarget, typename Scalar = float>
class ProjectiveIcp : public pcl::Registration<PointSource, PointTarget, Scalar>
{
public:
  using Ptr = shared_ptr<ProjectiveIcp<PointSource, PointTarget, Scalar>>;
  using ConstPtr = shared_ptr<const ProjectiveIcp<PointSource, PointTarget, Scalar>>;
  using Base = pcl::Registration<PointSource, PointTarget, Scalar>;
  using typename Base::Matrix4;
  using typename Base::PointCloudSource;
  using typename Base::PointCloudSourceConstPtr;
  using typename Base::PointCloudTarget;
  using typename Base::PointCloudTargetConstPtr;

  /** \brief Configures the paper's defaults: projective association, 50 mm and 20 degree rejectors, point-to-plane
   * Cholesky estimation, iterations {10, 5, 4}. */
  ProjectiveIcp();

  /** \brief The source pyramid, level 0 = full resolution; replaces setInputSource(). */
  void setInputSourcePyramid(const std::vector<PointCloudSourceConstPtr>& levels);

  /** \brief The target pyramid, level 0 = full resolution; replaces setInputTarget(). */
  void setInputTargetPyramid(const std::vector<PointCloudTargetConstPtr>& levels);

  /** \brief Full-resolution intrinsics of the camera that sees the target; level l uses scaledToLevel(l). */
  void setTargetIntrinsics(const CameraIntrinsics& intrinsics);

  /** \brief The target camera's pose relative to the target cloud's frame (camera_from_target). Identity (default)
   * when the target cloud is in its camera's frame; the camera_from_model pose when the target is in the model frame,
   * as in the paper. */
  void setCameraFromTarget(const Eigen::Matrix4f& camera_from_target);

  /** \brief Every setting at once (IcpSettings documents each); also sets PCL's own members from the same fields
   * (setMaximumIterations, setMaxCorrespondenceDistance, setIncrementEpsilons, setEuclideanFitnessEpsilon).
   * \throws std::invalid_argument when a field is out of range (IcpSettings::validate()); nothing is changed then */
  void setSettings(const IcpSettings& settings);

  /** \brief The settings the next run reads, PCL's members included. They configure the default components; a
   * component set from outside (setTransformationEstimation, addCorrespondenceRejector) keeps its own settings. */
  IcpSettings getSettings() const;

  // The setters below each write one field of the settings (IcpSettings says what it does and why its default) and
  // throw std::invalid_argument, changing nothing, when the value is out of that field's range.

  /** \brief IcpSettings::iterations_per_level; its size must equal the number of levels of the pyramids given. A
   * single entry also sets getMaximumIterations(), which a single-level run reads (see the class documentation). */
  void setIterationsPerLevel(const std::vector<int>& iterations_coarse_to_fine);

  const std::vector<int>& getIterationsPerLevel() const
  {
    return settings_.iterations_per_level;
  }

  /** \brief IcpSettings::search_radius_px_per_level: the fused path's association windows. The modular path has no
   * window search: with a non-zero radius, a run that cannot take the fused path fails with a message saying so
   * rather than silently associating differently. */
  void setSearchRadiusPerLevel(const std::vector<int>& radius_px_coarse_to_fine);

  /** \brief IcpSettings::max_source_points: the fused path's cap on source points per level; the modular path always
   * uses every point. */
  void setMaxSourcePoints(std::size_t max_points);

  /** \brief IcpSettings::tukey_weighting and tukey_min_scale_m, for the default transformation estimation (both
   * paths). */
  void setTukeyWeighting(bool enabled, double min_scale_m = 1e-4);

  /** \brief IcpSettings::tukey_max_level, on both paths: the modular path switches the Cholesky estimation's weighting
   * per level. */
  void setTukeyMaxLevel(int max_level);

  /** \brief IcpSettings::min_reciprocal_condition, for the default transformation estimation. */
  void setMinimumReciprocalConditionNumber(double min_reciprocal_condition);

  /** \brief IcpSettings::near_min_reciprocal_condition; the modular path has no windows and uses it at every
   * iteration. */
  void setNearMinimumReciprocalConditionNumber(double min_reciprocal_condition);

  /** \brief IcpSettings::hold_unconstrained_directions, for the default transformation estimation. */
  void setHoldUnconstrainedDirections(bool hold);

  /** \brief IcpSettings::max_angle_deg: the angle of the default normal rejector (the fused path's gate); a
   * CorrespondenceRejectorNormalAngle added by the caller keeps its own. */
  void setMaxNormalAngleDeg(double max_angle_deg);

  /** \brief Convergence in units: a level stops early when the increment's translation is below `translation_m` and
   * its rotation below `rotation_deg` (defaults 1e-6 m and 1e-5 degrees). Sets PCL's transformation epsilon to
   * translation_m^2 and its rotation epsilon to cos(rotation_deg), which is what the run reads.
   * \throws std::invalid_argument for negative or non-finite values or an angle above 180 degrees */
  void setIncrementEpsilons(double translation_m, double rotation_deg);

  /** \brief PCL's fitness score of the last align(): the mean of the squared distances (square metres) from each
   * finite source point, moved by getFinalTransformation(), to its nearest finite target point, over the pairs
   * closer than sqrt(max_range); NaN source and target points are skipped (the clouds are organized). Returns
   * std::numeric_limits<double>::max(), as PCL does, when no pair qualifies, when either cloud has no finite point
   * and after alignPyramidsInPlace(), which is given no clouds to score.
   *
   * The target's kd-tree is built on the first call after a new target (projective association needs none).
   * pcl::Registration::getFitnessScore() is not virtual: called through a base reference it is PCL's own loop over
   * the same tree, which gives the same value for a source without NaN points and is undefined for one with them
   * (it reads a neighbour that a NaN query does not have). */
  double getFitnessScore(double max_range = std::numeric_limits<double>::max());

  /** \brief Aligns as pcl::Registration::align() does, after checking the inputs so that a missing one is named
   * with this class's namespace (PCL's own check names pcl::registration::). */
  void align(PointCloudSource& output);
  void align(PointCloudSource& output, const Matrix4& guess);

  /** \brief IcpSettings::min_inliers; fewer makes the result invalid and leaves the estimate at the guess. */
  void setMinInliers(std::size_t min_inliers);

  /** \brief Whether a failed align() prints its reason through PCL_ERROR / PCL_WARN (default true, as
   * pcl::Registration does); false for a caller that reports failures itself. */
  void setPrintFailures(bool print_failures)
  {
    print_failures_ = print_failures;
  }

  /** \brief Whether align() may run the fused path (default true). With the default components (the ones this class
   * created: its projective estimation, the distance and angle rejectors and no others, its Cholesky estimation;
   * camera_from_target identity) and pcl::PointNormal clouds, align() then runs FusedProjectiveIcp: one
   * pass per iteration that associates, rejects and accumulates without building pcl::Correspondences, multi-
   * threaded, with the same result (test_fused_icp). Any other configuration runs the modular PCL path. */
  void setUseFusedPath(bool use_fused_path)
  {
    use_fused_path_ = use_fused_path;
  }

  /** \brief Whether align() would run the fused path with the current components and settings. */
  bool fusedPathApplies() const;

  /** \brief The real-time entry point: when fusedPathApplies(), aligns the two pyramids' vertex and normal maps read in
   * place (DepthPyramidLevel::maps; the pyramids need no clouds) without pcl::Registration::align()'s copies of the
   * full-resolution source into an output cloud, and returns true with getResult() and getFinalTransformation() set
   * as align() would set them. Returns false, and does nothing, otherwise: then give the clouds and call align().
   * \param[in] source the raw frame's pyramid; \param[in] target the rendered frame's pyramid, seen by the camera of
   *  setTargetIntrinsics(); both must stay alive and unchanged during the call */
  bool alignPyramidsInPlace(const DepthPyramid& source, const DepthPyramid& target,
                            const Matrix4& guess = Matrix4::Identity());

  /** \brief The same for one object of a target rendered with several: only its pixels pair, and only the raw pixels
   * no other object owns are sources (PixelOwnership, FusedProjectiveIcp::setOwnership()). The modular path has no
   * ownership: false (nothing done) unless fusedPathApplies(). */
  bool alignPyramidsInPlace(const DepthPyramid& source, const DepthPyramid& target, const PixelOwnership& ownership,
                            const Matrix4& guess = Matrix4::Identity());

  /** \brief True if the last align() ran the fused path. */
  bool lastRunWasFused() const
  {
    return last_run_was_fused_;
  }

  /** \brief Report of the last align(). hasConverged() is true exactly when getResult().valid is. */
  const ProjectiveIcpResult& getResult() const
  {
    return result_;
  }

protected:
  using Base::converged_;
  using Base::corr_dist_threshold_;
  using Base::correspondence_estimation_;
  using Base::correspondence_rejectors_;
  using Base::euclidean_fitness_epsilon_;
  using Base::final_transformation_;
  using Base::input_;
  using Base::max_iterations_;
  using Base::nr_iterations_;
  using Base::previous_transformation_;
  using Base::reg_name_;
  using Base::target_;
  using Base::transformation_;
  using Base::transformation_epsilon_;
  using Base::transformation_estimation_;
  using Base::transformation_rotation_epsilon_;
  using Base::tree_;

  void computeTransformation(PointCloudSource& output, const Matrix4& guess) override;

private:
  /** \brief The convergence settings as the run reads them, from PCL's members (see the class documentation). */
  struct Convergence
  {
    double translation_m = 0.0;
    double rotation_deg = 0.0;
    double relative_mse = 0.0; ///< <= 0: off
  };
  Convergence convergence() const;

  /** Gives PCL's max correspondence distance to the default distance rejectors when it changed since the last run. */
  void syncMaxCorrespondenceDistance();

  /** Takes PCL's own members into settings_ (its setters are not virtual) at the start of a run; returns the reason
   * when the settings cannot run (empty when they can). */
  std::string takePclSettings();

  /** Configures the default components this class created from settings_, for the modular path. */
  void configureDefaultComponents();

  /** Writes one field of settings_ through IcpSettings::validate(); unchanged if it throws. */
  template <typename Field, typename Value>
  void setSetting(Field IcpSettings::*field, const Value& value, const char* who);

  /** Runs the ICP iterations of one level on the modular path; returns false (with result_.failure_reason set) if
   * it failed. */
  bool alignLevel(int level, int iterations, Matrix4& estimate);

  /** Runs the fused path if the configuration allows it (see setUseFusedPath); returns false otherwise. */
  bool computeFused(PointCloudSource& output, const Matrix4& guess);

  /** Prints a failed run's reason through PCL_ERROR or PCL_WARN (see the class documentation). */
  void printFailure() const;

  /** Takes the fused run's result, final transformation and iteration count. */
  void takeFusedResult();

  /** Applies every rejector in order to `pairs`, feeding those that need clouds. */
  void applyRejectors(const PointCloudSourceConstPtr& source_transformed, const PointCloudTargetConstPtr& target,
                      pcl::Correspondences& pairs) const;

  std::vector<PointCloudSourceConstPtr> source_levels_;
  std::vector<PointCloudTargetConstPtr> target_levels_;
  CameraIntrinsics target_intrinsics_;
  bool has_intrinsics_ = false;
  Eigen::Matrix4f camera_from_target_ = Eigen::Matrix4f::Identity();
  IcpSettings settings_;         ///< every setting, read by both back ends (PCL's own members taken in at each run)
  double synced_max_distance_m_; ///< corr_dist_threshold_ as last given to the distance rejectors
  // The components this class created, which settings_ configures; the fused path applies only with these.
  pcl::registration::CorrespondenceRejector::Ptr default_distance_rejector_;
  pcl::registration::CorrespondenceRejector::Ptr default_angle_rejector_;
  typename Base::TransformationEstimationPtr default_estimation_;
  ProjectiveIcpResult result_;
  bool print_failures_ = true;
  bool use_fused_path_ = true;
  bool last_run_was_fused_ = false;
  bool last_run_had_clouds_ = false; // false after alignPyramidsInPlace(): nothing for getFitnessScore() to score
  std::shared_ptr<FusedProjectiveIcp> fused_; // created on first use; keeps its buffers between frames
};

} // namespace cad_tracking
} // namespace pcl

#ifdef PCL_NO_PRECOMPILE
#include <pcl/cad_tracking/registration/impl/projective_icp.hpp>
#endif
