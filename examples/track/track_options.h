#pragma once

// pcl_cad_track's command line: every option, grouped by the stage of the run it configures, read and checked
// before anything is opened (so that a typo costs no time). Checks that need the source (its length, its ground
// truth, its distortion) are made when it is open (track_run.cpp).

#include "../command_line.h"
#include "../intrinsics_arguments.h"

#include <pcl/cad_tracking/model/cad_model_io.h>
#include <pcl/cad_tracking/tracker/depth_tracker.h>
#include <pcl/cad_tracking/visualization/plots.h>

#include <Eigen/Geometry>

#include <optional>
#include <string>
#include <vector>

namespace pcl {
namespace cad_tracking {
namespace examples {

/** \brief Where the frames come from: -sequence, -device, -intrinsics / -fx..., -frames. */
struct SourceOptions
{
  std::string spec = "castle-simu"; ///< openFrameSource()'s spec; -device URI becomes openni2:URI
  IntrinsicsArguments intrinsics;
  std::optional<int> frames; ///< -frames N: process at most N frames
};

/** \brief The tracker: -method and everything that fills TrackerOptions (passed along whole). */
struct TrackerChoice
{
  std::string method = "model"; ///< "model" (CadModelTracker) or "frame_to_frame" (FrameToFrameTracker)
  TrackerOptions options;
};

/** \brief Where the first pose comes from and when the pose is searched for again (GlobalPoseSearch). */
struct InitializationOptions
{
  std::optional<Eigen::Isometry3d> initial_pose; ///< -initial_pose
  bool auto_init = false;                        ///< search the first pose (no -initial_pose, no -no_auto_init)
  bool relocalize = false;                       ///< search on the frames the tracker is lost on
  int relocalize_after_uncertain_frames = 2;     ///< -relocalize_uncertain N (with relocalize)
};

/** \brief The evaluation against ground truth: -no_reset, -corrected_gt. */
struct EvaluationChoices
{
  bool resets = true;
  bool corrected_ground_truth = false;
};

/** \brief What is written and shown: -out, -paper_histograms, -overlay, -view... */
struct OutputOptions
{
  std::string out_dir; ///< empty: out/track_<source>[_<method>], decided when the source is open
  HistogramBinning histogram_binning = HistogramBinning::from_data;
  std::string overlay_dir; ///< -overlay DIR; empty: none
  bool view = false;
  bool view_paused = false;
  std::string view_screenshot_dir;
};

/** \brief One object of a scene of several (-object NAME=PART, repeated for its parts; -initial_pose NAME=NUMBERS). */
struct SceneObjectOptions
{
  std::string name;                ///< its outputs' file names: trajectory_NAME_tum.txt
  std::vector<CadModelPart> parts; ///< in command-line order, combined as -model combines them
  Eigen::Isometry3d initial_camera_from_object = Eigen::Isometry3d::Identity();
  bool initial_pose_given = true; ///< false: searched for (GlobalPoseSearch) until found
};

/** \brief -support_plane auto|A,B,C,D|off: the static plane the objects stand on (MultiObjectTracker). */
struct SupportPlaneChoice
{
  enum class Mode
  {
    off,
    automatic, ///< found by sample consensus on the first frame's pixels no object covers
    given,     ///< plane_camera, in the camera frame of the first frame
  };
  Mode mode = Mode::off;
  Eigen::Vector4d plane_camera = Eigen::Vector4d::Zero();
};

/** \brief The whole command line of pcl_cad_track. */
struct TrackOptions
{
  SourceOptions source;
  std::vector<CadModelPart> model_parts; ///< -model, in order; empty: the source's own model
  /** -object, in the order the names first appear; empty: one object, the -model parts or the source's model. */
  std::vector<SceneObjectOptions> objects;
  SupportPlaneChoice support_plane;
  TrackerChoice tracker;
  InitializationOptions initialization;
  EvaluationChoices evaluation;
  OutputOptions output;
};

/** \brief pcl_cad_track -h. */
void printTrackHelp(const char* program);

/** \brief Reads and checks every option, then CommandLine::finish(). The tracker's options start from
 * `tracker_defaults` (a benchmark's variant of the tracker); each option given overrides what it names.
 * \throws UsageError for what the command line gets wrong */
TrackOptions parseTrackOptions(CommandLine& command_line, const TrackerOptions& tracker_defaults = TrackerOptions());

} // namespace examples
} // namespace cad_tracking
} // namespace pcl
