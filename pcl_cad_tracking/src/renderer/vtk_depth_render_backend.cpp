// The VTK OpenGL backend of DepthRenderer (DepthRendererBackend::VTK_OPENGL), in the vtk component: registered with
// the core's DepthRenderer when this library is loaded.

#include <pcl/cad_tracking/renderer/offscreen_display.h>

#include "../common/elapsed_time.h"
#include "../common/text_parsing.h"
#include "depth_render_backend.h"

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
#include <vtkUnsignedCharArray.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace pcl {
namespace cad_tracking {
namespace detail {

namespace {

class VtkDepthRenderBackend : public DepthRenderBackend
{
public:
  VtkDepthRenderBackend();
  ~VtkDepthRenderBackend() override;
  void setModels(const TriangleMesh* meshes, std::size_t num_meshes) override;
  void setIntrinsics(const CameraIntrinsics& intrinsics, bool resized) override;
  void render(const Eigen::Isometry3d* camera_from_objects, double min_near_m, float* depth_m,
              std::uint16_t* object_ids, DepthRenderer::Timing& timing) override;
  std::string graphicsInfo() override;

private:
  /** OpenGL clip matrix for our pinhole model. Eye coordinates are VTK's (x right, y up, looking down -z), i.e. the
   * camera frame with y and z negated. Window x = fx X / Z + cx + 0.5 and window y (upwards) = H - (fy Y / Z + cy +
   * 0.5): the +0.5 because OpenGL puts the centre of pixel column u at window x = u + 0.5, while ours sits at u. */
  void updateProjection(double near_m, double far_m);

  /** Object ids from the read-back colours (RGB rows, bottom row first): kNone where the z-buffer holds no surface
   * (the background is cleared to black and to depth 1, so either marks an empty pixel), and where a colour decodes to
   * no object, which would be a blend that the pipeline's settings exclude. */
  void decodeIds(const float* zbuffer, const unsigned char* rgb, std::uint16_t* object_ids) const;

  /** One object: its own actor (pose in the actor's user matrix, id in its colour) and mapper, uploaded once. */
  struct Object
  {
    vtkSmartPointer<vtkActor> actor;
    vtkSmartPointer<vtkPolyDataMapper> mapper;
    vtkSmartPointer<vtkMatrix4x4> view_from_model;
    std::array<Eigen::Vector3d, 8> bbox_corners_model_m;
  };

  OffscreenDisplay::Ptr display_;
  /** The window's own X connection, checked by OffscreenDisplay (VTK would abort() on one it cannot open); declared
   * before the window so that it is closed after it. */
  OffscreenDisplay::Connection x_connection_{nullptr, nullptr};
  vtkSmartPointer<vtkRenderWindow> window_;
  vtkSmartPointer<vtkRenderer> renderer_;
  std::vector<Object> objects_;
  vtkSmartPointer<vtkMatrix4x4> projection_;

  CameraIntrinsics intrinsics_;
  bool has_intrinsics_ = false;
  std::vector<float> zbuffer_;
  vtkSmartPointer<vtkUnsignedCharArray> colour_buffer_; ///< RGB of the id colours, read back only when ids are asked
};

VtkDepthRenderBackend::VtkDepthRenderBackend()
{
  display_ = OffscreenDisplay::acquire();
  x_connection_ = display_->openConnection();

  window_ = vtkSmartPointer<vtkRenderWindow>::New();
  window_->SetDisplayId(x_connection_.get());
  window_->SetOffScreenRendering(1);
  window_->SetMultiSamples(0);
  window_->SetAlphaBitPlanes(0);
  window_->SetWindowName("pcl_cad_tracking depth renderer");

  renderer_ = vtkSmartPointer<vtkRenderer>::New();
  renderer_->SetBackground(0.0, 0.0, 0.0);
  renderer_->SetAutomaticLightCreation(false);
  renderer_->SetUseFXAA(false);
  renderer_->SetUseDepthPeeling(false);
  window_->AddRenderer(renderer_);

  colour_buffer_ = vtkSmartPointer<vtkUnsignedCharArray>::New();

  // The camera sits at the VTK eye origin; the pose goes into the actor matrix and the intrinsics into an explicit
  // projection, so that no VTK heuristic (view angle, aspect, clipping-range reset) touches the camera model.
  vtkCamera* camera = renderer_->GetActiveCamera();
  camera->SetPosition(0.0, 0.0, 0.0);
  camera->SetFocalPoint(0.0, 0.0, -1.0);
  camera->SetViewUp(0.0, 1.0, 0.0);
  projection_ = vtkSmartPointer<vtkMatrix4x4>::New();
  camera->SetExplicitProjectionTransformMatrix(projection_);
  camera->UseExplicitProjectionTransformMatrixOn();
}

VtkDepthRenderBackend::~VtkDepthRenderBackend()
{
  // Release the GL context before the display (possibly our Xvfb) goes away.
  if (window_)
    window_->Finalize();
  objects_.clear();
  renderer_ = nullptr;
  window_ = nullptr;
}

void
VtkDepthRenderBackend::updateProjection(double near_m, double far_m)
{
  const double w = intrinsics_.width;
  const double h = intrinsics_.height;
  projection_->Zero();
  projection_->SetElement(0, 0, 2.0 * intrinsics_.fx / w);
  projection_->SetElement(0, 2, 1.0 - 2.0 * (intrinsics_.cx + 0.5) / w);
  projection_->SetElement(1, 1, 2.0 * intrinsics_.fy / h);
  projection_->SetElement(1, 2, 2.0 * (intrinsics_.cy + 0.5) / h - 1.0);
  projection_->SetElement(2, 2, -(far_m + near_m) / (far_m - near_m));
  projection_->SetElement(2, 3, -2.0 * far_m * near_m / (far_m - near_m));
  projection_->SetElement(3, 2, -1.0);
  projection_->Modified();
  renderer_->GetActiveCamera()->Modified();
}

namespace {

/** The colour that encodes object `index`: index + 1 in 24 bits (red the low byte), so that the black background is
 * "no object". Each byte b is given to VTK as b / 255, which the 8-bit framebuffer stores back as b exactly (OpenGL
 * converts a colour c to round(255 c)); test_software_renderer checks the decoding on llvmpipe, silhouettes included.
 */
std::array<double, 3>
idColour(std::size_t index)
{
  const std::size_t code = index + 1;
  return {static_cast<double>(code & 0xFFu) / 255.0, static_cast<double>((code >> 8) & 0xFFu) / 255.0,
          static_cast<double>((code >> 16) & 0xFFu) / 255.0};
}

} // namespace

void
VtkDepthRenderBackend::setModels(const TriangleMesh* meshes, std::size_t num_meshes)
{
  for (Object& object : objects_)
    renderer_->RemoveActor(object.actor);
  objects_.clear();
  objects_.reserve(num_meshes);
  for (std::size_t k = 0; k < num_meshes; ++k) {
    const TriangleMesh& mesh = meshes[k];
    const int num_vertices = static_cast<int>(mesh.vertices_model_m.size());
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

    Object object;
    object.mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
    object.mapper->ScalarVisibilityOff();
    // Static: the geometry never changes between renders, so skip VTK's pipeline update checks.
    object.mapper->StaticOn();
    object.mapper->SetInputData(polydata);
    object.mapper->Update();

    // Unlit and flat, with no ambient or specular term: the fragment colour is the property's colour exactly.
    object.actor = vtkSmartPointer<vtkActor>::New();
    object.actor->SetMapper(object.mapper);
    vtkProperty* property = object.actor->GetProperty();
    property->LightingOff();
    property->SetInterpolationToFlat();
    property->BackfaceCullingOff();
    property->FrontfaceCullingOff();
    const std::array<double, 3> colour = idColour(k);
    property->SetColor(colour[0], colour[1], colour[2]);
    property->SetAmbient(0.0);
    property->SetDiffuse(1.0);
    property->SetSpecular(0.0);
    property->SetOpacity(1.0);
    object.view_from_model = vtkSmartPointer<vtkMatrix4x4>::New();
    object.actor->SetUserMatrix(object.view_from_model);

    Eigen::Vector3f min_m, max_m;
    mesh.bounds(min_m, max_m);
    for (int corner = 0; corner < 8; ++corner)
      object.bbox_corners_model_m[static_cast<std::size_t>(corner)] =
          Eigen::Vector3d((corner & 1) ? max_m.x() : min_m.x(), (corner & 2) ? max_m.y() : min_m.y(),
                          (corner & 4) ? max_m.z() : min_m.z());
    objects_.push_back(object);
  }
  // VTK draws opaque actors in the order they were added, with the depth test GL_LEQUAL: at an exact depth tie the
  // actor drawn last wins. Adding them last object first makes that the lower index, the software backend's tie rule.
  for (auto object = objects_.rbegin(); object != objects_.rend(); ++object)
    renderer_->AddActor(object->actor);
}

void
VtkDepthRenderBackend::setIntrinsics(const CameraIntrinsics& intrinsics, bool resized)
{
  intrinsics_ = intrinsics;
  has_intrinsics_ = true;
  if (resized) {
    window_->SetSize(intrinsics.width, intrinsics.height);
    zbuffer_.assign(static_cast<std::size_t>(intrinsics.width) * static_cast<std::size_t>(intrinsics.height), 1.0f);
  }
}

std::string
VtkDepthRenderBackend::graphicsInfo()
{
  // The context exists only after a first render; a 1x1 window keeps that cheap if none happened yet.
  if (!has_intrinsics_)
    window_->SetSize(1, 1);
  window_->Render();
  const std::string report = window_->ReportCapabilities();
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
      info += (info.empty() ? "" : "; ") + trimmed(line.substr(line.find(':') + 1));
    start = end + 1;
  }
  return info.empty() ? std::string("unknown") : info;
}

void
VtkDepthRenderBackend::render(const Eigen::Isometry3d* camera_from_objects, double min_near_m, float* depth_m,
                              std::uint16_t* object_ids, DepthRenderer::Timing& timing)
{
  const int width = intrinsics_.width;
  const int height = intrinsics_.height;
  const std::size_t num_pixels = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);

  // Near and far planes tight around the objects' bounding boxes at their poses: the depth buffer's resolution at
  // distance z is about z^2 / near * 2^-24 (far >> near), so a tight near plane is what keeps depth exact. An object
  // whose box ends before the near plane could show nothing: it is hidden and left out of the fit, so that it cannot
  // stretch the range the others are drawn with (with one object this is exactly the single-object fit).
  double z_min_m = std::numeric_limits<double>::infinity();
  double z_max_m = -std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < objects_.size(); ++k) {
    double object_z_min_m = std::numeric_limits<double>::infinity();
    double object_z_max_m = -std::numeric_limits<double>::infinity();
    for (const Eigen::Vector3d& corner : objects_[k].bbox_corners_model_m) {
      const double z = (camera_from_objects[k] * corner).z();
      object_z_min_m = std::min(object_z_min_m, z);
      object_z_max_m = std::max(object_z_max_m, z);
    }
    const bool visible = object_z_max_m * 1.001 + 1e-6 > std::max(min_near_m, object_z_min_m * 0.999);
    objects_[k].actor->SetVisibility(visible ? 1 : 0);
    if (!visible)
      continue;
    z_min_m = std::min(z_min_m, object_z_min_m);
    z_max_m = std::max(z_max_m, object_z_max_m);
  }
  const double near_m = std::max(min_near_m, z_min_m * 0.999);
  const double far_m = z_max_m * 1.001 + 1e-6;
  if (!(far_m > near_m)) {
    std::fill(depth_m, depth_m + num_pixels, std::numeric_limits<float>::quiet_NaN());
    if (object_ids != nullptr)
      std::fill(object_ids, object_ids + num_pixels, ObjectIdImage::kNone);
    return;
  }
  updateProjection(near_m, far_m);

  // VTK eye coordinates are the camera frame with y and z negated.
  for (std::size_t k = 0; k < objects_.size(); ++k) {
    const Eigen::Matrix4d view_from_model =
        Eigen::Vector4d(1.0, -1.0, -1.0, 1.0).asDiagonal() * camera_from_objects[k].matrix();
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c)
        objects_[k].view_from_model->SetElement(r, c, view_from_model(r, c));
    objects_[k].view_from_model->Modified();
    objects_[k].actor->Modified();
  }

  auto start = std::chrono::steady_clock::now();
  window_->Render();
  timing.draw_ms = millisecondsSince(start);

  start = std::chrono::steady_clock::now();
  window_->GetZbufferData(0, 0, width - 1, height - 1, zbuffer_.data());
  if (object_ids != nullptr)
    window_->GetPixelData(0, 0, width - 1, height - 1, 0, colour_buffer_, 0);
  timing.readback_ms = millisecondsSince(start);

  // Window depth d in [0, 1] -> z_ndc = 2 d - 1 -> z = 2 f n / ((f + n) - z_ndc (f - n)). Row 0 of the z-buffer is
  // the bottom of the image.
  start = std::chrono::steady_clock::now();
  const double two_fn = 2.0 * far_m * near_m;
  const double f_plus_n = far_m + near_m;
  const double f_minus_n = far_m - near_m;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int v = 0; v < height; ++v) {
    const float* zbuffer_row = zbuffer_.data() + static_cast<std::size_t>(height - 1 - v) * width;
    float* depth_row = depth_m + static_cast<std::size_t>(v) * width;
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
  if (object_ids != nullptr)
    decodeIds(zbuffer_.data(), colour_buffer_->GetPointer(0), object_ids);
  timing.convert_ms = millisecondsSince(start);
}

void
VtkDepthRenderBackend::decodeIds(const float* zbuffer, const unsigned char* rgb, std::uint16_t* object_ids) const
{
  const int width = intrinsics_.width;
  const int height = intrinsics_.height;
  const std::size_t num_objects = objects_.size();
  for (int v = 0; v < height; ++v) {
    const std::size_t source_row = static_cast<std::size_t>(height - 1 - v) * static_cast<std::size_t>(width);
    std::uint16_t* id_row = object_ids + static_cast<std::size_t>(v) * static_cast<std::size_t>(width);
    for (int u = 0; u < width; ++u) {
      const std::size_t source = source_row + static_cast<std::size_t>(u);
      const unsigned char* colour = rgb + 3 * source;
      const std::size_t code = static_cast<std::size_t>(colour[0]) | (static_cast<std::size_t>(colour[1]) << 8) |
                               (static_cast<std::size_t>(colour[2]) << 16);
      id_row[u] = zbuffer[source] < 1.0f && code >= 1 && code <= num_objects ? static_cast<std::uint16_t>(code - 1)
                                                                             : ObjectIdImage::kNone;
    }
  }
}

std::unique_ptr<DepthRenderBackend>
makeVtkDepthRenderBackend()
{
  return std::make_unique<VtkDepthRenderBackend>();
}

/** Registers the backend when the vtk component is loaded (linked by the program, or loaded by loadComponent()). */
const bool kRegistered = [] {
  registerDepthRenderBackend(DepthRendererBackend::VTK_OPENGL, &makeVtkDepthRenderBackend);
  return true;
}();

} // namespace
} // namespace detail
} // namespace cad_tracking
} // namespace pcl
