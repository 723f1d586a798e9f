#pragma once

// pcl_cad_track's report writers: what is written frame by frame while the run goes (trajectory_tum.txt, frames.csv,
// the summary's scratch rows) and what is written at the end (ground_truth_tum.txt, the summary on stdout, the plots).

#include "../intrinsics_arguments.h"

#include <pcl/cad_tracking/evaluation/object_pose_metrics.h>
#include <pcl/cad_tracking/evaluation/tracking_evaluation.h>
#include <pcl/cad_tracking/io/depth_sequence.h>
#include <pcl/cad_tracking/io/oni_io.h>
#include <pcl/cad_tracking/tracker/depth_tracker.h>
#include <pcl/cad_tracking/visualization/plots.h>

#include <Eigen/Geometry>

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace pcl {
namespace cad_tracking {
namespace examples {

/** \brief What the summary and the plots need of one frame, in binary (exact values, unlike frames.csv's rounded
 * text). */
struct SummaryRow
{
  std::int32_t frame = 0;
  std::uint8_t tracked = 0, reset = 0, has_error = 0;
  double translation_mm = 0.0, camera_position_mm = 0.0, rotation_deg = 0.0, quaternion_deg = 0.0;
  double metric_b_median_mm = 0.0; // NaN for a frame without metric B (no depth, no estimate)
  double render_ms = 0.0, raw_ms = 0.0, rendered_ms = 0.0, update_ms = 0.0, total_ms = 0.0;
  std::int32_t held_directions = 0;
  double constrained_error_mm = 0.0, held_error_mm = 0.0;  // NaN where not measured
  double add_mm = 0.0, adds_mm = 0.0, four_point_px = 0.0; // NaN where not measured
  /** For APE / RPE: the frame's timestamp and both poses (camera_from_model, 3 x 4 row-major) where has_error. */
  double timestamp_s = 0.0;
  std::array<double, 12> estimate{}, ground_truth{};
};

/** \brief The run's SummaryRows, streamed to an anonymous scratch file (std::tmpfile, gone when the program ends) as
 * the frames are evaluated and read back one column at a time for the summary and the plots: the run's memory then
 * does not grow with its length (measured flat over 10,000 frames, docs/RELIABILITY.md), while the statistics stay
 * exact (medians included, which a fixed-size running summary could only approximate). */
class SummaryRows
{
public:
  /** \throws std::runtime_error when no scratch file can be created */
  SummaryRows();

  /** \throws std::runtime_error when the scratch file cannot be written (disk full) */
  void append(const FrameEvaluation& record);

  std::size_t size() const
  {
    return count_;
  }

  /** \brief The values `select` gives (std::nullopt: the row has none), in frame order. */
  template <typename Select> std::vector<double> column(Select select) const
  {
    std::vector<double> values;
    forEach([&](const SummaryRow& row) {
      if (const std::optional<double> value = select(row))
        values.push_back(*value);
    });
    return values;
  }

  template <typename Visit> void forEach(Visit visit) const
  {
    std::fflush(file_.get());
    std::rewind(file_.get());
    std::vector<SummaryRow> block(1024);
    std::size_t read = 0;
    while ((read = std::fread(block.data(), sizeof(SummaryRow), block.size(), file_.get())) > 0)
      for (std::size_t k = 0; k < read; ++k)
        visit(block[k]);
    std::fseek(file_.get(), 0, SEEK_END);
  }

private:
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file_;
  std::size_t count_ = 0;
};

/** \brief Every frame's results, written out as soon as the frame is evaluated (TrackingEvaluatorOptions::on_frame):
 * trajectory_tum.txt (the frames in state tracking or uncertain: the lost ones are left out, see record()) and
 * frames.csv (every frame; also kept, up to the last frame, if the run is interrupted), the summary's rows;
 * and, for -corrected_gt only, the tracked pose pairs its alignment needs all at once (256 bytes per frame). */
class FrameRecorder
{
public:
  /** \param[in] run_title "pcl_cad_track [-method M ]on SOURCE", the trajectory's header
   * \throws std::runtime_error when out_dir cannot be written to */
  FrameRecorder(const std::string& out_dir, const std::string& run_title, bool keep_pose_pairs);

  void record(const FrameEvaluation& record);

  /** \brief Closes trajectory_tum.txt and frames.csv. */
  void close();

  const SummaryRows& rows() const
  {
    return rows_;
  }
  /** \brief The poses written to trajectory_tum.txt: the frames in state tracking or uncertain. */
  int trajectoryPoses() const
  {
    return trajectory_poses_;
  }
  /** \brief The lost frames left out of trajectory_tum.txt (frames.csv has the pose held on them). */
  int lostFramesLeftOut() const
  {
    return lost_frames_left_out_;
  }
  /** \brief The frames before an automatic initialization found the first pose (no pose to write). */
  int framesWithoutEstimate() const
  {
    return frames_without_estimate_;
  }
  const std::vector<Eigen::Isometry3d>& trackedEstimates() const
  {
    return tracked_estimates_;
  }
  const std::vector<Eigen::Isometry3d>& trackedGroundTruths() const
  {
    return tracked_ground_truths_;
  }

private:
  std::ofstream trajectory_, frames_csv_;
  SummaryRows rows_;
  bool keep_pose_pairs_ = false;
  int trajectory_poses_ = 0, lost_frames_left_out_ = 0, frames_without_estimate_ = 0;
  std::vector<Eigen::Isometry3d> tracked_estimates_, tracked_ground_truths_;
};

/** \brief The median of `values` (the mean of the two middle ones for an even count); NaN for none. */
double median(std::vector<double> values);

/** \brief The summary's line for a live camera: the frames tracked of those it delivered meanwhile, their device
 * indices, the frames dropped, and `end` (why the run ended). */
void printLiveCameraLine(const LiveCameraCounts& counts, const std::string& end);

/** \brief `text` as one frames.csv field: commas become ';' and line breaks spaces (failure reasons hold both). */
std::string csvTextField(std::string text);

/** \brief One TUM trajectory line: the timestamp, then the camera's position and orientation in the model's frame
 * (model_from_camera: tx ty tz qx qy qz qw). */
void writeTumPose(std::ofstream& file, double timestamp_s, const Eigen::Isometry3d& camera_from_model);

/** \brief Writes ground_truth_tum.txt: the ground truth of the sequence's first `num_frames` frames in the
 * trajectory's convention, so that evo_ape compares the two files directly. */
void writeGroundTruthTum(const std::string& path, const DepthSequence& sequence, int num_frames);

/** \brief What the summary says the run was, beside the evaluation itself. */
struct RunDescription
{
  std::string source_name;
  std::string method;
  std::size_t model_triangles = 0;
  TrackerOptions tracker_options;
  IntrinsicsArguments intrinsics_arguments;
  CameraIntrinsics intrinsics;
  std::optional<LiveCameraCounts> live_counts; ///< a live camera's, at the end of the run
  int frames_asked = 0;                        ///< -frames, for a live run that stopped there
  bool relocalize = false, auto_init = false, corrected_ground_truth = false;
  const ModelPoints* model_points = nullptr; ///< with ground truth
  const FourPointReprojection* four_points = nullptr;
};

/** \brief The summary in the papers' terms, on stdout. */
void printSummary(const RunDescription& run, const TrackingEvaluation& evaluation, const FrameRecorder& frames);

/** \brief errors.png, add_accuracy.png, metric_a.png, metric_b.png and times.png where they have data; adds the names
 * of those it wrote to `written`. */
void writePlots(const std::string& out_dir, const RunDescription& run, const TrackingEvaluation& evaluation,
                const SummaryRows& rows, HistogramBinning binning, std::vector<std::string>& written);

} // namespace examples
} // namespace cad_tracking
} // namespace pcl
