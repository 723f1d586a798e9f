#include <pcl/cad_tracking/depth/depth_pyramid.h>
#include <pcl/cad_tracking/registration/fused_projective_icp.h>
#include <pcl/cad_tracking/registration/impl/projective_icp_steps.hpp>
#include <pcl/cad_tracking/registration/transformation_estimation_point_to_plane_cholesky.h>
#include <pcl/cad_tracking/registration/impl/transformation_estimation_point_to_plane_cholesky.hpp>

#include "normal_angle_test.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>

namespace pcl {
namespace cad_tracking {

namespace {

constexpr double kPi = 3.14159265358979323846;

/** Valid source points per parallel chunk: enough to amortize a chunk's set-up, few enough that a coarse level
 * still splits across the threads (level 2 of a VGA frame has a few thousand). */
constexpr std::size_t kPointsPerChunk = 512;

using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

// Four pairs per step in double lanes; GCC and Clang lower the lanes to AVX registers in the AVX2 clone and to pairs
// of SSE2 registers in the default one, which the loader picks at run time (an ifunc).
typedef double Lanes __attribute__((vector_size(32)));
typedef long long LaneMask __attribute__((vector_size(32)));

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define PCL_CAD_TRACKING_AVX2_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define PCL_CAD_TRACKING_AVX2_CLONES
#endif

/** Adds the pairs [0, count) to the upper triangle `a` (column-major) and to `b`: w r r^T and w r residual for the
 * row r = [s x n, n]. Tukey: w = (1 - u^2)^2 for u = residual / bound inside the bound, 0 outside; least squares:
 * w = 1 (and the products are the same as without a weight). The products are those of
 * TransformationEstimationPointToPlaneCholesky; only the order of the sums differs (four lanes, then the lanes). */
template <bool kTukey>
inline __attribute__((always_inline)) void
accumulatePairsBody(const float* sx, const float* sy, const float* sz, const float* nx, const float* ny,
                    const float* nz, const double* residual_m, std::size_t count, double tukey_bound_m, double* a,
                    double* b)
{
  const Lanes zero = {0.0, 0.0, 0.0, 0.0};
  Lanes lanes_a[21];
  Lanes lanes_b[6];
  for (Lanes& lane : lanes_a)
    lane = zero;
  for (Lanes& lane : lanes_b)
    lane = zero;
  std::size_t k = 0;
  for (; k + 4 <= count; k += 4) {
    const Lanes s0 = {sx[k], sx[k + 1], sx[k + 2], sx[k + 3]};
    const Lanes s1 = {sy[k], sy[k + 1], sy[k + 2], sy[k + 3]};
    const Lanes s2 = {sz[k], sz[k + 1], sz[k + 2], sz[k + 3]};
    const Lanes n0 = {nx[k], nx[k + 1], nx[k + 2], nx[k + 3]};
    const Lanes n1 = {ny[k], ny[k + 1], ny[k + 2], ny[k + 3]};
    const Lanes n2 = {nz[k], nz[k + 1], nz[k + 2], nz[k + 3]};
    const Lanes residual = {residual_m[k], residual_m[k + 1], residual_m[k + 2], residual_m[k + 3]};
    const Lanes row[6] = {s1 * n2 - s2 * n1, s2 * n0 - s0 * n2, s0 * n1 - s1 * n0, n0, n1, n2};
    Lanes weight = zero + 1.0;
    if (kTukey) {
      const Lanes ratio = residual / tukey_bound_m;
      const Lanes one_minus = 1.0 - ratio * ratio;
      const LaneMask inside = (ratio < 1.0) & (ratio > -1.0);
      weight = inside ? one_minus * one_minus : zero;
    }
    int index = 0;
    for (int col = 0; col < 6; ++col) {
      const Lanes weighted = kTukey ? weight * row[col] : row[col];
      for (int r = 0; r <= col; ++r)
        lanes_a[index++] += weighted * row[r];
    }
    const Lanes weighted_residual = kTukey ? weight * residual : residual;
    for (int r = 0; r < 6; ++r)
      lanes_b[r] += row[r] * weighted_residual;
  }
  double tail_a[21] = {};
  double tail_b[6] = {};
  for (; k < count; ++k) {
    const double s0 = sx[k], s1 = sy[k], s2 = sz[k], n0 = nx[k], n1 = ny[k], n2 = nz[k];
    const double row[6] = {s1 * n2 - s2 * n1, s2 * n0 - s0 * n2, s0 * n1 - s1 * n0, n0, n1, n2};
    double weight = 1.0;
    if (kTukey) {
      const double ratio = residual_m[k] / tukey_bound_m;
      weight = std::abs(ratio) < 1.0 ? (1.0 - ratio * ratio) * (1.0 - ratio * ratio) : 0.0;
    }
    int index = 0;
    for (int col = 0; col < 6; ++col) {
      const double weighted = kTukey ? weight * row[col] : row[col];
      for (int r = 0; r <= col; ++r)
        tail_a[index++] += weighted * row[r];
    }
    const double weighted_residual = kTukey ? weight * residual_m[k] : residual_m[k];
    for (int r = 0; r < 6; ++r)
      tail_b[r] += row[r] * weighted_residual;
  }
  for (int i = 0; i < 21; ++i)
    a[i] += ((lanes_a[i][0] + lanes_a[i][1]) + (lanes_a[i][2] + lanes_a[i][3])) + tail_a[i];
  for (int i = 0; i < 6; ++i)
    b[i] += ((lanes_b[i][0] + lanes_b[i][1]) + (lanes_b[i][2] + lanes_b[i][3])) + tail_b[i];
}

PCL_CAD_TRACKING_AVX2_CLONES void
accumulateLeastSquares(const float* sx, const float* sy, const float* sz, const float* nx, const float* ny,
                       const float* nz, const double* residual_m, std::size_t count, double* a, double* b)
{
  accumulatePairsBody<false>(sx, sy, sz, nx, ny, nz, residual_m, count, 1.0, a, b);
}

PCL_CAD_TRACKING_AVX2_CLONES void
accumulateTukeyWeighted(const float* sx, const float* sy, const float* sz, const float* nx, const float* ny,
                        const float* nz, const double* residual_m, std::size_t count, double tukey_bound_m, double* a,
                        double* b)
{
  accumulatePairsBody<true>(sx, sy, sz, nx, ny, nz, residual_m, count, tukey_bound_m, a, b);
}

/** The branch-free half of the association, vectorizable: moves `count` source points by the estimate `m` (the first
 * three rows of a 4x4, row-major, float, with pcl::transformPointCloudWithNormals' operation order) into (sx, sy, sz)
 * and writes the index of the target pixel each projects to, or -1: for a non-finite point, one behind the camera or
 * one outside the image. The projection is CorrespondenceEstimationProjective's (double, nearest pixel centre), so
 * both paths pick the same pixels. */
PCL_CAD_TRACKING_AVX2_CLONES void
projectRow(const float* px, const float* py, const float* pz, std::size_t count, const float* m, double fx, double fy,
           double cx, double cy, double width, double height, float* sx, float* sy, float* sz,
           std::int32_t* target_index)
{
  constexpr float kMaxFloat = std::numeric_limits<float>::max();
#ifdef _OPENMP
#pragma omp simd
#endif
  for (std::size_t k = 0; k < count; ++k) {
    const float x = px[k], y = py[k], z = pz[k];
    const float s0 = m[0] * x + (m[1] * y + (m[2] * z + m[3]));
    const float s1 = m[4] * x + (m[5] * y + (m[6] * z + m[7]));
    const float s2 = m[8] * x + (m[9] * y + (m[10] * z + m[11]));
    sx[k] = s0;
    sy[k] = s1;
    sz[k] = s2;
    // |value| <= max is false for NaN and for infinities: std::isfinite, in a form that vectorizes.
    // Bitwise & rather than &&: no branches, so that the loop vectorizes.
    const bool finite = (std::abs(x) <= kMaxFloat) & (std::abs(y) <= kMaxFloat) & (std::abs(z) <= kMaxFloat) &
                        (std::abs(s0) <= kMaxFloat) & (std::abs(s1) <= kMaxFloat) & (std::abs(s2) <= kMaxFloat);
    const double z_m = s2;
    const double u = std::floor(fx * static_cast<double>(s0) / z_m + cx + 0.5);
    const double v = std::floor(fy * static_cast<double>(s1) / z_m + cy + 0.5);
    const bool inside = finite & (z_m > 0.0) & (u >= 0.0) & (u < width) & (v >= 0.0) & (v < height);
    const double index = inside ? v * width + u : -1.0;
    target_index[k] = static_cast<std::int32_t>(index);
  }
}

/** Everything one row's association reads and writes (pointers to whole planes; a row indexes into them). */
struct AssociationJob
{
  const float *sx, *sy, *sz, *snx, *sny, *snz; ///< source points and normals
  const float *dx, *dy, *dz, *dnx, *dny, *dnz; ///< target points and normals
  float moved[12];                             ///< the estimate's first three rows, row-major
  double fx, fy, cx, cy, width, height;        ///< the target camera at this level
  float max_squared_distance_m2;
  double min_cosine;
  bool keep_all_normals;
  int search_radius_px; ///< window half-size of the normal-compatible nearest-point search; 0 = the projected pixel
  int target_width, target_height;
  float *pair_sx, *pair_sy, *pair_sz, *pair_nx, *pair_ny, *pair_nz; ///< compact inliers, per chunk
  double* pair_residual_m;
  std::int32_t* target_index; ///< scratch, per source point
};

/** The statistics of one row's inliers. */
struct RowStatistics
{
  double sum_squared_residual_m2 = 0.0;
  double sum_squared_report_residual_m2 = 0.0;
  double sum_source_m[3] = {0.0, 0.0, 0.0};
  double sum_squared_source_norm_m2 = 0.0;
  std::size_t correspondences = 0;
  std::size_t inliers = 0;
};

/** A projected pixel on a compatible surface within this many pixel footprints is kept without a search. */
constexpr float kAcceptFootprints = 2.0f;
/** A level's windows switch off once a step moves the image by less than this, pixels of the level. */
constexpr double kWindowOffStepPx = 0.5;
/** A level's windows switch on when its first (plain) step moves the image by this much or more, pixels. */
constexpr double kWindowOnStepPx = 3.0;

/** The target pixel within search_radius_px (Chebyshev) of `projected` whose point is nearest to the moved source
 * point i among those whose normal passes the angle gate; `projected` itself when none does. */
inline std::size_t
searchWindow(const AssociationJob& job, std::size_t i, std::size_t projected)
{
  const float s0 = job.pair_sx[i], s1 = job.pair_sy[i], s2 = job.pair_sz[i];
  const float* m = job.moved;
  const float a0 = m[0] * job.snx[i] + (m[1] * job.sny[i] + m[2] * job.snz[i]);
  const float a1 = m[4] * job.snx[i] + (m[5] * job.sny[i] + m[6] * job.snz[i]);
  const float a2 = m[8] * job.snx[i] + (m[9] * job.sny[i] + m[10] * job.snz[i]);
  const float source_length2 = (a0 * a0 + a1 * a1) + a2 * a2;
  if (!(source_length2 > 0.0f))
    return projected;
  const double squared_min_cosine = job.min_cosine * job.min_cosine;
  // The pairs' own normal gate (detail::withinNormalAngle), so that the window picks only pairs the gate keeps.
  const auto compatible = [&](std::size_t j) {
    const float b0 = job.dnx[j], b1 = job.dny[j], b2 = job.dnz[j];
    const float dot = (a0 * b0 + a1 * b1) + a2 * b2;
    const float target_length2 = (b0 * b0 + b1 * b1) + b2 * b2;
    return job.keep_all_normals ||
           detail::withinNormalAngle(dot, static_cast<double>(source_length2) * target_length2, job.min_cosine,
                                     squared_min_cosine);
  };
  const int width = job.target_width, height = job.target_height;
  const int u0 = static_cast<int>(projected % static_cast<std::size_t>(width));
  const int v0 = static_cast<int>(projected / static_cast<std::size_t>(width));
  const int r = job.search_radius_px;
  std::size_t best = projected;
  float best_distance2 = std::numeric_limits<float>::infinity();
  // A projected pixel on a compatible surface within two pixel footprints is what the search would find, or as good:
  // no search then, which makes the window nearly free once the estimate is close (steady-state tracking).
  {
    const float e0 = s0 - job.dx[projected], e1 = s1 - job.dy[projected], e2 = s2 - job.dz[projected];
    const float distance2 = (e0 * e0 + e1 * e1) + e2 * e2;
    const float footprint_m = kAcceptFootprints * s2 / static_cast<float>(job.fx);
    if (distance2 < footprint_m * footprint_m && compatible(projected))
      return projected;
  }
  // Windows of radius 1, 2, 4, ... r, each scanning only the ring outside the last: a point outside a window of
  // radius rho is at least rho pixel footprints away sideways, so once the best candidate is nearer than that the
  // search can stop.
  const float pixel_m = s2 / static_cast<float>(job.fx);
  const auto consider = [&](int u, int v) {
    const std::size_t j = static_cast<std::size_t>(v) * static_cast<std::size_t>(width) + static_cast<std::size_t>(u);
    const float e0 = s0 - job.dx[j], e1 = s1 - job.dy[j], e2 = s2 - job.dz[j];
    const float distance2 = (e0 * e0 + e1 * e1) + e2 * e2;
    if (!(distance2 < best_distance2) || !compatible(j)) // NaN points fail the first test
      return;
    best = j;
    best_distance2 = distance2;
  };
  int inner = -1; // the radius already scanned; -1: none, not even the projected pixel
  for (int rho = 1;; rho = std::min(2 * rho, r)) {
    const int u_begin = std::max(0, u0 - rho), u_end = std::min(width - 1, u0 + rho);
    for (int v = std::max(0, v0 - rho); v <= std::min(height - 1, v0 + rho); ++v) {
      if (std::abs(v - v0) > inner) { // a row outside the scanned window: all of it
        for (int u = u_begin; u <= u_end; ++u)
          consider(u, v);
        continue;
      }
      for (int u = u_begin; u < std::max(u_begin, u0 - inner); ++u) // left of the scanned window
        consider(u, v);
      for (int u = std::max(u_begin, u0 + inner + 1); u <= u_end; ++u) // right of it
        consider(u, v);
    }
    inner = rho;
    const float reach_m = static_cast<float>(rho) * pixel_m;
    if (rho >= r || best_distance2 < reach_m * reach_m)
      return best;
  }
}

/** Associates and gates the source points [begin, end) (one row), writing the inliers compactly from `begin` on;
 * returns how many. A free function rather than the body of the parallel loop so that it gets its own registers and
 * its AVX2 clone. */
PCL_CAD_TRACKING_AVX2_CLONES std::size_t
associateRow(const AssociationJob& job, std::size_t begin, std::size_t end, RowStatistics& row)
{
  const float *sx = job.sx, *sy = job.sy, *sz = job.sz, *snx = job.snx, *sny = job.sny, *snz = job.snz;
  const float *dx = job.dx, *dy = job.dy, *dz = job.dz, *dnx = job.dnx, *dny = job.dny, *dnz = job.dnz;
  float *pair_sx = job.pair_sx, *pair_sy = job.pair_sy, *pair_sz = job.pair_sz;
  float *pair_nx = job.pair_nx, *pair_ny = job.pair_ny, *pair_nz = job.pair_nz;
  double* pair_residual_m = job.pair_residual_m;
  std::int32_t* target_index = job.target_index;
  const float r00 = job.moved[0], r01 = job.moved[1], r02 = job.moved[2];
  const float r10 = job.moved[4], r11 = job.moved[5], r12 = job.moved[6];
  const float r20 = job.moved[8], r21 = job.moved[9], r22 = job.moved[10];
  const float max_squared_distance_m2 = job.max_squared_distance_m2;
  const double min_cosine = job.min_cosine;
  const double squared_min_cosine = job.min_cosine * job.min_cosine;
  const bool keep_all_normals = job.keep_all_normals;
  // Local sums: through `row` they would be a chain of loads and stores the compiler must keep (it may alias the
  // pair arrays).
  double sum_squared_residual_m2 = 0.0, sum_squared_report_residual_m2 = 0.0;
  double sum_x_m = 0.0, sum_y_m = 0.0, sum_z_m = 0.0, sum_squared_source_norm_m2 = 0.0;
  std::size_t correspondences = 0, inliers = 0;
std::size_t kept = begin;
  // Moved points go to the pair arrays at their own index first; the gates below then compact the inliers to the
  // front of the row in place (an inlier is written at or before the index it is read from).
  projectRow(sx + begin, sy + begin, sz + begin, end - begin, job.moved, job.fx, job.fy, job.cx, job.cy, job.width,
             job.height, pair_sx + begin, pair_sy + begin, pair_sz + begin, target_index + begin);
  for (std::size_t i = begin; i < end; ++i) {
    if (target_index[i] < 0)
      continue;
    std::size_t j = static_cast<std::size_t>(target_index[i]);
    if (job.search_radius_px > 0)
      j = searchWindow(job, i, j);
    // Plain scalars in Eigen's operation order for three-element vectors, ((x0 y0 + x1 y1) + x2 y2), which is how
    // CorrespondenceEstimationProjective, CorrespondenceRejectorNormalAngle and the Cholesky estimation compute
    // these with Eigen: the same roundings, so the same pairs and sums. (Eigen objects here made the compiler
    // bounce the vectors through the stack, which cost a third of the pass.)
    const float s0 = pair_sx[i], s1 = pair_sy[i], s2 = pair_sz[i];
    const float d0 = dx[j], d1 = dy[j], d2 = dz[j];
    if (!(std::isfinite(d0) && std::isfinite(d1) && std::isfinite(d2)))
      continue;
    const float e0 = s0 - d0, e1 = s1 - d1, e2 = s2 - d2;
    const float squared_distance_m2 = (e0 * e0 + e1 * e1) + e2 * e2;
    if (!std::isfinite(squared_distance_m2))
      continue;
    ++correspondences;
    if (!(squared_distance_m2 < max_squared_distance_m2))
      continue;
    // Normal gate, as CorrespondenceRejectorNormalAngle: in double, not assuming unit normals.
    const double a0 = r00 * snx[i] + (r01 * sny[i] + r02 * snz[i]);
    const double a1 = r10 * snx[i] + (r11 * sny[i] + r12 * snz[i]);
    const double a2 = r20 * snx[i] + (r21 * sny[i] + r22 * snz[i]);
    const float n0 = dnx[j], n1 = dny[j], n2 = dnz[j];
    const double b0 = n0, b1 = n1, b2 = n2;
    if (!(std::isfinite(a0) && std::isfinite(a1) && std::isfinite(a2) && std::isfinite(b0) && std::isfinite(b1) &&
          std::isfinite(b2)))
      continue;
    const double squared_length_product = ((a0 * a0 + a1 * a1) + a2 * a2) * ((b0 * b0 + b1 * b1) + b2 * b2);
    if (!(squared_length_product > 0.0))
      continue;
    if (!(keep_all_normals || detail::withinNormalAngle((a0 * b0 + a1 * b1) + a2 * b2, squared_length_product,
                                                        min_cosine, squared_min_cosine)))
      continue;
    ++inliers;

    // n . (d - s), the difference in float as the estimation forms it.
    const double residual_m =
        (b0 * static_cast<double>(-e0) + b1 * static_cast<double>(-e1)) + b2 * static_cast<double>(-e2);
    // ProjectiveIcp's report sums the residual component by component.
    const double report_residual_m = b0 * e0 + b1 * e1 + b2 * e2;
    sum_squared_report_residual_m2 += report_residual_m * report_residual_m;
    sum_squared_residual_m2 += residual_m * residual_m;
    const double x_m = s0, y_m = s1, z_m = s2;
    sum_x_m += x_m;
    sum_y_m += y_m;
    sum_z_m += z_m;
    sum_squared_source_norm_m2 += (x_m * x_m + y_m * y_m) + z_m * z_m;
    pair_sx[kept] = s0;
    pair_sy[kept] = s1;
    pair_sz[kept] = s2;
    pair_nx[kept] = n0;
    pair_ny[kept] = n1;
    pair_nz[kept] = n2;
    pair_residual_m[kept] = residual_m;
    ++kept;
  }
  row.sum_squared_residual_m2 = sum_squared_residual_m2;
  row.sum_squared_report_residual_m2 = sum_squared_report_residual_m2;
  row.sum_source_m[0] = sum_x_m;
  row.sum_source_m[1] = sum_y_m;
  row.sum_source_m[2] = sum_z_m;
  row.sum_squared_source_norm_m2 = sum_squared_source_norm_m2;
  row.correspondences = correspondences;
  row.inliers = inliers;
  return kept - begin;
}

/** Key of the median's radix selection: the top 16 bits of a non-negative double, which order like the values. */
inline std::uint32_t
radixKey(double value)
{
  std::uint64_t bits;
  std::memcpy(&bits, &value, sizeof bits);
  return static_cast<std::uint32_t>(bits >> 48);
}

} // namespace

void
FusedProjectiveIcp::Pairs::resize(std::size_t points, std::size_t chunks)
{
  for (std::vector<float>* plane : {&sx, &sy, &sz, &nx, &ny, &nz})
    plane->resize(points);
  residual_m.resize(points);
  count.resize(chunks);
}

void
FusedProjectiveIcp::Sums::clear()
{
  std::fill(a, a + 21, 0.0);
  std::fill(b, b + 6, 0.0);
  sum_squared_residual_m2 = 0.0;
  sum_squared_report_residual_m2 = 0.0;
  std::fill(sum_source_m, sum_source_m + 3, 0.0);
  sum_squared_source_norm_m2 = 0.0;
  correspondences = 0;
  inliers = 0;
}

void
FusedProjectiveIcp::Sums::add(const Sums& other)
{
  for (int k = 0; k < 21; ++k)
    a[k] += other.a[k];
  for (int k = 0; k < 6; ++k)
    b[k] += other.b[k];
  sum_squared_residual_m2 += other.sum_squared_residual_m2;
  sum_squared_report_residual_m2 += other.sum_squared_report_residual_m2;
  for (int k = 0; k < 3; ++k)
    sum_source_m[k] += other.sum_source_m[k];
  sum_squared_source_norm_m2 += other.sum_squared_source_norm_m2;
  correspondences += other.correspondences;
  inliers += other.inliers;
}

FusedProjectiveIcp::FusedProjectiveIcp()
{
  total_.clear();
}

void
FusedProjectiveIcp::viewOf(const VertexNormalMap& map, bool organized, Level& level)
{
  level.present = true;
  level.organized = organized;
  level.width = map.width;
  level.height = map.height;
  level.size = map.size();
  level.valid = map.num_valid_points;
  level.x = map.x_m.data();
  level.y = map.y_m.data();
  level.z = map.z_m.data();
  level.nx = map.normal_x.data();
  level.ny = map.normal_y.data();
  level.nz = map.normal_z.data();
}

void
FusedProjectiveIcp::copyLevel(const Cloud::ConstPtr& cloud, VertexNormalMap& storage, Level& level)
{
  if (!cloud) {
    level = Level();
    return;
  }
  const std::size_t n = cloud->size();
  // resize() keeps the capacity: a pyramid of the same size as the last one allocates nothing. An unorganized cloud
  // is stored as one row of n points.
  if (cloud->isOrganized())
    storage.resize(static_cast<int>(cloud->width), static_cast<int>(cloud->height));
  else
    storage.resize(static_cast<int>(n), 1);
  std::size_t valid = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const pcl::PointNormal& point = (*cloud)[i];
    storage.x_m[i] = point.x;
    storage.y_m[i] = point.y;
    storage.z_m[i] = point.z;
    storage.normal_x[i] = point.normal_x;
    storage.normal_y[i] = point.normal_y;
    storage.normal_z[i] = point.normal_z;
    valid += (std::isfinite(point.x) && std::isfinite(point.y) && std::isfinite(point.z)) ? 1 : 0;
  }
  storage.num_valid_points = valid;
  viewOf(storage, cloud->isOrganized(), level);
  // The cloud's own shape, for the size check and its message.
  level.width = static_cast<int>(cloud->width);
  level.height = static_cast<int>(cloud->height);
}

void
FusedProjectiveIcp::reserveForPoints(std::size_t points)
{
  // Capacity for every point of the level, valid or not: the number of valid points and of inliers changes from
  // frame to frame, and growing with it would allocate whenever a frame sees more than any before.
  const std::size_t chunks = (points + kPointsPerChunk - 1) / kPointsPerChunk;
  for (std::vector<float>* plane : {&pairs_.sx, &pairs_.sy, &pairs_.sz, &pairs_.nx, &pairs_.ny, &pairs_.nz})
    plane->reserve(points);
  pairs_.residual_m.reserve(points);
  pairs_.count.reserve(chunks);
  target_index_.reserve(points);
  row_sums_.reserve(chunks);
  median_candidates_m_.reserve(points);
}

void
FusedProjectiveIcp::restrictTargetToObject(const Level& target, const std::uint16_t* ids, std::uint16_t object_id,
                                          Level& owned)
{
  owned = target;
  owned_target_nz_.resize(target.size); // capacity kept between frames
  float* nz = owned_target_nz_.data();
  const std::ptrdiff_t size = static_cast<std::ptrdiff_t>(target.size);
  std::size_t valid = 0;
#ifdef _OPENMP
#pragma omp parallel for schedule(static) reduction(+ : valid)
#endif
  for (std::ptrdiff_t i = 0; i < size; ++i) {
    const bool mine = ids[i] == object_id;
    nz[i] = mine ? target.nz[i] : std::numeric_limits<float>::quiet_NaN();
    valid += (mine && std::isfinite(target.x[i]) && std::isfinite(target.y[i]) && std::isfinite(target.z[i])) ? 1 : 0;
  }
  owned.nz = nz;
  owned.valid = valid;
}

void
FusedProjectiveIcp::compactValidPoints(const Level& level, VertexNormalMap& compact, const std::uint16_t* ids,
                                       const float* owner_depth_m)
{
  const std::uint16_t object_id = ownership_.object_id;
  const float margin_m = static_cast<float>(ownership_.other_object_margin_m);
  const float margin_ratio = static_cast<float>(ownership_.other_object_margin_ratio);
  for (std::vector<float>* plane :
       {&compact.x_m, &compact.y_m, &compact.z_m, &compact.normal_x, &compact.normal_y, &compact.normal_z})
    plane->reserve(level.size); // see reserveForPoints()
  compact.resize(static_cast<int>(level.valid), 1);
  // Two parallel sweeps over blocks of the level (it is read from memory once per frame, and two cores read it
  // faster than one): count each block's valid points, then copy each block to its offset. Order is kept.
  constexpr std::size_t kBlock = 8192;
  const std::size_t num_blocks = (level.size + kBlock - 1) / kBlock;
  block_offsets_.resize(num_blocks + 1); // capacity kept
  // The sweeps, instantiated once per predicate, so that a frame without ownership (every single-object frame) keeps
  // the finiteness test alone in its inner loop.
  std::size_t total = 0;
  const auto sweep = [&](const auto& isValid) {
    std::size_t* offsets = block_offsets_.data();
    const std::ptrdiff_t num_blocks_signed = static_cast<std::ptrdiff_t>(num_blocks);
#ifdef _OPENMP
#pragma omp parallel for schedule(static)
#endif
    for (std::ptrdiff_t b = 0; b < num_blocks_signed; ++b) {
      const std::size_t begin = static_cast<std::size_t>(b) * kBlock;
      const std::size_t end = std::min(level.size, begin + kBlock);
      std::size_t count = 0;
      for (std::size_t i = begin; i < end; ++i)
        count += isValid(i) ? 1 : 0;
      offsets[b + 1] = count;
    }
    offsets[0] = 0;
    for (std::size_t b = 0; b < num_blocks; ++b)
      offsets[b + 1] += offsets[b];
    // Equal unless level.valid is stale, or smaller with ownership (other objects' pixels left out).
    total = std::min(offsets[num_blocks], level.valid);
    // Every stride-th valid point when the level has more than setMaxSourcePoints(): evenly spread over the image.
    const std::size_t max_points = run_settings_->max_source_points;
    const std::size_t stride = max_points > 0 && total > max_points ? (total + max_points - 1) / max_points : 1;
    last_source_stride_ = stride;
    float *x = compact.x_m.data(), *y = compact.y_m.data(), *z = compact.z_m.data();
    float *nx = compact.normal_x.data(), *ny = compact.normal_y.data(), *nz = compact.normal_z.data();
#ifdef _OPENMP
#pragma omp parallel for schedule(static)
#endif
    for (std::ptrdiff_t b = 0; b < num_blocks_signed; ++b) {
      const std::size_t begin = static_cast<std::size_t>(b) * kBlock;
      const std::size_t end = std::min(level.size, begin + kBlock);
      std::size_t k = offsets[b];
      for (std::size_t i = begin; i < end && k < total; ++i) {
        if (!isValid(i))
          continue;
        if (k % stride == 0) {
          const std::size_t out = k / stride;
          x[out] = level.x[i];
          y[out] = level.y[i];
          z[out] = level.z[i];
          nx[out] = level.nx[i];
          ny[out] = level.ny[i];
          nz[out] = level.nz[i];
        }
        ++k;
      }
    }
  };
  const auto finite = [&](std::size_t i) {
    return std::isfinite(level.x[i]) && std::isfinite(level.y[i]) && std::isfinite(level.z[i]);
  };
  if (ids == nullptr) {
    sweep(finite);
  } else {
    sweep([&](std::size_t i) {
      if (!finite(i))
        return false;
      if (ids[i] == object_id || ids[i] == PixelOwnership::kUnowned)
        return true;
      // Another object's pixel: this object's only where the raw depth is not that object's surface.
      return std::abs(level.z[i] - owner_depth_m[i]) > margin_m + margin_ratio * owner_depth_m[i];
    });
  }
  const std::size_t kept = (total + last_source_stride_ - 1) / last_source_stride_;
  compact.resize(static_cast<int>(kept), 1);
  compact.num_valid_points = kept;
}

void
FusedProjectiveIcp::copyLevels(const std::vector<Cloud::ConstPtr>& clouds, std::vector<VertexNormalMap>& storage,
                               std::vector<Level>& levels)
{
  levels.resize(clouds.size());
  if (storage.size() < clouds.size())
    storage.resize(clouds.size()); // never shrunk: a deeper pyramid later would need the buffers again
  for (std::size_t l = 0; l < clouds.size(); ++l)
    copyLevel(clouds[l], storage[l], levels[l]);
}

void
FusedProjectiveIcp::viewLevels(const DepthPyramid& pyramid, std::vector<Level>& levels)
{
  levels.resize(static_cast<std::size_t>(pyramid.numLevels()));
  for (int l = 0; l < pyramid.numLevels(); ++l) {
    const VertexNormalMap& map = pyramid.level(l).maps;
    viewOf(map, map.height > 1, levels[static_cast<std::size_t>(l)]);
  }
}

void
FusedProjectiveIcp::setInputSourcePyramid(const std::vector<Cloud::ConstPtr>& levels)
{
  copyLevels(levels, source_storage_, source_levels_);
}

void
FusedProjectiveIcp::setInputTargetPyramid(const std::vector<Cloud::ConstPtr>& levels)
{
  copyLevels(levels, target_storage_, target_levels_);
}

void
FusedProjectiveIcp::setInputSourcePyramid(const DepthPyramid& pyramid)
{
  viewLevels(pyramid, source_levels_);
}

void
FusedProjectiveIcp::setInputTargetPyramid(const DepthPyramid& pyramid)
{
  viewLevels(pyramid, target_levels_);
}

bool
FusedProjectiveIcp::align(const Eigen::Matrix4f& guess)
{
  if (!has_intrinsics_) {
    resetResult(guess);
    result_.failure_reason = detail::missingIntrinsicsMessage();
    return false;
  }
  return align(settings_, target_intrinsics_, guess);
}

void
FusedProjectiveIcp::resetResult(const Eigen::Matrix4f& guess)
{
  // Without giving back the capacity of the report's vector and string: steady state allocates nothing.
  result_.valid = false;
  result_.failure_reason.clear();
  result_.levels.clear();
  result_.last_system_matrix.setZero();
  result_.last_system_vector.setZero();
  result_.last_constraints = PointToPlaneConstraints();
  final_transformation_ = guess;
}

bool
FusedProjectiveIcp::align(const IcpSettings& settings, const CameraIntrinsics& target_intrinsics,
                          const Eigen::Matrix4f& guess)
{
  resetResult(guess);
  run_settings_ = &settings;
  run_intrinsics_ = &target_intrinsics;
  // The same expression as CorrespondenceRejectorNormalAngle, so that both back ends test against the same double.
  min_cosine_ = std::cos(settings.max_angle_deg * kPi / 180.0);
  window_used_ = false;
  Eigen::Matrix4f estimate = guess;
  const bool valid = detail::alignCoarseToFine(settings, source_levels_.size(), target_levels_.size(), estimate,
                                               result_.failure_reason,
                                               [this](int level, int iterations, Eigen::Matrix4f& level_estimate) {
                                                 return alignLevel(level, iterations, level_estimate);
                                               });
  // Back to this object's own settings: the caller's may not outlive the call.
  run_settings_ = &settings_;
  run_intrinsics_ = &target_intrinsics_;
  result_.valid = valid;
  final_transformation_ = valid ? estimate : guess;
  return valid;
}

void
FusedProjectiveIcp::associate(const Level& source, const Level& target, const CameraIntrinsics& intrinsics,
                              const Eigen::Matrix4f& estimate, bool accumulate_least_squares)
{
  const std::size_t num_points = source.size;
  const std::size_t chunk = kPointsPerChunk;
  const std::size_t num_chunks = (num_points + chunk - 1) / chunk;
  row_sums_.resize(num_chunks);
  pairs_.resize(num_points, num_chunks);
  pairs_.chunk = chunk;
  target_index_.resize(num_points);

  // The estimate's entries as pcl::transformPointCloudWithNormals uses them (float), and the operation order of its
  // SSE Transformer<float>: x' = r00 x + (r01 y + (r02 z + t0)), n' = r00 nx + (r01 ny + r02 nz). The same order
  // gives the same floats, hence the same pixels and gates as the modular path.
  const float r00 = estimate(0, 0), r01 = estimate(0, 1), r02 = estimate(0, 2), t0 = estimate(0, 3);
  const float r10 = estimate(1, 0), r11 = estimate(1, 1), r12 = estimate(1, 2), t1 = estimate(1, 3);
  const float r20 = estimate(2, 0), r21 = estimate(2, 1), r22 = estimate(2, 2), t2 = estimate(2, 3);
  const double fx = intrinsics.fx, fy = intrinsics.fy, cx = intrinsics.cx, cy = intrinsics.cy;
  const double width = static_cast<double>(target.width);
  const double height = static_cast<double>(target.height);
  // CorrespondenceRejectorDistance squares its float threshold in float and keeps distance < that square.
  const float max_distance_f = static_cast<float>(run_settings_->max_distance_m);
  const float max_squared_distance_m2 = max_distance_f * max_distance_f;

  AssociationJob job;
  job.sx = source.x, job.sy = source.y, job.sz = source.z;
  job.snx = source.nx, job.sny = source.ny, job.snz = source.nz;
  job.dx = target.x, job.dy = target.y, job.dz = target.z;
  job.dnx = target.nx, job.dny = target.ny, job.dnz = target.nz;
  const float moved[12] = {r00, r01, r02, t0, r10, r11, r12, t1, r20, r21, r22, t2};
  std::copy(moved, moved + 12, job.moved);
  job.fx = fx, job.fy = fy, job.cx = cx, job.cy = cy, job.width = width, job.height = height;
  job.max_squared_distance_m2 = max_squared_distance_m2;
  job.min_cosine = min_cosine_;
  job.keep_all_normals = run_settings_->max_angle_deg >= 180.0;
  job.search_radius_px = search_radius_px_;
  job.target_width = target.width;
  job.target_height = target.height;
  job.pair_sx = pairs_.sx.data(), job.pair_sy = pairs_.sy.data(), job.pair_sz = pairs_.sz.data();
  job.pair_nx = pairs_.nx.data(), job.pair_ny = pairs_.ny.data(), job.pair_nz = pairs_.nz.data();
  job.pair_residual_m = pairs_.residual_m.data();
  job.target_index = target_index_.data();
  Sums* sums_of_chunk = row_sums_.data();
  std::size_t* pair_count = pairs_.count.data();

  const std::ptrdiff_t num_chunks_signed = static_cast<std::ptrdiff_t>(num_chunks);
#ifdef _OPENMP
#pragma omp parallel for schedule(dynamic, 4)
#endif
  for (std::ptrdiff_t c = 0; c < num_chunks_signed; ++c) {
    Sums sums;
    sums.clear();
    const std::size_t begin = static_cast<std::size_t>(c) * chunk;
    const std::size_t end = std::min(num_points, begin + chunk);
    RowStatistics row;
    const std::size_t kept = associateRow(job, begin, end, row);
    sums.sum_squared_residual_m2 = row.sum_squared_residual_m2;
    sums.sum_squared_report_residual_m2 = row.sum_squared_report_residual_m2;
    for (int k = 0; k < 3; ++k)
      sums.sum_source_m[k] = row.sum_source_m[k];
    sums.sum_squared_source_norm_m2 = row.sum_squared_source_norm_m2;
    sums.correspondences = row.correspondences;
    sums.inliers = row.inliers;
    pair_count[c] = kept;
    if (accumulate_least_squares)
      accumulateLeastSquares(job.pair_sx + begin, job.pair_sy + begin, job.pair_sz + begin, job.pair_nx + begin,
                             job.pair_ny + begin, job.pair_nz + begin, job.pair_residual_m + begin, kept, sums.a,
                             sums.b);
    sums_of_chunk[c] = sums;
  }

  // Chunks in order: the same sums whatever the number of threads or the schedule.
  total_.clear();
  for (std::size_t c = 0; c < num_chunks; ++c)
    total_.add(row_sums_[c]);
}

void
FusedProjectiveIcp::accumulateTukey(double tukey_bound_m)
{
  const std::size_t chunk = pairs_.chunk;
  const std::ptrdiff_t num_chunks_signed = static_cast<std::ptrdiff_t>(row_sums_.size());
  Sums* sums_of_chunk = row_sums_.data();
  const Pairs& pairs = pairs_;
#ifdef _OPENMP
#pragma omp parallel for schedule(dynamic, 4)
#endif
  for (std::ptrdiff_t c = 0; c < num_chunks_signed; ++c) {
    Sums& sums = sums_of_chunk[c];
    std::fill(sums.a, sums.a + 21, 0.0);
    std::fill(sums.b, sums.b + 6, 0.0);
    const std::size_t begin = static_cast<std::size_t>(c) * chunk;
    accumulateTukeyWeighted(pairs.sx.data() + begin, pairs.sy.data() + begin, pairs.sz.data() + begin,
                            pairs.nx.data() + begin, pairs.ny.data() + begin, pairs.nz.data() + begin,
                            pairs.residual_m.data() + begin, pairs.count[static_cast<std::size_t>(c)], tukey_bound_m,
                            sums.a, sums.b);
  }
  total_.clear();
  for (const Sums& sums : row_sums_)
    total_.add(sums);
}

double
FusedProjectiveIcp::medianAbsResidualM()
{
  // The element at rank n / 2 of the sorted |r| (what std::nth_element at size() / 2 gives ProjectiveIcp's
  // estimation), by a radix histogram on the top 16 bits, then a selection inside the one bin that holds that rank:
  // two linear passes instead of a selection over all the pairs.
  const std::size_t chunk = pairs_.chunk;
  std::size_t total = 0;
  for (const std::size_t count : pairs_.count)
    total += count;
  if (total == 0)
    return 0.0;
  // The histogram stays zero between calls; only the bins between the smallest and largest key are cleared after
  // use (a few hundred for residuals from micrometres to centimetres, instead of all 65536).
  median_histogram_.resize(std::size_t{1} << 16, 0u);
  std::uint32_t min_key = 0xffffu, max_key = 0u;
  for (std::size_t c = 0; c < pairs_.count.size(); ++c) {
    const double* residual_m = pairs_.residual_m.data() + c * chunk;
    for (std::size_t k = 0; k < pairs_.count[c]; ++k) {
      const std::uint32_t key = radixKey(std::abs(residual_m[k]));
      ++median_histogram_[key];
      min_key = std::min(min_key, key);
      max_key = std::max(max_key, key);
    }
  }
  const std::size_t rank = total / 2;
  std::size_t below = 0;
  std::uint32_t bin = min_key;
  while (below + median_histogram_[bin] <= rank)
    below += median_histogram_[bin++];
  std::fill(median_histogram_.begin() + min_key, median_histogram_.begin() + max_key + 1, 0u);
  median_candidates_m_.clear();
  // (The candidates' capacity is reserved for every point of the level: reserveForPoints.)
  for (std::size_t c = 0; c < pairs_.count.size(); ++c) {
    const double* residual_m = pairs_.residual_m.data() + c * chunk;
    for (std::size_t k = 0; k < pairs_.count[c]; ++k) {
      const double magnitude_m = std::abs(residual_m[k]);
      if (radixKey(magnitude_m) == bin)
        median_candidates_m_.push_back(magnitude_m);
    }
  }
  const auto middle = median_candidates_m_.begin() + static_cast<std::ptrdiff_t>(rank - below);
  std::nth_element(median_candidates_m_.begin(), middle, median_candidates_m_.end());
  return *middle;
}

bool
FusedProjectiveIcp::alignLevel(int level, int iterations, Eigen::Matrix4f& estimate)
{
  const Level& source = source_levels_[static_cast<std::size_t>(level)];
  const Level& whole_target = target_levels_[static_cast<std::size_t>(level)];
  ProjectiveIcpLevelReport report;
  report.level = level;
  auto failLevel = [&](const std::string& reason) {
    result_.failure_reason = detail::levelFailureMessage(level, reason);
    result_.levels.push_back(report);
    return false;
  };
  if (!source.present || !whole_target.present)
    return failLevel("missing source or target cloud");
  // One object of several: its share of the target, and of the source (PixelOwnership).
  const std::uint16_t* ids = nullptr;
  Level owned_target;
  if (ownership_.active()) {
    const std::size_t l = static_cast<std::size_t>(level);
    if (l >= ownership_.target_ids_per_level.size() || ownership_.target_ids_per_level[l] == nullptr)
      return failLevel("setOwnership() gave no object ids for this level");
    if (!source.organized || source.width != whole_target.width || source.height != whole_target.height)
      return failLevel("ownership needs a source of the target's size (the same camera), got " +
                       std::to_string(source.width) + " x " + std::to_string(source.height) + " and " +
                       std::to_string(whole_target.width) + " x " + std::to_string(whole_target.height));
    ids = ownership_.target_ids_per_level[l];
    restrictTargetToObject(whole_target, ids, ownership_.object_id, owned_target);
  }
  const Level& target = ids != nullptr ? owned_target : whole_target;
  const IcpSettings& settings = *run_settings_;
  const CameraIntrinsics intrinsics = run_intrinsics_->scaledToLevel(level);
  report.valid_source = source.valid;
  report.valid_target = target.valid;
  const std::string level_problem =
      detail::checkIcpLevel(intrinsics, target.organized, static_cast<std::size_t>(target.width),
                            static_cast<std::size_t>(target.height), report.valid_source, report.valid_target);
  if (!level_problem.empty())
    return failLevel(level_problem);

  // Only the valid source points, in their order, once per level rather than once per iteration: most pixels of a
  // frame are usually background without depth (80 % on Castle-simu), and they would cost every iteration a visit.
  compactValidPoints(source, compact_source_storage_, ids, whole_target.z);
  reserveForPoints(source.size);
  report.source_stride = static_cast<int>(last_source_stride_);
  report.valid_source = compact_source_storage_.num_valid_points;
  if (report.valid_source == 0) // only with ownership: every valid raw pixel is another object's
    return failLevel("the source has no valid points outside the other objects' pixels");
  Level compact_source;
  viewOf(compact_source_storage_, false, compact_source);

  // The level's association window and weighting (both indexed coarsest first, as the iteration counts).
  const std::size_t schedule_index = static_cast<std::size_t>(static_cast<int>(source_levels_.size()) - 1 - level);
  const int level_radius_px = schedule_index < settings.search_radius_px_per_level.size()
                                  ? settings.search_radius_px_per_level[schedule_index]
                                  : 0;
  // The first iteration associates plainly; the window joins only if that step is large (the estimate far off).
  search_radius_px_ = 0;
  bool window_probed = false;
  // Ends the probe with the window on: the step then asks iterateLevel() to redo the iteration (at most once).
  const auto switchToWindow = [&] {
    window_probed = true;
    search_radius_px_ = level_radius_px;
    window_used_ = true;
  };
  const bool tukey_here = settings.tukey_weighting && level <= settings.tukey_max_level;

  // One iteration: the fused association and solve, and the window's probe; detail::iterateLevel() does the rest, as
  // for the modular path.
  const auto step = [&](const Eigen::Matrix4f& current, ProjectiveIcpLevelReport& level_report,
                        Eigen::Matrix4f& increment) {
    // Least squares: one sweep. Tukey: the association sweep, the median, then the weighted system from the pairs.
    associate(compact_source, target, intrinsics, current, !tukey_here);
    const Sums statistics = total_;
    level_report.correspondences = statistics.correspondences;
    level_report.inliers = statistics.inliers;
    level_report.inlier_ratio =
        static_cast<double>(statistics.inliers) / static_cast<double>(level_report.valid_source);
    // A plain probe that fails is the window's case too: far off, few pairs pass the gates.
    const bool probing = level_radius_px > 0 && !window_probed;
    if (statistics.inliers < settings.min_inliers) {
      if (probing) {
        switchToWindow();
        return detail::LevelIterationOutcome::redo;
      }
      return detail::LevelIterationOutcome::too_few_inliers;
    }
    level_report.rms_residual_m =
        std::sqrt(statistics.sum_squared_report_residual_m2 / static_cast<double>(statistics.inliers));
    if (tukey_here) {
      const double sigma_m = std::max(1.4826 * medianAbsResidualM(), settings.tukey_min_scale_m);
      accumulateTukey(4.685 * sigma_m); // 95 % efficiency for Gaussian residuals
    }

    Matrix6d system_matrix;
    Vector6d system_vector;
    int k = 0;
    for (int col = 0; col < 6; ++col)
      for (int r = 0; r <= col; ++r, ++k) {
        system_matrix(r, col) = total_.a[k];
        system_matrix(col, r) = total_.a[k];
      }
    for (int r = 0; r < 6; ++r)
      system_vector(r) = total_.b[r];
    result_.last_system_matrix = system_matrix;
    result_.last_system_vector = system_vector;

    // TransformationEstimationPointToPlaneCholesky's solve and degeneracy test, the same function.
    Vector6d parameters;
    double reciprocal_condition = 0.0;
    const bool degenerate = !detail::solvePointToPlaneSystem(
        system_matrix, system_vector, statistics.inliers,
        Eigen::Vector3d(statistics.sum_source_m[0], statistics.sum_source_m[1], statistics.sum_source_m[2]),
        statistics.sum_squared_source_norm_m2,
        !window_used_ && settings.near_min_reciprocal_condition >= 0.0 ? settings.near_min_reciprocal_condition
                                                                       : settings.min_reciprocal_condition,
        settings.hold_unconstrained_directions, parameters, reciprocal_condition, result_.last_constraints);
    level_report.held_directions = result_.last_constraints.held_directions;
    if (degenerate && probing) {
      switchToWindow();
      return detail::LevelIterationOutcome::redo;
    }
    if (degenerate)
      return detail::LevelIterationOutcome::degenerate;
    increment = TransformationEstimationPointToPlaneCholesky<pcl::PointNormal, pcl::PointNormal,
                                                             float>::transformationFromParameters(parameters);
    if (!increment.allFinite())
      return detail::LevelIterationOutcome::increment; // iterateLevel() fails the level, naming the cause
    // The step's image motion in pixels of this level decides the window (see kWindowOnStepPx, kWindowOffStepPx):
    // a first plain step that large means the estimate is far off, and that step is dropped and the iteration redone
    // with the window (tracking at a steady pace pays one plain association per level, not the window); once a step
    // moves the image by under half a pixel, the pairs are where the window would find them, and the rest of the
    // level runs plain projective association, whose fixed point is the paper's.
    if (level_radius_px > 0) {
      const double centroid_depth_m = statistics.sum_source_m[2] / static_cast<double>(statistics.inliers);
      const double step_px =
          intrinsics.fx * (parameters.tail<3>().norm() / std::max(centroid_depth_m, 1e-3) + parameters.head<3>().norm());
      if (probing) {
        window_probed = true;
        if (step_px >= kWindowOnStepPx) {
          switchToWindow();
          return detail::LevelIterationOutcome::redo; // the plain probe does not count
        }
      }
      if (search_radius_px_ > 0 && step_px < kWindowOffStepPx)
        search_radius_px_ = 0; // from the next iteration on
    }
    return detail::LevelIterationOutcome::increment;
  };
  std::string reason;
  if (!detail::iterateLevel<float>(settings, iterations, report, estimate, reason, step))
    return failLevel(reason);
  result_.levels.push_back(report);
  return true;
}

} // namespace cad_tracking
} // namespace pcl
