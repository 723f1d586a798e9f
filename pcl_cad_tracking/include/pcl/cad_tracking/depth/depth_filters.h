#pragma once

#include <pcl/cad_tracking/camera/camera_intrinsics.h>
#include <pcl/cad_tracking/depth/depth_frame.h>

#include <cstdint>
#include <vector>

namespace pcl {
namespace cad_tracking {

/** \brief The two optional raw-depth steps of the paper's Section 3.3 (marked * in its Figure 2), applied before the
 * pyramid is built: undistortion first (it moves pixels), then smoothing. Both are off by default, as in the paper's
 * runs; the rendered depth never goes through them (it is an ideal pinhole image without noise). */
struct RawDepthFilterOptions
{
  bool undistort = false; ///< remove lens distortion with the intrinsics' BrownConradyDistortion (DepthUndistorter)
  bool bilateral = false; ///< bilateralFilterDepth() with the parameters below
  /** Spatial sigma in pixels; KinectFusion's 4.5. */
  float bilateral_sigma_space_px = 4.5f;
  /** Depth sigma in metres; KinectFusion's 30 mm, several times the Kinect noise at table-top range so that noise is
   * smoothed while steps of many sigmas (object edges) keep their two sides apart. */
  float bilateral_sigma_depth_m = 0.03f;
  /** Window radius in pixels; KinectFusion's 6 (window 13 x 13), 1.5 spatial sigmas rounded down. */
  int bilateral_radius_px = 6;
};

/** \brief Edge-preserving smoothing of a depth frame that never invents or removes a measurement.
 *
 * out(p) = sum_q w(p, q) in(q) / sum_q w(p, q) over the finite q with |q - p|_inf <= radius_px, where w(p, q) =
 * exp(-|q - p|^2 / (2 sigma_space_px^2) - (in(q) - in(p))^2 / (2 sigma_depth_m^2)). A NaN input pixel stays NaN and
 * NaN neighbours carry no weight, so missing data never pull a depth towards anything. (pcl::FastBilateralFilter is not
 * used: it replaces NaN depths by the frame's maximum depth, smooths them in, and returns them as finite values.)
 *
 * Brute force with exact weights, rows in parallel with OpenMP: 25 ms for the 82k valid pixels of the noisy-sphere
 * frame of pcl_cad_benchmark_normals at radius 6 on the 2-core development machine (49 ms on one core). Fine for
 * evaluation runs; too slow for 30 Hz (the paper runs it on the GPU), which would need a tabulated range kernel or a
 * separable approximation.
 * \param[in] in depth in metres, NaN where missing
 * \param[out] out filtered depth; resized only if its size differs; must not be `in`
 * \param[in] sigma_space_px spatial Gaussian sigma, pixels (> 0)
 * \param[in] sigma_depth_m depth Gaussian sigma, metres (> 0)
 * \param[in] radius_px half-width of the square window, pixels (>= 0; 0 copies the frame)
 * \throws std::invalid_argument on non-positive sigmas, a negative radius or `out` aliasing `in` */
void bilateralFilterDepth(const DepthFrame& in, DepthFrame& out, float sigma_space_px, float sigma_depth_m,
                          int radius_px);

/** \brief Removes lens distortion from raw depth frames, by a remap table built once per intrinsics.
 *
 * Output pixel (u, v) of the ideal pinhole image looks along the normalized ray x = ((u - cx) / fx, (v - cy) / fy);
 * the distorted camera saw that ray at x_d = distortion.distort(x), i.e. at raw image coordinates
 * (fx x_d.x + cx, fy x_d.y + cy). The output takes the depth of the raw pixel nearest to that point, unchanged:
 * interpolating would invent surfaces between the two sides of every depth discontinuity, and lens distortion bends
 * rays in the image plane without changing the depth z of the point they hit. Output pixels that map outside the raw
 * image are NaN. */
class DepthUndistorter
{
public:
  DepthUndistorter() = default;

  /** \brief Builds the remap table (one distort() per pixel, about 10 ms at 640x480; undistort() then
   * costs a table look-up per pixel, 0.25 ms).
   * \throws std::invalid_argument if the intrinsics fail CameraIntrinsics::validate() */
  explicit DepthUndistorter(const CameraIntrinsics& intrinsics);

  /** \brief Rebuilds the table for new intrinsics. */
  void setIntrinsics(const CameraIntrinsics& intrinsics);

  const CameraIntrinsics& getIntrinsics() const
  {
    return intrinsics_;
  }

  /** \brief Undistorts one raw frame.
   * \param[in] raw depth in metres as the distorted camera delivered it, size of the intrinsics
   * \param[out] undistorted ideal pinhole depth, same size; resized only if its size differs; must not be `raw`
   * \throws std::invalid_argument if no intrinsics were set, on a size mismatch or if `undistorted` aliases `raw` */
  void undistort(const DepthFrame& raw, DepthFrame& undistorted) const;

private:
  CameraIntrinsics intrinsics_;
  /** For every output pixel, the row-major index of its raw pixel, or -1 outside the raw image. */
  std::vector<std::int32_t> source_index_;
};

/** \brief One-off convenience: builds a DepthUndistorter for `intrinsics` and applies it. For a sequence, keep a
 * DepthUndistorter so that the remap table is built once instead of per frame. */
void undistortDepth(const DepthFrame& raw, const CameraIntrinsics& intrinsics, DepthFrame& undistorted);

} // namespace cad_tracking
} // namespace pcl
