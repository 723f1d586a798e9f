#pragma once

#include <pcl/cad_tracking/depth/vertex_normal_map.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <memory>

namespace pcl {
namespace cad_tracking {

/** \brief How the per-pixel normals of an organized depth cloud are estimated (paper Section 3.3, N_sc,l / N_dc,l). */
enum class NormalEstimationMethod {
  /** KinectFusion's rule with central differences: n = (V(u, v+1) - V(u, v-1)) x (V(u+1, v) - V(u-1, v)).
   * Central rather than KinFu's forward differences because forward differences estimate the normal of the triangle
   * to the lower right, half a pixel off the pixel, which is a systematic error on every curved surface. */
  CROSS_PRODUCT,
  /** pcl::IntegralImageNormalEstimation, COVARIANCE_MATRIX: plane fit (smallest eigenvector) over a square window. */
  INTEGRAL_IMAGE_COVARIANCE,
  /** pcl::IntegralImageNormalEstimation, AVERAGE_3D_GRADIENT: cross product of window-averaged central gradients. */
  INTEGRAL_IMAGE_AVERAGE_3D_GRADIENT,
};

/** \brief Human-readable name of a method, for logs and benchmark tables. */
const char* toString(NormalEstimationMethod method);

/** \brief Options of OrganizedNormalEstimation.
 *
 * The default is CROSS_PRODUCT, chosen by the measurements of examples/pcl_cad_benchmark_normals.cpp (table in its
 * header comment) on rendered 640x480 frames, fx = fy = 525, errors over the pixels at least 3 px from any invalid one:
 * - accuracy: on a plane tilted by 30 deg it is exact (max 0.002 deg; average 3D gradient 0.001 deg, covariance
 *   1.95 deg from float cancellation in PCL's covariance of small windows near edges); on a sphere of radius 0.15 m
 *   at 0.5 m it is the only one within 1 deg (max 0.15 deg, p99 0.08 deg, of which up to 0.18 deg can be the mesh's
 *   facets), while both integral-image methods reach 1.5 deg max and 1.0 to 1.2 deg p99 in the band of about 12 px
 *   along the rim, where the window averages normals that turn quickly at grazing view;
 * - time: about 1 ms per frame against 12 to 35 ms (one core of the 2-core development machine);
 * - coverage: a normal at every pixel whose four neighbours are on the same surface, where the integral-image methods
 *   lose a 10 px image border and 2 to 3 px along every edge;
 * - no allocation per frame.
 *
 * Its weakness is noise: it differentiates over two pixels, so 1 mm of depth noise at 0.5 m gives errors of tens of
 * degrees (p99 92 deg on the sphere), against 6 to 11 deg p99 for the integral-image methods. That matters less than it
 * seems here: the point-to-plane ICP of the paper takes its normals from the rendered depth, which is exact, and uses
 * the raw frame's normals only to reject pairs; for noisy raw frames KinectFusion's answer, the optional bilateral
 * filter (RawDepthFilterOptions), brings the cross product to 5 deg p99, close to the 4.5 deg of the integral-image
 * methods on the same filtered frame. */
struct NormalEstimationOptions
{
  NormalEstimationMethod method = NormalEstimationMethod::CROSS_PRODUCT;

  /** \brief CROSS_PRODUCT: no normal where the depth of a neighbour differs from the centre depth by more than this
   * fraction of the centre depth (metres of depth jump per metre of depth). The threshold scales with depth because
   * both the pixel footprint and the sensor noise do. 0.05 keeps surfaces up to 87 deg from frontal at 640x480
   * (neighbour spacing z / 525) and up to 81 deg at pyramid level 2 (z / 131), and rejects every step of more than
   * 5 % of the depth, e.g. an object edge 2.5 cm in front of its background at 0.5 m. */
  float max_depth_jump_ratio = 0.05f;

  /** \brief CROSS_PRODUCT: no normal where the surface turns by more than this between the pixel's two sides, in
   * degrees (the angle between the backward and forward differences, along rows or columns); 180 turns the test off.
   * On rendered depth this removes the pixels along creases, whose central differences blend two faces: they biased
   * ICP on the Castle-simu model by 0.01 deg, and with the test the exactness error is below 0.001 deg. On raw depth
   * it must stay off unless the frame is filtered: sensor noise turns one-pixel differences by tens of degrees, and
   * the test would remove nearly every normal (129 of 57637 left at 2 mm noise). Hence off by default, and
   * DepthPyramidOptions::forRenderedDepth() turns it on at 20 deg, the paper's normal-rejection angle. */
  float max_crease_angle_deg = 180.0f;

  /** \brief CROSS_PRODUCT on raw depth: before differencing, each pixel's depth is averaged over the (2r + 1)^2 box
   * around it (two separable passes; a neighbour counts only when its depth is within max_depth_jump_ratio of the
   * pixel's, so silhouettes stay sharp), r = this / 2^level rounded down (at least 1 at level 1), so that the box
   * covers about the same patch of surface at every pyramid level. The normals come from the smoothed depth; the
   * points keep the raw depth. In a pyramid of two or more levels (DepthPyramid) full resolution computes no normals
   * of its own but takes those of the level-1 pixel whose 2 x 2 block holds it: as accurate at the 20 deg of the
   * normal gate (98.6 % within 20 deg on Kinect v1 noise) and cheaper than smoothing and differentiating the full
   * frame. 0 (the default) differentiates the depth as it is, which suits rendered depth. TrackerOptions::
   * raw_normal_smoothing_px sets it for raw frames. */
  int smoothing_radius_px = 0;

  /** \brief Integral-image methods: side of the averaging window at full resolution, in pixels. At pyramid level l the
   * window is this divided by 2^l (at least 3), so that it covers the same patch of surface at every level. PCL also
   * leaves a border of this many pixels without normals and shrinks the window near depth changes. */
  float integral_image_smoothing_px = 10.0f;

  /** \brief Integral-image methods: PCL's depth-change factor; a neighbour pair whose depths differ by more than
   * 2 * factor * (z + 1) metres counts as a depth discontinuity (PCL's own formula, roughly 6 cm at 0.5 m for 0.02). */
  float integral_image_max_depth_change_factor = 0.02f;

  /** \brief Integral-image methods: PCL's depth-dependent smoothing grows the window by z / 10 pixels, which with
   * depth in metres is a tenth of a pixel at 1 m, i.e. nothing; off so that the window is the stated one. */
  bool integral_image_depth_dependent_smoothing = false;
};

/** \brief Fills the normals of an organized camera-frame cloud (x right, y down, z forward, metres) from its points.
 *
 * Writes normal_x/y/z (unit length, oriented towards the camera so that n . p < 0) and curvature of every point and
 * leaves x, y, z untouched. Where no normal can be estimated (NaN point, a missing neighbour, a depth jump, the image
 * border) the normal and curvature are NaN. The cross-product method does not estimate curvature and writes NaN
 * there; the integral-image methods write PCL's surface variation.
 *
 * Keeps its buffers between calls. The CROSS_PRODUCT method allocates nothing. For the integral-image methods one PCL
 * estimator is kept per image size (so its integral images are reused across the levels of a pyramid), but PCL still
 * allocates its depth-change and distance maps (and the gradient images of AVERAGE_3D_GRADIENT) inside every call.
 * Not thread-safe; use one object per thread. */
class OrganizedNormalEstimation
{
public:
  OrganizedNormalEstimation();
  ~OrganizedNormalEstimation();
  OrganizedNormalEstimation(const OrganizedNormalEstimation&) = delete;
  OrganizedNormalEstimation& operator=(const OrganizedNormalEstimation&) = delete;

  void setOptions(const NormalEstimationOptions& options);
  const NormalEstimationOptions& getOptions() const;

  /** \brief Estimates the normals of `cloud_camera` in place.
   * \param[in,out] cloud_camera organized cloud (height > 1 or a single row) in the camera frame, metres
   * \param[in] pyramid_level level the cloud belongs to (0 = full resolution); scales the integral-image window
   * \throws std::invalid_argument if the cloud's width * height differs from its size */
  void compute(pcl::PointCloud<pcl::PointNormal>& cloud_camera, int pyramid_level = 0);

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/** \brief The CROSS_PRODUCT method on its own, allocation-free (see NormalEstimationMethod::CROSS_PRODUCT).
 * \param[in,out] cloud_camera organized camera-frame cloud in metres; normals and curvature are written
 * \param[in] max_depth_jump_ratio see NormalEstimationOptions::max_depth_jump_ratio (metres per metre of depth)
 * \param[in] max_crease_angle_deg see NormalEstimationOptions::max_crease_angle_deg (degrees) */
void computeCrossProductNormals(pcl::PointCloud<pcl::PointNormal>& cloud_camera, float max_depth_jump_ratio,
                                float max_crease_angle_deg = 180.0f);

/** \brief The CROSS_PRODUCT method on a VertexNormalMap: fills its normal planes from its vertex planes, with exactly
 * the floats the cloud overload computes. Rows run in parallel with OpenMP. Allocation-free.
 * \throws std::invalid_argument if a plane's size differs from width * height */
void computeCrossProductNormals(VertexNormalMap& map, float max_depth_jump_ratio, float max_crease_angle_deg = 180.0f);

} // namespace cad_tracking
} // namespace pcl
