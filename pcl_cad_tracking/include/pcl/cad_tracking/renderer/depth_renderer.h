#pragma once

#include <pcl/cad_tracking/camera/camera_intrinsics.h>
#include <pcl/cad_tracking/depth/depth_frame.h>
#include <pcl/cad_tracking/depth/object_id_image.h>
#include <pcl/cad_tracking/model/triangle_mesh.h>
#include <pcl/memory.h>

#include <Eigen/Geometry>

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

namespace pcl {
namespace cad_tracking {

/** \brief How DepthRenderer rasterizes. Both give the same image (same camera model, coverage rule and near plane) up
 * to the VTK backend's depth-buffer precision; they differ in speed and in what they need from the machine. */
enum class DepthRendererBackend {
  VTK_OPENGL, ///< VTK's offscreen OpenGL pipeline; needs an X display (Xvfb is started when there is none)
  SOFTWARE ///< the library's own multi-threaded CPU depth rasterizer; needs no display and allocates nothing per render
};

/** \brief "vtk" or "software": the names parseDepthRendererBackend() accepts, for command lines and tables. */
std::string toString(DepthRendererBackend backend);

/** \brief The backend named "vtk" or "software".
 * \throws std::invalid_argument naming the accepted values for any other text */
DepthRendererBackend parseDepthRendererBackend(const std::string& name);

/** \brief Renders the depth a pinhole camera would see of a CAD model, with VTK's offscreen OpenGL pipeline or with a
 * CPU rasterizer (DepthRendererBackend).
 *
 * The paper's "artificial depth map" (Section 3.3): the model is drawn at `camera_from_model` with a projection built
 * exactly from the intrinsics (fx != fy and an off-centre principal point included; pixel centres at integer image
 * coordinates as CameraIntrinsics states), the z-buffer is read back and converted to metric depth along the optical
 * axis. Pixels that no surface covers are NaN. Lens distortion is not rendered: the renderer produces the ideal pinhole
 * image, and raw frames are undistorted instead.
 *
 * The render window and pipeline are built once; render() only updates the pose (and the near/far planes, fitted to
 * the model's bounds at each pose so that the 24-bit depth buffer keeps sub-micrometre resolution at table-top
 * distances). Lighting, colour and multisampling are off: only depth is needed, and multisampling would blend depths
 * across silhouettes. Both faces of every triangle are drawn, because CAD exports rarely orient faces consistently.
 *
 * The SOFTWARE backend draws the same image on the CPU: coverage is sampled at pixel centres with OpenGL's top-left
 * rule (in its y-up window coordinates) on vertices snapped to 1/256 pixel, as Mesa's llvmpipe does, so silhouettes
 * match the VTK backend pixel for pixel; depth is evaluated per pixel from each triangle's plane in double (1/z is
 * affine in image coordinates), so it is exact up to the float of the output. It clips at `min_near_m`, which is all
 * the VTK backend's fitted near plane ever clips of the model, and needs no far plane. It runs on OpenMP threads, one
 * horizontal image band each, and allocates nothing per render once the model and the intrinsics are set.
 *
 * Several objects (setModels()) are drawn in one pass into the same depth buffer, each at its own pose, and every pixel
 * also records which object's surface won its depth test (render(camera_from_objects, depth, ids)): the nearest
 * surface owns the pixel, so objects hide each other exactly as one scene would. SOFTWARE: each triangle carries its
 * object's index through the same depth test; an exact tie in 1/z between two objects goes to the lower index,
 * whatever the thread count. VTK_OPENGL: one actor per object, drawn in an unlit flat colour that encodes its index
 * (the colour buffer is read back beside the z-buffer and decoded exactly; multisampling, lighting and antialiasing are
 * off, so a pixel's colour is always one triangle's, never a blend), the last object first, so that OpenGL's LEQUAL
 * depth test also gives exact ties to the lower index. On Mesa llvmpipe both backends give the same ids pixel for
 * pixel (test_multi_object_render). The near and far planes are fitted to every
 * object's bounds that can be in front of the near plane.
 *
 * Not thread-safe; use one renderer per thread. The VTK_OPENGL backend needs an X display: one is started (Xvfb) when
 * DISPLAY is unset, see OffscreenDisplay. The SOFTWARE backend creates no window and needs no display. */
class DepthRenderer
{
public:
  using Ptr = pcl::shared_ptr<DepthRenderer>;
  using ConstPtr = pcl::shared_ptr<const DepthRenderer>;

  /** \brief Per-render timing, in milliseconds of wall time. */
  struct Timing
  {
    double draw_ms = 0.0;     ///< VTK Render(): pose update and rasterization; SOFTWARE: transform, cull, rasterize
    double readback_ms = 0.0; ///< reading the z-buffer (and the id colours) back from OpenGL; 0 for SOFTWARE
    double convert_ms = 0.0;  ///< z-buffer to metric depth, including the vertical flip; SOFTWARE: 1/z to z
  };

  /** \param[in] min_near_m closest distance along the optical axis that is drawn (metres); surfaces nearer than this
   *  are clipped. The near plane is otherwise fitted to the model; this floor bounds the depth-buffer resolution
   *  lost when the camera is inside the model's bounding box. */
  explicit DepthRenderer(double min_near_m = 0.01);

  /** \brief A renderer with the given backend; DepthRenderer(min_near_m) is DepthRenderer(VTK_OPENGL, min_near_m).
   * \param[in] min_near_m as for DepthRenderer(double) (metres) */
  explicit DepthRenderer(DepthRendererBackend backend, double min_near_m = 0.01);
  ~DepthRenderer();
  DepthRenderer(const DepthRenderer&) = delete;
  DepthRenderer& operator=(const DepthRenderer&) = delete;

  /** \brief Replaces the model (vertices in the model frame, metres) by `mesh` alone: a scene of one object, object 0.
   * Uploads the geometry once (SOFTWARE: copies it).
   * \throws std::invalid_argument if the mesh has no triangles, a vertex that is not finite or an index out of range;
   *  the previous model(s) then stay. */
  void setModel(const TriangleMesh& mesh);

  /** \brief Replaces the model(s) by several objects drawn together: object k is meshes[k] (vertices in object k's
   * own frame, metres), and k is its id in the ObjectIdImage of render(camera_from_objects, depth, ids). Each mesh is
   * uploaded once, here; renders only move them. setModels({mesh}) is setModel(mesh).
   * \throws std::invalid_argument if the list is empty, holds more than ObjectIdImage::kMaxObjects meshes, or a mesh
   *  fails setModel()'s checks (the message names its index); the previous model(s) then stay. */
  void setModels(const std::vector<TriangleMesh>& meshes);

  /** \brief Number of objects of the last setModel() / setModels() (0 before). */
  std::size_t numObjects() const;

  /** \brief Sets the camera; resizes the offscreen framebuffer (SOFTWARE: its depth buffer) when the image size
   * changes.
   * \throws std::invalid_argument if the intrinsics fail CameraIntrinsics::validate(). */
  void setIntrinsics(const CameraIntrinsics& intrinsics);

  const CameraIntrinsics& getIntrinsics() const;

  /** \brief Renders the model seen from `camera_from_model` into `depth` (resized only if its size differs).
   * A model entirely behind the camera or outside the view gives an all-NaN frame, not an error. The renderer must
   * hold one object (setModel); a scene of several is rendered by the overload with one pose per object.
   * \param[in] camera_from_model maps model-frame points (metres) into the camera frame (x right, y down, z forward)
   * \param[out] depth depth along the optical axis in metres, NaN where no surface
   * \throws std::invalid_argument if the pose is not finite; std::logic_error before setModel or setIntrinsics, or
   *  when setModels() gave several objects */
  void render(const Eigen::Isometry3d& camera_from_model, DepthFrame& depth);

  /** \brief Convenience overload that allocates the frame. */
  DepthFrame render(const Eigen::Isometry3d& camera_from_model);

  /** \brief Renders every object at its own pose in one pass: the joint depth (the nearest surface of any object) and
   * the id of the object that surface belongs to. `depth` and `ids` are resized only if their size differs, so that a
   * steady-state caller allocates nothing (SOFTWARE). An object out of view or behind the camera simply owns no pixel.
   * With one object, `depth` is bit for bit what render(camera_from_objects[0], depth) gives.
   * \param[in] camera_from_objects one pose per object, in setModels() order: maps object k's points (metres) into the
   *  camera frame (x right, y down, z forward)
   * \param[out] depth depth along the optical axis in metres, NaN where no surface
   * \param[out] ids the index of the object owning each pixel, ObjectIdImage::kNone exactly where `depth` is NaN
   * \throws std::invalid_argument if the number of poses differs from numObjects() or a pose is not finite (naming
   *  its index); std::logic_error before setModel(s) or setIntrinsics */
  void render(const std::vector<Eigen::Isometry3d>& camera_from_objects, DepthFrame& depth, ObjectIdImage& ids);

  /** \brief The OpenGL vendor, renderer and version strings of the context (e.g. Mesa llvmpipe), for benchmark
   * reports: rendering speed depends on it more than on anything else. SOFTWARE: "software rasterizer, N threads". */
  std::string graphicsInfo() const;

  /** \brief The backend chosen at construction. */
  DepthRendererBackend backend() const;

  /** \brief Timing of the last render() call. */
  const Timing& lastTiming() const;

  /** \brief How many renders this renderer has started since it was made (those that got past the argument
   * checks): lets a caller see what rendering costs it per frame, e.g. that the tracking loop renders once per frame
   * for all its observers. */
  std::size_t renderCount() const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

} // namespace cad_tracking
} // namespace pcl
