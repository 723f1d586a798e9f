// pcl_cad_benchmark_raw_normals: how far the raw frame's normals are from the true surface's under realistic sensor
// noise, per pyramid level, per sensor preset and per way of estimating them. The raw normals matter only for the
// 20 degree gate between raw and rendered normals (the point-to-plane residual uses the rendered ones), so the
// figure of merit is the fraction of pixels whose raw normal is within 20 degrees of the truth.
//
// For every -step-th frame of the simulated benchmark sequences (makeBenchmarkSequences), the static scene is
// rendered at the true pose (the ideal depth) and passed through the sequence's sensor model (the raw depth). Both
// get the tracker's pyramid: the ideal one with the rendered-depth options (creases without normals), the raw one with
// each method below. Error = angle between raw and ideal normal at the pixels where both have one; coverage = raw
// normals / ideal normals on those levels. Time = median raw preprocessing (filter + pyramid) per frame on this
// machine, all threads.
//
// Methods: the plain cross product (the tracker's normals before the robustness issue), the paper's optional
// bilateral filter before it (RawDepthFilterOptions defaults), and the edge-aware box smoothing of
// NormalEstimationOptions::smoothing_radius_px at several radii.
#include "benchmark_support.h"
#include "command_line.h"

#include <pcl/cad_tracking/common/progress_bar.h>
#include <pcl/cad_tracking/depth/depth_filters.h>
#include <pcl/cad_tracking/depth/depth_pyramid.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/simulation/benchmark_sequences.h>
#include <pcl/cad_tracking/simulation/depth_sensor_model.h>

#include <pcl/console/print.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

using namespace pcl::cad_tracking;
using pcl::cad_tracking::benchmark::cpuModel;
using pcl::cad_tracking::benchmark::percentile;

namespace {

struct Method
{
  std::string name;
  bool bilateral = false;
  int smoothing_radius_px = 0;
};

struct Accumulator
{
  std::vector<std::vector<double>> angles_deg; // per level
  std::vector<double> raw_normals, ideal_normals;
  std::vector<double> times_ms;
};

} // namespace

int
main(int argc, char** argv)
{
  examples::CommandLine command_line(argc, argv, "pcl_cad_benchmark_raw_normals");
  if (command_line.helpRequested()) {
    pcl::console::print_info("Raw-normal error against the true surface per level, sensor and method.\n"
                             "Usage: %s [-sequence NAMES|all] [-sensor NAMES|benchmark] [-step N (default 15, at\n"
                             "          least 1)]\n"
                             "Unknown options, stray arguments, unknown names and values that are not numbers are\n"
                             "refused (exit 2).\n",
                             argv[0]);
    return 0;
  }
  try {
    std::string sequences_text = "all", sensors_text = "benchmark";
    int step = 15;
    command_line.nameList("-sequence", sequences_text, benchmarkSequenceNames(), "all");
    command_line.nameList("-sensor", sensors_text, benchmark::sensorPresetNames(), "benchmark");
    command_line.value("-step", step, examples::Quantity{"the frame step", "15"}.atLeast(1));
    command_line.finish();
    const std::vector<SimulatedSequenceSpec> specs = makeBenchmarkSequences(sequences_text, sensors_text, 1.0);
    const std::vector<Method> methods = {{"cross product", false, 0},
                                         {"bilateral + cross product", true, 0},
                                         {"smoothed r = 2", false, 2},
                                         {"smoothed r = 4", false, 4},
                                         {"smoothed r = 8", false, 8}};
    const int num_levels = 3;
    std::map<std::string, std::vector<Accumulator>> by_sensor; // sensor -> per method
    int total_frames = 0;
    for (const SimulatedSequenceSpec& spec : specs)
      total_frames += (spec.num_frames + step - 1) / step;
    ProgressBar progress("raw normals", total_frames);
    int done = 0;
    for (const SimulatedSequenceSpec& spec : specs) {
      const std::string sensor = spec.sensor.name;
      std::vector<Accumulator>& accumulators = by_sensor[sensor];
      if (accumulators.empty()) {
        accumulators.resize(methods.size());
        for (Accumulator& accumulator : accumulators) {
          accumulator.angles_deg.resize(num_levels);
          accumulator.raw_normals.assign(num_levels, 0.0);
          accumulator.ideal_normals.assign(num_levels, 0.0);
        }
      }
      DepthRenderer renderer(DepthRendererBackend::SOFTWARE);
      renderer.setModel(spec.scene.staticGeometry());
      renderer.setIntrinsics(spec.intrinsics);
      const DepthSensorSimulator simulator(spec.sensor, spec.intrinsics);
      DepthPyramidOptions ideal_options = DepthPyramidOptions::forRenderedDepth();
      ideal_options.num_levels = num_levels;
      ideal_options.build_point_clouds = false;
      DepthPyramid ideal_pyramid, raw_pyramid;
      DepthFrame ideal, raw, filtered;
      const RawDepthFilterOptions filter;
      for (int k = 0; k < spec.num_frames; k += step) {
        renderer.render(spec.trajectory.cameraFromWorld(k / spec.frame_rate_hz), ideal);
        simulator.simulate(ideal, spec.seed * 100003u + static_cast<std::uint64_t>(k), raw);
        ideal_pyramid.build(ideal, spec.intrinsics, ideal_options);
        for (std::size_t m = 0; m < methods.size(); ++m) {
          DepthPyramidOptions raw_options = DepthPyramidOptions::forRawDepth();
          raw_options.num_levels = num_levels;
          raw_options.build_point_clouds = false;
          raw_options.normals.smoothing_radius_px = methods[m].smoothing_radius_px;
          const auto start = std::chrono::steady_clock::now();
          const DepthFrame* input = &raw;
          if (methods[m].bilateral) {
            bilateralFilterDepth(raw, filtered, filter.bilateral_sigma_space_px, filter.bilateral_sigma_depth_m,
                                 filter.bilateral_radius_px);
            input = &filtered;
          }
          raw_pyramid.build(*input, spec.intrinsics, raw_options);
          accumulators[m].times_ms.push_back(
              std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
          for (int l = 0; l < num_levels; ++l) {
            const VertexNormalMap& a = raw_pyramid.level(l).maps;
            const VertexNormalMap& b = ideal_pyramid.level(l).maps;
            for (std::size_t i = 0; i < b.size(); ++i) {
              if (!std::isfinite(b.normal_z[i]))
                continue;
              accumulators[m].ideal_normals[static_cast<std::size_t>(l)] += 1.0;
              if (!std::isfinite(a.normal_z[i]))
                continue;
              accumulators[m].raw_normals[static_cast<std::size_t>(l)] += 1.0;
              const double dot = static_cast<double>(a.normal_x[i]) * b.normal_x[i] +
                                 static_cast<double>(a.normal_y[i]) * b.normal_y[i] +
                                 static_cast<double>(a.normal_z[i]) * b.normal_z[i];
              accumulators[m].angles_deg[static_cast<std::size_t>(l)].push_back(
                  std::acos(std::max(-1.0, std::min(1.0, dot))) * 180.0 / M_PI);
            }
          }
        }
        progress.update(++done);
      }
    }
    progress.finish();
    std::printf("pcl_cad_benchmark_raw_normals: every %d-th frame of %zu simulated sequences; %s\n\n", step,
                specs.size(), cpuModel().c_str());
    std::printf("| sensor | method | level | median error deg | p90 error deg | within 20 deg | coverage | median ms per "
                "frame |\n|---|---|---:|---:|---:|---:|---:|---:|\n");
    for (auto& [sensor, accumulators] : by_sensor)
      for (std::size_t m = 0; m < methods.size(); ++m) {
        Accumulator& accumulator = accumulators[m];
        for (int l = 0; l < num_levels; ++l) {
          std::vector<double>& angles = accumulator.angles_deg[static_cast<std::size_t>(l)];
          std::size_t within = 0;
          for (const double angle : angles)
            within += angle <= 20.0 ? 1 : 0;
          const double coverage = accumulator.raw_normals[static_cast<std::size_t>(l)] /
                                  std::max(1.0, accumulator.ideal_normals[static_cast<std::size_t>(l)]);
          std::printf("| %s | %s | %d | %.1f | %.1f | %.1f %% | %.1f %% | %.1f |\n", sensor.c_str(),
                      methods[m].name.c_str(), l, percentile(angles, 0.5), percentile(angles, 0.9),
                      100.0 * static_cast<double>(within) / std::max<std::size_t>(1, angles.size()), 100.0 * coverage,
                      percentile(accumulator.times_ms, 0.5));
        }
      }
    return 0;
  } catch (const examples::UsageError& error) {
    return command_line.reportUsageError(error);
  } catch (const std::exception& error) {
    pcl::console::print_error("%s\n", error.what());
    return 2;
  }
}
