#pragma once

#include <pcl/memory.h>
#include <pcl/cad_tracking/camera/camera_intrinsics.h>
#include <pcl/cad_tracking/depth/depth_filters.h>
#include <pcl/cad_tracking/depth/depth_frame.h>
#include <pcl/cad_tracking/registration/icp_settings.h>
#include <pcl/cad_tracking/registration/projective_icp_result.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>

#include <Eigen/Geometry>

#include <cstddef>
#include <string>
#include <vector>

namespace pcl {
namespace cad_tracking {

/** \brief Options of the depth trackers (CadModelTracker, FrameToFrameTracker): the paper's gates and iterations, with
 * the robustness measures on. Each says where it applies; FrameToFrameTracker takes every option except
 * renderer_backend, as it renders nothing. The ICP's settings are one IcpSettings (`icp`), handed to ProjectiveIcp as
 * they are; the measurements behind each default are in docs/ACCURACY.md, "The tracker's ICP defaults and the
 * measurements behind them". */
struct TrackerOptions
{
  /** The projective ICP's settings: the paper's iterations ({10, 5, 4}) and gates (50 mm, 20 deg) with the robustness
   * measures on (IcpSettings::forTracking(), where each default is explained); the one object both of ProjectiveIcp's
   * back ends read. The number of pyramid levels is icp.iterations_per_level's size. */
  IcpSettings icp = IcpSettings::forTracking();
  /** Lets ProjectiveIcp run its fused path (same result, several times faster); false forces the modular PCL
   * path, for comparisons. */
  bool use_fused_path = true;
  RawDepthFilterOptions raw_filter; ///< optional bilateral filter and lens undistortion, both off
  /** The raw frame's normals come from its depth box-averaged edge-aware (NormalEstimationOptions::
   * smoothing_radius_px; the points keep the raw depth); full resolution takes level 1's normals. They serve only the
   * normal gate, which sensor noise otherwise fails at nearly every full-resolution pixel; 2 (a 3 x 3 box at level 1,
   * none at level 2) does what the bilateral filter does for the gate at a small fraction of its cost
   * (docs/ACCURACY.md, "Raw normals under noise"). 0 differentiates the raw depth as it is at every level. */
  int raw_normal_smoothing_px = 2;
  /** Adds PCL's CorrespondenceRejectorMedianDistance after the paper's two rejectors: pairs farther apart than this
   * many times the median pair distance are dropped. 0 = off (the paper's pipeline). */
  double median_rejection_factor = 0.0;
  /** A frame whose finest-level inliers cover less than this fraction of the model's visible surface (the rendered
   * points) is flagged as a failure and the pose is kept: ICP that slid into a wrong minimum pairs only part of the
   * model. The fraction is of the model rather than of the raw frame, because real frames also see background that
   * the model does not have. FrameToFrameTracker applies it to its reference, the previous frame's points. 0 disables
   * the test. */
  double min_model_inlier_ratio = 0.3;
  /** CadModelTracker: a tracked frame whose coverage (TrackingReport::model_inlier_ratio) is below this, or whose
   * last step held a direction, is reported TrackingState::uncertain rather than tracking (see TrackingState). */
  double min_confident_inlier_ratio = 0.6;
  /** CadModelTracker's free-space test of a converged pose: the frame is flagged when more than this fraction of the
   * raw points that land on the rendered model lie behind its surface by more than free_space_tolerance_m + 1 % of
   * the depth (the camera sees through where the model would be: a right pose cannot explain that, an occluder in
   * front can). Skipped for frames with held directions (the pose drifts along those by design). 1 disables it.
   * 5 % lies between what tracked frames of noisy sequences reach and what a pose slid a few centimetres gives
   * (docs/ACCURACY.md, section 1 of "Robust tracking"); the margin is thin: this is a net under the association
   * windows, which keep such slides from happening, not a proof. */
  double max_free_space_violation_ratio = 0.05;
  double free_space_tolerance_m = 0.02; ///< see max_free_space_violation_ratio, metres
  int free_space_check_level = 1;       ///< pyramid level the free-space test runs on
  /** Threads for the per-pixel stages (pyramids, normals, fused ICP, the software renderer) through OpenMP; 0 =
   * OpenMP's default (OMP_NUM_THREADS, else one per core). The calling thread's OpenMP setting is restored after each
   * frame. On a machine whose cores are busy with other work, 1 avoids threads waiting on each other's time slices
   * (docs/PERFORMANCE.md). */
  int num_threads = 0;
  /** How CadModelTracker renders the model at P(k-1): VTK's offscreen OpenGL pipeline (the default) or the library's
   * CPU rasterizer, which gives the same depth without a display, faster on a CPU-only machine, and without allocating
   * per frame (docs/PERFORMANCE.md). */
  DepthRendererBackend renderer_backend = DepthRendererBackend::VTK_OPENGL;
};

/** \brief Wall time of one frame's stages, in milliseconds, as in the paper's Table 1. */
struct StageTimes
{
  double render_ms = 0.0;            ///< constructing the artificial depth map (render + read-back); 0 without a model
  double raw_preprocessing_ms = 0.0; ///< filters, pyramid and normals of the raw depth
  /** Pyramid and normals of the artificial depth; 0 for FrameToFrameTracker, whose reference pyramid was built when
   * that frame was the raw one. */
  double rendered_preprocessing_ms = 0.0;
  double pose_update_ms = 0.0; ///< ICP and composing the increment
  double total_ms = 0.0;       ///< the whole track() call
};

/** \brief The tracker's own judgement of a frame, without ground truth (the lost-and-found issue's states).
 * - tracking: the pose was updated and the model's visible surface is well covered by the frame's pairs
 *   (TrackerOptions::min_confident_inlier_ratio) in all six directions;
 * - uncertain: the pose was updated, but with less coverage or with held directions (the pose along them is the prior);
 * - lost: the frame was not used (TrackingReport::tracked is false): the pose is kept, and may be wrong. */
enum class TrackingState { tracking, uncertain, lost };

/** \brief "tracking", "uncertain" or "lost" (for reports, frames.csv). */
const char* trackingStateName(TrackingState state);

/** \brief What track() did with one frame. */
struct TrackingReport
{
  bool tracked = false;                                                ///< the pose was updated from this frame
  TrackingState state = TrackingState::lost;                           ///< see TrackingState
  std::string failure_reason;                                          ///< why not, when tracked is false
  Eigen::Isometry3d camera_from_model = Eigen::Isometry3d::Identity(); ///< the pose after this frame
  ProjectiveIcpResult icp; ///< iterations, inliers, residual per level, last 6x6 system and its held directions
  /** CadModelTracker: the free-space test's fraction of raw points behind the model at the converged pose (see
   * TrackerOptions::max_free_space_violation_ratio); 0 when it did not run. */
  double free_space_violation_ratio = 0.0;
  /** CadModelTracker: the fraction of the rendered model's valid pixels at the finest level that found a raw pair
   * (the coverage TrackerOptions::min_model_inlier_ratio tests); 0 when ICP did not run. */
  double model_inlier_ratio = 0.0;
  StageTimes times;
};

/** \brief A tracker that estimates camera_from_model frame by frame from raw depth: what the tracking loop
 * (TrackingLoop, tracker/tracking_loop.h) needs of CadModelTracker (the paper's method) and FrameToFrameTracker (its
 * KinectFusion-style baseline) alike. Not thread-safe; one tracker per thread. */
class DepthTracker
{
public:
  using Ptr = pcl::shared_ptr<DepthTracker>;
  using ConstPtr = pcl::shared_ptr<const DepthTracker>;

  virtual ~DepthTracker() = default;
  DepthTracker(const DepthTracker&) = delete;
  DepthTracker& operator=(const DepthTracker&) = delete;

  /** \brief A short name for tables, file names and command lines: "model" or "frame_to_frame". */
  virtual std::string method() const = 0;

  /** \brief Sets the pose the next frame starts from (initialization, or a reset to ground truth). A pose with a
   * non-finite entry (NaN, from a corrupt ground-truth line) is kept, and every track() from it then fails with
   * TrackingReport::failure_reason saying so, until a finite pose is set; no exception is raised. */
  virtual void reset(const Eigen::Isometry3d& camera_from_model) = 0;

  /** \brief Tracks one raw frame (metres, NaN = missing, the intrinsics' size). A frame of another size, or whose
   * depth_m holds another number of values than its width x height, is a failed frame (TrackingReport::tracked
   * false, the reason naming both), not an exception. */
  TrackingReport track(const DepthFrame& raw_depth);

  /** \brief The same, writing into `report`: a report reused from frame to frame keeps the capacity of its strings
   * and per-level vector, so that steady-state tracking allocates nothing of the tracker's own. */
  virtual void track(const DepthFrame& raw_depth, TrackingReport& report) = 0;

  /** \brief The pose after the last frame (or the last reset()), camera_from_model. */
  virtual const Eigen::Isometry3d& pose() const = 0;

  virtual const CameraIntrinsics& intrinsics() const = 0;

  virtual const TrackerOptions& options() const = 0;

  /** \brief The last frame given to track() in the ideal pinhole geometry the renderer uses: undistorted when
   * TrackerOptions::raw_filter.undistort is set, otherwise the frame itself (never bilateral-filtered). This is what
   * metric B must compare the rendering with. Refers to the caller's frame when that was not undistorted, so it is
   * valid only while that frame lives, and only after a track() that got past the frame-size check. */
  virtual const DepthFrame& lastPinholeRawDepth() const = 0;

protected:
  DepthTracker() = default;
};

} // namespace cad_tracking
} // namespace pcl
