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
#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <string>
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
  std::vector<std::string> object_names; // a viewer of several objects (in the camera's frame); empty: one model

  void openWindow();
  void addModel(const TriangleMesh& model, const std::string& id, const std::uint8_t rgb[3], double opacity);
  void colourRawPoints(const DepthFrame& raw_depth, const DepthFrame& model_depth,
                       const Eigen::Isometry3d& shown_from_camera);
  void placeViewOnFirstFrame(const Eigen::Isometry3d& shown_from_camera);
  bool finishFrame(int frame);
};

void
TrackingViewer::Impl::openWindow()
{
  paused = options.start_paused;
  // Held for the rest of the process, not only for this window: a PCLVisualizer window leaves an X connection of its
  // own open after it is destroyed, and a private Xvfb stopped under it ends the process through Xlib's I/O error
  // handler ("X connection to :0 broken") at the next window's first event (a second viewer in one process did).
  static const OffscreenDisplay::Ptr kept_for_the_process = OffscreenDisplay::acquire();
  display = kept_for_the_process;
  // PCL 1.13's visualizer still calls shader setters VTK 9 deprecated: 70 warnings per run that say nothing about
  // the tracking. VTK's errors still print.
  vtkLogger::SetStderrVerbosity(vtkLogger::VERBOSITY_ERROR);
  viewer = std::make_unique<pcl::visualization::PCLVisualizer>("pcl_cad_track");
  pcl::visualization::PCLVisualizer& v = *viewer;
  v.setSize(options.width_px, options.height_px);
  v.setBackgroundColor(0.08, 0.08, 0.1);
  v.setShowFPS(false);
}

void
TrackingViewer::Impl::addModel(const TriangleMesh& model, const std::string& id, const std::uint8_t rgb[3],
                               double opacity)
{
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
  viewer->addPolygonMesh(mesh, id);
  viewer->setPointCloudRenderingProperties(pcl::visualization::PCL_VISUALIZER_COLOR, rgb[0] / 255.0, rgb[1] / 255.0,
                                           rgb[2] / 255.0, id);
  viewer->setPointCloudRenderingProperties(pcl::visualization::PCL_VISUALIZER_OPACITY, opacity, id);
}

TrackingViewer::TrackingViewer(const TriangleMesh& model, const CameraIntrinsics& intrinsics,
                               const TrackingViewerOptions& options)
    : impl_(std::make_unique<Impl>())
{
  intrinsics.validate("TrackingViewer");
  impl_->intrinsics = intrinsics;
  impl_->options = options;
  impl_->openWindow();
  const std::uint8_t grey[3] = {140, 140, 148};
  impl_->addModel(model, "model", grey, 0.5);
  finishSetUp();
}

TrackingViewer::TrackingViewer(const std::vector<TrackingViewerObject>& objects, const CameraIntrinsics& intrinsics,
                               const TrackingViewerOptions& options)
    : impl_(std::make_unique<Impl>())
{
  intrinsics.validate("TrackingViewer");
  if (objects.empty())
    throw std::invalid_argument("TrackingViewer: no objects to show");
  impl_->intrinsics = intrinsics;
  impl_->options = options;
  impl_->openWindow();
  for (std::size_t k = 0; k < objects.size(); ++k) {
    if (objects[k].model.empty())
      throw std::invalid_argument("TrackingViewer: object \"" + objects[k].name + "\" has an empty model");
    std::uint8_t rgb[3];
    objectOverlayColour(k, rgb);
    impl_->addModel(objects[k].model, "model_" + std::to_string(k), rgb, 0.45);
    impl_->object_names.push_back(objects[k].name);
  }
  finishSetUp();
}

void
TrackingViewer::finishSetUp()
{
  pcl::visualization::PCLVisualizer& v = *impl_->viewer;
  // The RGB field's handler explicitly: the template overload without one draws every point white.
  v.addPointCloud<pcl::PointXYZRGB>(
      impl_->raw_model, pcl::visualization::PointCloudColorHandlerRGBField<pcl::PointXYZRGB>(impl_->raw_model), "raw");
  v.setPointCloudRenderingProperties(pcl::visualization::PCL_VISUALIZER_POINT_SIZE, 2.0, "raw");
  v.addText("", 10, 10, 16, 1.0, 1.0, 1.0, "status");
  v.addText("space: pause / resume   n: next frame (paused)   q: quit", 10, impl_->options.height_px - 26, 13, 0.7,
            0.7, 0.7, "keys");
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

void
TrackingViewer::Impl::colourRawPoints(const DepthFrame& raw_depth, const DepthFrame& model_depth,
                                      const Eigen::Isometry3d& shown_from_camera)
{
  // Each raw point with its projective pair at the tracked pose: the model pixel it falls on.
  const CameraIntrinsics& k = intrinsics;
  raw_model->clear();
  const double max_distance_mm = options.max_distance_m * 1000.0;
  for (int row = 0; row < k.height; row += 2)
    for (int col = 0; col < k.width; col += 2) {
      const float z = raw_depth.at(col, row);
      if (!std::isfinite(z))
        continue;
      const Eigen::Vector3d p = shown_from_camera * k.backProject(col, row, z);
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
          residualColour(residual_mm, options.residual_range_mm, rgb);
          point.r = rgb[0];
          point.g = rgb[1];
          point.b = rgb[2];
        }
      }
      raw_model->push_back(point);
    }
  viewer->updatePointCloud<pcl::PointXYZRGB>(
      raw_model, pcl::visualization::PointCloudColorHandlerRGBField<pcl::PointXYZRGB>(raw_model), "raw");
}

void
TrackingViewer::Impl::placeViewOnFirstFrame(const Eigen::Isometry3d& shown_from_camera)
{
  if (!first_frame || raw_model->empty())
    return;
  // Start behind the sensor, looking at the middle of what it sees, image-up as up: the view a user expects, with
  // the sensor's axes in sight.
  const Eigen::Vector3d centre = shown_from_camera.translation();
  Eigen::Vector3d middle = Eigen::Vector3d::Zero();
  for (const pcl::PointXYZRGB& point : raw_model->points)
    middle += Eigen::Vector3d(point.x, point.y, point.z);
  middle /= static_cast<double>(raw_model->size());
  const Eigen::Vector3d up = shown_from_camera.linear() * -Eigen::Vector3d::UnitY();
  const Eigen::Vector3d eye = centre + (centre - middle) * 0.4 + up * (0.15 * (middle - centre).norm());
  viewer->setCameraPosition(eye.x(), eye.y(), eye.z(), middle.x(), middle.y(), middle.z(), up.x(), up.y(), up.z());
  viewer->setCameraFieldOfView(2.0 * std::atan(0.5 * intrinsics.height / intrinsics.fy));
  viewer->getRendererCollection()->GetFirstRenderer()->ResetCameraClippingRange();
  first_frame = false;
}

bool
TrackingViewer::Impl::finishFrame(int frame)
{
  pcl::visualization::PCLVisualizer& v = *viewer;
  v.spinOnce(1, true);
  if (!options.screenshot_dir.empty()) {
    char name[64];
    std::snprintf(name, sizeof(name), "/view_%05d.png", frame);
    v.saveScreenshot(options.screenshot_dir + name);
    ++screenshots;
  }
  while (paused && !step && !v.wasStopped())
    v.spinOnce(20);
  step = false;
  return !v.wasStopped();
}

namespace {

void
checkFrameSizes(const CameraIntrinsics& k, const DepthFrame& raw_depth, const DepthFrame& model_depth,
                const char* who)
{
  if (raw_depth.width != k.width || raw_depth.height != k.height || model_depth.width != k.width ||
      model_depth.height != k.height)
    throw std::invalid_argument(std::string(who) + ": frames must be " + std::to_string(k.width) + " x " +
                                std::to_string(k.height));
}

} // namespace

bool
TrackingViewer::show(int frame, const DepthFrame& raw_depth, const DepthFrame& model_depth,
                     const Eigen::Isometry3d& camera_from_model, TrackingState state, const std::string& note)
{
  Impl& s = *impl_;
  if (!s.object_names.empty())
    throw std::logic_error("TrackingViewer::show: this viewer shows several objects: use showObjects()");
  pcl::visualization::PCLVisualizer& v = *s.viewer;
  if (v.wasStopped())
    return false;
  checkFrameSizes(s.intrinsics, raw_depth, model_depth, "TrackingViewer::show");
  const Eigen::Isometry3d model_from_camera = camera_from_model.inverse();
  s.colourRawPoints(raw_depth, model_depth, model_from_camera);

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
  s.placeViewOnFirstFrame(model_from_camera);
  return s.finishFrame(frame);
}

bool
TrackingViewer::showObjects(int frame, const DepthFrame& raw_depth, const DepthFrame& model_depth,
                            const std::vector<Eigen::Isometry3d>& camera_from_objects,
                            const std::vector<bool>& has_pose, const std::vector<TrackingState>& states)
{
  Impl& s = *impl_;
  const std::size_t n = s.object_names.size();
  if (n == 0)
    throw std::logic_error("TrackingViewer::showObjects: this viewer shows one model: use show()");
  if (camera_from_objects.size() != n || has_pose.size() != n || states.size() != n)
    throw std::invalid_argument("TrackingViewer::showObjects: " + std::to_string(n) +
                                " objects, but poses, pose flags and states for " +
                                std::to_string(camera_from_objects.size()) + ", " + std::to_string(has_pose.size()) +
                                " and " + std::to_string(states.size()));
  pcl::visualization::PCLVisualizer& v = *s.viewer;
  if (v.wasStopped())
    return false;
  checkFrameSizes(s.intrinsics, raw_depth, model_depth, "TrackingViewer::showObjects");
  // In the camera's frame: the objects at their poses, the raw points where the sensor saw them.
  s.colourRawPoints(raw_depth, model_depth, Eigen::Isometry3d::Identity());
  std::string text = "frame " + std::to_string(frame);
  int lost = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const std::string id = "model_" + std::to_string(k);
    v.setPointCloudRenderingProperties(pcl::visualization::PCL_VISUALIZER_OPACITY, has_pose[k] ? 0.45 : 0.0, id);
    if (has_pose[k])
      v.updatePointCloudPose(id, Eigen::Affine3f(camera_from_objects[k].cast<float>().matrix()));
    text += "  " + s.object_names[k] + ": " + trackingStateName(states[k]);
    lost += states[k] == TrackingState::lost ? 1 : 0;
  }
  if (s.paused)
    text += "  [paused]";
  v.updateText(text.substr(0, 500), 10, 10, 16, 1.0, lost > 0 ? 0.6 : 1.0, lost > 0 ? 0.4 : 1.0, "status");
  if (s.first_frame) {
    v.removeCoordinateSystem("camera");
    v.addCoordinateSystem(0.03, "camera");
  }
  s.placeViewOnFirstFrame(Eigen::Isometry3d::Identity());
  return s.finishFrame(frame);
}

} // namespace cad_tracking
} // namespace pcl
