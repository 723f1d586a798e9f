// pcl_cad_benchmark_loss: loss detection and recovery without ground truth. A sequence with ground truth is tracked
// from its first pose while losses are induced: blank frames, the object leaving the view (its pixels removed for a
// while, the background kept), a 20 cm jump (the tracker's pose displaced by 20 cm between two frames, as a camera
// that jumped), and an occluder covering 80 % of the object. Per frame, the tracker's state (TrackingReport::state) is
// compared with the ground truth's verdict: precision and recall of "lost" (and of "lost or uncertain") against two
// verdicts, the pose's error over 20 mm or 5 deg alone, and that or the object not observable (under a quarter of the
// model's pixels at the true pose have raw depth within 10 mm of the render: blank, gone, mostly occluded), where no
// tracker can stand behind any pose, right or not. With relocalization (GlobalPoseSearch on every lost frame and after
// runs of uncertain ones) it also counts the frames from each event's end to re-acquired tracking (within 5 mm / 2 deg
// and state tracking). No ground-truth resets.
#include "benchmark_support.h"
#include "command_line.h"

#include <pcl/cad_tracking/common/progress_bar.h>
#include <pcl/cad_tracking/evaluation/pose_errors.h>
#include <pcl/cad_tracking/evaluation/tracking_evaluation.h>
#include <pcl/cad_tracking/initialization/global_pose_search.h>
#include <pcl/cad_tracking/io/depth_sequence.h>
#include <pcl/cad_tracking/model/cad_model_io.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/tracker/cad_model_tracker.h>

#include <pcl/console/print.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

using namespace pcl::cad_tracking;

namespace {

enum class Event { none, blank, object_gone, jump, occluder };

const char*
eventName(Event event)
{
  switch (event) {
  case Event::blank:
    return "blank frames";
  case Event::object_gone:
    return "object out of view";
  case Event::jump:
    return "20 cm jump";
  case Event::occluder:
    return "occluder over 80 %";
  default:
    return "none";
  }
}

/** The events of a sequence of n frames: four windows spread over it, in this order. */
struct Schedule
{
  struct Window
  {
    Event event;
    int begin, end; // frames [begin, end)
  };
  std::vector<Window> windows;

  explicit Schedule(int n)
  {
    const int step = n / 5;
    windows = {{Event::blank, step, step + 3},
               {Event::object_gone, 2 * step, 2 * step + 10},
               {Event::jump, 3 * step, 3 * step + 1},
               {Event::occluder, 4 * step, 4 * step + 5}};
  }

  Event at(int frame) const
  {
    for (const Window& w : windows)
      if (frame >= w.begin && frame < w.end)
        return w.event;
    return Event::none;
  }
};

struct Counts
{
  int true_positive = 0, false_positive = 0, false_negative = 0, true_negative = 0;
  void add(bool predicted, bool actual)
  {
    true_positive += predicted && actual;
    false_positive += predicted && !actual;
    false_negative += !predicted && actual;
    true_negative += !predicted && !actual;
  }
  double precision() const
  {
    return true_positive + false_positive > 0 ? double(true_positive) / (true_positive + false_positive) : 1.0;
  }
  double recall() const
  {
    return true_positive + false_negative > 0 ? double(true_positive) / (true_positive + false_negative) : 1.0;
  }
};

} // namespace

int
main(int argc, char** argv)
{
  examples::CommandLine command_line(argc, argv, "pcl_cad_benchmark_loss");
  if (command_line.helpRequested()) {
    pcl::console::print_info("Loss detection and recovery on sequences with induced losses.\n"
                             "Usage: %s [-sequences castle-simu,out/simulated/NAME,...] [-no_relocalize]\n"
                             "  [-relocalize_uncertain N (default 2: search after N uncertain frames; 0 = off; not\n"
                             "  with -no_relocalize)]\n"
                             "Unknown options, stray arguments and values that are not numbers are refused (exit 2).\n",
                             argv[0]);
    return 0;
  }
  try {
    std::string list = "castle-simu,out/simulated/seq1.1_kinect_v1,out/simulated/bunny_realsense_d435";
    command_line.text("-sequences", list, "comma-separated sequences");
    const bool relocalize = !command_line.flag("-no_relocalize");
    int uncertain_after = 2;
    command_line.value("-relocalize_uncertain", uncertain_after,
                       examples::Quantity{"the number of consecutive uncertain frames", "2"}.atLeast(0));
    command_line.finish();
    if (!relocalize && command_line.given("-relocalize_uncertain"))
      command_line.fail("-relocalize_uncertain needs relocalization, which -no_relocalize turns off");
    const std::vector<std::string> specs = benchmark::splitCommaList(list);
    std::printf("pcl_cad_benchmark_loss: induced losses, no ground-truth resets, relocalization %s; lost (truth) = "
                "error over 20 mm or 5 deg; software renderer\n\n",
                relocalize ? "on (GlobalPoseSearch on every lost frame)" : "off");
    std::printf("| sequence | frames | truly lost | lost: precision / recall | lost or uncertain: precision / recall | "
                "not observable | lost: precision / recall, truth counting not observable as lost | lost or uncertain: "
                "the same | relocalized | frames to re-acquire after each event (blank, gone, jump, occluder) | final "
                "error mm |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|\n");
    for (const std::string& spec : specs) {
      const std::unique_ptr<DepthSequence> sequence = openDepthSequence(spec);
      if (!sequence->hasGroundTruth())
        throw std::invalid_argument(spec + " has no ground truth");
      const TriangleMesh model = loadCadModel(sequence->modelParts());
      const CameraIntrinsics k = sequence->intrinsics();
      TrackerOptions options;
      options.renderer_backend = DepthRendererBackend::SOFTWARE;
      CadModelTracker tracker(model, k, options);
      GlobalPoseSearch search(model, k, options);
      DepthRenderer truth_renderer(DepthRendererBackend::SOFTWARE);
      truth_renderer.setModel(model);
      truth_renderer.setIntrinsics(k);
      const int n = sequence->size();
      const Schedule schedule(n);
      tracker.reset(*sequence->initialCameraFromModel());
      Counts lost_counts, doubt_counts, lost_observable_counts, doubt_observable_counts;
      int truly_lost = 0, relocalized = 0, unobservable_frames = 0, uncertain_run = 0;
      std::vector<int> reacquire_frames(schedule.windows.size(), -1);
      TrackingReport report;
      double final_error_mm = 0.0;
      ProgressBar progress(spec, n);
      for (int i = 0; i < n; ++i) {
        SequenceFrame frame = sequence->frame(i);
        const Eigen::Isometry3d truth = *frame.ground_truth_camera_from_model;
        const Event event = schedule.at(i);
        const DepthFrame object = truth_renderer.render(truth); // the object's pixels, for the events and the truth
        if (event == Event::blank) {
          std::fill(frame.depth.depth_m.begin(), frame.depth.depth_m.end(), std::numeric_limits<float>::quiet_NaN());
        } else if (event == Event::object_gone || event == Event::occluder) {
          std::size_t on_object = 0;
          for (std::size_t p = 0; p < object.depth_m.size(); ++p) {
            if (!std::isfinite(object.depth_m[p]))
              continue;
            ++on_object;
            if (event == Event::object_gone)
              frame.depth.depth_m[p] = std::numeric_limits<float>::quiet_NaN();
            else if (on_object % 5 != 0) // 80 % of the object's pixels, spread over it, behind a plate 0.25 m away
              frame.depth.depth_m[p] = 0.25f;
          }
        } else if (event == Event::jump) {
          // The camera jumped 20 cm sideways between the last frame and this one: the tracker's belief is 20 cm off.
          Eigen::Isometry3d jump = Eigen::Isometry3d::Identity();
          jump.translation() = Eigen::Vector3d(0.2, 0.0, 0.0);
          tracker.reset(jump * tracker.pose());
        }
        tracker.track(frame.depth, report);
        if (relocalize && report.state == TrackingState::lost) {
          const GlobalPoseSearchResult found = search.search(frame.depth);
          if (found.found) {
            ++relocalized;
            tracker.reset(found.camera_from_model);
            tracker.track(frame.depth, report);
          }
        }
        // As evaluateTracking's relocalize_after_uncertain_frames (pcl_cad_track's default 2): after a run of
        // uncertain frames, a pose found 20 mm / 5 deg away replaces the tracker's if the frame tracks confidently.
        uncertain_run = report.tracked && report.state == TrackingState::uncertain ? uncertain_run + 1 : 0;
        if (relocalize && uncertain_after > 0 && uncertain_run >= uncertain_after) {
          uncertain_run = 0;
          const GlobalPoseSearchResult found = search.search(frame.depth);
          if (found.found && adoptRelocalizedPose(tracker, frame.depth, found.camera_from_model, report))
            ++relocalized;
        }
        const PoseError error = computePoseError(truth, tracker.pose());
        final_error_mm = error.translation_m * 1e3;
        const bool actually_lost = error.translation_m > 0.02 || error.rotation_deg > 5.0;
        truly_lost += actually_lost ? 1 : 0;
        lost_counts.add(report.state == TrackingState::lost, actually_lost);
        doubt_counts.add(report.state != TrackingState::tracking, actually_lost);
        // Observable: the object's pixels at the true pose that the frame (as modified by the event) shows.
        std::size_t on_object = 0, seen = 0;
        for (std::size_t p = 0; p < object.depth_m.size(); ++p) {
          if (!std::isfinite(object.depth_m[p]))
            continue;
          ++on_object;
          const float raw_m = frame.depth.depth_m[p];
          seen += std::isfinite(raw_m) && std::abs(raw_m - object.depth_m[p]) <= 0.01f;
        }
        const bool unobservable = on_object == 0 || seen < on_object / 4;
        unobservable_frames += unobservable ? 1 : 0;
        lost_observable_counts.add(report.state == TrackingState::lost, actually_lost || unobservable);
        doubt_observable_counts.add(report.state != TrackingState::tracking, actually_lost || unobservable);
        // Re-acquired: after an event's end, the first frame within 5 mm / 2 deg in state tracking.
        for (std::size_t w = 0; w < schedule.windows.size(); ++w) {
          const Schedule::Window& window = schedule.windows[w];
          if (reacquire_frames[w] < 0 && i >= window.end && error.translation_m < 0.005 && error.rotation_deg < 2.0 &&
              report.state == TrackingState::tracking)
            reacquire_frames[w] = i - window.end;
        }
        progress.update(i + 1);
      }
      progress.finish();
      std::string reacquire;
      for (const int frames : reacquire_frames)
        reacquire += (reacquire.empty() ? "" : ", ") + (frames < 0 ? std::string("never") : std::to_string(frames));
      std::printf("| %s | %d | %d | %.2f / %.2f | %.2f / %.2f | %d | %.2f / %.2f | %.2f / %.2f | %d | %s | %.1f |\n",
                  spec.c_str(), n, truly_lost, lost_counts.precision(), lost_counts.recall(), doubt_counts.precision(),
                  doubt_counts.recall(), unobservable_frames, lost_observable_counts.precision(),
                  lost_observable_counts.recall(), doubt_observable_counts.precision(),
                  doubt_observable_counts.recall(),
                  relocalized, reacquire.c_str(), final_error_mm);
      std::fflush(stdout);
    }
    std::printf("\nevents per sequence of n frames (k = n / 5): %s frames [k, k+3), %s [2k, 2k+10), %s at 3k, %s "
                "[4k, 4k+5)\n",
                eventName(Event::blank), eventName(Event::object_gone), eventName(Event::jump),
                eventName(Event::occluder));
    return 0;
  } catch (const examples::UsageError& error) {
    return command_line.reportUsageError(error);
  } catch (const std::exception& error) {
    pcl::console::print_error("%s\n", error.what());
    return 2;
  }
}
