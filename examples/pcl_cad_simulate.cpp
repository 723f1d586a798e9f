// pcl_cad_simulate: writes the simulated benchmark sequences (realistic depth-sensor noise over the project's renders,
// exact ground truth) in the TUM RGB-D layout that pcl_cad_track reads.
#include "benchmark_support.h"
#include "command_line.h"

#include <pcl/cad_tracking/common/progress_bar.h>
#include <pcl/cad_tracking/io/depth_frame_io.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/simulation/benchmark_sequences.h>
#include <pcl/cad_tracking/visualization/image_export.h>

#include <pcl/console/print.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

using namespace pcl::cad_tracking;
using pcl::console::print_error;
using pcl::console::print_info;

namespace {

void
printHelp(const char* program)
{
  std::string names, scene_names;
  for (const std::string& name : benchmarkSequenceNames())
    names += " " + name;
  for (const std::string& name : benchmarkSceneNames())
    scene_names += " " + name;
  print_info("Simulates depth sequences with exact ground truth and writes them in the TUM RGB-D layout\n"
             "(depth/*.png, depth.txt, groundtruth.txt, depth_camera.yaml, model.ply), one folder per sequence and\n"
             "sensor: OUT/<sequence>_<sensor>, with false-colour previews of its first, middle and last frames.\n"
             "`pcl_cad_track -sequence OUT/<sequence>_<sensor>` tracks one.\n"
             "Usage: %s [options]\n"
             "  -sequence NAMES     comma-separated benchmark sequences, or all (default):%s\n"
             "                      or scenes with several objects (not in all; they add objects.txt and\n"
             "                      objects/NAME.ply, and the share of frames each object is 30 %% visible):%s\n"
             "  -sensor NAMES       comma-separated sensors: ideal, kinect_v1, realsense_d435, sr300, or benchmark\n"
             "                      (default: kinect_v1,realsense_d435)\n"
             "  -frame_scale S      stretch (S > 1) or shorten (S < 1) every camera path in time, more than 0\n"
             "                      (default 1)\n"
             "  -distortion K1,K2,P1,P2,K3  lens distortion of the raw frames (OpenCV's order and direction), all 5\n"
             "                      coefficients, written into depth_camera.yaml for pcl_cad_track -undistort\n"
             "                      (default: the preset's)\n"
             "  -renderer NAME      software (default, no X display) or vtk\n"
             "  -out DIR            output folder (default out/simulated)\n"
             "Every argument must belong to an option: unknown options, stray arguments, repeated options, unknown\n"
             "names and values that are not numbers are refused with exit status 2.\n",
             program, names.c_str(), scene_names.c_str());
}

} // namespace

int
main(int argc, char** argv)
{
  examples::CommandLine command_line(argc, argv, "pcl_cad_simulate");
  if (command_line.helpRequested()) {
    printHelp(argv[0]);
    return 0;
  }
  try {
    std::string sequences_text = "all", sensors_text = "benchmark", renderer_name = "software",
                out_dir = "out/simulated";
    double frame_scale = 1.0;
    std::vector<std::string> sequence_names = benchmarkSequenceNames();
    for (const std::string& name : benchmarkSceneNames())
      sequence_names.push_back(name);
    command_line.nameList("-sequence", sequences_text, sequence_names, "all");
    command_line.nameList("-sensor", sensors_text, benchmark::sensorPresetNames(), "benchmark");
    command_line.value("-frame_scale", frame_scale, examples::Quantity{"a factor of the frame counts", "0.5"}.above(0));
    command_line.choice("-renderer", renderer_name, {"software", "vtk"});
    command_line.text("-out", out_dir, "an output folder");
    std::vector<double> distortion;
    const bool distortion_given =
        command_line.list("-distortion", distortion, examples::ListShape::exactly(5, "numbers", "k1,k2,p1,p2,k3"),
                          examples::Quantity{"a distortion coefficient", "0.1"});
    command_line.finish();
    const DepthRendererBackend backend = parseDepthRendererBackend(renderer_name);

    // Every name is checked before anything is written, so a typo does not leave half a benchmark behind.
    std::vector<SimulatedSequenceSpec> specs = makeBenchmarkSequences(sequences_text, sensors_text, frame_scale);
    if (distortion_given)
      for (SimulatedSequenceSpec& spec : specs) {
        spec.sensor.distortion.k1 = distortion[0];
        spec.sensor.distortion.k2 = distortion[1];
        spec.sensor.distortion.p1 = distortion[2];
        spec.sensor.distortion.p2 = distortion[3];
        spec.sensor.distortion.k3 = distortion[4];
      }

    std::printf("%-24s %7s %9s %9s %10s %10s %9s %9s %8s %8s\n", "sequence", "frames", "speed m/s", "max m/s",
                "ang deg/s", "max deg/s", "model cov", "min cov", "invalid", "seconds");
    const auto start = std::chrono::steady_clock::now();
    int total_frames = 0;
    for (const SimulatedSequenceSpec& spec : specs) {
      ProgressBar progress("simulating " + spec.name, spec.num_frames);
      const SimulatedSequenceSummary summary = writeSimulatedSequence(spec, out_dir + "/" + spec.name, backend,
                                                                      [&progress](int done) { progress.update(done); });
      progress.finish();
      // What a person looks at first: the first, middle and last raw frames in false colour.
      for (const int frame : {0, spec.num_frames / 2, spec.num_frames - 1}) {
        char name[64];
        std::snprintf(name, sizeof(name), "/preview_%06d.png", frame);
        char depth_name[64];
        std::snprintf(depth_name, sizeof(depth_name), "/depth/%06d.png", frame);
        const std::string folder = out_dir + "/" + spec.name;
        saveRgbPng(folder + name, falseColourDepth(loadDepthPng(folder + depth_name, 5000.0)));
      }
      total_frames += summary.frames;
      std::printf("%-24s %7d %9.3f %9.3f %10.1f %10.1f %8.1f%% %8.1f%% %7.1f%% %8.2f\n", spec.name.c_str(),
                  summary.frames, summary.mean_speed_m_per_s, summary.max_speed_m_per_s,
                  summary.mean_angular_speed_deg_per_s, summary.max_angular_speed_deg_per_s,
                  100.0 * summary.mean_model_coverage, 100.0 * summary.min_model_coverage,
                  100.0 * summary.invalid_ratio, summary.seconds);
      for (std::size_t k = 0; k < spec.scene.objects.size(); ++k) {
        // Whether the scene keeps each object in view; 30 % is the share docs/SIMULATION.md reports objects3 by.
        const std::vector<double>& visible = summary.object_visible_fraction[k];
        const std::size_t mostly_visible =
            static_cast<std::size_t>(std::count_if(visible.begin(), visible.end(), [](double f) { return f >= 0.3; }));
        double mean = 0.0;
        for (const double f : visible)
          mean += f / static_cast<double>(visible.size());
        std::printf("  object %-15s at least 30 %% visible in %zu of %zu frames, visible %.1f %% on average, %.1f %% "
                    "at least\n",
                    spec.scene.objects[k].name.c_str(), mostly_visible, visible.size(), 100.0 * mean,
                    100.0 * *std::min_element(visible.begin(), visible.end()));
      }
      std::fflush(stdout);
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("%zu sequences, %d frames in %.1f s (%s renderer), written to %s/\n", specs.size(), total_frames,
                seconds, toString(backend).c_str(), out_dir.c_str());
    return 0;
  } catch (const examples::UsageError& error) {
    return command_line.reportUsageError(error);
  } catch (const std::exception& error) {
    print_error("%s\n", error.what());
    return 2;
  }
}
