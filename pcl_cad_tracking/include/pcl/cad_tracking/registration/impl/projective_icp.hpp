#pragma once

#include <pcl/cad_tracking/registration/correspondence_estimation_projective.h>
#include <pcl/cad_tracking/registration/correspondence_rejector_normal_angle.h>
#include <pcl/cad_tracking/registration/fused_projective_icp.h>
#include <pcl/cad_tracking/registration/impl/projective_icp_steps.hpp>
#include <pcl/cad_tracking/registration/on_demand_kdtree.h>
#include <pcl/cad_tracking/registration/projective_icp.h>
#include <pcl/cad_tracking/registration/transformation_estimation_point_to_plane_cholesky.h>

#include <pcl/common/transforms.h>
#include <pcl/conversions.h>
#include <pcl/registration/correspondence_estimation_organized_projection.h>
#include <pcl/registration/correspondence_rejection_distance.h>

#include <Eigen/Geometry>

#include <cmath>
#include <stdexcept>
#include <type_traits>
#include <typeinfo>

namespace pcl {
namespace cad_tracking {

template <typename PointSource, typename PointTarget, typename Scalar>
ProjectiveIcp<PointSource, PointTarget, Scalar>::ProjectiveIcp()
{
  reg_name_ = "ProjectiveIcp";
  // Projective association needs no kd-tree; Registration::initCompute() hands every new target to this one, which
  // builds its index only if something searches it (getFitnessScore()), not tens of milliseconds per frame.
  this->setSearchMethodTarget(typename Base::KdTreePtr(new OnDemandKdTree<PointTarget>), false);
  correspondence_estimation_.reset(new CorrespondenceEstimationProjective<PointSource, PointTarget, Scalar>);
  corr_dist_threshold_ = synced_max_distance_m_;
  setIncrementEpsilons(1e-6, 1e-5);
  auto distance_rejector = std::make_shared<pcl::registration::CorrespondenceRejectorDistance>();
  distance_rejector->setMaximumDistance(static_cast<float>(corr_dist_threshold_));
  this->addCorrespondenceRejector(distance_rejector);
  auto angle_rejector = std::make_shared<CorrespondenceRejectorNormalAngle>();
  angle_rejector->setMaximumAngleDeg(max_angle_deg_);
  this->addCorrespondenceRejector(angle_rejector);
  transformation_estimation_.reset(new TransformationEstimationPointToPlaneCholesky<PointSource, PointTarget, Scalar>);
}

template <typename PointSource, typename PointTarget, typename Scalar>
void
ProjectiveIcp<PointSource, PointTarget, Scalar>::setInputSourcePyramid(
    const std::vector<PointCloudSourceConstPtr>& levels)
{
  source_levels_ = levels;
  if (!levels.empty())
    Base::setInputSource(levels.front());
}

template <typename PointSource, typename PointTarget, typename Scalar>
void
ProjectiveIcp<PointSource, PointTarget, Scalar>::setInputTargetPyramid(
    const std::vector<PointCloudTargetConstPtr>& levels)
{
  target_levels_ = levels;
  if (!levels.empty())
    Base::setInputTarget(levels.front());
}

template <typename PointSource, typename PointTarget, typename Scalar>
void
ProjectiveIcp<PointSource, PointTarget, Scalar>::setTargetIntrinsics(const CameraIntrinsics& intrinsics)
{
  intrinsics.validate("ProjectiveIcp::setTargetIntrinsics");
  target_intrinsics_ = intrinsics;
  has_intrinsics_ = true;
}

template <typename PointSource, typename PointTarget, typename Scalar>
void
ProjectiveIcp<PointSource, PointTarget, Scalar>::setCameraFromTarget(const Eigen::Matrix4f& camera_from_target)
{
  camera_from_target_ = camera_from_target;
}

template <typename PointSource, typename PointTarget, typename Scalar>
void
ProjectiveIcp<PointSource, PointTarget, Scalar>::setIterationsPerLevel(
    const std::vector<int>& iterations_coarse_to_fine)
{
  for (const int iterations : iterations_coarse_to_fine)
    if (iterations < 0)
      throw std::invalid_argument("ProjectiveIcp::setIterationsPerLevel: iteration counts must be >= 0");
  iterations_per_level_ = iterations_coarse_to_fine;
}

template <typename PointSource, typename PointTarget, typename Scalar>
void
ProjectiveIcp<PointSource, PointTarget, Scalar>::syncMaxCorrespondenceDistance()
{
  // pcl::Registration::setMaxCorrespondenceDistance() is not virtual: the new value is picked up here, at the start
  // of a run, so that the one setter PCL users know is the distance gate.
  if (corr_dist_threshold_ == synced_max_distance_m_)
    return;
  for (const auto& rejector : correspondence_rejectors_)
    if (auto distance = std::dynamic_pointer_cast<pcl::registration::CorrespondenceRejectorDistance>(rejector))
      distance->setMaximumDistance(static_cast<float>(corr_dist_threshold_));
  synced_max_distance_m_ = corr_dist_threshold_;
}

template <typename PointSource, typename PointTarget, typename Scalar>
typename ProjectiveIcp<PointSource, PointTarget, Scalar>::Convergence
ProjectiveIcp<PointSource, PointTarget, Scalar>::convergence() const
{
  // PCL's DefaultConvergenceCriteria: the translation epsilon bounds the squared translation; the rotation epsilon is
  // a cosine, and when it is not positive, 1 - transformation epsilon stands in for it (pcl::IterativeClosestPoint).
  Convergence c;
  c.translation_m = std::sqrt(std::max(0.0, transformation_epsilon_));
  const double cos_threshold =
      transformation_rotation_epsilon_ > 0.0 ? transformation_rotation_epsilon_ : 1.0 - transformation_epsilon_;
  c.rotation_deg = std::acos(std::min(1.0, std::max(-1.0, cos_threshold))) * 180.0 / 3.14159265358979323846;
  c.relative_mse = euclidean_fitness_epsilon_;
  return c;
}

template <typename PointSource, typename PointTarget, typename Scalar>
void
ProjectiveIcp<PointSource, PointTarget, Scalar>::setMaxNormalAngleDeg(double max_angle_deg)
{
  max_angle_deg_ = max_angle_deg;
  for (const auto& rejector : correspondence_rejectors_)
    if (auto angle = std::dynamic_pointer_cast<CorrespondenceRejectorNormalAngle>(rejector))
      angle->setMaximumAngleDeg(max_angle_deg);
}

template <typename PointSource, typename PointTarget, typename Scalar>
void
ProjectiveIcp<PointSource, PointTarget, Scalar>::setIncrementEpsilons(double translation_m, double rotation_deg)
{
  if (!(translation_m >= 0.0 && translation_m < 1e100) || !(rotation_deg >= 0.0 && rotation_deg <= 180.0))
    throw std::invalid_argument("pcl::cad_tracking::ProjectiveIcp::setIncrementEpsilons: need a translation >= 0 m "
                                "and a rotation in [0, 180] degrees, got " +
                                std::to_string(translation_m) + " m and " + std::to_string(rotation_deg) + " deg");
  transformation_epsilon_ = translation_m * translation_m;
  transformation_rotation_epsilon_ = std::cos(rotation_deg * 3.14159265358979323846 / 180.0);
  // cos(0) = 1 is a valid threshold (only an exact zero rotation converges); PCL reads <= 0 as "derive it", so keep
  // a tiny positive cosine for 180 degrees.
  if (transformation_rotation_epsilon_ <= 0.0)
    transformation_rotation_epsilon_ = std::numeric_limits<double>::min();
}

template <typename PointSource, typename PointTarget, typename Scalar>
void
ProjectiveIcp<PointSource, PointTarget, Scalar>::align(PointCloudSource& output)
{
  align(output, Matrix4::Identity());
}

template <typename PointSource, typename PointTarget, typename Scalar>
void
ProjectiveIcp<PointSource, PointTarget, Scalar>::align(PointCloudSource& output, const Matrix4& guess)
{
  if (!input_ || !target_) {
    PCL_ERROR("[pcl::cad_tracking::%s::align] No input %s was given (setInputSource / setInputSourcePyramid, "
              "setInputTarget / setInputTargetPyramid).\n",
              reg_name_.c_str(), !input_ ? "source" : "target");
    converged_ = false;
    result_ = ProjectiveIcpResult();
    result_.failure_reason = std::string("no input ") + (!input_ ? "source" : "target") + " was given";
    return;
  }
  Base::align(output, guess);
}

template <typename PointSource, typename PointTarget, typename Scalar>
double
ProjectiveIcp<PointSource, PointTarget, Scalar>::getFitnessScore(double max_range)
{
  if (!last_run_had_clouds_ || !input_ || !target_ || !tree_)
    return std::numeric_limits<double>::max();
  // Registration::initCompute() gave the target to the on-demand tree; a user's replacement tree may not have it.
  if (tree_->getInputCloud() != target_)
    tree_->setInputCloud(target_);
  double sum_squared_m2 = 0.0;
  std::size_t pairs = 0;
  pcl::Indices nearest(1);
  std::vector<float> nearest_squared_m2(1);
  const Eigen::Matrix<Scalar, 4, 4> target_from_source = final_transformation_;
  for (const PointSource& point : input_->points) {
    if (!pcl::isFinite(point))
      continue;
    PointSource moved = point;
    moved.getVector3fMap() =
        (target_from_source.template topLeftCorner<3, 3>() * point.getVector3fMap().template cast<Scalar>() +
         target_from_source.template topRightCorner<3, 1>())
            .template cast<float>();
    PointTarget query;
    query.x = moved.x;
    query.y = moved.y;
    query.z = moved.z;
    if (!pcl::isFinite(query) || tree_->nearestKSearch(query, 1, nearest, nearest_squared_m2) < 1)
      continue;
    if (nearest_squared_m2[0] <= max_range) {
      sum_squared_m2 += nearest_squared_m2[0];
      ++pairs;
    }
  }
  return pairs > 0 ? sum_squared_m2 / static_cast<double>(pairs) : std::numeric_limits<double>::max();
}

template <typename PointSource, typename PointTarget, typename Scalar>
void
ProjectiveIcp<PointSource, PointTarget, Scalar>::computeTransformation(PointCloudSource& output, const Matrix4& guess)
{
  result_ = ProjectiveIcpResult();
  nr_iterations_ = 0;
  converged_ = false;
  final_transformation_ = guess;
  last_run_was_fused_ = false;
  last_run_had_clouds_ = true;
  syncMaxCorrespondenceDistance();
  if (computeFused(output, guess))
    return;

  // Single clouds (plain setInputSource / setInputTarget) are a one-level pyramid run for getMaximumIterations().
  if (source_levels_.empty() || source_levels_.front() != input_)
    source_levels_ = {input_};
  if (target_levels_.empty() || target_levels_.front() != target_)
    target_levels_ = {target_};
  std::vector<int> iterations = iterations_per_level_;
  if (source_levels_.size() == 1 && target_levels_.size() == 1)
    iterations = {this->max_iterations_};

  auto fail = [&](const std::string& reason) {
    result_.valid = false;
    result_.failure_reason = reason;
    final_transformation_ = guess;
    pcl::transformPointCloudWithNormals(*input_, output, final_transformation_);
  };
  const std::string input_problem =
      detail::checkIcpInputs(has_intrinsics_, source_levels_.size(), target_levels_.size(), iterations.size());
  if (!input_problem.empty())
    return fail(input_problem);
  for (const int radius_px : search_radius_per_level_)
    if (radius_px != 0)
      return fail("association windows (setSearchRadiusPerLevel) need the fused path, which this configuration "
                  "cannot take (see fusedPathApplies())");

  Matrix4 estimate = guess;
  const int num_levels = static_cast<int>(source_levels_.size());
  for (int i = 0; i < num_levels; ++i) {
    const int level = num_levels - 1 - i; // coarsest first
    if (iterations[static_cast<std::size_t>(i)] == 0)
      continue;
    if (!alignLevel(level, iterations[static_cast<std::size_t>(i)], estimate))
      return fail(result_.failure_reason);
  }
  final_transformation_ = estimate;
  result_.valid = true;
  converged_ = true;
  pcl::transformPointCloudWithNormals(*input_, output, final_transformation_);
}

template <typename PointSource, typename PointTarget, typename Scalar>
bool
ProjectiveIcp<PointSource, PointTarget, Scalar>::fusedPathApplies() const
{
  if constexpr (std::is_same<PointSource, pcl::PointNormal>::value &&
                std::is_same<PointTarget, pcl::PointNormal>::value && std::is_same<Scalar, float>::value) {
    using Estimation = CorrespondenceEstimationProjective<PointSource, PointTarget, Scalar>;
    using Cholesky = TransformationEstimationPointToPlaneCholesky<PointSource, PointTarget, Scalar>;
    // Exact types, not dynamic_cast: a user's subclass of a default component may change what it computes.
    return use_fused_path_ && has_intrinsics_ && camera_from_target_.isIdentity() && correspondence_estimation_ &&
           typeid(*correspondence_estimation_) == typeid(Estimation) && transformation_estimation_ &&
           typeid(*transformation_estimation_) == typeid(Cholesky) && correspondence_rejectors_.size() == 2 &&
           typeid(*correspondence_rejectors_[0]) == typeid(pcl::registration::CorrespondenceRejectorDistance) &&
           typeid(*correspondence_rejectors_[1]) == typeid(CorrespondenceRejectorNormalAngle);
  } else {
    return false;
  }
}

template <typename PointSource, typename PointTarget, typename Scalar>
void
ProjectiveIcp<PointSource, PointTarget, Scalar>::configureFused()
{
  if constexpr (std::is_same<PointSource, pcl::PointNormal>::value &&
                std::is_same<PointTarget, pcl::PointNormal>::value && std::is_same<Scalar, float>::value) {
    using Cholesky = TransformationEstimationPointToPlaneCholesky<PointSource, PointTarget, Scalar>;
    const auto& distance =
        static_cast<const pcl::registration::CorrespondenceRejectorDistance&>(*correspondence_rejectors_[0]);
    const auto& angle = static_cast<const CorrespondenceRejectorNormalAngle&>(*correspondence_rejectors_[1]);
    const auto& cholesky = static_cast<const Cholesky&>(*transformation_estimation_);
    if (!fused_)
      fused_ = std::make_shared<FusedProjectiveIcp>();
    fused_->setTargetIntrinsics(target_intrinsics_);
    fused_->setIterationsPerLevel(iterations_per_level_);
    fused_->setMaximumIterations(this->max_iterations_);
    // The estimation's cut-off and the rejector's gate both apply; after syncMaxCorrespondenceDistance() they agree
    // unless the rejector was set directly.
    fused_->setMaxCorrespondenceDistanceM(
        std::min(corr_dist_threshold_, static_cast<double>(distance.getMaximumDistance())));
    fused_->setMaxNormalAngleDeg(angle.getMaximumAngleDeg());
    const Convergence c = convergence();
    fused_->setIncrementEpsilons(c.translation_m, c.rotation_deg);
    fused_->setRelativeMseEpsilon(c.relative_mse);
    fused_->setMinInliers(min_inliers_);
    fused_->setMinimumReciprocalConditionNumber(cholesky.getMinimumReciprocalConditionNumber());
    fused_->setHoldUnconstrainedDirections(cholesky.getHoldUnconstrainedDirections());
    fused_->setTukeyWeighting(cholesky.getTukeyWeighting(), cholesky.getTukeyMinScaleM());
    fused_->setTukeyMaxLevel(tukey_max_level_);
    fused_->setNearMinimumReciprocalConditionNumber(near_min_reciprocal_condition_);
    fused_->setSearchRadiusPerLevel(search_radius_per_level_);
    fused_->setMaxSourcePoints(max_source_points_);
  }
}

template <typename PointSource, typename PointTarget, typename Scalar>
void
ProjectiveIcp<PointSource, PointTarget, Scalar>::takeFusedResult()
{
  if constexpr (std::is_same<Scalar, float>::value) {
    result_ = fused_->getResult();
    converged_ = fused_->hasConverged();
    final_transformation_ = fused_->getFinalTransformation();
    nr_iterations_ = 0;
    for (const ProjectiveIcpLevelReport& level : result_.levels)
      nr_iterations_ += level.iterations;
    last_run_was_fused_ = true;
  }
}

template <typename PointSource, typename PointTarget, typename Scalar>
bool
ProjectiveIcp<PointSource, PointTarget, Scalar>::computeFused(PointCloudSource& output, const Matrix4& guess)
{
  if constexpr (std::is_same<PointSource, pcl::PointNormal>::value &&
                std::is_same<PointTarget, pcl::PointNormal>::value && std::is_same<Scalar, float>::value) {
    if (!fusedPathApplies())
      return false;
    configureFused();
    // The same single-cloud rule as the modular path.
    if (source_levels_.empty() || source_levels_.front() != input_)
      source_levels_ = {input_};
    if (target_levels_.empty() || target_levels_.front() != target_)
      target_levels_ = {target_};
    fused_->setInputSourcePyramid(source_levels_);
    fused_->setInputTargetPyramid(target_levels_);
    fused_->align(guess);
    takeFusedResult();
    pcl::transformPointCloudWithNormals(*input_, output, final_transformation_);
    return true;
  } else {
    (void)output;
    (void)guess;
    return false;
  }
}

template <typename PointSource, typename PointTarget, typename Scalar>
bool
ProjectiveIcp<PointSource, PointTarget, Scalar>::alignPyramidsInPlace(const DepthPyramid& source,
                                                                      const DepthPyramid& target, const Matrix4& guess)
{
  if constexpr (std::is_same<Scalar, float>::value) {
    last_run_was_fused_ = false;
    syncMaxCorrespondenceDistance();
    if (!fusedPathApplies())
      return false;
    last_run_had_clouds_ = false;
    configureFused();
    fused_->setInputSourcePyramid(source);
    fused_->setInputTargetPyramid(target);
    fused_->align(guess);
    takeFusedResult();
    return true;
  } else {
    (void)source;
    (void)target;
    (void)guess;
    return false;
  }
}

template <typename PointSource, typename PointTarget, typename Scalar>
bool
ProjectiveIcp<PointSource, PointTarget, Scalar>::alignLevel(int level, int iterations, Matrix4& estimate)
{
  const PointCloudSourceConstPtr& source = source_levels_[static_cast<std::size_t>(level)];
  const PointCloudTargetConstPtr& target = target_levels_[static_cast<std::size_t>(level)];
  ProjectiveIcpLevelReport report;
  report.level = level;
  auto failLevel = [&](const std::string& reason) {
    result_.failure_reason = detail::levelFailureMessage(level, reason);
    result_.levels.push_back(report);
    return false;
  };
  if (!source || !target)
    return failLevel("missing source or target cloud");
  const CameraIntrinsics intrinsics = target_intrinsics_.scaledToLevel(level);
  for (const PointSource& point : source->points)
    report.valid_source += pcl::isFinite(point) ? 1 : 0;
  for (const PointTarget& point : target->points)
    report.valid_target += pcl::isFinite(point) ? 1 : 0;
  const std::string level_problem = detail::checkIcpLevel(intrinsics, target->isOrganized(), target->width,
                                                          target->height, report.valid_source, report.valid_target);
  if (!level_problem.empty())
    return failLevel(level_problem);

  // The projective association needs this level's camera; PCL's own organized projection has no pose for it.
  if (auto ours = std::dynamic_pointer_cast<CorrespondenceEstimationProjective<PointSource, PointTarget, Scalar>>(
          correspondence_estimation_)) {
    ours->setIntrinsics(intrinsics);
    ours->setCameraFromTarget(camera_from_target_);
  } else if (auto stock = std::dynamic_pointer_cast<
                 pcl::registration::CorrespondenceEstimationOrganizedProjection<PointSource, PointTarget, Scalar>>(
                 correspondence_estimation_)) {
    if (!camera_from_target_.isIdentity())
      return failLevel("pcl::CorrespondenceEstimationOrganizedProjection cannot take a camera_from_target pose");
    stock->setFocalLengths(static_cast<float>(intrinsics.fx), static_cast<float>(intrinsics.fy));
    stock->setCameraCenters(static_cast<float>(intrinsics.cx), static_cast<float>(intrinsics.cy));
  }
  correspondence_estimation_->setInputTarget(target);

  auto* cholesky = dynamic_cast<TransformationEstimationPointToPlaneCholesky<PointSource, PointTarget, Scalar>*>(
      transformation_estimation_.get());
  // The estimation's per-level settings, set for this level and restored after it however it ends: Tukey's weighting
  // (setTukeyMaxLevel) and the conditioning threshold near the solution (setNearMinimumReciprocalConditionNumber;
  // this path has no windows, so every iteration).
  struct EstimationSettingsScope
  {
    TransformationEstimationPointToPlaneCholesky<PointSource, PointTarget, Scalar>* estimation = nullptr;
    bool tukey = false;
    double tukey_min_scale_m = 0.0;
    double min_reciprocal_condition = 0.0;
    ~EstimationSettingsScope()
    {
      if (estimation == nullptr)
        return;
      estimation->setTukeyWeighting(tukey, tukey_min_scale_m);
      estimation->setMinimumReciprocalConditionNumber(min_reciprocal_condition);
    }
  } settings_scope;
  if (cholesky != nullptr) {
    settings_scope.estimation = cholesky;
    settings_scope.tukey = cholesky->getTukeyWeighting();
    settings_scope.tukey_min_scale_m = cholesky->getTukeyMinScaleM();
    settings_scope.min_reciprocal_condition = cholesky->getMinimumReciprocalConditionNumber();
    if (settings_scope.tukey && level > tukey_max_level_)
      cholesky->setTukeyWeighting(false, settings_scope.tukey_min_scale_m);
    if (near_min_reciprocal_condition_ >= 0.0)
      cholesky->setMinimumReciprocalConditionNumber(near_min_reciprocal_condition_);
  }
  // With a distance rejector in the chain it is the gate (syncMaxCorrespondenceDistance() gave it PCL's distance) and
  // the estimation reports every pair, as the fused path counts them; without one PCL's distance cuts the estimation.
  bool has_distance_rejector = false;
  for (const auto& rejector : correspondence_rejectors_)
    has_distance_rejector = has_distance_rejector ||
                            std::dynamic_pointer_cast<pcl::registration::CorrespondenceRejectorDistance>(rejector);
  const double estimation_cutoff_m =
      has_distance_rejector ? std::numeric_limits<double>::max() : static_cast<double>(corr_dist_threshold_);
  const Convergence convergence_settings = convergence();
  double previous_mse_m2 = -1.0;
  typename PointCloudSource::Ptr source_transformed(new PointCloudSource);
  pcl::Correspondences pairs;
  for (int iteration = 0; iteration < iterations; ++iteration) {
    pcl::transformPointCloudWithNormals(*source, *source_transformed, estimate);
    correspondence_estimation_->setInputSource(source_transformed);
    correspondence_estimation_->determineCorrespondences(pairs, estimation_cutoff_m);
    report.correspondences = pairs.size();
    applyRejectors(source_transformed, target, pairs);
    report.inliers = pairs.size();
    report.inlier_ratio = static_cast<double>(pairs.size()) / static_cast<double>(report.valid_source);
    if (pairs.size() < min_inliers_)
      return failLevel(detail::tooFewInliersMessage(pairs.size(), report.correspondences, min_inliers_));

    double sum_squared_residual = 0.0;
    for (const pcl::Correspondence& pair : pairs) {
      const PointSource& s = (*source_transformed)[static_cast<std::size_t>(pair.index_query)];
      const PointTarget& d = (*target)[static_cast<std::size_t>(pair.index_match)];
      const double residual = static_cast<double>(d.normal_x) * (s.x - d.x) +
                              static_cast<double>(d.normal_y) * (s.y - d.y) +
                              static_cast<double>(d.normal_z) * (s.z - d.z);
      sum_squared_residual += residual * residual;
    }
    report.rms_residual_m = std::sqrt(sum_squared_residual / static_cast<double>(pairs.size()));

    transformation_estimation_->estimateRigidTransformation(*source_transformed, *target, pairs, transformation_);
    if (cholesky != nullptr) {
      result_.last_system_matrix = cholesky->getLastSystemMatrix();
      result_.last_system_vector = cholesky->getLastSystemVector();
      result_.last_constraints = cholesky->getLastConstraints();
      report.held_directions = result_.last_constraints.held_directions;
      if (cholesky->lastSystemWasDegenerate())
        return failLevel(detail::degenerateSystemMessage());
    }
    if (!transformation_.allFinite())
      return failLevel(detail::nonFiniteIncrementMessage());

    previous_transformation_ = estimate;
    const double mse_m2 = report.rms_residual_m * report.rms_residual_m;
    const bool converged =
        detail::composeIncrement<Scalar>(transformation_, estimate, convergence_settings.translation_m,
                                         convergence_settings.rotation_deg) ||
        detail::relativeMseConverged(previous_mse_m2, mse_m2, convergence_settings.relative_mse);
    previous_mse_m2 = mse_m2;
    ++report.iterations;
    ++nr_iterations_;
    if (converged) {
      report.reached_epsilon = true;
      break;
    }
  }
  result_.levels.push_back(report);
  return true;
}

template <typename PointSource, typename PointTarget, typename Scalar>
void
ProjectiveIcp<PointSource, PointTarget, Scalar>::applyRejectors(const PointCloudSourceConstPtr& source_transformed,
                                                                const PointCloudTargetConstPtr& target,
                                                                pcl::Correspondences& pairs) const
{
  // Our projective estimation stores exact squared distances, which is what CorrespondenceRejectorDistance compares
  // against its squared threshold; it then needs no clouds. Fed clouds, that rejector recomputes every distance from
  // them (how pcl::IterativeClosestPoint uses it, and what keeps it right behind estimators that store plain
  // distances, such as PCL's organized projection), at the price of converting both clouds every iteration.
  const bool distances_are_squared =
      std::dynamic_pointer_cast<CorrespondenceEstimationProjective<PointSource, PointTarget, Scalar>>(
          correspondence_estimation_) != nullptr;
  pcl::PCLPointCloud2::Ptr source_blob, target_blob;
  for (const auto& rejector : correspondence_rejectors_) {
    if (auto angle = std::dynamic_pointer_cast<CorrespondenceRejectorNormalAngle>(rejector)) {
      angle->setInputSource(source_transformed);
      angle->setInputTarget(target);
    } else if (!(distances_are_squared &&
                 std::dynamic_pointer_cast<pcl::registration::CorrespondenceRejectorDistance>(rejector))) {
      // A user's rejector that needs the clouds gets them in PCL's generic form, as pcl::IterativeClosestPoint does.
      if ((rejector->requiresSourcePoints() || rejector->requiresSourceNormals()) && !source_blob) {
        source_blob.reset(new pcl::PCLPointCloud2);
        pcl::toPCLPointCloud2(*source_transformed, *source_blob);
      }
      if ((rejector->requiresTargetPoints() || rejector->requiresTargetNormals()) && !target_blob) {
        target_blob.reset(new pcl::PCLPointCloud2);
        pcl::toPCLPointCloud2(*target, *target_blob);
      }
      if (rejector->requiresSourcePoints())
        rejector->setSourcePoints(source_blob);
      if (rejector->requiresSourceNormals())
        rejector->setSourceNormals(source_blob);
      if (rejector->requiresTargetPoints())
        rejector->setTargetPoints(target_blob);
      if (rejector->requiresTargetNormals())
        rejector->setTargetNormals(target_blob);
    }
    pcl::Correspondences kept;
    rejector->getRemainingCorrespondences(pairs, kept);
    pairs.swap(kept);
  }
}

} // namespace cad_tracking
} // namespace pcl
