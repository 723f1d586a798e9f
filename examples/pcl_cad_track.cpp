// pcl_cad_track: tracks a depth sequence against a CAD model (Korkalo & Kahn 2016) and reports how well it went in
// the papers' terms: pose errors against ground truth with resets, 3D reprojection metrics A and B, stage times.
// The program is three parts: the command line (track/track_options), the run (track/track_run: the tracking loop
// and its observers) and the report writers (track/track_report).
#include "command_line.h"
#include "track/track_options.h"
#include "track/track_run.h"

#include <pcl/console/print.h>

#include <exception>

using namespace pcl::cad_tracking;

int
main(int argc, char** argv)
{
  examples::CommandLine command_line(argc, argv, "pcl_cad_track");
  if (command_line.helpRequested()) {
    examples::printTrackHelp(argv[0]);
    return 0;
  }
  try {
    const examples::TrackOptions options = examples::parseTrackOptions(command_line);
    return examples::runTrack(options, command_line);
  } catch (const examples::UsageError& error) {
    return command_line.reportUsageError(error);
  } catch (const std::exception& error) {
    pcl::console::print_error("%s\n", error.what());
    return 2;
  }
}
