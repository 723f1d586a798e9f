// pcl_cad_simulation_realism: checks the sr300 sensor model against ViSP's real castel frames (Intel SR300). Tracks
// castel as pcl_cad_track does, simulates the same frames (the castel model, a table under it, the tracked poses,
// castel's intrinsics and lens), and compares real against simulated inside the model's silhouette: residuals to
// the rendered model by depth, the invalid-pixel ratio, and both as a function of the distance to the silhouette.
// The sensor's free parameters were chosen on the even frames; the verdict is on the odd ones.
#include <pcl/cad_tracking/evaluation/sensor_realism.h>
#include <pcl/cad_tracking/io/depth_sequence.h>
#include <pcl/cad_tracking/model/cad_model_io.h>
#include <pcl/cad_tracking/simulation/depth_sensor_model.h>

#include <pcl/console/parse.h>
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
  if (pcl::console::find_switch(argc, argv, "-h")) {
    pcl::console::print_info("Compares the sr300 sensor simulation with ViSP's real castel frames.\n"
                             "Usage: %s [-sequence castel] [-out DIR (default out/realism_castel)]\n",
                             argv[0]);
    return 0;
  }
  try {
    std::string spec = "castel", out_dir = "out/realism_castel";
    pcl::console::parse_argument(argc, argv, "-sequence", spec);
    pcl::console::parse_argument(argc, argv, "-out", out_dir);
    boost::filesystem::create_directories(out_dir);
    const std::unique_ptr<DepthSequence> sequence = openDepthSequence(spec);
    const TriangleMesh model = loadCadModel(sequence->modelParts());
    DepthSensorModel sr300 = depthSensorModel(DepthSensorPreset::sr300);
    sr300.distortion = sequence->intrinsics().distortion; // the sequence's lens, as its real frames have it
    const std::vector<double> edges_m = {0.25, 0.30, 0.35, 0.40, 0.45, 0.50};
    const SensorRealismComparison comparison = compareSimulationWithSequence(
        *sequence, model, tableUnderModel(model, *sequence->initialCameraFromModel()), sr300, edges_m);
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
    std::printf("\nverdict on the held-out frames: %d of %d checks within tolerance (sigma 25 %%, invalid ratio 5 "
                "points)\n",
                verdict.passed, verdict.checks);
    return verdict.passed == verdict.checks ? 0 : 1;
  } catch (const std::exception& error) {
    pcl::console::print_error("%s\n", error.what());
    return 2;
  }
}
