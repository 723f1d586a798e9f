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
  // PCL's own members from the settings' defaults (its euclidean_fitness_epsilon_ default is off, as ours).
  max_iterations_ = settings_.max_iterations;
  corr_dist_threshold_ = settings_.max_distance_m;
  synced_max_distance_m_ = corr_dist_threshold_;
  setIncrementEpsilons(settings_.epsilon_translation_m, settings_.epsilon_rotation_deg);
  auto distance_rejector = std::make_shared<pcl::registration::CorrespondenceRejectorDistance>();
  distance_rejector->setMaximumDistance(static_cast<float>(corr_dist_threshold_));
  default_distance_rejector_ = distance_rejector;
  this->addCorrespondenceRejector(distance_rejector);
  auto angle_rejector = std::make_shared<CorrespondenceRejectorNormalAngle>();
  angle_rejector->setMaximumAngleDeg(settings_.max_angle_deg);
  default_angle_rejector_ = angle_rejector;
  this->addCorrespondenceRejector(angle_rejector);
  default_estimation_.reset(new TransformationEstimationPointToPlaneCholesky<PointSource, PointTarget, Scalar>);
  transformation_estimation_ = default_estimation_;
  configureDefaultComponents();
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
template <typename Field, typename Value>
void
ProjectiveIcp<PointSource, PointTarget, Scalar>::setSetting(Field IcpSettings::*field, const Value& value,
                                                            const char* who)
{
  // Configuration, not the per-frame path: the copy keeps settings_ unchanged when the value is refused.
  IcpSettings candidate = settings_;
  candidate.*field = value;
  candidate.validate(who);
  settings_ = std::move(candidate);
}

template <typename PointSource, typename PointTarget, typename Scalar>
void
ProjectiveIcp<PointSource, PointTarget, Scalar>::setSettings(const IcpSettings& settings)
{
  settings.validate("pcl::cad_tracking::ProjectiveIcp::setSettings");
  settings_ = settings;
  max_iterations_ = settings.max_iterations;
  corr_dist_threshold_ = settings.max_distance_m;
  euclidean_fitness_epsilon_ = settings.relative_mse_epsilon;
  setIncrementEpsilons(settings.epsilon_translation_m, settings.epsilon_rotation_deg);
}

template <typename PointSource, typename PointTarget, typename Scalar>
IcpSettings
ProjectiveIcp<PointSource, PointTarget, Scalar>::getSettings() const
{
  IcpSettings settings = settings_;
  const Convergence c = convergence();
  settings.max_iterations = max_iterations_;
  settings.max_distance_m = corr_dist_threshold_;
  settings.epsilon_translation_m = c.translation_m;
  settings.epsilon_rotation_deg = c.rotation_deg;
  settings.relative_mse_epsilon = c.relative_mse;
  return settings;
}

template <typename PointSource, typename PointTarget, typename Scalar>
std::string
ProjectiveIcp<PointSource, PointTarget, Scalar>::takePclSettings()
{
  const int previous_max_iterations = settings_.max_iterations;
  const double previous_max_distance_m = settings_.max_distance_m;
  const double previous_translation_m = settings_.epsilon_translation_m;
  const double previous_rotation_deg = settings_.epsilon_rotation_deg;
  const double previous_relative_mse = settings_.relative_mse_epsilon;
  const Convergence c = convergence();
  settings_.max_iterations = max_iterations_;
  settings_.max_distance_m = corr_dist_threshold_;
  settings_.epsilon_translation_m = c.translation_m;
  settings_.epsilon_rotation_deg = c.rotation_deg;
  settings_.relative_mse_epsilon = c.relative_mse;
  try {
    settings_.validate("PCL's settings (setMaximumIterations, setMaxCorrespondenceDistance, ...)");
  } catch (const std::invalid_argument& error) {
    // Keep settings_ valid for the setters, which validate a copy of it.
    settings_.max_iterations = previous_max_iterations;
    settings_.max_distance_m = previous_max_distance_m;
    settings_.epsilon_translation_m = previous_translation_m;
    settings_.epsilon_rotation_deg = previous_rotation_deg;
    settings_.relative_mse_epsilon = previous_relative_mse;
    return error.what();
  }
  return std::string();
}

template <typename PointSource, typename PointTarget, typename Scalar>
void
ProjectiveIcp<PointSource, PointTarget, Scalar>::configureDefaultComponents()
{
  // Plain assignments, no allocation: the modular path's components read the same settings the fused path reads.
  auto& angle = static_cast<CorrespondenceRejectorNormalAngle&>(*default_angle_rejector_);
  if (angle.getMaximumAngleDeg() != settings_.max_angle_deg)
    angle.setMaximumAngleDeg(settings_.max_angle_deg);
  auto& cholesky = static_cast<TransformationEstimationPointToPlaneCholesky<PointSource, PointTarget, Scalar>&>(
      *default_estimation_);
  cholesky.setTukeyWeighting(settings_.tukey_weighting, settings_.tukey_min_scale_m);
  cholesky.setMinimumReciprocalConditionNumber(settings_.min_reciprocal_condition);
  cholesky.setHoldUnconstrainedDirections(settings_.hold_unconstrained_directions);
}

template <typename PointSource, typename PointTarget, typename Scalar>
void
ProjectiveIcp<PointSource, PointTarget, Scalar>::setIterationsPerLevel(
    const std::vector<int>& iterations_coarse_to_fine)
{
  // The single-level count is PCL's maximum (IcpSettings::max_iterations): one entry is that count, so that
  // setIterationsPerLevel({20}) on single clouds runs 20 iterations, as it reads.
  IcpSettings candidate = settings_;
  candidate.iterations_per_level = iterations_coarse_to_fine;
  if (iterations_coarse_to_fine.size() == 1)
    candidate.max_iterations = iterations_coarse_to_fine.front();
  candidate.validate("pcl::cad_tracking::ProjectiveIcp::setIterationsPerLevel");
  settings_ = std::move(candidate);
  if (iterations_coarse_to_fine.size() == 1)
    max_iterations_ = iterations_coarse_to_fine.front();
}

template <typename PointSource, typename PointTarget, typename Scalar>
void
ProjectiveIcp<PointSource, PointTarget, Scalar>::setSearchRadiusPerLevel(
    const std::vector<int>& radius_px_coarse_to_fine)
{
  setSetting(&IcpSettings::search_radius_px_per_level, radius_px_coarse_to_fine,
             "pcl::cad_tracking::ProjectiveIcp::setSearchRadiusPerLevel");
}

template <typename PointSource, typename PointTarget, typename Scalar>
void
ProjectiveIcp<PointSource, PointTarget, Scalar>::setMaxSourcePoints(std::size_t max_points)
{
  settings_.max_source_points = max_points;
}

template <typename PointSource, typename PointTarget, typename Scalar>
void
ProjectiveIcp<PointSource, PointTarget, Scalar>::setTukeyWeighting(bool enabled, double min_scale_m)
{
  IcpSettings candidate = settings_;
  candidate.tukey_weighting = enabled;
  candidate.tukey_min_scale_m = min_scale_m;
  candidate.validate("pcl::cad_tracking::ProjectiveIcp::setTukeyWeighting");
  settings_ = std::move(candidate);
}

template <typename PointSource, typename PointTarget, typename Scalar>
void
ProjectiveIcp<PointSource, PointTarget, Scalar>::setTukeyMaxLevel(int max_level)
{
  settings_.tukey_max_level = max_level;
}

template <typename PointSource, typename PointTarget, typename Scalar>
void
ProjectiveIcp<PointSource, PointTarget, Scalar>::setMinimumReciprocalConditionNumber(double min_reciprocal_condition)
{
  setSetting(&IcpSettings::min_reciprocal_condition, min_reciprocal_condition,
             "pcl::cad_tracking::ProjectiveIcp::setMinimumReciprocalConditionNumber");
}

template <typename PointSource, typename PointTarget, typename Scalar>
void
ProjectiveIcp<PointSource, PointTarget, Scalar>::setNearMinimumReciprocalConditionNumber(
    double min_reciprocal_condition)
{
  setSetting(&IcpSettings::near_min_reciprocal_condition, min_reciprocal_condition,
             "pcl::cad_tracking::ProjectiveIcp::setNearMinimumReciprocalConditionNumber");
}

template <typename PointSource, typename PointTarget, typename Scalar>
void
ProjectiveIcp<PointSource, PointTarget, Scalar>::setHoldUnconstrainedDirections(bool hold)
{
  settings_.hold_unconstrained_directions = hold;
}

template <typename PointSource, typename PointTarget, typename Scalar>
void
ProjectiveIcp<PointSource, PointTarget, Scalar>::setMinInliers(std::size_t min_inliers)
{
  settings_.min_inliers = min_inliers;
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
  setSetting(&IcpSettings::max_angle_deg, max_angle_deg, "pcl::cad_tracking::ProjectiveIcp::setMaxNormalAngleDeg");
}

template <typename PointSource, typename PointTarget, typename Scalar>
void
ProjectiveIcp<PointSource, PointTarget, Scalar>::setIncrementEpsilons(double translation_m, double rotation_deg)
{
  IcpSettings candidate = settings_;
  candidate.epsilon_translation_m = translation_m;
  candidate.epsilon_rotation_deg = rotation_deg;
  candidate.validate("pcl::cad_tracking::ProjectiveIcp::setIncrementEpsilons");
  // Stored where PCL keeps them (its setters are not virtual); takePclSettings() reads them back at each run.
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
  // The source moved as pcl::Registration::getFitnessScore() moves it (pcl::transformPointCloud, float), so that
  // this and PCL's non-virtual base method, called through a base pointer, give the same value.
  PointCloudSource moved;
  pcl::transformPointCloud(*input_, moved, final_transformation_);
  double sum_squared_m2 = 0.0;
  std::size_t pairs = 0;
  pcl::Indices nearest(1);
  std::vector<float> nearest_squared_m2(1);
  for (const PointSource& point : moved.points) {
    PointTarget query;
    query.x = point.x;
    query.y = point.y;
    query.z = point.z;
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
  auto fail = [&](const std::string& reason) {
    result_.valid = false;
    if (&reason != &result_.failure_reason)
      result_.failure_reason = reason;
    final_transformation_ = guess;
    pcl::transformPointCloudWithNormals(*input_, output, final_transformation_);
    printFailure();
  };
  const std::string settings_problem = takePclSettings();
  if (!settings_problem.empty())
    return fail(settings_problem);
  if (computeFused(output, guess)) {
    printFailure();
    return;
  }

  // The modular back end. Single clouds (plain setInputSource / setInputTarget) are a one-level pyramid run.
  if (source_levels_.empty() || source_levels_.front() != input_)
    source_levels_ = {input_};
  if (target_levels_.empty() || target_levels_.front() != target_)
    target_levels_ = {target_};
  if (!has_intrinsics_)
    return fail(detail::missingIntrinsicsMessage());
  for (const int radius_px : settings_.search_radius_px_per_level)
    if (radius_px != 0)
      return fail("association windows (setSearchRadiusPerLevel) need the fused path, which this configuration "
                  "cannot take (see fusedPathApplies())");
  configureDefaultComponents();

  Matrix4 estimate = guess;
  if (!detail::alignCoarseToFine(settings_, source_levels_.size(), target_levels_.size(), estimate,
                                 result_.failure_reason, [this](int level, int iterations, Matrix4& level_estimate) {
                                   return alignLevel(level, iterations, level_estimate);
                                 }))
    return fail(result_.failure_reason);
  final_transformation_ = estimate;
  result_.valid = true;
  converged_ = true;
  pcl::transformPointCloudWithNormals(*input_, output, final_transformation_);
}

template <typename PointSource, typename PointTarget, typename Scalar>
void
ProjectiveIcp<PointSource, PointTarget, Scalar>::printFailure() const
{
  if (!print_failures_ || result_.valid)
    return;
  // Nothing paired and nothing iterated: the inputs could not be aligned at all (PCL_ERROR, as pcl::Registration
  // reports bad input); otherwise a run that started and failed (PCL_WARN).
  const bool input_problem =
      result_.levels.empty() || (result_.levels.back().iterations == 0 && result_.levels.back().correspondences == 0);
  std::string hint;
  if (last_run_had_clouds_ && !result_.levels.empty()) {
    // NaN normals fail the normal gate pair by pair, so such a run reads as "too few inliers"; say why.
    const std::size_t level = static_cast<std::size_t>(result_.levels.back().level);
    const auto countNaNNormals = [](const auto& cloud, std::size_t& valid) {
      std::size_t nan_normals = 0;
      valid = 0;
      if (!cloud)
        return nan_normals;
      for (const auto& point : cloud->points) {
        if (!pcl::isFinite(point))
          continue;
        ++valid;
        if (!std::isfinite(point.normal_x) || !std::isfinite(point.normal_y) || !std::isfinite(point.normal_z))
          ++nan_normals;
      }
      return nan_normals;
    };
    std::size_t valid_source = 0, valid_target = 0;
    const std::size_t nan_source =
        level < source_levels_.size() ? countNaNNormals(source_levels_[level], valid_source) : 0;
    const std::size_t nan_target =
        level < target_levels_.size() ? countNaNNormals(target_levels_[level], valid_target) : 0;
    if (2 * nan_source > valid_source || 2 * nan_target > valid_target)
      hint = " (" + std::to_string(nan_source) + " of " + std::to_string(valid_source) + " valid source and " +
             std::to_string(nan_target) + " of " + std::to_string(valid_target) +
             " valid target points have NaN normals, which the normal-angle gate rejects: give clouds with normals, "
             "e.g. from depthFrameToPointNormalCloud() or pcl::NormalEstimation)";
  }
  if (input_problem)
    PCL_ERROR("[pcl::cad_tracking::%s::align] %s%s\n", reg_name_.c_str(), result_.failure_reason.c_str(), hint.c_str());
  else
    PCL_WARN("[pcl::cad_tracking::%s::align] %s%s\n", reg_name_.c_str(), result_.failure_reason.c_str(), hint.c_str());
}

template <typename PointSource, typename PointTarget, typename Scalar>
bool
ProjectiveIcp<PointSource, PointTarget, Scalar>::fusedPathApplies() const
{
  if constexpr (std::is_same<PointSource, pcl::PointNormal>::value &&
                std::is_same<PointTarget, pcl::PointNormal>::value && std::is_same<Scalar, float>::value) {
    using Estimation = CorrespondenceEstimationProjective<PointSource, PointTarget, Scalar>;
    // The components this class created, which the settings configure: a component set from outside keeps its own
    // settings, which the fused kernel would not read. The estimation has no settings; its exact type suffices (a
    // user's subclass may change what it computes).
    return use_fused_path_ && has_intrinsics_ && camera_from_target_.isIdentity() && correspondence_estimation_ &&
           typeid(*correspondence_estimation_) == typeid(Estimation) &&
           transformation_estimation_ == default_estimation_ && correspondence_rejectors_.size() == 2 &&
           correspondence_rejectors_[0] == default_distance_rejector_ &&
           correspondence_rejectors_[1] == default_angle_rejector_;
  } else {
    return false;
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
    if (!fused_)
      fused_ = std::make_shared<FusedProjectiveIcp>();
    // The same single-cloud rule as the modular path.
    if (source_levels_.empty() || source_levels_.front() != input_)
      source_levels_ = {input_};
    if (target_levels_.empty() || target_levels_.front() != target_)
      target_levels_ = {target_};
    fused_->setInputSourcePyramid(source_levels_);
    fused_->setInputTargetPyramid(target_levels_);
    fused_->align(settings_, target_intrinsics_, guess);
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
  return alignPyramidsInPlace(source, target, PixelOwnership(), guess);
}

template <typename PointSource, typename PointTarget, typename Scalar>
bool
ProjectiveIcp<PointSource, PointTarget, Scalar>::alignPyramidsInPlace(const DepthPyramid& source,
                                                                      const DepthPyramid& target,
                                                                      const PixelOwnership& ownership,
                                                                      const Matrix4& guess)
{
  if constexpr (std::is_same<Scalar, float>::value) {
    last_run_was_fused_ = false;
    syncMaxCorrespondenceDistance();
    if (!fusedPathApplies())
      return false;
    last_run_had_clouds_ = false;
    const std::string settings_problem = takePclSettings();
    if (!settings_problem.empty()) {
      result_ = ProjectiveIcpResult();
      result_.failure_reason = settings_problem;
      converged_ = false;
      final_transformation_ = guess;
      printFailure();
      return true;
    }
    if (!fused_)
      fused_ = std::make_shared<FusedProjectiveIcp>();
    fused_->setInputSourcePyramid(source);
    fused_->setInputTargetPyramid(target);
    if (ownership.active())
      fused_->setOwnership(ownership);
    fused_->align(settings_, target_intrinsics_, guess);
    fused_->clearOwnership();
    takeFusedResult();
    printFailure();
    return true;
  } else {
    (void)source;
    (void)target;
    (void)ownership;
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
    if (settings_scope.tukey && level > settings_.tukey_max_level)
      cholesky->setTukeyWeighting(false, settings_scope.tukey_min_scale_m);
    if (settings_.near_min_reciprocal_condition >= 0.0)
      cholesky->setMinimumReciprocalConditionNumber(settings_.near_min_reciprocal_condition);
  }
  // With a distance rejector in the chain it is the gate (syncMaxCorrespondenceDistance() gave it PCL's distance) and
  // the estimation reports every pair, as the fused path counts them; without one PCL's distance cuts the estimation.
  bool has_distance_rejector = false;
  for (const auto& rejector : correspondence_rejectors_)
    has_distance_rejector = has_distance_rejector ||
                            std::dynamic_pointer_cast<pcl::registration::CorrespondenceRejectorDistance>(rejector);
  const double estimation_cutoff_m =
      has_distance_rejector ? std::numeric_limits<double>::max() : static_cast<double>(corr_dist_threshold_);
  typename PointCloudSource::Ptr source_transformed(new PointCloudSource);
  pcl::Correspondences pairs;
  // One iteration through PCL's components: transform, associate, reject, estimate; detail::iterateLevel() does the
  // rest, as for the fused path.
  const auto step = [&](const Matrix4& current, ProjectiveIcpLevelReport& level_report, Matrix4& increment) {
    pcl::transformPointCloudWithNormals(*source, *source_transformed, current);
    correspondence_estimation_->setInputSource(source_transformed);
    correspondence_estimation_->determineCorrespondences(pairs, estimation_cutoff_m);
    level_report.correspondences = pairs.size();
    applyRejectors(source_transformed, target, pairs);
    level_report.inliers = pairs.size();
    level_report.inlier_ratio = static_cast<double>(pairs.size()) / static_cast<double>(level_report.valid_source);
    if (pairs.size() < settings_.min_inliers)
      return detail::LevelIterationOutcome::too_few_inliers;

    double sum_squared_residual = 0.0;
    for (const pcl::Correspondence& pair : pairs) {
      const PointSource& s = (*source_transformed)[static_cast<std::size_t>(pair.index_query)];
      const PointTarget& d = (*target)[static_cast<std::size_t>(pair.index_match)];
      const double residual = static_cast<double>(d.normal_x) * (s.x - d.x) +
                              static_cast<double>(d.normal_y) * (s.y - d.y) +
                              static_cast<double>(d.normal_z) * (s.z - d.z);
      sum_squared_residual += residual * residual;
    }
    level_report.rms_residual_m = std::sqrt(sum_squared_residual / static_cast<double>(pairs.size()));

    transformation_estimation_->estimateRigidTransformation(*source_transformed, *target, pairs, increment);
    transformation_ = increment;
    if (cholesky != nullptr) {
      result_.last_system_matrix = cholesky->getLastSystemMatrix();
      result_.last_system_vector = cholesky->getLastSystemVector();
      result_.last_constraints = cholesky->getLastConstraints();
      level_report.held_directions = result_.last_constraints.held_directions;
      if (cholesky->lastSystemWasDegenerate())
        return detail::LevelIterationOutcome::degenerate;
    }
    previous_transformation_ = current;
    return detail::LevelIterationOutcome::increment;
  };
  std::string reason;
  const bool aligned = detail::iterateLevel<Scalar>(settings_, iterations, report, estimate, reason, step);
  nr_iterations_ += report.iterations;
  if (!aligned)
    return failLevel(reason);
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
