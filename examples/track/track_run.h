#pragma once

// pcl_cad_track's run: opens the source, the model and the tracker the options name, runs the tracking loop with the
// evaluation, the report's frame writers, the overlay images, the viewer and the progress display as observers, and
// has the report written.

#include "../command_line.h"
#include "track_options.h"

#include <pcl/cad_tracking/depth/frame_source.h>
#include <pcl/cad_tracking/io/depth_sequence.h>
#include <pcl/cad_tracking/visualization/tracking_viewer.h>

#include <memory>

namespace pcl {
namespace cad_tracking {
namespace examples {

/** \brief The source the options name: a dataset (random access: its length, model, ground-truth file) or a live
 * camera (a stream only). */
struct OpenedSource
{
  std::unique_ptr<DepthSequence> dataset;
  std::unique_ptr<FrameSource> camera;

  FrameSource& source() const
  {
    return dataset ? static_cast<FrameSource&>(*dataset) : *camera;
  }
};

/** \brief Opens the source and checks what only it can show wrong (-frames beyond its length, -corrected_gt without
 * ground truth, -undistort without distortion). \throws UsageError for those */
OpenedSource openSource(const TrackOptions& options, CommandLine& command_line);

/** \brief Runs pcl_cad_track as `options` say; returns the program's exit status.
 * \throws UsageError for what only the opened source shows to be wrong (-frames beyond its length, -corrected_gt
 *         without ground truth, no model, no initial pose, -undistort without distortion)
 * \throws whatever opening the source, the model or the tracker throws */
int runTrack(const TrackOptions& options, CommandLine& command_line);

/** \brief runTrack() for a scene of several objects: options.objects, or else the objects the sequence's scene file
 * names (DepthSequence::sceneObjects(), started from their ground truth at frame 0). MultiObjectTracker frame after
 * frame; each object's trajectory (and ground truth where the sequence knows the object by name), per-object columns
 * in frames.csv and a summary block per object (track_objects_run.cpp). */
int runTrackObjects(const TrackOptions& options, CommandLine& command_line, const OpenedSource& opened);

/** \brief Refuses, as a usage error, the options that several objects do not have yet. */
void refuseOptionsSeveralObjectsLack(const CommandLine& command_line);

/** \brief The viewer's options as -view, -view_paused and -view_screenshots ask (the screenshot folder created), its
 * colour scale the ICP's distance gate: the same for one object and for several. */
TrackingViewerOptions viewerOptions(const TrackOptions& options);

} // namespace examples
} // namespace cad_tracking
} // namespace pcl
