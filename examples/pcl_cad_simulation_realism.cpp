// pcl_cad_simulation_realism: checks the sr300 sensor model against ViSP's real castel frames (Intel SR300). Tracks
// castel as pcl_cad_track does, simulates the same frames (the castel model, a table under it, the tracked poses,
// castel's intrinsics and lens), and compares real against simulated inside the model's silhouette: residuals to
// the rendered model by depth, the invalid-pixel ratio, and both as a function of the distance to the silhouette.
// The sensor's free parameters were chosen on the even frames; the verdict is on the odd ones.
#include <pcl/cad_tracking/evaluation/sensor_realism.h>
#include <pcl/cad_tracking/io/depth_sequence.h>
#include <pcl/cad_tracking/model/cad_model_io.h>
#include <pcl/cad_tracking/model/mesh_primitives.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/simulation/depth_sensor_model.h>
#include <pcl/cad_tracking/tracker/cad_model_tracker.h>

#include <pcl/console/parse.h>
#include <pcl/console/print.h>

#include <boost/filesystem.hpp>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

using namespace pcl::cad_tracking;

namespace {

/** A table 1 mm under the model's lowest point along `up`, the model's nearest axis to the image's up. */
TriangleMesh
tableUnder(const TriangleMesh& model, const Eigen::Isometry3d& camera_from_model)
{
  const Eigen::Vector3d image_up_model = -camera_from_model.linear().transpose().col(1);
  Eigen::Index axis = 0;
  image_up_model.cwiseAbs().maxCoeff(&axis);
  Eigen::Vector3d up = Eigen::Vector3d::Zero();
  up[axis] = image_up_model[axis] > 0.0 ? 1.0 : -1.0;
  double lowest = std::numeric_limits<double>::infinity();
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3f& v : model.vertices_model_m) {
    lowest = std::min(lowest, v.cast<double>().dot(up));
    centre += v.cast<double>() / static_cast<double>(model.vertices_model_m.size());
  }
  Eigen::Isometry3d model_from_table = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d x = up.unitOrthogonal();
  model_from_table.linear().col(0) = x;
  model_from_table.linear().col(1) = up.cross(x);
  model_from_table.linear().col(2) = up;
  model_from_table.translation() = centre + (lowest - 0.001 - centre.dot(up)) * up;
  TriangleMesh table;
  table.append(makePlaneMesh(0.5, 0.5, 2), model_from_table);
  return table;
}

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
    const CameraIntrinsics raw_intrinsics = sequence->intrinsics();
    CameraIntrinsics pinhole = raw_intrinsics;
    pinhole.distortion = BrownConradyDistortion();

    TrackerOptions options;
    options.renderer_backend = DepthRendererBackend::SOFTWARE;
    CadModelTracker tracker(model, raw_intrinsics, options);
    tracker.reset(*sequence->initialCameraFromModel());
    TriangleMesh scene = model;
    scene.append(tableUnder(model, *sequence->initialCameraFromModel()));
    DepthRenderer model_renderer(DepthRendererBackend::SOFTWARE), scene_renderer(DepthRendererBackend::SOFTWARE);
    model_renderer.setModel(model);
    model_renderer.setIntrinsics(pinhole);
    scene_renderer.setModel(scene);
    scene_renderer.setIntrinsics(pinhole);
    DepthSensorModel sr300 = depthSensorModel(DepthSensorPreset::sr300);
    sr300.distortion = raw_intrinsics.distortion; // castel's lens, as the real frames have it
    const DepthSensorSimulator simulator(sr300, pinhole);

    const std::vector<double> edges_m = {0.25, 0.30, 0.35, 0.40, 0.45, 0.50};
    // [0]: real, [1]: simulated; each split into frames the parameters were chosen on (even) and held out (odd).
    SensorRealismStatistics stats[2][2] = {{SensorRealismStatistics(edges_m), SensorRealismStatistics(edges_m)},
                                          {SensorRealismStatistics(edges_m), SensorRealismStatistics(edges_m)}};
    TrackingReport report;
    int tracked = 0;
    DepthFrame rendered_model, ideal_scene, simulated;
    for (int i = 0; i < sequence->size(); ++i) {
      const SequenceFrame frame = sequence->frame(i);
      tracker.track(frame.depth, report);
      tracked += report.tracked ? 1 : 0;
      model_renderer.render(tracker.pose(), rendered_model);
      scene_renderer.render(tracker.pose(), ideal_scene);
      simulator.simulate(ideal_scene, 1000 + static_cast<std::uint64_t>(i), simulated);
      stats[0][i % 2].accumulate(rendered_model, frame.depth);
      stats[1][i % 2].accumulate(rendered_model, simulated);
    }
    std::printf("pcl_cad_simulation_realism: %s, %d frames (%d tracked), sr300 model against the real frames, inside "
                "the model's silhouette at the tracked poses\n",
                sequence->name().c_str(), sequence->size(), tracked);

    Verdict verdict;
    for (int split = 0; split < 2; ++split) {
      const SensorRealismStatistics& real = stats[0][split];
      const SensorRealismStatistics& sim = stats[1][split];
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
