#pragma once

// When a pose reported `tracking` counts as wrong, in the several-objects issue's terms: beyond 10 mm or 5 degrees of
// the truth, or for a symmetric object (whose pose error a symmetry inflates) an ADD-S beyond 10 mm. pcl_cad_track's
// several-object summary and pcl_cad_benchmark_multi_object count by the same rule.

namespace pcl {
namespace cad_tracking {
namespace examples {

constexpr double kWrongPoseTranslationMm = 10.0;
constexpr double kWrongPoseRotationDeg = 5.0;

/** \brief An estimate `translation_error_mm` / `rotation_error_deg` / `adds_mm` from the truth is wrong. */
inline bool
isWrongPose(double translation_error_mm, double rotation_error_deg, double adds_mm, bool symmetric)
{
  return symmetric ? adds_mm > kWrongPoseTranslationMm
                   : translation_error_mm > kWrongPoseTranslationMm || rotation_error_deg > kWrongPoseRotationDeg;
}

} // namespace examples
} // namespace cad_tracking
} // namespace pcl
