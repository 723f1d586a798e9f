#pragma once

#include <pcl/cad_tracking/tracker/tracking_loop.h>
#include <pcl/cad_tracking/visualization/tracking_viewer.h>

#include <string>

namespace pcl {
namespace cad_tracking {

/** \brief A TrackingLoop observer that writes, per frame with depth and an estimate, DIR/overlay_NNNNN.png (the
 * model's outline in white and depth edges in magenta over the raw depth, trackingOverlay()) and DIR/residual_NNNNN.png
 * (raw - model in mm with a colour bar, signedResidualImage()), NNNNN the frame index. It draws the frame and the
 * model render the loop already has (LoopFrame::frame, model_depth), so the loop needs a model renderer
 * (TrackingLoop::setModelRenderer()); frames without a render are skipped. */
class OverlayImageWriter : public TrackingObserver
{
public:
  /** \param[in] folder where the images go; created when missing
   * \throws std::runtime_error when the folder cannot be created */
  explicit OverlayImageWriter(const std::string& folder);

  void onFrame(const LoopFrame& frame, LoopRequests& requests) override;

  /** \brief Overlay and residual pairs written so far. */
  int pairsWritten() const
  {
    return pairs_written_;
  }

  const std::string& folder() const
  {
    return folder_;
  }

private:
  std::string folder_;
  int pairs_written_ = 0;
};

/** \brief A TrackingLoop observer that shows every frame with depth and an estimate in a TrackingViewer (not owned),
 * with the frame and the model render the loop already has; once the user closes the window it shows nothing more and
 * says so (pcl::console), and tracking goes on. */
class TrackingViewerObserver : public TrackingObserver
{
public:
  explicit TrackingViewerObserver(TrackingViewer& viewer);

  void onFrame(const LoopFrame& frame, LoopRequests& requests) override;

  /** \brief The frame on which the window was closed; -1 while it is open. */
  int closedAtFrame() const
  {
    return closed_at_frame_;
  }

private:
  TrackingViewer& viewer_;
  int closed_at_frame_ = -1;
};

} // namespace cad_tracking
} // namespace pcl
