#pragma once

#include <pcl/memory.h>
#include <pcl/cad_tracking/tracker/depth_tracker.h>

#include <Eigen/Geometry>

#include <memory>
#include <string>

namespace pcl {
namespace cad_tracking {

/** \brief The frame-to-frame baseline of Korkalo & Kahn's experiments (their KinectFusion role, simplified): the same
 * raw-depth preprocessing and projective point-to-plane ICP as CadModelTracker, with the same TrackerOptions, but each
 * raw frame is aligned to the previous raw frame instead of to the model rendered at the previous pose. No model is
 * used after the initial pose.
 *
 * For every raw frame k: build its pyramid with normals (raw-depth options, for the reference as well as for the
 * source, since both are sensor depth); align it (source, camera k) to the reference pyramid of frame k-1
 * (destination, camera k-1) with ProjectiveIcp; compose the increment: P(k) = (camera_{k-1}_from_camera_k)^-1 P(k-1);
 * the frame becomes the next reference. Every increment's error stays in the pose, so the error grows with the
 * number of frames (drift), which the model-based tracker, aligning every frame to the model, does not show. Unlike
 * KinectFusion there is no volume: the reference is one frame, not a fused model of all frames so far.
 *
 * The first frame after reset() (and after construction) only becomes the reference: it is reported tracked, with
 * the reset pose and no ICP levels. TrackerOptions::min_model_inlier_ratio applies to the reference frame's points.
 *
 * A frame that cannot be used (wrong size, no valid depth, too few inliers, a degenerate system, a low inlier ratio)
 * leaves the pose unchanged, says why in its report, and leaves the reference as it was: the next frame is aligned to
 * the last frame that was tracked, whose pose is known. Replacing the reference by the failed frame instead (always
 * going on from the newest frame) would pair that frame with the previous frame's pose and turn the motion between
 * the two, which nothing measured, into a permanent error of every later pose; keeping the reference costs only a
 * wider baseline for the next alignment. A camera that has moved too far from the reference for ICP to
 * bridge keeps failing until reset().
 *
 * Steady-state tracking allocates nothing of its own (it renders nothing). Not thread-safe; one tracker per thread. */
class FrameToFrameTracker : public DepthTracker
{
public:
  using Ptr = pcl::shared_ptr<FrameToFrameTracker>;
  using ConstPtr = pcl::shared_ptr<const FrameToFrameTracker>;

  /** \throws std::invalid_argument for intrinsics that fail CameraIntrinsics::validate() or no pyramid level. */
  explicit FrameToFrameTracker(const CameraIntrinsics& intrinsics, const TrackerOptions& options = TrackerOptions());
  ~FrameToFrameTracker() override;

  /** \brief "frame_to_frame". */
  std::string method() const override;

  /** \brief Forgets the reference; the next usable frame becomes the reference at `camera_from_model`, as a
   * KinectFusion reset starts a new volume at the given pose. */
  void reset(const Eigen::Isometry3d& camera_from_model) override;

  using DepthTracker::track;

  void track(const DepthFrame& raw_depth, TrackingReport& report) override;

  const Eigen::Isometry3d& pose() const override;

  const CameraIntrinsics& intrinsics() const override;

  const TrackerOptions& options() const override;

  const DepthFrame& lastPinholeRawDepth() const override;

  /** \brief Whether a reference frame is held (false after construction and reset() until a usable frame). */
  bool hasReference() const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

} // namespace cad_tracking
} // namespace pcl
