// The SOFTWARE renderer backend: against the analytic scenes the VTK backend is tested on (same ray caster), against
// the VTK backend itself (silhouettes pixel for pixel, depth on real data), near-plane clipping, bad input, and the
// promise that a steady-state render allocates nothing.
#include <pcl/cad_tracking/evaluation/rendering_check.h>
#include <pcl/cad_tracking/io/visp_castle_simu.h>
#include <pcl/cad_tracking/model/cad_model_io.h>
#include <pcl/cad_tracking/model/mesh_primitives.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>

#include "renderer_test_support.h"

#include "sanitizer_allocation_hooks.h"
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <numeric>
#include <optional>
#include <string>
#include <vector>

using namespace pcl::cad_tracking;
using namespace pcl::cad_tracking::test;

// Counting allocator hook: glibc's allocator entry points wrapped, so that every heap allocation in the process
// (operator new, and C code such as the OpenMP runtime calling malloc) is counted while `counting` is set.
#ifdef PCL_CAD_TRACKING_TEST_UNDER_ASAN
// Under ASan, malloc is ASan's and cannot be replaced: its allocation hook counts the same events.
namespace {
std::atomic<bool> counting_allocations{false};
std::atomic<std::size_t> allocation_count{0};
[[maybe_unused]] const int allocation_hook_installed = installAllocationHook([](std::size_t) {
  if (counting_allocations.load(std::memory_order_relaxed))
    allocation_count.fetch_add(1, std::memory_order_relaxed);
});
} // namespace
#elif defined(__GLIBC__)
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* memory, std::size_t size);
}

namespace {
std::atomic<bool> counting_allocations{false};
std::atomic<std::size_t> allocation_count{0};
} // namespace

extern "C" void*
malloc(std::size_t size) noexcept
{
  if (counting_allocations.load(std::memory_order_relaxed))
    allocation_count.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}

extern "C" void*
calloc(std::size_t count, std::size_t size) noexcept
{
  if (counting_allocations.load(std::memory_order_relaxed))
    allocation_count.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(count, size);
}

extern "C" void*
realloc(void* memory, std::size_t size) noexcept
{
  if (counting_allocations.load(std::memory_order_relaxed))
    allocation_count.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(memory, size);
}
#endif

namespace {

const float kNaN = std::numeric_limits<float>::quiet_NaN();

Eigen::Isometry3d
pose(const Eigen::AngleAxisd& rotation, const Eigen::Vector3d& translation_m)
{
  Eigen::Isometry3d camera_from_model = Eigen::Isometry3d::Identity();
  camera_from_model.linear() = rotation.toRotationMatrix();
  camera_from_model.translation() = translation_m;
  return camera_from_model;
}

/** Where a pixel's ray first meets a mesh. */
struct RayHit
{
  double z_m = 0.0;             ///< depth along the optical axis
  double min_barycentric = 0.0; ///< smallest barycentric coordinate of the hit: 0 on an edge of the triangle hit
};

/** Where the ray through pixel (u, v) first meets the mesh (either face), by brute force in double, or nullopt.
 * Independent of both rasterizers: Moller-Trumbore per triangle, edges inclusive. */
std::optional<RayHit>
rayCastMesh(const CameraIntrinsics& k, const std::vector<Eigen::Vector3d>& vertices_camera_m,
            const std::vector<Eigen::Vector3i>& triangles, int u, int v)
{
  const Eigen::Vector3d ray = pixelRay(k, u, v);
  RayHit best;
  best.z_m = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3i& triangle : triangles) {
    const Eigen::Vector3d& p0 = vertices_camera_m[static_cast<std::size_t>(triangle[0])];
    const Eigen::Vector3d e1 = vertices_camera_m[static_cast<std::size_t>(triangle[1])] - p0;
    const Eigen::Vector3d e2 = vertices_camera_m[static_cast<std::size_t>(triangle[2])] - p0;
    const Eigen::Vector3d h = ray.cross(e2);
    const double det = e1.dot(h);
    if (std::abs(det) < 1e-18)
      continue;
    const Eigen::Vector3d s = -p0; // the ray starts at the camera centre
    const double b1 = s.dot(h) / det;
    if (b1 < 0.0 || b1 > 1.0)
      continue;
    const Eigen::Vector3d q = s.cross(e1);
    const double b2 = ray.dot(q) / det;
    if (b2 < 0.0 || b1 + b2 > 1.0)
      continue;
    const double z = e2.dot(q) / det; // the ray's z grows by 1 per unit parameter
    if (z > 0.0 && z < best.z_m) {
      best.z_m = z;
      best.min_barycentric = std::min({b1, b2, 1.0 - b1 - b2});
    }
  }
  if (!std::isfinite(best.z_m))
    return std::nullopt;
  return best;
}

/** Coverage and depth differences between two renderings of the same scene. */
struct FrameDifference
{
  std::size_t valid_in_both = 0;
  std::size_t coverage_differences = 0;
  double max_abs_m = 0.0;
  double median_abs_m = 0.0;
  std::size_t over_one_micrometre = 0; ///< pixels in both with |a - b| > 1e-6 m
};

FrameDifference
difference(const DepthFrame& a, const DepthFrame& b)
{
  FrameDifference result;
  std::vector<double> differences;
  for (std::size_t i = 0; i < a.depth_m.size(); ++i) {
    const bool in_a = std::isfinite(a.depth_m[i]), in_b = std::isfinite(b.depth_m[i]);
    if (in_a != in_b)
      ++result.coverage_differences;
    if (in_a && in_b) {
      differences.push_back(std::abs(static_cast<double>(a.depth_m[i]) - b.depth_m[i]));
      result.over_one_micrometre += differences.back() > 1e-6 ? 1 : 0;
    }
  }
  result.valid_in_both = differences.size();
  if (!differences.empty()) {
    result.max_abs_m = *std::max_element(differences.begin(), differences.end());
    std::nth_element(differences.begin(), differences.begin() + differences.size() / 2, differences.end());
    result.median_abs_m = differences[differences.size() / 2];
  }
  return result;
}

class SoftwareRendererTest : public ::testing::Test
{
protected:
  DepthRenderer renderer{DepthRendererBackend::SOFTWARE};
};

} // namespace

TEST(SoftwareRendererBackend, NeedsNoDisplayAndNamesItself)
{
  const char* outer = std::getenv("DISPLAY");
  const std::string saved = outer ? outer : "";
  ::unsetenv("DISPLAY");
  {
    DepthRenderer renderer(DepthRendererBackend::SOFTWARE);
    EXPECT_EQ(renderer.backend(), DepthRendererBackend::SOFTWARE);
    const std::string info = renderer.graphicsInfo();
    EXPECT_EQ(info.rfind("software rasterizer, ", 0), 0u) << info;
    renderer.setIntrinsics(testIntrinsics());
    renderer.setModel(makeBoxMesh(Eigen::Vector3d::Constant(-0.05), Eigen::Vector3d::Constant(0.05)));
    EXPECT_GT(renderer.render(pose(Eigen::AngleAxisd::Identity(), Eigen::Vector3d(0.0, 0.0, 0.5))).countValid(),
              10000u);
    EXPECT_EQ(renderer.lastTiming().readback_ms, 0.0);
    EXPECT_GT(renderer.lastTiming().draw_ms, 0.0);
    // OffscreenDisplay sets DISPLAY when it starts Xvfb; it must not have been asked to.
    EXPECT_EQ(std::getenv("DISPLAY"), nullptr);
  }
  if (outer)
    ::setenv("DISPLAY", saved.c_str(), 1);

  EXPECT_EQ(DepthRenderer().backend(), DepthRendererBackend::VTK_OPENGL); // the default stays VTK
  EXPECT_EQ(toString(DepthRendererBackend::VTK_OPENGL), "vtk");
  EXPECT_EQ(toString(DepthRendererBackend::SOFTWARE), "software");
  EXPECT_EQ(parseDepthRendererBackend("vtk"), DepthRendererBackend::VTK_OPENGL);
  EXPECT_EQ(parseDepthRendererBackend("software"), DepthRendererBackend::SOFTWARE);
  EXPECT_THROW(parseDepthRendererBackend("opengl"), std::invalid_argument);
}

TEST_F(SoftwareRendererTest, TiltedPlaneDepthIsExactAtEveryInteriorPixel)
{
  const CameraIntrinsics k = testIntrinsics();
  renderer.setIntrinsics(k);
  renderer.setModel(makePlaneMesh(0.25, 0.2));
  const Eigen::Isometry3d camera_from_model =
      pose(Eigen::AngleAxisd(Eigen::AngleAxisd(25.0 * M_PI / 180.0, Eigen::Vector3d::UnitX()) *
                             Eigen::AngleAxisd(-15.0 * M_PI / 180.0, Eigen::Vector3d::UnitY())),
           Eigen::Vector3d(0.02, -0.01, 0.75));
  const DepthFrame depth = renderer.render(camera_from_model);
  // A 0.5 x 0.4 x 0 box is the plane: the ray caster of the VTK tests applies unchanged.
  const BoxComparison result = compareWithRayCastBox(k, camera_from_model, Eigen::Vector3d(-0.25, -0.2, 0.0),
                                                     Eigen::Vector3d(0.25, 0.2, 0.0), depth);
  EXPECT_GT(result.interior_checked, 50000);
  EXPECT_EQ(result.missing_interior, 0);
  EXPECT_EQ(result.far_mismatches, 0);
  EXPECT_LT(result.max_error_m, 1e-7); // 1e-4 mm: float rounding of the output; the VTK backend's is 9e-5 mm
  std::printf("tilted plane: %d interior pixels, max |depth error| = %.3g mm, %d silhouette pixels differ\n",
              result.interior_checked, result.max_error_m * 1e3, result.silhouette_mismatches);
}

TEST_F(SoftwareRendererTest, BoxDepthAndSilhouetteMatchRayCasting)
{
  const CameraIntrinsics k = testIntrinsics();
  const Eigen::Vector3d min_m(-0.08, -0.05, -0.06), max_m(0.08, 0.05, 0.06);
  renderer.setIntrinsics(k);
  renderer.setModel(makeBoxMesh(min_m, max_m));
  const Eigen::Isometry3d camera_from_model =
      pose(Eigen::AngleAxisd(0.5, Eigen::Vector3d(1.0, 2.0, 0.5).normalized()), Eigen::Vector3d(-0.03, 0.02, 0.6));
  const BoxComparison result =
      compareWithRayCastBox(k, camera_from_model, min_m, max_m, renderer.render(camera_from_model));
  EXPECT_GT(result.interior_checked, 10000);
  EXPECT_EQ(result.missing_interior, 0);
  EXPECT_EQ(result.far_mismatches, 0);
  EXPECT_LT(result.max_error_m, 1e-7);
  std::printf("box: %d interior pixels, max error %.3g mm, %d coverage differences all within 1 px of the silhouette\n",
              result.interior_checked, result.max_error_m * 1e3, result.silhouette_mismatches);
}

TEST_F(SoftwareRendererTest, SphereDepthMatchesRayCastingTheMesh)
{
  const CameraIntrinsics k = testIntrinsics();
  const TriangleMesh mesh = makeSphereMesh(0.15, 12, 24);
  renderer.setIntrinsics(k);
  renderer.setModel(mesh);
  const Eigen::Isometry3d camera_from_model =
      pose(Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.3, 1.0, -0.4).normalized()), Eigen::Vector3d(0.05, -0.03, 0.55));
  const DepthFrame depth = renderer.render(camera_from_model);
  std::vector<Eigen::Vector3d> vertices_camera_m;
  for (const Eigen::Vector3f& vertex : mesh.vertices_model_m)
    vertices_camera_m.push_back(camera_from_model * vertex.cast<double>());

  int checked = 0, coverage_differences = 0, away_from_edges = 0;
  double max_error_m = 0.0, max_error_away_from_edges_m = 0.0;
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u) {
      const std::optional<RayHit> expected = rayCastMesh(k, vertices_camera_m, mesh.triangles, u, v);
      const bool rendered = std::isfinite(depth.at(u, v));
      if (rendered != expected.has_value()) {
        ++coverage_differences;
        continue;
      }
      if (!rendered)
        continue;
      const double error_m = std::abs(depth.at(u, v) - expected->z_m);
      max_error_m = std::max(max_error_m, error_m);
      ++checked;
      // Snapping moves edges by up to 1/512 px (a barycentric ~1e-4 on these ~40 px facets); farther from every edge
      // the pixel is on the same facet for both, and the depth is that plane's, exactly.
      if (expected->min_barycentric > 2e-3) {
        max_error_away_from_edges_m = std::max(max_error_away_from_edges_m, error_m);
        ++away_from_edges;
      }
    }
  EXPECT_GT(checked, 50000);
  EXPECT_GT(away_from_edges, 40000);
  EXPECT_LT(max_error_away_from_edges_m, 1e-7); // the float of the output (6e-8 relative) and nothing else
  EXPECT_LT(max_error_m, 2e-6); // on a crease: the neighbouring facet's plane, at most 1/512 px beyond its edge
  // Only centres within 1/512 px of the silhouette can differ from the ray caster.
  EXPECT_LE(coverage_differences, 10);
  std::printf("sphere (%zu triangles): %d pixels, max |depth error| %.3g mm (%.3g mm on the %d pixels away from facet "
              "edges), %d coverage differences\n",
              mesh.numTriangles(), checked, max_error_m * 1e3, max_error_away_from_edges_m * 1e3, away_from_edges,
              coverage_differences);
}

TEST_F(SoftwareRendererTest, PrincipalPointShiftMovesTheImageByTheSamePixels)
{
  expectPrincipalPointShiftIsAnImageShift(renderer, 1e-7);
}

TEST_F(SoftwareRendererTest, EdgesThroughPixelCentresFollowTheTopLeftRuleAsOpenGLDoes)
{
  // Fronto-parallel squares whose edges and diagonals run through pixel centres (corners at integer image
  // coordinates, exact in float and double), split along either diagonal, and each half alone; 100 px wide (drawn row
  // span by row span) and 6 px wide (drawn centre by centre). A centre on an edge belongs to one side only; which one
  // is OpenGL's top-left rule in its y-up window coordinates: the left column and the bottom row of a square are
  // drawn, the right column and the top row are not.
  CameraIntrinsics k;
  k.fx = k.fy = 500.0;
  k.cx = 320.0;
  k.cy = 240.0;
  k.width = 640;
  k.height = 480;
  const Eigen::Isometry3d camera_from_model = pose(Eigen::AngleAxisd::Identity(), Eigen::Vector3d(0.0, 0.0, 1.0));
  const std::vector<std::vector<Eigen::Vector3i>> triangulations = {
      {{0, 1, 3}, {0, 3, 2}}, {{0, 1, 3}}, {{0, 3, 2}}, // split along the diagonal from top left to bottom right
      {{0, 1, 2}, {1, 3, 2}}, {{0, 1, 2}}, {{1, 3, 2}}, // and along the other one
  };
  DepthRenderer vtk;
  vtk.setIntrinsics(k);
  renderer.setIntrinsics(k);
  for (const int half_px : {50, 3}) {
    const float half_m = static_cast<float>(half_px / k.fx);
    TriangleMesh square;
    square.vertices_model_m = {
        {-half_m, -half_m, 0.0f}, {half_m, -half_m, 0.0f}, {-half_m, half_m, 0.0f}, {half_m, half_m, 0.0f}};
    for (std::size_t i = 0; i < triangulations.size(); ++i) {
      SCOPED_TRACE(::testing::Message() << half_px * 2 << " px square, triangulation " << i);
      square.triangles = triangulations[i];
      vtk.setModel(square);
      renderer.setModel(square);
      const DepthFrame software_depth = renderer.render(camera_from_model);
      const FrameDifference against_vtk = difference(software_depth, vtk.render(camera_from_model));
      EXPECT_EQ(against_vtk.coverage_differences, 0u);
      EXPECT_LT(against_vtk.max_abs_m, 1e-6);
      if (square.triangles.size() == 1) {
        // Half a square holds the centres on its diagonal or not, and its two vertical or horizontal edges' share.
        EXPECT_GT(software_depth.countValid(), 0u);
        continue;
      }
      const int left = 320 - half_px, right = 320 + half_px, top = 240 - half_px, bottom = 240 + half_px;
      EXPECT_EQ(software_depth.countValid(), static_cast<std::size_t>(4 * half_px * half_px));
      int wrong = 0;
      for (int v = 0; v < k.height; ++v)
        for (int u = 0; u < k.width; ++u)
          wrong += std::isfinite(software_depth.at(u, v)) != (u >= left && u < right && v > top && v <= bottom) ? 1 : 0;
      EXPECT_EQ(wrong, 0);
    }
  }
}

TEST_F(SoftwareRendererTest, SilhouettesMatchTheVtkBackendPixelForPixel)
{
  const CameraIntrinsics k = testIntrinsics();
  DepthRenderer vtk;
  vtk.setIntrinsics(k);
  renderer.setIntrinsics(k);
  struct Scene
  {
    const char* name;
    TriangleMesh mesh;
    Eigen::Isometry3d camera_from_model;
  };
  const std::vector<Scene> scenes = {
      {"box", makeBoxMesh(Eigen::Vector3d(-0.08, -0.05, -0.06), Eigen::Vector3d(0.08, 0.05, 0.06)),
       pose(Eigen::AngleAxisd(0.5, Eigen::Vector3d(1.0, 2.0, 0.5).normalized()), Eigen::Vector3d(-0.03, 0.02, 0.6))},
      {"sphere 960", makeSphereMesh(0.2, 16, 32),
       pose(Eigen::AngleAxisd(0.3, Eigen::Vector3d(0.2, 1.0, 0.1).normalized()), Eigen::Vector3d(0.01, 0.0, 0.6))},
      {"sphere 101760", makeSphereMesh(0.2, 160, 320),
       pose(Eigen::AngleAxisd(1.1, Eigen::Vector3d(-0.5, 1.0, 0.3).normalized()), Eigen::Vector3d(-0.04, 0.02, 0.7))},
      // Most of these triangles hold no pixel centre or one, decided by the culling phase alone.
      {"sphere 998000", makeSphereMesh(0.2, 500, 1000),
       pose(Eigen::AngleAxisd(0.2, Eigen::Vector3d(1.0, 0.3, 0.0).normalized()), Eigen::Vector3d(0.02, 0.01, 0.65))},
      {"tilted plane", makePlaneMesh(0.25, 0.2, 7),
       pose(Eigen::AngleAxisd(0.6, Eigen::Vector3d(1.0, -0.4, 0.0).normalized()), Eigen::Vector3d(0.02, -0.01, 0.75))},
  };
  for (const Scene& scene : scenes) {
    vtk.setModel(scene.mesh);
    renderer.setModel(scene.mesh);
    const FrameDifference result =
        difference(renderer.render(scene.camera_from_model), vtk.render(scene.camera_from_model));
    EXPECT_GT(result.valid_in_both, 10000u) << scene.name;
    EXPECT_EQ(result.coverage_differences, 0u) << scene.name;
    // The VTK backend's own depth error: its 24-bit depth buffer (1e-4 mm here) and, on facets seen at grazing angles
    // near the silhouette, its float depth interpolation, which can let the back face win the depth test.
    EXPECT_LT(result.median_abs_m, 1e-7) << scene.name;
    EXPECT_LT(result.over_one_micrometre, result.valid_in_both / 1000) << scene.name;
    EXPECT_LT(result.max_abs_m, 2e-4) << scene.name;
    std::printf("%s: %zu pixels in both, %zu coverage differences, |software - vtk| max %.3g mm, median %.3g mm, "
                "over 1 um at %zu pixels\n",
                scene.name, result.valid_in_both, result.coverage_differences, result.max_abs_m * 1e3,
                result.median_abs_m * 1e3, result.over_one_micrometre);
  }
}

TEST_F(SoftwareRendererTest, CastleSimuMatchesTheVtkBackendAndTheDataset)
{
  const CastleSimuDataset dataset(std::string(PCL_CAD_TRACKING_VISP_DATA_DIR) + "/mbt-depth/Castle-simu");
  const TriangleMesh model = loadCadModel(dataset.modelParts());
  std::vector<int> frames(static_cast<std::size_t>(dataset.numFrames()));
  std::iota(frames.begin(), frames.end(), 0);
  ASSERT_EQ(frames.size(), 40u);

  const RenderingCheckResult against_dataset = checkRenderingAgainstCastleSimu(dataset, model, frames, renderer);
  // The VTK backend's bounds in test_castle_simu_rendering.
  EXPECT_LE(against_dataset.pooled.median_abs_m, 0.05e-3);
  EXPECT_LE(against_dataset.pooled.p90_abs_m, 2.0e-3);

  DepthRenderer vtk;
  vtk.setIntrinsics(dataset.depthIntrinsics());
  vtk.setModel(model);
  std::size_t coverage_differences = 0, valid_in_both = 0;
  double max_abs_m = 0.0;
  std::vector<double> medians;
  DepthFrame software_depth, vtk_depth;
  for (const int frame : frames) {
    renderer.render(dataset.depthCameraFromModel(frame), software_depth);
    vtk.render(dataset.depthCameraFromModel(frame), vtk_depth);
    const FrameDifference result = difference(software_depth, vtk_depth);
    EXPECT_GT(result.valid_in_both, 30000u) << "frame " << frame;
    coverage_differences += result.coverage_differences;
    valid_in_both += result.valid_in_both;
    max_abs_m = std::max(max_abs_m, result.max_abs_m);
    medians.push_back(result.median_abs_m);
  }
  const double worst_median_m = *std::max_element(medians.begin(), medians.end());
  EXPECT_LT(max_abs_m, 1e-5);
  EXPECT_LT(worst_median_m, 1e-7);
  // Out of 12 million pixels: a vertex whose float position in OpenGL snaps to the neighbouring 1/256 px.
  EXPECT_LE(coverage_differences, 10u);
  std::printf(
      "Castle-simu, 40 frames: against the dataset median %.4f mm, p90 %.4f mm; against VTK %zu pixels in both, "
      "max |difference| %.3g mm, worst per-frame median %.3g mm, %zu coverage differences\n",
      against_dataset.pooled.median_abs_m * 1e3, against_dataset.pooled.p90_abs_m * 1e3, valid_in_both, max_abs_m * 1e3,
      worst_median_m * 1e3, coverage_differences);
}

TEST(SoftwareRendererNearPlane, ClipsWhatIsNearerAndDrawsWhatIsBehindExactly)
{
  // A floor-like plane running from 0.1 m to beyond 1 m in front of the camera, cut by a 0.3 m near plane: its two
  // triangles straddle the near plane and must be clipped, not dropped.
  const double near_m = 0.3;
  DepthRenderer renderer(DepthRendererBackend::SOFTWARE, near_m);
  const CameraIntrinsics k = testIntrinsics();
  renderer.setIntrinsics(k);
  renderer.setModel(makePlaneMesh(0.6, 0.6));
  const Eigen::Isometry3d camera_from_model =
      pose(Eigen::AngleAxisd(1.1, Eigen::Vector3d::UnitX()), Eigen::Vector3d(0.0, 0.05, 0.6));
  const DepthFrame depth = renderer.render(camera_from_model);

  const Eigen::Vector3d normal_camera = camera_from_model.linear().col(2);
  const Eigen::Vector3d point_camera = camera_from_model.translation();
  int nearer_drawn = 0, behind_checked = 0, behind_missing = 0, nearer_checked = 0;
  double max_error_m = 0.0;
  for (int v = 1; v + 1 < k.height; ++v)
    for (int u = 1; u + 1 < k.width; ++u) {
      const Eigen::Vector3d ray = pixelRay(k, u, v);
      const double z_m = normal_camera.dot(point_camera) / normal_camera.dot(ray);
      const Eigen::Vector3d hit_model = camera_from_model.inverse() * (ray * z_m);
      if (!(z_m > 0.0) || std::abs(hit_model.x()) > 0.59 || std::abs(hit_model.y()) > 0.59)
        continue;
      if (z_m < near_m - 1e-4) {
        ++nearer_checked;
        nearer_drawn += std::isfinite(depth.at(u, v)) ? 1 : 0;
      } else if (z_m > near_m + 1e-4) {
        ++behind_checked;
        if (!std::isfinite(depth.at(u, v)))
          ++behind_missing;
        else
          max_error_m = std::max(max_error_m, std::abs(depth.at(u, v) - z_m));
      }
    }
  EXPECT_GT(nearer_checked, 20000);
  EXPECT_GT(behind_checked, 50000);
  EXPECT_EQ(nearer_drawn, 0);
  EXPECT_EQ(behind_missing, 0);
  EXPECT_LT(max_error_m, 1e-7);
  std::printf("near plane at %.2f m: %d pixels nearer (all empty), %d behind, max |depth error| %.3g mm\n", near_m,
              nearer_checked, behind_checked, max_error_m * 1e3);

  // The VTK backend clips at the same plane.
  DepthRenderer vtk(near_m);
  vtk.setIntrinsics(k);
  vtk.setModel(makePlaneMesh(0.6, 0.6));
  const FrameDifference against_vtk = difference(depth, vtk.render(camera_from_model));
  EXPECT_LT(against_vtk.coverage_differences, 20u); // along the clipped edge only: clip geometry vs clip fragments
  EXPECT_LT(against_vtk.max_abs_m, 1e-6);
  std::printf("against VTK: %zu coverage differences, max |difference| %.3g mm\n", against_vtk.coverage_differences,
              against_vtk.max_abs_m * 1e3);
}

TEST(SoftwareRendererNearPlane, ACameraInsideABoxSeesTheWallsAllAround)
{
  // Every triangle of the room has vertices behind the camera: clipping in homogeneous form must keep what is in front
  // and cover every pixel exactly once with the nearest wall.
  DepthRenderer renderer(DepthRendererBackend::SOFTWARE);
  const CameraIntrinsics k = testIntrinsics();
  renderer.setIntrinsics(k);
  const Eigen::Vector3d min_m(-1.0, -0.8, -1.5), max_m(1.2, 0.9, 2.0);
  renderer.setModel(makeBoxMesh(min_m, max_m));
  const Eigen::Isometry3d camera_from_model =
      pose(Eigen::AngleAxisd(0.4, Eigen::Vector3d(0.2, 1.0, 0.3).normalized()), Eigen::Vector3d(0.1, -0.05, 0.2));
  const DepthFrame depth = renderer.render(camera_from_model);
  const Eigen::Isometry3d model_from_camera = camera_from_model.inverse();
  // From inside, the ray leaves the box through the wall of the nearest slab exit.
  auto exit = [&](int u, int v, int& wall) {
    const Eigen::Vector3d origin = model_from_camera.translation();
    const Eigen::Vector3d direction = model_from_camera.linear() * pixelRay(k, u, v);
    double exit_t = std::numeric_limits<double>::infinity();
    for (int axis = 0; axis < 3; ++axis) {
      if (direction[axis] == 0.0)
        continue;
      const double t = ((direction[axis] > 0.0 ? max_m : min_m)[axis] - origin[axis]) / direction[axis];
      if (t < exit_t) {
        exit_t = t;
        wall = 2 * axis + (direction[axis] > 0.0 ? 1 : 0);
      }
    }
    return exit_t;
  };
  int missing = 0, interior = 0;
  double max_error_m = 0.0, max_interior_error_m = 0.0;
  for (int v = 1; v + 1 < k.height; ++v)
    for (int u = 1; u + 1 < k.width; ++u) {
      int wall = -1;
      const double expected_m = exit(u, v, wall);
      if (!std::isfinite(depth.at(u, v))) {
        ++missing;
        continue;
      }
      const double error_m = std::abs(depth.at(u, v) - expected_m);
      max_error_m = std::max(max_error_m, error_m);
      bool same_wall = true;
      for (int dv = -1; dv <= 1; ++dv)
        for (int du = -1; du <= 1; ++du) {
          int neighbour_wall = -1;
          exit(u + du, v + dv, neighbour_wall);
          same_wall = same_wall && neighbour_wall == wall;
        }
      if (same_wall) {
        max_interior_error_m = std::max(max_interior_error_m, error_m);
        ++interior;
      }
    }
  EXPECT_EQ(missing, 0);
  EXPECT_GT(interior, 250000);
  EXPECT_LT(max_interior_error_m, 5e-7); // the float of the output at up to 2 m, and of the float mesh vertices
  // Along the room's edges a pixel may take the other wall's plane up to 1/512 px beyond the snapped edge, where the
  // walls are seen at grazing angles.
  EXPECT_LT(max_error_m, 1e-4);
  std::printf("inside a box: %d pixels missing, max |depth error| %.3g mm, %.3g mm off the room's edges\n", missing,
              max_error_m * 1e3, max_interior_error_m * 1e3);
}

TEST_F(SoftwareRendererTest, ModelOutOfViewGivesAnEmptyFrameNotAnError)
{
  renderer.setIntrinsics(testIntrinsics());
  renderer.setModel(makeBoxMesh(Eigen::Vector3d::Constant(-0.05), Eigen::Vector3d::Constant(0.05)));
  const Eigen::Vector3d offsets[] = {
      {0.0, 0.0, -1.0}, // behind
      {5.0, 0.0, 1.0},  // right
      {-5.0, 0.0, 1.0}, // left
      {0.0, -5.0, 1.0}, // above
      {0.0, 5.0, 1.0},  // below
  };
  DepthFrame depth(640, 480);
  for (const Eigen::Vector3d& offset : offsets) {
    std::fill(depth.depth_m.begin(), depth.depth_m.end(), 1.0f); // stale content must be overwritten
    renderer.render(pose(Eigen::AngleAxisd::Identity(), offset), depth);
    EXPECT_EQ(depth.countValid(), 0u) << offset.transpose();
  }
  // A 4 mm cube 3 to 7 mm in front of the camera: all of it nearer than the 0.01 m near plane.
  renderer.setModel(makeBoxMesh(Eigen::Vector3d::Constant(-0.002), Eigen::Vector3d::Constant(0.002)));
  EXPECT_EQ(renderer.render(pose(Eigen::AngleAxisd::Identity(), Eigen::Vector3d(0.0, 0.0, 0.005))).countValid(), 0u);
  renderer.setModel(makeBoxMesh(Eigen::Vector3d::Constant(-0.05), Eigen::Vector3d::Constant(0.05)));
  // The same box in view fills pixels, so the empty frames above are not a broken renderer.
  EXPECT_GT(renderer.render(pose(Eigen::AngleAxisd::Identity(), Eigen::Vector3d(0.0, 0.0, 1.0))).countValid(), 1000u);
}

TEST(SoftwareRendererInput, BadInputIsRejectedAsByTheVtkBackend)
{
  for (const DepthRendererBackend backend : {DepthRendererBackend::SOFTWARE, DepthRendererBackend::VTK_OPENGL}) {
    SCOPED_TRACE(toString(backend));
    EXPECT_THROW(DepthRenderer(backend, 0.0), std::invalid_argument);
    DepthRenderer renderer(backend);
    CameraIntrinsics k = testIntrinsics();
    k.fx = -1.0;
    EXPECT_THROW(renderer.setIntrinsics(k), std::invalid_argument);
    k = testIntrinsics();
    k.width = 0;
    EXPECT_THROW(renderer.setIntrinsics(k), std::invalid_argument);
    EXPECT_THROW(renderer.setModel(TriangleMesh()), std::invalid_argument);
    EXPECT_THROW(renderer.render(Eigen::Isometry3d::Identity()), std::logic_error); // no model yet

    const TriangleMesh box = makeBoxMesh(Eigen::Vector3d::Constant(-0.05), Eigen::Vector3d::Constant(0.05));
    renderer.setModel(box);
    EXPECT_THROW(renderer.render(Eigen::Isometry3d::Identity()), std::logic_error); // no intrinsics yet
    renderer.setIntrinsics(testIntrinsics());
    TriangleMesh bad = box;
    bad.triangles[3] = Eigen::Vector3i(0, 1, 8); // one past the last vertex
    EXPECT_THROW(renderer.setModel(bad), std::invalid_argument);
    bad.triangles[3] = Eigen::Vector3i(-1, 1, 2);
    EXPECT_THROW(renderer.setModel(bad), std::invalid_argument);
    bad = box;
    bad.vertices_model_m[5].y() = std::numeric_limits<float>::infinity();
    EXPECT_THROW(renderer.setModel(bad), std::invalid_argument);
    Eigen::Isometry3d not_finite = pose(Eigen::AngleAxisd::Identity(), Eigen::Vector3d(0.0, 0.0, 0.5));
    not_finite.translation().x() = kNaN;
    EXPECT_THROW(renderer.render(not_finite), std::invalid_argument);
    // A rejected model leaves the previous one in place.
    EXPECT_GT(renderer.render(pose(Eigen::AngleAxisd::Identity(), Eigen::Vector3d(0.0, 0.0, 0.5))).countValid(),
              10000u);
  }
}

TEST_F(SoftwareRendererTest, SteadyStateRendersAllocateNothing)
{
#if !defined(__GLIBC__) && !defined(PCL_CAD_TRACKING_TEST_UNDER_ASAN)
  GTEST_SKIP() << "the allocation counter wraps glibc's allocator";
#else
  renderer.setIntrinsics(testIntrinsics());
  renderer.setModel(makeSphereMesh(0.2, 50, 100));
  DepthFrame depth;
  Eigen::Isometry3d camera_from_model = pose(Eigen::AngleAxisd::Identity(), Eigen::Vector3d(0.0, 0.0, 0.6));
  renderer.render(camera_from_model, depth); // sizes the frame and starts the OpenMP threads
  const float* buffer = depth.depth_m.data();

  // The counter itself must see allocations, or a zero below would prove nothing.
  counting_allocations = true;
  allocation_count = 0;
  const DepthFrame allocated = renderer.render(camera_from_model);
  const std::size_t allocations_with_new_frame = allocation_count.load();
  allocation_count = 0;
  for (int frame = 0; frame < 10; ++frame) {
    // A new pose every frame; the last puts the camera inside the sphere, so the clipping path runs too.
    const double distance_m = frame < 9 ? 0.6 : 0.03;
    camera_from_model = pose(Eigen::AngleAxisd(0.05 * frame, Eigen::Vector3d(0.2, 1.0, 0.1).normalized()),
                             Eigen::Vector3d(0.002 * frame, 0.0, distance_m));
    renderer.render(camera_from_model, depth);
  }
  const std::size_t steady_allocations = allocation_count.load();
  counting_allocations = false;

  EXPECT_GE(allocations_with_new_frame, 1u);
  EXPECT_EQ(steady_allocations, 0u);
  EXPECT_EQ(depth.depth_m.data(), buffer);
  EXPECT_GT(allocated.countValid(), 50000u);
  std::printf("allocations: %zu for a render into a new frame, %zu in 10 steady-state renders\n",
              allocations_with_new_frame, steady_allocations);

  // The same promise for a scene of three objects rendered with ids, the caller's pose list reused.
  renderer.setModels({makeSphereMesh(0.1, 30, 60),
                      makeBoxMesh(Eigen::Vector3d::Constant(-0.05), Eigen::Vector3d::Constant(0.05)),
                      makeSphereMesh(0.05, 20, 40)});
  std::vector<Eigen::Isometry3d> camera_from_objects(3, Eigen::Isometry3d::Identity());
  ObjectIdImage ids;
  renderer.render(camera_from_objects, depth, ids); // sizes the id image
  const std::uint16_t* id_buffer = ids.id.data();
  counting_allocations = true;
  allocation_count = 0;
  for (int frame = 0; frame < 10; ++frame) {
    for (int k = 0; k < 3; ++k)
      camera_from_objects[static_cast<std::size_t>(k)] =
          pose(Eigen::AngleAxisd(0.05 * frame + k, Eigen::Vector3d(0.2, 1.0, 0.1).normalized()),
               Eigen::Vector3d(0.12 * (k - 1), 0.002 * frame, frame < 9 ? 0.5 + 0.1 * k : 0.03));
    renderer.render(camera_from_objects, depth, ids);
  }
  const std::size_t steady_scene_allocations = allocation_count.load();
  counting_allocations = false;
  EXPECT_EQ(steady_scene_allocations, 0u);
  EXPECT_EQ(ids.id.data(), id_buffer);
  EXPECT_EQ(depth.depth_m.data(), buffer);
  std::printf("allocations: %zu in 10 steady-state renders of three objects with ids\n", steady_scene_allocations);
#endif
}

TEST_F(SoftwareRendererTest, RendersAreDeterministic)
{
  renderer.setIntrinsics(testIntrinsics());
  renderer.setModel(makeSphereMesh(0.2, 160, 320));
  const Eigen::Isometry3d camera_from_model =
      pose(Eigen::AngleAxisd(0.3, Eigen::Vector3d(0.2, 1.0, 0.1).normalized()), Eigen::Vector3d(0.0, 0.0, 0.6));
  const DepthFrame first = renderer.render(camera_from_model);
  const DepthFrame second = renderer.render(camera_from_model);
  ASSERT_GT(first.countValid(), 50000u);
  std::size_t differing = 0;
  for (std::size_t i = 0; i < first.depth_m.size(); ++i) {
    const bool same =
        (std::isnan(first.depth_m[i]) && std::isnan(second.depth_m[i])) || first.depth_m[i] == second.depth_m[i];
    differing += same ? 0 : 1;
  }
  EXPECT_EQ(differing, 0u);
}
