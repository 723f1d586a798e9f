// MultiObjectTracker on scenes whose frames are rendered jointly by the library's software renderer at known poses
// (exact depth, exact per-object ground truth): mutual occlusion, touching objects, an object that never appears,
// two objects of one model, one object lost and restarted while the other keeps tracking, and bad arguments.
#include <pcl/cad_tracking/io/depth_sequence.h>
#include <pcl/cad_tracking/io/visp_castle_simu.h>
#include <pcl/cad_tracking/model/cad_model_io.h>
#include <pcl/cad_tracking/model/mesh_primitives.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/tracker/cad_model_tracker.h>
#include <pcl/cad_tracking/tracker/multi_object_tracker.h>

#include "registration_test_support.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <vector>

using namespace pcl::cad_tracking;
using pcl::cad_tracking::test::rotationErrorDeg;
using pcl::cad_tracking::test::translationErrorMm;

namespace {

CameraIntrinsics
camera()
{
  return pcl::cad_tracking::test::vgaCamera525();
}

TrackerOptions
softwareOptions()
{
  TrackerOptions options;
  options.renderer_backend = DepthRendererBackend::SOFTWARE;
  return options;
}

/** A scene's objects and their true poses per frame; frames rendered jointly by a renderer of its own. */
struct Scene
{
  std::vector<MultiObjectTracker::Object> objects;
  std::vector<std::vector<Eigen::Isometry3d>> truth; // [frame][object]

  DepthFrame render(std::size_t frame) const
  {
    DepthRenderer renderer(DepthRendererBackend::SOFTWARE);
    renderer.setIntrinsics(camera());
    std::vector<TriangleMesh> meshes;
    for (const auto& object : objects)
      meshes.push_back(object.model);
    renderer.setModels(meshes);
    DepthFrame depth;
    ObjectIdImage ids;
    renderer.render(truth[frame], depth, ids);
    return depth;
  }
};

/** A 30 x 30 x 10 cm box seen obliquely 0.8 m away, and a 12 x 12 x 3 cm block 5 mm in front of its face towards
 * the camera (its front face 3.5 cm from the box's) that slides across it, 6 mm a frame, over 20 frames (the box
 * moves a little too). */
Scene
occlusionScene()
{
  Scene scene;
  scene.objects.push_back({"box", makeBoxMesh(Eigen::Vector3d(-0.15, -0.15, -0.05), Eigen::Vector3d(0.15, 0.15, 0.05))});
  scene.objects.push_back(
      {"block", makeBoxMesh(Eigen::Vector3d(-0.06, -0.06, -0.015), Eigen::Vector3d(0.06, 0.06, 0.015))});
  for (int f = 0; f < 20; ++f) {
    const Eigen::Isometry3d box = test::yawPitchPose(Eigen::Vector3d(0.001 * f, 0.0, 0.8), 0.5 + 0.002 * f, -0.4);
    const Eigen::Isometry3d block = box * Eigen::Translation3d(-0.06 + 0.006 * f, -0.02, -0.07);
    scene.truth.push_back({box, block});
  }
  return scene;
}

} // namespace

TEST(MultiObjectTracker, TheObjectBehindIsNotPulledOntoTheOneInFront)
{
  const Scene scene = occlusionScene();
  // The paper's least squares, whose pull by wrong pairs Tukey's weighting would only damp: what ownership prevents
  // must show in the tracker alone.
  TrackerOptions least_squares = softwareOptions();
  least_squares.icp.tukey_weighting = false;
  MultiObjectTracker tracker(scene.objects, camera(), least_squares);
  CadModelTracker box_alone(scene.objects[0].model, camera(), least_squares);
  for (std::size_t k = 0; k < 2; ++k)
    tracker.reset(k, scene.truth[0][k]);
  box_alone.reset(scene.truth[0][0]);
  std::vector<TrackingReport> reports;
  double worst_mm[2] = {0.0, 0.0}, worst_deg[2] = {0.0, 0.0}, alone_worst_mm = 0.0;
  int alone_tracked_while_off = 0;
  for (std::size_t f = 1; f < scene.truth.size(); ++f) {
    const DepthFrame raw = scene.render(f);
    tracker.track(raw, reports);
    ASSERT_EQ(reports.size(), 2u);
    for (std::size_t k = 0; k < 2; ++k) {
      ASSERT_TRUE(reports[k].tracked) << scene.objects[k].name << " frame " << f << ": " << reports[k].failure_reason;
      worst_mm[k] = std::max(worst_mm[k], translationErrorMm(tracker.pose(k), scene.truth[f][k]));
      worst_deg[k] = std::max(worst_deg[k], rotationErrorDeg(tracker.pose(k).linear(), scene.truth[f][k].linear()));
    }
    const TrackingReport alone = box_alone.track(raw);
    const double alone_mm = translationErrorMm(box_alone.pose(), scene.truth[f][0]);
    alone_worst_mm = std::max(alone_worst_mm, alone_mm);
    alone_tracked_while_off += alone.tracked && alone_mm > 1.0 ? 1 : 0;
  }
  std::printf("box behind a sliding block, worst of 19 frames: together %.4f mm / %.4f deg (block %.4f mm / %.4f "
              "deg); the box alone %.2f mm, %d frames reported tracked more than 1 mm off\n",
              worst_mm[0], worst_deg[0], worst_mm[1], worst_deg[1], alone_worst_mm, alone_tracked_while_off);
  EXPECT_LT(worst_mm[0], 0.1);
  EXPECT_LT(worst_deg[0], 0.02);
  EXPECT_LT(worst_mm[1], 0.1);
  EXPECT_LT(worst_deg[1], 0.02);
  // What the scene does to a tracker that knows one object: pulled towards the block, and reported tracked.
  EXPECT_GT(alone_worst_mm, 3.0);           // measured 6.96 mm
  EXPECT_GT(alone_tracked_while_off, 10); // measured 19 of 19
}

TEST(MultiObjectTracker, TouchingObjectsDoNotSlideOntoEachOther)
{
  // Two boxes side by side on one line of contact, their faces towards the camera flush, moving together.
  Scene scene;
  const TriangleMesh box = makeBoxMesh(Eigen::Vector3d(-0.05, -0.05, -0.05), Eigen::Vector3d(0.05, 0.05, 0.05));
  scene.objects.push_back({"left", box});
  scene.objects.push_back({"right", makeBoxMesh(Eigen::Vector3d(-0.08, -0.04, -0.05), Eigen::Vector3d(0.08, 0.04, 0.05))});
  for (int f = 0; f < 15; ++f) {
    const Eigen::Isometry3d left = test::yawPitchPose(Eigen::Vector3d(-0.06 + 0.002 * f, 0.01, 0.7), 0.4, -0.35);
    const Eigen::Isometry3d right = left * Eigen::Translation3d(0.05 + 0.08, 0.0, 0.0); // touching at x = 0.05
    scene.truth.push_back({left, right});
  }
  MultiObjectTracker tracker(scene.objects, camera(), softwareOptions());
  for (std::size_t k = 0; k < 2; ++k)
    tracker.reset(k, scene.truth[0][k]);
  std::vector<TrackingReport> reports;
  // The neighbour hides the face each box touches it with, so a box can show two faces only and hold the direction
  // along their edge (state uncertain, its pose there the motion prior); a frame reported `tracking` is exact.
  double worst_tracking_mm = 0.0, worst_mm = 0.0;
  int uncertain_frames = 0;
  for (std::size_t f = 1; f < scene.truth.size(); ++f) {
    tracker.track(scene.render(f), reports);
    for (std::size_t k = 0; k < 2; ++k) {
      ASSERT_TRUE(reports[k].tracked) << scene.objects[k].name << " frame " << f << ": " << reports[k].failure_reason;
      const double error_mm = translationErrorMm(tracker.pose(k), scene.truth[f][k]);
      worst_mm = std::max(worst_mm, error_mm);
      if (reports[k].state == TrackingState::tracking)
        worst_tracking_mm = std::max(worst_tracking_mm, error_mm);
      else
        ++uncertain_frames;
      // Each object's coverage is of its own visible surface.
      EXPECT_GT(reports[k].model_inlier_ratio, 0.8) << scene.objects[k].name << " frame " << f;
    }
  }
  std::printf("touching boxes, 14 frames: worst %.4f mm on tracking frames, %.4f mm on all (%d uncertain)\n",
              worst_tracking_mm, worst_mm, uncertain_frames);
  EXPECT_LT(worst_tracking_mm, 0.1);
  EXPECT_LT(worst_mm, 2.5); // within about a frame's motion (2 mm) where a direction was held
  for (std::size_t k = 0; k < 2; ++k)
    EXPECT_LT(translationErrorMm(tracker.pose(k), scene.truth.back()[k]), 0.1) << scene.objects[k].name;
}

TEST(MultiObjectTracker, AModelThatNeverAppearsIsLostAndNeverGivesAPose)
{
  Scene scene = occlusionScene();
  scene.truth.resize(6);
  std::vector<MultiObjectTracker::Object> objects = scene.objects;
  objects.push_back({"missing", makeSphereMesh(0.05, 12, 24)});
  MultiObjectTracker tracker(objects, camera(), softwareOptions());
  for (std::size_t k = 0; k < 2; ++k)
    tracker.reset(k, scene.truth[0][k]);
  // Started where the scene has nothing: beside the view, and (second half) behind the camera.
  const Eigen::Isometry3d beside = test::yawPitchPose(Eigen::Vector3d(2.0, 0.0, 0.8), 0.0, 0.0);
  tracker.reset(2, beside);
  std::vector<TrackingReport> reports;
  for (std::size_t f = 1; f < scene.truth.size(); ++f) {
    if (f == 3)
      tracker.reset(2, test::yawPitchPose(Eigen::Vector3d(0.0, 0.0, -0.5), 0.0, 0.0));
    tracker.track(scene.render(f), reports);
    ASSERT_EQ(reports.size(), 3u);
    EXPECT_TRUE(reports[0].tracked) << reports[0].failure_reason;
    EXPECT_TRUE(reports[1].tracked) << reports[1].failure_reason;
    EXPECT_FALSE(reports[2].tracked);
    EXPECT_EQ(reports[2].state, TrackingState::lost);
    EXPECT_FALSE(reports[2].failure_reason.empty());
  }
  EXPECT_TRUE(tracker.pose(2).isApprox(test::yawPitchPose(Eigen::Vector3d(0.0, 0.0, -0.5), 0.0, 0.0)));
  // An object without a pose reports why, and is not rendered.
  tracker.clearPose(2);
  tracker.track(scene.render(5), reports);
  EXPECT_FALSE(reports[2].tracked);
  EXPECT_NE(reports[2].failure_reason.find("no pose"), std::string::npos) << reports[2].failure_reason;
  EXPECT_EQ(tracker.lastRenderedIds().count(2), 0u);
  EXPECT_GT(tracker.lastRenderedIds().count(0), 1000u);
}

TEST(MultiObjectTracker, TwoObjectsOfOneModelAndOneLostAndRestartedWhileTheOtherTracks)
{
  Scene scene;
  const TriangleMesh cube = makeBoxMesh(Eigen::Vector3d(-0.05, -0.05, -0.05), Eigen::Vector3d(0.05, 0.05, 0.05));
  scene.objects.push_back({"cube_a", cube});
  scene.objects.push_back({"cube_b", cube});
  for (int f = 0; f < 16; ++f) {
    scene.truth.push_back({test::yawPitchPose(Eigen::Vector3d(-0.12 + 0.002 * f, 0.0, 0.75), 0.5 + 0.01 * f, -0.4),
                           test::yawPitchPose(Eigen::Vector3d(0.12, 0.03 - 0.002 * f, 0.7), -0.3, 0.45 + 0.01 * f)});
  }
  MultiObjectTracker tracker(scene.objects, camera(), softwareOptions());
  for (std::size_t k = 0; k < 2; ++k)
    tracker.reset(k, scene.truth[0][k]);
  std::vector<TrackingReport> reports;
  double worst_a_mm = 0.0, worst_b_mm = 0.0;
  bool a_was_lost = false;
  for (std::size_t f = 1; f < scene.truth.size(); ++f) {
    if (f == 5) // cube_a thrown 30 cm away, onto empty space: lost on the next frames
      tracker.reset(0, scene.truth[f - 1][0] * Eigen::Translation3d(0.0, 0.3, 0.0));
    if (f == 9) // and restarted where it is (what relocalization gives), while cube_b kept tracking
      tracker.reset(0, scene.truth[f - 1][0]);
    tracker.track(scene.render(f), reports);
    ASSERT_TRUE(reports[1].tracked) << "frame " << f << ": " << reports[1].failure_reason;
    worst_b_mm = std::max(worst_b_mm, translationErrorMm(tracker.pose(1), scene.truth[f][1]));
    if (f >= 5 && f < 9) {
      a_was_lost = a_was_lost || !reports[0].tracked;
      // Never a wrong pose reported as tracked.
      if (reports[0].tracked) {
        EXPECT_LT(translationErrorMm(tracker.pose(0), scene.truth[f][0]), 1.0) << "frame " << f;
      }
    } else {
      ASSERT_TRUE(reports[0].tracked) << "frame " << f << ": " << reports[0].failure_reason;
      worst_a_mm = std::max(worst_a_mm, translationErrorMm(tracker.pose(0), scene.truth[f][0]));
    }
  }
  std::printf("two cubes of one model, worst: a %.4f mm (outside its lost frames), b %.4f mm\n", worst_a_mm,
              worst_b_mm);
  EXPECT_TRUE(a_was_lost);
  EXPECT_LT(worst_a_mm, 0.1);
  EXPECT_LT(worst_b_mm, 0.1);
}

TEST(MultiObjectTracker, ALostObjectIsHeldWhereItWasInTheSceneAndTrackedAgainWhereItReappears)
{
  // A camera moving 10 mm and 1.7 deg a frame past two objects standing still: a 30 x 20 x 25 cm box and a 10 cm
  // cube. On frames 6-13 the cube's pixels have no depth (hidden, or the sensor's dropout): it is lost there. Held in
  // the camera, its pose is 77 mm off the cube when it reappears (on these exact, uncluttered frames the association
  // windows still reach it; on objects3's noisy cube behind the castle's tower they did not); held in the scene (the
  // box's measured motion), it is where the cube is, and tracking picks it up at once.
  Scene scene;
  scene.objects.push_back(
      {"box", makeBoxMesh(Eigen::Vector3d(-0.15, -0.1, -0.125), Eigen::Vector3d(0.15, 0.1, 0.125))});
  scene.objects.push_back(
      {"cube", makeBoxMesh(Eigen::Vector3d(-0.05, -0.05, -0.05), Eigen::Vector3d(0.05, 0.05, 0.05))});
  const Eigen::Isometry3d world_from_box = Eigen::Isometry3d::Identity();
  const Eigen::Isometry3d world_from_cube = test::yawPitchPose(Eigen::Vector3d(0.27, 0.0, 0.0), 0.4, 0.2);
  for (int f = 0; f < 22; ++f) {
    const Eigen::Isometry3d camera_from_world =
        test::yawPitchPose(Eigen::Vector3d(-0.08 + 0.01 * f, 0.02, 0.95), 0.2 + 0.03 * f, -0.45);
    scene.truth.push_back({camera_from_world * world_from_box, camera_from_world * world_from_cube});
  }
  const auto frameWithCubeHidden = [&](std::size_t f) {
    DepthRenderer renderer(DepthRendererBackend::SOFTWARE);
    renderer.setIntrinsics(camera());
    renderer.setModels(std::vector<TriangleMesh>{scene.objects[0].model, scene.objects[1].model});
    DepthFrame depth;
    ObjectIdImage ids;
    renderer.render(scene.truth[f], depth, ids);
    for (std::size_t i = 0; i < ids.id.size(); ++i)
      if (ids.id[i] == 1)
        depth.depth_m[i] = std::numeric_limits<float>::quiet_NaN();
    return depth;
  };
  const auto run = [&](bool hold_in_scene, double& held_error_mm, double& worst_after_mm, int& cube_tracked_after) {
    MultiObjectTracker tracker(scene.objects, camera(), softwareOptions());
    tracker.setHoldLostObjectsInTheScene(hold_in_scene);
    tracker.reset(0, scene.truth[0][0]);
    tracker.reset(1, scene.truth[0][1]);
    std::vector<TrackingReport> reports;
    worst_after_mm = 0.0;
    cube_tracked_after = 0;
    int cube_lost_while_hidden = 0;
    for (std::size_t f = 1; f < scene.truth.size(); ++f) {
      const bool hidden = f >= 6 && f < 14;
      tracker.track(hidden ? frameWithCubeHidden(f) : scene.render(f), reports);
      EXPECT_EQ(reports[0].state, TrackingState::tracking)
          << "the box, frame " << f << ": " << reports[0].failure_reason << " coverage " << reports[0].model_inlier_ratio
          << " held " << reports[0].icp.last_constraints.held_directions;
      const double cube_error_mm = translationErrorMm(tracker.pose(1), scene.truth[f][1]);
      if (f == 13)
        held_error_mm = cube_error_mm;
      if (hidden) {
        cube_lost_while_hidden += reports[1].tracked ? 0 : 1;
      } else if (f >= 14) {
        cube_tracked_after += reports[1].state == TrackingState::tracking ? 1 : 0;
        if (reports[1].tracked) {
          worst_after_mm = std::max(worst_after_mm, cube_error_mm);
          EXPECT_LT(cube_error_mm, 1.0) << "never a wrong pose reported tracked: frame " << f;
        }
      }
    }
    EXPECT_EQ(cube_lost_while_hidden, 8);
  };
  double held_in_scene_mm = 0.0, held_in_camera_mm = 0.0, worst_held_mm = 0.0, worst_camera_mm = 0.0;
  int tracked_held = 0, tracked_camera = 0;
  run(true, held_in_scene_mm, worst_held_mm, tracked_held);
  run(false, held_in_camera_mm, worst_camera_mm, tracked_camera);
  std::printf("the cube's held pose on its last hidden frame: %.4f mm off held in the scene, %.1f mm held in the "
              "camera; after it reappears (8 frames): %d and %d frames tracking, worst %.4f and %.4f mm\n",
              held_in_scene_mm, held_in_camera_mm, tracked_held, tracked_camera, worst_held_mm, worst_camera_mm);
  EXPECT_LT(held_in_scene_mm, 0.1);
  EXPECT_GT(held_in_camera_mm, 50.0); // what the scene moved meanwhile, which the camera-held pose misses
  EXPECT_EQ(tracked_held, 8);
  EXPECT_LT(worst_held_mm, 0.1);
}

TEST(MultiObjectTracker, APoseNobodyConfirmedIsUncertainUntilItMovesWithTheSceneAndDroppedWhenItMovesAgainstIt)
{
  // A camera moving 10 mm and 1.7 deg a frame past a box and a cube standing still, and a 6 cm block carried 15 mm a
  // frame across the table (a hand's look-alike). The box starts from a known pose; the cube and the block from
  // poses a search would give (resetUnconfirmed), exact here, so that only the probation decides their states.
  Scene scene;
  scene.objects.push_back(
      {"box", makeBoxMesh(Eigen::Vector3d(-0.15, -0.1, -0.125), Eigen::Vector3d(0.15, 0.1, 0.125))});
  scene.objects.push_back(
      {"cube", makeBoxMesh(Eigen::Vector3d(-0.05, -0.05, -0.05), Eigen::Vector3d(0.05, 0.05, 0.05))});
  scene.objects.push_back(
      {"block", makeBoxMesh(Eigen::Vector3d(-0.03, -0.03, -0.03), Eigen::Vector3d(0.03, 0.03, 0.03))});
  const Eigen::Isometry3d world_from_cube = test::yawPitchPose(Eigen::Vector3d(0.27, 0.0, 0.0), 0.4, 0.2);
  for (int f = 0; f < 10; ++f) {
    const Eigen::Isometry3d camera_from_world =
        test::yawPitchPose(Eigen::Vector3d(-0.08 + 0.01 * f, 0.02, 0.95), 0.2 + 0.03 * f, -0.45);
    const Eigen::Isometry3d world_from_block = test::yawPitchPose(Eigen::Vector3d(-0.05 + 0.015 * f, -0.25, -0.1), 0.3, 0.3);
    scene.truth.push_back(
        {camera_from_world, camera_from_world * world_from_cube, camera_from_world * world_from_block});
  }
  MultiObjectTracker tracker(scene.objects, camera(), softwareOptions());
  tracker.reset(0, scene.truth[0][0]);
  tracker.resetUnconfirmed(1, scene.truth[0][1]);
  tracker.resetUnconfirmed(2, scene.truth[0][2]);
  EXPECT_FALSE(tracker.onProbation(0));
  EXPECT_TRUE(tracker.onProbation(1));
  std::vector<TrackingReport> reports;
  for (std::size_t f = 1; f < scene.truth.size(); ++f) {
    tracker.track(scene.render(f), reports);
    EXPECT_EQ(reports[0].state, TrackingState::tracking) << "the box, frame " << f << ": " << reports[0].failure_reason;
    // The cube moves with the scene: uncertain on its first two frames, confirmed on the third.
    ASSERT_TRUE(reports[1].tracked) << "the cube, frame " << f << ": " << reports[1].failure_reason;
    EXPECT_LT(translationErrorMm(tracker.pose(1), scene.truth[f][1]), 0.1) << "frame " << f;
    EXPECT_EQ(reports[1].state, f < 3 ? TrackingState::uncertain : TrackingState::tracking) << "the cube, frame " << f;
    EXPECT_EQ(tracker.onProbation(1), f < 3) << "frame " << f;
    // The block, tracked exactly, moves 15 mm a frame against the scene: never `tracking`, and dropped on frame 3.
    EXPECT_NE(reports[2].state, TrackingState::tracking) << "the block, frame " << f;
    if (f < 3) {
      EXPECT_TRUE(reports[2].tracked) << "frame " << f << ": " << reports[2].failure_reason;
    } else {
      EXPECT_FALSE(tracker.hasPose(2)) << "frame " << f;
      EXPECT_EQ(reports[2].state, TrackingState::lost) << "frame " << f;
    }
    if (f == 3) {
      EXPECT_NE(reports[2].failure_reason.find("moved against the scene on 3 frames in a row: a look-alike"),
                std::string::npos)
          << reports[2].failure_reason;
    }
  }
}

TEST(MultiObjectTracker, RefusesBadObjectsAndPoses)
{
  const TriangleMesh cube = makeBoxMesh(Eigen::Vector3d(-0.05, -0.05, -0.05), Eigen::Vector3d(0.05, 0.05, 0.05));
  EXPECT_THROW(MultiObjectTracker({}, camera(), softwareOptions()), std::invalid_argument);
  EXPECT_THROW(MultiObjectTracker({{"a", cube}, {"a", cube}}, camera(), softwareOptions()), std::invalid_argument);
  EXPECT_THROW(MultiObjectTracker({{"a/b", cube}}, camera(), softwareOptions()), std::invalid_argument);
  EXPECT_THROW(MultiObjectTracker({{"", cube}}, camera(), softwareOptions()), std::invalid_argument);
  EXPECT_THROW(MultiObjectTracker({{"a", TriangleMesh()}}, camera(), softwareOptions()), std::invalid_argument);
  MultiObjectTracker tracker({{"a", cube}, {"b", cube}}, camera(), softwareOptions());
  EXPECT_EQ(tracker.find("b"), 1u);
  EXPECT_EQ(tracker.find("c"), 2u);
  EXPECT_THROW(tracker.reset(2, Eigen::Isometry3d::Identity()), std::out_of_range);
  Eigen::Isometry3d nan_pose = Eigen::Isometry3d::Identity();
  nan_pose(0, 3) = std::nan("");
  EXPECT_THROW(tracker.reset(0, nan_pose), std::invalid_argument);
  // A frame of another size fails every object with the reason.
  const DepthFrame small(320, 240);
  std::vector<TrackingReport> reports;
  tracker.reset(0, test::yawPitchPose(Eigen::Vector3d(0, 0, 0.7), 0.3, 0.3));
  tracker.track(small, reports);
  ASSERT_EQ(reports.size(), 2u);
  for (const TrackingReport& report : reports) {
    EXPECT_FALSE(report.tracked);
    EXPECT_NE(report.failure_reason.find("320 x 240"), std::string::npos) << report.failure_reason;
  }
}

TEST(MultiObjectTracker, OneObjectTracksExactlyAsCadModelTrackerOnCastleSimu)
{
  const std::unique_ptr<DepthSequence> sequence = openCastleSimuSequence();
  const TriangleMesh model = loadCadModel(sequence->modelParts());
  MultiObjectTracker together({{"castle", model}}, sequence->intrinsics(), softwareOptions());
  CadModelTracker alone(model, sequence->intrinsics(), softwareOptions());
  const Eigen::Isometry3d start = *sequence->frame(0).ground_truth_camera_from_model;
  together.reset(0, start);
  alone.reset(start);
  std::vector<TrackingReport> reports;
  for (int f = 1; f < 12; ++f) {
    const SequenceFrame frame = sequence->frame(f);
    together.track(frame.depth, reports);
    const TrackingReport report = alone.track(frame.depth);
    ASSERT_TRUE(report.tracked) << report.failure_reason;
    EXPECT_EQ(reports[0].state, report.state) << "frame " << f;
    EXPECT_TRUE(together.pose(0).matrix() == alone.pose().matrix()) << "frame " << f;
  }
  EXPECT_LT(translationErrorMm(together.pose(0), *sequence->frame(11).ground_truth_camera_from_model), 0.1);
}
