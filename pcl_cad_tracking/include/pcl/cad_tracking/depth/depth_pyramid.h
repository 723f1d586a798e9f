#pragma once

#include <pcl/cad_tracking/camera/camera_intrinsics.h>
#include <pcl/cad_tracking/depth/depth_frame.h>
#include <pcl/cad_tracking/depth/normal_estimation.h>
#include <pcl/cad_tracking/depth/object_id_image.h>
#include <pcl/cad_tracking/depth/vertex_normal_map.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <vector>

namespace pcl {
namespace cad_tracking {

/** \brief Options of DepthPyramid::build(). */
struct DepthPyramidOptions
{
  /** \brief Number of levels, full resolution included (the paper's three, KinectFusion's ICP iterations {10, 5, 4}).
   */
  int num_levels = 3;

  /** \brief Depth band of the 2x2 downsampling, in metres. A coarse pixel averages the pixels of its 2x2 block whose
   * depth lies within this band behind the nearest valid depth of the block (KinectFusion's rule, with the nearest
   * depth rather than one corner as the reference, so that a block on a silhouette takes the foreground and edges
   * stay sharp at every level instead of growing a ghost surface halfway between object and background).
   *
   * 30 mm because it must exceed the depth spread of a 2x2 block on one surface, z * tan(slope) * 2^(l+1) * sqrt 2 /
   * fx for the block that makes level l + 1: 19 mm for a 60 deg slope at 2 m when making level 2; and it must exceed
   * the sensor noise so that noise is averaged rather than cut: it is at least twice the Kinect v1 depth noise up to
   * 3 m (sigma = 1.9 mm at 1 m, 6 mm at 2 m, 14 mm at 3 m in Nguyen et al.'s model 1.2 mm + 1.9 mm (z - 0.4 m)^2 /
   * m^2). It must stay below the depth steps that separate an object from its background, several centimetres for the
   * table-top objects tracked here. A step smaller than the band is averaged across (an edge blurred by at most the
   * band); a surface steeper than the band allows keeps its nearer pixels only, and beyond about 3 m noise pushes a
   * few far samples out of the band, biasing the average a few millimetres towards the camera. */
  float downsample_depth_band_m = 0.03f;

  /** \brief Normal estimation applied to every level; see NormalEstimationOptions for the default's measurements. */
  NormalEstimationOptions normals;

  /** \brief Also fill DepthPyramidLevel::points_camera, the organized PCL cloud of every level (for ProjectiveIcp's
   * modular path and other PCL code). The tracker's fused path reads DepthPyramidLevel::maps only and turns this off:
   * writing the 48-byte points of three clouds costs about as much as the rest of the pyramid. The integral-image
   * normal methods run on the cloud and fill it whatever this says. */
  bool build_point_clouds = true;

  /** \brief The defaults, for raw sensor depth (no crease test: noise would remove every normal). */
  static DepthPyramidOptions forRawDepth()
  {
    return DepthPyramidOptions();
  }

  /** \brief For exact rendered depth: also no normal on the pixels along creases (NormalEstimationOptions::
   * max_crease_angle_deg at 20 deg), whose blended normals would bias point-to-plane ICP. */
  static DepthPyramidOptions forRenderedDepth()
  {
    DepthPyramidOptions options;
    options.normals.max_crease_angle_deg = 20.0f;
    return options;
  }
};

/** \brief One level of a DepthPyramid. */
struct DepthPyramidLevel
{
  CameraIntrinsics intrinsics; ///< CameraIntrinsics::scaledToLevel() of the input intrinsics
  DepthFrame depth;            ///< depth along the optical axis, metres, NaN where missing
  /** Which object each pixel's depth belongs to, when build() was given the ids of a multi-object render
   * (DepthRenderer::render(camera_from_objects, depth, ids)); kNone exactly where `depth` is NaN. Coarser levels follow
   * downsampleDepthWithIds(): a coarse pixel's depth averages the samples of one object only. Empty (0 x 0) when
   * build() had no ids. */
  ObjectIdImage object_id;
  /** Vertex and normal maps (width x height of the level) in the camera frame (x right, y down, z forward), metres;
   * the point of pixel (u, v) is the back-projection of depth(u, v) with `intrinsics`. NaN points where the depth is
   * missing, NaN normals where no normal could be estimated; normals are unit vectors with n . p < 0. Always built. */
  VertexNormalMap maps;
  /** The same points and normals as an organized PCL cloud (curvature NaN for the cross-product method), when
   * DepthPyramidOptions::build_point_clouds is set; empty otherwise. */
  pcl::PointCloud<pcl::PointNormal> points_camera;
};

/** \brief The image pyramid of depth, points and normals built from one depth frame (paper Section 3.3: V_sc,l and
 * N_sc,l for the raw frame, V_dc,l and N_dc,l for the rendered one).
 *
 * Level 0 is the input; level l + 1 halves level l by the depth-banded 2x2 average of DepthPyramidOptions. Its pixel
 * (u, v) summarizes the block [2u, 2u + 1] x [2v, 2v + 1] of level l, whose centre is at 2u + 0.5, which is exactly
 * what CameraIntrinsics::scaledToLevel() assumes (KinectFusion's window centred on 2u would shift the image by half a
 * pixel per level against those intrinsics). A width or height that is odd loses its last column or row, as
 * scaledToLevel() does.
 *
 * build() keeps every buffer between calls and reallocates only when the image size or the number of levels changes,
 * so that steady-state tracking allocates nothing (with the default, cross-product normals). The per-pixel loops run
 * across rows in parallel when OpenMP is there (the results do not depend on the number of threads). Not thread-safe;
 * use one pyramid per stream (one for the raw frames, one for the rendered ones). */
class DepthPyramid
{
public:
  /** \brief Rebuilds every level from `depth`.
   * \param[in] depth depth along the optical axis in metres, NaN where missing; non-positive depths count as missing
   * \param[in] intrinsics intrinsics of `depth` (their width and height must match it); distortion is ignored, so
   *  undistort raw frames first (DepthUndistorter) if the lens needs it
   * \param[in] options number of levels, downsampling band, normal estimation
   * \throws std::invalid_argument on mismatched sizes, invalid intrinsics, num_levels < 1, a level that would be
   *  empty, or a non-positive band */
  void build(const DepthFrame& depth, const CameraIntrinsics& intrinsics,
             const DepthPyramidOptions& options = DepthPyramidOptions());

  /** \brief As build(depth, intrinsics, options), and with `object_ids` (the ids of a multi-object render of `depth`,
   * or null for none) also fills DepthPyramidLevel::object_id on every level. With ids, each level below the first is
   * made by downsampleDepthWithIds() instead of downsampleDepth(): a 2x2 block that mixes objects averages only the
   * samples of the object nearest the camera, so that no coarse depth lies between two objects' surfaces. Where a
   * block holds one object (or none) the result is downsampleDepth()'s, bit for bit.
   * \param[in] object_ids the same size as `depth`; a pixel with missing depth gets kNone whatever it held
   * \throws std::invalid_argument as build(), and if `object_ids` differs in size from `depth` */
  void build(const DepthFrame& depth, const CameraIntrinsics& intrinsics, const ObjectIdImage* object_ids,
             const DepthPyramidOptions& options = DepthPyramidOptions());

  /** \brief Number of levels of the last build() (0 before the first). */
  int numLevels() const
  {
    return num_levels_;
  }

  /** \brief Level `l`, 0 = full resolution.
   * \throws std::out_of_range if l is not in [0, numLevels()) */
  const DepthPyramidLevel& level(int l) const;

private:
  std::vector<DepthPyramidLevel> levels_; // may hold more than num_levels_ entries, kept for reuse
  int num_levels_ = 0;
  OrganizedNormalEstimation normal_estimation_;
  DepthFrame smoothing_rows_;     ///< NormalEstimationOptions::smoothing_radius_px: the row pass
  DepthFrame smoothed_depth_;     ///< and the column pass
  VertexNormalMap smoothed_maps_; ///< the smoothed depth's points and normals
};

/** \brief The edge-aware box average of NormalEstimationOptions::smoothing_radius_px: `smoothed` is `depth` averaged
 * over (2 radius_px + 1) pixels along rows into `rows`, then along columns; a neighbour counts only when its depth is
 * within max_depth_jump_ratio of the centre's. NaN stays NaN. Buffers are resized only when their size differs. */
void smoothDepthEdgeAware(const DepthFrame& depth, int radius_px, float max_depth_jump_ratio, DepthFrame& rows,
                          DepthFrame& smoothed);

/** \brief Halves a depth frame with the depth-banded 2x2 average of DepthPyramidOptions::downsample_depth_band_m.
 * \param[in] fine depth in metres, NaN where missing
 * \param[out] coarse (fine.width / 2) x (fine.height / 2); resized only if its size differs
 * \param[in] depth_band_m band behind the nearest valid depth of each block whose pixels are averaged, metres */
void downsampleDepth(const DepthFrame& fine, DepthFrame& coarse, float depth_band_m);

/** \brief downsampleDepth() for a frame whose pixels are owned by objects: the coarse pixel takes the id of the
 * nearest valid sample of its 2x2 block (of the lowest id among equally near ones) and averages only the samples of
 * that object within the depth band behind it.
 *
 * Why not the plain rule: where two objects touch or one stands in front of the other within the band, the id-less
 * average mixes their surfaces into a depth on neither, owned by neither, and association by ownership would then pair
 * raw points of one object with a surface partly made of the other's. Taking the nearest object's samples alone keeps
 * the rule a z-buffer applies (the nearest surface owns the pixel) at every level, keeps silhouettes between objects as
 * sharp as downsampleDepth() keeps them against the background, and changes nothing where a block holds one object.
 * Making mixed blocks invalid instead would lose a pixel along every contour between objects at every level, which
 * the coarse levels (where a thin object is only a few pixels wide) cannot spare.
 * \param[in] fine depth in metres, NaN where missing
 * \param[in] fine_ids the owner of each fine pixel (same size as `fine`); read only where the depth is valid
 * \param[out] coarse as downsampleDepth()
 * \param[out] coarse_ids the owner of each coarse pixel, kNone where `coarse` is NaN; resized only if its size differs
 * \throws std::invalid_argument for a non-positive band or sizes that do not match */
void downsampleDepthWithIds(const DepthFrame& fine, const ObjectIdImage& fine_ids, DepthFrame& coarse,
                            ObjectIdImage& coarse_ids, float depth_band_m);

/** \brief Back-projects a depth frame into the vertex planes of `maps` (normals untouched; NaN where the depth is
 * missing) and counts the valid points. Resizes only if the size differs. Rows run in parallel with OpenMP.
 * \throws std::invalid_argument if the intrinsics' size differs from the frame's */
void backProjectDepth(const DepthFrame& depth, const CameraIntrinsics& intrinsics, VertexNormalMap& maps);

/** \brief Copies a VertexNormalMap into an organized PointNormal cloud (curvature NaN); resizes only if needed. */
void vertexNormalMapToPointCloud(const VertexNormalMap& maps, pcl::PointCloud<pcl::PointNormal>& points_camera);

/** \brief Back-projects a depth frame into the points of an organized PointNormal cloud, leaving normals untouched
 * except at missing pixels (NaN). Resizes the cloud only if its size differs.
 * \throws std::invalid_argument if the intrinsics' size differs from the frame's */
void backProjectDepth(const DepthFrame& depth, const CameraIntrinsics& intrinsics,
                      pcl::PointCloud<pcl::PointNormal>& points_camera);

} // namespace cad_tracking
} // namespace pcl
