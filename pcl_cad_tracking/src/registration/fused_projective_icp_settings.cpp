// FusedProjectiveIcp's setters: each writes one field of its IcpSettings through IcpSettings::validate(), the one
// place a range is checked, so that a refused value leaves the settings as they were.

#include <pcl/cad_tracking/registration/fused_projective_icp.h>

#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace pcl {
namespace cad_tracking {

void
FusedProjectiveIcp::setTargetIntrinsics(const CameraIntrinsics& intrinsics)
{
  intrinsics.validate("FusedProjectiveIcp::setTargetIntrinsics");
  target_intrinsics_ = intrinsics;
  has_intrinsics_ = true;
}

void
FusedProjectiveIcp::setOwnership(const PixelOwnership& ownership)
{
  if (ownership.object_id == PixelOwnership::kUnowned)
    throw std::invalid_argument("pcl::cad_tracking::FusedProjectiveIcp::setOwnership: object_id " +
                                std::to_string(ownership.object_id) + " is PixelOwnership::kUnowned, no object's id");
  if (!(ownership.other_object_margin_m >= 0.0 && std::isfinite(ownership.other_object_margin_m)) ||
      !(ownership.other_object_margin_ratio >= 0.0 && std::isfinite(ownership.other_object_margin_ratio)))
    throw std::invalid_argument("pcl::cad_tracking::FusedProjectiveIcp::setOwnership: other_object_margin_m and "
                                "other_object_margin_ratio must be finite and >= 0, got " +
                                std::to_string(ownership.other_object_margin_m) + " and " +
                                std::to_string(ownership.other_object_margin_ratio));
  ownership_ = ownership;
}

void
FusedProjectiveIcp::clearOwnership()
{
  ownership_.target_ids_per_level.clear(); // capacity kept
}

void
FusedProjectiveIcp::setSettings(const IcpSettings& settings)
{
  settings.validate("pcl::cad_tracking::FusedProjectiveIcp::setSettings");
  settings_ = settings;
}

namespace {

/** Writes one field through IcpSettings::validate(), the one place its range is checked; unchanged if it throws.
 * Setters are configuration, not the per-frame path: the copy costs nothing that matters. */
template <typename Field, typename Value>
void
setValidated(IcpSettings& settings, Field IcpSettings::*field, const Value& value, const char* who)
{
  IcpSettings candidate = settings;
  candidate.*field = value;
  candidate.validate(who);
  settings = std::move(candidate);
}

} // namespace

void
FusedProjectiveIcp::setIterationsPerLevel(const std::vector<int>& iterations_coarse_to_fine)
{
  IcpSettings candidate = settings_;
  candidate.iterations_per_level = iterations_coarse_to_fine;
  if (iterations_coarse_to_fine.size() == 1) // the single-level count (IcpSettings::max_iterations)
    candidate.max_iterations = iterations_coarse_to_fine.front();
  candidate.validate("pcl::cad_tracking::FusedProjectiveIcp::setIterationsPerLevel");
  settings_ = std::move(candidate);
}

void
FusedProjectiveIcp::setMaximumIterations(int iterations)
{
  setValidated(settings_, &IcpSettings::max_iterations, iterations,
               "pcl::cad_tracking::FusedProjectiveIcp::setMaximumIterations");
}

void
FusedProjectiveIcp::setMaxCorrespondenceDistanceM(double max_distance_m)
{
  setValidated(settings_, &IcpSettings::max_distance_m, max_distance_m,
               "pcl::cad_tracking::FusedProjectiveIcp::setMaxCorrespondenceDistanceM");
}

void
FusedProjectiveIcp::setMaxNormalAngleDeg(double max_angle_deg)
{
  setValidated(settings_, &IcpSettings::max_angle_deg, max_angle_deg,
               "pcl::cad_tracking::FusedProjectiveIcp::setMaxNormalAngleDeg");
}

void
FusedProjectiveIcp::setIncrementEpsilons(double translation_m, double rotation_deg)
{
  IcpSettings candidate = settings_;
  candidate.epsilon_translation_m = translation_m;
  candidate.epsilon_rotation_deg = rotation_deg;
  candidate.validate("pcl::cad_tracking::FusedProjectiveIcp::setIncrementEpsilons");
  settings_ = std::move(candidate);
}

void
FusedProjectiveIcp::setRelativeMseEpsilon(double relative_epsilon)
{
  setValidated(settings_, &IcpSettings::relative_mse_epsilon, relative_epsilon,
               "pcl::cad_tracking::FusedProjectiveIcp::setRelativeMseEpsilon");
}

void
FusedProjectiveIcp::setMinInliers(std::size_t min_inliers)
{
  setValidated(settings_, &IcpSettings::min_inliers, min_inliers,
               "pcl::cad_tracking::FusedProjectiveIcp::setMinInliers");
}

void
FusedProjectiveIcp::setMinimumReciprocalConditionNumber(double min_reciprocal_condition)
{
  setValidated(settings_, &IcpSettings::min_reciprocal_condition, min_reciprocal_condition,
               "pcl::cad_tracking::FusedProjectiveIcp::setMinimumReciprocalConditionNumber");
}

void
FusedProjectiveIcp::setNearMinimumReciprocalConditionNumber(double min_reciprocal_condition)
{
  setValidated(settings_, &IcpSettings::near_min_reciprocal_condition, min_reciprocal_condition,
               "pcl::cad_tracking::FusedProjectiveIcp::setNearMinimumReciprocalConditionNumber");
}

void
FusedProjectiveIcp::setHoldUnconstrainedDirections(bool hold)
{
  settings_.hold_unconstrained_directions = hold;
}

void
FusedProjectiveIcp::setTukeyWeighting(bool enabled, double min_scale_m)
{
  IcpSettings candidate = settings_;
  candidate.tukey_weighting = enabled;
  candidate.tukey_min_scale_m = min_scale_m;
  candidate.validate("pcl::cad_tracking::FusedProjectiveIcp::setTukeyWeighting");
  settings_ = std::move(candidate);
}

void
FusedProjectiveIcp::setMaxSourcePoints(std::size_t max_points)
{
  settings_.max_source_points = max_points;
}

void
FusedProjectiveIcp::setSearchRadiusPerLevel(const std::vector<int>& radius_px_coarse_to_fine)
{
  setValidated(settings_, &IcpSettings::search_radius_px_per_level, radius_px_coarse_to_fine,
               "pcl::cad_tracking::FusedProjectiveIcp::setSearchRadiusPerLevel");
}

void
FusedProjectiveIcp::setTukeyMaxLevel(int max_level)
{
  settings_.tukey_max_level = max_level;
}

} // namespace cad_tracking
} // namespace pcl
