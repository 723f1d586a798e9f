#pragma once

#include <pcl/cad_tracking/camera/camera_intrinsics.h>
#include <pcl/cad_tracking/depth/depth_frame.h>
#include <pcl/cad_tracking/depth/normal_estimation.h>

#include <pcl/pcl_macros.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

namespace pcl {
namespace cad_tracking {

/** \brief One call from a depth image to what ProjectiveIcp takes as a source or target: an organized
 * pcl::PointCloud<pcl::PointNormal> of the frame's size in the camera frame (x right, y down, z forward, metres), with
 * per-pixel normals oriented towards the camera (n . p < 0). Missing depth gives NaN points; pixels whose normal
 * cannot be estimated (the image border, a depth jump, a missing neighbour) keep their point and get NaN normals,
 * which ProjectiveIcp's normal gate rejects. Give the same intrinsics to ProjectiveIcp::setTargetIntrinsics() when the
 * cloud is the target.
 *
 * For pyramids, or for a noisy raw sensor frame, build a DepthPyramid instead: its levels hold the same clouds, and
 * DepthPyramidOptions::forRawDepth() smooths the depth its normals come from (NormalEstimationOptions::
 * smoothing_radius_px, which this function does not apply).
 * \param[in] depth depth in metres, NaN where missing, intrinsics.width x intrinsics.height
 * \param[in] intrinsics the camera that took the depth
 * \param[in] normals how normals are estimated (default: KinectFusion's central-difference cross product)
 * \throws std::invalid_argument if the intrinsics are invalid or their size differs from the frame's */
PCL_EXPORTS pcl::PointCloud<pcl::PointNormal>::Ptr
depthFrameToPointNormalCloud(const DepthFrame& depth, const CameraIntrinsics& intrinsics,
                             const NormalEstimationOptions& normals = NormalEstimationOptions());

} // namespace cad_tracking
} // namespace pcl
