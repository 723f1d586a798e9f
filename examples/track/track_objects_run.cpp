// pcl_cad_track with several objects (-object NAME=PART ...): one MultiObjectTracker follows all of them in one
// render per frame; each object gets its own trajectory, its own columns in frames.csv and its own summary block.

#include "track_report.h"
#include "track_run.h"

#include <pcl/cad_tracking/common/progress_bar.h>
#include <pcl/cad_tracking/io/oni_io.h>
#include <pcl/cad_tracking/model/cad_model_io.h>
#include <pcl/cad_tracking/tracker/multi_object_tracker.h>

#include <pcl/console/print.h>

#include <boost/filesystem.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <map>
#include <optional>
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
  double inlier_ratio_sum = 0.0; // over the frames it was tracked on
  std::map<std::string, int> failures; // reason -> frames
};

std::string
csvText(std::string text)
{
  std::replace(text.begin(), text.end(), ',', ';');
  std::replace(text.begin(), text.end(), '\n', ' ');
  return text;
}

double
median(std::vector<double> values)
{
  if (values.empty())
    return std::nan("");
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  return n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

void
writeFramesCsvHeader(std::ofstream& csv, const MultiObjectTracker& tracker)
{
  csv << "frame,timestamp_s,track_ms";
  for (std::size_t k = 0; k < tracker.numObjects(); ++k) {
    const std::string& n = tracker.name(k);
    csv << ',' << n << "_state," << n << "_model_inlier_ratio," << n << "_held_directions," << n << "_tx_m," << n
        << "_ty_m," << n << "_tz_m," << n << "_qx," << n << "_qy," << n << "_qz," << n << "_qw," << n << "_failure";
  }
  csv << '\n';
}

void
writeFramesCsvLine(std::ofstream& csv, const SequenceFrame& frame, double track_ms,
                   const std::vector<TrackingReport>& reports, const MultiObjectTracker& tracker)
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
        << q.w() << ',' << csvText(report.tracked ? std::string() : report.failure_reason);
  }
  csv << '\n';
}

} // namespace

int
runTrackObjects(const TrackOptions& options, CommandLine& command_line)
{
  const OpenedSource opened = openSource(options, command_line);
  FrameSource& source = opened.source();
  const std::string out_dir =
      options.output.out_dir.empty() ? "out/track_" + source.name() + "_objects" : options.output.out_dir;
  if (!boost::filesystem::is_directory(out_dir))
    boost::filesystem::create_directories(out_dir);

  std::vector<MultiObjectTracker::Object> objects;
  for (const SceneObjectOptions& object : options.objects)
    objects.push_back({object.name, loadCadModel(object.parts)});
  const CameraIntrinsics intrinsics = source.intrinsics();
  const TrackerOptions& tracker_options = options.tracker.options;
  MultiObjectTracker tracker(objects, intrinsics, tracker_options);
  for (std::size_t k = 0; k < options.objects.size(); ++k)
    tracker.reset(k, options.objects[k].initial_camera_from_object);

  const std::string run_title = "pcl_cad_track on " + source.name();
  std::vector<std::ofstream> trajectories;
  for (std::size_t k = 0; k < tracker.numObjects(); ++k) {
    trajectories.emplace_back(out_dir + "/trajectory_" + tracker.name(k) + "_tum.txt");
    trajectories.back() << "# timestamp tx ty tz qx qy qz qw (" << tracker.name(k)
                        << "_from_camera, metres), object " << tracker.name(k) << ", " << run_title << '\n';
  }
  std::ofstream frames_csv(out_dir + "/frames.csv");
  writeFramesCsvHeader(frames_csv, tracker);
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
  std::vector<TrackingReport> reports(tracker.numObjects());
  std::vector<double> track_ms;
  SequenceFrame frame;
  int num_frames = 0;
  while ((!options.source.frames || num_frames < *options.source.frames) && source.next(frame)) {
    double frame_ms = std::nan("");
    if (frame.readable()) {
      const auto start = std::chrono::steady_clock::now();
      tracker.track(frame.depth, reports);
      frame_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
      track_ms.push_back(frame_ms);
    } else {
      // Every object keeps its pose over a frame that could not be read, and is lost on it.
      for (TrackingReport& report : reports) {
        report.tracked = false;
        report.state = TrackingState::lost;
        report.failure_reason = "frame not readable: " + frame.read_error;
      }
    }
    for (std::size_t k = 0; k < reports.size(); ++k) {
      const TrackingReport& report = reports[k];
      ObjectTally& tally = tallies[k];
      switch (report.state) {
      case TrackingState::tracking: ++tally.tracking; break;
      case TrackingState::uncertain: ++tally.uncertain; break;
      case TrackingState::lost: ++tally.lost; break;
      }
      if (report.state == TrackingState::lost) {
        tally.longest_lost_run = std::max(tally.longest_lost_run, ++tally.current_lost_run);
        if (tally.first_lost_frame < 0)
          tally.first_lost_frame = frame.index;
        ++tally.failures[report.failure_reason.empty() ? "lost" : report.failure_reason];
      } else {
        tally.current_lost_run = 0;
        tally.inlier_ratio_sum += report.model_inlier_ratio;
        // As for one object: the trajectory holds the poses estimated from their frame, not a lost frame's held one.
        writeTumPose(trajectories[k], frame.timestamp_s, tracker.pose(k));
        ++tally.trajectory_poses;
      }
    }
    writeFramesCsvLine(frames_csv, frame, frame_ms, reports, tracker);
    ++num_frames;
    if (progress)
      progress->update(num_frames);
  }
  if (progress)
    progress->finish();
  for (std::ofstream& file : trajectories)
    file.close();
  frames_csv.close();

  std::printf("\npcl_cad_track: %s, %zu objects tracked together (MultiObjectTracker), %d frames, %s renderer, "
              "iterations %d %d %d\n",
              source.name().c_str(), tracker.numObjects(), num_frames,
              toString(tracker_options.renderer_backend).c_str(), tracker_options.icp.iterations_per_level[0],
              tracker_options.icp.iterations_per_level.size() > 1 ? tracker_options.icp.iterations_per_level[1] : 0,
              tracker_options.icp.iterations_per_level.size() > 2 ? tracker_options.icp.iterations_per_level[2] : 0);
  if (const std::optional<LiveCameraCounts> counts = liveCameraCounts(source))
    std::printf("live camera: %d frames taken, %d dropped\n", counts->taken_frames, counts->dropped_frames);
  for (std::size_t k = 0; k < tracker.numObjects(); ++k) {
    const ObjectTally& tally = tallies[k];
    const int tracked = tally.tracking + tally.uncertain;
    std::printf("object %s (%zu triangles, %zu part(s)):\n", tracker.name(k).c_str(), objects[k].model.numTriangles(),
                options.objects[k].parts.size());
    std::printf("  states: tracking %d, uncertain %d, lost %d", tally.tracking, tally.uncertain, tally.lost);
    if (tally.lost > 0)
      std::printf(" (first lost on frame %d, longest lost run %d frames)", tally.first_lost_frame,
                  tally.longest_lost_run);
    std::printf("\n  trajectory_%s_tum.txt: %d poses\n", tracker.name(k).c_str(), tally.trajectory_poses);
    if (tracked > 0)
      std::printf("  mean coverage of its visible surface on tracked frames: %.3f\n",
                  tally.inlier_ratio_sum / tracked);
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
                tracker.name(k).c_str(), pose.translation().x(), pose.translation().y(), pose.translation().z(),
                axis_angle.x(), axis_angle.y(), axis_angle.z());
  }
  if (!track_ms.empty())
    std::printf("time per frame (all objects), median ms over %zu frames: %.2f\n", track_ms.size(), median(track_ms));
  if (source.hasGroundTruth())
    std::printf("ground truth: %s's is one camera pose for its own model; with -object it is not compared per "
                "object\n",
                source.name().c_str());
  std::string written;
  for (std::size_t k = 0; k < tracker.numObjects(); ++k)
    written += "trajectory_" + tracker.name(k) + "_tum.txt, ";
  std::printf("wrote %s/{%sframes.csv}\n", out_dir.c_str(), written.c_str());
  return 0;
}

} // namespace examples
} // namespace cad_tracking
} // namespace pcl
