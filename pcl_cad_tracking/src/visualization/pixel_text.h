#pragma once

#include <pcl/cad_tracking/visualization/image_export.h>

#include <cstdint>
#include <string>

namespace pcl {
namespace cad_tracking {

/** \brief Draws `text` with its top-left corner at (u, v) in a 3 x 5 pixel font (digits, '.', '-', '+', 'm', 'M';
 * other characters blank), each font pixel a `scale` x `scale` square, 4 * scale pixels per character; what falls
 * outside the image is dropped. For colour-bar labels in images written without a font library (VTK's text needs a
 * render window; an image file should not). Shared by image_export.cpp and tracking_overlay.cpp. */
void drawPixelText(RgbImage& image, int u, int v, const std::string& text, int scale, std::uint8_t r, std::uint8_t g,
                   std::uint8_t b);

} // namespace cad_tracking
} // namespace pcl
