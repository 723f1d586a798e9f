#pragma once

#include <pcl/cad_tracking/camera/camera_intrinsics.h>
#include <pcl/cad_tracking/depth/depth_frame.h>
#include <pcl/cad_tracking/model/triangle_mesh.h>
#include <pcl/cad_tracking/tracker/depth_tracker.h>

#include <Eigen/Geometry>

#include <memory>
#include <string>
#include <vector>

namespace pcl {
namespace cad_tracking {

/** \brief Settings of TrackingViewer. */
struct TrackingViewerOptions
{
  bool start_paused = false;   ///< wait for a key before the first frame
  std::string screenshot_dir;  ///< when set, the window is saved as DIR/view_NNNNN.png after every frame
  int width_px = 1024;         ///< window size
  int height_px = 768;
  double max_distance_m = 0.05; ///< pairs farther apart are drawn as rejected (the tracker's distance gate)
  double residual_range_mm = 10.0; ///< the residual colour map saturates at +/- this
};

/** \brief One object of a viewer of several (TrackingViewer(objects, ...)). */
struct TrackingViewerObject
{
  std::string name;
  TriangleMesh model; ///< metres, its own frame
};

/** \brief A pcl::visualization::PCLVisualizer window for watching the tracker (pcl_cad_track -view), in the model's
 * frame: the model as a grey surface, the raw frame's points at the tracked pose coloured by their projective pair's
 * signed residual (raw - model along the ray: blue in front, white on, red behind the model; orange where the pair is
 * rejected beyond the distance gate; grey where the model does not cover the pixel), the camera's trajectory so far
 * as a line with the current camera as axes, and the frame number, state and failure as text.
 *
 * With several objects (the second constructor, showObjects()) the window shows the camera's frame instead: each
 * object's model in its own colour (objectOverlayColour(), as the overlays outline it) at its pose, hidden while it
 * has none, the raw points coloured by their pair with the objects' joint render, and each object's state as text.
 *
 * Keys: space pauses and resumes, n steps one frame while paused, q (PCLVisualizer's own) closes. Without a DISPLAY
 * the window opens on the library's private Xvfb (OffscreenDisplay), where only screenshots show it. */
class TrackingViewer
{
public:
  /** \throws std::runtime_error when no X display can be had; std::invalid_argument for invalid intrinsics */
  TrackingViewer(const TriangleMesh& model, const CameraIntrinsics& intrinsics,
                 const TrackingViewerOptions& options = TrackingViewerOptions());
  /** \brief A viewer of several objects (showObjects()).
   * \throws as the first constructor, and std::invalid_argument for no objects or an empty model */
  TrackingViewer(const std::vector<TrackingViewerObject>& objects, const CameraIntrinsics& intrinsics,
                 const TrackingViewerOptions& options = TrackingViewerOptions());
  ~TrackingViewer();
  TrackingViewer(const TrackingViewer&) = delete;
  TrackingViewer& operator=(const TrackingViewer&) = delete;

  /** \brief Shows one frame, then handles the window's events; blocks while paused.
   * \param[in] frame the sequence index (for the text)
   * \param[in] raw_depth the frame's depth; \param[in] model_depth the model rendered at `camera_from_model`
   * \param[in] state the tracker's state; \param[in] note a failure reason or other remark, may be empty
   * \return false once the window was closed (q): the caller should stop */
  bool show(int frame, const DepthFrame& raw_depth, const DepthFrame& model_depth,
            const Eigen::Isometry3d& camera_from_model, TrackingState state, const std::string& note);

  /** \brief Several objects: shows one frame in the camera's frame, then handles the window's events.
   * \param[in] model_depth the objects rendered jointly at `camera_from_objects` (the raw frame's size)
   * \param[in] camera_from_objects, has_pose, states one per object, in the constructor's order; an object without a
   *  pose is not drawn
   * \return false once the window was closed
   * \throws std::logic_error on a viewer of one model; std::invalid_argument for lists or frames of the wrong size */
  bool showObjects(int frame, const DepthFrame& raw_depth, const DepthFrame& model_depth,
                   const std::vector<Eigen::Isometry3d>& camera_from_objects, const std::vector<bool>& has_pose,
                   const std::vector<TrackingState>& states);

  /** \brief Screenshots written so far. */
  int screenshotsWritten() const;

  /** \brief Presses and releases a key in the window, through its VTK interactor as the X server's key events go
   * (PCLVisualizer's interactor style, then the viewer's keyboard callback): "space", "n", "q" as the keys above.
   * For scripts and tests that drive the viewer without a keyboard. */
  void pressKey(const std::string& key_sym);

  /** \brief Whether the viewer is paused (space toggles it; show() then blocks until n or space). */
  bool paused() const;

private:
  void finishSetUp();

  struct Impl;
  std::unique_ptr<Impl> impl_;
};

} // namespace cad_tracking
} // namespace pcl
