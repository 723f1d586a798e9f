// pcl_cad_record_oni: records a depth sequence to an ONI file through OpenNI2 alone (the project's virtual OpenNI2
// device and openni::Recorder), with the exact intrinsics in a ROS camera_info sidecar FILE.oni.yaml.
#include "command_line.h"
#include "intrinsics_arguments.h"

#include <pcl/cad_tracking/io/oni_io.h>

#include <pcl/console/print.h>

#include <cstdio>
#include <exception>
#include <string>

using namespace pcl::cad_tracking;
using pcl::console::print_error;
using pcl::console::print_info;

namespace {

void
printHelp(const char* program)
{
  print_info(
      "Usage: %s -sequence SPEC -out FILE.oni [-frames N] [-intrinsics FILE | -fx F -fy F -cx C -cy C]\n"
      "Records the depth frames of a sequence to an OpenNI2 recording, losslessly (OpenNI's 16z codec), one frame at\n"
      "a time so that none is dropped, and writes its exact intrinsics beside it as FILE.oni.yaml (ROS camera_info).\n"
      "  -sequence SPEC  what pcl_cad_track -sequence takes: castle-simu, castel, a TUM RGB-D folder, a folder of\n"
      "                  PCD files, pcl_cad_simulate's output\n"
      "  -intrinsics FILE  the sequence's intrinsics (ROS YAML, ViSP or OpenCV XML, ...; required for PCD folders\n"
      "                  and TUM folders without depth_camera.yaml; for the ViSP datasets they replace their own)\n"
      "  -fx F -fy F -cx C -cy C  the same as values in pixels\n"
      "  -out FILE.oni   the recording to write (overwritten)\n"
      "  -frames N       record only the first N frames (default: all)\n"
      "Depth is stored as ONI_PIXEL_FORMAT_DEPTH_1_MM (rounded to the millimetre; 0 = no depth). Play it back with\n"
      "  pcl_cad_track -sequence FILE.oni ...\n"
      "The recording goes through the virtual device pcl_cad_tracking://SPEC, which OpenNI2 loads from the build\n"
      "tree's lib/OpenNI2/Drivers (or, installed, from beside Debian's drivers).\n"
      "Every argument must belong to an option: unknown options, stray arguments and repeated options are refused\n"
      "(exit status 2).\n",
      program);
}

} // namespace

int
main(int argc, char** argv)
{
  examples::CommandLine command_line(argc, argv, "pcl_cad_record_oni");
  if (command_line.empty() || command_line.helpRequested()) {
    printHelp(argv[0]);
    return command_line.empty() ? 1 : 0;
  }
  try {
    std::string spec;
    std::string oni_path;
    int frames = 0;
    const bool spec_given = command_line.text("-sequence", spec, "a depth sequence (see -h)");
    const bool out_given = command_line.text("-out", oni_path, "an .oni file to write");
    command_line.value("-frames", frames, examples::Quantity{"the number of frames", "all"}.atLeast(1));
    const examples::IntrinsicsArguments intrinsics_arguments = examples::readIntrinsicsArguments(command_line, false);
    command_line.finish();
    if (!spec_given)
      command_line.fail("no -sequence given (see -h)");
    if (!out_given)
      command_line.fail("no -out given (see -h)");

    IntrinsicsSource intrinsics;
    intrinsics.path = intrinsics_arguments.path;
    intrinsics.intrinsics = intrinsics_arguments.values;
    const OniRecording recording = recordOni(spec, oni_path, frames, intrinsics);
    std::printf("recorded %d frames of %s (%d x %d, DEPTH_1_MM) to %s; intrinsics fx %.6g fy %.6g cx %.6g cy %.6g "
                "in %s\n",
                recording.frames, spec.c_str(), recording.intrinsics.width, recording.intrinsics.height,
                recording.oni_path.c_str(), recording.intrinsics.fx, recording.intrinsics.fy, recording.intrinsics.cx,
                recording.intrinsics.cy, recording.intrinsics_path.c_str());
    return 0;
  } catch (const examples::UsageError& error) {
    return command_line.reportUsageError(error);
  } catch (const std::exception& error) {
    print_error("%s\n", error.what());
    return 2;
  }
}
