#pragma once

// The static plane objects stand on (a table): found once in a depth frame by PCL's sample consensus, then carried
// by MultiObjectTracker as an occluder and explainer of its pixels.

#include <pcl/cad_tracking/camera/camera_intrinsics.h>
#include <pcl/cad_tracking/depth/depth_frame.h>
#include <pcl/cad_tracking/depth/object_id_image.h>

#include <Eigen/Core>

#include <cstddef>
#include <string>

namespace pcl {
namespace cad_tracking {

/** \brief Settings of findSupportPlane(). */
struct SupportPlaneSearchOptions
{
  /** Every pixel_step-th pixel of every pixel_step-th row is a candidate point: 4 gives 19,200 of a 640 x 480 frame,
   * plenty for a plane that covers a fifth of the view, and RANSAC's cost grows with the points it scores. */
  int pixel_step = 4;
  /** RANSAC's inlier band, metres. A Kinect v1 at 1.5 m is 5 to 8 mm noisy and quantized in steps of a few mm; a
   * tighter band splits one table into several thin planes, a wider one takes in objects' lowest centimetre. */
  double distance_threshold_m = 0.012;
  /** RANSAC hypotheses: with a plane on 30 % of the points, 500 draws of three miss it with odds below 1e-5. */
  int max_iterations = 500;
  /** The plane must hold at least this share of the candidate points (after the explained pixels are taken out):
   * a support surface fills much of a table-top view, and a smaller plane is more likely an object's face. */
  double min_inlier_fraction = 0.2;
  /** Points beyond this depth (metres) are not candidates: a sensor's far range is its noisiest, and a wall behind
   * the table would otherwise compete with it. */
  double max_depth_m = 3.0;
};

/** \brief What findSupportPlane() found. */
struct SupportPlaneResult
{
  bool found = false;
  /** (a, b, c, d) with a x + b y + c z + d = 0 for camera-frame points (x right, y down, z forward, metres); the normal
   * (a, b, c) is a unit vector pointing to the camera's side, so d > 0 is the camera's distance to the plane. */
  Eigen::Vector4d plane_camera = Eigen::Vector4d::Zero();
  std::size_t candidate_points = 0; ///< points RANSAC chose from
  std::size_t inliers = 0;          ///< of them, within distance_threshold_m of the refined plane
  double rms_m = 0.0;               ///< RMS distance of the inliers to the plane
  std::string reason;               ///< why nothing was found, when found is false
};

/** \brief The dominant plane of a depth frame, by pcl::RandomSampleConsensus on pcl::SampleConsensusModelPlane over
 * a grid of its pixels, refined by least squares on the inliers. Deterministic (PCL's model sampler has a fixed seed).
 * \param[in] depth metres, NaN or 0 = missing, the intrinsics' size
 * \param[in] explained null, or an image of depth's size whose pixels other than ObjectIdImage::kNone are taken out
 *  first (the objects already tracked: a large object's face is not the table)
 * \throws std::invalid_argument for intrinsics that fail validate(), a frame or id image of another size, or options
 *  out of range; never for the frame's content: no plane is a result with found == false and the reason. */
SupportPlaneResult findSupportPlane(const DepthFrame& depth, const CameraIntrinsics& intrinsics,
                                    const ObjectIdImage* explained = nullptr,
                                    const SupportPlaneSearchOptions& options = SupportPlaneSearchOptions());

/** \brief The plane (a, b, c, d) of a camera frame seen from another: points map as p_new = new_from_old * p_old.
 * The normal stays unit length and on the same side. */
Eigen::Vector4d transformPlane(const Eigen::Vector4d& plane_old, const Eigen::Matrix4d& new_from_old);

/** \brief The plane (a, b, c, d) (a x + b y + c z + d = 0, camera frame, metres) normalized so that the normal is
 * unit length and d >= 0 (the camera's side).
 * \throws std::invalid_argument naming the problem for anything but four finite numbers with a non-zero normal */
Eigen::Vector4d normalizedPlane(const Eigen::Vector4d& plane);

/** \brief normalizedPlane() of the text "A,B,C,D" (commas, semicolons or spaces between four numbers).
 * \throws std::invalid_argument starting with `what` for any other text */
Eigen::Vector4d parsePlaneText(const std::string& text, const std::string& what);

} // namespace cad_tracking
} // namespace pcl
