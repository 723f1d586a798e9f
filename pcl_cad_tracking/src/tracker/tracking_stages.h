#pragma once

// The stages CadModelTracker and FrameToFrameTracker share, so that the baseline runs exactly the model-based
// tracker's raw-depth preprocessing and ICP and differs only in what it aligns to (the previous raw frame instead of
// the model rendered at the previous pose). Private to the library.

#include <pcl/cad_tracking/depth/depth_filters.h>
#include <pcl/cad_tracking/depth/depth_pyramid.h>
#include <pcl/cad_tracking/registration/projective_icp.h>
#include <pcl/cad_tracking/tracker/depth_tracker.h>

#include "../common/elapsed_time.h"

#include <Eigen/Geometry>

#include <chrono>
#include <cstdint>
#ifdef _OPENMP
#include <omp.h>
#endif
#include <optional>
#include <string>

namespace pcl {
namespace cad_tracking {
namespace detail {

/** Sets the OpenMP thread count of TrackerOptions::num_threads (0 = leave it) and restores the caller's on every way
 * out of track(). */
class ThreadCountScope
{
public:
  explicit ThreadCountScope(int threads)
  {
#ifdef _OPENMP
    previous_ = omp_get_max_threads();
    if (threads > 0)
      omp_set_num_threads(threads);
#else
    (void)threads;
#endif
  }
  ~ThreadCountScope()
  {
#ifdef _OPENMP
    omp_set_num_threads(previous_);
#endif
  }
  ThreadCountScope(const ThreadCountScope&) = delete;
  ThreadCountScope& operator=(const ThreadCountScope&) = delete;

private:
  int previous_ = 0;
};

/** The raw-depth preprocessing and the projective ICP of a tracker, configured once from TrackerOptions; keeps every
 * buffer between frames, so that steady-state tracking allocates nothing. */
class TrackingStages
{
public:
  /** \param[in] who names the tracker in exception messages
   * \throws std::invalid_argument for intrinsics that fail CameraIntrinsics::validate() or no pyramid level */
  TrackingStages(const CameraIntrinsics& intrinsics, const TrackerOptions& options, const char* who);

  const CameraIntrinsics& intrinsics() const
  {
    return intrinsics_;
  }

  const TrackerOptions& options() const
  {
    return options_;
  }

  /** Pyramid options of the raw frames (PCL clouds only when ICP cannot read the maps in place). */
  const DepthPyramidOptions& rawPyramidOptions() const
  {
    return raw_pyramid_options_;
  }

  /** The same for rendered depth (creases without normals). */
  const DepthPyramidOptions& renderedPyramidOptions() const
  {
    return rendered_pyramid_options_;
  }

  /** Resets `report` to "not tracked, pose unchanged" field by field rather than `report = TrackingReport()`, which
   * would free the strings and vectors it holds. */
  static void startReport(const Eigen::Isometry3d& camera_from_model, TrackingReport& report);

  /** Why `raw_depth` cannot be tracked with these intrinsics because of its size, or because it holds another
   * number of values than its width x height; empty when both match. */
  std::string sizeMismatch(const DepthFrame& raw_depth) const;

  /** Why tracking cannot start from `camera_from_model` (a non-finite entry, e.g. reset() with a NaN pose, which
   * would otherwise reach the renderer and ICP); empty when it can. */
  static std::string nonFinitePose(const Eigen::Isometry3d& camera_from_model);

  /** Undistorts (TrackerOptions::raw_filter.undistort), bilateral-filters (raw_filter.bilateral) and builds `pyramid`
   * from `raw_depth`; returns the frame in the renderer's pinhole geometry (undistorted or `raw_depth` itself, never
   * filtered), which stays valid until the next call or as long as `raw_depth`. */
  const DepthFrame& preprocessRawFrame(const DepthFrame& raw_depth, DepthPyramid& pyramid);

  /** Aligns `source` (the raw frame's pyramid, camera k) to `target` (seen by a camera with these intrinsics, camera
   * k-1) and writes ProjectiveIcp's result into report.icp; returns target_camera_from_source_camera, meaningful only
   * when report.icp.valid. */
  Eigen::Isometry3d align(const DepthPyramid& source, const DepthPyramid& target, TrackingReport& report);

  /** The same for one object of a target rendered with several (PixelOwnership), from the guess
   * `guess_target_camera_from_source_camera` (the identity: no motion); the fused path only: with use_fused_path off,
   * report.icp fails with the reason. */
  Eigen::Isometry3d align(const DepthPyramid& source, const DepthPyramid& target, const PixelOwnership& ownership,
                          TrackingReport& report,
                          const Eigen::Isometry3d& guess_target_camera_from_source_camera = Eigen::Isometry3d::Identity());

  /** The free-space test of a converged pose. Every raw point of pyramid level `level`, moved by
   * `target_camera_from_source_camera`, is projected into the rendered level; where it lands on the model (a
   * rendered pixel with a normal, which excludes the pixels along depth edges) it either agrees with the rendered
   * depth within `tolerance_m` (plus 1 % of the depth), lies in front of it (an occluder: says nothing), or lies
   * behind it: the camera sees through where the model should be, which a right pose cannot explain. Returns the
   * behind-points as a fraction of agreeing plus behind ones (0 when there are none). A pose slid along a
   * surface that the normal gate left unconstrained, such as the 34 mm Castle-simu case (docs/ACCURACY.md), moves the
   * silhouette off the object and shows here, where the point-to-plane residuals of the paired points do not. */
  static double freeSpaceViolationRatio(const DepthPyramid& source, const DepthPyramid& target,
                                        const Eigen::Isometry3d& target_camera_from_source_camera, int level,
                                        double tolerance_m);

  /** The same on the pixels of one object of a target rendered with several (its DepthPyramidLevel::object_id
   * `object_id`): raw points landing on another object say nothing about this one. */
  static double freeSpaceViolationRatio(const DepthPyramid& source, const DepthPyramid& target,
                                        const Eigen::Isometry3d& target_camera_from_source_camera, int level,
                                        double tolerance_m, std::uint16_t object_id);

  /** The finest level's inliers as a fraction of the target's valid points (0 without levels). */
  static double finestTargetInlierRatio(const ProjectiveIcpResult& icp);

  /** The failure message of an inlier ratio below TrackerOptions::min_model_inlier_ratio; `target` says what the
   * fraction is of, e.g. "the model's visible surface". */
  std::string lowInlierRatioMessage(double inlier_ratio, const char* target) const;

  /** P(k) = (camera_{k-1}_from_camera_k)^-1 P(k-1), re-orthonormalized because the increment came through float. */
  static Eigen::Isometry3d composeIncrement(const Eigen::Isometry3d& previous_camera_from_current,
                                            const Eigen::Isometry3d& previous_camera_from_model);

private:
  CameraIntrinsics intrinsics_;
  TrackerOptions options_;
  DepthFrame filtered_depth_;
  DepthFrame undistorted_depth_;
  std::optional<DepthUndistorter> undistorter_;
  DepthPyramidOptions raw_pyramid_options_ = DepthPyramidOptions::forRawDepth();
  DepthPyramidOptions rendered_pyramid_options_ = DepthPyramidOptions::forRenderedDepth();
  ProjectiveIcp<pcl::PointNormal, pcl::PointNormal> icp_;
  pcl::PointCloud<pcl::PointNormal> aligned_;
  /** icp_.fusedPathApplies() for the options: the pyramids are then aligned in place (ProjectiveIcp::
   * alignPyramidsInPlace), skipping pcl::Registration::align()'s copies of the full-resolution source (about 5 ms per
   * frame, docs/PERFORMANCE.md), and the pyramids need no PCL clouds. */
  bool in_place_ = false;
};

} // namespace detail
} // namespace cad_tracking
} // namespace pcl
