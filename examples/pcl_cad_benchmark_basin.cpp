// pcl_cad_benchmark_basin: the convergence basin of one tracking step. The camera really is at a known pose; the
// tracker starts from that pose displaced at random by a given translation and rotation (the inter-frame motion it
// must absorb) and gets one raw frame. Success: the estimate ends within 2 mm and 0.5 degrees of the truth. Counted
// apart: frames the method flags (not tracked) and false successes (reported tracked while off), the worst outcome.
// Methods: the tracker with its defaults, with -least_squares, as it was before the robustness issue
// (disableRobustnessMeasures), and stock PCL as a PCL user would set it up (IterativeClosestPointWithNormals with
// kd-tree pairs, and with PCL's organized projection; both with PCL's distance and surface-normal rejectors at 50 mm
// and 20 degrees).
// GCC 12 reports -Warray-bounds inside Eigen's SSE loads when it inlines PCL's ICP templates (the false positive
// pcl_cad_benchmark_tracking.cpp also silences); our own code is checked with it everywhere else.
#pragma GCC diagnostic ignored "-Warray-bounds"
#include "before_robustness.h"
#include "command_line.h"

#include <pcl/cad_tracking/common/progress_bar.h>
#include <pcl/cad_tracking/depth/depth_pyramid.h>
#include <pcl/cad_tracking/evaluation/pose_errors.h>
#include <pcl/cad_tracking/io/visp_castle_simu.h>
#include <pcl/cad_tracking/model/cad_model_io.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/simulation/benchmark_sequences.h>
#include <pcl/cad_tracking/tracker/cad_model_tracker.h>
#include <pcl/cad_tracking/visualization/plots.h>

#include <pcl/console/print.h>
#include <pcl/registration/correspondence_estimation_organized_projection.h>
#include <pcl/registration/correspondence_rejection_distance.h>
#include <pcl/registration/correspondence_rejection_surface_normal.h>
#include <pcl/registration/icp.h>

#include <boost/filesystem.hpp>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

using namespace pcl::cad_tracking;
using Cloud = pcl::PointCloud<pcl::PointNormal>;

namespace {

/** Where the camera really is and what it saw there. */
struct BasinScene
{
  std::string name;
  TriangleMesh model;
  CameraIntrinsics intrinsics;
  Eigen::Isometry3d camera_from_model = Eigen::Isometry3d::Identity();
  DepthFrame raw;
};

BasinScene
castleSimuScene()
{
  const CastleSimuDataset dataset;
  BasinScene scene;
  scene.name = "castle-simu frame 0 (clean render)";
  scene.model = loadCadModel(dataset.modelParts());
  scene.intrinsics = dataset.depthIntrinsics();
  scene.camera_from_model = dataset.depthCameraFromModel(0);
  DepthRenderer renderer(DepthRendererBackend::SOFTWARE);
  renderer.setModel(scene.model);
  renderer.setIntrinsics(scene.intrinsics);
  scene.raw = renderer.render(scene.camera_from_model);
  return scene;
}

/** Frame 0 of a simulated benchmark sequence: its scene (with what the model lacks) through its sensor. */
BasinScene
simulatedScene(const std::string& sequence, DepthSensorPreset preset)
{
  const SimulatedSequenceSpec spec = makeBenchmarkSequence(sequence, preset);
  BasinScene scene;
  scene.name = spec.name + " frame 0";
  scene.model = spec.scene.model;
  scene.intrinsics = spec.intrinsics;
  scene.camera_from_model = spec.trajectory.cameraFromWorld(spec.trajectory.keyframes().front().time_s);
  DepthRenderer renderer(DepthRendererBackend::SOFTWARE);
  renderer.setModel(spec.scene.staticGeometry());
  renderer.setIntrinsics(spec.intrinsics);
  scene.raw = DepthSensorSimulator(spec.sensor, spec.intrinsics).simulate(renderer.render(scene.camera_from_model), 1);
  return scene;
}

enum class Outcome { success, flagged, false_success, off };

struct Method
{
  std::string name;
  int kind = 0; // 0: the tracker; 1: stock kd-tree ICP; 2: stock organized projection
  bool least_squares = false;
  bool before_robustness = false;
};

/** Level `level` of a pyramid as a PCL cloud; organized (NaN kept) or the valid points only. */
Cloud::Ptr
levelCloud(const DepthFrame& depth, const CameraIntrinsics& k, bool rendered, int level, bool organized)
{
  DepthPyramidOptions options = rendered ? DepthPyramidOptions::forRenderedDepth() : DepthPyramidOptions::forRawDepth();
  options.build_point_clouds = true;
  DepthPyramid pyramid;
  pyramid.build(depth, k, options);
  Cloud::Ptr cloud(new Cloud);
  const Cloud& points = pyramid.level(level).points_camera;
  if (organized) {
    *cloud = points;
    return cloud;
  }
  for (const auto& point : points)
    if (std::isfinite(point.z) && std::isfinite(point.normal_z))
      cloud->push_back(point);
  return cloud;
}

} // namespace

int
main(int argc, char** argv)
{
  examples::CommandLine command_line(argc, argv, "pcl_cad_benchmark_basin");
  if (command_line.helpRequested()) {
    pcl::console::print_info("Convergence basin of one tracking step, ours against stock PCL.\n"
                             "Usage: %s [-trials N (default 100, at least 1)] [-stock_level L (default 2, 0 to 2)]\n"
                             "          [-out DIR] [-defaults_only: only the tracker's defaults, a quick check of a\n"
                             "          change; not with -stock_level]\n"
                             "Unknown options, stray arguments and values that are not numbers are refused (exit 2).\n",
                             argv[0]);
    return 0;
  }
  // Stock PCL says "Not enough correspondences found" on stderr for every failed run; the table counts them.
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
  try {
    int trials = 100, stock_level = 2;
    std::string out_dir = "out/benchmark_basin";
    command_line.value("-trials", trials, examples::Quantity{"the number of trials", "100"}.atLeast(1));
    command_line.value("-stock_level", stock_level, examples::Quantity{"a pyramid level", "2"}.atLeast(0).atMost(2));
    command_line.text("-out", out_dir, "an output folder");
    const bool defaults_only = command_line.flag("-defaults_only");
    command_line.finish();
    if (defaults_only && command_line.given("-stock_level"))
      command_line.fail("-stock_level applies to the stock PCL rows, which -defaults_only leaves out");
    boost::filesystem::create_directories(out_dir);

    const std::vector<BasinScene> scenes = {castleSimuScene(), simulatedScene("seq1.1", DepthSensorPreset::kinect_v1),
                                            simulatedScene("bunny", DepthSensorPreset::realsense_d435)};
    const std::vector<std::pair<double, double>> magnitudes = {{5, 2}, {10, 2}, {20, 5}, {30, 5}, {50, 10}};
    std::vector<Method> methods = {{"ours, defaults", 0, false, false},
                                   {"ours, -least_squares", 0, true, false},
                                   {"ours before the robustness issue", 0, false, true},
                                   {"stock PCL ICPWithNormals + rejectors", 1, false, false},
                                   {"stock PCL organized projection + rejectors", 2, false, false}};
    if (defaults_only)
      methods.resize(1);

    std::printf("pcl_cad_benchmark_basin: %d random displacements per magnitude (translation in a uniform random "
                "direction, rotation about a uniform random axis through the camera); success = within 2 mm and 0.5 "
                "deg; stock PCL on pyramid level %d\n\n",
                trials, stock_level);
    std::printf("| scene | method | 5 mm / 2 deg | 10 mm / 2 deg | 20 mm / 5 deg | 30 mm / 5 deg | 50 mm / 10 deg | "
                "false successes |\n|---|---|---:|---:|---:|---:|---:|---:|\n");
    for (const BasinScene& scene : scenes) {
      std::vector<std::vector<double>> success_percent(methods.size());
      for (std::size_t m = 0; m < methods.size(); ++m) {
        const Method& method = methods[m];
        TrackerOptions options;
        options.renderer_backend = DepthRendererBackend::SOFTWARE;
        options.icp.tukey_weighting = !method.least_squares;
        if (method.before_robustness)
          benchmark::disableRobustnessMeasures(options);
        CadModelTracker tracker(scene.model, scene.intrinsics, options);
        DepthRenderer renderer(DepthRendererBackend::SOFTWARE);
        renderer.setModel(scene.model);
        renderer.setIntrinsics(scene.intrinsics);
        const Cloud::Ptr stock_source =
            method.kind == 0 ? Cloud::Ptr() : levelCloud(scene.raw, scene.intrinsics, false, stock_level, false);
        const CameraIntrinsics stock_k = scene.intrinsics.scaledToLevel(stock_level);
        std::printf("| %s | %s |", scene.name.c_str(), method.name.c_str());
        int false_successes = 0;
        ProgressBar progress(scene.name + ": " + method.name, static_cast<int>(magnitudes.size()) * trials);
        std::mt19937_64 random(7); // the same displacements for every method
        std::normal_distribution<double> gaussian(0.0, 1.0);
        for (std::size_t g = 0; g < magnitudes.size(); ++g) {
          int successes = 0;
          for (int t = 0; t < trials; ++t) {
            Eigen::Vector3d direction(gaussian(random), gaussian(random), gaussian(random));
            Eigen::Vector3d axis(gaussian(random), gaussian(random), gaussian(random));
            Eigen::Isometry3d delta = Eigen::Isometry3d::Identity();
            delta.linear() =
                Eigen::AngleAxisd(magnitudes[g].second * M_PI / 180.0, axis.normalized()).toRotationMatrix();
            delta.translation() = magnitudes[g].first * 1e-3 * direction.normalized();
            const Eigen::Isometry3d start = delta * scene.camera_from_model;
            Eigen::Isometry3d estimate = start;
            bool reported_tracked = false;
            if (method.kind == 0) {
              tracker.reset(start);
              reported_tracked = tracker.track(scene.raw).tracked;
              estimate = tracker.pose();
            } else {
              const DepthFrame rendered = renderer.render(start);
              const Cloud::Ptr target = levelCloud(rendered, scene.intrinsics, true, stock_level, method.kind == 2);
              pcl::IterativeClosestPointWithNormals<pcl::PointNormal, pcl::PointNormal> icp;
              if (method.kind == 2) {
                auto estimation = std::make_shared<pcl::registration::CorrespondenceEstimationOrganizedProjection<
                    pcl::PointNormal, pcl::PointNormal>>();
                estimation->setFocalLengths(static_cast<float>(stock_k.fx), static_cast<float>(stock_k.fy));
                estimation->setCameraCenters(static_cast<float>(stock_k.cx), static_cast<float>(stock_k.cy));
                icp.setCorrespondenceEstimation(estimation);
              }
              const IcpSettings paper; // the paper's gates, as the project's ICP has them by default
              icp.setMaxCorrespondenceDistance(paper.max_distance_m);
              // The rejector compares its threshold with Correspondence::distance, which PCL's kd-tree estimation
              // fills with squared distances and its organized projection with plain ones (a trap of PCL 1.13,
              // STYLE.md): 50 mm in each one's own unit.
              auto distance_rejector = std::make_shared<pcl::registration::CorrespondenceRejectorDistance>();
              distance_rejector->setMaximumDistance(method.kind == 2 ? paper.max_distance_m
                                                                   : paper.max_distance_m * paper.max_distance_m);
              icp.addCorrespondenceRejector(distance_rejector);
              auto normal_rejector = std::make_shared<pcl::registration::CorrespondenceRejectorSurfaceNormal>();
              normal_rejector->setThreshold(std::cos(paper.max_angle_deg * M_PI / 180.0));
              icp.addCorrespondenceRejector(normal_rejector);
              icp.setMaximumIterations(50);
              icp.setTransformationEpsilon(1e-12);
              icp.setInputSource(stock_source);
              icp.setInputTarget(target);
              Cloud aligned;
              icp.align(aligned);
              reported_tracked = icp.hasConverged();
              if (reported_tracked) {
                Eigen::Isometry3d start_from_true;
                start_from_true.matrix() = icp.getFinalTransformation().cast<double>();
                estimate = start_from_true.inverse() * start;
              }
            }
            const PoseError error = computePoseError(scene.camera_from_model, estimate);
            const bool close = error.translation_m < 0.002 && error.rotation_deg < 0.5;
            successes += close ? 1 : 0;
            // Off by more than 5 mm or 1 degree yet reported tracked: the wrong pose a tracker must never report.
            if (reported_tracked && (error.translation_m > 0.005 || error.rotation_deg > 1.0))
              ++false_successes;
            progress.update(static_cast<int>(g) * trials + t + 1);
          }
          success_percent[m].push_back(100.0 * successes / trials);
          std::printf(" %.0f %% |", 100.0 * successes / trials);
          std::fflush(stdout);
        }
        progress.finish();
        std::printf(" %d of %d |\n", false_successes, static_cast<int>(magnitudes.size()) * trials);
      }
      std::vector<double> x_mm;
      for (const auto& magnitude : magnitudes)
        x_mm.push_back(magnitude.first);
      std::vector<std::string> names;
      for (const Method& method : methods)
        names.push_back(method.name);
      std::string file = scene.name.substr(0, scene.name.find(' '));
      plotCurves(out_dir + "/basin_" + file + ".png", x_mm, success_percent, names,
                 "displacement (mm; with 2, 2, 5, 5, 10 deg)", "success within 2 mm / 0.5 deg (%)",
                 "convergence basin of one tracking step: " + scene.name);
    }
    std::printf("\nplots: %s/basin_<scene>.png\n", out_dir.c_str());
    return 0;
  } catch (const examples::UsageError& error) {
    return command_line.reportUsageError(error);
  } catch (const std::exception& error) {
    // Not print_error: the verbosity set above silences it, and the program would exit 2 without a word.
    std::fprintf(stderr, "pcl_cad_benchmark_basin: %s\n", error.what());
    return 2;
  }
}
