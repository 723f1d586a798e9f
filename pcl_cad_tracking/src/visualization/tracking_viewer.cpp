#include <pcl/cad_tracking/visualization/tracking_viewer.h>

#include <pcl/cad_tracking/renderer/offscreen_display.h>
#include <pcl/cad_tracking/visualization/tracking_overlay.h>

#include <pcl/PolygonMesh.h>
#include <pcl/conversions.h>
#include <pcl/point_types.h>
#include <pcl/visualization/pcl_visualizer.h>

#include <vtkCommand.h>
#include <vtkLogger.h>
#include <vtkRenderWindow.h>
#include <vtkRenderWindowInteractor.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <vector>

namespace pcl {
namespace cad_tracking {

struct TrackingViewer::Impl
{
  CameraIntrinsics intrinsics;
  TrackingViewerOptions options;
  OffscreenDisplay::Ptr display; // a DISPLAY for the window when the process has none
  std::unique_ptr<pcl::visualization::PCLVisualizer> viewer;
  pcl::PointCloud<pcl::PointXYZRGB>::Ptr raw_model = pcl::make_shared<pcl::PointCloud<pcl::PointXYZRGB>>();
  std::vector<Eigen::Vector3d> trajectory_model_m; // camera centres in the model frame
  bool paused = false;
  bool step = false;
  bool first_frame = true;
  int screenshots = 0;
};

TrackingViewer::TrackingViewer(const TriangleMesh& model, const CameraIntrinsics& intrinsics,
                               const TrackingViewerOptions& options)
    : impl_(std::make_unique<Impl>())
{
  intrinsics.validate("TrackingViewer");
  impl_->intrinsics = intrinsics;
  impl_->options = options;
  impl_->paused = options.start_paused;
  impl_->display = OffscreenDisplay::acquire();
  // PCL 1.13's visualizer still calls shader setters VTK 9 deprecated: 70 warnings per run that say nothing about
  // the tracking. VTK's errors still print.
  vtkLogger::SetStderrVerbosity(vtkLogger::VERBOSITY_ERROR);
  impl_->viewer = std::make_unique<pcl::visualization::PCLVisualizer>("pcl_cad_track");
  pcl::visualization::PCLVisualizer& v = *impl_->viewer;
  v.setSize(options.width_px, options.height_px);
  v.setBackgroundColor(0.08, 0.08, 0.1);
  v.setShowFPS(false);

  pcl::PolygonMesh mesh;
  pcl::PointCloud<pcl::PointXYZ> vertices;
  for (const Eigen::Vector3f& p : model.vertices_model_m)
    vertices.push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  pcl::toPCLPointCloud2(vertices, mesh.cloud);
  for (const Eigen::Vector3i& t : model.triangles) {
    pcl::Vertices face;
    face.vertices = {static_cast<pcl::index_t>(t[0]), static_cast<pcl::index_t>(t[1]),
                     static_cast<pcl::index_t>(t[2])};
    mesh.polygons.push_back(face);
  }
  v.addPolygonMesh(mesh, "model");
  v.setPointCloudRenderingProperties(pcl::visualization::PCL_VISUALIZER_COLOR, 0.55, 0.55, 0.58, "model");
  v.setPointCloudRenderingProperties(pcl::visualization::PCL_VISUALIZER_OPACITY, 0.5, "model");
  // The RGB field's handler explicitly: the template overload without one draws every point white.
  v.addPointCloud<pcl::PointXYZRGB>(
      impl_->raw_model, pcl::visualization::PointCloudColorHandlerRGBField<pcl::PointXYZRGB>(impl_->raw_model), "raw");
  v.setPointCloudRenderingProperties(pcl::visualization::PCL_VISUALIZER_POINT_SIZE, 2.0, "raw");
  v.addText("", 10, 10, 16, 1.0, 1.0, 1.0, "status");
  v.addText("space: pause / resume   n: next frame (paused)   q: quit", 10, options.height_px - 26, 13, 0.7, 0.7, 0.7,
            "keys");
  Impl* impl = impl_.get();
  v.registerKeyboardCallback([impl](const pcl::visualization::KeyboardEvent& event) {
    if (!event.keyDown())
      return;
    if (event.getKeySym() == "space")
      impl->paused = !impl->paused;
    else if (event.getKeySym() == "n")
      impl->step = true;
  });
}

// PCLVisualizer::close() would ask the interactor to leave an event loop that never ran (show() spins it by hand), and
// PCL's X interactor then dereferences a display it never opened; destroying the window is all that is needed.
TrackingViewer::~TrackingViewer() = default;

int
TrackingViewer::screenshotsWritten() const
{
  return impl_->screenshots;
}

void
TrackingViewer::pressKey(const std::string& key_sym)
{
  vtkRenderWindowInteractor* interactor = impl_->viewer->getRenderWindow()->GetInteractor();
  if (interactor == nullptr)
    throw std::runtime_error("TrackingViewer::pressKey: the window has no interactor");
  // One-character keys carry their character too: PCL's interactor style reads the key code for letters ("q").
  const char code = key_sym.size() == 1 ? key_sym[0] : (key_sym == "space" ? ' ' : '\0');
  interactor->SetKeyEventInformation(0, 0, code, 1, key_sym.c_str());
  interactor->InvokeEvent(vtkCommand::KeyPressEvent, nullptr);
  interactor->InvokeEvent(vtkCommand::CharEvent, nullptr);
  interactor->InvokeEvent(vtkCommand::KeyReleaseEvent, nullptr);
}

bool
TrackingViewer::paused() const
{
  return impl_->paused;
}

bool
TrackingViewer::show(int frame, const DepthFrame& raw_depth, const DepthFrame& model_depth,
                     const Eigen::Isometry3d& camera_from_model, TrackingState state, const std::string& note)
{
  Impl& s = *impl_;
  pcl::visualization::PCLVisualizer& v = *s.viewer;
  if (v.wasStopped())
    return false;
  const CameraIntrinsics& k = s.intrinsics;
  if (raw_depth.width != k.width || raw_depth.height != k.height || model_depth.width != k.width ||
      model_depth.height != k.height)
    throw std::invalid_argument("TrackingViewer::show: frames must be " + std::to_string(k.width) + " x " +
                                std::to_string(k.height));
  const Eigen::Isometry3d model_from_camera = camera_from_model.inverse();

  // Each raw point with its projective pair at the tracked pose: the model pixel it falls on.
  s.raw_model->clear();
  const double max_distance_mm = s.options.max_distance_m * 1000.0;
  for (int row = 0; row < k.height; row += 2)
    for (int col = 0; col < k.width; col += 2) {
      const float z = raw_depth.at(col, row);
      if (!std::isfinite(z))
        continue;
      const Eigen::Vector3d p = model_from_camera * k.backProject(col, row, z);
      pcl::PointXYZRGB point;
      point.x = static_cast<float>(p.x());
      point.y = static_cast<float>(p.y());
      point.z = static_cast<float>(p.z());
      const float model_z = model_depth.at(col, row);
      if (!std::isfinite(model_z)) {
        point.r = point.g = point.b = 110; // the model does not cover it
      } else {
        const double residual_mm = (static_cast<double>(z) - model_z) * 1000.0;
        if (std::abs(residual_mm) > max_distance_mm) {
          point.r = 255; // rejected by the distance gate
          point.g = 140;
          point.b = 0;
        } else {
          std::uint8_t rgb[3];
          residualColour(residual_mm, s.options.residual_range_mm, rgb);
          point.r = rgb[0];
          point.g = rgb[1];
          point.b = rgb[2];
        }
      }
      s.raw_model->push_back(point);
    }
  v.updatePointCloud<pcl::PointXYZRGB>(
      s.raw_model, pcl::visualization::PointCloudColorHandlerRGBField<pcl::PointXYZRGB>(s.raw_model), "raw");

  const Eigen::Vector3d centre = model_from_camera.translation();
  if (!s.trajectory_model_m.empty()) {
    const Eigen::Vector3d& last = s.trajectory_model_m.back();
    v.addLine(pcl::PointXYZ(static_cast<float>(last.x()), static_cast<float>(last.y()), static_cast<float>(last.z())),
              pcl::PointXYZ(static_cast<float>(centre.x()), static_cast<float>(centre.y()),
                            static_cast<float>(centre.z())),
              1.0, 0.85, 0.1, "trajectory_" + std::to_string(s.trajectory_model_m.size()));
  }
  s.trajectory_model_m.push_back(centre);
  v.removeCoordinateSystem("camera");
  v.addCoordinateSystem(0.03, Eigen::Affine3f(model_from_camera.cast<float>().matrix()), "camera");

  char text[512];
  std::snprintf(text, sizeof(text), "frame %d  %s%s%s%s", frame, trackingStateName(state), note.empty() ? "" : ": ",
                note.substr(0, 120).c_str(), s.paused ? "  [paused]" : "");
  v.updateText(text, 10, 10, 16, state == TrackingState::tracking ? 0.6 : 1.0,
               state == TrackingState::lost ? 0.3 : 1.0, state == TrackingState::tracking ? 0.6 : 0.3, "status");

  if (s.first_frame && !s.raw_model->empty()) {
    // Start behind the sensor, looking at the middle of what it sees, image-up as up: the view a user expects,
    // with the sensor's axes in sight.
    Eigen::Vector3d middle = Eigen::Vector3d::Zero();
    for (const pcl::PointXYZRGB& point : s.raw_model->points)
      middle += Eigen::Vector3d(point.x, point.y, point.z);
    middle /= static_cast<double>(s.raw_model->size());
    const Eigen::Vector3d up = model_from_camera.linear() * -Eigen::Vector3d::UnitY();
    const Eigen::Vector3d eye = centre + (centre - middle) * 0.4 + up * (0.15 * (middle - centre).norm());
    v.setCameraPosition(eye.x(), eye.y(), eye.z(), middle.x(), middle.y(), middle.z(), up.x(), up.y(), up.z());
    v.setCameraFieldOfView(2.0 * std::atan(0.5 * k.height / k.fy));
    v.getRendererCollection()->GetFirstRenderer()->ResetCameraClippingRange();
    s.first_frame = false;
  }
  v.spinOnce(1, true);
  if (!s.options.screenshot_dir.empty()) {
    char name[64];
    std::snprintf(name, sizeof(name), "/view_%05d.png", frame);
    v.saveScreenshot(s.options.screenshot_dir + name);
    ++s.screenshots;
  }
  while (s.paused && !s.step && !v.wasStopped())
    v.spinOnce(20);
  s.step = false;
  return !v.wasStopped();
}

} // namespace cad_tracking
} // namespace pcl
