#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/renderer/offscreen_display.h>

#include "../common/elapsed_time.h"
#include "../common/text_parsing.h"
#include "software_depth_rasterizer.h"

#include <vtkActor.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkMatrix4x4.h>
#include <vtkNew.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkSmartPointer.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace pcl {
namespace cad_tracking {

using detail::millisecondsSince;

std::string
toString(DepthRendererBackend backend)
{
  return backend == DepthRendererBackend::SOFTWARE ? "software" : "vtk";
}

DepthRendererBackend
parseDepthRendererBackend(const std::string& name)
{
  if (name == "vtk")
    return DepthRendererBackend::VTK_OPENGL;
  if (name == "software")
    return DepthRendererBackend::SOFTWARE;
  throw std::invalid_argument("unknown renderer backend '" + name + "' (expected vtk or software)");
}

struct DepthRenderer::Impl
{
  DepthRendererBackend backend = DepthRendererBackend::VTK_OPENGL;
  /** SOFTWARE only; the VTK members below stay null then, so that no window or display is ever created. */
  std::unique_ptr<detail::SoftwareDepthRasterizer> software;

  OffscreenDisplay::Ptr display;
  /** The window's own X connection, checked by OffscreenDisplay (VTK would abort() on one it cannot open); declared
   * before the window so that it is closed after it. */
  OffscreenDisplay::Connection x_connection{nullptr, nullptr};
  vtkSmartPointer<vtkRenderWindow> window;
  vtkSmartPointer<vtkRenderer> renderer;
  vtkSmartPointer<vtkActor> actor;
  vtkSmartPointer<vtkPolyDataMapper> mapper;
  vtkSmartPointer<vtkMatrix4x4> projection;
  vtkSmartPointer<vtkMatrix4x4> view_from_model;

  CameraIntrinsics intrinsics;
  bool has_intrinsics = false;
  bool has_model = false;
  double min_near_m = 0.01;
  std::vector<Eigen::Vector3d> bbox_corners_model_m;
  std::vector<float> zbuffer;
  Timing timing;
  std::size_t render_count = 0;

  /** OpenGL clip matrix for our pinhole model. Eye coordinates are VTK's (x right, y up, looking down -z), i.e. the
   * camera frame with y and z negated. Window x = fx X / Z + cx + 0.5 and window y (upwards) = H - (fy Y / Z + cy +
   * 0.5): the +0.5 because OpenGL puts the centre of pixel column u at window x = u + 0.5, while ours sits at u. */
  void updateProjection(double near_m, double far_m)
  {
    const double w = intrinsics.width;
    const double h = intrinsics.height;
    projection->Zero();
    projection->SetElement(0, 0, 2.0 * intrinsics.fx / w);
    projection->SetElement(0, 2, 1.0 - 2.0 * (intrinsics.cx + 0.5) / w);
    projection->SetElement(1, 1, 2.0 * intrinsics.fy / h);
    projection->SetElement(1, 2, 2.0 * (intrinsics.cy + 0.5) / h - 1.0);
    projection->SetElement(2, 2, -(far_m + near_m) / (far_m - near_m));
    projection->SetElement(2, 3, -2.0 * far_m * near_m / (far_m - near_m));
    projection->SetElement(3, 2, -1.0);
    projection->Modified();
    renderer->GetActiveCamera()->Modified();
  }
};

DepthRenderer::DepthRenderer(double min_near_m)
    : DepthRenderer(DepthRendererBackend::VTK_OPENGL, min_near_m)
{}

DepthRenderer::DepthRenderer(DepthRendererBackend backend, double min_near_m)
    : impl_(new Impl)
{
  if (!(min_near_m > 0.0))
    throw std::invalid_argument("DepthRenderer: min_near_m must be positive");
  impl_->min_near_m = min_near_m;
  impl_->backend = backend;
  if (backend == DepthRendererBackend::SOFTWARE) {
#ifdef _OPENMP
    impl_->software.reset(new detail::SoftwareDepthRasterizer(omp_get_max_threads()));
#else
    impl_->software.reset(new detail::SoftwareDepthRasterizer(1));
#endif
    return;
  }
  impl_->display = OffscreenDisplay::acquire();
  impl_->x_connection = impl_->display->openConnection();

  impl_->window = vtkSmartPointer<vtkRenderWindow>::New();
  impl_->window->SetDisplayId(impl_->x_connection.get());
  impl_->window->SetOffScreenRendering(1);
  impl_->window->SetMultiSamples(0);
  impl_->window->SetAlphaBitPlanes(0);
  impl_->window->SetWindowName("pcl_cad_tracking depth renderer");

  impl_->renderer = vtkSmartPointer<vtkRenderer>::New();
  impl_->renderer->SetBackground(0.0, 0.0, 0.0);
  impl_->renderer->SetAutomaticLightCreation(false);
  impl_->renderer->SetUseFXAA(false);
  impl_->renderer->SetUseDepthPeeling(false);
  impl_->window->AddRenderer(impl_->renderer);

  impl_->mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
  impl_->mapper->ScalarVisibilityOff();
  // Static: the geometry never changes between renders, so skip VTK's pipeline update checks.
  impl_->mapper->StaticOn();

  impl_->actor = vtkSmartPointer<vtkActor>::New();
  impl_->actor->SetMapper(impl_->mapper);
  impl_->actor->GetProperty()->LightingOff();
  impl_->actor->GetProperty()->SetInterpolationToFlat();
  impl_->actor->GetProperty()->BackfaceCullingOff();
  impl_->actor->GetProperty()->FrontfaceCullingOff();
  impl_->view_from_model = vtkSmartPointer<vtkMatrix4x4>::New();
  impl_->actor->SetUserMatrix(impl_->view_from_model);
  impl_->renderer->AddActor(impl_->actor);

  // The camera sits at the VTK eye origin; the pose goes into the actor matrix and the intrinsics into an explicit
  // projection, so that no VTK heuristic (view angle, aspect, clipping-range reset) touches the camera model.
  vtkCamera* camera = impl_->renderer->GetActiveCamera();
  camera->SetPosition(0.0, 0.0, 0.0);
  camera->SetFocalPoint(0.0, 0.0, -1.0);
  camera->SetViewUp(0.0, 1.0, 0.0);
  impl_->projection = vtkSmartPointer<vtkMatrix4x4>::New();
  camera->SetExplicitProjectionTransformMatrix(impl_->projection);
  camera->UseExplicitProjectionTransformMatrixOn();
}

DepthRenderer::~DepthRenderer()
{
  // Release the GL context before the display (possibly our Xvfb) goes away.
  if (impl_->window)
    impl_->window->Finalize();
  impl_->actor = nullptr;
  impl_->mapper = nullptr;
  impl_->renderer = nullptr;
  impl_->window = nullptr;
}

void
DepthRenderer::setModel(const TriangleMesh& mesh)
{
  // Validated in full before either backend sees it, so that a rejected mesh leaves the previous model in place.
  if (mesh.empty())
    throw std::invalid_argument("DepthRenderer::setModel: the model has no triangles");
  const int num_vertices = static_cast<int>(mesh.vertices_model_m.size());
  for (int i = 0; i < num_vertices; ++i)
    if (!mesh.vertices_model_m[static_cast<std::size_t>(i)].allFinite())
      throw std::invalid_argument("DepthRenderer::setModel: vertex " + std::to_string(i) + " is not finite");
  for (const Eigen::Vector3i& triangle : mesh.triangles)
    if ((triangle.array() < 0).any() || (triangle.array() >= num_vertices).any())
      throw std::invalid_argument("DepthRenderer::setModel: triangle index out of range");

  if (impl_->software) {
    impl_->software->setModel(mesh);
    impl_->has_model = true;
    return;
  }

  vtkNew<vtkPoints> points;
  points->SetDataTypeToFloat();
  points->SetNumberOfPoints(num_vertices);
  for (int i = 0; i < num_vertices; ++i) {
    const Eigen::Vector3f& vertex = mesh.vertices_model_m[static_cast<std::size_t>(i)];
    points->SetPoint(i, vertex.x(), vertex.y(), vertex.z());
  }
  vtkNew<vtkCellArray> polys;
  polys->AllocateExact(static_cast<vtkIdType>(mesh.triangles.size()), 3 * mesh.triangles.size());
  for (const Eigen::Vector3i& triangle : mesh.triangles) {
    const vtkIdType ids[3] = {triangle[0], triangle[1], triangle[2]};
    polys->InsertNextCell(3, ids);
  }
  vtkNew<vtkPolyData> polydata;
  polydata->SetPoints(points);
  polydata->SetPolys(polys);
  impl_->mapper->SetInputData(polydata);
  impl_->mapper->Update();

  Eigen::Vector3f min_m, max_m;
  mesh.bounds(min_m, max_m);
  impl_->bbox_corners_model_m.clear();
  for (int corner = 0; corner < 8; ++corner)
    impl_->bbox_corners_model_m.emplace_back((corner & 1) ? max_m.x() : min_m.x(), (corner & 2) ? max_m.y() : min_m.y(),
                                             (corner & 4) ? max_m.z() : min_m.z());
  impl_->has_model = true;
}

void
DepthRenderer::setIntrinsics(const CameraIntrinsics& intrinsics)
{
  intrinsics.validate("DepthRenderer::setIntrinsics");
  const bool resized = !impl_->has_intrinsics || intrinsics.width != impl_->intrinsics.width ||
                       intrinsics.height != impl_->intrinsics.height;
  impl_->intrinsics = intrinsics;
  impl_->has_intrinsics = true;
  if (impl_->software) {
    impl_->software->setIntrinsics(intrinsics);
    return;
  }
  if (resized) {
    impl_->window->SetSize(intrinsics.width, intrinsics.height);
    impl_->zbuffer.assign(static_cast<std::size_t>(intrinsics.width) * static_cast<std::size_t>(intrinsics.height),
                          1.0f);
  }
}

const CameraIntrinsics&
DepthRenderer::getIntrinsics() const
{
  return impl_->intrinsics;
}

DepthRendererBackend
DepthRenderer::backend() const
{
  return impl_->backend;
}

std::string
DepthRenderer::graphicsInfo() const
{
  if (impl_->software) {
    const int threads = impl_->software->numThreads();
    return "software rasterizer, " + std::to_string(threads) + (threads == 1 ? " thread" : " threads");
  }
  // The context exists only after a first render; a 1x1 window keeps that cheap if none happened yet.
  if (!impl_->has_intrinsics)
    impl_->window->SetSize(1, 1);
  impl_->window->Render();
  const std::string report = impl_->window->ReportCapabilities();
  std::string info;
  std::size_t start = 0;
  while (start < report.size()) {
    std::size_t end = report.find('\n', start);
    if (end == std::string::npos)
      end = report.size();
    const std::string line = report.substr(start, end - start);
    if (line.find("OpenGL vendor string") != std::string::npos ||
        line.find("OpenGL renderer string") != std::string::npos ||
        line.find("OpenGL version string") != std::string::npos)
      info += (info.empty() ? "" : "; ") + detail::trimmed(line.substr(line.find(':') + 1));
    start = end + 1;
  }
  return info.empty() ? std::string("unknown") : info;
}

const DepthRenderer::Timing&
DepthRenderer::lastTiming() const
{
  return impl_->timing;
}

std::size_t
DepthRenderer::renderCount() const
{
  return impl_->render_count;
}

DepthFrame
DepthRenderer::render(const Eigen::Isometry3d& camera_from_model)
{
  DepthFrame depth;
  render(camera_from_model, depth);
  return depth;
}

void
DepthRenderer::render(const Eigen::Isometry3d& camera_from_model, DepthFrame& depth)
{
  if (!impl_->has_model)
    throw std::logic_error("DepthRenderer::render: setModel() was not called");
  if (!impl_->has_intrinsics)
    throw std::logic_error("DepthRenderer::render: setIntrinsics() was not called");
  if (!camera_from_model.matrix().allFinite())
    throw std::invalid_argument("DepthRenderer::render: camera_from_model is not finite");

  const int width = impl_->intrinsics.width;
  const int height = impl_->intrinsics.height;
  const std::size_t num_pixels = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  if (depth.width != width || depth.height != height || depth.depth_m.size() != num_pixels) {
    depth.width = width;
    depth.height = height;
    depth.depth_m.resize(num_pixels);
  }
  impl_->timing = Timing();
  ++impl_->render_count;

  if (impl_->software) {
    // The VTK backend's near plane is max(min_near_m, 0.999 z_min of the model's box): it only ever clips what lies
    // nearer than min_near_m, which is what the software backend clips directly (it needs no far plane).
    impl_->software->render(camera_from_model, impl_->min_near_m, depth.depth_m.data(), impl_->timing.draw_ms,
                            impl_->timing.convert_ms);
    return;
  }

  // Near and far planes tight around the model's bounding box at this pose: the depth buffer's resolution at distance
  // z is about z^2 / near * 2^-24 (far >> near), so a tight near plane is what keeps depth exact.
  double z_min_m = std::numeric_limits<double>::infinity();
  double z_max_m = -std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3d& corner : impl_->bbox_corners_model_m) {
    const double z = (camera_from_model * corner).z();
    z_min_m = std::min(z_min_m, z);
    z_max_m = std::max(z_max_m, z);
  }
  const double near_m = std::max(impl_->min_near_m, z_min_m * 0.999);
  const double far_m = z_max_m * 1.001 + 1e-6;
  if (!(far_m > near_m)) {
    std::fill(depth.depth_m.begin(), depth.depth_m.end(), std::numeric_limits<float>::quiet_NaN());
    return;
  }
  impl_->updateProjection(near_m, far_m);

  // VTK eye coordinates are the camera frame with y and z negated.
  const Eigen::Matrix4d view_from_model =
      Eigen::Vector4d(1.0, -1.0, -1.0, 1.0).asDiagonal() * camera_from_model.matrix();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c)
      impl_->view_from_model->SetElement(r, c, view_from_model(r, c));
  impl_->view_from_model->Modified();
  impl_->actor->Modified();

  auto start = std::chrono::steady_clock::now();
  impl_->window->Render();
  impl_->timing.draw_ms = millisecondsSince(start);

  start = std::chrono::steady_clock::now();
  impl_->window->GetZbufferData(0, 0, width - 1, height - 1, impl_->zbuffer.data());
  impl_->timing.readback_ms = millisecondsSince(start);

  // Window depth d in [0, 1] -> z_ndc = 2 d - 1 -> z = 2 f n / ((f + n) - z_ndc (f - n)). Row 0 of the z-buffer is
  // the bottom of the image.
  start = std::chrono::steady_clock::now();
  const double two_fn = 2.0 * far_m * near_m;
  const double f_plus_n = far_m + near_m;
  const double f_minus_n = far_m - near_m;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int v = 0; v < height; ++v) {
    const float* zbuffer_row = impl_->zbuffer.data() + static_cast<std::size_t>(height - 1 - v) * width;
    float* depth_row = depth.depth_m.data() + static_cast<std::size_t>(v) * width;
    for (int u = 0; u < width; ++u) {
      const float d = zbuffer_row[u];
      if (d >= 1.0f) {
        depth_row[u] = nan;
        continue;
      }
      const double z_ndc = 2.0 * static_cast<double>(d) - 1.0;
      depth_row[u] = static_cast<float>(two_fn / (f_plus_n - z_ndc * f_minus_n));
    }
  }
  impl_->timing.convert_ms = millisecondsSince(start);
}

} // namespace cad_tracking
} // namespace pcl
