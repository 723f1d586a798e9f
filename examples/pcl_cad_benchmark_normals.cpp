// Normal estimation benchmark (a program, not a test): accuracy and time per 640x480 frame of the normal estimators of
// OrganizedNormalEstimation on rendered analytic surfaces, to choose the default (see normal_estimation.h).
//
// Error = angle between the estimated normal and the analytic one at the back-projected point, over the pixels at least
// 3 px (Chebyshev) from any invalid pixel or the image border. "evaluated" counts those pixels, "with normal" how many
// of them got a normal, "normals" all pixels of the frame that got one. The time covers normals only (the cloud is
// back-projected once before the timed loop).
//
// Options (-h lists them): -frames N (60), -rings R (sphere mesh R x 2R; 720 keeps facets within 0.18 deg of the
// sphere), -noise M (depth noise sigma of the noisy scenes, metres; 0.001), -smoothing S (integral-image window, px;
// 10).
//
// The measured table, with the command, is in docs/PERFORMANCE.md; numbers are not repeated here, where they would go
// stale.
#include "benchmark_support.h"
#include "command_line.h"

#include <pcl/cad_tracking/common/parallel.h>

#include <pcl/cad_tracking/depth/depth_filters.h>
#include <pcl/cad_tracking/depth/depth_pyramid.h>
#include <pcl/cad_tracking/depth/normal_estimation.h>
#include <pcl/cad_tracking/model/mesh_primitives.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <random>
#include <string>
#include <thread>
#include <vector>

using namespace pcl::cad_tracking;
using pcl::cad_tracking::benchmark::cpuModel;
using pcl::cad_tracking::benchmark::percentile;
using pcl::cad_tracking::benchmark::vgaIntrinsics;

namespace {

/** True when every pixel within `margin_px` (Chebyshev) of (u, v) is inside the image and has a depth. */
bool
farFromInvalid(const DepthFrame& depth, int u, int v, int margin_px)
{
  if (u < margin_px || v < margin_px || u + margin_px >= depth.width || v + margin_px >= depth.height)
    return false;
  for (int dv = -margin_px; dv <= margin_px; ++dv)
    for (int du = -margin_px; du <= margin_px; ++du)
      if (!std::isfinite(depth.at(u + du, v + dv)))
        return false;
  return true;
}

struct Scene
{
  std::string name;
  DepthFrame depth;
  std::function<Eigen::Vector3d(const Eigen::Vector3d&)> true_normal; // of a camera-frame point, towards the camera
};

struct Accuracy
{
  std::vector<double> errors_deg;
  std::size_t evaluated = 0;
  std::size_t with_normal = 0;
  std::size_t normals = 0;
};

Accuracy
measureAccuracy(const Scene& scene, const pcl::PointCloud<pcl::PointNormal>& cloud)
{
  Accuracy accuracy;
  for (int v = 0; v < scene.depth.height; ++v)
    for (int u = 0; u < scene.depth.width; ++u) {
      const pcl::PointNormal& point = cloud.at(u, v);
      const bool has_normal = std::isfinite(point.normal_x);
      accuracy.normals += has_normal ? 1 : 0;
      if (!farFromInvalid(scene.depth, u, v, 3))
        continue;
      ++accuracy.evaluated;
      if (!has_normal)
        continue;
      ++accuracy.with_normal;
      const Eigen::Vector3d estimated = point.getNormalVector3fMap().cast<double>();
      const Eigen::Vector3d expected = scene.true_normal(point.getVector3fMap().cast<double>());
      const double cosine = std::clamp(estimated.normalized().dot(expected), -1.0, 1.0);
      accuracy.errors_deg.push_back(std::acos(cosine) * 180.0 / M_PI);
    }
  return accuracy;
}

} // namespace

int
main(int argc, char** argv)
{
  examples::CommandLine command_line(argc, argv, "pcl_cad_benchmark_normals");
  if (command_line.helpRequested()) {
    std::printf("Accuracy and time per 640x480 frame of the normal estimators on rendered analytic surfaces.\n"
                "Usage: %s [-frames N (default 60, at least 5)] [-rings R (sphere mesh R x 2R, default 720, at\n"
                "          least 2)] [-noise M (depth noise sigma of the noisy scenes, metres, default 0.001)]\n"
                "          [-smoothing S (integral-image window, px, at least 3, default 10)]\n"
                "Unknown options, stray arguments and values that are not numbers are refused (exit 2).\n",
                argv[0]);
    return 0;
  }
  int num_frames = 60;
  int sphere_rings = 720;
  double noise_m = 0.001;
  float smoothing_px = NormalEstimationOptions().integral_image_smoothing_px;
  try {
    command_line.value("-frames", num_frames, examples::Quantity{"the number of frames", "60"}.atLeast(5));
    command_line.value("-rings", sphere_rings, examples::Quantity{"the number of rings", "720"}.atLeast(2));
    command_line.value("-noise", noise_m, examples::Quantity{"metres", "0.001"}.atLeast(0));
    command_line.value("-smoothing", smoothing_px, examples::Quantity{"pixels", "10"}.atLeast(3));
    command_line.finish();
  } catch (const examples::UsageError& error) {
    return command_line.reportUsageError(error);
  }

  const CameraIntrinsics intrinsics = vgaIntrinsics();

  DepthRenderer renderer;
  renderer.setIntrinsics(intrinsics);
  std::vector<Scene> scenes;

  // A plane tilted by 30 deg about a diagonal axis, so that depth changes along both image axes.
  Eigen::Isometry3d camera_from_plane = Eigen::Isometry3d::Identity();
  camera_from_plane.linear() =
      Eigen::AngleAxisd(30.0 * M_PI / 180.0, Eigen::Vector3d(1.0, 1.0, 0.0).normalized()).toRotationMatrix();
  camera_from_plane.translation() = Eigen::Vector3d(0.0, 0.0, 0.8);
  renderer.setModel(makePlaneMesh(0.3, 0.25));
  const Eigen::Vector3d plane_normal_camera = -camera_from_plane.linear().col(2); // the face towards the camera
  scenes.push_back({"plane 30 deg at 0.8 m", renderer.render(camera_from_plane),
                    [plane_normal_camera](const Eigen::Vector3d&) { return plane_normal_camera; }});

  const double radius_m = 0.15;
  const Eigen::Vector3d centre_camera(0.0, 0.0, 0.5);
  Eigen::Isometry3d camera_from_sphere = Eigen::Isometry3d::Identity();
  camera_from_sphere.translation() = centre_camera;
  renderer.setModel(makeSphereMesh(radius_m, sphere_rings, 2 * sphere_rings));
  const auto sphere_normal = [centre_camera](const Eigen::Vector3d& point_camera) {
    return Eigen::Vector3d((point_camera - centre_camera).normalized());
  };
  scenes.push_back({"sphere r 0.15 m at 0.5 m", renderer.render(camera_from_sphere), sphere_normal});
  Scene noisy{"sphere + " + std::to_string(static_cast<int>(std::lround(noise_m * 1000.0))) + " mm noise",
              scenes.back().depth, sphere_normal};
  std::mt19937 generator(7);
  std::normal_distribution<float> noise(0.0f, static_cast<float>(noise_m));
  for (float& depth_m : noisy.depth.depth_m)
    if (std::isfinite(depth_m))
      depth_m += noise(generator);
  scenes.push_back(noisy);
  // KinectFusion's answer to noisy normals: the bilateral filter before the pyramid, with its parameters.
  const RawDepthFilterOptions kinfu_filter;
  Scene filtered{noisy.name + ", bilateral", DepthFrame(), sphere_normal};
  std::vector<double> bilateral_ms;
  for (int frame = 0; frame < std::min(num_frames, 10); ++frame) {
    const auto start = std::chrono::steady_clock::now();
    bilateralFilterDepth(noisy.depth, filtered.depth, kinfu_filter.bilateral_sigma_space_px,
                         kinfu_filter.bilateral_sigma_depth_m, kinfu_filter.bilateral_radius_px);
    bilateral_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
  }
  scenes.push_back(filtered);

  std::printf("Normal estimation benchmark: 640x480, fx = fy = 525, %d frames per method and scene, sphere mesh %d "
              "rings x %d segments\n",
              num_frames, sphere_rings, 2 * sphere_rings);
  std::printf("machine: %s, %u hardware threads; the cross product and the pyramid use %d OpenMP thread(s), PCL's "
              "integral-image estimators and the bilateral filter one\n\n",
              cpuModel().c_str(), std::thread::hardware_concurrency(), parallelThreads());
  std::printf("| scene | method | median ms | p90 ms | max error deg | p99 error deg | evaluated px | with normal | "
              "normals in frame |\n");
  std::printf("|---|---|---:|---:|---:|---:|---:|---:|---:|\n");

  const NormalEstimationMethod methods[] = {NormalEstimationMethod::CROSS_PRODUCT,
                                            NormalEstimationMethod::INTEGRAL_IMAGE_COVARIANCE,
                                            NormalEstimationMethod::INTEGRAL_IMAGE_AVERAGE_3D_GRADIENT};
  pcl::PointCloud<pcl::PointNormal> cloud;
  for (const Scene& scene : scenes) {
    backProjectDepth(scene.depth, intrinsics, cloud);
    for (const NormalEstimationMethod method : methods) {
      OrganizedNormalEstimation estimation;
      NormalEstimationOptions options;
      options.method = method;
      options.integral_image_smoothing_px = smoothing_px;
      estimation.setOptions(options);
      estimation.compute(cloud); // warm-up: first-touch allocations are not steady state
      std::vector<double> times_ms;
      for (int frame = 0; frame < num_frames; ++frame) {
        const auto start = std::chrono::steady_clock::now();
        estimation.compute(cloud);
        times_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
      }
      const Accuracy accuracy = measureAccuracy(scene, cloud);
      const double max_error_deg = accuracy.errors_deg.empty()
                                       ? std::nan("")
                                       : *std::max_element(accuracy.errors_deg.begin(), accuracy.errors_deg.end());
      std::printf("| %s | %s | %.2f | %.2f | %.3f | %.3f | %zu | %zu | %zu |\n", scene.name.c_str(), toString(method),
                  percentile(times_ms, 0.5), percentile(times_ms, 0.9), max_error_deg,
                  percentile(accuracy.errors_deg, 0.99), accuracy.evaluated, accuracy.with_normal, accuracy.normals);
      std::fflush(stdout);
    }
  }

  // The whole preprocessing stage as the tracker runs it, for context: maps only (the fused path) and with the PCL
  // clouds as well (the modular path's input).
  DepthPyramid pyramid;
  std::vector<double> pyramid_ms, pyramid_with_clouds_ms;
  DepthPyramidOptions maps_only;
  maps_only.build_point_clouds = false;
  for (const bool clouds : {false, true}) {
    for (int frame = 0; frame <= num_frames; ++frame) {
      const auto start = std::chrono::steady_clock::now();
      pyramid.build(scenes[1].depth, intrinsics, clouds ? DepthPyramidOptions() : maps_only);
      if (frame > 0) // the first build of each kind sizes the buffers
        (clouds ? pyramid_with_clouds_ms : pyramid_ms)
            .push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
    }
  }
  std::printf(
      "\nbilateralFilterDepth (sigma %.1f px, %.0f mm, radius %d px) on the noisy sphere frame: median %.1f ms\n",
      kinfu_filter.bilateral_sigma_space_px, kinfu_filter.bilateral_sigma_depth_m * 1000.0,
      kinfu_filter.bilateral_radius_px, percentile(bilateral_ms, 0.5));
  std::printf("DepthPyramid::build, 3 levels, vertex/normal maps only: median %.2f ms, p90 %.2f ms per frame; with the "
              "PCL clouds too: median %.2f ms, p90 %.2f ms\n",
              percentile(pyramid_ms, 0.5), percentile(pyramid_ms, 0.9), percentile(pyramid_with_clouds_ms, 0.5),
              percentile(pyramid_with_clouds_ms, 0.9));
  return 0;
}
