// Tracking benchmark (a program, not a test): per-frame stage times and accuracy on Castle-simu (real data) and on a
// 640x480 sequence rendered from a ~100k-triangle model, for the modular PCL-component path of the tracker and for
// stock PCL (pcl::IterativeClosestPointWithNormals with kd-tree correspondences, as a PCL user would configure it),
// with the ratios measured in the same run. Counts heap allocations per frame in steady state.
// GCC 12 reports -Warray-bounds inside Eigen's SSE loads when it inlines PCL's ICP templates here (a known false
// positive of GCC 12 with Eigen 3.4); it concerns no code of ours.
#pragma GCC diagnostic ignored "-Warray-bounds"

#include "allocation_counter.h"
#include "benchmark_support.h"
#include "command_line.h"

#include <pcl/cad_tracking/common/parallel.h>
#include <pcl/cad_tracking/depth/depth_pyramid.h>
#include <pcl/cad_tracking/evaluation/pose_errors.h>
#include <pcl/cad_tracking/io/depth_sequence.h>
#include <pcl/cad_tracking/model/cad_model_io.h>
#include <pcl/cad_tracking/model/mesh_primitives.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/tracker/cad_model_tracker.h>

#include <pcl/registration/correspondence_rejection_surface_normal.h>
#include <pcl/registration/icp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <string>
#include <thread>
#include <vector>

using namespace pcl::cad_tracking;
using pcl::cad_tracking::benchmark::allocation_count;
using pcl::cad_tracking::benchmark::cpuModel;
using pcl::cad_tracking::benchmark::percentile;

namespace {

using Clock = std::chrono::steady_clock;

/** A sequence in memory: frames, ground truth, intrinsics, model. */
struct BenchmarkSequence
{
  std::string name;
  CameraIntrinsics intrinsics;
  TriangleMesh model;
  std::vector<DepthFrame> frames;
  std::vector<Eigen::Isometry3d> ground_truth;
};

BenchmarkSequence
castleSimu(int max_frames)
{
  const std::unique_ptr<DepthSequence> sequence = openCastleSimuSequence();
  BenchmarkSequence result;
  result.name = "Castle-simu (real data, 20 triangles)";
  result.intrinsics = sequence->intrinsics();
  result.model = loadCadModel(sequence->modelParts());
  for (int i = 0; i < std::min(max_frames, sequence->size()); ++i) {
    SequenceFrame frame = sequence->frame(i);
    result.frames.push_back(std::move(frame.depth));
    result.ground_truth.push_back(*frame.ground_truth_camera_from_model);
  }
  return result;
}

/** A ball on a table next to a box, seen by a camera orbiting it at 0.7 m; `ball_rings` sets the model size
 * (2 * ball_rings * (2 * ball_rings - 1) triangles for the ball, 812 for the rest; 160 gives ~100k in all) and
 * `width_px` the resolution (4:3, intrinsics of a 525 px VGA camera scaled). */
BenchmarkSequence
syntheticSequence(int max_frames, DepthRenderer& renderer, int ball_rings = 160, int width_px = 640)
{
  BenchmarkSequence result;
  const double scale = width_px / 640.0;
  result.intrinsics.fx = result.intrinsics.fy = 525.0 * scale;
  result.intrinsics.cx = (319.5 + 0.5) * scale - 0.5;
  result.intrinsics.cy = (239.5 + 0.5) * scale - 0.5;
  result.intrinsics.width = width_px;
  result.intrinsics.height = width_px * 3 / 4;
  TriangleMesh ball = makeSphereMesh(0.08, ball_rings, 2 * ball_rings);
  result.model.append(makePlaneMesh(0.3, 0.3, 20));
  Eigen::Isometry3d ball_pose = Eigen::Isometry3d::Identity();
  ball_pose.translation() = Eigen::Vector3d(0.05, 0.0, 0.08);
  result.model.append(ball, ball_pose);
  result.model.append(makeBoxMesh(Eigen::Vector3d(-0.15, -0.1, 0.0), Eigen::Vector3d(-0.05, 0.05, 0.12)));
  renderer.setIntrinsics(result.intrinsics);
  renderer.setModel(result.model);
  for (int i = 0; i < max_frames; ++i) {
    const double azimuth = 0.01 * i;
    // Camera looking down at the table from 0.7 m, 40 degrees from vertical, circling it by 0.01 rad per frame.
    const Eigen::Vector3d eye(0.7 * std::sin(0.7) * std::cos(azimuth), 0.7 * std::sin(0.7) * std::sin(azimuth),
                              0.7 * std::cos(0.7));
    const Eigen::Vector3d forward = (-eye).normalized();
    const Eigen::Vector3d right = forward.cross(Eigen::Vector3d::UnitZ()).normalized();
    const Eigen::Vector3d down = forward.cross(right);
    Eigen::Matrix3d camera_from_model_rotation;
    camera_from_model_rotation.row(0) = right;
    camera_from_model_rotation.row(1) = down;
    camera_from_model_rotation.row(2) = forward;
    Eigen::Isometry3d camera_from_model = Eigen::Isometry3d::Identity();
    camera_from_model.linear() = camera_from_model_rotation;
    camera_from_model.translation() = -camera_from_model_rotation * eye;
    result.ground_truth.push_back(camera_from_model);
    result.frames.push_back(renderer.render(camera_from_model));
  }
  result.name = "synthetic (rendered, " + std::to_string(result.model.numTriangles()) + " triangles, " +
                std::to_string(result.intrinsics.width) + "x" + std::to_string(result.intrinsics.height) + ")";
  return result;
}

struct RunResult
{
  std::vector<double> render_ms, raw_ms, rendered_ms, update_ms, total_ms, translation_mm, rotation_deg;
  std::size_t steady_allocations_per_frame = 0;
  int failures = 0;

  /** One frame's stage times (ms) and its pose error against ground truth. */
  void addFrame(const StageTimes& times, const Eigen::Isometry3d& truth, const Eigen::Isometry3d& estimate)
  {
    render_ms.push_back(times.render_ms);
    raw_ms.push_back(times.raw_preprocessing_ms);
    rendered_ms.push_back(times.rendered_preprocessing_ms);
    update_ms.push_back(times.pose_update_ms);
    total_ms.push_back(times.total_ms);
    const PoseError error = computePoseError(truth, estimate);
    translation_mm.push_back(error.translation_m * 1e3);
    rotation_deg.push_back(error.rotation_deg);
  }

  /** Allocations per frame since `count_after_warm_up` was read, after the first two of `frames` frames. */
  void setSteadyAllocations(std::size_t count_after_warm_up, std::size_t frames)
  {
    if (frames > 2)
      steady_allocations_per_frame = (allocation_count.load() - count_after_warm_up) / (frames - 2);
  }
};

/** The tracker as the library ships it, with the given options (fused or modular path). */
RunResult
runTracker(const BenchmarkSequence& sequence, const TrackerOptions& options)
{
  CadModelTracker tracker(sequence.model, sequence.intrinsics, options);
  tracker.reset(sequence.ground_truth.front());
  RunResult result;
  // Room for every frame's numbers up front, so that the benchmark's own bookkeeping allocates nothing per frame.
  for (std::vector<double>* series : {&result.render_ms, &result.raw_ms, &result.rendered_ms, &result.update_ms,
                                      &result.total_ms, &result.translation_mm, &result.rotation_deg})
    series->reserve(sequence.frames.size());
  TrackingReport report;
  std::size_t allocations_after_warm_up = 0;
  for (std::size_t i = 0; i < sequence.frames.size(); ++i) {
    if (i == 2)
      allocations_after_warm_up = allocation_count.load();
    tracker.track(sequence.frames[i], report); // the report is reused, as a real-time caller would
    result.failures += report.tracked ? 0 : 1;
    result.addFrame(report.times, sequence.ground_truth[i], tracker.pose());
  }
  result.setSteadyAllocations(allocations_after_warm_up, sequence.frames.size());
  return result;
}

/** Stock PCL: full-resolution clouds with our normals, kd-tree ICP with point-to-plane, 50 mm gate. */
RunResult
runStockPcl(const BenchmarkSequence& sequence, int iterations)
{
  using Cloud = pcl::PointCloud<pcl::PointNormal>;
  DepthRenderer renderer;
  renderer.setIntrinsics(sequence.intrinsics);
  renderer.setModel(sequence.model);
  DepthPyramid raw_pyramid, rendered_pyramid;
  DepthPyramidOptions raw_options = DepthPyramidOptions::forRawDepth(),
                      rendered_options = DepthPyramidOptions::forRenderedDepth();
  raw_options.num_levels = rendered_options.num_levels = 1;
  Eigen::Isometry3d pose = sequence.ground_truth.front();
  RunResult result;
  DepthFrame rendered;
  std::size_t allocations_after_warm_up = 0;
  for (std::size_t i = 0; i < sequence.frames.size(); ++i) {
    if (i == 2)
      allocations_after_warm_up = allocation_count.load();
    const Clock::time_point start = Clock::now();
    renderer.render(pose, rendered);
    const Clock::time_point rendered_at = Clock::now();
    raw_pyramid.build(sequence.frames[i], sequence.intrinsics, raw_options);
    const Clock::time_point raw_at = Clock::now();
    rendered_pyramid.build(rendered, sequence.intrinsics, rendered_options);
    const Clock::time_point preprocessed_at = Clock::now();
    // A PCL user removes the invalid points before a kd-tree ICP.
    Cloud::Ptr source(new Cloud), target(new Cloud);
    for (const auto& point : raw_pyramid.level(0).points_camera)
      if (std::isfinite(point.z) && std::isfinite(point.normal_z))
        source->push_back(point);
    for (const auto& point : rendered_pyramid.level(0).points_camera)
      if (std::isfinite(point.z) && std::isfinite(point.normal_z))
        target->push_back(point);
    pcl::IterativeClosestPointWithNormals<pcl::PointNormal, pcl::PointNormal> icp;
    const IcpSettings paper;                             // the paper's gates, as the project's ICP has them by default
    icp.setMaxCorrespondenceDistance(paper.max_distance_m); // the 50 mm gate, inside the kd-tree correspondence search
    // The 20 degree gate: PCL's surface-normal rejector, whose threshold is a cosine; the ICP hands it the transformed
    // source and the target every iteration.
    auto normal_rejector = std::make_shared<pcl::registration::CorrespondenceRejectorSurfaceNormal>();
    normal_rejector->setThreshold(std::cos(paper.max_angle_deg * M_PI / 180.0));
    icp.addCorrespondenceRejector(normal_rejector);
    icp.setMaximumIterations(iterations);
    icp.setTransformationEpsilon(1e-12);
    icp.setInputSource(source);
    icp.setInputTarget(target);
    Cloud aligned;
    icp.align(aligned);
    const Clock::time_point end = Clock::now();
    if (icp.hasConverged()) {
      Eigen::Isometry3d previous_from_current;
      previous_from_current.matrix() = icp.getFinalTransformation().cast<double>();
      pose = previous_from_current.inverse() * pose;
    } else {
      ++result.failures;
    }
    auto ms = [](Clock::time_point a, Clock::time_point b) {
      return std::chrono::duration<double, std::milli>(b - a).count();
    };
    StageTimes times;
    times.render_ms = ms(start, rendered_at);
    times.raw_preprocessing_ms = ms(rendered_at, raw_at);
    times.rendered_preprocessing_ms = ms(raw_at, preprocessed_at);
    times.pose_update_ms = ms(preprocessed_at, end);
    times.total_ms = ms(start, end);
    result.addFrame(times, sequence.ground_truth[i], pose);
  }
  result.setSteadyAllocations(allocations_after_warm_up, sequence.frames.size());
  return result;
}

void
printRow(const std::string& label, const RunResult& r)
{
  std::printf("| %s | %.2f / %.2f | %.2f / %.2f | %.2f / %.2f | %.2f / %.2f | %.2f / %.2f | %.3f / %.3f | %.4f / "
              "%.4f | %d | %zu |\n",
              label.c_str(), percentile(r.render_ms, 0.5), percentile(r.render_ms, 0.9), percentile(r.raw_ms, 0.5),
              percentile(r.raw_ms, 0.9), percentile(r.rendered_ms, 0.5), percentile(r.rendered_ms, 0.9),
              percentile(r.update_ms, 0.5), percentile(r.update_ms, 0.9), percentile(r.total_ms, 0.5),
              percentile(r.total_ms, 0.9), percentile(r.translation_mm, 0.5), percentile(r.translation_mm, 0.9),
              percentile(r.rotation_deg, 0.5), percentile(r.rotation_deg, 0.9), r.failures,
              r.steady_allocations_per_frame);
}

} // namespace

int
main(int argc, char** argv)
{
  examples::CommandLine command_line(argc, argv, "pcl_cad_benchmark_tracking");
  if (command_line.helpRequested()) {
    std::printf("Per-frame stage times and accuracy of the tracker's paths and of stock PCL, and their scaling.\n"
                "Usage: %s [-frames N (frames per sequence, default 40, at least 3; Castle-simu has 40, the table\n"
                "          says how many ran)]\n"
                "          [-stock_frames N (frames stock PCL tracks, default 10, at least 1)]\n"
                "Unknown options, stray arguments and values that are not numbers are refused (exit 2).\n",
                argv[0]);
    return 0;
  }
  int max_frames = 40, stock_frames = 10;
  try {
    command_line.value("-frames", max_frames, examples::Quantity{"the number of frames", "40"}.atLeast(3));
    command_line.value("-stock_frames", stock_frames, examples::Quantity{"the number of frames", "10"}.atLeast(1));
    command_line.finish();
  } catch (const examples::UsageError& error) {
    return command_line.reportUsageError(error);
  }
  std::printf("Tracking benchmark, 640x480; machine: %s, %u hardware threads; the library's parallel loops (pyramids, "
              "normals, fused ICP) use %d OpenMP thread(s)%s; the modular ICP and stock PCL run on one\n",
              cpuModel().c_str(), std::thread::hardware_concurrency(), parallelThreads(),
              builtWithOpenMP() ? "" : " (built without OpenMP)");
  std::printf("Cells: median / p90 over the frames; accuracy against ground truth (translation ||tg - tc||, "
              "rotation angle); allocations: heap allocations per frame after two warm-up frames\n");
  DepthRenderer sequence_renderer;
  const std::vector<BenchmarkSequence> sequences = {castleSimu(max_frames),
                                                    syntheticSequence(max_frames, sequence_renderer)};
  for (const BenchmarkSequence& sequence : sequences) {
    std::printf("\n%s, %zu frames\n\n", sequence.name.c_str(), sequence.frames.size());
    std::printf("| path | render ms | raw preprocessing ms | rendered preprocessing ms | pose update ms | total ms | "
                "translation error mm | rotation error deg | failures | allocations / frame |\n");
    std::printf("|---|---|---|---|---|---|---|---|---:|---:|\n");
    TrackerOptions fused;
    fused.icp.tukey_weighting = false; // least squares, as stock PCL's point-to-plane ICP
    TrackerOptions fused_quick = fused;
    fused_quick.icp.iterations_per_level = {1, 1, 1};
    TrackerOptions modular = fused, modular_quick = fused_quick;
    modular.use_fused_path = modular_quick.use_fused_path = false;
    TrackerOptions tukey, tukey_quick; // the tracker's defaults
    tukey_quick.icp.iterations_per_level = {1, 1, 1};
    TrackerOptions tukey_modular = tukey, tukey_modular_quick = tukey_quick;
    tukey_modular.use_fused_path = tukey_modular_quick.use_fused_path = false;
    const auto runAndPrint = [&sequence](const std::string& label, const TrackerOptions& options) {
      const RunResult result = runTracker(sequence, options);
      printRow(label, result);
      return result;
    };
    const RunResult a = runAndPrint("(a) fused, least squares, {10,5,4}", fused);
    const RunResult a_quick = runAndPrint("(a) fused, least squares, {1,1,1}", fused_quick);
    const RunResult b = runAndPrint("(b) modular, least squares, {10,5,4}", modular);
    const RunResult b_quick = runAndPrint("(b) modular, least squares, {1,1,1}", modular_quick);
    const RunResult a_tukey = runAndPrint("(a) fused, Tukey, {10,5,4} (the tracker's default)", tukey);
    const RunResult a_tukey_quick = runAndPrint("(a) fused, Tukey, {1,1,1}", tukey_quick);
    const RunResult b_tukey = runAndPrint("(b) modular, Tukey, {10,5,4}", tukey_modular);
    const RunResult b_tukey_quick = runAndPrint("(b) modular, Tukey, {1,1,1}", tukey_modular_quick);
    TrackerOptions software = tukey, software_quick = tukey_quick;
    software.renderer_backend = software_quick.renderer_backend = DepthRendererBackend::SOFTWARE;
    const RunResult a_software = runAndPrint("(a) fused, Tukey, {10,5,4}, software renderer", software);
    const RunResult a_software_quick = runAndPrint("(a) fused, Tukey, {1,1,1}, software renderer", software_quick);
    BenchmarkSequence first = sequence;
    first.frames.resize(std::min<std::size_t>(first.frames.size(), static_cast<std::size_t>(stock_frames)));
    first.ground_truth.resize(first.frames.size());
    const RunResult stock = runStockPcl(first, 19);
    printRow("(c) stock PCL ICPWithNormals, 19 iterations (first " + std::to_string(first.frames.size()) + " frames)",
             stock);
    std::printf("\nratios of medians, same run | pose update | total per frame |\n|---|---:|---:|\n");
    const struct
    {
      const char* label;
      const RunResult& numerator;
      const RunResult& denominator;
    } ratios[] = {{"(b)/(a), least squares, {10,5,4}", b, a},
                  {"(b)/(a), least squares, {1,1,1}", b_quick, a_quick},
                  {"(b)/(a), Tukey, {10,5,4}", b_tukey, a_tukey},
                  {"(b)/(a), Tukey, {1,1,1}", b_tukey_quick, a_tukey_quick},
                  {"(c)/(a), least squares, 19 iterations vs {10,5,4}", stock, a}};
    for (const auto& row : ratios)
      std::printf("| %s | %.1f | %.1f |\n", row.label,
                  percentile(row.numerator.update_ms, 0.5) / percentile(row.denominator.update_ms, 0.5),
                  percentile(row.numerator.total_ms, 0.5) / percentile(row.denominator.total_ms, 0.5));
    std::fflush(stdout);
  }

  // Scaling: total time per frame of the default tracker against resolution and model size, and the stage that
  // dominates each row, with either renderer backend.
  for (const DepthRendererBackend backend : {DepthRendererBackend::VTK_OPENGL, DepthRendererBackend::SOFTWARE}) {
    std::printf("\nScaling, default tracker ({10,5,4}, Tukey), %s renderer, %d frames each: total ms median, and the "
                "dominant stage\n\n",
                toString(backend).c_str(), std::min(max_frames, 20));
    std::printf("| model triangles | 160x120 | 320x240 | 640x480 |\n|---:|---|---|---|\n");
    for (const int rings : {16, 50, 160, 500}) {
      std::string row;
      std::size_t triangles = 0;
      for (const int width : {160, 320, 640}) {
        const BenchmarkSequence sequence =
            syntheticSequence(std::min(max_frames, 20), sequence_renderer, rings, width);
        triangles = sequence.model.numTriangles();
        TrackerOptions options;
        options.renderer_backend = backend;
        const RunResult run = runTracker(sequence, options);
        const double stages[4] = {percentile(run.render_ms, 0.5), percentile(run.raw_ms, 0.5),
                                  percentile(run.rendered_ms, 0.5), percentile(run.update_ms, 0.5)};
        const char* names[4] = {"render", "raw preprocessing", "rendered preprocessing", "pose update"};
        const int dominant = static_cast<int>(std::max_element(stages, stages + 4) - stages);
        char cell[96];
        std::snprintf(cell, sizeof(cell), " %.1f (%s) |", percentile(run.total_ms, 0.5), names[dominant]);
        row += cell;
      }
      std::printf("| %zu |%s\n", triangles, row.c_str());
      std::fflush(stdout);
    }
  }
  return 0;
}
