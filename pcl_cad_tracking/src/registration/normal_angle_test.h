#pragma once

// The normal-angle gate shared by CorrespondenceRejectorNormalAngle and FusedProjectiveIcp, so that both paths keep
// exactly the same pairs.

namespace pcl {
namespace cad_tracking {
namespace detail {

/** \brief Whether two normals are within the angle whose cosine is `min_cosine`, for normals of any length:
 * a . b >= min_cosine |a| |b|, tested as (a . b)^2 against min_cosine^2 |a|^2 |b|^2 with the sign of a . b, which is
 * the same inequality without the two square roots (they cost as much as the rest of the fused ICP's per-pair work).
 * \param[in] dot a . b
 * \param[in] squared_length_product |a|^2 |b|^2; not positive (a zero normal) fails
 * \param[in] min_cosine cos(maximum angle), in [-1, 1]
 * \param[in] squared_min_cosine min_cosine * min_cosine */
inline bool
withinNormalAngle(double dot, double squared_length_product, double min_cosine, double squared_min_cosine)
{
  if (!(squared_length_product > 0.0))
    return false;
  if (min_cosine >= 0.0)
    return dot >= 0.0 && dot * dot >= squared_min_cosine * squared_length_product;
  // Beyond 90 degrees every pair with a . b >= 0 passes, and a negative a . b passes while it is not too negative.
  return dot >= 0.0 || dot * dot <= squared_min_cosine * squared_length_product;
}

} // namespace detail
} // namespace cad_tracking
} // namespace pcl
