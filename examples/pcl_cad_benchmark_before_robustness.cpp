// pcl_cad_track with the tracker as it was before the robustness measures (benchmark::disableRobustnessMeasures),
// for the before/after rows of docs/ACCURACY.md and docs/PERFORMANCE.md. Takes every option of pcl_cad_track; the
// tracker's options start from that variant, and each option given overrides what it names.
#include "before_robustness.h"
#include "command_line.h"
#include "track/track_options.h"
#include "track/track_run.h"

#include <pcl/console/print.h>

#include <cstdio>
#include <exception>

using namespace pcl::cad_tracking;

int
main(int argc, char** argv)
{
  examples::CommandLine command_line(argc, argv, "pcl_cad_benchmark_before_robustness");
  if (command_line.helpRequested()) {
    std::printf("%s: pcl_cad_track with the robustness measures switched off (no association windows, raw normals\n"
                "unsmoothed, Tukey's weighting at every level, every source point, frames with an unconstrained\n"
                "direction dropped, no free-space test). Options: those of pcl_cad_track, below.\n\n",
                argv[0]);
    examples::printTrackHelp(argv[0]);
    return 0;
  }
  try {
    TrackerOptions before;
    benchmark::disableRobustnessMeasures(before);
    const examples::TrackOptions options = examples::parseTrackOptions(command_line, before);
    return examples::runTrack(options, command_line);
  } catch (const examples::UsageError& error) {
    return command_line.reportUsageError(error);
  } catch (const std::exception& error) {
    pcl::console::print_error("%s\n", error.what());
    return 2;
  }
}
