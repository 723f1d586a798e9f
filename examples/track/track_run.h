#pragma once

// pcl_cad_track's run: opens the source, the model and the tracker the options name, runs the tracking loop with the
// evaluation, the report's frame writers, the overlay images, the viewer and the progress display as observers, and
// has the report written.

#include "../command_line.h"
#include "track_options.h"

namespace pcl {
namespace cad_tracking {
namespace examples {

/** \brief Runs pcl_cad_track as `options` say; returns the program's exit status.
 * \throws UsageError for what only the opened source shows to be wrong (-frames beyond its length, -corrected_gt
 *         without ground truth, no model, no initial pose, -undistort without distortion)
 * \throws whatever opening the source, the model or the tracker throws */
int runTrack(const TrackOptions& options, CommandLine& command_line);

} // namespace examples
} // namespace cad_tracking
} // namespace pcl
