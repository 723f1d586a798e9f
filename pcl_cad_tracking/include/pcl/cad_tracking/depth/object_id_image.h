#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace pcl {
namespace cad_tracking {

/** \brief Which object owns each pixel of a rendered depth frame: the companion of a DepthFrame rendered by
 * DepthRenderer::render(camera_from_objects, depth, ids) and carried down DepthPyramid's levels.
 *
 * Same layout as DepthFrame (row-major, pixel (u, v) is column u, row v, v = 0 at the top). An id is the object's
 * index in the list given to DepthRenderer::setModels(); kNone marks a pixel no surface covers, exactly where the
 * depth frame holds NaN. 16 bits: a scene holds at most kMaxObjects objects, far more than a frame can show. */
struct ObjectIdImage
{
  /** \brief The id of a pixel that no object covers. */
  static constexpr std::uint16_t kNone = 0xFFFF;
  /** \brief The most objects an image can name (every id below kNone). */
  static constexpr std::size_t kMaxObjects = kNone;

  int width = 0;
  int height = 0;
  std::vector<std::uint16_t> id; ///< width * height object indices, row-major; kNone = no surface

  ObjectIdImage() = default;
  ObjectIdImage(int width_px, int height_px)
      : width(width_px)
      , height(height_px)
      , id(static_cast<std::size_t>(width_px) * static_cast<std::size_t>(height_px), kNone)
  {}

  std::uint16_t at(int u, int v) const
  {
    return id[static_cast<std::size_t>(v) * static_cast<std::size_t>(width) + static_cast<std::size_t>(u)];
  }

  std::uint16_t& at(int u, int v)
  {
    return id[static_cast<std::size_t>(v) * static_cast<std::size_t>(width) + static_cast<std::size_t>(u)];
  }

  /** \brief Sets the size; the contents are unspecified afterwards. Allocates only when the pixel count grows past
   * the capacity, so that a steady-state caller allocates nothing. */
  void resize(int width_px, int height_px)
  {
    width = width_px;
    height = height_px;
    id.resize(static_cast<std::size_t>(width_px) * static_cast<std::size_t>(height_px));
  }

  /** \brief Number of pixels owned by `object`. */
  std::size_t count(std::uint16_t object) const
  {
    std::size_t count = 0;
    for (const std::uint16_t owner : id)
      count += owner == object ? 1 : 0;
    return count;
  }
};

} // namespace cad_tracking
} // namespace pcl
