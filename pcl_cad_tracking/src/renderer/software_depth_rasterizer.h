#pragma once

#include <pcl/cad_tracking/camera/camera_intrinsics.h>
#include <pcl/cad_tracking/model/triangle_mesh.h>

#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <vector>

namespace pcl {
namespace cad_tracking {
namespace detail {

/** \brief DepthRenderer's SOFTWARE backend: a multi-threaded CPU rasterizer that writes depth and, when asked, the
 * index of the object each pixel's nearest surface belongs to.
 *
 * Coverage follows OpenGL as Mesa implements it, so that silhouettes match the VTK backend pixel for pixel: vertices
 * are snapped to 1/256 pixel (llvmpipe's subpixel precision), pixels are sampled at their centres (integer image
 * coordinates in our convention) and a centre exactly on an edge belongs to the triangle for which that edge is a left
 * edge or, if horizontal, a bottom edge of our y-down image (the top-left rule as Mesa applies it, in OpenGL's y-up
 * window coordinates). Edge functions of the snapped vertices are evaluated in exact integer arithmetic, so a shared
 * edge covers each pixel centre exactly once whichever side is evaluated. Depth does not come from the snapped
 * vertices: 1/z is affine in image coordinates on a planar triangle, and its coefficients come from the triangle's
 * plane in double.
 *
 * The depth test keeps the largest 1/z in a double buffer (0 = no surface), converted to z once per pixel at the end.
 *
 * Several objects are one scene: their vertices and triangles are concatenated once by setModels() (object k owns a
 * contiguous range of each), every vertex is transformed by its own object's pose, and with ids requested the depth
 * test that keeps a fragment also writes its object's index (an exact tie in 1/z goes to the lower index, so the result
 * does not depend on the order in which threads and chunks meet the triangles). An object whose bounding box lies
 * wholly outside one side of the view (or behind the near plane) is skipped before its vertices are transformed. The
 * id-less render (one object) runs the loops without the id store, exactly as before ids existed.
 *
 * A render runs in three phases in one OpenMP parallel region: (1) every vertex is transformed and snapped, and
 * classified against the view, the near plane and a guard band unless the model's bounding box lies inside the near
 * plane and the guard band; (2) each thread culls its share of the triangles and keeps those that need clipping and
 * those whose bounding box holds a pixel centre (deciding there whether a box with a single centre covers it); (3) the
 * image is split into one horizontal band per thread over the rows the kept triangles touch, and each thread clears,
 * rasterizes and converts its band. Culling in parallel into lists beat letting each band's thread cull every triangle
 * by 21 % at 1M triangles and tied below (docs/PERFORMANCE.md).
 *
 * Triangles crossing the near plane or the guard band are clipped in 3D (Sutherland-Hodgman, each intersection computed
 * from the inside endpoint so that neighbours sharing the edge get the identical point) and drawn as a fan.
 *
 * Every buffer is sized by setModel() and setIntrinsics(); render() allocates nothing. */
class SoftwareDepthRasterizer
{
public:
  /** \param[in] num_threads threads a render uses at most (OpenMP; 1 without it) */
  explicit SoftwareDepthRasterizer(int num_threads);

  /** \brief Copies the objects' meshes (object k is meshes[k]); they must already be validated (at least one, none
   * empty, indices in range, finite vertices, at most ObjectIdImage::kMaxObjects). */
  void setModels(const TriangleMesh* meshes, std::size_t num_meshes);

  /** \brief Sets the camera and sizes the inverse-depth buffer; the intrinsics must already be validated. */
  void setIntrinsics(const CameraIntrinsics& intrinsics);

  /** \brief Renders the depth along the optical axis (metres, NaN where no surface) into `depth_m`, which must hold
   * width * height values, row-major, and, unless `object_ids` is null, each pixel's object index (kNone where no
   * surface) into `object_ids` (as many values).
   * \param[in] camera_from_objects one pose per object of setModels()
   * \param[in] near_m surfaces nearer than this (metres, along the optical axis) are clipped
   * \param[out] rasterize_ms wall time of transformation, culling and rasterization
   * \param[out] convert_ms wall time of the conversion from 1/z to z */
  void render(const Eigen::Isometry3d* camera_from_objects, double near_m, float* depth_m, std::uint16_t* object_ids,
              double& rasterize_ms, double& convert_ms);

  int numThreads() const
  {
    return num_threads_;
  }

  /** \brief Subpixel resolution of the snapped vertex coordinates, as llvmpipe's (8 bits). */
  static constexpr int kSubpixelsPerPixel = 256;

  /** \brief Guard band, in pixels beyond each image border: triangles reaching past it are clipped in 3D, which keeps
   * snapped coordinates within 2^24 subpixels and edge functions exact in 64-bit integers. */
  static constexpr int kGuardBandPx = 16384;

  /** \brief A vertex after the per-render transform: snapped image coordinates and its classification. */
  struct ScreenVertex
  {
    std::int32_t x = 0;     ///< image x in 1/kSubpixelsPerPixel pixels; valid only without clip bits
    std::int32_t y = 0;     ///< image y in 1/kSubpixelsPerPixel pixels; valid only without clip bits
    std::uint32_t code = 0; ///< outcode bits (see the .cpp)
  };

  /** \brief A triangle kept by the culling phase: its index and the pixel bounds of the centres it may cover. */
  struct TriangleRecord
  {
    std::int32_t triangle = 0;
    std::int16_t u_begin = 0, u_last = 0, v_begin = 0, v_last = 0; ///< inclusive pixel bounds
  };

  /** \brief 1/z (1/metres) at pixel (u, v) = a u + b v + c. */
  struct InverseDepthPlane
  {
    double a = 0.0, b = 0.0, c = 0.0;
  };

private:
  struct FrameSetup;

  /** One object's share of the concatenated mesh and its bounding box. */
  struct ObjectRange
  {
    int vertex_begin = 0, vertex_end = 0;
    int triangle_begin = 0, triangle_end = 0;
    std::array<Eigen::Vector3f, 8> bbox_corners_model_m; ///< the object's axis-aligned box, its own frame, metres
  };

  /** One object's pose for the current render, and what the culling of its bounding box decided. */
  struct ObjectTransform
  {
    Eigen::Matrix3d rotation;
    Eigen::Vector3d translation_m;
    /** False when the object's bounding box lies inside the near plane and the guard band at this pose (the usual
     * case): then none of its vertices needs classifying, as none of its triangles needs clipping, and the
     * bounding-box test culls the rest. */
    bool clipping_possible = true;
    /** False when the bounding box lies wholly beyond one side of the view or behind the near plane: no triangle of
     * the object can cover a pixel centre, so its vertices and triangles are skipped. */
    bool in_view = true;

    Eigen::Vector3d cameraPoint(const Eigen::Vector3f& vertex_model_m) const
    {
      return rotation * vertex_model_m.cast<double>() + translation_m;
    }
  };

  void transformVertices(const FrameSetup& setup, int begin, int end);
  void cullTriangles(const FrameSetup& setup, int chunk);
  void splitIntoBands(const FrameSetup& setup);
  template <bool kWriteIds> void drawBand(const FrameSetup& setup, int band_row_begin, int band_row_end);
  void convertBand(float* depth_m, int band_row_begin, int band_row_end) const;
  bool inverseDepthPlane(const FrameSetup& setup, const ObjectTransform& transform, int triangle,
                         InverseDepthPlane& plane) const;
  template <bool kWriteIds>
  void rasterizeTriangle(const FrameSetup& setup, ScreenVertex a, ScreenVertex b, ScreenVertex c,
                         const InverseDepthPlane& plane, std::uint16_t object, int band_row_begin, int band_row_end);
  template <bool kWriteIds>
  void clipAndRasterize(const FrameSetup& setup, int triangle, std::uint16_t object, int band_row_begin,
                        int band_row_end);

  int num_threads_ = 1;
  CameraIntrinsics intrinsics_;
  std::vector<Eigen::Vector3f> vertices_model_m_; ///< every object's vertices, object after object, each in its frame
  std::vector<Eigen::Vector3i> triangles_;        ///< indices into vertices_model_m_ (already offset per object)
  std::vector<std::uint16_t> triangle_object_;    ///< per triangle, its object's index
  std::vector<ObjectRange> objects_;
  /** Per triangle, (n, d) of its plane n . p = d in its object's frame; n is not normalized (|n| = twice the area). */
  std::vector<Eigen::Vector4d> planes_model_;

  // Per-render working memory, sized once.
  std::vector<ObjectTransform> transforms_; ///< per object
  std::vector<ScreenVertex> screen_vertices_;
  /** One slot per triangle; the culling thread of chunk k writes kept triangles forwards from chunk_begin_[k] and
   * triangles to clip backwards from chunk_begin_[k + 1], so a chunk never needs more slots than it has triangles. */
  std::vector<TriangleRecord> records_;
  std::vector<int> chunk_begin_;      ///< num_threads_ + 1 triangle offsets
  std::vector<int> kept_count_;       ///< per chunk
  std::vector<int> clip_count_;       ///< per chunk
  std::vector<int> chunk_row_min_;    ///< per chunk: first row a kept triangle touches (height if none)
  std::vector<int> chunk_row_max_;    ///< per chunk: last row a kept triangle touches (-1 if none)
  std::vector<int> band_row_begin_;   ///< num_threads_ + 1 row offsets
  std::vector<double> inverse_depth_; ///< width * height, 1/z in 1/metres; 0 = no surface
};

} // namespace detail
} // namespace cad_tracking
} // namespace pcl
