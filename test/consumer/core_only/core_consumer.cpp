// The core component on its own: a mesh built in code, depth frames rendered by the library's software rasterizer
// along a known camera path (the ground truth), and CadModelTracker following them from the first pose. Then the VTK
// renderer, which this program does not link: the core loads the vtk component on demand from beside itself, and its
// image must match the software one. Exits non-zero, saying why, when a pose is off, a frame is not tracked or the
// two renders differ.
#include <pcl/cad_tracking/model/mesh_primitives.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/tracker/cad_model_tracker.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <iostream>

namespace pct = pcl::cad_tracking;

namespace {

/** The camera 0.6 m in front of the model, turning about it by `step` x 0.5 deg and sliding 2 mm per step. */
Eigen::Isometry3d
cameraFromModel(int step)
{
  const double angle_rad = step * 0.5 * M_PI / 180.0;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = (Eigen::AngleAxisd(0.4 + angle_rad, Eigen::Vector3d::UnitY()) *
                   Eigen::AngleAxisd(-0.5, Eigen::Vector3d::UnitX()))
                      .toRotationMatrix();
  pose.translation() = Eigen::Vector3d(0.002 * step, -0.01, 0.6);
  return pose;
}

} // namespace

int
main()
{
  try {
    // An L-shaped block and a cylinder beside it: every direction of the pose is constrained.
    pct::TriangleMesh model = pct::makeExtrudedProfileMesh(
        {{-0.10, -0.06}, {0.10, -0.06}, {0.10, 0.0}, {0.0, 0.0}, {0.0, 0.06}, {-0.10, 0.06}}, 0.08);
    pct::TriangleMesh cylinder = pct::makeCylinderMesh(0.03, 0.12, 32);
    const int offset = static_cast<int>(model.vertices_model_m.size());
    for (const Eigen::Vector3f& vertex : cylinder.vertices_model_m)
      model.vertices_model_m.push_back(vertex + Eigen::Vector3f(0.06, 0.03, 0.0));
    for (const Eigen::Vector3i& triangle : cylinder.triangles)
      model.triangles.push_back(triangle + Eigen::Vector3i::Constant(offset));

    pct::CameraIntrinsics intrinsics;
    intrinsics.width = 320;
    intrinsics.height = 240;
    intrinsics.fx = intrinsics.fy = 285.0;
    intrinsics.cx = 159.5;
    intrinsics.cy = 119.5;

    pct::DepthRenderer camera(pct::DepthRendererBackend::SOFTWARE);
    camera.setModel(model);
    camera.setIntrinsics(intrinsics);

    pct::TrackerOptions options;
    options.renderer_backend = pct::DepthRendererBackend::SOFTWARE;
    pct::CadModelTracker tracker(model, intrinsics, options);
    tracker.reset(cameraFromModel(0));

    double worst_translation_mm = 0.0, worst_rotation_deg = 0.0;
    const int num_frames = 20;
    for (int step = 1; step <= num_frames; ++step) {
      const Eigen::Isometry3d truth = cameraFromModel(step);
      const pct::TrackingReport report = tracker.track(camera.render(truth));
      if (!report.tracked) {
        std::cerr << "core_consumer: frame " << step << " not tracked: " << report.failure_reason << "\n";
        return 1;
      }
      const Eigen::Isometry3d error = truth * report.camera_from_model.inverse();
      worst_translation_mm =
          std::max(worst_translation_mm, (truth.translation() - report.camera_from_model.translation()).norm() * 1e3);
      worst_rotation_deg =
          std::max(worst_rotation_deg, Eigen::AngleAxisd(error.linear()).angle() * 180.0 / M_PI);
    }
    std::printf("core_consumer: %d software-rendered frames tracked, worst error %.4f mm / %.4f deg (%s)\n",
                num_frames, worst_translation_mm, worst_rotation_deg, camera.graphicsInfo().c_str());
    if (worst_translation_mm > 0.5 || worst_rotation_deg > 0.05) {
      std::cerr << "core_consumer: the tracker is off by more than 0.5 mm / 0.05 deg\n";
      return 1;
    }

    // The VTK backend, loaded on demand (this program links pcl_cad_tracking::core only).
    pct::DepthRenderer vtk_camera(pct::DepthRendererBackend::VTK_OPENGL);
    vtk_camera.setModel(model);
    vtk_camera.setIntrinsics(intrinsics);
    const pct::DepthFrame software_depth = camera.render(cameraFromModel(0));
    const pct::DepthFrame vtk_depth = vtk_camera.render(cameraFromModel(0));
    std::size_t both = 0, only_one = 0;
    double max_difference_m = 0.0;
    for (std::size_t i = 0; i < software_depth.depth_m.size(); ++i) {
      const bool a = std::isfinite(software_depth.depth_m[i]), b = std::isfinite(vtk_depth.depth_m[i]);
      if (a && b) {
        ++both;
        max_difference_m = std::max(max_difference_m,
                                    static_cast<double>(std::abs(software_depth.depth_m[i] - vtk_depth.depth_m[i])));
      } else if (a != b) {
        ++only_one;
      }
    }
    std::printf("core_consumer: the VTK renderer, loaded on demand (%s): %zu pixels in both renders, largest depth "
                "difference %.2e m, %zu pixels in one only\n",
                vtk_camera.graphicsInfo().c_str(), both, max_difference_m, only_one);
    if (both == 0 || max_difference_m > 1e-4 || only_one > both / 100) {
      std::cerr << "core_consumer: the VTK render differs from the software render\n";
      return 1;
    }
  } catch (const std::exception& error) {
    std::cerr << "core_consumer: " << error.what() << "\n";
    return 1;
  }
  std::cout << "core_consumer: ok\n";
  return 0;
}
