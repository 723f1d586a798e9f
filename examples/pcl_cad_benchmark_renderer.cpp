// Renderer benchmark (a program, not a test): time per 640x480 depth render for models of about 1k to 1M triangles,
// both backends side by side on the same poses: VTK's OpenGL pipeline (draw call and z-buffer read-back timed apart)
// and the software rasterizer; then one and three objects rendered together with object ids. Prints Markdown tables for
// docs/PERFORMANCE.md.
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

/** Object k of `num_objects` spheres side by side at 0.6 m (their centres 0.17 m apart), turning with the frame. */
std::vector<Eigen::Isometry3d>
scenePoses(int frame, int num_objects)
{
  std::vector<Eigen::Isometry3d> poses;
  for (int k = 0; k < num_objects; ++k) {
    Eigen::Isometry3d pose = framePose(frame + 7 * k);
    pose.translation().x() += 0.17 * (k - (num_objects - 1) / 2.0);
    poses.push_back(pose);
  }
  return poses;
}

/** Median and p90 total ms per render of a scene of `num_objects` copies of `mesh`: through the joint render with ids,
 * or (`single_call`, one object only) through the id-less single-object render(pose, depth). */
BackendRun
runScene(DepthRenderer& renderer, const TriangleMesh& mesh, int num_objects, bool single_call, int num_frames)
{
  BackendRun result;
  if (single_call)
    renderer.setModel(mesh);
  else
    renderer.setModels(std::vector<TriangleMesh>(static_cast<std::size_t>(num_objects), mesh));
  DepthFrame depth;
  ObjectIdImage ids;
  std::vector<std::vector<Eigen::Isometry3d>> poses;
  for (int frame = -1; frame < num_frames; ++frame)
    poses.push_back(scenePoses(frame, num_objects));
  const auto renderFrame = [&](int frame) {
    const std::vector<Eigen::Isometry3d>& frame_poses = poses[static_cast<std::size_t>(frame + 1)];
    if (single_call)
      renderer.render(frame_poses[0], depth);
    else
      renderer.render(frame_poses, depth, ids);
  };
  renderFrame(-1);
  result.total_ms.reserve(static_cast<std::size_t>(num_frames));
  const std::size_t allocations_before = allocation_count.load();
  for (int frame = 0; frame < num_frames; ++frame) {
    const auto start = std::chrono::steady_clock::now();
    renderFrame(frame);
    result.total_ms.push_back(millisecondsSince(start));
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
    std::printf("Time per 640x480 depth render of both backends for models of about 1k to 1M triangles, and of\n"
                "one and three objects rendered together with object ids.\n"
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

  // Several objects in one render (DepthRenderer::setModels): three spheres of radius 0.12 m side by side, against
  // the middle one alone, through the id-less single-object call and through the joint call with ids.
  const TriangleMesh scene_sphere = makeSphereMesh(0.12, 160, 320);
  std::printf(
      "\nJoint render with object ids: total ms per render (median / p90) of 1 and 3 spheres of %zu triangles "
      "each (radius 0.12 m, 0.17 m apart at 0.6 m); 1 id-less = render(pose, depth), the single-object path:\n\n",
      scene_sphere.numTriangles());
  std::printf("| backend | 1 id-less ms | 1 with ids ms | 3 with ids ms | 3 / 1 id-less | allocations / render | "
              "pixels 1 / 3 |\n");
  std::printf("|---|---:|---:|---:|---:|---:|---:|\n");
  for (DepthRenderer* renderer : {&vtk, &software}) {
    const BackendRun one = runScene(*renderer, scene_sphere, 1, true, num_frames);
    const BackendRun one_ids = runScene(*renderer, scene_sphere, 1, false, num_frames);
    const BackendRun three = runScene(*renderer, scene_sphere, 3, false, num_frames);
    std::printf("| %s | %.2f / %.2f | %.2f / %.2f | %.2f / %.2f | %.2f | %zu | %zu / %zu |\n",
                toString(renderer->backend()).c_str(), percentile(one.total_ms, 0.5), percentile(one.total_ms, 0.9),
                percentile(one_ids.total_ms, 0.5), percentile(one_ids.total_ms, 0.9), percentile(three.total_ms, 0.5),
                percentile(three.total_ms, 0.9), percentile(three.total_ms, 0.5) / percentile(one.total_ms, 0.5),
                three.allocations_per_render, one.valid_pixels, three.valid_pixels);
  }
  std::fflush(stdout);
  return 0;
}
