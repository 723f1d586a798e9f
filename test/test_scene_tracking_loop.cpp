// SceneTrackingLoop: several objects driven through one loop (source -> MultiObjectTracker -> per-object search ->
// observers) on frames rendered jointly by the project's software renderer at known poses, exact per-object ground
// truth. The search is asked exactly when its triggers say, on the pixels the others do not explain; a found object
// is on probation before it reports tracking; an unreadable frame is lost for every object and the run goes on; a real
// GlobalPoseSearch starts the castle beside a tracked box.
#include <pcl/cad_tracking/evaluation/pose_errors.h>
#include <pcl/cad_tracking/initialization/object_relocalization.h>
#include <pcl/cad_tracking/io/depth_sequence.h>
#include <pcl/cad_tracking/io/visp_castle_simu.h>
#include <pcl/cad_tracking/model/cad_model_io.h>
#include <pcl/cad_tracking/model/mesh_primitives.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/tracker/scene_tracking_loop.h>

#include "registration_test_support.h"
#include "tracker_test_support.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

using namespace pcl::cad_tracking;
using pcl::cad_tracking::test::softwareRendering;
using pcl::cad_tracking::test::translationErrorMm;

namespace {

/** Frames of several objects rendered jointly at their true poses ([frame][object]); a frame listed in `unreadable`
 * comes out as a read failure. */
class SceneSource : public FrameSource
{
public:
  SceneSource(const std::vector<MultiObjectTracker::Object>& objects, const CameraIntrinsics& intrinsics,
              std::vector<std::vector<Eigen::Isometry3d>> truth)
      : intrinsics_(intrinsics)
      , truth_(std::move(truth))
      , renderer_(DepthRendererBackend::SOFTWARE)
  {
    renderer_.setIntrinsics(intrinsics_);
    std::vector<TriangleMesh> meshes;
    for (const MultiObjectTracker::Object& object : objects)
      meshes.push_back(object.model);
    renderer_.setModels(meshes);
  }

  std::set<int> unreadable;

  std::string name() const override
  {
    return "rendered-scene";
  }
  CameraIntrinsics intrinsics() const override
  {
    return intrinsics_;
  }
  std::optional<int> length() const override
  {
    return static_cast<int>(truth_.size());
  }
  std::optional<Eigen::Isometry3d> initialCameraFromModel() const override
  {
    return std::nullopt;
  }
  bool hasGroundTruth() const override
  {
    return false;
  }
  bool next(SequenceFrame& frame) override
  {
    if (index_ >= static_cast<int>(truth_.size()))
      return false;
    frame = SequenceFrame();
    frame.index = index_;
    frame.timestamp_s = index_ / 30.0;
    if (unreadable.count(index_) != 0) {
      frame.read_error = "frame " + std::to_string(index_) + " is unreadable on purpose";
    } else {
      ObjectIdImage ids;
      renderer_.render(truth_[static_cast<std::size_t>(index_)], frame.depth, ids);
    }
    ++index_;
    return true;
  }
  std::string endReason() const override
  {
    return "the scene's " + std::to_string(truth_.size()) + " frames were read";
  }

private:
  CameraIntrinsics intrinsics_;
  std::vector<std::vector<Eigen::Isometry3d>> truth_;
  DepthRenderer renderer_;
  int index_ = 0;
};

/** Keeps what every frame showed the observers. */
struct Recorder : SceneTrackingObserver
{
  struct Seen
  {
    int index = -1;
    std::vector<TrackingState> states;
    std::vector<bool> has_pose, searched, found;
    std::vector<Eigen::Isometry3d> poses;
    std::vector<std::string> reasons;
    double track_ms = 0.0;
    bool final_render = false;
    std::size_t final_pixels_of_second = 0;
  };
  std::vector<Seen> frames;
  int starts = 0, ends = 0;
  SceneLoopResult result;

  void onStart(const FrameSource&, const MultiObjectTracker&) override
  {
    ++starts;
  }
  void onFrame(const SceneLoopFrame& frame, SceneLoopRequests&) override
  {
    Seen seen;
    seen.index = frame.frame->index;
    for (std::size_t k = 0; k < frame.numObjects(); ++k) {
      seen.states.push_back((*frame.reports)[k].state);
      seen.reasons.push_back((*frame.reports)[k].failure_reason);
      seen.has_pose.push_back(frame.tracker->hasPose(k));
      seen.poses.push_back(frame.tracker->pose(k));
      seen.searched.push_back((*frame.searches)[k].searched);
      seen.found.push_back((*frame.searches)[k].found);
    }
    seen.track_ms = frame.track_ms;
    seen.final_render = frame.final_depth != nullptr;
    if (frame.final_ids != nullptr)
      seen.final_pixels_of_second = frame.final_ids->count(1);
    frames.push_back(seen);
  }
  void onEnd(const SceneLoopResult& loop_result) override
  {
    ++ends;
    result = loop_result;
  }
};

/** A 30 x 30 x 10 cm box seen obliquely 0.8 m away and a 10 cm cube beside it, the camera moving a little. */
struct BoxAndCube
{
  std::vector<MultiObjectTracker::Object> objects;
  std::vector<std::vector<Eigen::Isometry3d>> truth;

  explicit BoxAndCube(int frames)
  {
    objects.push_back({"box", makeBoxMesh(Eigen::Vector3d(-0.15, -0.15, -0.05), Eigen::Vector3d(0.15, 0.15, 0.05))});
    objects.push_back({"cube", makeBoxMesh(Eigen::Vector3d(-0.05, -0.05, -0.05), Eigen::Vector3d(0.05, 0.05, 0.05))});
    for (int f = 0; f < frames; ++f) {
      const Eigen::Isometry3d box =
          test::yawPitchPose(Eigen::Vector3d(-0.1 + 0.001 * f, 0.0, 0.9), 0.5 + 0.002 * f, -0.4);
      const Eigen::Isometry3d cube = box * Eigen::Translation3d(0.28, 0.0, 0.0);
      truth.push_back({box, cube});
    }
  }
};

} // namespace

TEST(SceneTrackingLoop, SearchesAnObjectOnlyWhenItsTriggersSayOnThePixelsTheOthersDoNotExplain)
{
  const BoxAndCube scene(16);
  const CameraIntrinsics camera = test::vgaCamera525();
  SceneSource source(scene.objects, camera, scene.truth);
  MultiObjectTracker tracker(scene.objects, camera, softwareRendering());
  tracker.reset(0, scene.truth[0][0]); // the box is given; the cube is left to the search
  // The search "finds" the cube at its truth from frame 5 on, and nothing before; it records what it was shown.
  std::vector<int> searched_on;
  std::vector<std::size_t> valid_pixels, valid_on_the_box, box_pixels_seen;
  int frame_index = 0;
  DepthRenderer box_alone(DepthRendererBackend::SOFTWARE);
  box_alone.setIntrinsics(camera);
  box_alone.setModel(scene.objects[0].model);
  Recorder recorder;
  CallableObjectRelocalization policy([&](std::size_t object, const DepthFrame& unexplained) {
    EXPECT_EQ(object, 1u);
    frame_index = static_cast<int>(recorder.frames.size());
    searched_on.push_back(frame_index);
    const DepthFrame box_depth = box_alone.render(scene.truth[static_cast<std::size_t>(frame_index)][0]);
    std::size_t valid = 0, on_box = 0;
    for (std::size_t i = 0; i < unexplained.depth_m.size(); ++i) {
      valid += std::isfinite(unexplained.depth_m[i]) ? 1 : 0;
      on_box += std::isfinite(unexplained.depth_m[i]) && std::isfinite(box_depth.depth_m[i]) &&
                        std::abs(unexplained.depth_m[i] - box_depth.depth_m[i]) < 0.002f
                    ? 1
                    : 0;
    }
    std::size_t box_pixels = 0;
    for (const float z : box_depth.depth_m)
      box_pixels += std::isfinite(z) ? 1 : 0;
    valid_pixels.push_back(valid);
    valid_on_the_box.push_back(on_box);
    box_pixels_seen.push_back(box_pixels);
    ObjectSearchOutcome outcome;
    outcome.time_ms = 1.0;
    if (frame_index >= 5)
      outcome.camera_from_object = scene.truth[static_cast<std::size_t>(frame_index)][1];
    else
      outcome.failure_reason = "not yet";
    return outcome;
  });
  SceneTrackingLoop loop(source, tracker);
  loop.setRelocalization(&policy);
  loop.setRenderFinalPoses(true);
  loop.addObserver(recorder);
  const SceneLoopResult result = loop.run();

  EXPECT_EQ(result.num_frames, 16);
  EXPECT_EQ(result.end, LoopEnd::source_ended);
  EXPECT_EQ(result.end_reason, "the scene's 16 frames were read");
  EXPECT_EQ(recorder.starts, 1);
  EXPECT_EQ(recorder.ends, 1);
  ASSERT_EQ(recorder.frames.size(), 16u);
  // Searched on frame 0 (no pose), not again before the backoff of 5 frames, found on frame 5; never after.
  EXPECT_EQ(searched_on, (std::vector<int>{0, 5}));
  // The box's pixels were taken out of what the search saw, as the tracker rendered it at the pose the frame started
  // from: on frame 0 (its given pose, the truth) all of them; on frame 5 all but a rim where it moved 1 mm since
  // (measured 115 of its pixels). The cube's are all there.
  ASSERT_EQ(valid_on_the_box.size(), 2u);
  std::printf("pixels of the box left to the search: %zu of %zu on frame 0, %zu of %zu on frame 5\n",
              valid_on_the_box[0], box_pixels_seen[0], valid_on_the_box[1], box_pixels_seen[1]);
  EXPECT_EQ(valid_on_the_box[0], 0u);
  EXPECT_LT(static_cast<double>(valid_on_the_box[1]), 0.01 * static_cast<double>(box_pixels_seen[1]));
  for (std::size_t s = 0; s < 2; ++s) {
    EXPECT_GT(valid_pixels[s], 2000u) << "search " << s; // the cube, about 0.1 m at 0.9 m
  }
  for (const Recorder::Seen& seen : recorder.frames) {
    const std::size_t f = static_cast<std::size_t>(seen.index);
    EXPECT_TRUE(std::isfinite(seen.track_ms));
    EXPECT_TRUE(seen.final_render);
    // The box, given, tracks throughout within 0.1 mm.
    EXPECT_EQ(seen.states[0], TrackingState::tracking) << "frame " << f << ": " << seen.reasons[0];
    EXPECT_LT(translationErrorMm(seen.poses[0], scene.truth[f][0]), 0.1) << "frame " << f;
    EXPECT_EQ(seen.searched[1], f == 0 || f == 5) << "frame " << f;
    EXPECT_EQ(seen.found[1], f == 5) << "frame " << f;
    if (f < 5) {
      EXPECT_FALSE(seen.has_pose[1]);
      EXPECT_EQ(seen.states[1], TrackingState::lost);
      EXPECT_EQ(seen.final_pixels_of_second, 0u) << "frame " << f; // an object without a pose is not drawn
    } else {
      EXPECT_TRUE(seen.has_pose[1]);
      EXPECT_GT(seen.final_pixels_of_second, 2000u) << "frame " << f; // drawn at the pose found
    }
    // Found on frame 5, tracked from frame 6 on: on probation (uncertain) until it moved with the box on 3 frames.
    if (f >= 6 && f <= 7) {
      EXPECT_EQ(seen.states[1], TrackingState::uncertain) << "frame " << f;
    }
    if (f >= 9) {
      EXPECT_EQ(seen.states[1], TrackingState::tracking) << "frame " << f << ": " << seen.reasons[1];
      EXPECT_LT(translationErrorMm(seen.poses[1], scene.truth[f][1]), 0.1) << "frame " << f;
    }
  }
}

TEST(SceneTrackingLoop, AnUnreadableFrameIsLostForEveryObjectAndTheRunGoesOnToMaxFrames)
{
  const BoxAndCube scene(12);
  const CameraIntrinsics camera = test::vgaCamera525();
  SceneSource source(scene.objects, camera, scene.truth);
  source.unreadable = {3};
  MultiObjectTracker tracker(scene.objects, camera, softwareRendering());
  for (std::size_t k = 0; k < 2; ++k)
    tracker.reset(k, scene.truth[0][k]);
  int searches = 0;
  CallableObjectRelocalization policy(
      [&](std::size_t, const DepthFrame&) {
        ++searches;
        return ObjectSearchOutcome();
      },
      ObjectSearchTriggers{true, true, 5});
  Recorder recorder;
  SceneTrackingLoop loop(source, tracker);
  loop.setRelocalization(&policy);
  loop.setMaxFrames(8);
  loop.addObserver(recorder);
  const SceneLoopResult result = loop.run();
  EXPECT_EQ(result.num_frames, 8);
  EXPECT_EQ(result.end, LoopEnd::max_frames);
  EXPECT_TRUE(result.end_reason.empty());
  ASSERT_EQ(recorder.frames.size(), 8u);
  EXPECT_EQ(searches, 0); // both given, neither lost on a readable frame: nothing to search for
  for (const Recorder::Seen& seen : recorder.frames) {
    const std::size_t f = static_cast<std::size_t>(seen.index);
    EXPECT_FALSE(seen.final_render); // not asked for
    for (std::size_t k = 0; k < 2; ++k) {
      if (f == 3) {
        EXPECT_EQ(seen.states[k], TrackingState::lost);
        EXPECT_NE(seen.reasons[k].find("frame 3 is unreadable on purpose"), std::string::npos) << seen.reasons[k];
        EXPECT_TRUE(std::isnan(seen.track_ms));
        // Each kept its pose over the frame it could not see.
        EXPECT_TRUE(seen.poses[k].isApprox(recorder.frames[2].poses[k]));
      } else {
        EXPECT_EQ(seen.states[k], TrackingState::tracking) << "frame " << f << ": " << seen.reasons[k];
        EXPECT_LT(translationErrorMm(seen.poses[k], scene.truth[f][k]), 0.1) << "frame " << f;
      }
    }
  }
}

TEST(SceneTrackingLoop, AnObserverResetsAnObjectThroughItsRequest)
{
  const BoxAndCube scene(8);
  const CameraIntrinsics camera = test::vgaCamera525();
  SceneSource source(scene.objects, camera, scene.truth);
  MultiObjectTracker tracker(scene.objects, camera, softwareRendering());
  tracker.reset(0, scene.truth[0][0]);
  tracker.reset(1, scene.truth[0][1] * Eigen::Translation3d(0.0, 0.4, 0.0)); // the cube 40 cm off: lost
  // An evaluation's reset to the ground truth, after frame 2.
  struct Resetter : SceneTrackingObserver
  {
    const BoxAndCube* scene = nullptr;
    void onFrame(const SceneLoopFrame& frame, SceneLoopRequests& requests) override
    {
      if (frame.frame->index == 2)
        requests.resets.emplace_back(1, scene->truth[2][1]);
    }
  } resetter;
  resetter.scene = &scene;
  Recorder recorder;
  SceneTrackingLoop loop(source, tracker);
  loop.addObserver(resetter);
  loop.addObserver(recorder);
  loop.run();
  ASSERT_EQ(recorder.frames.size(), 8u);
  for (int f = 0; f <= 2; ++f)
    EXPECT_EQ(recorder.frames[static_cast<std::size_t>(f)].states[1], TrackingState::lost) << "frame " << f;
  for (std::size_t f = 3; f < 8; ++f) {
    EXPECT_TRUE(recorder.frames[f].states[1] != TrackingState::lost) << "frame " << f;
    EXPECT_LT(translationErrorMm(recorder.frames[f].poses[1], scene.truth[f][1]), 0.1) << "frame " << f;
  }
}

TEST(SceneTrackingLoop, RefusesASourceOfAnotherSizeAndABadPolicy)
{
  const BoxAndCube scene(2);
  CameraIntrinsics small = test::vgaCamera525();
  small.width = 320;
  small.height = 240;
  small.cx = 159.5;
  small.cy = 119.5;
  SceneSource source(scene.objects, small, scene.truth);
  MultiObjectTracker tracker(scene.objects, test::vgaCamera525(), softwareRendering());
  SceneTrackingLoop loop(source, tracker);
  EXPECT_THROW(loop.run(), std::invalid_argument);
  const auto nothing = [](std::size_t, const DepthFrame&) { return ObjectSearchOutcome(); };
  EXPECT_THROW(CallableObjectRelocalization(nothing, ObjectSearchTriggers{true, false, 0}), std::invalid_argument);
  const CallableObjectRelocalization::Search empty;
  EXPECT_THROW(CallableObjectRelocalization{empty}, std::invalid_argument);
  EXPECT_THROW(GlobalPoseSearchObjectRelocalization({}, test::vgaCamera525(), softwareRendering()),
               std::invalid_argument);
  GlobalPoseSearchObjectRelocalization search(scene.objects, test::vgaCamera525(), softwareRendering());
  EXPECT_THROW(search.search(2, DepthFrame(640, 480)), std::out_of_range);
}

TEST(SceneTrackingLoop, AGlobalPoseSearchStartsTheCastleBesideATrackedBox)
{
  if (!std::filesystem::exists(CastleSimuDataset::defaultRoot()))
    GTEST_SKIP() << "visp-images-data is not installed";
  // Castle-simu's model and camera, the castle at the dataset's first pose and a box standing 5 cm to its side, the
  // camera drifting 1 mm and 0.1 deg a frame; the box is given its pose, the castle none.
  const std::unique_ptr<DepthSequence> castle = openDepthSequence("castle-simu");
  const CameraIntrinsics camera = castle->intrinsics();
  std::vector<MultiObjectTracker::Object> objects;
  objects.push_back({"castle", loadCadModel(castle->modelParts())});
  Eigen::Vector3f min_m, max_m;
  ASSERT_TRUE(objects[0].model.bounds(min_m, max_m));
  const Eigen::Vector3d size_m = (max_m - min_m).cast<double>();
  objects.push_back({"box", makeBoxMesh(Eigen::Vector3d(0.0, 0.0, 0.0), Eigen::Vector3d(0.08, 0.08, 0.08))});
  const Eigen::Isometry3d first = *castle->initialCameraFromModel();
  std::vector<std::vector<Eigen::Isometry3d>> truth;
  for (int f = 0; f < 14; ++f) {
    const Eigen::Isometry3d drift =
        Eigen::Translation3d(0.001 * f, 0.0, 0.0) * Eigen::AngleAxisd(0.1 * M_PI / 180.0 * f, Eigen::Vector3d::UnitY());
    const Eigen::Isometry3d camera_from_castle = drift * first;
    // Turned 35 deg about the castle's y axis, so that the camera sees three of its faces and it pins every
    // direction (an axis-aligned box here showed two, held the direction along their edge and was uncertain).
    const Eigen::Isometry3d castle_from_box =
        Eigen::Translation3d(static_cast<double>(max_m.x()) + 0.05, static_cast<double>(min_m.y()),
                             static_cast<double>(min_m.z())) *
        Eigen::AngleAxisd(35.0 * M_PI / 180.0, Eigen::Vector3d::UnitY()) *
        Eigen::AngleAxisd(25.0 * M_PI / 180.0, Eigen::Vector3d::UnitX());
    truth.push_back({camera_from_castle, camera_from_castle * castle_from_box});
  }
  SceneSource source(objects, camera, truth);
  MultiObjectTracker tracker(objects, camera, softwareRendering());
  tracker.reset(1, truth[0][1]);
  GlobalPoseSearchOptions untimed; // the attempts (seeded) alone decide, whatever the machine's load
  untimed.max_time_ms = 1e9;
  GlobalPoseSearchObjectRelocalization search(objects, camera, softwareRendering(), ObjectSearchTriggers(), untimed);
  Recorder recorder;
  SceneTrackingLoop loop(source, tracker);
  loop.setRelocalization(&search);
  loop.addObserver(recorder);
  loop.run();
  ASSERT_EQ(recorder.frames.size(), 14u);
  int found_on = -1;
  for (const Recorder::Seen& seen : recorder.frames)
    if (seen.found[0] && found_on < 0)
      found_on = seen.index;
  const Recorder::Seen& last = recorder.frames.back();
  const PoseError castle_error = computePoseError(truth.back()[0], last.poses[0]);
  std::printf("castle (%.0f x %.0f x %.0f mm) found on frame %d; last frame: %s, %.3f mm / %.4f deg off; the box %.4f "
              "mm off\n",
              1e3 * size_m.x(), 1e3 * size_m.y(), 1e3 * size_m.z(), found_on, trackingStateName(last.states[0]),
              1e3 * castle_error.translation_m, castle_error.rotation_deg,
              translationErrorMm(last.poses[1], truth.back()[1]));
  // Searched on frame 0 (and every 5 frames while not found): found within the first two searches.
  ASSERT_GE(found_on, 0);
  EXPECT_LE(found_on, 5);
  EXPECT_EQ(last.states[0], TrackingState::tracking) << last.reasons[0];
  EXPECT_LT(castle_error.translation_m, 0.001);
  EXPECT_LT(castle_error.rotation_deg, 0.2);
  for (const Recorder::Seen& seen : recorder.frames) {
    EXPECT_EQ(seen.states[1], TrackingState::tracking) << "frame " << seen.index << ": " << seen.reasons[1];
    EXPECT_LT(translationErrorMm(seen.poses[1], truth[static_cast<std::size_t>(seen.index)][1]), 0.1)
        << "frame " << seen.index;
  }
}
