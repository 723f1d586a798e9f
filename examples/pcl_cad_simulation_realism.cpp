// pcl_cad_simulation_realism: checks the sr300 sensor model against ViSP's real castel frames (Intel SR300). Tracks
// castel as pcl_cad_track does, simulates the same frames (the castel model, a table under it, the tracked poses,
// castel's intrinsics and lens), and compares real against simulated inside the model's silhouette: residuals to
// the rendered model by depth, the invalid-pixel ratio, and both as a function of the distance to the silhouette.
// The sensor's free parameters were chosen on the even frames; the verdict is on the odd ones.
#include "command_line.h"

#include <pcl/cad_tracking/evaluation/sensor_realism.h>
#include <pcl/cad_tracking/io/depth_sequence.h>
#include <pcl/cad_tracking/model/cad_model_io.h>
#include <pcl/cad_tracking/simulation/depth_sensor_model.h>
#include <pcl/cad_tracking/simulation/simulated_sequence.h>
#include <pcl/cad_tracking/visualization/plots.h>

#include <pcl/console/print.h>

#include <boost/filesystem.hpp>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

using namespace pcl::cad_tracking;

namespace {

struct Verdict
{
  int checks = 0, passed = 0;
  void check(bool ok)
  {
    ++checks;
    passed += ok ? 1 : 0;
  }
};

} // namespace

int
main(int argc, char** argv)
{
  examples::CommandLine command_line(argc, argv, "pcl_cad_simulation_realism");
  if (command_line.helpRequested()) {
    pcl::console::print_info("Compares the sr300 sensor simulation with ViSP's real castel frames.\n"
                             "Usage: %s [-sequence castel (default) or a castel folder] [-out DIR (default "
                             "out/realism_castel)]\n"
                             "Unknown options and stray arguments are refused with exit status 2.\n",
                             argv[0]);
    return 0;
  }
  try {
    std::string spec = "castel", out_dir = "out/realism_castel";
    command_line.text("-sequence", spec, "castel or a castel folder");
    command_line.text("-out", out_dir, "an output folder");
    command_line.finish();
    const std::unique_ptr<DepthSequence> sequence = openDepthSequence(spec);
    // The comparison places the table under the model by the first pose and simulates the model: a sequence
    // without either cannot be compared.
    if (sequence->modelParts().empty() || !sequence->initialCameraFromModel())
      command_line.fail("-sequence " + spec + ": " + sequence->name() +
                        " has no known model or initial pose; the comparison needs both (castel has them)");
    boost::filesystem::create_directories(out_dir);
    const TriangleMesh model = loadCadModel(sequence->modelParts());
    DepthSensorModel sr300 = depthSensorModel(DepthSensorPreset::sr300);
    sr300.distortion = sequence->intrinsics().distortion;         // the sequence's lens, as its real frames have it
    const std::vector<double> edges_m = {0.25, 0.30, 0.35, 0.40}; // castel spans 0.25-0.40 m
    const SensorRealismComparison comparison = compareSimulationWithSequence(
        *sequence, model, tableUnderModel(model, modelAxisNearestImageUp(*sequence->initialCameraFromModel()), 0.5),
        sr300, edges_m);
    const int tracked = comparison.tracked_frames;
    std::printf("pcl_cad_simulation_realism: %s, %d frames (%d tracked), sr300 model against the real frames, inside "
                "the model's silhouette at the tracked poses\n",
                sequence->name().c_str(), sequence->size(), tracked);

    Verdict verdict;
    for (int split = 0; split < 2; ++split) {
      const SensorRealismStatistics& real = comparison.real[static_cast<std::size_t>(split)];
      const SensorRealismStatistics& sim = comparison.simulated[static_cast<std::size_t>(split)];
      std::printf("\n%s frames (%zu):\n", split == 0 ? "even (parameters chosen on these)" : "odd (held out)",
                  real.frames());
      std::printf("%-22s %9s %12s %12s %12s %12s %10s %10s\n", "group", "pixels", "real sigma", "sim sigma",
                  "real median", "sim median", "real inv", "sim inv");
      auto row = [&](const std::string& name, const SensorRealismStatistics::Group& r,
                     const SensorRealismStatistics::Group& s, bool judged) {
        std::printf("%-22s %9zu %9.3f mm %9.3f mm %9.3f mm %9.3f mm %9.1f%% %9.1f%%\n", name.c_str(), r.pixels,
                    r.robust_sigma_m * 1e3, s.robust_sigma_m * 1e3, r.median_m * 1e3, s.median_m * 1e3,
                    100.0 * r.invalid_ratio, 100.0 * s.invalid_ratio);
        if (judged && split == 1 && r.pixels >= 2000) {
          // Tolerances: the noise level within 25 % (its frame-to-frame spread on castel is about 10 %, and the
          // SR300's noise depends on the surface's infrared albedo, which the model does not know); the invalid
          // ratio within 5 points (the model's holes are geometric, the real sensor loses dark or specular spots
          // too).
          verdict.check(std::abs(s.robust_sigma_m - r.robust_sigma_m) <= 0.25 * r.robust_sigma_m);
          verdict.check(std::abs(s.invalid_ratio - r.invalid_ratio) <= 0.05);
        }
      };
      const auto real_depth = real.byDepth(), sim_depth = sim.byDepth();
      for (std::size_t b = 0; b < real_depth.size(); ++b) {
        char name[64];
        std::snprintf(name, sizeof(name), "depth %.2f-%.2f m", edges_m[b], edges_m[b + 1]);
        row(name, real_depth[b], sim_depth[b], true);
      }
      const auto real_ring = real.bySilhouetteDistance(), sim_ring = sim.bySilhouetteDistance();
      for (std::size_t d = 0; d < real_ring.size(); ++d) {
        char name[64];
        if (d + 1 < real_ring.size())
          std::snprintf(name, sizeof(name), "silhouette %zu px", d + 1);
        else
          std::snprintf(name, sizeof(name), "silhouette > %zu px", d);
        row(name, real_ring[d], sim_ring[d], d < 3);
      }
      row("all model pixels", real.overall(), sim.overall(), true);
    }
    // Plots of the held-out frames, real against simulated.
    const SensorRealismStatistics& real = comparison.real[1];
    const SensorRealismStatistics& sim = comparison.simulated[1];
    std::vector<double> distance_px, real_sigma_mm, sim_sigma_mm, real_invalid, sim_invalid, real_bias_mm, sim_bias_mm;
    const auto real_rings = real.bySilhouetteDistance(), sim_rings = sim.bySilhouetteDistance();
    for (std::size_t d = 0; d < real_rings.size(); ++d) {
      distance_px.push_back(static_cast<double>(d + 1));
      real_sigma_mm.push_back(real_rings[d].robust_sigma_m * 1e3);
      sim_sigma_mm.push_back(sim_rings[d].robust_sigma_m * 1e3);
      real_bias_mm.push_back(real_rings[d].median_m * 1e3);
      sim_bias_mm.push_back(sim_rings[d].median_m * 1e3);
      real_invalid.push_back(100.0 * real_rings[d].invalid_ratio);
      sim_invalid.push_back(100.0 * sim_rings[d].invalid_ratio);
    }
    const std::string last = "(" + std::to_string(real_rings.size()) + " = deeper)";
    plotCurves(out_dir + "/silhouette_spread.png", distance_px,
               {real_sigma_mm, sim_sigma_mm, real_bias_mm, sim_bias_mm},
               {"real: robust sigma", "sr300 model: robust sigma", "real: median", "sr300 model: median"},
               "distance to the model's silhouette (px) " + last, "raw - rendered model (mm)",
               sequence->name() + " held-out frames: residual spread and bias near the silhouette");
    plotCurves(out_dir + "/silhouette_invalid.png", distance_px, {real_invalid, sim_invalid}, {"real", "sr300 model"},
               "distance to the model's silhouette (px) " + last, "pixels without depth (%)",
               sequence->name() + " held-out frames: invalid pixels inside the model's silhouette");
    constexpr int histogram_bins = 100; // 1 mm bins over +-50 mm
    std::vector<double> residual_mm;
    for (int b = 0; b < histogram_bins; ++b)
      residual_mm.push_back(-50.0 + 100.0 * (b + 0.5) / histogram_bins);
    std::vector<double> real_histogram = real.residualHistogram(histogram_bins);
    std::vector<double> sim_histogram = sim.residualHistogram(histogram_bins);
    // Only the central +-15 mm: beyond it both are flat at zero.
    const std::vector<double> x_central(residual_mm.begin() + 35, residual_mm.begin() + 65);
    plotCurves(out_dir + "/residual_histogram.png", x_central,
               {std::vector<double>(real_histogram.begin() + 35, real_histogram.begin() + 65),
                std::vector<double>(sim_histogram.begin() + 35, sim_histogram.begin() + 65)},
               {"real", "sr300 model"}, "raw - rendered model (mm, 1 mm bins)", "fraction of pixels",
               sequence->name() + " held-out frames: residual distribution inside the model's silhouette");
    std::printf("\nplots: %s/{silhouette_spread,silhouette_invalid,residual_histogram}.png\n", out_dir.c_str());

    std::printf("\nverdict on the held-out frames: %d of %d checks within tolerance (sigma 25 %%, invalid ratio 5 "
                "points)\n",
                verdict.passed, verdict.checks);
    return verdict.passed == verdict.checks ? 0 : 1;
  } catch (const examples::UsageError& error) {
    return command_line.reportUsageError(error);
  } catch (const std::exception& error) {
    pcl::console::print_error("%s\n", error.what());
    return 2;
  }
}
