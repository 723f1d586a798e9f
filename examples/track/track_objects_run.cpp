// pcl_cad_track with several objects (-object NAME=PART ...): one MultiObjectTracker follows all of them in one
// render per frame; each object gets its own trajectory, its own columns in frames.csv and its own summary block.

#include "../wrong_pose.h"
#include "track_report.h"
#include "track_run.h"

#include <pcl/cad_tracking/common/input_error.h>
#include <pcl/cad_tracking/common/object_name.h>
#include <pcl/cad_tracking/common/pose_math.h>
#include <pcl/cad_tracking/common/progress_bar.h>
#include <pcl/cad_tracking/evaluation/object_pose_metrics.h>
#include <pcl/cad_tracking/evaluation/pose_errors.h>
#include <pcl/cad_tracking/initialization/object_relocalization.h>
#include <pcl/cad_tracking/io/oni_io.h>
#include <pcl/cad_tracking/model/cad_model_io.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/tracker/multi_object_tracker.h>
#include <pcl/cad_tracking/tracker/scene_tracking_loop.h>
#include <pcl/cad_tracking/visualization/image_export.h>
#include <pcl/cad_tracking/visualization/tracking_overlay.h>
#include <pcl/cad_tracking/visualization/tracking_viewer.h>

#include <pcl/console/print.h>

#include <boost/filesystem.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <iomanip>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace pcl {
namespace cad_tracking {
namespace examples {

namespace {

/** What the summary says of one object, gathered frame by frame. */
struct ObjectTally
{
  int tracking = 0, uncertain = 0, lost = 0;
  int trajectory_poses = 0;
  int longest_lost_run = 0, current_lost_run = 0;
  int first_lost_frame = -1;
  double inlier_ratio_sum = 0.0;       // over the frames it was tracked on
  std::map<std::string, int> failures; // reason -> frames
  // GlobalPoseSearch on the pixels the other objects do not explain: the start of an object without -initial_pose
  // and the recovery of a lost one.
  int found_on_frame = -1; // the first search that found it
  int searches = 0, searches_found = 0;
  double search_ms = 0.0;
  std::string last_search_failure; // why the last search that found nothing found nothing
  // Against ground truth, on the frames it was not lost on:
  std::vector<double> adds_mm, add_mm, translation_mm, rotation_deg;
  /** Frames reported `tracking` while beyond 10 mm / 5 deg of the truth (ADD-S beyond 10 mm for a symmetric object,
   * whose pose error a symmetry would inflate): the wrong pose reported as tracked. */
  int tracking_while_wrong = 0;
};

/** What the summary says of the support plane. */
struct PlaneTally
{
  int found_on_frame = -1;
  std::size_t found_points = 0;
  double found_rms_m = 0.0;
  int frames = 0, refitted = 0, moved = 0, kept = 0;
  double refit_rms_sum_m = 0.0;
  std::string last_note;

  void add(const MultiObjectTracker::SupportPlaneReport& report, int frame_index)
  {
    using Update = MultiObjectTracker::SupportPlaneReport::Update;
    if (!report.note.empty())
      last_note = report.note;
    switch (report.update) {
    case Update::none:
      return;
    case Update::found:
      found_on_frame = frame_index;
      found_points = report.fitted_points;
      found_rms_m = report.rms_m;
      break;
    case Update::refitted:
      ++refitted;
      refit_rms_sum_m += report.rms_m;
      break;
    case Update::moved_with_scene:
      ++moved;
      break;
    case Update::kept:
      ++kept;
      break;
    }
    ++frames;
  }

  void print(const MultiObjectTracker& tracker, bool searched) const
  {
    if (!tracker.hasSupportPlane()) {
      std::printf("support plane: never found%s\n", last_note.empty() ? "" : (" (" + last_note + ")").c_str());
      return;
    }
    if (searched && found_on_frame >= 0)
      std::printf("support plane: found on frame %d (RANSAC, %zu inlier points, RMS %.2f mm); ", found_on_frame,
                  found_points, 1e3 * found_rms_m);
    else
      std::printf("support plane: given; ");
    std::printf("rendered on %d frames: refitted on %d (mean RMS %.2f mm), moved with the scene on %d, kept on %d\n",
                frames, refitted, refitted > 0 ? 1e3 * refit_rms_sum_m / refitted : 0.0, moved, kept);
    const Eigen::Vector4d& plane = tracker.supportPlane();
    std::printf("  final plane (camera frame): %.5f x + %.5f y + %.5f z + %.5f = 0\n", plane[0], plane[1], plane[2],
                plane[3]);
  }
};

/** "bunny white, castle red, ...": the colours of objectOverlayColour(), named. */
std::string
outlineLegend(const MultiObjectTracker& tracker)
{
  static const char* const kNames[7] = {"white", "red", "magenta", "orange", "cyan", "pink", "light green"};
  std::string legend;
  for (std::size_t k = 0; k < tracker.numObjects(); ++k)
    legend += (k > 0 ? ", " : "") + tracker.name(k) + " " + kNames[k % 7];
  return legend;
}

/** -overlay DIR with several objects: each frame's raw depth with every object's outline in its own colour, and the
 * signed residual of their joint render. */
class ObjectOverlays
{
public:
  explicit ObjectOverlays(const std::string& folder)
      : folder_(folder)
  {
    if (!boost::filesystem::is_directory(folder_))
      boost::filesystem::create_directories(folder_);
  }

  void write(const SequenceFrame& frame, const DepthFrame& rendered_depth, const ObjectIdImage& rendered_ids,
             std::size_t num_objects)
  {
    char name[32];
    std::snprintf(name, sizeof(name), "%05d.png", frame.index);
    saveRgbPng(folder_ + "/overlay_" + name, trackingOverlay(frame.depth, rendered_depth, rendered_ids, num_objects));
    double range_mm = 0.0;
    saveRgbPng(folder_ + "/residual_" + name, signedResidualImage(frame.depth, rendered_depth, range_mm));
    ++pairs_written_;
  }

  int pairsWritten() const { return pairs_written_; }
  const std::string& folder() const { return folder_; }

private:
  std::string folder_;
  int pairs_written_ = 0;
};

/** An observer of the loop that calls a function: the run's bookkeeping shares its state with the summary. */
class CallableObserver : public SceneTrackingObserver
{
public:
  explicit CallableObserver(std::function<void(const SceneLoopFrame&)> on_frame)
      : on_frame_(std::move(on_frame))
  {}

  void onFrame(const SceneLoopFrame& frame, SceneLoopRequests& requests) override
  {
    (void)requests;
    on_frame_(frame);
  }

private:
  std::function<void(const SceneLoopFrame&)> on_frame_;
};

/** The ground truth of one object, where the sequence knows it: its fixed pose in the sequence's world. */
struct ObjectTruth
{
  bool known = false;
  Eigen::Isometry3d world_from_object = Eigen::Isometry3d::Identity();
  bool symmetric = false;
};

/** Points sampled on each model for ADD / ADD-S, as the one-object run samples its model. */
constexpr std::size_t kModelPointCount = 2000;

void
writeFramesCsvHeader(std::ofstream& csv, const MultiObjectTracker& tracker)
{
  csv << "frame,timestamp_s,track_ms";
  for (std::size_t k = 0; k < tracker.numObjects(); ++k) {
    const std::string& n = tracker.name(k);
    csv << ',' << n << "_state," << n << "_model_inlier_ratio," << n << "_held_directions," << n << "_tx_m," << n
        << "_ty_m," << n << "_tz_m," << n << "_qx," << n << "_qy," << n << "_qz," << n << "_qw," << n
        << "_translation_error_mm," << n << "_rotation_error_deg," << n << "_adds_mm," << n << "_failure";
  }
  csv << '\n';
}

/** One object's errors on one frame; NaN where there is no ground truth. */
struct ObjectErrors
{
  double translation_mm = std::nan(""), rotation_deg = std::nan(""), adds_mm = std::nan(""), add_mm = std::nan("");
};

std::string
optionalNumber(double value, int precision)
{
  if (!std::isfinite(value))
    return "";
  std::ostringstream text;
  text << std::fixed << std::setprecision(precision) << value;
  return text.str();
}

void
writeFramesCsvLine(std::ofstream& csv, const SequenceFrame& frame, double track_ms,
                   const std::vector<TrackingReport>& reports, const MultiObjectTracker& tracker,
                   const std::vector<ObjectErrors>& errors)
{
  csv << frame.index << ',' << std::fixed << std::setprecision(6) << frame.timestamp_s << ',' << std::setprecision(3)
      << track_ms;
  for (std::size_t k = 0; k < reports.size(); ++k) {
    const TrackingReport& report = reports[k];
    const Eigen::Isometry3d& pose = tracker.pose(k);
    const Eigen::Quaterniond q(pose.linear());
    const int held = report.icp.levels.empty() ? 0 : report.icp.levels.back().held_directions;
    csv << ',' << trackingStateName(report.state) << ',' << std::setprecision(4) << report.model_inlier_ratio << ','
        << held << ',' << std::setprecision(6) << pose.translation().x() << ',' << pose.translation().y() << ','
        << pose.translation().z() << ',' << std::setprecision(7) << q.x() << ',' << q.y() << ',' << q.z() << ','
        << q.w() << ',' << optionalNumber(errors[k].translation_mm, 4) << ','
        << optionalNumber(errors[k].rotation_deg, 5) << ',' << optionalNumber(errors[k].adds_mm, 4) << ','
        << csvTextField(report.tracked ? std::string() : report.failure_reason);
  }
  csv << '\n';
}

} // namespace

int
runTrackObjects(const TrackOptions& options, CommandLine& command_line, const OpenedSource& opened)
{
  FrameSource& source = opened.source();
  const std::vector<SceneObjectEntry> scene_file =
      opened.dataset ? opened.dataset->sceneObjects() : std::vector<SceneObjectEntry>();
  // The objects: as -object names them, or as the sequence's scene file does, started from frame 0's ground truth.
  std::vector<SceneObjectOptions> scene = options.objects;
  // One model (-model, or the sequence's own) tracked with a support plane: one object named after its file, started
  // as the one-object run starts it, scored against the sequence's camera_from_model.
  const bool one_model = scene.empty() && (!options.model_parts.empty() || scene_file.empty());
  if (one_model) {
    refuseOptionsSeveralObjectsLack(command_line);
    SceneObjectOptions object;
    object.parts = options.model_parts;
    if (object.parts.empty() && opened.dataset)
      object.parts = opened.dataset->modelParts();
    if (object.parts.empty())
      command_line.fail("no -model given and " + source.name() + " has no known model (see -h)");
    object.name = boost::filesystem::path(object.parts.front().path).stem().string();
    for (char& c : object.name)
      if (!isObjectName(std::string(1, c)))
        c = '_';
    if (!isObjectName(object.name))
      object.name = "object";
    object.initial_pose_given = options.initialization.initial_pose.has_value() || !options.initialization.auto_init;
    if (options.initialization.initial_pose)
      object.initial_camera_from_object = *options.initialization.initial_pose;
    else if (!options.initialization.auto_init) {
      if (!source.initialCameraFromModel())
        command_line.fail("no -initial_pose given and " + source.name() +
                          " has no known initial pose (drop -no_auto_init to search for it)");
      object.initial_camera_from_object = *source.initialCameraFromModel();
    }
    scene.push_back(object);
  } else if (scene.empty()) {
    refuseOptionsSeveralObjectsLack(command_line);
    if (options.initialization.initial_pose)
      command_line.fail("-initial_pose: " + source.name() + " names " + std::to_string(scene_file.size()) +
                        " objects (" + tumSceneObjectsFileName() +
                        "); start them with -object NAME=PART -initial_pose NAME=NUMBERS, or track one model with "
                        "-model");
    const std::optional<Eigen::Isometry3d> camera_from_world = source.initialCameraFromModel();
    if (!camera_from_world)
      command_line.fail(source.name() + " names several objects (" + tumSceneObjectsFileName() +
                        ") but has no ground truth at frame 0 to start them from: give -object NAME=PART and "
                        "-initial_pose NAME=NUMBERS");
    for (const SceneObjectEntry& entry : scene_file) {
      SceneObjectOptions object;
      object.name = entry.name;
      object.parts = {entry.model};
      object.initial_camera_from_object = *camera_from_world * entry.world_from_object;
      scene.push_back(object);
    }
  }
  const std::string out_dir =
      options.output.out_dir.empty() ? "out/track_" + source.name() + "_objects" : options.output.out_dir;
  if (!boost::filesystem::is_directory(out_dir))
    boost::filesystem::create_directories(out_dir);

  std::vector<MultiObjectTracker::Object> objects;
  for (const SceneObjectOptions& object : scene)
    objects.push_back({object.name, loadCadModel(object.parts)});
  const CameraIntrinsics intrinsics = source.intrinsics();
  const TrackerOptions& tracker_options = options.tracker.options;
  MultiObjectTracker tracker(objects, intrinsics, tracker_options);
  for (std::size_t k = 0; k < scene.size(); ++k)
    if (scene[k].initial_pose_given)
      tracker.reset(k, scene[k].initial_camera_from_object);
  if (options.support_plane.mode == SupportPlaneChoice::Mode::given)
    tracker.setSupportPlane(options.support_plane.plane_camera);
  else if (options.support_plane.mode == SupportPlaneChoice::Mode::automatic)
    tracker.findSupportPlane();
  PlaneTally plane_tally;
  std::optional<ObjectOverlays> overlays;
  if (!options.output.overlay_dir.empty())
    overlays.emplace(options.output.overlay_dir);
  std::unique_ptr<TrackingViewer> viewer;
  bool viewer_open = false;
  if (options.output.view) {
    const TrackingViewerOptions viewer_options = viewerOptions(options);
    std::vector<TrackingViewerObject> shown;
    for (const MultiObjectTracker::Object& object : objects)
      shown.push_back({object.name, object.model});
    viewer = std::make_unique<TrackingViewer>(shown, intrinsics, viewer_options);
    viewer_open = true;
  }
  // Start (an object without -initial_pose) and recovery: a search per object on the pixels the others do not
  // explain (SceneTrackingLoop). A lost object is searched for again only when asked (-relocalize): on objects3 (D435)
  // the search found the small cube three times at wrong poses that then tracked "confidently" (docs/ACCURACY.md),
  // while the object held in the scene comes back by itself when it reappears.
  ObjectSearchTriggers search_triggers;
  search_triggers.start_without_pose = options.initialization.auto_init;
  search_triggers.relocalize_lost = command_line.given("-relocalize");
  GlobalPoseSearchObjectRelocalization global_search(objects, intrinsics, tracker_options, search_triggers);
  CallableObjectRelocalization relocalization(
      [&](std::size_t k, const DepthFrame& unexplained) {
        try {
          return global_search.search(k, unexplained);
        } catch (const std::invalid_argument& error) {
          std::string files;
          for (const CadModelPart& part : scene[k].parts)
            files += (files.empty() ? "" : ", ") + part.path;
          // The policy's message names the object and the problem; what the search is for is the program's to say.
          throw InputError(files, 0,
                           std::string(error.what()) +
                               " (the search starts an object without -initial_pose and recovers a lost one; "
                               "-no_auto_init runs none)");
        }
      },
      search_triggers);

  // Ground truth for the objects the sequence knows by name: the frame's camera_from_world times the object's pose.
  std::vector<ObjectTruth> truths(tracker.numObjects());
  std::vector<std::optional<ModelPoints>> model_points(tracker.numObjects());
  for (std::size_t k = 0; k < tracker.numObjects(); ++k)
    for (const SceneObjectEntry& entry : scene_file)
      if (entry.name == tracker.name(k) && source.hasGroundTruth() && !one_model) {
        truths[k] = {true, entry.world_from_object, entry.symmetric};
        model_points[k].emplace(objects[k].model, kModelPointCount, 0);
      }
  if (one_model && scene_file.empty() && source.hasGroundTruth()) { // the sequence's ground truth is camera_from_model itself
    truths[0] = {true, Eigen::Isometry3d::Identity(), false};
    model_points[0].emplace(objects[0].model, kModelPointCount, 0);
  }

  const std::string run_title = "pcl_cad_track on " + source.name();
  std::vector<std::ofstream> trajectories, ground_truths;
  for (std::size_t k = 0; k < tracker.numObjects(); ++k) {
    const std::string& name = tracker.name(k);
    trajectories.emplace_back(out_dir + "/trajectory_" + name + "_tum.txt");
    trajectories.back() << "# timestamp tx ty tz qx qy qz qw (" << name << "_from_camera, metres), object " << name
                        << ", " << run_title << '\n';
    if (truths[k].known) {
      ground_truths.emplace_back(out_dir + "/ground_truth_" + name + "_tum.txt");
      ground_truths.back() << "# timestamp tx ty tz qx qy qz qw (" << name
                           << "_from_camera, metres), ground truth of object " << name << ", " << source.name() << '\n';
    } else {
      ground_truths.emplace_back();
    }
  }
  std::ofstream frames_csv(out_dir + "/frames.csv");
  writeFramesCsvHeader(frames_csv, tracker);
  // Every search, one line each: why an object did not start is there, not only in the summary's last reason.
  std::ofstream searches_csv;
  int searches_written = 0;
  for (const std::ofstream& file : trajectories)
    if (!file)
      throw std::runtime_error("cannot write to " + out_dir);
  if (!frames_csv)
    throw std::runtime_error("cannot write to " + out_dir);

  const std::optional<int> length = options.source.frames ? options.source.frames : source.length();
  std::optional<ProgressBar> progress;
  if (length)
    progress.emplace("tracking " + std::to_string(tracker.numObjects()) + " objects in " + source.name(), *length);
  std::vector<ObjectTally> tallies(tracker.numObjects());
  std::vector<ObjectErrors> errors(tracker.numObjects());
  std::vector<double> track_ms;
  // The run's bookkeeping, one observer of the loop: per object its errors against the truth, states, searches,
  // trajectory and frames.csv columns.
  CallableObserver record([&](const SceneLoopFrame& loop_frame) {
    const SequenceFrame& frame = *loop_frame.frame;
    const std::vector<TrackingReport>& reports = *loop_frame.reports;
    if (frame.readable()) {
      track_ms.push_back(loop_frame.track_ms);
      plane_tally.add(tracker.lastSupportPlaneReport(), frame.index);
    }
    for (std::size_t k = 0; k < reports.size(); ++k) {
      const TrackingReport& report = reports[k];
      ObjectTally& tally = tallies[k];
      const ObjectSearchRecord& search = (*loop_frame.searches)[k];
      if (search.searched) {
        if (!searches_csv.is_open()) {
          searches_csv.open(out_dir + "/searches.csv");
          searches_csv << "frame,object,found,search_ms,adds_mm_of_found,failure\n";
        }
        ++searches_written;
        ++tally.searches;
        tally.search_ms += search.outcome.time_ms;
        if (search.found) {
          ++tally.searches_found;
          if (tally.found_on_frame < 0)
            tally.found_on_frame = frame.index;
        } else {
          tally.last_search_failure = search.outcome.failure_reason;
        }
      }
      errors[k] = ObjectErrors();
      if (truths[k].known && frame.ground_truth_camera_from_model) {
        const Eigen::Isometry3d truth = *frame.ground_truth_camera_from_model * truths[k].world_from_object;
        writeTumPose(ground_truths[k], frame.timestamp_s, truth);
        const PoseError error = computePoseError(truth, tracker.pose(k));
        errors[k] = {1e3 * error.translation_m, error.rotation_deg, 1e3 * model_points[k]->addS(truth, tracker.pose(k)),
                     1e3 * model_points[k]->add(truth, tracker.pose(k))};
      }
      if (search.searched)
        searches_csv << frame.index << ',' << tracker.name(k) << ',' << (search.found ? 1 : 0) << ','
                     << std::fixed << std::setprecision(1) << search.outcome.time_ms << ','
                     << (search.found ? optionalNumber(errors[k].adds_mm, 3) : std::string()) << ','
                     << csvTextField(search.outcome.failure_reason) << '\n';
      switch (report.state) {
      case TrackingState::tracking:
        ++tally.tracking;
        break;
      case TrackingState::uncertain:
        ++tally.uncertain;
        break;
      case TrackingState::lost:
        ++tally.lost;
        break;
      }
      if (report.state == TrackingState::lost) {
        tally.longest_lost_run = std::max(tally.longest_lost_run, ++tally.current_lost_run);
        if (tally.first_lost_frame < 0)
          tally.first_lost_frame = frame.index;
        ++tally.failures[report.failure_reason.empty() ? "lost" : report.failure_reason];
        continue;
      }
      tally.current_lost_run = 0;
      tally.inlier_ratio_sum += report.model_inlier_ratio;
      // As for one object: the trajectory holds the poses estimated from their frame, not a lost frame's held one.
      writeTumPose(trajectories[k], frame.timestamp_s, tracker.pose(k));
      ++tally.trajectory_poses;
      if (std::isfinite(errors[k].adds_mm)) {
        tally.adds_mm.push_back(errors[k].adds_mm);
        tally.add_mm.push_back(errors[k].add_mm);
        tally.translation_mm.push_back(errors[k].translation_mm);
        tally.rotation_deg.push_back(errors[k].rotation_deg);
        const bool wrong =
            isWrongPose(errors[k].translation_mm, errors[k].rotation_deg, errors[k].adds_mm, truths[k].symmetric);
        if (wrong && report.state == TrackingState::tracking)
          ++tally.tracking_while_wrong;
      }
    }
    writeFramesCsvLine(frames_csv, frame, loop_frame.track_ms, reports, tracker, errors);
  });
  SceneTrackingLoop loop(source, tracker);
  // -overlay and -view: the objects at the poses the frame ended with, rendered once by the loop for both.
  std::vector<Eigen::Isometry3d> shown_poses(tracker.numObjects());
  std::vector<bool> shown_has_pose(tracker.numObjects());
  std::vector<TrackingState> shown_states(tracker.numObjects());
  CallableObserver show([&](const SceneLoopFrame& loop_frame) {
    const SequenceFrame& frame = *loop_frame.frame;
    if (loop_frame.final_depth == nullptr)
      return;
    if (overlays)
      overlays->write(frame, *loop_frame.final_depth, *loop_frame.final_ids, tracker.numObjects());
    if (!viewer_open)
      return;
    for (std::size_t k = 0; k < tracker.numObjects(); ++k) {
      shown_poses[k] = tracker.pose(k);
      shown_has_pose[k] = tracker.hasPose(k);
      shown_states[k] = (*loop_frame.reports)[k].state;
    }
    if (!viewer->showObjects(frame.index, frame.depth, *loop_frame.final_depth, shown_poses, shown_has_pose,
                             shown_states)) {
      viewer_open = false; // closed by the user: tracking goes on, without the render the viewer needed
      loop.setRenderFinalPoses(overlays.has_value());
      pcl::console::print_info("pcl_cad_track: the viewer was closed on frame %d; tracking goes on\n", frame.index);
    }
  });
  int frames_done = 0;
  CallableObserver show_progress([&](const SceneLoopFrame&) {
    if (progress)
      progress->update(++frames_done);
  });

  loop.setRelocalization(&relocalization);
  loop.setRenderFinalPoses(overlays.has_value() || viewer_open);
  if (options.source.frames)
    loop.setMaxFrames(*options.source.frames);
  loop.addObserver(record);
  loop.addObserver(show);
  loop.addObserver(show_progress);
  const SceneLoopResult loop_result = loop.run();
  const int num_frames = loop_result.num_frames;
  if (progress)
    progress->finish();
  for (std::ofstream& file : trajectories)
    file.close();
  for (std::ofstream& file : ground_truths)
    if (file.is_open())
      file.close();
  frames_csv.close();
  if (searches_csv.is_open())
    searches_csv.close();

  std::printf("\npcl_cad_track: %s, %zu objects tracked together (MultiObjectTracker%s), %d frames, %s renderer, "
              "iterations %d %d %d\n",
              source.name().c_str(), tracker.numObjects(),
              options.objects.empty() ? std::string(", from " + std::string(tumSceneObjectsFileName())).c_str() : "",
              num_frames, toString(tracker_options.renderer_backend).c_str(),
              tracker_options.icp.iterations_per_level[0],
              tracker_options.icp.iterations_per_level.size() > 1 ? tracker_options.icp.iterations_per_level[1] : 0,
              tracker_options.icp.iterations_per_level.size() > 2 ? tracker_options.icp.iterations_per_level[2] : 0);
  if (const std::optional<LiveCameraCounts> counts = liveCameraCounts(source))
    printLiveCameraLine(*counts, loop_result.end == LoopEnd::max_frames
                                     ? "stopped after -frames " + std::to_string(num_frames)
                                     : loop_result.end_reason);
  std::vector<std::string> written;
  for (std::size_t k = 0; k < tracker.numObjects(); ++k) {
    const ObjectTally& tally = tallies[k];
    const std::string& name = tracker.name(k);
    const int tracked = tally.tracking + tally.uncertain;
    std::printf("object %s (%zu triangles, %zu part(s)%s):\n", name.c_str(), objects[k].model.numTriangles(),
                scene[k].parts.size(), truths[k].symmetric ? ", symmetric" : "");
    std::printf("  states: tracking %d, uncertain %d, lost %d", tally.tracking, tally.uncertain, tally.lost);
    if (tally.lost > 0)
      std::printf(" (first lost on frame %d, longest lost run %d frames)", tally.first_lost_frame,
                  tally.longest_lost_run);
    std::printf("\n  trajectory_%s_tum.txt: %d poses\n", name.c_str(), tally.trajectory_poses);
    if (!scene[k].initial_pose_given)
      std::printf("  start: %s\n", tally.found_on_frame >= 0
                                       ? ("found on frame " + std::to_string(tally.found_on_frame) +
                                          " by the search on the pixels the others do not explain")
                                             .c_str()
                                       : "never found by the search");
    if (tally.searches > 0)
      std::printf("  searches (GlobalPoseSearch): %d, found %d, %.0f ms in all%s\n", tally.searches,
                  tally.searches_found, tally.search_ms,
                  tally.last_search_failure.empty() ? ""
                                                    : ("; the last that found nothing: " + tally.last_search_failure)
                                                          .c_str());
    written.push_back("trajectory_" + name + "_tum.txt");
    if (tracked > 0)
      std::printf("  mean coverage of its visible surface on tracked frames: %.3f\n", tally.inlier_ratio_sum / tracked);
    if (truths[k].known) {
      written.push_back("ground_truth_" + name + "_tum.txt");
      if (!tally.adds_mm.empty()) {
        const ErrorStatistics adds = summarize(tally.adds_mm), add = summarize(tally.add_mm);
        const ErrorStatistics translation = summarize(tally.translation_mm), rotation = summarize(tally.rotation_deg);
        std::printf("  against ground truth on its %zu tracked frames: ADD-S mean %.3f mm, median %.3f, max %.3f; "
                    "ADD mean %.3f mm\n",
                    tally.adds_mm.size(), adds.mean_abs, adds.median_abs, adds.max_abs, add.mean_abs);
        std::printf("  translation error mean %.3f mm, max %.3f; rotation error mean %.4f deg, max %.4f\n",
                    translation.mean_abs, translation.max_abs, rotation.mean_abs, rotation.max_abs);
      }
      std::printf("  reported tracking while beyond %g mm / %g deg of the truth%s: %d frame(s)\n",
                  kWrongPoseTranslationMm, kWrongPoseRotationDeg, truths[k].symmetric ? " (ADD-S, symmetric)" : "",
                  tally.tracking_while_wrong);
    }
    // The most frequent reasons, so that a user sees why without reading frames.csv.
    std::vector<std::pair<int, std::string>> reasons;
    for (const auto& [reason, count] : tally.failures)
      reasons.emplace_back(count, reason);
    std::sort(reasons.begin(), reasons.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
    for (std::size_t r = 0; r < reasons.size() && r < 3; ++r)
      std::printf("  lost on %d frame(s): %s\n", reasons[r].first, reasons[r].second.c_str());
    const Eigen::Isometry3d& pose = tracker.pose(k);
    const Eigen::AngleAxisd rotation(pose.linear());
    const Eigen::Vector3d axis_angle = rotation.axis() * rotation.angle();
    std::printf("  final camera_from_%s: translation (%.5f, %.5f, %.5f) m, axis-angle (%.5f, %.5f, %.5f) rad\n",
                name.c_str(), pose.translation().x(), pose.translation().y(), pose.translation().z(), axis_angle.x(),
                axis_angle.y(), axis_angle.z());
  }
  if (options.support_plane.mode != SupportPlaneChoice::Mode::off)
    plane_tally.print(tracker, options.support_plane.mode == SupportPlaneChoice::Mode::automatic);
  if (!track_ms.empty())
    std::printf("time per frame (all objects), median ms over %zu frames: %.2f\n", track_ms.size(), median(track_ms));
  const bool any_truth = std::any_of(truths.begin(), truths.end(), [](const ObjectTruth& t) { return t.known; });
  if (source.hasGroundTruth() && !any_truth)
    std::printf("ground truth: %s's is one camera pose for its own model, and it names no objects (%s); not "
                "compared per object\n",
                source.name().c_str(), tumSceneObjectsFileName());
  std::string written_list;
  for (const std::string& name : written)
    written_list += name + ", ";
  std::printf("wrote %s/{%sframes.csv%s}\n", out_dir.c_str(), written_list.c_str(),
              searches_written > 0 ? (", searches.csv (" + std::to_string(searches_written) + " searches)").c_str()
                                   : "");
  if (overlays)
    std::printf("wrote %d overlay_NNNNN.png and residual_NNNNN.png pairs to %s (object outlines: %s)\n",
                overlays->pairsWritten(), overlays->folder().c_str(), outlineLegend(tracker).c_str());
  if (viewer && !options.output.view_screenshot_dir.empty())
    std::printf("wrote %d view_NNNNN.png to %s (objects: %s)\n", viewer->screenshotsWritten(),
                options.output.view_screenshot_dir.c_str(), outlineLegend(tracker).c_str());
  return 0;
}

} // namespace examples
} // namespace cad_tracking
} // namespace pcl
