#include "track_report.h"

#include <pcl/cad_tracking/common/parallel.h>
#include <pcl/cad_tracking/evaluation/pose_errors.h>
#include <pcl/cad_tracking/evaluation/reprojection_metrics.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>

#include <pcl/console/print.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <iomanip>
#include <sstream>
#include <stdexcept>

namespace pcl {
namespace cad_tracking {
namespace examples {

namespace {

std::string
fixed(double value, int decimals)
{
  std::ostringstream text;
  text << std::fixed << std::setprecision(decimals) << value;
  return text.str();
}

/** summarize() of the finite values only, so that an error that overflowed (an estimate far beyond any scene) leaves
 * the summary printable instead of ending the run in it; adds the number of values left out to `left_out`. */
ErrorStatistics
summarizeFinite(const std::vector<double>& values, std::size_t& left_out)
{
  std::vector<double> finite;
  finite.reserve(values.size());
  for (const double value : values)
    if (std::isfinite(value))
      finite.push_back(value);
  left_out += values.size() - finite.size();
  return summarize(finite);
}

/** A cell of the summary's error table, 10 wide: fixed decimals below 1e6, %g for larger values (1e303 mm in
 * fixed notation would be 300 digits). */
std::string
tableCell(double value, int decimals)
{
  char text[64];
  if (std::isfinite(value) && std::abs(value) >= 1e6)
    std::snprintf(text, sizeof(text), "%10.4g", value);
  else
    std::snprintf(text, sizeof(text), "%10.*f", decimals, value);
  return text;
}

/** A table row: the label and mean, std, median and max of `statistics`. */
void
printStatisticsRow(const char* label, const ErrorStatistics& statistics, int decimals)
{
  std::printf("%-44s %s %s %s %s\n", label, tableCell(statistics.mean_abs, decimals).c_str(),
              tableCell(statistics.std_dev_abs, decimals).c_str(), tableCell(statistics.median_abs, decimals).c_str(),
              tableCell(statistics.max_abs, decimals).c_str());
}

/** The values with the non-finite ones as NaN, the plots' gaps. */
std::vector<double>
finiteOrGap(std::vector<double> values)
{
  for (double& value : values)
    if (!std::isfinite(value))
      value = std::nan("");
  return values;
}

/** frames.csv's first line. */
void
writeFramesCsvHeader(std::ostream& csv)
{
  csv << "frame,timestamp_s,tracked,reset,translation_error_mm,camera_position_error_mm,rotation_error_deg,"
         "quaternion_angle_deg,metric_b_median_abs_mm,metric_b_coarse_ratio,metric_a_coarse_ratio,inliers_level0,"
         "inlier_ratio_level0,rms_residual_mm,render_ms,raw_preprocessing_ms,rendered_preprocessing_ms,"
         "pose_update_ms,total_ms,held_directions,constrained_error_mm,held_error_mm,iterations_per_level,state,"
         "model_inlier_ratio,relocalized,add_mm,adds_mm,four_point_px,rpe_translation_mm,rpe_rotation_deg,failure\n";
}

/** frames.csv: one line per frame with its errors, metrics, ICP figures and stage times, written as the frame is
 * evaluated. */
void
writeFramesCsvLine(std::ostream& csv, const FrameEvaluation& record)
{
  const std::optional<PoseError>& error = record.error;
  const ProjectiveIcpLevelReport& finest = record.finest_level;
  const StageTimes& t = record.times;
  const std::string failure_field = csvTextField(record.failure);
  std::string iterations_field; // coarsest first, space-separated: "10 5 4"
  for (const int iterations : record.iterations_per_level)
    iterations_field += (iterations_field.empty() ? "" : " ") + std::to_string(iterations);
  csv << record.frame << ',' << fixed(record.timestamp_s, 6) << ',' << (record.tracked() ? 1 : 0) << ','
      << (record.reset ? 1 : 0) << ',' << (error ? fixed(error->translation_m * 1e3, 4) : "") << ','
      << (error ? fixed(error->camera_position_m * 1e3, 4) : "") << ',' << (error ? fixed(error->rotation_deg, 5) : "")
      << ',' << (error ? fixed(error->quaternion_angle_deg, 5) : "") << ','
      << fixed(record.metric_b_median_abs_m * 1e3, 4) << ',' << fixed(record.metric_b_coarse_outlier_ratio, 5) << ','
      << fixed(record.metric_a_coarse_outlier_ratio, 5) << ',' << finest.inliers << ',' << fixed(finest.inlier_ratio, 4)
      << ',' << fixed(finest.rms_residual_m * 1e3, 4) << ',' << fixed(t.render_ms, 3) << ','
      << fixed(t.raw_preprocessing_ms, 3) << ',' << fixed(t.rendered_preprocessing_ms, 3) << ','
      << fixed(t.pose_update_ms, 3) << ',' << fixed(t.total_ms, 3) << ',' << record.held_directions << ','
      << (std::isfinite(record.constrained_error_mm) ? fixed(record.constrained_error_mm, 4) : "") << ','
      << (std::isfinite(record.held_error_mm) ? fixed(record.held_error_mm, 4) : "") << ',' << iterations_field << ','
      << trackingStateName(record.state) << ',' << fixed(record.model_inlier_ratio, 4) << ','
      << (record.relocalized ? 1 : 0) << ',' << (std::isfinite(record.add_m) ? fixed(record.add_m * 1e3, 4) : "") << ','
      << (std::isfinite(record.adds_m) ? fixed(record.adds_m * 1e3, 4) : "") << ','
      << (std::isnan(record.four_point_error_px) ? "" : fixed(record.four_point_error_px, 3)) << ','
      << (std::isfinite(record.rpe_translation_m) ? fixed(record.rpe_translation_m * 1e3, 4) : "") << ','
      << (std::isfinite(record.rpe_rotation_deg) ? fixed(record.rpe_rotation_deg, 5) : "") << ',' << failure_field
      << '\n';
}

/** The 3 x 4 part of a pose, row-major, and back. */
std::array<double, 12>
poseRows(const Eigen::Isometry3d& pose)
{
  std::array<double, 12> rows{};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c)
      rows[static_cast<std::size_t>(4 * r + c)] = pose.matrix()(r, c);
  return rows;
}

Eigen::Isometry3d
poseOfRows(const std::array<double, 12>& rows)
{
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c)
      pose.matrix()(r, c) = rows[static_cast<std::size_t>(4 * r + c)];
  return pose;
}

/** The summary's lines in the terms object-pose trackers (ADD, ADD-S, their AUC, 0.1 d) and trajectory tools (APE,
 * RPE) report, for the frames with ground truth. */
void
printObjectPoseAndTrajectoryErrors(const TrackingEvaluation& evaluation, const ModelPoints& model_points,
                                   const FourPointReprojection& four_points, const SummaryRows& rows,
                                   int evaluated_frames)
{
  const double diameter_mm = model_points.diameterM() * 1e3;
  const auto finite_column = [&rows](double SummaryRow::*member) {
    return rows.column([member](const SummaryRow& row) {
      return row.tracked && std::isfinite(row.*member) ? std::optional<double>(row.*member) : std::nullopt;
    });
  };
  const std::vector<double> add_mm = finite_column(&SummaryRow::add_mm), adds_mm = finite_column(&SummaryRow::adds_mm);
  std::printf("object pose (%zu frames with ground truth, %zu model points by area, diameter d %.1f mm; a frame not "
              "tracked counts as failed): tracked-frame ratio %.1f %%\n",
              static_cast<std::size_t>(evaluation.add_curve.count()), model_points.pointsModel().size(), diameter_mm,
              evaluated_frames > 0 ? 100.0 * (evaluated_frames - evaluation.num_failed_frames) / evaluated_frames
                                   : 0.0);
  const auto curve_line = [&](const char* name, const std::vector<double>& values,
                              const AccuracyThresholdCurve& curve) {
    std::printf("  %-5s mean %s mm over the tracked frames, AUC (0-10 cm) %.4f, below 0.1 d (%.1f mm) %.1f %%\n", name,
                values.empty() ? "-" : fixed(summarize(values).mean_abs, 4).c_str(), curve.auc(), 0.1 * diameter_mm,
                100.0 * curve.ratioBelowExactThreshold());
  };
  curve_line("ADD", add_mm, evaluation.add_curve);
  curve_line("ADD-S", adds_mm, evaluation.adds_curve);
  const std::vector<double> four_point_px = rows.column([](const SummaryRow& row) {
    return row.has_error && !std::isnan(row.four_point_px) ? std::optional<double>(row.four_point_px) : std::nullopt;
  });
  if (!four_point_px.empty() && evaluation.num_four_point_frames > 0)
    std::printf("  four-point reprojection (RMS of 4 points on the model's diagonals, our 3D form of the Metaio "
                "criterion): median %.3f px, below %.0f px on %.1f %% of the frames\n",
                median(four_point_px), four_points.trackedThresholdPx(),
                100.0 * evaluation.num_four_point_tracked / evaluation.num_four_point_frames);
  // APE and RPE over the frames with ground truth and an estimate, in frame order (TUM / evo conventions).
  std::vector<Eigen::Isometry3d> ground_truth, estimate;
  std::vector<double> timestamps_s;
  rows.forEach([&](const SummaryRow& row) {
    if (row.has_error) {
      ground_truth.push_back(poseOfRows(row.ground_truth));
      estimate.push_back(poseOfRows(row.estimate));
      timestamps_s.push_back(row.timestamp_s);
    }
  });
  if (ground_truth.size() < 2)
    return;
  const TrajectoryErrorStatistics ape = absolutePoseError(ground_truth, estimate);
  const TrajectoryErrorStatistics rpe = relativePoseError(ground_truth, estimate, 1);
  std::string per_second = "not computed";
  try {
    const TrajectoryErrorStatistics rpe_s = relativePoseErrorPerSecond(ground_truth, estimate, timestamps_s, 1.0);
    per_second = fixed(rpe_s.translation_rmse_m * 1e3, 4) + " mm / " + fixed(rpe_s.rotation_rmse_deg, 5) + " deg (" +
                 std::to_string(rpe_s.count) + " pairs)";
  } catch (const std::invalid_argument& error) {
    per_second = std::string("not computed: ") + error.what(); // e.g. timestamps that do not increase, or < 1 s
  }
  std::printf("trajectory (model frame, no alignment): APE RMSE %.4f mm / %.5f deg, RPE per frame RMSE %.4f mm / %.5f "
              "deg, RPE per second RMSE %s\n",
              ape.translation_rmse_m * 1e3, ape.rotation_rmse_deg, rpe.translation_rmse_m * 1e3, rpe.rotation_rmse_deg,
              per_second.c_str());
}

} // namespace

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
printLiveCameraLine(const LiveCameraCounts& counts, const std::string& end)
{
  // Real time: the frames the camera delivered while the tracker was busy are gone, and said so.
  const long long delivered = counts.taken_frames > 0 ? counts.last_device_index - counts.first_device_index + 1 : 0;
  std::printf("live camera: tracked %d of the %lld frames it delivered meanwhile (device frames %lld-%lld), "
              "dropped %d (%.1f %%): %s\n",
              counts.taken_frames, delivered, counts.first_device_index, counts.last_device_index,
              counts.dropped_frames, delivered > 0 ? 100.0 * counts.dropped_frames / delivered : 0.0, end.c_str());
}

std::string
csvTextField(std::string text)
{
  std::replace(text.begin(), text.end(), ',', ';');
  std::replace(text.begin(), text.end(), '\n', ' ');
  return text;
}

void
writeTumPose(std::ofstream& file, double timestamp_s, const Eigen::Isometry3d& camera_from_model)
{
  const Eigen::Isometry3d model_from_camera = camera_from_model.inverse();
  const Eigen::Quaterniond q(model_from_camera.linear());
  const Eigen::Vector3d t = model_from_camera.translation();
  file << std::fixed << std::setprecision(6) << timestamp_s << std::setprecision(9) << ' ' << t.x() << ' ' << t.y()
       << ' ' << t.z() << ' ' << q.x() << ' ' << q.y() << ' ' << q.z() << ' ' << q.w() << '\n';
}


SummaryRows::SummaryRows()
    : file_(std::tmpfile(), &std::fclose)
{
  if (!file_)
    throw std::runtime_error(std::string("pcl_cad_track: cannot create a scratch file for the summary (tmpfile: ") +
                             std::strerror(errno) + ")");
}

void
SummaryRows::append(const FrameEvaluation& record)
{
  SummaryRow row;
  row.frame = record.frame;
  row.tracked = record.tracked() ? 1 : 0;
  row.reset = record.reset ? 1 : 0;
  row.has_error = record.error ? 1 : 0;
  if (record.error) {
    row.translation_mm = record.error->translation_m * 1e3;
    row.camera_position_mm = record.error->camera_position_m * 1e3;
    row.rotation_deg = record.error->rotation_deg;
    row.quaternion_deg = record.error->quaternion_angle_deg;
  }
  row.metric_b_median_mm = record.metric_b_median_abs_m * 1e3;
  row.render_ms = record.times.render_ms;
  row.raw_ms = record.times.raw_preprocessing_ms;
  row.rendered_ms = record.times.rendered_preprocessing_ms;
  row.update_ms = record.times.pose_update_ms;
  row.total_ms = record.times.total_ms;
  row.held_directions = record.held_directions;
  row.constrained_error_mm = record.constrained_error_mm;
  row.held_error_mm = record.held_error_mm;
  row.add_mm = record.add_m * 1e3;
  row.adds_mm = record.adds_m * 1e3;
  row.four_point_px = record.four_point_error_px;
  row.timestamp_s = record.timestamp_s;
  if (record.error && record.ground_truth_camera_from_model) {
    row.estimate = poseRows(record.estimated_camera_from_model);
    row.ground_truth = poseRows(*record.ground_truth_camera_from_model);
  }
  if (std::fwrite(&row, sizeof(row), 1, file_.get()) != 1)
    throw std::runtime_error("pcl_cad_track: writing the summary's scratch file failed (disk full?)");
  ++count_;
}

FrameRecorder::FrameRecorder(const std::string& out_dir, const std::string& run_title, bool keep_pose_pairs)
    : trajectory_(out_dir + "/trajectory_tum.txt")
    , frames_csv_(out_dir + "/frames.csv")
    , keep_pose_pairs_(keep_pose_pairs)
{
  trajectory_ << "# timestamp tx ty tz qx qy qz qw (model_from_camera, metres), " << run_title << '\n';
  writeFramesCsvHeader(frames_csv_);
  if (!trajectory_ || !frames_csv_)
    throw std::runtime_error("cannot write to " + out_dir);
}

void
FrameRecorder::record(const FrameEvaluation& record)
{
  // The trajectory holds the poses the tracker estimated from their frame: `tracking` and `uncertain` ones (an
  // uncertain pose was updated from the frame, with less coverage or a held direction: TrackingState; leaving it out
  // would also leave out the hard frames from what evo scores). A lost frame was not used: the pose held on it is the
  // previous frame's, which would pass for an estimate of this one, so it is left out as TUM and evo expect of a
  // trajectory with gaps (frames.csv still has it, with the state). Frames before an automatic initialization found
  // a pose have none.
  if (!record.has_estimate)
    ++frames_without_estimate_;
  else if (!record.tracked() || record.state == TrackingState::lost)
    ++lost_frames_left_out_;
  else {
    writeTumPose(trajectory_, record.timestamp_s, record.estimated_camera_from_model);
    ++trajectory_poses_;
  }
  writeFramesCsvLine(frames_csv_, record);
  rows_.append(record);
  if (keep_pose_pairs_ && record.tracked() && record.error && record.ground_truth_camera_from_model) {
    tracked_estimates_.push_back(record.estimated_camera_from_model);
    tracked_ground_truths_.push_back(*record.ground_truth_camera_from_model);
  }
}

void
FrameRecorder::close()
{
  trajectory_.close();
  frames_csv_.close();
}

void
writeGroundTruthTum(const std::string& path, const DepthSequence& sequence, int num_frames)
{
  std::ofstream ground_truth(path);
  ground_truth << "# timestamp tx ty tz qx qy qz qw (model_from_camera, metres), ground truth of " << sequence.name()
               << '\n';
  for (int i = 0; i < num_frames; ++i) {
    const SequenceFrame header = sequence.frameHeader(i);
    if (header.ground_truth_camera_from_model)
      writeTumPose(ground_truth, header.timestamp_s, *header.ground_truth_camera_from_model);
  }
}

void
printSummary(const RunDescription& run, const TrackingEvaluation& evaluation, const FrameRecorder& frames)
{
  const SummaryRows& rows = frames.rows();
  const std::vector<Eigen::Isometry3d>& tracked_estimates = frames.trackedEstimates();
  const std::vector<Eigen::Isometry3d>& tracked_ground_truths = frames.trackedGroundTruths();
  // What was evaluated: all the frames asked for, or fewer when a live camera stopped first.
  const int evaluated_frames = evaluation.num_evaluated_frames;
  // The summary's series, read back from the scratch file as the evaluation would have kept them: the errors of the
  // frames with ground truth, metric B of the frames with depth, the stage times of the tracked frames.
  using Row = SummaryRow;
  const auto error_column = [&rows](double Row::*member) {
    return rows.column(
        [member](const Row& row) { return row.has_error ? std::optional<double>(row.*member) : std::nullopt; });
  };
  const std::vector<double> translation_mm = error_column(&Row::translation_mm);
  const DifferenceHistogram& all_a = evaluation.metric_a;
  const DifferenceHistogram& all_b = evaluation.metric_b;
  double b_median_max_mm = -1.0; // -1: no frame had metric B
  rows.forEach([&](const Row& row) {
    if (!std::isnan(row.metric_b_median_mm))
      b_median_max_mm = std::max(b_median_max_mm, row.metric_b_median_mm);
  });
  const auto time_column = [&rows](double Row::*member) {
    return rows.column(
        [member](const Row& row) { return row.tracked ? std::optional<double>(row.*member) : std::nullopt; });
  };
  const std::vector<double> render_ms = time_column(&Row::render_ms), raw_ms = time_column(&Row::raw_ms),
                            rendered_ms = time_column(&Row::rendered_ms), update_ms = time_column(&Row::update_ms),
                            total_ms = time_column(&Row::total_ms);

  // Summary in the papers' terms.
  std::printf("\npcl_cad_track: %s, method %s, %d frames, %zu triangles, iterations", run.source_name.c_str(),
              evaluation.method.c_str(), evaluated_frames, run.model_triangles);
  for (const int n : run.tracker_options.icp.iterations_per_level)
    std::printf(" %d", n);
  std::printf(", rejection %.0f mm / %.0f deg, %s%s%s, %s renderer, %d thread(s)\n",
              run.tracker_options.icp.max_distance_m * 1e3, run.tracker_options.icp.max_angle_deg,
              run.tracker_options.icp.tukey_weighting ? "Tukey-weighted" : "least squares",
              run.tracker_options.raw_filter.bilateral ? ", bilateral" : "",
              run.tracker_options.raw_filter.undistort ? ", undistort" : "",
              toString(run.tracker_options.renderer_backend).c_str(),
              run.tracker_options.num_threads > 0 ? run.tracker_options.num_threads : parallelThreads());
  if (run.intrinsics_arguments.given())
    std::printf("intrinsics from %s: fx %.6g, fy %.6g, cx %.6g, cy %.6g, %d x %d\n",
                run.intrinsics_arguments.source().c_str(), run.intrinsics.fx, run.intrinsics.fy, run.intrinsics.cx,
                run.intrinsics.cy, run.intrinsics.width, run.intrinsics.height);
  std::printf("frames tracked: %d of %d, failures: %d, resets (20 cm / 10 deg): %d\n",
              evaluated_frames - evaluation.num_failed_frames, evaluated_frames, evaluation.num_failed_frames,
              evaluation.num_resets);
  if (run.live_counts)
    printLiveCameraLine(*run.live_counts, evaluation.end_of_sequence.empty()
                                              ? "stopped after -frames " + std::to_string(run.frames_asked)
                                              : evaluation.end_of_sequence);
  const std::array<int, 3>& state_counts = evaluation.num_frames_in_state;
  std::string relocalization;
  if (run.relocalize)
    relocalization = "; relocalized (GlobalPoseSearch, no ground truth) on " +
                     std::to_string(evaluation.num_relocalized_frames) + " frame(s)";
  if (run.auto_init)
    relocalization += evaluation.first_relocalized_frame < 0
                          ? ", never initialized"
                          : ", initialized on frame " + std::to_string(evaluation.first_relocalized_frame);
  std::printf("states: tracking %d, uncertain %d, lost %d%s\n", state_counts[0], state_counts[1], state_counts[2],
              relocalization.c_str());
  std::printf("trajectory_tum.txt: %d poses; left out: %d lost frame(s) (their held pose is in frames.csv)%s\n",
              frames.trajectoryPoses(), frames.lostFramesLeftOut(),
              frames.framesWithoutEstimate() > 0
                  ? (", " + std::to_string(frames.framesWithoutEstimate()) + " frame(s) before the first pose").c_str()
                  : "");
  // Errors that overflowed are left out of the statistics (and said so) rather than ending the run here.
  std::size_t non_finite_errors = 0;
  // The tracked frames with ground truth whose last step held directions (the evaluation's held-frame series).
  const auto held_column = [&rows](double Row::*member) {
    return rows.column([member](const Row& row) {
      const bool held =
          row.tracked && row.held_directions > 0 && row.has_error && !std::isnan(row.constrained_error_mm);
      return held ? std::optional<double>(row.*member) : std::nullopt;
    });
  };
  const std::vector<double> held_constrained_mm = held_column(&Row::constrained_error_mm);
  if (!held_constrained_mm.empty())
    std::printf("frames with held directions: %zu (error in the constrained directions %.2f mm mean, along the held "
                "ones %.2f mm; frames.csv has them per frame)\n",
                held_constrained_mm.size(), summarizeFinite(held_constrained_mm, non_finite_errors).mean_abs,
                summarizeFinite(held_column(&Row::held_error_mm), non_finite_errors).mean_abs);
  if (!translation_mm.empty()) {
    const ErrorStatistics t = summarizeFinite(translation_mm, non_finite_errors),
                          c = summarizeFinite(error_column(&Row::camera_position_mm), non_finite_errors),
                          r = summarizeFinite(error_column(&Row::rotation_deg), non_finite_errors),
                          q = summarizeFinite(error_column(&Row::quaternion_deg), non_finite_errors);
    std::printf("%-44s %10s %10s %10s %10s\n", "error vs ground truth", "mean", "std", "median", "max");
    printStatisticsRow("translation ||tg - tc|| (mm)", t, 4);
    printStatisticsRow("camera position (mm)", c, 4);
    printStatisticsRow("rotation acos((tr(Rg Rc^T)-1)/2) (deg)", r, 5);
    printStatisticsRow("quaternion angle difference (deg)", q, 5);
    if (run.corrected_ground_truth && tracked_estimates.size() >= 3) {
      // The first paper's "corrected ground truth" (Section 4.1): the isometry that best maps the ground-truth
      // trajectory onto the estimated one, removing a constant calibration offset from the comparison.
      const Eigen::Isometry3d model_corrected_from_model = alignTrajectories(tracked_estimates, tracked_ground_truths);
      const std::vector<Eigen::Isometry3d> corrected =
          correctGroundTruth(tracked_ground_truths, model_corrected_from_model);
      std::vector<double> corrected_mm;
      for (std::size_t k = 0; k < corrected.size(); ++k)
        corrected_mm.push_back(computePoseError(corrected[k], tracked_estimates[k]).camera_position_m * 1e3);
      // Only positions: camera centres alone leave the isometry's rotation weakly determined on a short, nearly
      // straight trajectory (0.18 deg off on Castle-simu), which would swamp the rotation errors it is meant to
      // clean.
      printStatisticsRow("camera position, corrected GT (mm)", summarizeFinite(corrected_mm, non_finite_errors), 4);
    }
    if (non_finite_errors > 0)
      std::printf("(%zu error values that are not finite numbers are left out of these statistics)\n",
                  non_finite_errors);
    std::printf("metric A (GT render - estimate render): coarse outliers %.3f %%, median |d| %.4f mm\n",
                100.0 * all_a.coarse_outlier_ratio, all_a.median_abs_m * 1e3);
  }
  if (b_median_max_mm >= 0.0) {
    std::printf("metric B (estimate render - raw): coarse outliers %.3f %%, median |d| %.4f mm overall, per-frame "
                "median |d| max %.4f mm\n",
                100.0 * all_b.coarse_outlier_ratio, all_b.median_abs_m * 1e3, b_median_max_mm);
  }
  if (evaluation.add_curve.count() > 0)
    printObjectPoseAndTrajectoryErrors(evaluation, *run.model_points, *run.four_points, rows, evaluated_frames);
  if (!total_ms.empty())
    std::printf("time per frame, median ms (%zu tracked frames): render %.2f, raw preprocessing %.2f, rendered "
                "preprocessing %.2f, pose update %.2f, total %.2f\n",
                total_ms.size(), median(render_ms), median(raw_ms), median(rendered_ms), median(update_ms),
                median(total_ms));
  const Eigen::Isometry3d& final_pose = evaluation.final_camera_from_model;
  const Eigen::AngleAxisd final_rotation(final_pose.linear());
  const Eigen::Vector3d final_axis_angle = final_rotation.axis() * final_rotation.angle();
  const bool any_estimate = evaluation.num_frames_with_estimate > 0;
  if (any_estimate)
    std::printf("final camera_from_model: translation (%.5f, %.5f, %.5f) m, axis-angle (%.5f, %.5f, %.5f) rad\n",
                final_pose.translation().x(), final_pose.translation().y(), final_pose.translation().z(),
                final_axis_angle.x(), final_axis_angle.y(), final_axis_angle.z());
  else
    std::printf("final camera_from_model: none (the search verified no pose on any frame; give -initial_pose, or "
                "-no_auto_init for the sequence's own)\n");
}

void
writePlots(const std::string& out_dir, const RunDescription& run, const TrackingEvaluation& evaluation,
           const SummaryRows& rows, HistogramBinning binning, std::vector<std::string>& written)
{
  using Row = SummaryRow;
  const DifferenceHistogram& all_a = evaluation.metric_a;
  const DifferenceHistogram& all_b = evaluation.metric_b;
  bool any_error = false, any_tracked = false; // errors.png and metric_a.png; times.png
  rows.forEach([&](const Row& row) {
    any_error = any_error || row.has_error != 0;
    any_tracked = any_tracked || row.tracked != 0;
  });
  if (any_error) {
    // One value per sequence frame (NaN where there is no error: no ground truth, not read, not initialized), so
    // that the x axis and the reset lines are the sequence's frame numbers.
    std::vector<double> translation_per_frame_mm = rows.column(
        [](const Row& row) { return std::optional<double>(row.has_error ? row.translation_mm : std::nan("")); });
    std::vector<double> rotation_per_frame_deg = rows.column(
        [](const Row& row) { return std::optional<double>(row.has_error ? row.rotation_deg : std::nan("")); });
    std::vector<int> reset_frames;
    rows.forEach([&](const Row& row) {
      if (row.reset)
        reset_frames.push_back(row.frame);
    });
    // A non-finite error is a gap like a frame without one; a plot needs one finite value in each series.
    translation_per_frame_mm = finiteOrGap(std::move(translation_per_frame_mm));
    rotation_per_frame_deg = finiteOrGap(std::move(rotation_per_frame_deg));
    const auto has_finite = [](const std::vector<double>& values) {
      return std::any_of(values.begin(), values.end(), [](double value) { return std::isfinite(value); });
    };
    if (has_finite(translation_per_frame_mm) && has_finite(rotation_per_frame_deg)) {
      plotErrorsPerFrame(out_dir + "/errors.png", translation_per_frame_mm, rotation_per_frame_deg, reset_frames,
                         "pcl_cad_track " + (run.method == "model" ? "" : "-method " + run.method + " ") + "on " +
                             run.source_name + ": error vs ground truth (translation ||tg - tc||)");
      written.push_back("errors.png");
    } else {
      pcl::console::print_warn("errors.png not written: no error value is a finite number\n");
    }
    if (evaluation.add_curve.count() > 0) {
      // The accuracy-threshold curves whose areas are the AUCs of the summary (0 to 10 cm).
      std::vector<double> threshold_mm;
      std::vector<std::vector<double>> accuracy(2);
      for (const AccuracyCurvePoint& point : evaluation.add_curve.curve()) {
        threshold_mm.push_back(point.threshold_m * 1e3);
        accuracy[0].push_back(point.accuracy);
      }
      for (const AccuracyCurvePoint& point : evaluation.adds_curve.curve())
        accuracy[1].push_back(point.accuracy);
      plotCurves(out_dir + "/add_accuracy.png", threshold_mm, accuracy, {"ADD", "ADD-S"}, "threshold (mm)",
                 "frames with error below the threshold (ratio)",
                 "pcl_cad_track on " + run.source_name + ": ADD / ADD-S accuracy-threshold curves (AUC " +
                     fixed(evaluation.add_curve.auc(), 3) + " / " + fixed(evaluation.adds_curve.auc(), 3) + ")");
      written.push_back("add_accuracy.png");
    }
    plotHistogram(out_dir + "/metric_a.png", all_a, "Metric A: depth at ground truth - depth at estimate", binning);
    written.push_back("metric_a.png");
  }
  if (all_b.pixels > 0) {
    plotHistogram(out_dir + "/metric_b.png", all_b, "Metric B: depth at estimate - raw depth", binning);
    written.push_back("metric_b.png");
  }
  if (any_tracked) {
    // Against the sequence's frame numbers: frames the tracker did not use leave gaps.
    std::vector<double> frame_numbers;
    std::vector<std::vector<double>> times(5);
    rows.forEach([&](const Row& row) {
      frame_numbers.push_back(row.frame);
      const double nan = std::nan("");
      times[0].push_back(row.tracked ? row.render_ms : nan);
      times[1].push_back(row.tracked ? row.raw_ms : nan);
      times[2].push_back(row.tracked ? row.rendered_ms : nan);
      times[3].push_back(row.tracked ? row.update_ms : nan);
      times[4].push_back(row.tracked ? row.total_ms : nan);
    });
    plotCurves(out_dir + "/times.png", frame_numbers, times,
               {"render", "raw preprocessing", "rendered preprocessing", "pose update", "total"},
               "frame number (sequence index)", "time (ms)", "pcl_cad_track stage times per frame");
    written.push_back("times.png");
  }
}

} // namespace examples
} // namespace cad_tracking
} // namespace pcl
