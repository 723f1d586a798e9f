#include <pcl/cad_tracking/registration/icp_settings.h>

#include <cmath>
#include <stdexcept>
#include <string>

namespace pcl {
namespace cad_tracking {

IcpSettings
IcpSettings::forTracking()
{
  IcpSettings settings;
  settings.tukey_weighting = true;
  settings.tukey_max_level = 1;
  settings.search_radius_px_per_level = {10, 2, 0};
  settings.max_source_points = 65536;
  settings.near_min_reciprocal_condition = 3e-4;
  settings.hold_unconstrained_directions = true;
  return settings;
}

void
IcpSettings::validate(const char* who) const
{
  const auto fail = [who](const char* field, const std::string& rule, const std::string& value) {
    throw std::invalid_argument(std::string(who) + ": " + field + " must be " + rule + ", got " + value);
  };
  for (const int iterations : iterations_per_level)
    if (iterations < 0)
      fail("iterations_per_level", "a list of counts >= 0", std::to_string(iterations));
  if (max_iterations < 0)
    fail("max_iterations", ">= 0", std::to_string(max_iterations));
  // A single-level run reads max_iterations; a one-entry schedule that says otherwise would be silently ignored.
  if (iterations_per_level.size() == 1 && iterations_per_level.front() != max_iterations)
    fail("max_iterations",
         "the single entry of iterations_per_level (" + std::to_string(iterations_per_level.front()) +
             "), which a single-level run would otherwise ignore",
         std::to_string(max_iterations));
  if (!(max_distance_m > 0.0 && std::isfinite(max_distance_m)))
    fail("max_distance_m", "a finite distance > 0 m", std::to_string(max_distance_m));
  if (!(max_angle_deg >= 0.0 && max_angle_deg <= 180.0))
    fail("max_angle_deg", "in [0, 180] degrees", std::to_string(max_angle_deg));
  if (!(epsilon_translation_m >= 0.0 && std::isfinite(epsilon_translation_m)))
    fail("epsilon_translation_m", "a finite distance >= 0 m", std::to_string(epsilon_translation_m));
  if (!(epsilon_rotation_deg >= 0.0 && epsilon_rotation_deg <= 180.0))
    fail("epsilon_rotation_deg", "in [0, 180] degrees", std::to_string(epsilon_rotation_deg));
  if (std::isnan(relative_mse_epsilon))
    fail("relative_mse_epsilon", "a number (<= 0: off)", std::to_string(relative_mse_epsilon));
  if (!(min_reciprocal_condition >= 0.0 && min_reciprocal_condition <= 1.0))
    fail("min_reciprocal_condition", "in [0, 1]", std::to_string(min_reciprocal_condition));
  if (!(near_min_reciprocal_condition <= 1.0))
    fail("near_min_reciprocal_condition", "at most 1 (negative: off)", std::to_string(near_min_reciprocal_condition));
  if (!(tukey_min_scale_m >= 0.0 && std::isfinite(tukey_min_scale_m)))
    fail("tukey_min_scale_m", "a finite scale >= 0 m", std::to_string(tukey_min_scale_m));
  for (const int radius_px : search_radius_px_per_level)
    if (radius_px < 0 || radius_px > kMaxSearchRadiusPx)
      fail("search_radius_px_per_level", "a list of radii in [0, " + std::to_string(kMaxSearchRadiusPx) + "] px",
           std::to_string(radius_px));
}

} // namespace cad_tracking
} // namespace pcl
