#pragma once

#include <pcl/cad_tracking/common/rgb_image.h>
#include <pcl/cad_tracking/depth/depth_frame.h>

#include <cstdint>
#include <string>
#include <vector>

namespace pcl {
namespace cad_tracking {

/** \brief Maps depth to a perceptually ordered colour ramp (near = dark blue, far = yellow); missing pixels black.
 * \param[in] min_depth_m, max_depth_m the ramp's range; when min >= max the frame's own 1st-99th percentile range is
 * used. */
RgbImage falseColourDepth(const DepthFrame& depth, double min_depth_m = 0.0, double max_depth_m = 0.0);

/** \brief Width of the panel addDepthColourBar() appends, pixels. */
constexpr int kColourBarPanelWidthPx = 96;
/** \brief Rows left free above and below the bar in addDepthColourBar(), pixels. */
constexpr int kColourBarMarginPx = 16;

/** \brief `image` (a falseColourDepth() of range [min_depth_m, max_depth_m]) with a white panel of
 * kColourBarPanelWidthPx on its right: the ramp as a bar in columns width + 8 to width + 23, from max_depth_m at row
 * kColourBarMarginPx down to min_depth_m at row height - 1 - kColourBarMarginPx, labelled with both in metres
 * ("0.512 m") beside its ends.
 * \throws std::invalid_argument if the image is empty or lower than 2 kColourBarMarginPx + 2 rows, or the range is not
 * finite and increasing */
RgbImage addDepthColourBar(const RgbImage& image, double min_depth_m, double max_depth_m);

/** \brief Writes an RGB image as PNG through VTK's writer. \throws std::runtime_error naming the file on failure. */
void saveRgbPng(const std::string& path, const RgbImage& image);

} // namespace cad_tracking
} // namespace pcl
