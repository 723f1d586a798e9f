#pragma once

// Which object of a jointly rendered target a pixel belongs to, as FusedProjectiveIcp reads it: the association of
// several objects by ownership (a raw pixel pairs only with the object whose rendered surface owns that pixel).

#include <cstddef>
#include <cstdint>
#include <vector>

namespace pcl {
namespace cad_tracking {

/** \brief One object's share of a target pyramid rendered with several objects at once (the nearest surface wins each
 * pixel, so mutual occlusion is already in the ids).
 *
 * For the object `object_id`, FusedProjectiveIcp then pairs only with target pixels of that id, and takes as source
 * points only the raw pixels whose target pixel (the same index: source and target seen by the same camera at the same
 * size, the tracker's case) is that object's or nobody's (kUnowned): a raw pixel another object owns is that object's
 * evidence, and using it would pull an object partly hidden by another onto the one in front. Raw pixels nobody owns
 * (background, clutter, the object beyond its last silhouette) stay sources as with one object, so that one object
 * with ownership aligns exactly as without it. */
struct PixelOwnership
{
  /** The id of a pixel no object covers. */
  static constexpr std::uint16_t kUnowned = 0xFFFF;

  /** Level l's per-pixel ids (level 0 = full resolution), each of the target level's size, row-major; they must stay
   * alive and unchanged during align(). Empty: no ownership (one object). */
  std::vector<const std::uint16_t*> target_ids_per_level;
  std::uint16_t object_id = 0; ///< the object aligned; never kUnowned

  bool active() const
  {
    return !target_ids_per_level.empty();
  }
};

} // namespace cad_tracking
} // namespace pcl
