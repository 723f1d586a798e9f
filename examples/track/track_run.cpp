#include "track_run.h"

#include "track_report.h"

#include <pcl/cad_tracking/common/input_error.h>
#include <pcl/cad_tracking/common/progress_bar.h>
#include <pcl/cad_tracking/evaluation/object_pose_metrics.h>
#include <pcl/cad_tracking/evaluation/tracking_evaluation.h>
#include <pcl/cad_tracking/initialization/global_pose_search.h>
#include <pcl/cad_tracking/io/depth_sequence.h>
#include <pcl/cad_tracking/io/oni_io.h>
#include <pcl/cad_tracking/model/cad_model_io.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/tracker/cad_model_tracker.h>
#include <pcl/cad_tracking/tracker/frame_to_frame_tracker.h>
#include <pcl/cad_tracking/tracker/tracking_loop.h>
#include <pcl/cad_tracking/visualization/tracking_observers.h>
#include <pcl/cad_tracking/visualization/tracking_viewer.h>

#include <pcl/console/print.h>

#include <boost/filesystem.hpp>

#include <chrono>
#include <cstdio>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace pcl {
namespace cad_tracking {
namespace examples {

namespace {

/** Points sampled on the model for ADD / ADD-S: their sampling floor for a symmetric pose, 0.5 sqrt(area / N), is
 * 0.4 mm on a 20 cm cube's 0.24 m^2, and 2000 kd-tree queries per frame cost about a millisecond. */
constexpr std::size_t kModelPointCount = 2000;

/** The progress bar over a known number of frames; for a live camera without -frames, a status line once a second. */
class ProgressObserver : public TrackingObserver
{
public:
  ProgressObserver(const FrameSource& source, std::optional<int> frames)
      : source_(source)
  {
    if (frames)
      progress_.emplace("tracking " + source.name(), *frames);
  }

  void onFrame(const LoopFrame& frame, LoopRequests&) override
  {
    if (progress_) {
      progress_->update(frame.frame->index + 1);
    } else if (std::chrono::steady_clock::now() - last_status_ > std::chrono::seconds(1)) {
      last_status_ = std::chrono::steady_clock::now();
      const LiveCameraCounts counts = liveCameraCounts(source_).value_or(LiveCameraCounts());
      std::fprintf(stderr, "\rlive %s: %d frames tracked, %d dropped, %s   ", source_.name().c_str(),
                   counts.taken_frames, counts.dropped_frames, trackingStateName(frame.report->state));
    }
  }

  void onEnd(const LoopResult&) override
  {
    if (progress_)
      progress_->finish();
    else
      std::fprintf(stderr, "\n"); // ends the live status line
  }

private:
  const FrameSource& source_;
  std::optional<ProgressBar> progress_;
  std::chrono::steady_clock::time_point last_status_ = std::chrono::steady_clock::now();
};

/** The model's file, or its parts' files separated by ", ", for messages. */
std::string
modelFileNames(const std::vector<CadModelPart>& parts)
{
  std::string names;
  for (const CadModelPart& part : parts)
    names += (names.empty() ? "" : ", ") + part.path;
  return names;
}

} // namespace

OpenedSource
openSource(const TrackOptions& options, CommandLine& command_line)
{
  OpenedSource opened;
  const SourceOptions& source = options.source;
  DepthSequenceOptions sequence_options;
  sequence_options.intrinsics.path = source.intrinsics.path;
  sequence_options.intrinsics.intrinsics = source.intrinsics.values;
  if (isLiveCameraSpec(source.spec))
    opened.camera = openFrameSource(source.spec, sequence_options);
  else
    opened.dataset = openDepthSequence(source.spec, sequence_options);
  const FrameSource& frames = opened.source();
  if (options.evaluation.corrected_ground_truth && !frames.hasGroundTruth())
    command_line.fail("-corrected_gt needs ground truth, and " + frames.name() + " has none");
  if (source.frames && opened.dataset && *source.frames > opened.dataset->size())
    command_line.fail("-frames " + std::to_string(*source.frames) + ": " + frames.name() + " has " +
                      std::to_string(opened.dataset->size()) + " frames");
  if (options.tracker.options.raw_filter.undistort && frames.intrinsics().distortion.isZero())
    command_line.fail("-undistort: the intrinsics of " + frames.name() +
                      (source.intrinsics.given() ? " (" + source.intrinsics.source() + ")" : "") +
                      " have no lens distortion to remove");
  return opened;
}

TrackingViewerOptions
viewerOptions(const TrackOptions& options)
{
  if (!options.output.view_screenshot_dir.empty() &&
      !boost::filesystem::is_directory(options.output.view_screenshot_dir))
    boost::filesystem::create_directories(options.output.view_screenshot_dir);
  TrackingViewerOptions viewer_options;
  viewer_options.screenshot_dir = options.output.view_screenshot_dir;
  viewer_options.start_paused = options.output.view_paused;
  viewer_options.max_distance_m = options.tracker.options.icp.max_distance_m;
  return viewer_options;
}

int
runTrack(const TrackOptions& options, CommandLine& command_line)
{
  const OpenedSource opened = openSource(options, command_line);
  // Several objects: named with -object, or by the sequence's scene file when no model is chosen on the command line.
  const bool scene_file_objects = options.objects.empty() && options.model_parts.empty() &&
                                  options.tracker.method == "model" && opened.dataset &&
                                  !opened.dataset->sceneObjects().empty();
  // A support plane is rendered with the objects by the several-object tracker, also for one model.
  if (!options.objects.empty() || scene_file_objects || options.support_plane.mode != SupportPlaneChoice::Mode::off)
    return runTrackObjects(options, command_line, opened);
  FrameSource& source = opened.source();
  const std::string& method = options.tracker.method;
  const TrackerOptions& tracker_options = options.tracker.options;
  const InitializationOptions& initialization = options.initialization;
  const std::string out_dir = options.output.out_dir.empty()
                                  ? "out/track_" + source.name() + (method == "model" ? "" : "_" + method)
                                  : options.output.out_dir;
  if (!boost::filesystem::is_directory(out_dir))
    boost::filesystem::create_directories(out_dir);

  std::vector<CadModelPart> parts = options.model_parts;
  if (parts.empty() && opened.dataset)
    parts = opened.dataset->modelParts();
  if (parts.empty())
    command_line.fail("no -model given and " + source.name() + " has no known model (see -h)");
  const TriangleMesh model = loadCadModel(parts);

  Eigen::Isometry3d initial_pose = initialization.initial_pose.value_or(Eigen::Isometry3d::Identity());
  if (!initialization.initial_pose && !initialization.auto_init) {
    if (!source.initialCameraFromModel())
      command_line.fail("no -initial_pose given and " + source.name() + " has no known initial pose" +
                        std::string(method == "model" ? " (drop -no_auto_init to search for it)" : ""));
    initial_pose = *source.initialCameraFromModel();
  }

  const CameraIntrinsics intrinsics = source.intrinsics();
  // The model-based tracker renders with its own renderer, which also serves the loop's render at the estimate and
  // the metrics; the baseline has no model, so the model is rendered at its estimates by a renderer of its own, as
  // the paper evaluates KinectFusion.
  std::unique_ptr<DepthTracker> tracker;
  std::unique_ptr<DepthRenderer> evaluation_renderer;
  DepthRenderer* renderer = nullptr;
  if (method == "model") {
    auto model_tracker = std::make_unique<CadModelTracker>(model, intrinsics, tracker_options);
    renderer = &model_tracker->renderer();
    tracker = std::move(model_tracker);
  } else {
    tracker = std::make_unique<FrameToFrameTracker>(intrinsics, tracker_options);
    evaluation_renderer = std::make_unique<DepthRenderer>(tracker_options.renderer_backend);
    evaluation_renderer->setIntrinsics(intrinsics);
    evaluation_renderer->setModel(model);
    renderer = evaluation_renderer.get();
  }
  TrackingLoop loop(source, *tracker);
  loop.setModelRenderer(renderer);
  if (options.source.frames)
    loop.setMaxFrames(*options.source.frames);

  std::unique_ptr<GlobalPoseSearch> search;
  std::unique_ptr<GlobalPoseSearchRelocalization> relocalization;
  if (initialization.relocalize) {
    TrackerOptions search_tracker_options = tracker_options;
    search_tracker_options.renderer_backend = DepthRendererBackend::SOFTWARE; // its own renderer; needs no display
    try {
      search = std::make_unique<GlobalPoseSearch>(model, intrinsics, search_tracker_options);
    } catch (const std::invalid_argument& error) {
      // The search's own message cannot name the model's file (it is given a mesh); the user needs it.
      throw InputError(modelFileNames(parts), 0,
                       std::string("this model cannot serve the global pose search, which finds the first pose "
                                   "and relocalizes (-no_auto_init runs none): ") +
                           error.what());
    }
    RelocalizationTriggers triggers;
    triggers.initialize = initialization.auto_init;
    triggers.after_uncertain_frames = initialization.relocalize_after_uncertain_frames;
    relocalization = std::make_unique<GlobalPoseSearchRelocalization>(*search, triggers);
    loop.setRelocalization(relocalization.get());
  }

  // Where there is ground truth, the object-pose metrics too: ADD and ADD-S on points sampled uniformly by area, and
  // the four-point reprojection criterion (evaluation/object_pose_metrics.h).
  std::optional<ModelPoints> model_points;
  std::optional<FourPointReprojection> four_points;
  TrackingEvaluatorOptions evaluator_options;
  evaluator_options.resets = options.evaluation.resets;
  if (source.hasGroundTruth()) {
    model_points.emplace(model, kModelPointCount, 0);
    four_points.emplace(model, intrinsics);
    evaluator_options.model_points = &*model_points;
    evaluator_options.four_point_reference = &*four_points;
  }
  // Every frame's results leave memory as soon as it is evaluated (FrameRecorder): the run's memory does not grow
  // with its length.
  evaluator_options.keep_per_frame_records = false;
  FrameRecorder frames(out_dir,
                       std::string("pcl_cad_track ") + (method == "model" ? "" : "-method " + method + " ") + "on " +
                           source.name(),
                       options.evaluation.corrected_ground_truth);
  evaluator_options.on_frame = [&frames](const FrameEvaluation& record) {
    frames.record(record);
    if (!record.tracked())
      pcl::console::print_warn("\nframe %d: tracking failure: %s\n", record.frame, record.failure.c_str());
  };
  TrackingEvaluator evaluator(*renderer, evaluator_options);
  loop.addObserver(evaluator);

  // -overlay and -view draw the frame and the render the loop already has: no second read, no second render.
  std::optional<OverlayImageWriter> overlays;
  if (!options.output.overlay_dir.empty()) {
    overlays.emplace(options.output.overlay_dir);
    loop.addObserver(*overlays);
  }
  std::unique_ptr<TrackingViewer> viewer;
  std::optional<TrackingViewerObserver> viewer_observer;
  if (options.output.view) {
    const TrackingViewerOptions viewer_options = viewerOptions(options);
    viewer = std::make_unique<TrackingViewer>(model, intrinsics, viewer_options);
    viewer_observer.emplace(*viewer);
    loop.addObserver(*viewer_observer);
  }
  const std::optional<int> progress_frames = options.source.frames ? options.source.frames : source.length();
  ProgressObserver progress(source, progress_frames);
  loop.addObserver(progress);

  loop.run(initial_pose);
  const TrackingEvaluation& evaluation = evaluator.evaluation();
  frames.close();

  std::vector<std::string> written = {"trajectory_tum.txt"};
  if (opened.dataset && opened.dataset->hasGroundTruth()) {
    writeGroundTruthTum(out_dir + "/ground_truth_tum.txt", *opened.dataset, evaluation.num_evaluated_frames);
    written.push_back("ground_truth_tum.txt");
  }
  written.push_back("frames.csv");
  RunDescription run;
  run.source_name = source.name();
  run.method = method;
  run.model_triangles = model.numTriangles();
  run.tracker_options = tracker_options;
  run.intrinsics_arguments = options.source.intrinsics;
  run.intrinsics = intrinsics;
  run.live_counts = liveCameraCounts(source);
  run.frames_asked = options.source.frames.value_or(0);
  run.relocalize = initialization.relocalize;
  run.auto_init = initialization.auto_init;
  run.corrected_ground_truth = options.evaluation.corrected_ground_truth;
  run.model_points = model_points ? &*model_points : nullptr;
  run.four_points = four_points ? &*four_points : nullptr;
  printSummary(run, evaluation, frames);
  writePlots(out_dir, run, evaluation, frames.rows(), options.output.histogram_binning, written);

  std::string written_list;
  for (const std::string& name : written)
    if (boost::filesystem::exists(out_dir + "/" + name))
      written_list += (written_list.empty() ? "" : ", ") + name;
  std::printf("wrote %s/{%s}\n", out_dir.c_str(), written_list.c_str());
  if (overlays)
    std::printf("wrote %d overlay_NNNNN.png and residual_NNNNN.png pairs to %s\n", overlays->pairsWritten(),
                overlays->folder().c_str());
  if (viewer && !options.output.view_screenshot_dir.empty())
    std::printf("wrote %d view_NNNNN.png to %s\n", viewer->screenshotsWritten(),
                options.output.view_screenshot_dir.c_str());
  return 0;
}

} // namespace examples
} // namespace cad_tracking
} // namespace pcl
