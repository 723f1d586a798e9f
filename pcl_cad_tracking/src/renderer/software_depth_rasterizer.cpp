#include "software_depth_rasterizer.h"

#include <pcl/cad_tracking/depth/object_id_image.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <utility>

#ifdef _OPENMP
#include <omp.h>
#define PCL_CAD_TRACKING_OMP(directive) _Pragma(#directive)
#else
#define PCL_CAD_TRACKING_OMP(directive)
#endif

namespace pcl {
namespace cad_tracking {
namespace detail {

namespace {

// Outcode bits of a transformed vertex. Every test is a half-space through the camera centre (or the near plane) in
// homogeneous form, so it stays valid for vertices behind the camera: a triangle whose three vertices lie outside one
// such half-space lies outside it entirely.
constexpr std::uint32_t kBehindNear = 1u << 0;
constexpr std::uint32_t kOutsideGuardLeft = 1u << 1;
constexpr std::uint32_t kOutsideGuardRight = 1u << 2;
constexpr std::uint32_t kOutsideGuardTop = 1u << 3;
constexpr std::uint32_t kOutsideGuardBottom = 1u << 4;
constexpr std::uint32_t kLeftOfView = 1u << 5;  ///< x < -1 px: no pixel centre (x >= 0) can be covered from there
constexpr std::uint32_t kRightOfView = 1u << 6; ///< x > width px
constexpr std::uint32_t kAboveView = 1u << 7;   ///< y < -1 px
constexpr std::uint32_t kBelowView = 1u << 8;   ///< y > height px
constexpr std::uint32_t kClipMask =
    kBehindNear | kOutsideGuardLeft | kOutsideGuardRight | kOutsideGuardTop | kOutsideGuardBottom;
constexpr std::uint32_t kRejectMask = kBehindNear | kLeftOfView | kRightOfView | kAboveView | kBelowView;

/** The clip planes in kClipMask's bit order; a polygon gains at most one vertex per plane. */
constexpr int kNumClipPlanes = 5;
constexpr int kMaxClippedVertices = 3 + kNumClipPlanes;

constexpr std::int64_t kSubpixels = SoftwareDepthRasterizer::kSubpixelsPerPixel;

double
millisecondsBetween(std::chrono::steady_clock::time_point start, std::chrono::steady_clock::time_point end)
{
  return std::chrono::duration<double, std::milli>(end - start).count();
}

int
threadIndex()
{
#ifdef _OPENMP
  return omp_get_thread_num();
#else
  return 0;
#endif
}

int
teamSize()
{
#ifdef _OPENMP
  return omp_get_num_threads();
#else
  return 1;
#endif
}

// Right shifts of negative values are arithmetic on every compiler we build with (and defined so from C++20 on).
static_assert((-1 >> 1) == -1, "floorToPixel needs an arithmetic right shift");
static_assert(kSubpixels == 256, "floorToPixel shifts by log2(kSubpixels)");

/** floor(value / kSubpixels) and ceil(value / kSubpixels) for either sign, without a branch. */
std::int32_t
floorToPixel(std::int32_t value)
{
  return value >> 8;
}

std::int32_t
ceilToPixel(std::int32_t value)
{
  return -((-value) >> 8);
}

/** Round half away from zero; the caller guarantees the range (the guard band). */
std::int32_t
snapToSubpixel(double pixels)
{
  const double subpixels = pixels * static_cast<double>(kSubpixels);
  return subpixels >= 0.0 ? static_cast<std::int32_t>(subpixels + 0.5) : -static_cast<std::int32_t>(0.5 - subpixels);
}

/** A polygon vertex during clipping: camera-frame position and, while it is an original vertex, its index. */
struct ClipVertex
{
  Eigen::Vector3d point_camera_m;
  int original = -1;
};

} // namespace

struct SoftwareDepthRasterizer::FrameSetup
{
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;
  int width = 0, height = 0;
  double inverse_fx = 0.0, inverse_fy = 0.0, cx_over_fx = 0.0, cy_over_fy = 0.0;
  double near_m = 0.0;
  double max_inverse_depth = 0.0; ///< 1 / near_m: fragments nearer than the near plane (snapping slop) are dropped
  int num_chunks = 1;
  std::uint16_t* object_ids = nullptr; ///< the caller's id image, or null for a depth-only render

  /** Signed distance-like value of `p` to clip plane `plane` (kClipMask's bit order), >= 0 inside. */
  double clipDistance(int plane, const Eigen::Vector3d& p) const
  {
    const double guard_px = static_cast<double>(kGuardBandPx);
    switch (plane) {
    case 0:
      return p.z() - near_m;
    case 1: // x >= -guard
      return fx * p.x() + (cx + guard_px) * p.z();
    case 2: // x <= width - 1 + guard
      return (width - 1 + guard_px - cx) * p.z() - fx * p.x();
    case 3: // y >= -guard
      return fy * p.y() + (cy + guard_px) * p.z();
    default: // y <= height - 1 + guard
      return (height - 1 + guard_px - cy) * p.z() - fy * p.y();
    }
  }

  std::uint32_t outcode(const Eigen::Vector3d& p) const
  {
    std::uint32_t code = 0;
    for (int plane = 0; plane < kNumClipPlanes; ++plane)
      if (clipDistance(plane, p) < 0.0)
        code |= 1u << plane;
    const double x = fx * p.x(), y = fy * p.y(), z = p.z();
    if (x + (cx + 1.0) * z < 0.0)
      code |= kLeftOfView;
    if ((width - cx) * z - x < 0.0)
      code |= kRightOfView;
    if (y + (cy + 1.0) * z < 0.0)
      code |= kAboveView;
    if ((height - cy) * z - y < 0.0)
      code |= kBelowView;
    return code;
  }

  /** Snapped image coordinates of a point inside every clip plane, clamped to the guard band against rounding. */
  ScreenVertex snap(const Eigen::Vector3d& p) const
  {
    const double inverse_z = 1.0 / p.z();
    const double guard_px = static_cast<double>(kGuardBandPx);
    ScreenVertex screen;
    screen.x = snapToSubpixel(std::clamp(fx * p.x() * inverse_z + cx, -guard_px, width - 1 + guard_px));
    screen.y = snapToSubpixel(std::clamp(fy * p.y() * inverse_z + cy, -guard_px, height - 1 + guard_px));
    return screen;
  }
};

SoftwareDepthRasterizer::SoftwareDepthRasterizer(int num_threads)
    : num_threads_(std::max(1, num_threads))
{
#ifndef _OPENMP
  num_threads_ = 1;
#endif
  chunk_begin_.assign(static_cast<std::size_t>(num_threads_) + 1, 0);
  kept_count_.assign(static_cast<std::size_t>(num_threads_), 0);
  clip_count_.assign(static_cast<std::size_t>(num_threads_), 0);
  chunk_row_min_.assign(static_cast<std::size_t>(num_threads_), 0);
  chunk_row_max_.assign(static_cast<std::size_t>(num_threads_), 0);
  band_row_begin_.assign(static_cast<std::size_t>(num_threads_) + 1, 0);
}

void
SoftwareDepthRasterizer::setModels(const TriangleMesh* meshes, std::size_t num_meshes)
{
  std::size_t num_vertices = 0, num_triangles = 0;
  for (std::size_t k = 0; k < num_meshes; ++k) {
    num_vertices += meshes[k].vertices_model_m.size();
    num_triangles += meshes[k].triangles.size();
  }
  vertices_model_m_.clear();
  vertices_model_m_.reserve(num_vertices);
  triangles_.clear();
  triangles_.reserve(num_triangles);
  triangle_object_.clear();
  triangle_object_.reserve(num_triangles);
  objects_.assign(num_meshes, ObjectRange());
  for (std::size_t k = 0; k < num_meshes; ++k) {
    const TriangleMesh& mesh = meshes[k];
    ObjectRange& object = objects_[k];
    object.vertex_begin = static_cast<int>(vertices_model_m_.size());
    object.triangle_begin = static_cast<int>(triangles_.size());
    vertices_model_m_.insert(vertices_model_m_.end(), mesh.vertices_model_m.begin(), mesh.vertices_model_m.end());
    for (const Eigen::Vector3i& triangle : mesh.triangles)
      triangles_.push_back(triangle + Eigen::Vector3i::Constant(object.vertex_begin));
    triangle_object_.insert(triangle_object_.end(), mesh.triangles.size(), static_cast<std::uint16_t>(k));
    object.vertex_end = static_cast<int>(vertices_model_m_.size());
    object.triangle_end = static_cast<int>(triangles_.size());
    Eigen::Vector3f min_m, max_m;
    mesh.bounds(min_m, max_m);
    for (int corner = 0; corner < 8; ++corner)
      object.bbox_corners_model_m[static_cast<std::size_t>(corner)] =
          Eigen::Vector3f((corner & 1) ? max_m.x() : min_m.x(), (corner & 2) ? max_m.y() : min_m.y(),
                          (corner & 4) ? max_m.z() : min_m.z());
  }
  // Each triangle's plane n . p = d in its object's frame, in double from the float vertices (their differences are
  // exact in double): render() only rotates it. A triangle without area gets n = 0 and is never drawn.
  planes_model_.resize(triangles_.size());
  for (std::size_t t = 0; t < triangles_.size(); ++t) {
    const Eigen::Vector3d v0 = vertices_model_m_[static_cast<std::size_t>(triangles_[t][0])].cast<double>();
    const Eigen::Vector3d v1 = vertices_model_m_[static_cast<std::size_t>(triangles_[t][1])].cast<double>();
    const Eigen::Vector3d v2 = vertices_model_m_[static_cast<std::size_t>(triangles_[t][2])].cast<double>();
    const Eigen::Vector3d normal_model = (v1 - v0).cross(v2 - v0);
    planes_model_[t] << normal_model, normal_model.dot(v0);
  }
  transforms_.assign(num_meshes, ObjectTransform());
  screen_vertices_.assign(vertices_model_m_.size(), ScreenVertex());
  records_.assign(triangles_.size(), TriangleRecord());
}

void
SoftwareDepthRasterizer::setIntrinsics(const CameraIntrinsics& intrinsics)
{
  intrinsics_ = intrinsics;
  inverse_depth_.assign(static_cast<std::size_t>(intrinsics.width) * static_cast<std::size_t>(intrinsics.height), 0.0);
}

void
SoftwareDepthRasterizer::transformVertices(const FrameSetup& setup, int begin, int end)
{
  for (std::size_t k = 0; k < objects_.size(); ++k) {
    const ObjectTransform& transform = transforms_[k];
    const int object_begin = std::max(begin, objects_[k].vertex_begin);
    const int object_end = std::min(end, objects_[k].vertex_end);
    if (!transform.in_view || object_begin >= object_end)
      continue;
    if (!transform.clipping_possible) {
      for (int i = object_begin; i < object_end; ++i) {
        ScreenVertex& screen = screen_vertices_[static_cast<std::size_t>(i)];
        screen = setup.snap(transform.cameraPoint(vertices_model_m_[static_cast<std::size_t>(i)]));
        screen.code = 0;
      }
      continue;
    }
    for (int i = object_begin; i < object_end; ++i) {
      const Eigen::Vector3d p = transform.cameraPoint(vertices_model_m_[static_cast<std::size_t>(i)]);
      ScreenVertex& screen = screen_vertices_[static_cast<std::size_t>(i)];
      const std::uint32_t code = setup.outcode(p);
      if (!(code & kClipMask))
        screen = setup.snap(p);
      screen.code = code;
    }
  }
}

namespace {

/** An edge function E(p) = (q - p0) x (p - p0) stepped over pixel centres, biased so that "covered" is E >= 0. */
struct EdgeStepper
{
  std::int64_t at_row_start = 0;
  std::int64_t step_u = 0;
  std::int64_t step_v = 0;
};

EdgeStepper
makeEdge(const SoftwareDepthRasterizer::ScreenVertex& from, const SoftwareDepthRasterizer::ScreenVertex& to,
         std::int32_t u_begin, std::int32_t v_begin)
{
  const std::int64_t dx = static_cast<std::int64_t>(to.x) - from.x;
  const std::int64_t dy = static_cast<std::int64_t>(to.y) - from.y;
  // Inside (for the orientation the caller ensures) is E > 0, and the inward normal is (-dy, dx). A centre exactly on
  // the edge is covered by OpenGL's top-left rule, which Mesa applies in GL window coordinates (y up): in our y-down
  // image that is a left edge (inside to its right: dy < 0) or a horizontal edge with the inside above it (dx < 0).
  // Measured against the VTK backend (test_software_renderer, EdgesThroughPixelCentres...). E is an integer, so
  // "E > 0" is "E - 1 >= 0".
  const bool top_left = dy < 0 || (dy == 0 && dx < 0);
  EdgeStepper edge;
  edge.at_row_start = dx * (static_cast<std::int64_t>(v_begin) * kSubpixels - from.y) -
                      dy * (static_cast<std::int64_t>(u_begin) * kSubpixels - from.x) - (top_left ? 0 : 1);
  edge.step_u = -dy * kSubpixels;
  edge.step_v = dx * kSubpixels;
  return edge;
}

/** Orients (a, b, c) counter-clockwise in the y-down image (both faces are drawn); false for zero snapped area. */
bool
orient(const SoftwareDepthRasterizer::ScreenVertex& a, SoftwareDepthRasterizer::ScreenVertex& b,
       SoftwareDepthRasterizer::ScreenVertex& c)
{
  const std::int64_t doubled_area = (static_cast<std::int64_t>(b.x) - a.x) * (static_cast<std::int64_t>(c.y) - a.y) -
                                    (static_cast<std::int64_t>(b.y) - a.y) * (static_cast<std::int64_t>(c.x) - a.x);
  if (doubled_area < 0)
    std::swap(b, c);
  return doubled_area != 0;
}

/** Exactly the coverage rasterizeTriangle() applies, at one pixel centre. Reversing a triangle's orientation negates
 * its edge functions and its edge directions, so the sign of the area is multiplied in instead of swapping vertices.
 * Zero area gives false. */
bool
coversCentre(const SoftwareDepthRasterizer::ScreenVertex& a, const SoftwareDepthRasterizer::ScreenVertex& b,
             const SoftwareDepthRasterizer::ScreenVertex& c, std::int32_t u, std::int32_t v)
{
  const std::int64_t x = static_cast<std::int64_t>(u) * kSubpixels, y = static_cast<std::int64_t>(v) * kSubpixels;
  const std::int64_t doubled_area = (static_cast<std::int64_t>(b.x) - a.x) * (static_cast<std::int64_t>(c.y) - a.y) -
                                    (static_cast<std::int64_t>(b.y) - a.y) * (static_cast<std::int64_t>(c.x) - a.x);
  const std::int64_t sign = (doubled_area > 0) - (doubled_area < 0);
  auto inside = [&](const SoftwareDepthRasterizer::ScreenVertex& from,
                    const SoftwareDepthRasterizer::ScreenVertex& to) {
    const std::int64_t dx = sign * (static_cast<std::int64_t>(to.x) - from.x);
    const std::int64_t dy = sign * (static_cast<std::int64_t>(to.y) - from.y);
    const std::int64_t edge = dx * (y - from.y) - dy * (x - from.x);
    const bool top_left = (dy < 0) | ((dy == 0) & (dx < 0)); // as in makeEdge()
    return edge - (top_left ? 0 : 1) >= 0;
  };
  return inside(a, b) & inside(b, c) & inside(c, a);
}

/** The depth test of one fragment of `object` at a pixel whose kept 1/z is `kept_inverse_depth`: the largest 1/z (the
 * nearest surface) wins, and fragments nearer than the near plane are dropped. With ids, the winner's object is stored
 * at object_ids[index], and an exact tie between two objects' surfaces goes to the lower index, so that the id does not
 * depend on the order in which the bands' threads meet the triangles; a tie cannot change the depth. */
template <bool kWriteIds>
inline void
depthTest(double inverse_depth, double max_inverse_depth, std::uint16_t object, double& kept_inverse_depth,
          std::uint16_t* object_ids, std::size_t index)
{
  if constexpr (!kWriteIds) {
    if (inverse_depth > kept_inverse_depth && inverse_depth <= max_inverse_depth)
      kept_inverse_depth = inverse_depth;
    return;
  }
  if (!(inverse_depth <= max_inverse_depth))
    return;
  if (inverse_depth > kept_inverse_depth) {
    kept_inverse_depth = inverse_depth;
    object_ids[index] = object;
  } else if (inverse_depth == kept_inverse_depth && kept_inverse_depth > 0.0 && object < object_ids[index]) {
    object_ids[index] = object;
  }
}

/** First k in [0, last_k] with value + step k >= 0 (step > 0, value < 0), or last_k + 1 if none. The estimate in
 * double (inverse_step = 1 / step) is off by at most one; the integer checks make the answer exact. */
std::int64_t
firstNonNegative(std::int64_t value, std::int64_t step, double inverse_step, std::int64_t last_k)
{
  const double estimate = static_cast<double>(-value) * inverse_step;
  if (estimate > static_cast<double>(last_k) + 1.0)
    return last_k + 1;
  std::int64_t k = static_cast<std::int64_t>(estimate);
  while (value + step * k < 0)
    ++k;
  while (k > 0 && value + step * (k - 1) >= 0)
    --k;
  return k;
}

/** Last k in [0, last_k] with value + step k >= 0 (step < 0, value >= 0). */
std::int64_t
lastNonNegative(std::int64_t value, std::int64_t step, double inverse_step, std::int64_t last_k)
{
  const double estimate = static_cast<double>(value) * -inverse_step;
  if (estimate >= static_cast<double>(last_k))
    return last_k;
  std::int64_t k = static_cast<std::int64_t>(estimate);
  while (k > 0 && value + step * k < 0)
    --k;
  while (k < last_k && value + step * (k + 1) >= 0)
    ++k;
  return k;
}

} // namespace

void
SoftwareDepthRasterizer::cullTriangles(const FrameSetup& setup, int chunk)
{
  const int begin = chunk_begin_[static_cast<std::size_t>(chunk)];
  const int end = chunk_begin_[static_cast<std::size_t>(chunk) + 1];
  int kept_end = begin, clip_begin = end;
  int row_min = setup.height, row_max = -1;
  const ScreenVertex* screen = screen_vertices_.data();
  for (std::size_t k = 0; k < objects_.size(); ++k) {
    // The triangles of objects out of view are skipped: their vertices were not transformed.
    const int object_begin = std::max(begin, objects_[k].triangle_begin);
    const int object_end = std::min(end, objects_[k].triangle_end);
    if (!transforms_[k].in_view)
      continue;
    for (int t = object_begin; t < object_end; ++t) {
      const Eigen::Vector3i& triangle = triangles_[static_cast<std::size_t>(t)];
      const ScreenVertex& a = screen[triangle[0]];
      const ScreenVertex& b = screen[triangle[1]];
      const ScreenVertex& c = screen[triangle[2]];
      if (a.code & b.code & c.code & kRejectMask)
        continue;
      if ((a.code | b.code | c.code) & kClipMask) {
        records_[static_cast<std::size_t>(--clip_begin)].triangle = t;
        row_min = 0;
        row_max = setup.height - 1;
        continue;
      }
      // The pixel centres inside the snapped bounding box: most triangles of a dense mesh hold none, and most of the
      // rest hold one, which is decided here, so that only triangles that do cover it reach the drawing phase (which
      // then needs no edge functions for them). Measured: branching here is faster than computing the decision without
      // branches, even though the outcome for small triangles is a coin toss.
      const std::int32_t u_begin = std::max(0, ceilToPixel(std::min({a.x, b.x, c.x})));
      const std::int32_t u_last = std::min(setup.width - 1, floorToPixel(std::max({a.x, b.x, c.x})));
      if (u_begin > u_last)
        continue;
      const std::int32_t v_begin = std::max(0, ceilToPixel(std::min({a.y, b.y, c.y})));
      const std::int32_t v_last = std::min(setup.height - 1, floorToPixel(std::max({a.y, b.y, c.y})));
      if (v_begin > v_last)
        continue;
      if (u_begin == u_last && v_begin == v_last && !coversCentre(a, b, c, u_begin, v_begin))
        continue;
      TriangleRecord& record = records_[static_cast<std::size_t>(kept_end++)];
      record.triangle = t;
      record.u_begin = static_cast<std::int16_t>(u_begin);
      record.u_last = static_cast<std::int16_t>(u_last);
      record.v_begin = static_cast<std::int16_t>(v_begin);
      record.v_last = static_cast<std::int16_t>(v_last);
      row_min = std::min(row_min, v_begin);
      row_max = std::max(row_max, v_last);
    }
  }
  kept_count_[static_cast<std::size_t>(chunk)] = kept_end - begin;
  clip_count_[static_cast<std::size_t>(chunk)] = end - clip_begin;
  chunk_row_min_[static_cast<std::size_t>(chunk)] = row_min;
  chunk_row_max_[static_cast<std::size_t>(chunk)] = row_max;
}

bool
SoftwareDepthRasterizer::inverseDepthPlane(const FrameSetup& setup, const ObjectTransform& transform, int triangle,
                                           InverseDepthPlane& plane) const
{
  // On the plane n . p = d (camera frame), the point on the ray ((u - cx) / fx, (v - cy) / fy, 1) z has
  // 1/z = (n_x (u - cx) / fx + n_y (v - cy) / fy + n_z) / d: affine in (u, v), exact for any planar triangle.
  const Eigen::Vector4d& plane_model = planes_model_[static_cast<std::size_t>(triangle)];
  const Eigen::Vector3d normal_camera = transform.rotation * plane_model.head<3>();
  // n_camera . (R p + t) = n_model . p + n_camera . t
  const double offset = plane_model.w() + normal_camera.dot(transform.translation_m);
  if (!(std::abs(offset) > 0.0) || !std::isfinite(offset))
    return false;
  const double inverse_offset = 1.0 / offset;
  plane.a = normal_camera.x() * setup.inverse_fx * inverse_offset;
  plane.b = normal_camera.y() * setup.inverse_fy * inverse_offset;
  plane.c = (normal_camera.z() - normal_camera.x() * setup.cx_over_fx - normal_camera.y() * setup.cy_over_fy) *
            inverse_offset;
  return std::isfinite(plane.a) && std::isfinite(plane.b) && std::isfinite(plane.c);
}

template <bool kWriteIds>
void
SoftwareDepthRasterizer::rasterizeTriangle(const FrameSetup& setup, ScreenVertex a, ScreenVertex b, ScreenVertex c,
                                           const InverseDepthPlane& plane, std::uint16_t object, int band_row_begin,
                                           int band_row_end)
{
  if (!orient(a, b, c))
    return;
  const std::int32_t u_begin = std::max(0, ceilToPixel(std::min({a.x, b.x, c.x})));
  const std::int32_t u_last = std::min(setup.width - 1, floorToPixel(std::max({a.x, b.x, c.x})));
  const std::int32_t v_begin = std::max(band_row_begin, ceilToPixel(std::min({a.y, b.y, c.y})));
  const std::int32_t v_last = std::min(band_row_end - 1, floorToPixel(std::max({a.y, b.y, c.y})));
  if (u_begin > u_last || v_begin > v_last)
    return;

  EdgeStepper edges[3] = {makeEdge(a, b, u_begin, v_begin), makeEdge(b, c, u_begin, v_begin),
                          makeEdge(c, a, u_begin, v_begin)};
  const double max_inverse_depth = setup.max_inverse_depth;
  const std::int64_t last_k = u_last - u_begin;
  // Narrow triangles test every centre of their box; wider ones solve each row's covered span from the edge
  // functions (exactly, in integers) and then run a loop with no coverage test.
  const bool solve_spans = last_k >= 8;
  double inverse_steps[3] = {0.0, 0.0, 0.0};
  if (solve_spans)
    for (int e = 0; e < 3; ++e)
      inverse_steps[e] = edges[e].step_u != 0 ? 1.0 / static_cast<double>(edges[e].step_u) : 0.0;
  for (std::int32_t v = v_begin; v <= v_last; ++v) {
    double* row = inverse_depth_.data() + static_cast<std::size_t>(v) * static_cast<std::size_t>(setup.width);
    std::uint16_t* id_row =
        kWriteIds ? setup.object_ids + static_cast<std::size_t>(v) * static_cast<std::size_t>(setup.width) : nullptr;
    const double row_inverse_depth = plane.b * v + plane.c;
    if (solve_spans) {
      std::int64_t k_begin = 0, k_last = last_k;
      for (int e = 0; e < 3; ++e) {
        const EdgeStepper& edge = edges[e];
        const std::int64_t value = edge.at_row_start;
        if (edge.step_u > 0) {
          if (value < 0)
            k_begin = std::max(k_begin, firstNonNegative(value, edge.step_u, inverse_steps[e], last_k));
        } else if (edge.step_u < 0) {
          k_last = value < 0 ? -1 : std::min(k_last, lastNonNegative(value, edge.step_u, inverse_steps[e], last_k));
        } else if (value < 0) {
          k_last = -1;
        }
      }
      const std::int32_t u_end = u_begin + static_cast<std::int32_t>(k_last) + 1;
      for (std::int32_t u = u_begin + static_cast<std::int32_t>(k_begin); u < u_end; ++u) {
        const double inverse_depth = plane.a * u + row_inverse_depth;
        depthTest<kWriteIds>(inverse_depth, max_inverse_depth, object, row[u], id_row, u);
      }
    } else {
      std::int64_t e_ab = edges[0].at_row_start, e_bc = edges[1].at_row_start, e_ca = edges[2].at_row_start;
      for (std::int32_t u = u_begin; u <= u_last; ++u) {
        if ((e_ab | e_bc | e_ca) >= 0) {
          const double inverse_depth = plane.a * u + row_inverse_depth;
          depthTest<kWriteIds>(inverse_depth, max_inverse_depth, object, row[u], id_row, u);
        }
        e_ab += edges[0].step_u;
        e_bc += edges[1].step_u;
        e_ca += edges[2].step_u;
      }
    }
    for (EdgeStepper& edge : edges)
      edge.at_row_start += edge.step_v;
  }
}

template <bool kWriteIds>
void
SoftwareDepthRasterizer::clipAndRasterize(const FrameSetup& setup, int triangle, std::uint16_t object,
                                          int band_row_begin, int band_row_end)
{
  const ObjectTransform& transform = transforms_[object];
  const Eigen::Vector3i& indices = triangles_[static_cast<std::size_t>(triangle)];
  std::uint32_t any_code = 0;
  ClipVertex polygons[2][kMaxClippedVertices];
  int num_vertices = 3;
  for (int k = 0; k < 3; ++k) {
    const int index = indices[k];
    polygons[0][k].point_camera_m = transform.cameraPoint(vertices_model_m_[static_cast<std::size_t>(index)]);
    polygons[0][k].original = index;
    any_code |= screen_vertices_[static_cast<std::size_t>(index)].code;
  }
  int current = 0;
  for (int clip_plane = 0; clip_plane < kNumClipPlanes; ++clip_plane) {
    if (!(any_code & (1u << clip_plane)))
      continue;
    const ClipVertex* in = polygons[current];
    ClipVertex* out = polygons[1 - current];
    int num_out = 0;
    for (int i = 0; i < num_vertices; ++i) {
      const ClipVertex& from = in[i];
      const ClipVertex& to = in[(i + 1) % num_vertices];
      const double from_distance = setup.clipDistance(clip_plane, from.point_camera_m);
      const double to_distance = setup.clipDistance(clip_plane, to.point_camera_m);
      const bool from_inside = from_distance >= 0.0;
      if (from_inside)
        out[num_out++] = from;
      if (from_inside != (to_distance >= 0.0)) {
        // Always from the inside endpoint, so that the neighbour sharing this edge (which walks it the other way)
        // computes the bit-identical point and the clipped edges still meet without a crack.
        const ClipVertex& inside = from_inside ? from : to;
        const ClipVertex& outside = from_inside ? to : from;
        const double inside_distance = from_inside ? from_distance : to_distance;
        const double outside_distance = from_inside ? to_distance : from_distance;
        ClipVertex& crossing = out[num_out++];
        crossing.point_camera_m = inside.point_camera_m + (outside.point_camera_m - inside.point_camera_m) *
                                                              (inside_distance / (inside_distance - outside_distance));
        crossing.original = -1;
      }
    }
    num_vertices = num_out;
    current = 1 - current;
    if (num_vertices < 3)
      return;
  }

  ScreenVertex screen[kMaxClippedVertices];
  for (int i = 0; i < num_vertices; ++i) {
    const ClipVertex& vertex = polygons[current][i];
    // An original vertex that survived every plane was snapped in the transform phase; reusing that keeps the edges
    // shared with unclipped neighbours identical.
    if (vertex.original >= 0)
      screen[i] = screen_vertices_[static_cast<std::size_t>(vertex.original)];
    else
      screen[i] = setup.snap(vertex.point_camera_m);
  }
  InverseDepthPlane plane;
  if (!inverseDepthPlane(setup, transform, triangle, plane))
    return;
  for (int i = 1; i + 1 < num_vertices; ++i)
    rasterizeTriangle<kWriteIds>(setup, screen[0], screen[i], screen[i + 1], plane, object, band_row_begin,
                                 band_row_end);
}

void
SoftwareDepthRasterizer::splitIntoBands(const FrameSetup& setup)
{
  // Equal rows of the part of the image the kept triangles touch, so that an object in one corner still keeps every
  // thread busy; the first and last bands also own the untouched rows (cleared and converted only).
  int row_min = setup.height, row_max = -1;
  for (int chunk = 0; chunk < setup.num_chunks; ++chunk) {
    row_min = std::min(row_min, chunk_row_min_[static_cast<std::size_t>(chunk)]);
    row_max = std::max(row_max, chunk_row_max_[static_cast<std::size_t>(chunk)]);
  }
  if (row_max < row_min) {
    row_min = 0;
    row_max = setup.height - 1;
  }
  const long long active_rows = row_max - row_min + 1;
  for (int band = 0; band <= setup.num_chunks; ++band)
    band_row_begin_[static_cast<std::size_t>(band)] = row_min + static_cast<int>(active_rows * band / setup.num_chunks);
  band_row_begin_[0] = 0;
  band_row_begin_[static_cast<std::size_t>(setup.num_chunks)] = setup.height;
}

template <bool kWriteIds>
void
SoftwareDepthRasterizer::drawBand(const FrameSetup& setup, int band_row_begin, int band_row_end)
{
  if (band_row_begin >= band_row_end)
    return;
  const std::size_t width = static_cast<std::size_t>(setup.width);
  std::fill(inverse_depth_.begin() + static_cast<std::ptrdiff_t>(band_row_begin * width),
            inverse_depth_.begin() + static_cast<std::ptrdiff_t>(band_row_end * width), 0.0);
  if (kWriteIds)
    std::fill(setup.object_ids + band_row_begin * width, setup.object_ids + band_row_end * width, ObjectIdImage::kNone);
  for (int chunk = 0; chunk < setup.num_chunks; ++chunk) {
    const int begin = chunk_begin_[static_cast<std::size_t>(chunk)];
    const int kept_end = begin + kept_count_[static_cast<std::size_t>(chunk)];
    for (int r = begin; r < kept_end; ++r) {
      const TriangleRecord& record = records_[static_cast<std::size_t>(r)];
      if (record.v_last < band_row_begin || record.v_begin >= band_row_end)
        continue;
      // A depth-only render holds one object; the per-triangle object is looked up only when ids are written.
      const std::uint16_t object = kWriteIds ? triangle_object_[static_cast<std::size_t>(record.triangle)] : 0;
      // Most triangles of a dense mesh reaching here cover a pixel, so the plane is computed before any coverage test.
      InverseDepthPlane plane;
      if (!inverseDepthPlane(setup, transforms_[object], record.triangle, plane))
        continue;
      if (record.u_begin == record.u_last && record.v_begin == record.v_last) {
        // Covered, as the culling phase checked: only the depth test is left.
        const double inverse_depth = plane.a * record.u_begin + (plane.b * record.v_begin + plane.c);
        const std::size_t pixel = static_cast<std::size_t>(record.v_begin) * width + record.u_begin;
        depthTest<kWriteIds>(inverse_depth, setup.max_inverse_depth, object, inverse_depth_[pixel], setup.object_ids,
                             pixel);
        continue;
      }
      const Eigen::Vector3i& indices = triangles_[static_cast<std::size_t>(record.triangle)];
      rasterizeTriangle<kWriteIds>(setup, screen_vertices_[static_cast<std::size_t>(indices[0])],
                                   screen_vertices_[static_cast<std::size_t>(indices[1])],
                                   screen_vertices_[static_cast<std::size_t>(indices[2])], plane, object,
                                   band_row_begin, band_row_end);
    }
    const int end = chunk_begin_[static_cast<std::size_t>(chunk) + 1];
    for (int r = end - clip_count_[static_cast<std::size_t>(chunk)]; r < end; ++r) {
      const int triangle = records_[static_cast<std::size_t>(r)].triangle;
      clipAndRasterize<kWriteIds>(setup, triangle, kWriteIds ? triangle_object_[static_cast<std::size_t>(triangle)] : 0,
                                  band_row_begin, band_row_end);
    }
  }
}

void
SoftwareDepthRasterizer::convertBand(float* depth_m, int band_row_begin, int band_row_end) const
{
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::size_t begin = static_cast<std::size_t>(band_row_begin) * static_cast<std::size_t>(intrinsics_.width);
  const std::size_t end = static_cast<std::size_t>(band_row_end) * static_cast<std::size_t>(intrinsics_.width);
  for (std::size_t i = begin; i < end; ++i) {
    const double inverse_depth = inverse_depth_[i];
    depth_m[i] = inverse_depth > 0.0 ? static_cast<float>(1.0 / inverse_depth) : nan;
  }
}

void
SoftwareDepthRasterizer::render(const Eigen::Isometry3d* camera_from_objects, double near_m, float* depth_m,
                                std::uint16_t* object_ids, double& rasterize_ms, double& convert_ms)
{
  FrameSetup setup;
  setup.fx = intrinsics_.fx;
  setup.fy = intrinsics_.fy;
  setup.cx = intrinsics_.cx;
  setup.cy = intrinsics_.cy;
  setup.width = intrinsics_.width;
  setup.height = intrinsics_.height;
  setup.inverse_fx = 1.0 / intrinsics_.fx;
  setup.inverse_fy = 1.0 / intrinsics_.fy;
  setup.cx_over_fx = intrinsics_.cx / intrinsics_.fx;
  setup.cy_over_fy = intrinsics_.cy / intrinsics_.fy;
  setup.near_m = near_m;
  setup.max_inverse_depth = 1.0 / near_m;
  setup.object_ids = object_ids;
  for (std::size_t k = 0; k < objects_.size(); ++k) {
    ObjectTransform& transform = transforms_[k];
    transform.rotation = camera_from_objects[k].linear();
    transform.translation_m = camera_from_objects[k].translation();
    std::uint32_t all_corners = ~0u, any_corner = 0;
    for (const Eigen::Vector3f& corner : objects_[k].bbox_corners_model_m) {
      const std::uint32_t code = setup.outcode(transform.cameraPoint(corner));
      all_corners &= code;
      any_corner |= code;
    }
    transform.clipping_possible = (any_corner & kClipMask) != 0;
    // Every vertex lies in the box's convex hull, so the box beyond one half-space of kRejectMask is every triangle
    // rejected by the culling phase: skipping the object changes no pixel.
    transform.in_view = (all_corners & kRejectMask) == 0;
  }

  const long long num_vertices = static_cast<long long>(vertices_model_m_.size());
  const int num_triangles = static_cast<int>(triangles_.size());
  const auto start = std::chrono::steady_clock::now();
  auto rasterized = start;
  // At most the threads the buffers were sized for, and no more than the caller's OpenMP setting now (the tracker's
  // TrackerOptions::num_threads lowers it for a frame).
#ifdef _OPENMP
  const int team_threads = std::max(1, std::min(num_threads_, omp_get_max_threads()));
#endif
  PCL_CAD_TRACKING_OMP(omp parallel num_threads(team_threads))
  {
    const int thread = threadIndex();
    // The team may be smaller than asked for (e.g. when called from inside another parallel region).
    PCL_CAD_TRACKING_OMP(omp single)
    {
      setup.num_chunks = teamSize();
      for (int chunk = 0; chunk <= setup.num_chunks; ++chunk)
        chunk_begin_[static_cast<std::size_t>(chunk)] =
            static_cast<int>(static_cast<long long>(num_triangles) * chunk / setup.num_chunks);
    }
    const long long team = setup.num_chunks;
    transformVertices(setup, static_cast<int>(num_vertices * thread / team),
                      static_cast<int>(num_vertices * (thread + 1) / team));
    PCL_CAD_TRACKING_OMP(omp barrier)
    cullTriangles(setup, thread);
    PCL_CAD_TRACKING_OMP(omp barrier)
    PCL_CAD_TRACKING_OMP(omp single)
    splitIntoBands(setup);
    if (setup.object_ids != nullptr)
      drawBand<true>(setup, band_row_begin_[static_cast<std::size_t>(thread)],
                     band_row_begin_[static_cast<std::size_t>(thread) + 1]);
    else
      drawBand<false>(setup, band_row_begin_[static_cast<std::size_t>(thread)],
                      band_row_begin_[static_cast<std::size_t>(thread) + 1]);
    PCL_CAD_TRACKING_OMP(omp barrier)
    PCL_CAD_TRACKING_OMP(omp master)
    rasterized = std::chrono::steady_clock::now();
    convertBand(depth_m, band_row_begin_[static_cast<std::size_t>(thread)],
                band_row_begin_[static_cast<std::size_t>(thread) + 1]);
  }
  const auto end = std::chrono::steady_clock::now();
  rasterize_ms = millisecondsBetween(start, rasterized);
  convert_ms = millisecondsBetween(rasterized, end);
}

} // namespace detail
} // namespace cad_tracking
} // namespace pcl
