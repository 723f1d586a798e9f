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
 * points the raw pixels whose target pixel (the same index: source and target seen by the same camera at the same
 * size, the tracker's case) is that object's or nobody's (kUnowned), and those of another object's pixels whose raw
 * depth disagrees with that object's rendered depth by more than other_object_margin_m + other_object_margin_ratio
 * times the depth. A raw pixel that agrees with another object's surface is that object's evidence, and using it
 * would pull an object partly hidden by another onto the one in front; one that does not agree is not that object
 * (an object that moved in front of it, or away from it), and may be this one: a thin object sliding across a larger
 * one would otherwise lose its leading edge, whose pixels the larger one owned at the last pose. Raw pixels nobody owns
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
  /** How far a raw depth may lie from another object's rendered depth and still count as that object's, metres, plus
   * other_object_margin_ratio times that depth: a frame's motion and the sensor's noise (a Kinect's 1 % at range)
   * move a surface by less; two objects stacked or one in front of another are centimetres apart. */
  double other_object_margin_m = 0.02;
  double other_object_margin_ratio = 0.01;

  bool active() const
  {
    return !target_ids_per_level.empty();
  }
};

} // namespace cad_tracking
} // namespace pcl
