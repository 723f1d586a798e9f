#pragma once

#include <pcl/cad_tracking/depth/depth_frame.h>
#include <pcl/cad_tracking/depth/object_id_image.h>

#include <cstddef>
#include <cstdint>
#include <pcl/cad_tracking/visualization/image_export.h>

namespace pcl {
namespace cad_tracking {

/** \brief Settings of the per-frame debugging images (pcl_cad_track -overlay DIR). */
struct TrackingOverlayOptions
{
  /** A step in the model's rendered depth larger than this between 4-neighbours is drawn as a depth edge, metres. */
  double depth_edge_m = 0.01;
  /** Half-range of the residual colour bar, millimetres; <= 0: the 95th percentile of |raw - model| over the pixels
   * where both have depth, rounded up to 1, 2 or 5 times a power of ten, at least 0.1 mm. */
  double residual_range_mm = 0.0;
};

/** \brief The model over the raw depth: the raw depth in false colour (falseColourDepth()), the outline of the
 * model's silhouette (rendered pixels with a 4-neighbour the model does not cover) in white and its inner depth
 * edges (steps above TrackingOverlayOptions::depth_edge_m) in magenta. Where the pose is right the white outline lies
 * on the object's outline in the raw depth.
 * \param[in] raw_depth the sensor's frame
 * \param[in] model_depth the model rendered at the estimate with the raw frame's intrinsics (same size)
 * \throws std::invalid_argument when the sizes differ */
RgbImage trackingOverlay(const DepthFrame& raw_depth, const DepthFrame& model_depth,
                         const TrackingOverlayOptions& options = TrackingOverlayOptions());

/** \brief Several objects over the raw depth: as trackingOverlay(), with each object's outline (its pixels with a
 * 4-neighbour that is not its own: its silhouette and its contours against the other objects) in its own colour
 * (objectOverlayColour()) and its inner depth edges in a darker shade of it. Pixels whose id is num_objects or more
 * (MultiObjectTracker's support plane) are not outlined: the plane reaches the image's border.
 * \param[in] model_depth the objects rendered jointly at their estimates (same size as the raw frame)
 * \param[in] ids the render's object ids (same size)
 * \throws std::invalid_argument when the sizes differ */
RgbImage trackingOverlay(const DepthFrame& raw_depth, const DepthFrame& model_depth, const ObjectIdImage& ids,
                         std::size_t num_objects, const TrackingOverlayOptions& options = TrackingOverlayOptions());

/** \brief The colour object `object` is outlined in: white for object 0 (as one object's overlay), then colours
 * that stand out from falseColourDepth()'s blue-green-yellow scale and from each other (red, magenta, orange, cyan,
 * pink, light green), repeating after the seventh. */
void objectOverlayColour(std::size_t object, std::uint8_t rgb[3]);

/** \brief The signed residual raw - model in millimetres where both have depth, in a diverging colour map (blue:
 * the raw surface in front of the model, white: on it, red: behind it), saturated at +/- the range; raw depth the
 * model does not cover in grey, neither in black. A colour bar with its range in millimetres ("+R", "0", "-R MM")
 * is drawn in a margin on the right, so the image is wider than the frame by residualColourBarWidthPx().
 * \param[out] range_mm the half-range used (given, or chosen from the data)
 * \throws std::invalid_argument when the sizes differ */
RgbImage signedResidualImage(const DepthFrame& raw_depth, const DepthFrame& model_depth, double& range_mm,
                             const TrackingOverlayOptions& options = TrackingOverlayOptions());

/** \brief Width of the margin signedResidualImage() adds on the right for its colour bar, pixels. */
int residualColourBarWidthPx();

/** \brief The colour signedResidualImage() gives a residual of `residual_mm` for a half-range of `range_mm`. */
void residualColour(double residual_mm, double range_mm, std::uint8_t rgb[3]);

} // namespace cad_tracking
} // namespace pcl
