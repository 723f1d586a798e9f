// Renderer benchmark (a program, not a test): time per 640x480 depth render for models of about 1k to 1M triangles,
// both backends side by side on the same poses: VTK's OpenGL pipeline (draw call and z-buffer read-back timed apart)
// and the software rasterizer. Prints Markdown tables for docs/PERFORMANCE.md.
#include "allocation_counter.h"
#include "benchmark_support.h"
#include "command_line.h"

#include <pcl/cad_tracking/model/mesh_primitives.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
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
using pcl::cad_tracking::benchmark::vgaIntrinsics;

namespace {

double
millisecondsSince(std::chrono::steady_clock::time_point start)
{
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

/** One backend on one model: the first render after setModel, then `num_frames` renders at new poses. */
struct BackendRun
{
  double upload_ms = 0.0; ///< setModel() plus the first render (VTK uploads the geometry then)
  std::vector<double> draw_ms, readback_ms, convert_ms, total_ms;
  std::size_t allocations_per_render = 0;
  std::size_t valid_pixels = 0; ///< of the last frame, to show both backends drew the same thing
};

/** A new pose every frame, as in tracking, so that nothing can be cached between renders. */
Eigen::Isometry3d
framePose(int frame)
{
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = Eigen::AngleAxisd(0.01 * frame, Eigen::Vector3d(0.2, 1.0, 0.1).normalized()).toRotationMatrix();
  pose.translation() = Eigen::Vector3d(0.001 * frame, 0.0, 0.6);
  return pose;
}

BackendRun
run(DepthRenderer& renderer, const TriangleMesh& mesh, int num_frames)
{
  BackendRun result;
  DepthFrame depth;
  auto start = std::chrono::steady_clock::now();
  renderer.setModel(mesh);
  renderer.render(framePose(-1), depth);
  result.upload_ms = millisecondsSince(start);
  for (std::vector<double>* times : {&result.draw_ms, &result.readback_ms, &result.convert_ms, &result.total_ms})
    times->reserve(static_cast<std::size_t>(num_frames)); // so that the count below is the renderer's alone
  const std::size_t allocations_before = allocation_count.load();
  for (int frame = 0; frame < num_frames; ++frame) {
    start = std::chrono::steady_clock::now();
    renderer.render(framePose(frame), depth);
    result.total_ms.push_back(millisecondsSince(start));
    result.draw_ms.push_back(renderer.lastTiming().draw_ms);
    result.readback_ms.push_back(renderer.lastTiming().readback_ms);
    result.convert_ms.push_back(renderer.lastTiming().convert_ms);
  }
  result.allocations_per_render = (allocation_count.load() - allocations_before) / static_cast<std::size_t>(num_frames);
  result.valid_pixels = depth.countValid();
  return result;
}

} // namespace

int
main(int argc, char** argv)
{
  examples::CommandLine command_line(argc, argv, "pcl_cad_benchmark_renderer");
  if (command_line.helpRequested()) {
    std::printf("Time per 640x480 depth render of both backends for models of about 1k to 1M triangles.\n"
                "Usage: %s [-frames N (frames per model and backend, default 60, at least 5)]\n"
                "Unknown options, stray arguments and values that are not numbers are refused (exit 2).\n",
                argv[0]);
    return 0;
  }
  int num_frames = 60;
  try {
    command_line.value("-frames", num_frames, examples::Quantity{"the number of frames", "60"}.atLeast(5));
    command_line.finish();
  } catch (const examples::UsageError& error) {
    return command_line.reportUsageError(error);
  }

  const CameraIntrinsics intrinsics = vgaIntrinsics();
  DepthRenderer vtk(DepthRendererBackend::VTK_OPENGL);
  DepthRenderer software(DepthRendererBackend::SOFTWARE);
  vtk.setIntrinsics(intrinsics);
  software.setIntrinsics(intrinsics);
  std::printf("Renderer benchmark: 640x480, %d frames per model and backend, sphere of radius 0.2 m at 0.6 m filling "
              "~40%% of the image, the same poses for both backends\n",
              num_frames);
  std::printf("machine: %s, %u hardware threads\n", cpuModel().c_str(), std::thread::hardware_concurrency());
  vtk.setModel(makeSphereMesh(0.2, 4, 8));
  const std::string software_info = software.graphicsInfo(); // "software rasterizer, N threads"
  const std::string software_threads = software_info.substr(software_info.find(", ") + 2);
  std::printf("vtk: %s\nsoftware: %s\n\n", vtk.graphicsInfo().c_str(), software_info.c_str());

  const int sizes[][2] = {{16, 32}, {50, 100}, {160, 320}, {500, 1000}};
  std::vector<TriangleMesh> meshes;
  std::vector<BackendRun> vtk_runs, software_runs;
  for (const auto& size : sizes) {
    meshes.push_back(makeSphereMesh(0.2, size[0], size[1]));
    vtk_runs.push_back(run(vtk, meshes.back(), num_frames));
    software_runs.push_back(run(software, meshes.back(), num_frames));
  }

  std::printf("Total ms per render (median / p90), and the ratio of the medians:\n\n");
  std::printf("| triangles | vtk total ms | software total ms | vtk / software | software threads | pixels vtk / "
              "software |\n");
  std::printf("|---:|---:|---:|---:|---:|---:|\n");
  for (std::size_t i = 0; i < meshes.size(); ++i) {
    const BackendRun& v = vtk_runs[i];
    const BackendRun& s = software_runs[i];
    std::printf("| %zu | %.2f / %.2f | %.2f / %.2f | %.1f | %s | %zu / %zu |\n", meshes[i].numTriangles(),
                percentile(v.total_ms, 0.5), percentile(v.total_ms, 0.9), percentile(s.total_ms, 0.5),
                percentile(s.total_ms, 0.9), percentile(v.total_ms, 0.5) / percentile(s.total_ms, 0.5),
                software_threads.c_str(), v.valid_pixels, s.valid_pixels);
  }

  std::printf(
      "\nStages, ms median / p90 (vtk: draw = Render(), read-back = GetZbufferData, to metres = window depth to "
      "z; software: draw = transform, cull and rasterize, to metres = 1/z to z); upload = setModel() and the "
      "first render; allocations = operator new calls per steady-state render:\n\n");
  std::printf("| triangles | backend | upload ms | draw ms | read-back ms | to metres ms | allocations / render |\n");
  std::printf("|---:|---|---:|---:|---:|---:|---:|\n");
  for (std::size_t i = 0; i < meshes.size(); ++i)
    for (const BackendRun* r : {&vtk_runs[i], &software_runs[i]})
      std::printf("| %zu | %s | %.1f | %.2f / %.2f | %.2f / %.2f | %.2f / %.2f | %zu |\n", meshes[i].numTriangles(),
                  r == &vtk_runs[i] ? "vtk" : "software", r->upload_ms, percentile(r->draw_ms, 0.5),
                  percentile(r->draw_ms, 0.9), percentile(r->readback_ms, 0.5), percentile(r->readback_ms, 0.9),
                  percentile(r->convert_ms, 0.5), percentile(r->convert_ms, 0.9), r->allocations_per_render);
  std::fflush(stdout);
  return 0;
}
