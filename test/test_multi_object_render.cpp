// Several objects rendered in one pass (DepthRenderer::setModels / render(camera_from_objects, depth, ids)) by both
// backends: mutual occlusion from the joint depth buffer, ids against single-object renders and between the backends,
// the single-object path unchanged, objects out of view, the ids carried down DepthPyramid, and bad input.
#include <pcl/cad_tracking/depth/depth_pyramid.h>
#include <pcl/cad_tracking/depth/object_id_image.h>
#include <pcl/cad_tracking/model/mesh_primitives.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>

#include "renderer_test_support.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

using namespace pcl::cad_tracking;
using namespace pcl::cad_tracking::test;

namespace {

constexpr std::uint16_t kNone = ObjectIdImage::kNone;

Eigen::Isometry3d
pose(const Eigen::AngleAxisd& rotation, const Eigen::Vector3d& translation_m)
{
  Eigen::Isometry3d camera_from_model = Eigen::Isometry3d::Identity();
  camera_from_model.linear() = rotation.toRotationMatrix();
  camera_from_model.translation() = translation_m;
  return camera_from_model;
}

/** A scene of objects and their poses. */
struct Scene
{
  std::vector<TriangleMesh> meshes;
  std::vector<Eigen::Isometry3d> camera_from_objects;
};

/** A box in front that hides part of a sphere behind it, and a third object (a tilted box) off to the side that
 * touches neither. */
Scene
occlusionScene()
{
  Scene scene;
  scene.meshes.push_back(makeBoxMesh(Eigen::Vector3d(-0.04, -0.05, -0.03), Eigen::Vector3d(0.04, 0.05, 0.03)));
  scene.camera_from_objects.push_back(
      pose(Eigen::AngleAxisd(0.4, Eigen::Vector3d(0.3, 1.0, 0.2).normalized()), Eigen::Vector3d(-0.03, 0.0, 0.45)));
  scene.meshes.push_back(makeSphereMesh(0.09, 40, 80));
  scene.camera_from_objects.push_back(
      pose(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()), Eigen::Vector3d(0.04, 0.02, 0.65)));
  scene.meshes.push_back(makeBoxMesh(Eigen::Vector3d::Constant(-0.03), Eigen::Vector3d::Constant(0.03)));
  scene.camera_from_objects.push_back(
      pose(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1.0, 0.5, 0.0).normalized()), Eigen::Vector3d(-0.2, -0.1, 0.6)));
  return scene;
}

/** Two boxes that pass through each other: their surfaces cross along a curve where neither is nearer. */
Scene
interpenetratingScene()
{
  Scene scene;
  scene.meshes.push_back(makeBoxMesh(Eigen::Vector3d(-0.06, -0.04, -0.04), Eigen::Vector3d(0.06, 0.04, 0.04)));
  scene.camera_from_objects.push_back(
      pose(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1.0, 1.0, 0.0).normalized()), Eigen::Vector3d(0.0, 0.0, 0.55)));
  scene.meshes.push_back(makeBoxMesh(Eigen::Vector3d(-0.03, -0.07, -0.03), Eigen::Vector3d(0.03, 0.07, 0.03)));
  scene.camera_from_objects.push_back(
      pose(Eigen::AngleAxisd(-0.5, Eigen::Vector3d(0.2, 0.3, 1.0).normalized()), Eigen::Vector3d(0.02, 0.01, 0.54)));
  return scene;
}

bool
bitIdentical(const DepthFrame& a, const DepthFrame& b)
{
  return a.width == b.width && a.height == b.height && a.depth_m.size() == b.depth_m.size() &&
         std::memcmp(a.depth_m.data(), b.depth_m.data(), a.depth_m.size() * sizeof(float)) == 0;
}

/** The joint render against each object rendered alone by a single-object renderer of the same backend. */
struct AgainstSingleRenders
{
  std::size_t pixels_per_object[3] = {0, 0, 0};
  std::size_t overlapping = 0;            ///< pixels where two objects' single renders both have a surface
  std::size_t depth_not_min = 0;          ///< joint depth differs from the min of the single renders (by > tolerance)
  std::size_t coverage_differences = 0;   ///< joint depth valid where no single render is, or the reverse
  std::size_t id_not_nearest = 0;         ///< id is not the object with the nearest single-render depth
  std::size_t id_not_nearest_decided = 0; ///< of those, where the two depths differ by more than the tolerance
  std::size_t id_none_mismatch = 0;       ///< kNone where the depth is valid or the reverse
  double max_depth_difference_m = 0.0;
};

AgainstSingleRenders
compareWithSingleRenders(DepthRendererBackend backend, const Scene& scene, const DepthFrame& depth,
                         const ObjectIdImage& ids, double tolerance_m)
{
  AgainstSingleRenders result;
  std::vector<DepthFrame> alone;
  DepthRenderer single(backend);
  single.setIntrinsics(testIntrinsics());
  for (std::size_t k = 0; k < scene.meshes.size(); ++k) {
    single.setModel(scene.meshes[k]);
    alone.push_back(single.render(scene.camera_from_objects[k]));
  }
  for (std::size_t i = 0; i < depth.depth_m.size(); ++i) {
    float nearest_m = std::numeric_limits<float>::infinity(), second_m = std::numeric_limits<float>::infinity();
    std::uint16_t nearest = kNone;
    int covering = 0;
    for (std::size_t k = 0; k < alone.size(); ++k) {
      const float z = alone[k].depth_m[i];
      if (!std::isfinite(z))
        continue;
      ++covering;
      if (z < nearest_m) {
        second_m = nearest_m;
        nearest_m = z;
        nearest = static_cast<std::uint16_t>(k);
      } else {
        second_m = std::min(second_m, z);
      }
    }
    result.overlapping += covering > 1 ? 1 : 0;
    const bool joint_valid = std::isfinite(depth.depth_m[i]);
    result.id_none_mismatch += joint_valid != (ids.id[i] != kNone) ? 1 : 0;
    if (joint_valid != (covering > 0)) {
      ++result.coverage_differences;
      continue;
    }
    if (!joint_valid)
      continue;
    if (ids.id[i] < 3)
      ++result.pixels_per_object[ids.id[i]];
    const double difference_m = std::abs(static_cast<double>(depth.depth_m[i]) - nearest_m);
    result.max_depth_difference_m = std::max(result.max_depth_difference_m, difference_m);
    result.depth_not_min += difference_m > tolerance_m ? 1 : 0;
    if (ids.id[i] != nearest) {
      ++result.id_not_nearest;
      result.id_not_nearest_decided += second_m - nearest_m > tolerance_m ? 1 : 0;
    }
  }
  return result;
}

class MultiObjectRender : public ::testing::TestWithParam<DepthRendererBackend>
{
};

std::string
backendName(const ::testing::TestParamInfo<DepthRendererBackend>& info)
{
  return toString(info.param);
}

} // namespace

TEST_P(MultiObjectRender, TheNearestObjectOwnsEachPixelAndTheDepthIsTheMinimumOfTheSingleRenders)
{
  const DepthRendererBackend backend = GetParam();
  const Scene scene = occlusionScene();
  DepthRenderer renderer(backend);
  renderer.setIntrinsics(testIntrinsics());
  renderer.setModels(scene.meshes);
  EXPECT_EQ(renderer.numObjects(), 3u);
  DepthFrame depth;
  ObjectIdImage ids;
  renderer.render(scene.camera_from_objects, depth, ids);
  ASSERT_EQ(ids.width, 640);
  ASSERT_EQ(ids.height, 480);

  // SOFTWARE: every object's planes and coverage are the single render's, so the joint image is the per-pixel minimum
  // exactly. VTK: the joint render's near/far planes span all objects, so its 24-bit depth steps are coarser than a
  // single render's (under 1e-4 mm here), and where two surfaces lie closer than that the depth test may pick either;
  // an id differing from the nearest single render's is allowed only there.
  const double tolerance_m = backend == DepthRendererBackend::SOFTWARE ? 0.0 : 2e-6;
  const AgainstSingleRenders result = compareWithSingleRenders(backend, scene, depth, ids, tolerance_m);
  EXPECT_GT(result.pixels_per_object[0], 5000u);
  EXPECT_GT(result.pixels_per_object[1], 5000u);
  EXPECT_GT(result.pixels_per_object[2], 2000u);
  EXPECT_GT(result.overlapping, 3000u); // the box does hide part of the sphere
  EXPECT_EQ(result.coverage_differences, 0u);
  EXPECT_EQ(result.id_none_mismatch, 0u);
  EXPECT_EQ(result.id_not_nearest_decided, 0u);
  if (backend == DepthRendererBackend::SOFTWARE) {
    EXPECT_EQ(result.depth_not_min, 0u);
    EXPECT_EQ(result.id_not_nearest, 0u);
  } else {
    // On facets seen at grazing angles VTK's float depth interpolation differs between two projections by up to
    // 0.007 mm (measured: 6 of 32,000 pixels); the software backend's bound against VTK is 0.2 mm for the same reason.
    EXPECT_LE(result.depth_not_min, 20u);
    EXPECT_LT(result.max_depth_difference_m, 5e-5);
  }
  std::printf("%s: objects own %zu / %zu / %zu pixels, %zu pixels where two overlap; max |joint - min of single "
              "renders| %.3g mm, ids not the nearest object's at %zu pixels\n",
              toString(backend).c_str(), result.pixels_per_object[0], result.pixels_per_object[1],
              result.pixels_per_object[2], result.overlapping, result.max_depth_difference_m * 1e3,
              result.id_not_nearest);
}

TEST_P(MultiObjectRender, OneObjectThroughTheSceneCallIsBitIdenticalToTheSingleObjectRender)
{
  const DepthRendererBackend backend = GetParam();
  const TriangleMesh sphere = makeSphereMesh(0.2, 50, 100);
  DepthRenderer single(backend), scene(backend);
  single.setIntrinsics(testIntrinsics());
  scene.setIntrinsics(testIntrinsics());
  single.setModel(sphere);
  scene.setModels({sphere});
  DepthFrame single_depth, scene_depth;
  ObjectIdImage ids;
  // The last pose puts the camera inside the sphere, so that the clipping path is compared too.
  for (const double distance_m : {0.6, 0.45, 0.05}) {
    const Eigen::Isometry3d camera_from_model =
        pose(Eigen::AngleAxisd(distance_m, Eigen::Vector3d(0.2, 1.0, 0.1).normalized()),
             Eigen::Vector3d(0.01, -0.02, distance_m));
    single.render(camera_from_model, single_depth);
    scene.render({camera_from_model}, scene_depth, ids);
    EXPECT_GT(single_depth.countValid(), 50000u);
    EXPECT_TRUE(bitIdentical(single_depth, scene_depth)) << "at " << distance_m << " m";
    std::size_t wrong_ids = 0;
    for (std::size_t i = 0; i < ids.id.size(); ++i)
      wrong_ids += ids.id[i] != (std::isfinite(scene_depth.depth_m[i]) ? 0 : kNone) ? 1 : 0;
    EXPECT_EQ(wrong_ids, 0u) << "at " << distance_m << " m";
  }
}

TEST_P(MultiObjectRender, ObjectsOutOfViewOwnNoPixel)
{
  const DepthRendererBackend backend = GetParam();
  const TriangleMesh box = makeBoxMesh(Eigen::Vector3d::Constant(-0.05), Eigen::Vector3d::Constant(0.05));
  const Scene scene = occlusionScene();
  DepthRenderer renderer(backend);
  renderer.setIntrinsics(testIntrinsics());
  const TriangleMesh tiny_box = makeBoxMesh(Eigen::Vector3d::Constant(-0.002), Eigen::Vector3d::Constant(0.002));
  renderer.setModels({box, scene.meshes[1], box, tiny_box});
  const Eigen::Isometry3d in_view = scene.camera_from_objects[1];
  const std::vector<Eigen::Isometry3d> poses = {
      pose(Eigen::AngleAxisd::Identity(), Eigen::Vector3d(0.0, 0.0, -1.0)), // behind the camera
      in_view,                                                              //
      pose(Eigen::AngleAxisd::Identity(), Eigen::Vector3d(5.0, 0.0, 0.6)),  // far to the right
      pose(Eigen::AngleAxisd::Identity(), Eigen::Vector3d(0.0, 0.0, 0.005)) // all nearer than the 1 cm near plane
  };
  DepthFrame depth;
  ObjectIdImage ids;
  renderer.render(poses, depth, ids);
  EXPECT_EQ(ids.count(0), 0u);
  EXPECT_EQ(ids.count(2), 0u);
  EXPECT_EQ(ids.count(3), 0u);
  EXPECT_EQ(ids.count(1), depth.countValid());
  EXPECT_GT(ids.count(1), 10000u);
  DepthRenderer single(backend);
  single.setIntrinsics(testIntrinsics());
  single.setModel(scene.meshes[1]);
  const DepthFrame alone = single.render(in_view);
  if (backend == DepthRendererBackend::SOFTWARE) {
    EXPECT_TRUE(bitIdentical(depth, alone));
  } else {
    // The object to the right is in front of the near plane and so widens the fitted depth range a little.
    std::size_t coverage_differences = 0;
    double max_difference_m = 0.0;
    for (std::size_t i = 0; i < depth.depth_m.size(); ++i) {
      coverage_differences += std::isfinite(depth.depth_m[i]) != std::isfinite(alone.depth_m[i]) ? 1 : 0;
      if (std::isfinite(depth.depth_m[i]) && std::isfinite(alone.depth_m[i]))
        max_difference_m =
            std::max(max_difference_m, std::abs(static_cast<double>(depth.depth_m[i]) - alone.depth_m[i]));
    }
    EXPECT_EQ(coverage_differences, 0u);
    EXPECT_LT(max_difference_m, 2e-6);
  }

  // Every object out of view: an empty frame, not an error, and stale contents overwritten.
  std::fill(depth.depth_m.begin(), depth.depth_m.end(), 1.0f);
  std::fill(ids.id.begin(), ids.id.end(), std::uint16_t{1});
  renderer.render({poses[0], poses[0], poses[2], poses[3]}, depth, ids);
  EXPECT_EQ(depth.countValid(), 0u);
  EXPECT_EQ(ids.count(kNone), ids.id.size());
}

TEST_P(MultiObjectRender, BadInputIsRefusedWithAReason)
{
  const DepthRendererBackend backend = GetParam();
  DepthRenderer renderer(backend);
  const Scene scene = occlusionScene();
  DepthFrame depth;
  ObjectIdImage ids;
  EXPECT_THROW(renderer.render(scene.camera_from_objects, depth, ids), std::logic_error); // no model yet
  renderer.setIntrinsics(testIntrinsics());
  auto message = [](auto&& call) {
    try {
      call();
    } catch (const std::invalid_argument& error) {
      return std::string(error.what());
    }
    return std::string("no std::invalid_argument");
  };
  EXPECT_NE(message([&] { renderer.setModels({}); }).find("empty"), std::string::npos);
  std::vector<TriangleMesh> with_empty = scene.meshes;
  with_empty[1] = TriangleMesh();
  EXPECT_NE(message([&] { renderer.setModels(with_empty); }).find("object 1 has no triangles"), std::string::npos);
  std::vector<TriangleMesh> with_bad_index = scene.meshes;
  with_bad_index[2].triangles[0] = Eigen::Vector3i(0, 1, 99);
  EXPECT_NE(message([&] { renderer.setModels(with_bad_index); }).find("object 2"), std::string::npos);
  EXPECT_EQ(renderer.numObjects(), 0u); // nothing was accepted
  EXPECT_THROW(renderer.render(scene.camera_from_objects, depth, ids), std::logic_error);

  renderer.setModels(scene.meshes);
  std::vector<Eigen::Isometry3d> too_few(scene.camera_from_objects.begin(), scene.camera_from_objects.end() - 1);
  EXPECT_NE(message([&] { renderer.render(too_few, depth, ids); }).find("2 poses for 3 objects"), std::string::npos);
  std::vector<Eigen::Isometry3d> not_finite = scene.camera_from_objects;
  not_finite[2].translation().y() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(message([&] { renderer.render(not_finite, depth, ids); }).find("camera_from_objects[2] is not finite"),
            std::string::npos);
  // The single-object call cannot mean anything for three objects.
  EXPECT_THROW(renderer.render(scene.camera_from_objects[0], depth), std::logic_error);
  // A rejected list leaves the accepted scene in place.
  EXPECT_THROW(renderer.setModels(with_empty), std::invalid_argument);
  EXPECT_EQ(renderer.numObjects(), 3u);
  renderer.render(scene.camera_from_objects, depth, ids);
  EXPECT_GT(ids.count(2), 1000u);
}

TEST_P(MultiObjectRender, ExactTiesGoToTheLowerIndexWhateverTheThreadCount)
{
  // Objects 1 and 2 are the same box at the same pose, so every one of their pixels is an exact depth tie; object 0, a
  // sphere in front of part of them, must still win where it is nearer.
  const DepthRendererBackend backend = GetParam();
  const TriangleMesh box = makeBoxMesh(Eigen::Vector3d(-0.08, -0.06, -0.05), Eigen::Vector3d(0.08, 0.06, 0.05));
  const Eigen::Isometry3d box_pose =
      pose(Eigen::AngleAxisd(0.5, Eigen::Vector3d(1.0, 2.0, 0.5).normalized()), Eigen::Vector3d(0.0, 0.0, 0.7));
  DepthRenderer renderer(backend);
  renderer.setIntrinsics(testIntrinsics());
  renderer.setModels({makeSphereMesh(0.05, 20, 40), box, box});
  const std::vector<Eigen::Isometry3d> poses = {pose(Eigen::AngleAxisd::Identity(), Eigen::Vector3d(0.06, 0.0, 0.5)),
                                                box_pose, box_pose};
  DepthFrame depth;
  ObjectIdImage ids;
  renderer.render(poses, depth, ids);
  EXPECT_GT(ids.count(0), 3000u);
  EXPECT_GT(ids.count(1), 8000u);
  EXPECT_EQ(ids.count(2), 0u);
#ifdef _OPENMP
  if (backend == DepthRendererBackend::SOFTWARE) {
    // One thread walks the triangles in another order than several (other bands, other chunks): same ids.
    const int threads = omp_get_max_threads();
    omp_set_num_threads(1);
    DepthFrame one_thread_depth;
    ObjectIdImage one_thread_ids;
    renderer.render(poses, one_thread_depth, one_thread_ids);
    omp_set_num_threads(threads);
    EXPECT_EQ(one_thread_ids.id, ids.id);
    EXPECT_TRUE(bitIdentical(one_thread_depth, depth));
  }
#endif
}

INSTANTIATE_TEST_SUITE_P(Backends, MultiObjectRender,
                         ::testing::Values(DepthRendererBackend::SOFTWARE, DepthRendererBackend::VTK_OPENGL),
                         backendName);

TEST(MultiObjectRenderBackends, IdsAgreeBetweenSoftwareAndVtkButForAFewSilhouettePixels)
{
  DepthRenderer software(DepthRendererBackend::SOFTWARE), vtk(DepthRendererBackend::VTK_OPENGL);
  software.setIntrinsics(testIntrinsics());
  vtk.setIntrinsics(testIntrinsics());
  std::size_t total_differences = 0;
  for (const bool interpenetrating : {false, true}) {
    const Scene scene = interpenetrating ? interpenetratingScene() : occlusionScene();
    software.setModels(scene.meshes);
    vtk.setModels(scene.meshes);
    DepthFrame software_depth, vtk_depth;
    ObjectIdImage software_ids, vtk_ids;
    software.render(scene.camera_from_objects, software_depth, software_ids);
    vtk.render(scene.camera_from_objects, vtk_depth, vtk_ids);
    std::size_t id_differences = 0, coverage_differences = 0, vtk_none_mismatch = 0, owned = 0;
    for (std::size_t i = 0; i < software_ids.id.size(); ++i) {
      coverage_differences += std::isfinite(software_depth.depth_m[i]) != std::isfinite(vtk_depth.depth_m[i]) ? 1 : 0;
      // Every colour VTK read back decoded to an object (no blend, no dithering): kNone exactly where no depth.
      vtk_none_mismatch += std::isfinite(vtk_depth.depth_m[i]) != (vtk_ids.id[i] != kNone) ? 1 : 0;
      id_differences += software_ids.id[i] != vtk_ids.id[i] ? 1 : 0;
      owned += software_ids.id[i] != kNone ? 1 : 0;
    }
    EXPECT_GT(owned, 10000u);
    EXPECT_EQ(vtk_none_mismatch, 0u);
    // Silhouettes against the background match pixel for pixel (test_software_renderer), and so do the contours
    // between objects: measured on Mesa llvmpipe, 0 differing ids in both scenes, the crossing curve of the
    // interpenetrating boxes included. The bound leaves room for one vertex snapping differently (as on Castle-simu).
    EXPECT_LE(coverage_differences, 2u);
    EXPECT_LE(id_differences, 2u);
    total_differences += id_differences;
    std::printf("%s: %zu owned pixels, ids differ at %zu, coverage at %zu\n",
                interpenetrating ? "interpenetrating boxes" : "occlusion scene", owned, id_differences,
                coverage_differences);
  }
  EXPECT_LE(total_differences, 2u);
}

TEST(MultiObjectPyramid, IdsFollowTheDepthDownEveryLevelAndNoCoarseDepthMixesTwoObjects)
{
  const Scene scene = interpenetratingScene();
  Scene both = occlusionScene();
  DepthRenderer renderer(DepthRendererBackend::SOFTWARE);
  const CameraIntrinsics k = testIntrinsics();
  renderer.setIntrinsics(k);
  renderer.setModels(both.meshes);
  DepthFrame depth;
  ObjectIdImage ids;
  renderer.render(both.camera_from_objects, depth, ids);
  DepthPyramidOptions options = DepthPyramidOptions::forRenderedDepth();
  // A band wide enough to reach from the box to the sphere behind it (20 cm), so that the id-less rule would average
  // across the two objects and the id rule has to keep them apart.
  options.downsample_depth_band_m = 0.3f;
  DepthPyramid pyramid, without_ids;
  pyramid.build(depth, k, &ids, options);
  without_ids.build(depth, k, options);
  ASSERT_EQ(pyramid.numLevels(), 3);
  std::size_t mixed_blocks = 0, differing_from_idless = 0;
  for (int l = 0; l < pyramid.numLevels(); ++l) {
    const DepthPyramidLevel& level = pyramid.level(l);
    ASSERT_EQ(level.object_id.width, level.depth.width);
    ASSERT_EQ(level.object_id.height, level.depth.height);
    EXPECT_EQ(without_ids.level(l).object_id.id.size(), 0u); // no ids asked for, none made
    std::size_t none_mismatch = 0;
    for (std::size_t i = 0; i < level.object_id.id.size(); ++i)
      none_mismatch += std::isfinite(level.depth.depth_m[i]) != (level.object_id.id[i] != kNone) ? 1 : 0;
    EXPECT_EQ(none_mismatch, 0u) << "level " << l;
    EXPECT_GT(level.object_id.count(0), 0u) << "level " << l;
    EXPECT_GT(level.object_id.count(1), 0u) << "level " << l;
    if (l == 0) {
      EXPECT_EQ(level.object_id.id, ids.id);
      continue;
    }
    // Each coarse pixel against its fine block: the owner is the nearest sample's, and the depth is the mean of the
    // owner's samples only, so it lies within their range (never between two objects).
    const DepthPyramidLevel& fine = pyramid.level(l - 1);
    DepthFrame idless_rule; // the id-less rule applied to the same fine level
    downsampleDepth(fine.depth, idless_rule, options.downsample_depth_band_m);
    std::size_t wrong_owner = 0, outside_owner_range = 0, differing_unmixed = 0;
    for (int v = 0; v < level.depth.height; ++v)
      for (int u = 0; u < level.depth.width; ++u) {
        float nearest_m = std::numeric_limits<float>::infinity(), owner_min_m = nearest_m, owner_max_m = -nearest_m;
        std::uint16_t nearest = kNone;
        bool mixed = false;
        std::uint16_t first = kNone;
        for (int dv = 0; dv < 2; ++dv)
          for (int du = 0; du < 2; ++du) {
            const float z = fine.depth.at(2 * u + du, 2 * v + dv);
            const std::uint16_t id = fine.object_id.at(2 * u + du, 2 * v + dv);
            if (!std::isfinite(z))
              continue;
            mixed = mixed || (first != kNone && id != first);
            first = id;
            if (z < nearest_m || (z == nearest_m && id < nearest)) {
              nearest_m = z;
              nearest = id;
            }
          }
        const std::uint16_t owner = level.object_id.at(u, v);
        wrong_owner += owner != nearest ? 1 : 0;
        if (owner == kNone)
          continue;
        for (int dv = 0; dv < 2; ++dv)
          for (int du = 0; du < 2; ++du)
            if (fine.object_id.at(2 * u + du, 2 * v + dv) == owner) {
              owner_min_m = std::min(owner_min_m, fine.depth.at(2 * u + du, 2 * v + dv));
              owner_max_m = std::max(owner_max_m, fine.depth.at(2 * u + du, 2 * v + dv));
            }
        const float z = level.depth.at(u, v);
        outside_owner_range += (z < owner_min_m || z > owner_max_m) ? 1 : 0;
        mixed_blocks += mixed ? 1 : 0;
        const bool differs = z != idless_rule.at(u, v);
        differing_from_idless += differs ? 1 : 0;
        differing_unmixed += differs && !mixed ? 1 : 0;
      }
    EXPECT_EQ(differing_unmixed, 0u) << "level " << l;
    EXPECT_EQ(wrong_owner, 0u) << "level " << l;
    EXPECT_EQ(outside_owner_range, 0u) << "level " << l;
  }
  // The rule only matters where blocks mix objects (elsewhere it is the id-less rule bit for bit, checked above), and
  // there it does change the depth the id-less rule would give.
  EXPECT_GT(mixed_blocks, 50u);
  EXPECT_GT(differing_from_idless, 0u);
  EXPECT_LE(differing_from_idless, mixed_blocks);
  std::printf("pyramid: %zu coarse pixels from blocks mixing objects, %zu of them differ from the id-less average\n",
              mixed_blocks, differing_from_idless);

  // One object: the pyramid with ids is the id-less pyramid, bit for bit, at every level.
  renderer.setModels({scene.meshes[0]});
  renderer.render({scene.camera_from_objects[0]}, depth, ids);
  pyramid.build(depth, k, &ids, DepthPyramidOptions::forRenderedDepth());
  without_ids.build(depth, k, DepthPyramidOptions::forRenderedDepth());
  for (int l = 0; l < pyramid.numLevels(); ++l) {
    EXPECT_TRUE(bitIdentical(pyramid.level(l).depth, without_ids.level(l).depth)) << "level " << l;
    EXPECT_EQ(pyramid.level(l).maps.num_valid_points, without_ids.level(l).maps.num_valid_points) << "level " << l;
  }

  // An id image of another size is refused.
  ObjectIdImage wrong_size(320, 240);
  EXPECT_THROW(pyramid.build(depth, k, &wrong_size), std::invalid_argument);
}

TEST(MultiObjectPyramid, AMixedBlockAveragesTheNearestObjectsSamplesOnly)
{
  // Box (object 0) at 1.00 and 1.01 m, sphere (object 1) at 1.02 m beside it, all within the 3 cm band.
  DepthFrame fine(2, 2);
  ObjectIdImage fine_ids(2, 2);
  fine.depth_m = {1.00f, 1.02f, 1.01f, std::numeric_limits<float>::quiet_NaN()};
  fine_ids.id = {0, 1, 0, 1};
  DepthFrame coarse, coarse_idless;
  ObjectIdImage coarse_ids;
  downsampleDepthWithIds(fine, fine_ids, coarse, coarse_ids, 0.03f);
  downsampleDepth(fine, coarse_idless, 0.03f);
  ASSERT_EQ(coarse.depth_m.size(), 1u);
  EXPECT_EQ(coarse_ids.id[0], 0);
  EXPECT_FLOAT_EQ(coarse.depth_m[0], (1.00f + 1.01f) / 2.0f);
  EXPECT_FLOAT_EQ(coarse_idless.depth_m[0], (1.00f + 1.02f + 1.01f) / 3.0f);
  // Equally near samples of two objects: the lower index, as the renderer's tie rule.
  fine.depth_m = {1.00f, 1.00f, 1.00f, 1.00f};
  fine_ids.id = {3, 2, 3, 2};
  downsampleDepthWithIds(fine, fine_ids, coarse, coarse_ids, 0.03f);
  EXPECT_EQ(coarse_ids.id[0], 2);
  EXPECT_THROW(downsampleDepthWithIds(fine, ObjectIdImage(4, 2), coarse, coarse_ids, 0.03f), std::invalid_argument);
}
