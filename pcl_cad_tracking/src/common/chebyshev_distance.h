#pragma once

// Private image helper shared by the sensor simulation (its edge band) and the realism statistics (their silhouette
// rings): how far every pixel is from a set of seed pixels.

#include <algorithm>
#include <vector>

namespace pcl {
namespace cad_tracking {
namespace detail {

/** \brief In place: `distance` holds 1 at the seed pixels and `cap` (> 1) elsewhere, row-major `width` x `height`;
 * afterwards every pixel holds 1 + its Chebyshev (8-connected) distance to the nearest seed, at most `cap`. One
 * forward and one backward sweep with unit steps to all eight neighbours, which is exact for this metric. */
inline void
chebyshevDistanceFromSeeds(std::vector<int>& distance, int width, int height)
{
  auto at = [&](int u, int v) -> int& {
    return distance[static_cast<std::size_t>(v) * static_cast<std::size_t>(width) + static_cast<std::size_t>(u)];
  };
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u) {
      int& d = at(u, v);
      if (u > 0)
        d = std::min(d, at(u - 1, v) + 1);
      if (v > 0) {
        d = std::min(d, at(u, v - 1) + 1);
        if (u > 0)
          d = std::min(d, at(u - 1, v - 1) + 1);
        if (u + 1 < width)
          d = std::min(d, at(u + 1, v - 1) + 1);
      }
    }
  for (int v = height - 1; v >= 0; --v)
    for (int u = width - 1; u >= 0; --u) {
      int& d = at(u, v);
      if (u + 1 < width)
        d = std::min(d, at(u + 1, v) + 1);
      if (v + 1 < height) {
        d = std::min(d, at(u, v + 1) + 1);
        if (u + 1 < width)
          d = std::min(d, at(u + 1, v + 1) + 1);
        if (u > 0)
          d = std::min(d, at(u - 1, v + 1) + 1);
      }
    }
}

} // namespace detail
} // namespace cad_tracking
} // namespace pcl
