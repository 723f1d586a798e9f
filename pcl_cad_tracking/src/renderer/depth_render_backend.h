#pragma once

// The seam between DepthRenderer (core) and the rasterizers behind it. The software rasterizer is in core; the VTK
// OpenGL one lives in the vtk component (libpcl_cad_tracking_vtk), which registers its factory when it is loaded, so
// that the core library links neither VTK nor X11 nor OpenGL. Private to the library's components.

#include <pcl/cad_tracking/renderer/depth_renderer.h>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

namespace pcl {
namespace cad_tracking {
namespace detail {

/** What DepthRenderer asks of a rasterizer. DepthRenderer validates everything before it calls in: the meshes (at
 * least one, none empty, finite vertices, indices in range, at most ObjectIdImage::kMaxObjects), the intrinsics
 * (CameraIntrinsics::validate), the poses (one per mesh, finite), and sizes `depth_m` (and `object_ids`) to
 * width x height. */
class DepthRenderBackend
{
public:
  virtual ~DepthRenderBackend() = default;
  /** Replaces the scene by `num_meshes` objects; object k is meshes[k]. Uploads (copies) each mesh once. */
  virtual void setModels(const TriangleMesh* meshes, std::size_t num_meshes) = 0;
  /** \param[in] resized whether the image size differs from the previous call's (always true on the first). */
  virtual void setIntrinsics(const CameraIntrinsics& intrinsics, bool resized) = 0;
  /** Renders every object k at camera_from_objects[k] (as many poses as meshes) into `depth_m` (width x height floats,
   * row-major, NaN where no surface) and, unless `object_ids` is null, the index of the object whose surface is
   * nearest into `object_ids` (ObjectIdImage::kNone where none), in the same pass; fills `timing`. With a null
   * `object_ids` (DepthRenderer's single-object render) the depth is exactly what the id-less renderer always drew. */
  virtual void render(const Eigen::Isometry3d* camera_from_objects, double min_near_m, float* depth_m,
                      std::uint16_t* object_ids, DepthRenderer::Timing& timing) = 0;
  virtual std::string graphicsInfo() = 0;
};

using DepthRenderBackendFactory = std::unique_ptr<DepthRenderBackend> (*)();

/** Makes `factory` the one that DepthRenderer(backend) uses; called by a component's static initializer. */
void registerDepthRenderBackend(DepthRendererBackend backend, DepthRenderBackendFactory factory);

} // namespace detail
} // namespace cad_tracking
} // namespace pcl
