#pragma once

// The seam between DepthRenderer (core) and the rasterizers behind it. The software rasterizer is in core; the VTK
// OpenGL one lives in the vtk component (libpcl_cad_tracking_vtk), which registers its factory when it is loaded, so
// that the core library links neither VTK nor X11 nor OpenGL. Private to the library's components.

#include <pcl/cad_tracking/renderer/depth_renderer.h>

#include <memory>
#include <string>

namespace pcl {
namespace cad_tracking {
namespace detail {

/** What DepthRenderer asks of a rasterizer. DepthRenderer validates everything before it calls in: the mesh (finite
 * vertices, indices in range), the intrinsics (CameraIntrinsics::validate), the pose (finite), and sizes `depth_m`
 * to width x height. */
class DepthRenderBackend
{
public:
  virtual ~DepthRenderBackend() = default;
  virtual void setModel(const TriangleMesh& mesh) = 0;
  /** \param[in] resized whether the image size differs from the previous call's (always true on the first). */
  virtual void setIntrinsics(const CameraIntrinsics& intrinsics, bool resized) = 0;
  /** Renders into `depth_m` (width x height floats, row-major, NaN where no surface) and fills `timing`. */
  virtual void render(const Eigen::Isometry3d& camera_from_model, double min_near_m, float* depth_m,
                      DepthRenderer::Timing& timing) = 0;
  virtual std::string graphicsInfo() = 0;
};

using DepthRenderBackendFactory = std::unique_ptr<DepthRenderBackend> (*)();

/** Makes `factory` the one that DepthRenderer(backend) uses; called by a component's static initializer. */
void registerDepthRenderBackend(DepthRendererBackend backend, DepthRenderBackendFactory factory);

} // namespace detail
} // namespace cad_tracking
} // namespace pcl
