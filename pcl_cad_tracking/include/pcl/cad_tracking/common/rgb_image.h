#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace pcl {
namespace cad_tracking {

/** \brief An 8-bit RGB image, row-major, v = 0 at the top. */
struct RgbImage
{
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb; ///< 3 bytes per pixel

  RgbImage() = default;
  RgbImage(int width_px, int height_px)
      : width(width_px)
      , height(height_px)
      , rgb(static_cast<std::size_t>(width_px) * height_px * 3, 0)
  {}

  void set(int u, int v, std::uint8_t r, std::uint8_t g, std::uint8_t b)
  {
    std::uint8_t* pixel = &rgb[(static_cast<std::size_t>(v) * width + u) * 3];
    pixel[0] = r;
    pixel[1] = g;
    pixel[2] = b;
  }
};

} // namespace cad_tracking
} // namespace pcl
