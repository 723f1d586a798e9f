#include <pcl/cad_tracking/renderer/depth_renderer.h>

#include "../common/component_loader.h"
#include "depth_render_backend.h"
#include "software_depth_rasterizer.h"

#include <array>
#include <cstdint>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace pcl {
namespace cad_tracking {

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

namespace detail {

namespace {

/** The library's CPU rasterizer behind the DepthRenderBackend seam. */
class SoftwareDepthRenderBackend : public DepthRenderBackend
{
public:
  SoftwareDepthRenderBackend()
#ifdef _OPENMP
      : rasterizer_(omp_get_max_threads())
#else
      : rasterizer_(1)
#endif
  {}

  void setModels(const TriangleMesh* meshes, std::size_t num_meshes) override
  {
    rasterizer_.setModels(meshes, num_meshes);
  }

  void setIntrinsics(const CameraIntrinsics& intrinsics, bool /*resized*/) override
  {
    rasterizer_.setIntrinsics(intrinsics);
  }

  void render(const Eigen::Isometry3d* camera_from_objects, double min_near_m, float* depth_m,
              std::uint16_t* object_ids, DepthRenderer::Timing& timing) override
  {
    // The VTK backend's near plane is max(min_near_m, 0.999 z_min of the objects' boxes): it only ever clips what lies
    // nearer than min_near_m, which is what the software backend clips directly (it needs no far plane).
    rasterizer_.render(camera_from_objects, min_near_m, depth_m, object_ids, timing.draw_ms, timing.convert_ms);
  }

  std::string graphicsInfo() override
  {
    const int threads = rasterizer_.numThreads();
    return "software rasterizer, " + std::to_string(threads) + (threads == 1 ? " thread" : " threads");
  }

private:
  SoftwareDepthRasterizer rasterizer_;
};

struct BackendRegistry
{
  std::mutex mutex;
  std::array<DepthRenderBackendFactory, 2> factories{{nullptr, nullptr}};
};

BackendRegistry&
backendRegistry()
{
  static BackendRegistry registry;
  return registry;
}

std::size_t
slot(DepthRendererBackend backend)
{
  return backend == DepthRendererBackend::SOFTWARE ? 0 : 1;
}

DepthRenderBackendFactory
registeredFactory(DepthRendererBackend backend)
{
  BackendRegistry& registry = backendRegistry();
  const std::lock_guard<std::mutex> lock(registry.mutex);
  return registry.factories[slot(backend)];
}

std::unique_ptr<DepthRenderBackend>
makeBackend(DepthRendererBackend backend)
{
  if (backend == DepthRendererBackend::SOFTWARE)
    return std::make_unique<SoftwareDepthRenderBackend>();
  DepthRenderBackendFactory factory = registeredFactory(backend);
  if (factory == nullptr) {
    const std::string problem = loadComponent("vtk");
    factory = registeredFactory(backend);
    if (factory == nullptr)
      throw std::runtime_error("DepthRenderer: the " + toString(backend) +
                               " backend is in the pcl_cad_tracking::vtk component, which is not available (" +
                               (problem.empty() ? std::string("it registered no renderer") : problem) +
                               "); link pcl_cad_tracking::vtk, or use DepthRendererBackend::SOFTWARE");
  }
  return factory();
}

} // namespace

void
registerDepthRenderBackend(DepthRendererBackend backend, DepthRenderBackendFactory factory)
{
  BackendRegistry& registry = backendRegistry();
  const std::lock_guard<std::mutex> lock(registry.mutex);
  registry.factories[slot(backend)] = factory;
}

} // namespace detail

struct DepthRenderer::Impl
{
  DepthRendererBackend backend = DepthRendererBackend::VTK_OPENGL;
  std::unique_ptr<detail::DepthRenderBackend> rasterizer;
  CameraIntrinsics intrinsics;
  bool has_intrinsics = false;
  std::size_t num_objects = 0; ///< 0 until setModel(s)
  double min_near_m = 0.01;
  Timing timing;
  std::size_t render_count = 0;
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
  impl_->rasterizer = detail::makeBackend(backend);
}

DepthRenderer::~DepthRenderer() = default;

namespace {

/** Throws std::invalid_argument naming `what` (e.g. "the model" or "object 2") unless the mesh can be rendered. */
void
validateMesh(const TriangleMesh& mesh, const std::string& caller, const std::string& what)
{
  if (mesh.empty())
    throw std::invalid_argument(caller + ": " + what + " has no triangles");
  const int num_vertices = static_cast<int>(mesh.vertices_model_m.size());
  for (int i = 0; i < num_vertices; ++i)
    if (!mesh.vertices_model_m[static_cast<std::size_t>(i)].allFinite())
      throw std::invalid_argument(caller + ": vertex " + std::to_string(i) + " of " + what + " is not finite");
  for (const Eigen::Vector3i& triangle : mesh.triangles)
    if ((triangle.array() < 0).any() || (triangle.array() >= num_vertices).any())
      throw std::invalid_argument(caller + ": triangle index out of range in " + what);
}

} // namespace

void
DepthRenderer::setModel(const TriangleMesh& mesh)
{
  // Validated in full before the backend sees it, so that a rejected mesh leaves the previous model in place.
  validateMesh(mesh, "DepthRenderer::setModel", "the model");
  impl_->rasterizer->setModels(&mesh, 1);
  impl_->num_objects = 1;
}

void
DepthRenderer::setModels(const std::vector<TriangleMesh>& meshes)
{
  if (meshes.empty())
    throw std::invalid_argument("DepthRenderer::setModels: the list of models is empty");
  if (meshes.size() > ObjectIdImage::kMaxObjects)
    throw std::invalid_argument("DepthRenderer::setModels: " + std::to_string(meshes.size()) +
                                " models, but an ObjectIdImage names at most " +
                                std::to_string(ObjectIdImage::kMaxObjects));
  for (std::size_t k = 0; k < meshes.size(); ++k)
    validateMesh(meshes[k], "DepthRenderer::setModels", "object " + std::to_string(k));
  impl_->rasterizer->setModels(meshes.data(), meshes.size());
  impl_->num_objects = meshes.size();
}

std::size_t
DepthRenderer::numObjects() const
{
  return impl_->num_objects;
}

void
DepthRenderer::setIntrinsics(const CameraIntrinsics& intrinsics)
{
  intrinsics.validate("DepthRenderer::setIntrinsics");
  const bool resized = !impl_->has_intrinsics || intrinsics.width != impl_->intrinsics.width ||
                       intrinsics.height != impl_->intrinsics.height;
  impl_->intrinsics = intrinsics;
  impl_->has_intrinsics = true;
  impl_->rasterizer->setIntrinsics(intrinsics, resized);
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
  return impl_->rasterizer->graphicsInfo();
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

namespace {

/** Resizes `depth` to width x height, only if its size differs. */
void
sizeFrame(DepthFrame& depth, int width, int height)
{
  const std::size_t num_pixels = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  if (depth.width != width || depth.height != height || depth.depth_m.size() != num_pixels) {
    depth.width = width;
    depth.height = height;
    depth.depth_m.resize(num_pixels);
  }
}

} // namespace

void
DepthRenderer::render(const Eigen::Isometry3d& camera_from_model, DepthFrame& depth)
{
  if (impl_->num_objects == 0)
    throw std::logic_error("DepthRenderer::render: setModel() was not called");
  if (impl_->num_objects != 1)
    throw std::logic_error("DepthRenderer::render: the renderer holds " + std::to_string(impl_->num_objects) +
                           " objects; render them with one pose each, render(camera_from_objects, depth, ids)");
  if (!impl_->has_intrinsics)
    throw std::logic_error("DepthRenderer::render: setIntrinsics() was not called");
  if (!camera_from_model.matrix().allFinite())
    throw std::invalid_argument("DepthRenderer::render: camera_from_model is not finite");

  sizeFrame(depth, impl_->intrinsics.width, impl_->intrinsics.height);
  impl_->timing = Timing();
  ++impl_->render_count;
  impl_->rasterizer->render(&camera_from_model, impl_->min_near_m, depth.depth_m.data(), nullptr, impl_->timing);
}

void
DepthRenderer::render(const std::vector<Eigen::Isometry3d>& camera_from_objects, DepthFrame& depth, ObjectIdImage& ids)
{
  if (impl_->num_objects == 0)
    throw std::logic_error("DepthRenderer::render: setModel() or setModels() was not called");
  if (!impl_->has_intrinsics)
    throw std::logic_error("DepthRenderer::render: setIntrinsics() was not called");
  if (camera_from_objects.size() != impl_->num_objects)
    throw std::invalid_argument("DepthRenderer::render: " + std::to_string(camera_from_objects.size()) + " poses for " +
                                std::to_string(impl_->num_objects) +
                                " objects (camera_from_objects needs one pose per object, in setModels() order)");
  for (std::size_t k = 0; k < camera_from_objects.size(); ++k)
    if (!camera_from_objects[k].matrix().allFinite())
      throw std::invalid_argument("DepthRenderer::render: camera_from_objects[" + std::to_string(k) +
                                  "] is not finite");

  const int width = impl_->intrinsics.width;
  const int height = impl_->intrinsics.height;
  sizeFrame(depth, width, height);
  if (ids.width != width || ids.height != height ||
      ids.id.size() != static_cast<std::size_t>(width) * static_cast<std::size_t>(height))
    ids.resize(width, height);
  impl_->timing = Timing();
  ++impl_->render_count;
  impl_->rasterizer->render(camera_from_objects.data(), impl_->min_near_m, depth.depth_m.data(), ids.id.data(),
                            impl_->timing);
}

} // namespace cad_tracking
} // namespace pcl
