#pragma once

#include <pcl/memory.h>
#include <pcl/cad_tracking/model/triangle_mesh.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/tracker/depth_tracker.h>

#include <Eigen/Geometry>

#include <memory>
#include <string>

namespace pcl {
namespace cad_tracking {

/** \brief Tracks a depth camera against a CAD model: the loop of Korkalo & Kahn 2016, Figure 2.
 *
 * For every raw frame: render the model at the previous pose P(k-1) with the frame's intrinsics; build 3-level
 * pyramids with normals of the raw and the rendered depth; align the raw points (source, camera k) to the rendered
 * points (destination, camera k-1) with ProjectiveIcp; compose the increment: P(k) = (camera_{k-1}_from_camera_k)^-1
 * P(k-1). The rendered points stay in camera k-1's frame rather than being moved to the model frame as in the paper;
 * the two are the same alignment, and this one spares a transform of the whole destination per frame. Because every
 * frame is aligned to the model itself, errors do not accumulate the way they do in depth SLAM.
 *
 * A frame that cannot be used (wrong size, no valid depth, the model out of view, too few inliers, a degenerate
 * system, a low inlier ratio) leaves the pose unchanged and says why in its report; tracking continues with the next
 * frame. Not thread-safe; one tracker per thread. With the VTK renderer backend it starts Xvfb through its renderer
 * when no DISPLAY is set. FrameToFrameTracker is the same loop without the model, the papers' drifting baseline. */
class CadModelTracker : public DepthTracker
{
public:
  using Ptr = pcl::shared_ptr<CadModelTracker>;
  using ConstPtr = pcl::shared_ptr<const CadModelTracker>;

  /** \throws std::invalid_argument for an empty model or intrinsics that fail CameraIntrinsics::validate(). */
  CadModelTracker(const TriangleMesh& model, const CameraIntrinsics& intrinsics,
                  const TrackerOptions& options = TrackerOptions());
  ~CadModelTracker() override;

  /** \brief "model". */
  std::string method() const override;

  /** \brief Sets the pose the next frame starts from (initialization, or a reset to ground truth): the model is
   * rendered there for the next frame. */
  void reset(const Eigen::Isometry3d& camera_from_model) override;

  using DepthTracker::track;

  /** \brief Tracks one raw frame into a reused `report`; steady-state tracking then allocates nothing with the
   * SOFTWARE renderer backend (VTK and Mesa allocate inside every VTK render, see docs/PERFORMANCE.md). */
  void track(const DepthFrame& raw_depth, TrackingReport& report) override;

  const Eigen::Isometry3d& pose() const override;

  const CameraIntrinsics& intrinsics() const override;

  const TrackerOptions& options() const override;

  const DepthFrame& lastPinholeRawDepth() const override;

  /** \brief The tracker's renderer, holding the model and the intrinsics, for evaluation renders (metrics A and B).
   * Rendering with it between frames does not disturb tracking. */
  DepthRenderer& renderer();

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

} // namespace cad_tracking
} // namespace pcl
