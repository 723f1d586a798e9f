#include <pcl/cad_tracking/visualization/image_export.h>
#include <pcl/cad_tracking/visualization/tracking_observers.h>
#include <pcl/cad_tracking/visualization/tracking_overlay.h>

#include <pcl/console/print.h>

#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <system_error>

namespace pcl {
namespace cad_tracking {

OverlayImageWriter::OverlayImageWriter(const std::string& folder)
    : folder_(folder)
{
  std::error_code error;
  if (!std::filesystem::is_directory(folder_, error) && !std::filesystem::create_directories(folder_, error))
    throw std::runtime_error("OverlayImageWriter: cannot create " + folder_ + ": " + error.message());
}

void
OverlayImageWriter::onFrame(const LoopFrame& frame, LoopRequests& requests)
{
  (void)requests;
  if (frame.model_depth == nullptr)
    return; // no depth, no estimate yet, or no renderer: nothing to draw
  char name[32];
  std::snprintf(name, sizeof(name), "%05d.png", frame.frame->index);
  saveRgbPng(folder_ + "/overlay_" + name, trackingOverlay(frame.frame->depth, *frame.model_depth));
  double range_mm = 0.0;
  saveRgbPng(folder_ + "/residual_" + name, signedResidualImage(frame.frame->depth, *frame.model_depth, range_mm));
  ++pairs_written_;
}

TrackingViewerObserver::TrackingViewerObserver(TrackingViewer& viewer)
    : viewer_(viewer)
{}

void
TrackingViewerObserver::onFrame(const LoopFrame& frame, LoopRequests& requests)
{
  (void)requests;
  if (closed_at_frame_ >= 0 || frame.model_depth == nullptr)
    return;
  if (!viewer_.show(frame.frame->index, frame.frame->depth, *frame.model_depth, frame.estimated_camera_from_model,
                    frame.report->state, frame.report->failure_reason)) {
    closed_at_frame_ = frame.frame->index;
    pcl::console::print_info("\nviewer closed at frame %d; tracking goes on to the end\n", closed_at_frame_);
  }
}

} // namespace cad_tracking
} // namespace pcl
