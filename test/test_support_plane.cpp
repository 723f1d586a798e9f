// The support plane: found by PCL's sample consensus on a simulated sensor's table and on ViSP's real castel frame,
// then carried by MultiObjectTracker as a surface of the joint render that follows the camera and owns the table.
#include <pcl/cad_tracking/initialization/support_plane.h>
#include <pcl/cad_tracking/io/depth_sequence.h>
#include <pcl/cad_tracking/model/cad_model_io.h>
#include <pcl/cad_tracking/model/mesh_primitives.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/simulation/depth_sensor_model.h>
#include <pcl/cad_tracking/tracker/multi_object_tracker.h>

#include "registration_test_support.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

using namespace pcl::cad_tracking;

namespace {

constexpr double kPi = 3.14159265358979323846;

CameraIntrinsics
camera()
{
  return pcl::cad_tracking::test::vgaCamera525();
}

/** The table z = 0 of the world seen as a plane of the camera: camera_from_world maps the world's points. */
Eigen::Vector4d
tableInCamera(const Eigen::Isometry3d& camera_from_world)
{
  return normalizedPlane(transformPlane(Eigen::Vector4d(0.0, 0.0, 1.0, 0.0), camera_from_world.matrix()));
}

double
angleBetweenDeg(const Eigen::Vector4d& a, const Eigen::Vector4d& b)
{
  return std::acos(std::min(1.0, a.head<3>().dot(b.head<3>()))) * 180.0 / kPi;
}

/** A camera `distance_m` from the world's origin, looking at it from `elevation_deg` above the table, turned
 * `azimuth_deg` about the world's z. */
Eigen::Isometry3d
cameraFromWorldLookingDown(double distance_m, double elevation_deg, double azimuth_deg)
{
  const double elevation = elevation_deg * kPi / 180.0, azimuth = azimuth_deg * kPi / 180.0;
  const Eigen::Vector3d eye(distance_m * std::cos(elevation) * std::cos(azimuth),
                            distance_m * std::cos(elevation) * std::sin(azimuth), distance_m * std::sin(elevation));
  const Eigen::Vector3d forward = (-eye).normalized();
  const Eigen::Vector3d right = forward.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d down = forward.cross(right);
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();
  world_from_camera.linear().col(0) = right;
  world_from_camera.linear().col(1) = down;
  world_from_camera.linear().col(2) = forward;
  world_from_camera.translation() = eye;
  return world_from_camera.inverse();
}

/** A table (1.2 x 1.0 m, z = 0) with a 10 cm box and a 5 x 5 x 20 cm post standing on it, in the world frame. */
struct TableScene
{
  TriangleMesh table = makePlaneMesh(0.6, 0.5, 4);
  TriangleMesh box = makeBoxMesh(Eigen::Vector3d(-0.05, -0.05, 0.0), Eigen::Vector3d(0.05, 0.05, 0.1));
  TriangleMesh post = makeBoxMesh(Eigen::Vector3d(-0.025, -0.025, 0.0), Eigen::Vector3d(0.025, 0.025, 0.2));
  Eigen::Isometry3d world_from_box = Eigen::Isometry3d(Eigen::Translation3d(0.0, 0.0, 0.0));
  Eigen::Isometry3d world_from_post = Eigen::Isometry3d(Eigen::Translation3d(0.12, 0.06, 0.0));

  /** The ideal depth and ids of table, box and post (ids 0, 1, 2). */
  DepthFrame render(const Eigen::Isometry3d& camera_from_world, ObjectIdImage* ids_out = nullptr) const
  {
    DepthRenderer renderer(DepthRendererBackend::SOFTWARE);
    renderer.setIntrinsics(camera());
    renderer.setModels({table, box, post});
    DepthFrame depth;
    ObjectIdImage ids;
    renderer.render({camera_from_world, camera_from_world * world_from_box, camera_from_world * world_from_post},
                    depth, ids);
    if (ids_out != nullptr)
      *ids_out = ids;
    return depth;
  }
};

} // namespace

TEST(SupportPlane, PlaneTextIsReadNormalizedAndRefusedWithItsProblem)
{
  const Eigen::Vector4d plane = parsePlaneText("0,0,-2,1", "-support_plane");
  // z = 0.5, with the unit normal towards the camera (the origin): -z + 0.5 = 0.
  EXPECT_NEAR(plane[2], -1.0, 1e-12);
  EXPECT_NEAR(plane[3], 0.5, 1e-12);
  const Eigen::Vector4d spaced = parsePlaneText(" 0 ; 3 ; 4 ; -10 ", "p");
  EXPECT_NEAR(spaced[1], -0.6, 1e-12);
  EXPECT_NEAR(spaced[2], -0.8, 1e-12);
  EXPECT_NEAR(spaced[3], 2.0, 1e-12);
  const auto message = [](const std::string& text) {
    try {
      parsePlaneText(text, "-support_plane");
    } catch (const std::invalid_argument& error) {
      return std::string(error.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(message("1,2,3").find("expected 4 numbers"), std::string::npos) << message("1,2,3");
  EXPECT_NE(message("0,0,0,1").find("normal (A,B,C) must not be zero"), std::string::npos);
  EXPECT_NE(message("0,0,x,1").find("'x' is not a finite number"), std::string::npos);
  EXPECT_NE(message("0,0,nan,1").find("is not a finite number"), std::string::npos);
  EXPECT_NE(message("1,0,0,1e999").find("is not a finite number"), std::string::npos);
  EXPECT_EQ(message("1,2,3").rfind("-support_plane", 0), 0u);
}

TEST(SupportPlane, ATransformedPlaneHoldsTheTransformedPoints)
{
  const Eigen::Vector4d plane = normalizedPlane(Eigen::Vector4d(0.2, -0.9, -0.4, 0.7));
  Eigen::Isometry3d new_from_old = Eigen::Isometry3d::Identity();
  new_from_old.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1.0, 2.0, -0.5).normalized()).toRotationMatrix();
  new_from_old.translation() = Eigen::Vector3d(0.3, -0.1, 0.25);
  const Eigen::Vector4d moved = transformPlane(plane, new_from_old.matrix());
  EXPECT_NEAR(moved.head<3>().norm(), 1.0, 1e-12);
  const Eigen::Vector3d normal = plane.head<3>();
  const Eigen::Vector3d u = normal.unitOrthogonal(), w = normal.cross(u);
  for (const double a : {-1.0, 0.0, 2.5})
    for (const double b : {-0.3, 1.7}) {
      const Eigen::Vector3d on_plane = -plane[3] * normal + a * u + b * w;
      EXPECT_NEAR(normal.dot(on_plane) + plane[3], 0.0, 1e-12);
      const Eigen::Vector3d p = new_from_old * on_plane;
      EXPECT_NEAR(moved.head<3>().dot(p) + moved[3], 0.0, 1e-12);
    }
}

TEST(SupportPlane, FoundOnASimulatedSensorsTableBesideObjects)
{
  const TableScene scene;
  const Eigen::Isometry3d camera_from_world = cameraFromWorldLookingDown(0.7, 45.0, -80.0);
  const Eigen::Vector4d truth = tableInCamera(camera_from_world);
  ObjectIdImage ids;
  const DepthFrame ideal = scene.render(camera_from_world, &ids);
  for (const DepthSensorPreset preset : {DepthSensorPreset::kinect_v1, DepthSensorPreset::realsense_d435}) {
    DepthSensorModel model = depthSensorModel(preset);
    model.intrinsics.distortion = BrownConradyDistortion(); // the test's intrinsics are the raw frame's
    const DepthFrame raw = DepthSensorSimulator(model, camera()).simulate(ideal, 7);
    const SupportPlaneResult found = findSupportPlane(raw, camera());
    ASSERT_TRUE(found.found) << toString(preset) << ": " << found.reason;
    const double angle_deg = angleBetweenDeg(found.plane_camera, truth);
    const double offset_mm = 1e3 * std::abs(found.plane_camera[3] - truth[3]);
    std::printf("%s: plane %.3f deg / %.2f mm from the table, %zu of %zu points, RMS %.2f mm\n",
                toString(preset).c_str(), angle_deg, offset_mm, found.inliers, found.candidate_points,
                1e3 * found.rms_m);
    EXPECT_LT(angle_deg, 0.5) << toString(preset);
    EXPECT_LT(offset_mm, 3.0) << toString(preset);
    EXPECT_GT(found.inliers, found.candidate_points / 2) << toString(preset);
    EXPECT_LT(found.rms_m, 0.006) << toString(preset);
  }
}

TEST(SupportPlane, FoundOrRefusedAsTheFrameAllows)
{
  const CameraIntrinsics intrinsics = camera();
  const DepthFrame empty(intrinsics.width, intrinsics.height);
  const SupportPlaneResult on_nothing = findSupportPlane(empty, intrinsics);
  EXPECT_FALSE(on_nothing.found);
  EXPECT_NE(on_nothing.reason.find("fewer than 3 valid depth points"), std::string::npos) << on_nothing.reason;

  // The table's pixels taken out as explained: nothing of it is left to find.
  const TableScene scene;
  const Eigen::Isometry3d camera_from_world = cameraFromWorldLookingDown(0.7, 45.0, -80.0);
  ObjectIdImage ids;
  const DepthFrame table = scene.render(camera_from_world, &ids);
  ObjectIdImage table_explained = ids;
  for (std::uint16_t& id : table_explained.id)
    id = id == 0 ? 0 : ObjectIdImage::kNone;
  const Eigen::Vector4d table_plane = tableInCamera(camera_from_world);
  const SupportPlaneResult with_table = findSupportPlane(table, intrinsics);
  ASSERT_TRUE(with_table.found);
  EXPECT_LT(angleBetweenDeg(with_table.plane_camera, table_plane), 0.01);
  // Without the table, the largest plane left is a face of the box or the post (of at least 20 % of the points).
  const SupportPlaneResult without_table = findSupportPlane(table, intrinsics, &table_explained);
  ASSERT_TRUE(without_table.found) << without_table.reason;
  EXPECT_TRUE(angleBetweenDeg(without_table.plane_camera, table_plane) > 45.0 ||
              std::abs(without_table.plane_camera[3] - table_plane[3]) > 0.05);
  EXPECT_LT(without_table.candidate_points, with_table.candidate_points / 5);
  // Everything explained: nothing left.
  ObjectIdImage all_explained = ids;
  std::fill(all_explained.id.begin(), all_explained.id.end(), std::uint16_t(0));
  const SupportPlaneResult nothing_left = findSupportPlane(table, intrinsics, &all_explained);
  EXPECT_FALSE(nothing_left.found);
  EXPECT_EQ(nothing_left.candidate_points, 0u);

  CameraIntrinsics small = intrinsics;
  small.width = 320;
  EXPECT_THROW(findSupportPlane(table, small), std::invalid_argument);
  SupportPlaneSearchOptions bad;
  bad.pixel_step = 0;
  EXPECT_THROW(findSupportPlane(table, intrinsics, nullptr, bad), std::invalid_argument);
  bad = SupportPlaneSearchOptions();
  bad.distance_threshold_m = std::nan("");
  EXPECT_THROW(findSupportPlane(table, intrinsics, nullptr, bad), std::invalid_argument);
}

TEST(SupportPlane, NoPlaneThatCutsIntoCastelsCastleIsTakenInItsRealFrames)
{
  const std::string root = vispCastelDefaultRoot();
  if (!std::filesystem::exists(root))
    GTEST_SKIP() << "no ViSP castel data at " << root << " (Debian package visp-images-data)";
  const std::unique_ptr<DepthSequence> castel = openVispCastelSequence(root);
  const std::optional<Eigen::Isometry3d> camera_from_model = castel->initialCameraFromModel();
  ASSERT_TRUE(camera_from_model.has_value());
  const TriangleMesh model = loadCadModel(castel->modelParts());
  // castel's SR300 sees the castle's table at about 67 degrees from its normal (the model's +y, on which it stands),
  // and little of it: the largest planes beside the castle (RANSAC on the pixels its render at the known pose leaves)
  // are other surfaces, each of which cuts into the castle. A tracker that took one would render it over the
  // castle's lower part; it takes none, says why, and tracks the castle as with no plane.
  const SequenceFrame first = castel->frame(0);
  ASSERT_TRUE(first.readable()) << first.read_error;
  DepthRenderer renderer(DepthRendererBackend::SOFTWARE);
  renderer.setIntrinsics(castel->intrinsics());
  renderer.setModels({model});
  DepthFrame rendered;
  ObjectIdImage ids;
  renderer.render(std::vector<Eigen::Isometry3d>{*camera_from_model}, rendered, ids);
  const SupportPlaneResult largest = findSupportPlane(first.depth, castel->intrinsics(), &ids);
  ASSERT_TRUE(largest.found) << largest.reason;
  double lowest_m = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3f& vertex : model.vertices_model_m)
    lowest_m = std::min(lowest_m, largest.plane_camera.head<3>().dot(*camera_from_model * vertex.cast<double>()) +
                                      largest.plane_camera[3]);
  const Eigen::Vector3d up_camera = camera_from_model->linear() * Eigen::Vector3d::UnitY();
  std::printf("castel frame 0: the largest plane beside the castle, %zu of %zu points, is %.1f deg from the castle's "
              "up and cuts %.1f mm into it\n",
              largest.inliers, largest.candidate_points,
              std::acos(std::min(1.0, std::abs(up_camera.dot(largest.plane_camera.head<3>())))) * 180.0 / kPi,
              -1e3 * lowest_m);
  EXPECT_LT(lowest_m, -0.02);

  TrackerOptions options;
  options.renderer_backend = DepthRendererBackend::SOFTWARE;
  MultiObjectTracker with_search({{"castle", model}}, castel->intrinsics(), options);
  MultiObjectTracker without({{"castle", model}}, castel->intrinsics(), options);
  with_search.reset(0, *camera_from_model);
  without.reset(0, *camera_from_model);
  with_search.findSupportPlane();
  std::vector<TrackingReport> reports, reports_without;
  for (int f = 0; f < 5; ++f) {
    const SequenceFrame frame = castel->frame(f);
    with_search.track(frame.depth, reports);
    without.track(frame.depth, reports_without);
    ASSERT_FALSE(with_search.hasSupportPlane()) << "frame " << f;
    if (f == 0) {
      EXPECT_NE(with_search.lastSupportPlaneReport().note.find("the plane 1 found would cut into \"castle\""),
                std::string::npos)
          << with_search.lastSupportPlaneReport().note;
    }
    EXPECT_TRUE(reports[0].tracked) << "frame " << f << ": " << reports[0].failure_reason;
    EXPECT_LT((with_search.pose(0).matrix() - without.pose(0).matrix()).cwiseAbs().maxCoeff(), 1e-9) << "frame " << f;
  }
}

TEST(SupportPlane, TheTrackerCarriesThePlaneWithTheCameraAndGivesItTheTablesPixels)
{
  const TableScene scene;
  const std::vector<MultiObjectTracker::Object> objects = {{"box", scene.box}, {"post", scene.post}};
  TrackerOptions options;
  options.renderer_backend = DepthRendererBackend::SOFTWARE;
  MultiObjectTracker tracker(objects, camera(), options);
  const auto cameraAt = [](int f) { return cameraFromWorldLookingDown(0.7 - 0.004 * f, 45.0 + 0.3 * f, -80.0 + 0.6 * f); };
  tracker.reset(0, cameraAt(0) * scene.world_from_box);
  tracker.reset(1, cameraAt(0) * scene.world_from_post);
  tracker.findSupportPlane();
  EXPECT_FALSE(tracker.hasSupportPlane()); // found at the next frame
  std::vector<TrackingReport> reports;
  double worst_angle_deg = 0.0, worst_offset_mm = 0.0, worst_box_mm = 0.0;
  int refitted = 0;
  for (int f = 1; f <= 20; ++f) {
    ObjectIdImage truth_ids;
    const DepthFrame raw = scene.render(cameraAt(f), &truth_ids);
    tracker.track(raw, reports);
    const MultiObjectTracker::SupportPlaneReport& plane = tracker.lastSupportPlaneReport();
    if (f == 1) {
      EXPECT_EQ(plane.update, MultiObjectTracker::SupportPlaneReport::Update::found) << plane.note;
    } else {
      refitted += plane.update == MultiObjectTracker::SupportPlaneReport::Update::refitted ? 1 : 0;
    }
    ASSERT_TRUE(tracker.hasSupportPlane()) << "frame " << f << ": " << plane.note;
    const Eigen::Vector4d truth = tableInCamera(cameraAt(f));
    worst_angle_deg = std::max(worst_angle_deg, angleBetweenDeg(tracker.supportPlane(), truth));
    worst_offset_mm = std::max(worst_offset_mm, 1e3 * std::abs(tracker.supportPlane()[3] - truth[3]));
    for (std::size_t k = 0; k < 2; ++k)
      ASSERT_TRUE(reports[k].tracked) << objects[k].name << " frame " << f << ": " << reports[k].failure_reason;
    worst_box_mm = std::max(worst_box_mm,
                            1e3 * (tracker.pose(0).translation() - (cameraAt(f) * scene.world_from_box).translation())
                                      .norm());
    // The joint render gives the table's pixels to the plane: where the truth shows the table, the tracker's render
    // (at the poses the frame started from) mostly does too.
    const ObjectIdImage& rendered_ids = tracker.lastRenderedIds();
    std::size_t table_pixels = 0, given_to_plane = 0;
    for (std::size_t i = 0; i < truth_ids.id.size(); ++i) {
      if (truth_ids.id[i] == 0) {
        ++table_pixels;
        given_to_plane += rendered_ids.id[i] == tracker.supportPlaneId() ? 1 : 0;
      }
    }
    if (f > 1) {
      EXPECT_GT(given_to_plane, table_pixels * 95 / 100) << "frame " << f;
    }
  }
  std::printf("plane carried over 20 frames of a moving camera: worst %.4f deg / %.3f mm from the table, refitted on "
              "%d of 19; the box within %.4f mm\n",
              worst_angle_deg, worst_offset_mm, refitted, worst_box_mm);
  EXPECT_LT(worst_angle_deg, 0.05);
  EXPECT_LT(worst_offset_mm, 0.5);
  EXPECT_EQ(refitted, 19);
  EXPECT_LT(worst_box_mm, 0.2);
}

TEST(SupportPlane, APlaneThatWouldHideAnObjectIsRefusedAndBadPlanesThrow)
{
  const TableScene scene;
  const Eigen::Isometry3d camera_from_world = cameraFromWorldLookingDown(0.7, 45.0, -80.0);
  TrackerOptions options;
  options.renderer_backend = DepthRendererBackend::SOFTWARE;
  MultiObjectTracker tracker({{"box", scene.box}}, camera(), options);
  // The box started 15 cm below the table: the table found would cut into it, so it is not taken.
  tracker.reset(0, camera_from_world * Eigen::Translation3d(0.0, 0.0, -0.15));
  tracker.findSupportPlane();
  std::vector<TrackingReport> reports;
  tracker.track(scene.render(camera_from_world), reports);
  EXPECT_FALSE(tracker.hasSupportPlane());
  EXPECT_NE(tracker.lastSupportPlaneReport().note.find("would cut into \"box\""), std::string::npos)
      << tracker.lastSupportPlaneReport().note;
  EXPECT_THROW(tracker.setSupportPlane(Eigen::Vector4d(0.0, 0.0, 0.0, 1.0)), std::invalid_argument);
  EXPECT_THROW(tracker.setSupportPlane(Eigen::Vector4d(0.0, std::nan(""), 1.0, 1.0)), std::invalid_argument);
  SupportPlaneSearchOptions bad;
  bad.max_iterations = 0;
  EXPECT_THROW(tracker.findSupportPlane(bad), std::invalid_argument);
  // Given instead, it is rendered from the next frame; cleared, it is gone.
  tracker.setSupportPlane(tableInCamera(camera_from_world));
  EXPECT_TRUE(tracker.hasSupportPlane());
  tracker.clearSupportPlane();
  EXPECT_FALSE(tracker.hasSupportPlane());
  EXPECT_EQ(tracker.supportPlaneId(), 1u);
}
