// TrackingLoop (tracker/tracking_loop.h) on its own: frames the project's renderer makes of the Castle-simu model at
// the dataset's ground-truth poses, streamed by a FrameSource of this file, tracked by CadModelTracker, with
// observers that count what they are given. And the evaluation as one observer among others: evaluateTracking() over
// a stream gives what it gives over the sequence.
#include <pcl/cad_tracking/depth/frame_source.h>
#include <pcl/cad_tracking/evaluation/pose_errors.h>
#include <pcl/cad_tracking/evaluation/tracking_evaluation.h>
#include <pcl/cad_tracking/io/depth_sequence.h>
#include <pcl/cad_tracking/io/visp_castle_simu.h>
#include <pcl/cad_tracking/model/cad_model_io.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/tracker/cad_model_tracker.h>
#include <pcl/cad_tracking/tracker/relocalization_policy.h>
#include <pcl/cad_tracking/tracker/tracking_loop.h>

#include "tracker_test_support.h"
#include <gtest/gtest.h>

#include <cstddef>
#include <filesystem>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

using namespace pcl::cad_tracking;

namespace {

bool
castleSimuInstalled()
{
  return std::filesystem::exists(CastleSimuDataset::defaultRoot());
}

/** A stream of depth frames rendered with the project's software renderer at given poses, each frame's pose its ground
 * truth; a frame listed in `unreadable` comes out as a read failure, one in `empty` as a frame without any depth.
 * `live` makes it a source without a length, as a camera is. */
class RenderedSource : public FrameSource
{
public:
  RenderedSource(const TriangleMesh& model, const CameraIntrinsics& intrinsics, std::vector<Eigen::Isometry3d> poses,
                 bool live = false)
      : intrinsics_(intrinsics)
      , poses_(std::move(poses))
      , live_(live)
      , renderer_(DepthRendererBackend::SOFTWARE)
  {
    renderer_.setIntrinsics(intrinsics_);
    renderer_.setModel(model);
  }

  std::set<int> unreadable, empty;
  int next_calls = 0;

  std::string name() const override
  {
    return live_ ? "rendered-live" : "rendered";
  }
  CameraIntrinsics intrinsics() const override
  {
    return intrinsics_;
  }
  std::optional<int> length() const override
  {
    return live_ ? std::nullopt : std::optional<int>(static_cast<int>(poses_.size()));
  }
  bool isLive() const override
  {
    return live_;
  }
  std::optional<Eigen::Isometry3d> initialCameraFromModel() const override
  {
    return poses_.front();
  }
  bool hasGroundTruth() const override
  {
    return true;
  }
  bool next(SequenceFrame& frame) override
  {
    ++next_calls;
    if (index_ >= static_cast<int>(poses_.size())) {
      end_reason_ = "no pose after the last";
      return false;
    }
    frame = SequenceFrame();
    frame.index = index_;
    frame.timestamp_s = index_ / 30.0;
    frame.ground_truth_camera_from_model = poses_[static_cast<std::size_t>(index_)];
    if (unreadable.count(index_) != 0)
      frame.read_error = "frame " + std::to_string(index_) + " is unreadable on purpose";
    else if (empty.count(index_) != 0)
      frame.depth = DepthFrame(intrinsics_.width, intrinsics_.height);
    else
      renderer_.render(poses_[static_cast<std::size_t>(index_)], frame.depth);
    ++index_;
    return true;
  }
  std::string endReason() const override
  {
    return end_reason_;
  }

private:
  CameraIntrinsics intrinsics_;
  std::vector<Eigen::Isometry3d> poses_;
  bool live_ = false;
  DepthRenderer renderer_;
  int index_ = 0;
  std::string end_reason_;
};

/** Counts what the loop hands out and keeps a copy of the per-frame facts the tests check. */
class CountingObserver : public TrackingObserver
{
public:
  struct Seen
  {
    int index = 0;
    bool tracked = false, relocalized = false, has_estimate = false, readable = false;
    bool has_model_depth = false;
    bool pinhole_is_the_frame = false; ///< LoopFrame::pinhole_raw_depth is the frame's own depth (no undistortion)
    std::string failure;
    Eigen::Isometry3d estimate = Eigen::Isometry3d::Identity();
    std::optional<Eigen::Isometry3d> ground_truth;
  };

  int starts = 0, ends = 0;
  std::vector<Seen> frames;
  LoopResult result;
  /** When set, each frame's model render is compared with a fresh render at the estimate by this renderer. */
  DepthRenderer* check_renderer = nullptr;
  double max_render_difference_m = 0.0;

  void onStart(const FrameSource&, const DepthTracker&) override
  {
    ++starts;
  }
  void onFrame(const LoopFrame& frame, LoopRequests&) override
  {
    Seen seen;
    seen.index = frame.frame->index;
    seen.tracked = frame.tracked();
    seen.relocalized = frame.relocalized;
    seen.has_estimate = frame.has_estimate;
    seen.readable = frame.frame->readable();
    seen.has_model_depth = frame.model_depth != nullptr;
    seen.pinhole_is_the_frame = frame.pinhole_raw_depth == &frame.frame->depth;
    seen.failure = frame.report->failure_reason;
    seen.estimate = frame.estimated_camera_from_model;
    seen.ground_truth = frame.frame->ground_truth_camera_from_model;
    frames.push_back(seen);
    if (check_renderer != nullptr && frame.model_depth != nullptr) {
      const std::size_t renders_before = check_renderer->renderCount();
      const DepthFrame again = check_renderer->render(frame.estimated_camera_from_model);
      rendered_here_ += check_renderer->renderCount() - renders_before;
      for (std::size_t k = 0; k < again.depth_m.size(); ++k) {
        const float a = again.depth_m[k], b = frame.model_depth->depth_m[k];
        if (std::isnan(a) != std::isnan(b))
          max_render_difference_m = 1e9;
        else if (!std::isnan(a))
          max_render_difference_m = std::max(max_render_difference_m, static_cast<double>(std::abs(a - b)));
      }
    }
  }
  void onEnd(const LoopResult& loop_result) override
  {
    ++ends;
    result = loop_result;
  }

  std::size_t renderedHere() const
  {
    return rendered_here_;
  }

private:
  std::size_t rendered_here_ = 0;
};

/** The Castle-simu model (the .cao parts) and its first `count` ground-truth poses. */
struct CastleScene
{
  TriangleMesh model;
  CameraIntrinsics intrinsics;
  std::vector<Eigen::Isometry3d> poses;
};

CastleScene
castleScene(int count)
{
  const std::unique_ptr<DepthSequence> sequence = openCastleSimuSequence();
  CastleScene scene;
  scene.model = loadCadModel(sequence->modelParts());
  scene.intrinsics = sequence->intrinsics();
  scene.intrinsics.distortion = BrownConradyDistortion(); // the renderer's pinhole geometry, frames and tracker alike
  for (int i = 0; i < count; ++i)
    scene.poses.push_back(*sequence->frameHeader(i).ground_truth_camera_from_model);
  return scene;
}

} // namespace

TEST(TrackingLoop, TracksAStreamOnceThroughAndHandsEveryObserverTheSameFrameAndRender)
{
  if (!castleSimuInstalled())
    GTEST_SKIP() << "visp-images-data is not installed";
  const CastleScene scene = castleScene(6);
  RenderedSource source(scene.model, scene.intrinsics, scene.poses);
  CadModelTracker tracker(scene.model, scene.intrinsics, test::softwareRendering());
  TrackingLoop loop(source, tracker);
  loop.setModelRenderer(&tracker.renderer());
  DepthRenderer check(DepthRendererBackend::SOFTWARE);
  check.setIntrinsics(scene.intrinsics);
  check.setModel(scene.model);
  CountingObserver first, second, third;
  first.check_renderer = &check;
  loop.addObserver(first);
  loop.addObserver(second);
  loop.addObserver(third);

  const std::size_t renders_before = tracker.renderer().renderCount();
  const LoopResult result = loop.run(scene.poses.front());
  const std::size_t renders = tracker.renderer().renderCount() - renders_before;

  // The end of the stream is a return value: the loop read it to its end once, and says so.
  EXPECT_EQ(result.num_frames, 6);
  EXPECT_EQ(result.end, LoopEnd::source_ended);
  EXPECT_EQ(result.end_reason, "no pose after the last");
  EXPECT_EQ(source.next_calls, 7); // six frames and the end, each frame read once
  for (const CountingObserver* observer : {&first, &second, &third}) {
    EXPECT_EQ(observer->starts, 1);
    EXPECT_EQ(observer->ends, 1);
    ASSERT_EQ(observer->frames.size(), 6u);
    for (std::size_t i = 0; i < 6; ++i) {
      const CountingObserver::Seen& seen = observer->frames[i];
      EXPECT_EQ(seen.index, static_cast<int>(i));
      EXPECT_TRUE(seen.tracked) << seen.failure;
      EXPECT_TRUE(seen.has_model_depth);
      EXPECT_TRUE(seen.pinhole_is_the_frame); // the tracker does not undistort here
      EXPECT_FALSE(seen.relocalized);
      const PoseError error = computePoseError(*seen.ground_truth, seen.estimate);
      EXPECT_LT(error.translation_m, 1e-3) << "frame " << i;
      EXPECT_LT(error.rotation_deg, 0.1) << "frame " << i;
    }
  }
  EXPECT_TRUE(result.final_camera_from_model.isApprox(first.frames.back().estimate));
  // Per frame, the tracker's own render at the previous pose and one render at the estimate, however many observers
  // look at it (the check's renders are another renderer's); that render is the model at the estimate.
  EXPECT_EQ(renders, 2u * 6u);
  EXPECT_EQ(first.renderedHere(), 6u);
  EXPECT_LT(first.max_render_difference_m, 1e-6);
}

TEST(TrackingLoop, WithoutARendererNothingIsRenderedForTheObservers)
{
  if (!castleSimuInstalled())
    GTEST_SKIP() << "visp-images-data is not installed";
  const CastleScene scene = castleScene(3);
  RenderedSource source(scene.model, scene.intrinsics, scene.poses);
  CadModelTracker tracker(scene.model, scene.intrinsics, test::softwareRendering());
  TrackingLoop loop(source, tracker);
  CountingObserver observer;
  loop.addObserver(observer);
  const std::size_t renders_before = tracker.renderer().renderCount();
  loop.run(scene.poses.front());
  EXPECT_EQ(tracker.renderer().renderCount() - renders_before, 3u); // the tracker's own, one per frame
  ASSERT_EQ(observer.frames.size(), 3u);
  for (const CountingObserver::Seen& seen : observer.frames)
    EXPECT_FALSE(seen.has_model_depth);
}

TEST(TrackingLoop, MaxFramesStopsTheLoopBeforeTheSourceEnds)
{
  if (!castleSimuInstalled())
    GTEST_SKIP() << "visp-images-data is not installed";
  const CastleScene scene = castleScene(5);
  RenderedSource source(scene.model, scene.intrinsics, scene.poses);
  CadModelTracker tracker(scene.model, scene.intrinsics, test::softwareRendering());
  TrackingLoop loop(source, tracker);
  loop.setMaxFrames(2);
  CountingObserver observer;
  loop.addObserver(observer);
  const LoopResult result = loop.run(scene.poses.front());
  EXPECT_EQ(result.num_frames, 2);
  EXPECT_EQ(result.end, LoopEnd::max_frames);
  EXPECT_TRUE(result.end_reason.empty());
  EXPECT_EQ(source.next_calls, 2); // nothing is read beyond what is processed
  EXPECT_EQ(observer.frames.size(), 2u);
}

TEST(TrackingLoop, AnUnreadableFrameIsAFailedFrameAndTheRunGoesOn)
{
  if (!castleSimuInstalled())
    GTEST_SKIP() << "visp-images-data is not installed";
  const CastleScene scene = castleScene(4);
  RenderedSource source(scene.model, scene.intrinsics, scene.poses);
  source.unreadable = {1};
  CadModelTracker tracker(scene.model, scene.intrinsics, test::softwareRendering());
  TrackingLoop loop(source, tracker);
  loop.setModelRenderer(&tracker.renderer());
  CountingObserver observer;
  loop.addObserver(observer);
  loop.run(scene.poses.front());
  ASSERT_EQ(observer.frames.size(), 4u);
  EXPECT_FALSE(observer.frames[1].readable);
  EXPECT_FALSE(observer.frames[1].tracked);
  EXPECT_FALSE(observer.frames[1].has_model_depth);
  EXPECT_EQ(observer.frames[1].failure, "frame 1 is unreadable on purpose");
  for (const int i : {0, 2, 3})
    EXPECT_TRUE(observer.frames[static_cast<std::size_t>(i)].tracked)
        << observer.frames[static_cast<std::size_t>(i)].failure;
}

TEST(TrackingLoop, TheRelocalizationPolicyIsAskedExactlyWhenItsConditionHolds)
{
  if (!castleSimuInstalled())
    GTEST_SKIP() << "visp-images-data is not installed";
  const CastleScene scene = castleScene(6);
  RenderedSource source(scene.model, scene.intrinsics, scene.poses);
  source.empty = {3}; // no depth: the tracker is lost there
  CadModelTracker tracker(scene.model, scene.intrinsics, test::softwareRendering());
  std::vector<int> asked_on; // frames, by the number of frames with depth seen so far
  int frames_with_depth = 0;
  const std::vector<Eigen::Isometry3d>& poses = scene.poses;
  RelocalizationTriggers triggers;
  triggers.initialize = true; // the first pose comes from the policy, not from run()'s argument
  CallableRelocalization policy(
      [&](const DepthFrame& depth) -> std::optional<Eigen::Isometry3d> {
        const int frame = frames_with_depth;
        asked_on.push_back(frame);
        if (depth.countValid() == 0)
          return std::nullopt; // nothing to find the model in
        return poses[static_cast<std::size_t>(frame)];
      },
      triggers);
  // The frame count the policy uses to answer: an observer sees every frame after the policy did.
  struct FrameCounter : TrackingObserver
  {
    int& count;
    explicit FrameCounter(int& c)
        : count(c)
    {}
    void onFrame(const LoopFrame&, LoopRequests&) override
    {
      ++count;
    }
  } counter(frames_with_depth);
  TrackingLoop loop(source, tracker);
  loop.setRelocalization(&policy);
  CountingObserver observer;
  loop.addObserver(observer);
  loop.addObserver(counter);
  Eigen::Isometry3d far_off = Eigen::Isometry3d::Identity();
  far_off.translation() << 0.0, 0.0, 3.0;
  loop.run(far_off);

  // Asked on frame 0 (automatic initialization) and on frame 3 (lost, no depth), on no other.
  EXPECT_EQ(asked_on, (std::vector<int>{0, 3}));
  ASSERT_EQ(observer.frames.size(), 6u);
  EXPECT_TRUE(observer.frames[0].relocalized);
  EXPECT_TRUE(observer.frames[0].tracked) << observer.frames[0].failure;
  EXPECT_TRUE(observer.frames[0].has_estimate);
  EXPECT_LT(computePoseError(poses[0], observer.frames[0].estimate).translation_m, 1e-3);
  EXPECT_FALSE(observer.frames[3].tracked);
  EXPECT_FALSE(observer.frames[3].relocalized);
  EXPECT_NE(observer.frames[3].failure.find("; relocalization found no pose"), std::string::npos)
      << observer.frames[3].failure;
  for (const int i : {1, 2, 4, 5}) {
    EXPECT_TRUE(observer.frames[static_cast<std::size_t>(i)].tracked);
    EXPECT_FALSE(observer.frames[static_cast<std::size_t>(i)].relocalized);
  }
}

TEST(TrackingLoop, BeforeTheAutomaticInitializationFindsAPoseThereIsNoEstimate)
{
  if (!castleSimuInstalled())
    GTEST_SKIP() << "visp-images-data is not installed";
  const CastleScene scene = castleScene(3);
  RenderedSource source(scene.model, scene.intrinsics, scene.poses);
  CadModelTracker tracker(scene.model, scene.intrinsics, test::softwareRendering());
  int asked = 0;
  RelocalizationTriggers triggers;
  triggers.initialize = true;
  CallableRelocalization never_finds(
      [&](const DepthFrame&) -> std::optional<Eigen::Isometry3d> {
        ++asked;
        return std::nullopt;
      },
      triggers);
  TrackingLoop loop(source, tracker);
  loop.setRelocalization(&never_finds);
  loop.setModelRenderer(&tracker.renderer());
  CountingObserver observer;
  loop.addObserver(observer);
  loop.run(scene.poses.front());
  EXPECT_EQ(asked, 3);
  for (const CountingObserver::Seen& seen : observer.frames) {
    EXPECT_FALSE(seen.has_estimate);
    EXPECT_FALSE(seen.tracked);
    EXPECT_FALSE(seen.has_model_depth); // nothing to render at
    EXPECT_EQ(seen.failure, "not initialized yet; relocalization found no pose");
  }
}

TEST(TrackingLoop, AnObserverResetsTheTrackerThroughItsRequest)
{
  if (!castleSimuInstalled())
    GTEST_SKIP() << "visp-images-data is not installed";
  const CastleScene scene = castleScene(3);
  RenderedSource source(scene.model, scene.intrinsics, scene.poses);
  CadModelTracker tracker(scene.model, scene.intrinsics, test::softwareRendering());
  Eigen::Isometry3d moved = scene.poses[1];
  moved.translation().x() += 0.004;
  struct Resetter : TrackingObserver
  {
    Eigen::Isometry3d to;
    void onFrame(const LoopFrame& frame, LoopRequests& requests) override
    {
      if (frame.frame->index == 1)
        requests.reset_camera_from_model = to;
    }
  } resetter;
  resetter.to = moved;
  TrackingLoop loop(source, tracker);
  loop.addObserver(resetter);
  CountingObserver observer;
  loop.addObserver(observer);
  loop.run(scene.poses.front());
  ASSERT_EQ(observer.frames.size(), 3u);
  // The observers see the tracker's own pose on frame 1; frame 2 starts from the reset (4 mm off) and still tracks.
  EXPECT_LT(computePoseError(scene.poses[1], observer.frames[1].estimate).translation_m, 1e-3);
  EXPECT_TRUE(observer.frames[2].tracked) << observer.frames[2].failure;
  EXPECT_LT(computePoseError(scene.poses[2], observer.frames[2].estimate).translation_m, 1e-3);
}

TEST(TrackingLoop, RefusesARendererOfAnotherSizeAndANonFiniteStart)
{
  if (!castleSimuInstalled())
    GTEST_SKIP() << "visp-images-data is not installed";
  const CastleScene scene = castleScene(1);
  RenderedSource source(scene.model, scene.intrinsics, scene.poses);
  CadModelTracker tracker(scene.model, scene.intrinsics, test::softwareRendering());
  DepthRenderer small(DepthRendererBackend::SOFTWARE);
  CameraIntrinsics half = scene.intrinsics;
  half.width /= 2;
  half.height /= 2;
  small.setIntrinsics(half);
  small.setModel(scene.model);
  TrackingLoop loop(source, tracker);
  loop.setModelRenderer(&small);
  EXPECT_THROW(loop.run(scene.poses.front()), std::invalid_argument);
  loop.setModelRenderer(nullptr);
  Eigen::Isometry3d not_finite = scene.poses.front();
  not_finite.translation().x() = std::nan("");
  EXPECT_THROW(loop.run(not_finite), std::invalid_argument);
  EXPECT_THROW(CallableRelocalization(nullptr), std::invalid_argument);
}

TEST(TrackingLoopEvaluation, ALiveLikeStreamWithoutLengthIsEvaluatedToItsEndAndSaysWhy)
{
  if (!castleSimuInstalled())
    GTEST_SKIP() << "visp-images-data is not installed";
  const CastleScene scene = castleScene(4);
  RenderedSource live(scene.model, scene.intrinsics, scene.poses, true);
  EXPECT_FALSE(live.length().has_value());
  CadModelTracker tracker(scene.model, scene.intrinsics, test::softwareRendering());
  const TrackingEvaluation evaluation = evaluateTracking(live, tracker, tracker.renderer(), scene.poses.front());
  EXPECT_EQ(evaluation.num_evaluated_frames, 4);
  EXPECT_EQ(evaluation.num_failed_frames, 0);
  EXPECT_EQ(evaluation.end_of_sequence, "no pose after the last");
  ASSERT_EQ(evaluation.translation_error_mm.size(), 4u);
  for (const double error_mm : evaluation.translation_error_mm)
    EXPECT_LT(error_mm, 1.0);

  // A source of known length that simply ran out has nothing to say.
  RenderedSource dataset(scene.model, scene.intrinsics, scene.poses, false);
  CadModelTracker tracker_2(scene.model, scene.intrinsics, test::softwareRendering());
  EXPECT_TRUE(evaluateTracking(dataset, tracker_2, tracker_2.renderer(), scene.poses.front()).end_of_sequence.empty());
}

TEST(TrackingLoopEvaluation, TheEvaluatorIsOneObserverAmongOthersAndRendersNothingAtTheEstimateItself)
{
  if (!castleSimuInstalled())
    GTEST_SKIP() << "visp-images-data is not installed";
  const CastleScene scene = castleScene(5);
  RenderedSource source(scene.model, scene.intrinsics, scene.poses);
  source.unreadable = {2};
  CadModelTracker tracker(scene.model, scene.intrinsics, test::softwareRendering());
  TrackingLoop loop(source, tracker);
  loop.setModelRenderer(&tracker.renderer());
  TrackingEvaluator evaluator(tracker.renderer());
  CountingObserver overlay_like;
  loop.addObserver(evaluator);
  loop.addObserver(overlay_like);
  const std::size_t renders_before = tracker.renderer().renderCount();
  loop.run(scene.poses.front());
  // Per readable frame: the tracker's render, the loop's at the estimate (metric B and the other observer share it)
  // and the evaluator's at the ground truth (metric A). The unreadable frame is neither tracked nor rendered.
  EXPECT_EQ(tracker.renderer().renderCount() - renders_before, 3u * 4u);
  const TrackingEvaluation& evaluation = evaluator.evaluation();
  EXPECT_EQ(evaluation.num_evaluated_frames, 5);
  EXPECT_EQ(evaluation.failed_frames, (std::vector<int>{2}));
  EXPECT_EQ(evaluation.frames[2].failure, "frame 2 is unreadable on purpose");
  EXPECT_FALSE(evaluation.frames[2].error.has_value()); // the ground truth of a frame not seen is left out
  EXPECT_EQ(evaluation.translation_error_mm.size(), 4u);
  EXPECT_EQ(evaluation.num_resets, 0);
  EXPECT_LT(evaluation.metric_b.median_abs_m, 1e-4);
}

TEST(TrackingLoopEvaluation, EvaluatingADatasetAsAStreamGivesTheSameNumbersAsBySequence)
{
  if (!castleSimuInstalled())
    GTEST_SKIP() << "visp-images-data is not installed";
  const std::unique_ptr<DepthSequence> sequence = openCastleSimuSequence();
  const TriangleMesh model = loadCadModel(sequence->modelParts());
  TrackingEvaluationOptions options;
  options.num_frames = 6;
  CadModelTracker by_sequence(model, sequence->intrinsics(), test::softwareRendering());
  const TrackingEvaluation a = evaluateTracking(static_cast<const DepthSequence&>(*sequence), by_sequence,
                                                by_sequence.renderer(), *sequence->initialCameraFromModel(), options);
  // The sequence's own stream, from a position moved on first: seek() puts it back at frame 0.
  SequenceFrame skipped;
  ASSERT_TRUE(sequence->next(skipped));
  EXPECT_EQ(sequence->position(), 1);
  sequence->seek(0);
  CadModelTracker by_stream(model, sequence->intrinsics(), test::softwareRendering());
  FrameSource& stream = *sequence;
  const TrackingEvaluation b =
      evaluateTracking(stream, by_stream, by_stream.renderer(), *sequence->initialCameraFromModel(), options);
  EXPECT_EQ(sequence->position(), 6);
  ASSERT_EQ(a.frames.size(), 6u);
  ASSERT_EQ(b.frames.size(), 6u);
  EXPECT_EQ(a.translation_error_mm, b.translation_error_mm);
  EXPECT_EQ(a.rotation_error_deg, b.rotation_error_deg);
  EXPECT_EQ(a.metric_b_median_abs_mm, b.metric_b_median_abs_mm);
  EXPECT_EQ(a.metric_a.coarse_outlier_ratio, b.metric_a.coarse_outlier_ratio);
  EXPECT_TRUE(a.final_camera_from_model.isApprox(b.final_camera_from_model, 0.0));
  // The by-sequence overload left the sequence's own stream position alone.
  EXPECT_THROW(sequence->seek(41), std::out_of_range);
}
